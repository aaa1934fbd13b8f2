//! `swarf diagnose`: run the base scenario at the set's conditions, a replicate of it (the
//! simulation's own scatter) and one finite-difference batch per calibrated parameter and
//! candidate mechanism; rank the candidates (`rank`), refit the winner with the calibrated
//! parameters (`refit`), confirm the fit by simulation, and check it on conditions held out of
//! the fit. Every run is a batch in `OUT/runs/<variant>` (resumable: a rerun reuses it).

use super::catalogue::{self, Candidate, SetScales};
use super::compare::{self, NoiseSource, Pair};
use super::margins::Margin;
use super::pooling::{self, Pooling};
use super::rank::{self, Problem, Ranking, Verdict};
use super::refit::{self, Bounds, Fit};
use super::simulate;
use crate::batch::{Backend, PointState, VaryDesign};
use crate::recording::set::RecordingSet;
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The share of the resolution check's difference (base against 0.8 of the spacing) that the
/// ranking keeps as independent noise per value. The rest is a discrepancy of known shape: per
/// observable, the difference's vector over the cuts with a free amplitude, projected out like a
/// calibrated parameter (the converged answer lies along it at an unknown distance: Richardson's
/// extrapolation with an unknown order; Kennedy & O'Hagan 2001's model discrepancy, here of
/// rank one per observable). Independent noise of the difference's full size (what the refit
/// and the errors use) hides every pattern smaller than the discretisation error; the share
/// kept is for the truth's convergence not following that one shape. Set to one half before
/// the benchmark was run with it, not tuned on it.
pub const DISCRETISATION_SHAPE_NOISE: f64 = 0.5;

/// The least RMS change a finite-difference step must make in the compared values, in units of
/// the scatter of a difference of two runs (√2 · one run's scatter / √replicates): below it the
/// step is taken again, `STEP_GROWTH` times larger within the lever's bounds, at most
/// `STEP_RETAKES` times. At 3 the column's own scatter is about a third of its size (a column
/// of pure scatter has an RMS of 1). Set from that reading, not tuned on the benchmark.
pub const STEP_SIGNAL: f64 = 3.0;
/// How much larger a retaken step is.
pub const STEP_GROWTH: f64 = 3.0;
/// Most retakes of one lever's step.
pub const STEP_RETAKES: usize = 2;
/// A retaken step is kept where its change's square above the scatter, z² − 1, grew at least
/// this many times (a linear mechanism's grows `STEP_GROWTH`² = 9 times): twice.
pub const STEP_GROWN: f64 = 2.0;

/// Most secant refits after the first confirmed fit (each a batch of runs at the refitted
/// parameters): enough for a lever whose response bends between its finite-difference step and
/// the fitted strength (the edge radius, a saturating friction) to reach its fixed point, few
/// enough to stay a small share of a diagnosis's runs. Set from that reading, not tuned on the
/// benchmark.
pub const SECANT_REFITS: usize = 3;
/// A secant refit that moves every parameter by less than this share of its 95 % half-width
/// ends the iteration: a further move would sit well inside the interval already stated.
pub const SECANT_SETTLED: f64 = 0.25;

/// Whether the refit `b` after `a` moved each parameter by less than `SECANT_SETTLED` of its
/// interval (a parameter without an interval, on a bound, counts as settled where it did not
/// move).
fn settled(a: &Fit, b: &Fit) -> bool {
    a.theta
        .iter()
        .zip(&b.theta)
        .zip(&b.half_width)
        .all(|((x, y), h)| {
            let d = (y - x).abs();
            if h.is_finite() && *h > 0.0 {
                d < SECANT_SETTLED * h
            } else {
                d == 0.0
            }
        })
}

/// What a diagnosis is asked to do.
pub struct Options {
    pub scenario: String,
    pub sets: Vec<String>,
    pub vary: VaryDesign,
    pub along: Option<String>,
    /// Scenario keys of the calibrated parameters; empty: the flow law's yield stress.
    pub calibrated: Vec<String>,
    /// Run the base also at 0.8 of the spacing and count the difference as noise (on by
    /// default; off only for data made with the diagnosis's own numerics).
    pub resolution_check: bool,
    pub out: PathBuf,
    /// How the runs are made and kept: the cache, the budget, the replicas, the back end.
    pub runs: Runs,
    /// Where progress goes (the workbench's worker thread), besides the console.
    pub progress: Option<std::sync::mpsc::Sender<Progress>>,
}

/// How a diagnosis's runs are made and kept (a diagnosis's own, and what the benchmark passes to
/// its cases and to the real sets beside them).
#[derive(Debug, Clone)]
pub struct Runs {
    /// Where the batches live (shared between diagnoses: a batch is reused when its scenario,
    /// overrides and conditions are the same); usually OUT/runs.
    pub cache: PathBuf,
    /// Most simulation runs to make, all replicas counted (the design's are counted before any
    /// is made).
    pub budget: usize,
    /// Chaotic replicas averaged in every batch (1: one run per point). Each replica starts the
    /// tool 10⁻⁶ of a spacing apart, so the runs' own scatter in a compared value falls as
    /// 1/√replicates at replicates times the runs.
    pub replicates: usize,
    pub backend: Backend,
    pub exe: PathBuf,
    pub quiet: bool,
}

impl Options {
    /// A plain diagnosis of `scenario` with `sets`: nothing varied, the flow law's yield stress
    /// calibrated, the resolution check on, the report in `out`, the runs as `runs` says, no
    /// progress channel.
    pub fn plain(scenario: &str, sets: &[&str], out: PathBuf, runs: &Runs) -> Self {
        Options {
            scenario: scenario.into(),
            sets: sets.iter().map(|s| s.to_string()).collect(),
            vary: VaryDesign::default(),
            along: None,
            calibrated: Vec::new(),
            resolution_check: true,
            out,
            runs: runs.clone(),
            progress: None,
        }
    }
}

/// A batch started: its name and the runs made before it, against the budget.
#[derive(Debug, Clone)]
pub struct Progress {
    pub batch: String,
    pub runs_made: usize,
    pub budget: usize,
}

impl Diagnosis {
    /// A diagnosis read back from its verdict.json.
    pub fn read(path: &Path) -> Result<Diagnosis, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}: not a swarf verdict.json (line {}, column {}: {e})",
                path.display(),
                e.line(),
                e.column()
            )
        })
    }
}

/// One compared value.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Row {
    pub cut: String,
    pub observable: String,
    pub condition: f64,
    pub measured: f64,
    /// The noise it is judged by: measurement and simulation scatter together.
    pub sigma: f64,
    pub base: f64,
    /// After the refit, from the confirming run (None if it did not run).
    pub fitted: Option<f64>,
    /// The held-out prediction: the fit without this cut's condition, confirmed by a run where
    /// the budget allowed, else the emulator's.
    pub held_out: Option<f64>,
    pub held_out_recalibrated: Option<f64>,
    pub held_out_simulated: bool,
}

/// A batch of runs the diagnosis made.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunBatch {
    pub variant: String,
    pub overrides: Vec<String>,
    pub dir: String,
    pub runs: usize,
    pub failed: Vec<String>,
}

/// A lever's result in the ranking.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Scored {
    pub candidate: Candidate,
    pub score: f64,
    pub p: f64,
    pub p_adjusted: f64,
    pub explained: f64,
    pub theta_linear: f64,
    pub signature: f64,
    /// The share of its signature the recalibration leaves (`rank::Score::signature_left`;
    /// absent from verdict.json files written before 2026-12-21).
    #[serde(default)]
    pub signature_left: f64,
    /// The smallest |θ| these conditions would show with 80 % power at the ranking's level,
    /// linearised (`rank::Score::detectable`; from both steps where the lever's effect
    /// saturated, `rank::detectable_saturating`; infinite where they cannot show it; NaN, shown
    /// as "-", when read from a verdict.json written before 2026-12-22, which has none).
    #[serde(default = "not_recorded", deserialize_with = "null_is_infinite")]
    pub detectable: f64,
    /// The larger step (θ) at which the lever's effect was found to saturate, if it was: its
    /// smallest detectable θ then comes from both steps (`rank::detectable_saturating`).
    #[serde(default)]
    pub saturates_by: Option<f64>,
    /// The smaller step (θ) where the lever's change grew faster than its step up to the one
    /// kept, if it did: its smallest detectable θ then comes from both steps
    /// (`rank::detectable_grown`).
    #[serde(default)]
    pub grew_from: Option<f64>,
}

impl Scored {
    /// A candidate's smallest detectable θ as the ranking table shows it: the value with its
    /// unit, marked where it lies beyond what the lever allows, or "none" where the conditions
    /// cannot show it.
    pub fn detectable_text(&self) -> String {
        let (s, c) = (self, &self.candidate);
        if s.detectable.is_nan() {
            return "-".into();
        }
        if !s.detectable.is_finite() {
            return match s.saturates_by {
                Some(big) => format!(
                    "none up to {big:.3e} {} (its effect saturates between its steps)",
                    c.unit
                ),
                None => "none on these cuts".into(),
            };
        }
        let reach = c.bounds.0.abs().max(c.bounds.1.abs());
        let beyond = if s.detectable > reach {
            " (beyond its bounds)"
        } else {
            ""
        };
        let grown = if s.grew_from.is_some() {
            " (from both steps)"
        } else {
            ""
        };
        format!("{:.3e} {}{beyond}{grown}", s.detectable, c.unit)
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Fitted {
    pub id: String,
    pub parameter: String,
    pub unit: String,
    pub theta: f64,
    #[serde(deserialize_with = "null_is_infinite")]
    pub half_width_95: f64,
    pub overrides: Vec<String>,
}

fn not_recorded() -> f64 {
    f64::NAN
}

/// JSON has no infinity: serde_json writes a non-finite number as null, read back here as
/// infinite (an interval or a noise level's degrees of freedom that is unbounded).
fn null_is_infinite<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v: Option<f64> = serde::Deserialize::deserialize(d)?;
    Ok(v.unwrap_or(f64::INFINITY))
}

/// Errors of a prediction against the measurements: RMS in noise levels and mean |relative|.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Errors {
    pub rms_sigma: f64,
    pub mean_abs_relative: f64,
    pub n: usize,
}

fn errors<'a>(rows: impl Iterator<Item = (&'a Row, f64)>) -> Errors {
    let (mut s2, mut rel, mut n) = (0.0, 0.0, 0);
    for (r, v) in rows {
        s2 += ((v - r.measured) / r.sigma).powi(2);
        rel += ((v - r.measured) / r.measured).abs();
        n += 1;
    }
    let k = n.max(1) as f64;
    Errors {
        rms_sigma: (s2 / k).sqrt(),
        mean_abs_relative: rel / k,
        n,
    }
}

/// Noise of one observable.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Noise {
    pub observable: String,
    pub measurement: f64,
    pub source: NoiseSource,
    /// The runs' own scatter in a compared value (a mean of `replicates` runs): one run's,
    /// pooled over the base's and the replicate's runs, over √replicates.
    pub simulation: f64,
    /// Replicas averaged per compared value (1 in verdicts written before there were more).
    #[serde(default = "one")]
    pub replicates: usize,
    /// Degrees of freedom of the simulation scatter's estimate.
    #[serde(default)]
    pub simulation_dof: f64,
    /// The recorded cut's own scatter as the runs show it (one run's, over a window as long as
    /// theirs): counted where the measurement's noise is stated or unknown, which says nothing
    /// of the process; 0 where it comes from replicates or the trend scatter, which hold it.
    #[serde(default)]
    pub process: f64,
    /// The discretisation's error: the RMS of the base against a run at 0.8 of the spacing,
    /// less the two runs' own scatter it holds ([`discretisation_error`]).
    pub discretisation: f64,
    /// The RMS of the base against the run at 0.8 of the spacing as it is, scatter and all (0
    /// in verdicts written before 2026-12-24, whose `discretisation` is this RMS).
    #[serde(default)]
    pub discretisation_difference: f64,
}

/// The discretisation's error from the resolution check: `difference` is the RMS over the cuts
/// of the base against the run at 0.8 of the spacing, each a mean of replicas whose own
/// scatter is `scatter` (σ_sim, a mean's). The difference of two such means holds both
/// scatters (E[d²] = δ² + 2σ_sim², the finer run's scatter taken as the base's: the one
/// estimate there is), which the noise counts apart already; what is left is the unbiased
/// estimate of δ², floored at zero (Searle, Casella & McCulloch 1992, ch. 3: the ANOVA
/// estimate of a variance component). Until 2026-12-24 the whole RMS was taken, counting the
/// runs' scatter twice over.
pub fn discretisation_error(difference: f64, scatter: f64) -> f64 {
    (difference * difference - 2.0 * scatter * scatter)
        .max(0.0)
        .sqrt()
}

impl Noise {
    /// The chaotic scatter of a residual: the prediction's (a mean of the replicas) and the
    /// recorded cut's own, both from the one estimate of a run's scatter.
    pub fn chaos(&self) -> f64 {
        self.simulation.hypot(self.process)
    }
}

/// Everything the diagnosis found (verdict.json).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Diagnosis {
    pub set: String,
    pub scenario: String,
    pub located: String,
    pub noise: Vec<Noise>,
    pub rows: Vec<Row>,
    pub calibrated: Vec<Candidate>,
    pub ranked: Vec<Scored>,
    pub second: Vec<Scored>,
    pub not_applicable: Vec<(String, String)>,
    pub chi2_base: f64,
    pub chi2_recalibrated: f64,
    pub dof_recalibrated: usize,
    pub p_recalibrated: f64,
    /// Degrees of freedom of the ranking's noise level (the tests are F tests when finite).
    #[serde(deserialize_with = "null_is_infinite")]
    pub noise_dof: f64,
    pub verdict: Verdict,
    /// The verdict named by candidate ids.
    pub verdict_ids: Vec<String>,
    pub sentence: String,
    pub fitted: Vec<Fitted>,
    pub fit_converged: bool,
    pub training_before: Errors,
    pub training_after: Option<Errors>,
    pub training_after_emulated: Errors,
    pub held_out_before: Option<Errors>,
    pub held_out_recalibrated: Option<Errors>,
    pub held_out_after: Option<Errors>,
    /// Held-out predictions confirmed by a run (else by the emulator).
    pub held_out_simulated: bool,
    /// With an ambiguous verdict: the extra cuts tried, the one that would decide first.
    pub deciding_cuts: Vec<super::deciding_cut::Proposal>,
    pub runs: Vec<RunBatch>,
    pub runs_made: usize,
    pub notes: Vec<String>,
    /// The numbers that decided the verdict against their thresholds, and which sit near them.
    #[serde(default)]
    pub margins: Vec<Margin>,
    pub seconds: f64,
}

fn one() -> usize {
    1
}

pub(super) struct Runner<'a> {
    pub(super) set: &'a RecordingSet,
    pub(super) o: &'a Options,
    /// The scenario's start gap (m): the replicas' tool starts are shifted from it.
    gap: f64,
    batches: Vec<RunBatch>,
    pub(super) notes: Vec<String>,
    pub(super) made: usize,
    /// The levers whose larger step's change did not grow (by id): where their effect
    /// saturates, for the smallest detectable θ ([`rank::detectable_saturating`]).
    saturated: BTreeMap<String, rank::TwoSteps>,
    /// The levers whose larger step was kept (by id), with the step before it: where their
    /// change grew faster than the step, the smallest detectable θ from both
    /// ([`rank::detectable_grown`]).
    grown: BTreeMap<String, rank::TwoSteps>,
}

pub(super) type Values = BTreeMap<(String, String), f64>;

impl Runner<'_> {
    /// Run (or reuse) a batch of the scenario with `extra` overrides, on `set` (the set's cuts
    /// or a subset, its chain or another), as `replicates` chaotic replicas; returns the
    /// replicas' mean per (cut, observable), and the pairs with that mean as the simulated value.
    pub(super) fn batch(
        &mut self,
        variant: &str,
        dir: &str,
        extra: &[String],
        set: &RecordingSet,
    ) -> Result<(Values, Vec<Pair>), String> {
        let (replicas, pairs) = self.replicas(variant, dir, extra, set, 0)?;
        Ok((mean_of(&replicas), pairs))
    }

    /// A batch's values, or `None` where it gave none (an unstable run at the parameters it
    /// tried): the failure goes into the notes as `note(error)` and the diagnosis goes on
    /// with what it had (the batch is listed with its failed runs either way). An interrupted
    /// batch (SIGINT, SIGTERM) is no failure of the runs: it ends the diagnosis, which the same
    /// command resumes.
    fn batch_or_note(
        &mut self,
        variant: &str,
        extra: &[String],
        set: &RecordingSet,
        note: impl FnOnce(&str) -> String,
    ) -> Result<Option<Values>, String> {
        match self.batch(variant, variant, extra, set) {
            Ok((v, _)) => Ok(Some(v)),
            // Interrupted: not runs that failed at these parameters.
            Err(e) if crate::run::interrupted() => Err(e),
            Err(e) => {
                self.notes.push(note(&e));
                Ok(None)
            }
        }
    }

    /// The replicas of a batch, each its own values, and the pairs at their mean. Replica k
    /// starts the tool at the start gap × (1 + (first + 2k)·10⁻⁶): `first` 0 for every batch
    /// (k = 0 the scenario as it is), 1 for the replicate, so that no two batches of one lever
    /// share a run and the replicate shares none with the base.
    fn replicas(
        &mut self,
        variant: &str,
        dir: &str,
        extra: &[String],
        set: &RecordingSet,
        first: usize,
    ) -> Result<(Vec<Values>, Vec<Pair>), String> {
        let n = self.o.runs.replicates.max(1);
        let mut all = Vec::with_capacity(n);
        let mut pairs = Vec::new();
        // The batch's own start gap, read once (a scenario load) when some replica shifts it.
        let gap = if first > 0 || n > 1 {
            self.gap_with(extra)?
        } else {
            self.gap
        };
        for k in 0..n {
            let shift = first + 2 * k;
            let mut ex = extra.to_vec();
            if shift > 0 {
                ex.push(format!(
                    "kinematics.start_gap={:?}",
                    gap * (1.0 + shift as f64 * 1e-6)
                ));
            }
            let (v, d) = if k == 0 {
                (variant.to_string(), dir.to_string())
            } else {
                (
                    format!("{variant} (replica {} of {n})", k + 1),
                    format!("{dir}-r{}", k + 1),
                )
            };
            let (values, p) = self.batch_once(&v, &d, &ex, set)?;
            if k == 0 {
                pairs = p;
            }
            all.push(values);
        }
        let mean = mean_of(&all);
        pairs.retain(|p| mean.contains_key(&(p.cut.clone(), p.observable.clone())));
        for p in &mut pairs {
            p.simulated = mean[&(p.cut.clone(), p.observable.clone())];
        }
        Ok((all, pairs))
    }

    /// The start gap (m) of the scenario with the diagnosis's and `extra` overrides (a finer
    /// spacing moves it when the scenario leaves it to the spacing).
    fn gap_with(&self, extra: &[String]) -> Result<f64, String> {
        if extra.is_empty() {
            return Ok(self.gap);
        }
        let mut sets = self.o.sets.clone();
        sets.extend_from_slice(extra);
        let sc = crate::scenario::load(&self.o.scenario, &sets)
            .map_err(|e| format!("{}: {e}", self.o.scenario))?
            .scenario;
        Ok(sc.start_gap())
    }

    /// One run per point of a batch (no replicas).
    fn batch_once(
        &mut self,
        variant: &str,
        dir: &str,
        extra: &[String],
        set: &RecordingSet,
    ) -> Result<(Values, Vec<Pair>), String> {
        let mut sets = self.o.sets.clone();
        sets.extend_from_slice(extra);
        // The batch's folder is named by what decides its runs (scenario, overrides, the cuts'
        // distinct conditions in the order they first appear, the design), so that any
        // diagnosis sharing the cache reuses it — a set with replicate cuts too.
        let mut conditions: Vec<String> = Vec::new();
        for c in &set.cuts {
            let c = format!("{:?}", c.conditions);
            if !conditions.contains(&c) {
                conditions.push(c);
            }
        }
        let vary = self.o.vary.describe();
        let what = format!("{}|{sets:?}|{conditions:?}|{vary}", self.o.scenario);
        let out = self
            .o
            .runs
            .cache
            .join(format!("{dir}-{:016x}", fnv1a(what.as_bytes())));
        if !self.o.runs.quiet {
            println!("diagnose: {variant} ({})", extra.join(" "));
        }
        if let Some(p) = &self.o.progress {
            // The receiver gone (the window closed) is no reason to stop the diagnosis.
            let _ = p.send(Progress {
                batch: variant.to_string(),
                runs_made: self.made,
                budget: self.o.runs.budget,
            });
        }
        let sim = simulate::run(
            set,
            &self.o.scenario,
            &sets,
            &self.o.vary,
            self.o.along.as_deref(),
            &out,
            &self.o.runs.backend,
            &self.o.runs.exe,
            self.o.runs.quiet,
        )?;
        let failed: Vec<String> = (0..sim.sweep.len())
            .filter_map(|i| match sim.sweep.state(i) {
                PointState::Failed(w) | PointState::Invalid(w) => Some(format!("point {i}: {w}")),
                _ => None,
            })
            .collect();
        if !self
            .batches
            .iter()
            .any(|b| b.dir == out.display().to_string())
        {
            self.made += sim.sweep.len();
        }
        // A batch that gave no value is listed too (all its runs failed), so that the report
        // shows it, and then ends with an error.
        let no_value = sim.pairs.is_empty().then(|| {
            let why = match (failed.first(), &self.o.along) {
                (Some(f), _) => format!(": {f}"),
                (None, Some(axis)) if sim.outside > 0 => format!(
                    ": every measured cut lies outside its runs' range along {axis} \
                     (results.csv there)"
                ),
                _ => String::new(),
            };
            format!(
                "batch `{variant}` ({}) gave no value to compare{why}",
                out.display()
            )
        });
        self.batches.push(RunBatch {
            variant: variant.into(),
            overrides: extra.to_vec(),
            dir: out.display().to_string(),
            runs: sim.sweep.len(),
            failed,
        });
        if let Some(e) = no_value {
            return Err(e);
        }
        // What the set's own series said is in the diagnosis's notes once (from the start),
        // not again for every batch that compares with it.
        let said = set.series_notes();
        for n in sim.notes.into_iter().filter(|n| !said.contains(n)) {
            let n = format!("{variant}: {n}");
            if !self.notes.contains(&n) {
                self.notes.push(n);
            }
        }
        let values = sim
            .pairs
            .iter()
            .map(|p| ((p.cut.clone(), p.observable.clone()), p.simulated))
            .collect();
        Ok((values, sim.pairs))
    }

    /// A lever's finite-difference batch at its step on the set's cuts. A step whose change is
    /// hardly above the runs' own scatter gives a column of noise: it is taken again, larger,
    /// while the budget leaves the runs the refit and the held-out checks need
    /// (`STEP_SIGNAL`), and the larger one kept only where its change grew as a mechanism's
    /// does (`STEP_GROWN`), else the smaller (the effect saturates between them, and the larger
    /// step's secant would misstate the slope at the base). `c.step` becomes the step kept;
    /// returned with its values is the kept batch's variant (`RunBatch::variant`).
    /// A chain lever (no runs of its own, no scatter in its column) is taken as it is.
    fn lever_with_signal(
        &mut self,
        c: &mut Candidate,
        replicate: &Values,
        one_run: &BTreeMap<String, f64>,
        points: usize,
    ) -> Result<(Values, String), String> {
        let mut v = self.lever(c, c.step, "step")?;
        let mut kept = format!("{} step", c.id);
        if c.on_chain() {
            return Ok((v, kept));
        }
        let reps = self.o.runs.replicates.max(1);
        let reserve = reps * points * (3 + points);
        let mut tries = 0;
        // A larger step whose runs failed: the next try goes midway to it (once).
        let mut failed_at: Option<f64> = None;
        while let Some(z) = step_signal(&v, replicate, one_run, reps) {
            if z >= STEP_SIGNAL
                || tries == STEP_RETAKES
                || self.made + reps * points + reserve > self.o.runs.budget
            {
                break;
            }
            let midway = failed_at.take();
            let Some(larger) =
                midway.map_or_else(|| larger_step(c.step, c.bounds), |f| midway_step(c.step, f))
            else {
                break;
            };
            tries += 1;
            let said = format!(
                "{}: its step {:.3e} changed the compared values by {z:.2} times the runs' \
                 own scatter (RMS, below {STEP_SIGNAL}); taken again at {larger:.3e}{}",
                c.id,
                c.step,
                if midway.is_some() { " (midway)" } else { "" }
            );
            // A larger step whose runs fail (in part) is not kept: the smaller one's batch
            // is whole. The numerics gave way somewhere between the two (a chip too thin for
            // the spacing, an unstable contact), so one more try goes midway.
            let failure = match self.lever(c, larger, &format!("step{}", tries + 1)) {
                Ok(w) if v.keys().all(|k| w.contains_key(k)) => Ok(w),
                Ok(_) => Err("some of its runs failed; see the runs table".to_string()),
                Err(e) => Err(e),
            };
            let w = match failure {
                Ok(w) => w,
                // Interrupted: the diagnosis ends (resumed by the same command).
                Err(e) if crate::run::interrupted() => return Err(e),
                Err(e) => {
                    let again = midway.is_none() && tries < STEP_RETAKES;
                    self.notes.push(format!(
                        "{said}: not kept ({e}){}",
                        if again { "; taken again midway" } else { "" }
                    ));
                    if !again {
                        break;
                    }
                    failed_at = Some(larger);
                    continue;
                }
            };
            let z2 = step_signal(&w, replicate, one_run, reps).unwrap_or(z);
            let grew = step_grew(z, z2, larger / c.step);
            self.notes.push(format!(
                "{said}: {z2:.2}, {}",
                if grew {
                    "kept"
                } else {
                    "not kept (the change did not grow with the step: it saturates)"
                }
            ));
            let two = rank::TwoSteps {
                step: c.step,
                larger,
                growth: signal_growth(z, z2),
            };
            if !grew {
                self.saturated.insert(c.id.clone(), two);
                break;
            }
            self.grown.insert(c.id.clone(), two);
            c.step = larger;
            v = w;
            kept = format!("{} step{}", c.id, tries + 1);
        }
        Ok((v, kept))
    }

    /// A lever's batch at θ on the set's cuts.
    fn lever(&mut self, c: &Candidate, theta: f64, tag: &str) -> Result<Values, String> {
        let set = self.set;
        self.lever_on(c, theta, tag, set)
    }

    /// A lever's batch at θ on `set`'s cuts: its own overrides, or the base runs through its
    /// chain.
    pub(super) fn lever_on(
        &mut self,
        c: &Candidate,
        theta: f64,
        tag: &str,
        set: &RecordingSet,
    ) -> Result<Values, String> {
        if c.on_chain() {
            let mut set = set.clone();
            set.manifest.chain = c.chain(&set.manifest.chain, theta);
            let base = if tag == "step" {
                "base".to_string()
            } else {
                format!("{tag}-base")
            };
            return Ok(self.batch(&format!("{} {tag}", c.id), &base, &[], &set)?.0);
        }
        Ok(self
            .batch(
                &format!("{} {tag}", c.id),
                &format!("{}-{tag}", c.id),
                &c.overrides(theta),
                set,
            )?
            .0)
    }
}

/// One run's scatter of the values `keys` and its degrees of freedom: the variance of each
/// value's runs (the base's replicas and the replicate's, one mean), pooled over the values.
/// With one replica each that is Σ (base − replicate)² / 2n on n degrees of freedom.
fn replica_scatter(
    keys: &[&(String, String)],
    base: &[Values],
    replicate: &[Values],
) -> (f64, f64) {
    let mut ss = 0.0;
    let mut dof = 0usize;
    // Replicate cuts are compared with the same runs: their values are one estimate, counted
    // once.
    let mut seen: Vec<Vec<u64>> = Vec::new();
    for k in keys {
        let x: Vec<f64> = base
            .iter()
            .chain(replicate)
            .filter_map(|r| r.get(*k).copied())
            .collect();
        if x.len() < 2 {
            continue;
        }
        let bits: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if seen.contains(&bits) {
            continue;
        }
        seen.push(bits);
        let m = x.iter().sum::<f64>() / x.len() as f64;
        ss += x.iter().map(|v| (v - m) * (v - m)).sum::<f64>();
        dof += x.len() - 1;
    }
    if dof == 0 {
        (0.0, 1.0)
    } else {
        ((ss / dof as f64).sqrt(), dof as f64)
    }
}

/// The RMS change a lever's batch `v` makes against the replicate, in units of the scatter of a
/// difference of two batches (√2 · `one_run` / √`reps`, per observable); `None` where no
/// observable has a scatter to measure it by (deterministic runs).
fn step_signal(
    v: &Values,
    replicate: &Values,
    one_run: &BTreeMap<String, f64>,
    reps: usize,
) -> Option<f64> {
    let mut ss = 0.0;
    let mut n = 0usize;
    for (k, x) in v {
        let (Some(r), Some(s)) = (replicate.get(k), one_run.get(&k.1)) else {
            continue;
        };
        let sd = s * (2.0 / reps.max(1) as f64).sqrt();
        if sd > 0.0 && sd.is_finite() {
            ss += ((x - r) / sd).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (ss / n as f64).sqrt())
}

/// Whether a retaken step's change (`z2`, in the scatter's units) grew from the smaller step's
/// (`z`) as a mechanism's does, the step `factor` times the smaller: z2² − 1 at least
/// `STEP_GROWN` times z² − 1 (each the change's square above what the scatter alone gives) for
/// a step `STEP_GROWTH` times larger, and the same share of a linear mechanism's growth on a
/// log scale for another factor (STEP_GROWN^(ln factor / ln STEP_GROWTH): √2 at √3).
fn step_grew(z: f64, z2: f64, factor: f64) -> bool {
    let need = STEP_GROWN.powf(factor.abs().ln() / STEP_GROWTH.ln());
    z2 * z2 - 1.0 >= need * (z * z - 1.0).max(0.0)
}

/// How many times the larger step's change (`z2`) is the smaller's (`z`), each less the
/// scatter's share (both are RMS over the compared values in the runs' scatter, whose own
/// expectation is 1 under no change: z² − 1 estimates the change's square).
/// Neither step above the scatter: no growth (1).
fn signal_growth(z: f64, z2: f64) -> f64 {
    let (a, b) = ((z * z - 1.0).max(0.0), (z2 * z2 - 1.0).max(0.0));
    if a > 0.0 {
        (b / a).sqrt()
    } else if b > 0.0 {
        f64::INFINITY
    } else {
        1.0
    }
}

/// The step midway (geometrically) between `step` and a larger one whose runs failed, on the
/// same side; `None` where the two are too close to try between.
fn midway_step(step: f64, failed: f64) -> Option<f64> {
    let mid = step.signum() * (step * failed).abs().sqrt();
    (mid.is_finite() && step * failed > 0.0 && mid.abs() > step.abs() * 1.01).then_some(mid)
}

/// The step `STEP_GROWTH` times larger, held within `bounds` (θ's range); `None` where the
/// bound leaves no room to grow.
fn larger_step(step: f64, bounds: (f64, f64)) -> Option<f64> {
    let grown = step * STEP_GROWTH;
    let held = if step > 0.0 {
        grown.min(bounds.1)
    } else {
        grown.max(bounds.0)
    };
    (held.is_finite() && held.abs() > step.abs() * 1.01).then_some(held)
}

/// The mean per key over the replicas' values, of the keys every replica has.
fn mean_of(replicas: &[Values]) -> Values {
    let Some(first) = replicas.first() else {
        return Values::new();
    };
    first
        .keys()
        .filter(|k| replicas.iter().all(|r| r.contains_key(*k)))
        .map(|k| {
            let sum: f64 = replicas.iter().map(|r| r[k]).sum();
            (k.clone(), sum / replicas.len() as f64)
        })
        .collect()
}

/// FNV-1a, 64 bit (Fowler, Noll & Vo): a stable name for a batch's folder.
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// All overrides and the chain of a set of fitted levers at their θ.
fn combined(
    levers: &[&Candidate],
    theta: &[f64],
    set: &RecordingSet,
) -> (Vec<String>, RecordingSet) {
    let mut o = Vec::new();
    let mut s = set.clone();
    for (c, t) in levers.iter().zip(theta) {
        if c.on_chain() {
            s.manifest.chain = c.chain(&s.manifest.chain, *t);
        } else {
            o.extend(c.overrides(*t));
        }
    }
    (o, s)
}

/// The set's scales for sizing the catalogue's steps.
fn scales(set: &RecordingSet, vary: &VaryDesign, base_dir: &Path) -> SetScales {
    let cond = |name: &str| -> Vec<f64> {
        set.cuts
            .iter()
            .filter_map(|c| c.conditions.get(name).copied())
            .collect()
    };
    let mut depths = cond("depth_of_cut");
    for v in &vary.varies {
        if v.key == "kinematics.depth_of_cut" {
            match &v.values {
                crate::batch::design::VaryValues::List(l) => {
                    depths.extend(l.iter().filter_map(|x| x.parse::<f64>().ok()))
                }
                crate::batch::design::VaryValues::Range { lo, .. } => depths.push(*lo),
            }
        }
    }
    let lengths: Vec<f64> = cond("cut_length_before")
        .into_iter()
        .chain(cond("cumulative_cut_length"))
        .collect();
    // The base runs' largest steady normal force.
    let mut fmax: Option<f64> = None;
    if let Ok(rd) = std::fs::read_dir(base_dir.join("runs")) {
        for e in rd.flatten() {
            let Ok(text) = std::fs::read_to_string(e.path().join("summary.toml")) else {
                continue;
            };
            let Ok(t) = text.parse::<toml::Table>() else {
                continue;
            };
            if let Some(f) = t.get("normal_force").and_then(|v| v.as_float()) {
                fmax = Some(fmax.map_or(f.abs(), |m: f64| m.max(f.abs())));
            }
        }
    }
    SetScales {
        max_cut_length_before: lengths.into_iter().fold(0.0, f64::max),
        min_depth: depths.into_iter().fold(f64::INFINITY, f64::min),
        base_normal_force: fmax,
        engagement_time: set.manifest.engagement.map(|e| e.duration),
    }
}

/// A note for each fitted edge radius under the particle spacing (m): the particles' own
/// roughness then stands for part of the edge, and the fit is the radius this resolution needs
/// to reproduce the forces, not a measurement of the edge (docs/diagnosis.md, "The stated 80 %
/// power checked by simulation": planted 0.44 µm at 0.7 µm was fitted at 0.11–0.29 µm at 0.8 µm).
fn sub_spacing_notes(fitted: &[Fitted], spacing: f64) -> Vec<String> {
    fitted
        .iter()
        .flat_map(|f| &f.overrides)
        .filter_map(|o| o.strip_prefix("tool.edge_radius=")?.parse::<f64>().ok())
        .filter(|r| *r < spacing)
        .map(|r| {
            format!(
                "the fitted edge radius {} is under the particle spacing {}: it is the radius \
                 this resolution needs to reproduce the forces, not a measurement of the edge \
                 (a finer or coarser spacing fits another; on the benchmark a planted radius \
                 under the spacing came out about half its size, outside its interval in 12 of \
                 13 realisations)",
                crate::units::length(r),
                crate::units::length(spacing)
            )
        })
        .collect()
}

/// What a single mechanism's refit leaves beyond the noise: its share of the misfit after
/// recalibration (the ranking's noise) and the note that says what is left.
struct Remainder {
    first: usize,
    share: f64,
    note: String,
}

impl Remainder {
    /// The share rule: a named mechanism that takes less than [`rank::EXPLAINS`] of the misfit
    /// becomes "not in the catalogue" (it the best candidate); otherwise the remainder is noted.
    /// `id`: the first mechanism's.
    fn judge(
        self,
        id: &str,
        verdict: &mut Verdict,
        margins: &mut Vec<Margin>,
        notes: &mut Vec<String>,
    ) {
        let explained = matches!(verdict, Verdict::Explained { .. });
        if explained {
            margins.push(Margin::above(
                format!("{id} takes most of the misfit after its refit (its share)"),
                self.share,
                rank::EXPLAINS,
            ));
        }
        if self.share < rank::EXPLAINS && explained {
            *verdict = Verdict::NotInCatalogue {
                best: Some(self.first),
                explained: self.share.max(0.0),
            };
        } else {
            notes.push(self.note);
        }
    }
}

/// The cuts held out together: those at the same known conditions.
fn groups(set: &RecordingSet, vary_mode: bool) -> Vec<Vec<String>> {
    let mut g: Vec<(String, Vec<String>)> = Vec::new();
    for c in &set.cuts {
        let key = if vary_mode {
            c.id.clone()
        } else {
            format!("{:?}", c.conditions)
        };
        match g.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(c.id.clone()),
            None => g.push((key, vec![c.id.clone()])),
        }
    }
    g.into_iter().map(|(_, v)| v).collect()
}

/// A note where the measured forces are an order of magnitude or more from the simulated ones
/// (median ratio over 10 or under 0.1): most often the set's forces are for another width of cut
/// than the plane-strain scenario's.
fn scale_note(pairs: &[Pair], width: Option<f64>) -> Option<String> {
    let mut ratios: Vec<f64> = pairs
        .iter()
        .filter(|p| p.observable.ends_with("force") && !p.observable.contains("specific"))
        .filter(|p| p.simulated.abs() > 0.0)
        .map(|p| p.measured / p.simulated)
        .collect();
    if ratios.is_empty() {
        return None;
    }
    ratios.sort_by(f64::total_cmp);
    let r = ratios[ratios.len() / 2];
    (!(0.1..=10.0).contains(&r)).then(|| {
        format!(
            "the measured forces are {r:.3} times the simulated ones (median): check that the set \
             states its width of cut (`width_of_cut`, the width the scenario's forces are for{}) \
             and the forces' unit",
            width.map_or(String::new(), |w| format!(
                ": workpiece.width = {:.4} mm here",
                w * 1e3
            ))
        )
    })
}

fn scored(cands: &[Candidate], run: &Runner, s: &rank::Score) -> Scored {
    let candidate = &cands[s.index];
    let saturates_by = run.saturated.get(&candidate.id).map(|sat| sat.larger);
    Scored {
        grew_from: run
            .grown
            .get(&candidate.id)
            .filter(|two| saturates_by.is_none() && rank::grew_faster(two))
            .map(|two| two.step),
        saturates_by,
        candidate: candidate.clone(),
        score: s.score,
        p: s.p,
        p_adjusted: s.p_adjusted,
        explained: s.explained,
        theta_linear: s.theta,
        signature: s.signature,
        signature_left: s.signature_left,
        detectable: s.detectable,
    }
}

/// Run the diagnosis.
pub fn diagnose(set: &RecordingSet, o: &Options) -> Result<Diagnosis, String> {
    let started = std::time::Instant::now();
    for d in [&o.out, &o.runs.cache] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: cannot create: {e}", d.display()))?;
    }
    let scenario = crate::scenario::load(&o.scenario, &o.sets)
        .map_err(|e| format!("{}: {e}", o.scenario))?
        .scenario;
    // The start gap the replicas' tool starts are shifted from.
    let gap = scenario.start_gap();
    let reps = o.runs.replicates.max(1);
    let mut run = Runner {
        set,
        o,
        gap,
        batches: Vec::new(),
        notes: set.series_notes(),
        made: 0,
        saturated: BTreeMap::new(),
        grown: BTreeMap::new(),
    };
    // The points each batch needs: the distinct conditions of the cuts, or the design's grid.
    let points = if o.vary.is_empty() {
        groups(set, false).len()
    } else {
        o.vary.points()?.len()
    }
    .max(1);
    let cal_count = if o.calibrated.is_empty() {
        1
    } else {
        o.calibrated.len()
    };
    // The least a diagnosis needs: base, replicate, resolution, the calibrated parameters' and
    // at least one candidate's batch, and a confirming run.
    // Budgets are counted per replica (each run of a batch is made `reps` times).
    let per_replica = o.runs.budget / reps;
    let least = points * (3 + cal_count + 1) + points;
    if least > per_replica {
        return Err(format!(
            "--budget {per_replica}: a diagnosis of these {points} condition(s) needs at least \
             {least} runs per replica (base, replicate, a finer resolution, {cal_count} \
             calibrated parameter(s), one candidate and a confirming run, {points} run(s) each; \
             {reps} replica(s) of each run); allowed: {least} or more"
        ));
    }
    simulate::check_runs(set, &o.scenario, &o.sets, &o.vary)?;
    let (base_replicas, base_pairs) = run.replicas("base", "base", &[], set, 0)?;
    let base = mean_of(&base_replicas);
    let base_dir = PathBuf::from(&run.batches[0].dir);
    let sc = scales(set, &o.vary, &base_dir);
    let calibrated = catalogue::calibrated(&scenario, &o.calibrated)?;
    let mut cat = catalogue::candidates(&scenario, &sc, &set.manifest.chain);
    let levers_on_sim = calibrated
        .iter()
        .chain(&cat.candidates)
        .filter(|c| !c.on_chain())
        .count();
    let needed = points * (2 + usize::from(o.resolution_check) + levers_on_sim);
    if needed > per_replica {
        return Err(format!(
            "the diagnosis needs {needed} runs per replica ({points} conditions × (base, replicate, a finer resolution and \
             {levers_on_sim} finite-difference batches); {reps} replica(s) of each run) before the refit's, more than --budget {per_replica}: raise the budget, \
             or coarsen the scenario (e.g. --set workpiece.spacing=...) so each run costs less"
        ));
    }
    // The replicate: the same runs with the tool's start shifted by 1e-6 of the gap, a change
    // far below anything physical that shows the runs' own (rounding-level, chaotic) scatter.
    let (replicate_replicas, _) = run.replicas("replicate", "replicate", &[], set, 1)?;
    let replicate = mean_of(&replicate_replicas);
    // The discretisation's error: the base at 0.8 of the spacing. The difference is part of
    // the error budget (the model at this resolution cannot be trusted closer than that).
    let finer = vec![format!(
        "workpiece.spacing={:?}",
        0.8 * scenario.workpiece.spacing
    )];
    let resolution = if o.resolution_check {
        run.batch("resolution", "resolution", &finer, set)?.0
    } else {
        run.notes.push(
            "no resolution check (--no-resolution-check): the discretisation's error is not \
             in the noise; right only where the data were made with the same numerics"
                .into(),
        );
        base.clone()
    };
    // One run's scatter per observable (base against replicate): what a finite-difference
    // column's every value carries twice over (its step's run and the replicate it starts from).
    let mut one_run: BTreeMap<String, f64> = BTreeMap::new();
    for obs in base
        .keys()
        .map(|k| k.1.clone())
        .collect::<std::collections::BTreeSet<_>>()
    {
        let mine: Vec<&(String, String)> = base.keys().filter(|k| k.1 == obs).collect();
        one_run.insert(
            obs,
            replica_scatter(&mine, &base_replicas, &replicate_replicas).0,
        );
    }
    let mut columns: Vec<(Candidate, Values)> = Vec::new();
    let mut kept_batch = BTreeMap::new();
    let mut calibrated = calibrated;
    let ncal = calibrated.len();
    // A candidate whose step gave no value at all (every run failed, or the step moved every
    // run out of the range the cuts are compared along) is left out like one that lacks a
    // cut, below; a calibrated parameter's is an error (the recalibration needs it).
    let mut no_value: BTreeMap<String, String> = BTreeMap::new();
    for (k, c) in calibrated
        .iter_mut()
        .chain(cat.candidates.iter_mut())
        .enumerate()
    {
        match run.lever_with_signal(c, &replicate, &one_run, points) {
            Ok((v, kept)) => {
                kept_batch.insert(c.id.clone(), kept);
                columns.push((c.clone(), v));
            }
            Err(e) if k < ncal || crate::run::interrupted() => return Err(e),
            Err(e) => {
                no_value.insert(c.id.clone(), e);
                columns.push((c.clone(), Values::new()));
            }
        }
    }
    // A candidate whose batch lacks a whole cut (a run that failed) is left out of the
    // catalogue rather than the cut out of the comparison.
    let cuts_of = |v: &Values| -> std::collections::BTreeSet<String> {
        v.keys().map(|k| k.0.clone()).collect()
    };
    let base_cuts = cuts_of(&base);
    let mut dropped = Vec::new();
    let mut k = ncal;
    while k < columns.len() {
        let missing: Vec<String> = base_cuts
            .difference(&cuts_of(&columns[k].1))
            .cloned()
            .collect();
        if missing.is_empty() {
            k += 1;
            continue;
        }
        let (c, _) = columns.remove(k);
        cat.candidates.remove(k - ncal);
        let why = if let Some(e) = no_value.get(&c.id) {
            format!("its finite-difference {e}")
        } else {
            format!(
                "its finite-difference batch failed at cut(s) {} (see {})",
                missing.join(", "),
                // The batch kept for its column (a retake may have followed it).
                run.batches
                    .iter()
                    .rev()
                    .find(|b| kept_batch.get(&c.id) == Some(&b.variant))
                    .map_or(String::new(), |b| b.dir.clone())
            )
        };
        run.notes.push(format!("{} left out: {why}", c.id));
        dropped.push((c.id.clone(), why));
    }
    cat.not_applicable.extend(dropped);
    // The rows every batch has.
    let keys: Vec<(String, String)> = base
        .keys()
        .filter(|k| {
            replicate.contains_key(*k)
                && resolution.contains_key(*k)
                && columns.iter().all(|(_, v)| v.contains_key(*k))
        })
        .cloned()
        .collect();
    let left = base.len() - keys.len();
    if left > 0 {
        run.notes.push(format!(
            "{left} compared value(s) left out: some batch lacks them (a failed run, or an observable a run did not give)"
        ));
    }
    if keys.is_empty() {
        return Err("no value is compared in every batch (see the notes)".into());
    }
    let pair_of = |k: &(String, String)| {
        base_pairs
            .iter()
            .find(|p| p.cut == k.0 && p.observable == k.1)
            .expect("base pair")
    };
    // Noise: the measurement's (stated, replicates, trend scatter) and the simulation's.
    let pairs: Vec<Pair> = keys.iter().map(|k| pair_of(k).clone()).collect();
    if let Some(note) = scale_note(&pairs, scenario.workpiece.width) {
        run.notes.push(note);
    }
    // Located along the depth of cut (µm) where every cut states one, else the raw condition.
    let by_depth = o.vary.is_empty()
        && set
            .cuts
            .iter()
            .all(|c| c.conditions.contains_key("depth_of_cut"));
    let axis = if by_depth {
        "depth of cut"
    } else {
        // Along a measured observable (`--along`) by its name, in its unit.
        o.along.as_deref().unwrap_or("condition")
    };
    let located = compare::locate_along(&pairs, 0.05, axis);
    let mut noise = Vec::new();
    for s in &located.observables {
        // One run's scatter, pooled over the base's and the replicate's replicas of each value
        // (2·replicates runs of one mean each), then that of a mean of `replicates` runs.
        let mine: Vec<&(String, String)> = keys.iter().filter(|k| k.1 == s.observable).collect();
        let (sim, sim_dof) = replica_scatter(&mine, &base_replicas, &replicate_replicas);
        let e: Vec<f64> = keys
            .iter()
            .filter(|k| k.1 == s.observable)
            .map(|k| base[k] - resolution[k])
            .collect();
        let difference = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
        let disc = discretisation_error(difference, sim / (reps as f64).sqrt());
        // The recording is one realisation of a chaotic process too: where its noise is an
        // instrument's (stated) or unknown, its own scatter is the runs' (one run's).
        let process = match s.noise_source {
            NoiseSource::Stated | NoiseSource::Unknown => sim,
            NoiseSource::Replicates | NoiseSource::TrendScatter => 0.0,
        };
        noise.push(Noise {
            observable: s.observable.clone(),
            measurement: s.noise,
            source: s.noise_source,
            simulation: sim / (reps as f64).sqrt(),
            replicates: reps,
            simulation_dof: sim_dof,
            process,
            discretisation: disc,
            discretisation_difference: difference,
        });
    }
    let mut rows = Vec::new();
    // The ranking's noise per value: the discretisation's part mostly a discrepancy of known
    // shape (`DISCRETISATION_SHAPE_NOISE`).
    let mut rank_sigma = Vec::new();
    // Per row, the noise that is its cut's own and the noise it shares with its replicates
    // (the same runs): the simulation's scatter and the discretisation's error.
    let (mut own, mut shared, mut rank_shared) = (Vec::new(), Vec::new(), Vec::new());
    for k in &keys {
        let p = pair_of(k);
        let n = noise.iter().find(|n| n.observable == k.1).expect("noise");
        let meas = match (n.source, p.stated_sigma) {
            (NoiseSource::Stated, Some(s)) => s,
            (NoiseSource::Unknown, _) => 0.0,
            _ => n.measurement,
        };
        let quadrature = |disc: f64| {
            let s = (meas * meas + n.chaos() * n.chaos() + disc * disc).sqrt();
            if s.is_nan() || s <= 0.0 {
                0.01 * p.measured.abs().max(1e-300)
            } else {
                s
            }
        };
        let sigma = quadrature(n.discretisation);
        rank_sigma.push(quadrature(DISCRETISATION_SHAPE_NOISE * n.discretisation));
        own.push(meas.hypot(n.process));
        shared.push(n.simulation.hypot(n.discretisation));
        rank_shared.push(
            n.simulation
                .hypot(DISCRETISATION_SHAPE_NOISE * n.discretisation),
        );
        rows.push(Row {
            cut: k.0.clone(),
            observable: k.1.clone(),
            condition: p.condition,
            measured: p.measured,
            sigma,
            base: p.simulated,
            fitted: None,
            held_out: None,
            held_out_recalibrated: None,
            held_out_simulated: false,
        });
    }
    for n in &noise {
        if n.source == NoiseSource::Unknown {
            run.notes.push(format!(
                "{}: the set gives no measurement noise (no stated uncertainty, no replicates, \
                 too few cuts for a trend scatter); it is judged against the simulation's own \
                 scatter ({:.3e}) only, so its significance says little about the measurement",
                n.observable, n.simulation
            ));
        }
    }
    // Replicate cuts share one simulated value: each group of them is compared through its
    // weighted mean, once (`pooling`), in the refit's noise and in the ranking's.
    let members: Vec<pooling::Member> = keys
        .iter()
        .map(|k| {
            let p = pair_of(k);
            pooling::Member {
                observable: &p.observable,
                conditions: &p.group,
                condition: p.condition,
            }
        })
        .collect();
    let sigmas: Vec<f64> = rows.iter().map(|r| r.sigma).collect();
    let pool = Pooling::new(&members, &own, &shared, &sigmas);
    let rank_pool = Pooling::new(&members, &own, &rank_shared, &rank_sigma);
    let replicated = pool.len() - pool.values();
    if replicated > 0 {
        run.notes.push(format!(
            "{} compared values are replicates of others (the same conditions cut again, \
             compared with the same runs): each group of them is weighed once, through its \
             weighted mean, so that the runs' scatter and the discretisation's error they \
             share count once; {} independent values",
            replicated,
            pool.values()
        ));
    }
    // The linear problem: residuals and standardised columns per unit θ. A simulation lever's
    // column starts from the replicate (so that its scatter is not shared with the residual,
    // which starts from the base run); a chain lever's from the base (the same runs).
    let nrow = rows.len();
    let r = pool.standardised(|i| rows[i].measured - rows[i].base);
    let column = |c: &Candidate, v: &Values, pool: &Pooling| -> DVector<f64> {
        pool.standardised_per(
            |i| {
                let k = &keys[i];
                let origin = if c.on_chain() { base[k] } else { replicate[k] };
                v[k] - origin
            },
            c.step,
        )
    };
    let matrix = |cols: Vec<DVector<f64>>| {
        if cols.is_empty() {
            DMatrix::zeros(nrow, 0)
        } else {
            DMatrix::from_columns(&cols)
        }
    };
    let cal_m = matrix(
        columns[..ncal]
            .iter()
            .map(|(c, v)| column(c, v, &pool))
            .collect(),
    );
    let cand_m = matrix(
        columns[ncal..]
            .iter()
            .map(|(c, v)| column(c, v, &pool))
            .collect(),
    );
    // The ranking's problem: standardised by the ranking's noise, the discretisation's
    // directions (one per observable) beside the calibrated columns.
    let disc_cols: Vec<DVector<f64>> = if o.resolution_check {
        noise
            .iter()
            .map(|n| {
                rank_pool.standardised(|i| {
                    let k = &keys[i];
                    if k.1 == n.observable {
                        resolution[k] - base[k]
                    } else {
                        0.0
                    }
                })
            })
            .filter(|c| c.norm() > 0.0)
            .collect()
    } else {
        Vec::new()
    };
    let disc_m = matrix(disc_cols.clone());
    if disc_m.ncols() > 0 {
        run.notes.push(format!(
            "the ranking takes the resolution check's difference as a discrepancy of known \
             shape: per observable ({}) its vector over the cuts with a free amplitude, \
             projected out like a calibrated parameter, and {:.0} % of it as independent \
             noise; the refit's and the errors' noise holds all of it",
            disc_m.ncols(),
            100.0 * DISCRETISATION_SHAPE_NOISE
        ));
    }
    let rank_cal = matrix(
        columns[..ncal]
            .iter()
            .map(|(c, v)| column(c, v, &rank_pool))
            .chain(disc_cols)
            .collect(),
    );
    let rank_cand = matrix(
        columns[ncal..]
            .iter()
            .map(|(c, v)| column(c, v, &rank_pool))
            .collect(),
    );
    let rank_r = rank_pool.standardised(|i| rows[i].measured - rows[i].base);
    // The noise level's degrees of freedom (Welch-Satterthwaite over its parts: a stated
    // uncertainty is known, the trend or replicate scatter has the dof locate gave it, and
    // the runs' scatter and the discretisation error have one per independent compared
    // value); the smallest over the observables (conservative: a statistic drawing on several
    // has at least as many).
    let dof_with = |disc_share: f64| {
        noise
            .iter()
            .map(|n| {
                let (rows_of, values_of) = rank_pool.rows_and_values(|i| keys[i].1 == n.observable);
                let m = rows_of.max(1) as f64;
                let meas_dof = match n.source {
                    NoiseSource::Stated => f64::INFINITY,
                    NoiseSource::Unknown => f64::INFINITY,
                    // The pooled scatter within the groups of replicates.
                    NoiseSource::Replicates => ((rows_of - values_of) as f64).max(1.0),
                    NoiseSource::TrendScatter => (m - 2.0).max(1.0),
                };
                let meas = if n.source == NoiseSource::Unknown {
                    0.0
                } else {
                    n.measurement
                };
                let parts = [
                    (meas, meas_dof),
                    (n.chaos(), n.simulation_dof.max(1.0)),
                    (disc_share * n.discretisation, values_of.max(1) as f64),
                ];
                let total: f64 = parts.iter().map(|(s, _)| s * s).sum();
                let denom: f64 = parts
                    .iter()
                    .filter(|(_, d)| d.is_finite())
                    .map(|(s, d)| s.powi(4) / d)
                    .sum();
                if denom > 0.0 {
                    total * total / denom
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    let noise_dof = dof_with(1.0);
    let non_negative: Vec<bool> = cat.candidates.iter().map(|c| c.bounds.0 >= 0.0).collect();
    // The problem in the refit's noise (for the extra cuts' search) and the ranking's.
    let problem = Problem {
        r: r.clone(),
        calibrated: cal_m.clone(),
        candidates: cand_m.clone(),
        non_negative: non_negative.clone(),
        noise_dof,
        values: pool.values(),
    };
    let ranked = Problem {
        r: rank_r,
        calibrated: rank_cal,
        candidates: rank_cand,
        non_negative,
        noise_dof: dof_with(DISCRETISATION_SHAPE_NOISE),
        values: rank_pool.values(),
    };
    let mut ranking: Ranking = rank::rank(&ranked);
    // A lever whose effect saturated between its two steps shows no more beyond them than the
    // linear signature says, and one whose change grew faster than its step shows less below
    // the kept step than its secant says: its smallest detectable θ from the two steps'
    // changes.
    for s in &mut ranking.scores {
        let id = &cat.candidates[s.index].id;
        if let Some(sat) = run.saturated.get(id) {
            s.detectable = rank::detectable_saturating(s.detectable, sat);
        } else if let Some(two) = run.grown.get(id) {
            s.detectable = rank::detectable_grown(s.detectable, two);
        }
    }
    let mut margins = ranking_margins(&ranking, &cat.candidates);
    for s in &ranking.scores {
        // The signature is per unit θ: measured at the lever's step, as the report shows it.
        if s.signature * cat.candidates[s.index].step.abs() < 0.5 {
            run.notes.push(format!(
                "{}: hardly any signature on these conditions (|s| = {:.2} noise levels per \
                 step after recalibration): the set cannot show it",
                cat.candidates[s.index].id,
                s.signature * cat.candidates[s.index].step.abs()
            ));
        }
    }
    // Candidates the conditions show (at least one noise level per step before projection)
    // but cannot tell from the recalibration: most of their signature is its.
    let aliased: Vec<String> = ranking
        .scores
        .iter()
        .filter(|s| {
            let step = cat.candidates[s.index].step.abs();
            let raw = ranked.candidates.column(s.index).norm();
            s.signature_left < rank::ALIASED && raw * step >= 1.0
        })
        .map(|s| {
            format!(
                "{} ({:.0} % left)",
                cat.candidates[s.index].id,
                100.0 * s.signature_left
            )
        })
        .collect();
    if !aliased.is_empty() {
        run.notes.push(format!(
            "{}: on these conditions most of the signature is what recalibrating {} (and the \
             discretisation's shape) does (under {:.0} % of it left once that is projected out): \
             these cuts cannot tell them from a recalibration, whatever the verdict; cuts over a \
             wider range of the conditions they depend on would",
            aliased.join(", "),
            if calibrated.is_empty() {
                "nothing".to_string()
            } else {
                calibrated
                    .iter()
                    .map(|c| c.id.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
            100.0 * rank::ALIASED
        ));
    }
    // "Nothing missing" is only as strong as the cuts: say what they would have shown.
    if ranking.verdict == Verdict::NothingMissing {
        let shown: Vec<String> = ranking
            .scores
            .iter()
            .map(|s| {
                let c = &cat.candidates[s.index];
                match (s.detectable.is_finite(), run.saturated.get(&c.id)) {
                    (true, _) => format!("{} |θ| ≥ {:.2e} {}", c.id, s.detectable, c.unit),
                    (false, Some(sat)) => format!(
                        "{} not up to {:.2e} {} (its effect saturates)",
                        c.id, sat.larger, c.unit
                    ),
                    (false, None) => format!("{} not at all", c.id),
                }
            })
            .collect();
        run.notes.push(format!(
            "nothing missing holds for what these cuts can show: with 80 % power at the \
             ranking's level (linearised, the recalibration and the discretisation's shape \
             projected out; where a lever's change at its two steps was not in proportion to \
             them, from both) they would show {}; anything smaller may be there",
            shown.join(", ")
        ));
    }
    // The levers to refit: the calibrated ones and the verdict's mechanisms. The fit is
    // confirmed by a run; with one mechanism, what that run leaves is tested for a second.
    let mut verdict = ranking.verdict.clone();
    let mut winners: Vec<usize> = match &verdict {
        Verdict::Explained { candidates } => candidates.clone(),
        Verdict::Ambiguous { a, .. } => vec![*a],
        _ => Vec::new(),
    };
    let origin: Vec<(f64, f64)> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (r.base, pool.scale(i)))
        .collect();
    let emulated = |rows_idx: &[usize], theta: &[f64], jm: &DMatrix<f64>| -> Vec<f64> {
        let t = DVector::from_column_slice(theta);
        let d = jm * t;
        rows_idx
            .iter()
            .map(|&i| origin[i].0 + d[i] * origin[i].1)
            .collect()
    };
    let all: Vec<usize> = (0..nrow).collect();
    let mut second_stage = true;
    let mut first_left_over: Option<Remainder> = None;
    let mut dropped: Option<usize> = None;
    let (full, fit_levers, j, bounds, steps, train_emulated, training_after) = loop {
        let fit_levers: Vec<&Candidate> = calibrated
            .iter()
            .chain(winners.iter().map(|&i| &cat.candidates[i]))
            .collect();
        let mut j = rank::with_columns(&cal_m, &cand_m, &winners);
        let bounds: Vec<Bounds> = fit_levers
            .iter()
            .map(|c| Bounds {
                lo: c.bounds.0,
                hi: c.bounds.1,
            })
            .collect();
        let steps: Vec<f64> = fit_levers.iter().map(|c| c.step.abs()).collect();
        let mut full: Fit = refit::fit(&j, &r, pool.values(), &bounds, &steps);
        let mut train_emulated = emulated(&all, &full.theta, &j);
        // Confirm the fit by simulation.
        let (overrides, fit_set) = combined(&fit_levers, &full.theta, set);
        let mut training_after = None;
        if run.made + reps * points <= o.runs.budget && !fit_levers.is_empty() {
            let tag = format!("fit-{}", winners.len());
            // A confirming run that fails (an unstable run at the fitted parameters) leaves the
            // emulator's figures, said so; the diagnosis goes on.
            let v = run
                .batch_or_note(&tag, &overrides, &fit_set, |e| {
                    format!(
                        "the confirming run at the fit failed ({e}): the training errors after \
                         are the emulator's"
                    )
                })?
                .unwrap_or_default();
            for (row, k) in rows.iter_mut().zip(&keys) {
                row.fitted = v.get(k).copied();
            }
            if !v.is_empty() {
                training_after = Some(errors(rows.iter().filter_map(|r| r.fitted.map(|f| (r, f)))));
            }
            // Secant (Broyden 1965, Math. Comp. 19, 577) updates of the emulator with what the
            // latest confirming run showed, each followed by a refit and its own confirming run,
            // kept while they fit better (the finite-difference step and the fitted strength
            // differ, and the mechanisms are not linear): a quasi-Newton iteration on the
            // simulations themselves, `SECANT_REFITS` at most, stopped once a refit moves no
            // parameter by `SECANT_SETTLED` of its interval.
            let mut confirmed: Option<Vec<f64>> = rows.iter().map(|r| r.fitted).collect();
            let measured: Vec<f64> = rows.iter().map(|r| r.measured).collect();
            let chi =
                |y: &[f64]| -> f64 { pool.standardised(|i| measured[i] - y[i]).norm_squared() };
            for round in 0..SECANT_REFITS {
                let Some(y1) = confirmed.take() else { break };
                if run.made + reps * points > o.runs.budget {
                    break;
                }
                let dth = DVector::from_iterator(
                    steps.len(),
                    full.theta.iter().zip(&steps).map(|(t, s)| t / s),
                );
                let nn = dth.norm_squared();
                if nn <= 0.0 {
                    break;
                }
                let mut js = j.clone();
                for (k, st) in steps.iter().enumerate() {
                    js.column_mut(k).scale_mut(*st);
                }
                let dy = pool.standardised(|i| y1[i] - rows[i].base);
                let js2 = &js + (&dy - &js * &dth) * dth.transpose() / nn;
                let mut j2 = js2.clone();
                for (k, st) in steps.iter().enumerate() {
                    j2.column_mut(k).scale_mut(1.0 / st);
                }
                let f2 = refit::fit(&j2, &r, pool.values(), &bounds, &steps);
                let (ov2, set2) = combined(&fit_levers, &f2.theta, set);
                let tag = if round == 0 {
                    format!("fit-{}-secant", winners.len())
                } else {
                    format!("fit-{}-secant-{}", winners.len(), round + 1)
                };
                let Some(v2) = run.batch_or_note(&tag, &ov2, &set2, |e| {
                    format!(
                        "secant refit {} ({}) failed to run ({e}); the fit before it is kept",
                        round + 1,
                        ov2.join(" ")
                    )
                })?
                else {
                    break;
                };
                let y2: Option<Vec<f64>> = keys.iter().map(|k| v2.get(k).copied()).collect();
                let Some(y2) = y2.filter(|y2| chi(y2) < chi(&y1)) else {
                    run.notes.push(format!(
                        "secant refit {} ({}) did not fit better than the fit before it, which \
                         is kept",
                        round + 1,
                        ov2.join(" ")
                    ));
                    break;
                };
                for (row, v) in rows.iter_mut().zip(&y2) {
                    row.fitted = Some(*v);
                }
                training_after = Some(errors(rows.iter().filter_map(|r| r.fitted.map(|f| (r, f)))));
                train_emulated = emulated(&all, &f2.theta, &j2);
                let settled = settled(&full, &f2);
                full = f2;
                j = j2;
                if settled {
                    break;
                }
                confirmed = Some(y2);
            }
        } else if !fit_levers.is_empty() {
            run.notes.push(
                "the budget left no runs to confirm the fit: the training errors after are the \
                 emulator's"
                    .into(),
            );
        }
        // So must the first: a mechanism whose score stood out but whose refit, confirmed by
        // a run, puts "absent" (0) inside its 95 % interval (a Wald test on the refit) is not
        // named. What is left is judged as if no candidate were significant: the misfit after
        // recalibration alone decides between nothing missing and not in the catalogue. (A
        // fit on a bound has no interval and stands.)
        if winners.len() == 1 && second_stage && matches!(verdict, Verdict::Explained { .. }) {
            let k = fit_levers.len() - 1;
            let (t, h) = (full.theta[k], full.half_width[k]);
            margins.extend(wald_margin(&cat.candidates[winners[0]].id, t, h));
            if !borne_out(t, h) {
                let a = winners.pop().expect("one winner");
                dropped = Some(a);
                run.notes.push(format!(
                    "{} scored, but its refit does not bear it out ({} = {t:.3e} ± {h:.2e}, \
                     95 %, takes in its stated value): not named",
                    cat.candidates[a].id, cat.candidates[a].id
                ));
                verdict = unnamed(&ranking, a);
                continue;
            }
        }
        // A second mechanism must be borne out by its refit: its parameter distinct from
        // "absent" (0) by its 95 % interval (a Wald test on the refit); if not, it is dropped
        // and the one-mechanism fit (its batches are cached) stands.
        if winners.len() == 2 && !second_stage {
            let k = fit_levers.len() - 1;
            let (t, h) = (full.theta[k], full.half_width[k]);
            margins.extend(wald_margin(&cat.candidates[winners[1]].id, t, h));
            // Unlike the first, a second mechanism on a bound (no interval) is dropped too.
            if !(h.is_finite() && borne_out(t, h)) {
                let b = winners.pop().expect("two winners");
                run.notes.push(format!(
                    "a second mechanism, {}, scored on what the first's refit left, but its own \
                     refit does not bear it out ({} = {t:.3e} ± {h:.2e}): dropped",
                    cat.candidates[b].id, cat.candidates[b].id
                ));
                verdict = Verdict::Explained {
                    candidates: winners.clone(),
                };
                // The first alone must still take most of the misfit (Table 1's strain
                // hardening was named on 2026-12-24 without this check once friction, tried
                // second, was dropped).
                if let Some(l) = first_left_over.take() {
                    let id = cat.candidates[l.first].id.clone();
                    l.judge(&id, &mut verdict, &mut margins, &mut run.notes);
                }
                continue;
            }
        }
        // A second mechanism, or a remainder the catalogue does not take.
        if second_stage && winners.len() == 1 && training_after.is_some() {
            second_stage = false;
            let a = winners[0];
            // In the ranking's noise, the discretisation's directions projected out.
            let r2 = rank_pool
                // A cut the confirming run gave no value for (outside its range along the
                // compared axis, say) by the emulator's prediction at the fit, not the base's.
                .standardised(|i| rows[i].measured - rows[i].fitted.unwrap_or(train_emulated[i]));
            let left = rank::project_out(&disc_m, &r2).norm_squared();
            let dof = rank_pool
                .values()
                .saturating_sub(fit_levers.len() + disc_m.ncols());
            if rank::chi2_p(left, dof, ranked.noise_dof) < rank::ALPHA {
                let p2 = Problem {
                    r: r2,
                    ..ranked.clone()
                };
                let left_over = Remainder {
                    first: a,
                    share: 1.0 - left / ranking.chi2_recalibrated.max(1e-300),
                    note: format!(
                        "after the refit a misfit more than the noise is left (χ² = {left:.1} on \
                         {dof} degrees of freedom) that no second candidate takes"
                    ),
                };
                if let Some(b) = rank::second_mechanism(&p2, a) {
                    if matches!(verdict, Verdict::Explained { .. }) {
                        winners.push(b.index);
                        verdict = Verdict::Explained {
                            candidates: winners.clone(),
                        };
                        // Judged by the same rule below if the second is not borne out.
                        first_left_over = Some(left_over);
                        continue;
                    }
                }
                left_over.judge(
                    &cat.candidates[a].id,
                    &mut verdict,
                    &mut margins,
                    &mut run.notes,
                );
            }
        }
        break (
            full,
            fit_levers,
            j,
            bounds,
            steps,
            train_emulated,
            training_after,
        );
    };
    // Held out: each condition's cuts in turn, the fit made without them.
    let vary_mode = !o.vary.is_empty();
    let gs = groups(set, vary_mode);
    let mut held_any = false;
    let mut held_sim = true;
    if gs.len() >= 3 {
        for g in &gs {
            let train: Vec<usize> = (0..nrow).filter(|&i| !g.contains(&rows[i].cut)).collect();
            let test: Vec<usize> = (0..nrow).filter(|&i| g.contains(&rows[i].cut)).collect();
            if test.is_empty() || pool.values_in(&train) <= bounds.len() {
                continue;
            }
            let sub = |m: &DMatrix<f64>| {
                DMatrix::from_fn(train.len(), m.ncols(), |a, b| m[(train[a], b)])
            };
            let rt = DVector::from_fn(train.len(), |a, _| r[train[a]]);
            let train_values = pool.values_in(&train);
            let f = refit::fit(&sub(&j), &rt, train_values, &bounds, &steps);
            let pred = emulated(&test, &f.theta, &j);
            // Recalibration alone, for comparison.
            let cal_bounds = &bounds[..ncal];
            let fc = refit::fit(&sub(&cal_m), &rt, train_values, cal_bounds, &steps[..ncal]);
            let pred_cal = emulated(&test, &fc.theta, &cal_m);
            for (a, &i) in test.iter().enumerate() {
                rows[i].held_out = Some(pred[a]);
                rows[i].held_out_recalibrated = Some(pred_cal[a]);
            }
            held_any = true;
            // Confirm by a run at the held-out condition where the budget allows.
            let group_points = 1;
            if !vary_mode
                && run.made + reps * group_points <= o.runs.budget
                && !fit_levers.is_empty()
            {
                let mut subset = set.clone();
                subset.cuts.retain(|c| g.contains(&c.id));
                let (ov, subset) = combined(&fit_levers, &f.theta, &subset);
                let tag = format!("heldout-{}", g[0]);
                // A held-out run that fails keeps the emulator's prediction, said so.
                let v = run
                    .batch_or_note(&tag, &ov, &subset, |e| {
                        format!(
                            "the held-out run {tag} failed ({e}): its prediction is the \
                             emulator's"
                        )
                    })?
                    .unwrap_or_default();
                for &i in &test {
                    if let Some(x) = v.get(&keys[i]) {
                        rows[i].held_out = Some(*x);
                        rows[i].held_out_simulated = true;
                    } else {
                        held_sim = false;
                    }
                }
            } else {
                held_sim = false;
            }
        }
    } else {
        run.notes.push(format!(
            "{} condition(s): too few to hold one out and fit the rest (three or more needed)",
            gs.len()
        ));
    }
    // Ambiguous: the extra cut that would tell the two apart, found by simulating it.
    let deciding_cuts = match &verdict {
        Verdict::Ambiguous { a, b, .. } => super::deciding_cut::search(
            &mut run,
            &problem,
            (*a, *b),
            &calibrated,
            &cat.candidates,
            &rows,
            2.0 * scenario.workpiece.spacing,
        )?,
        _ => Vec::new(),
    };
    let training_before = errors(rows.iter().map(|r| (r, r.base)));
    let training_after_emulated = errors(rows.iter().zip(&train_emulated).map(|(r, v)| (r, *v)));
    let held = |f: &dyn Fn(&Row) -> Option<f64>| {
        held_any.then(|| errors(rows.iter().filter_map(|r| f(r).map(|v| (r, v)))))
    };
    let held_out_before = held(&|r: &Row| r.held_out.map(|_| r.base));
    let held_out_after = held(&|r: &Row| r.held_out);
    let held_out_recalibrated = held(&|r: &Row| r.held_out_recalibrated);
    let fitted: Vec<Fitted> = fit_levers
        .iter()
        .zip(full.theta.iter().zip(&full.half_width))
        .map(|(c, (t, h))| Fitted {
            id: c.id.clone(),
            parameter: c.parameter.clone(),
            unit: c.unit.clone(),
            theta: *t,
            half_width_95: *h,
            overrides: if c.on_chain() {
                vec![format!("chain: dynamometer 1/f_n + {t:e} s")]
            } else {
                c.overrides(*t)
            },
        })
        .collect();
    run.notes
        .extend(sub_spacing_notes(&fitted, scenario.workpiece.spacing));
    let name = |i: usize| cat.candidates[i].id.clone();
    let verdict_ids: Vec<String> = match &verdict {
        Verdict::Explained { candidates } => candidates.iter().map(|&i| name(i)).collect(),
        Verdict::Ambiguous { a, b, .. } => vec![name(*a), name(*b)],
        Verdict::NotInCatalogue { .. } => vec!["not-in-catalogue".into()],
        Verdict::NothingMissing => vec!["nothing-missing".into()],
        Verdict::Undetermined => vec!["undetermined".into()],
    };
    let mut sentence = sentence(&ranking, &verdict, &cat.candidates, &fitted, dropped);
    if matches!(verdict, Verdict::Ambiguous { .. }) {
        sentence += &deciding_sentence(&deciding_cuts);
    }
    Ok(Diagnosis {
        set: set.manifest.name.clone(),
        scenario: o.scenario.clone(),
        located: located.sentence.clone(),
        noise,
        rows,
        calibrated,
        ranked: ranking
            .scores
            .iter()
            .map(|s| scored(&cat.candidates, &run, s))
            .collect(),
        second: ranking
            .second
            .iter()
            .map(|s| scored(&cat.candidates, &run, s))
            .collect(),
        not_applicable: cat.not_applicable.clone(),
        chi2_base: ranking.chi2_base,
        chi2_recalibrated: ranking.chi2_recalibrated,
        dof_recalibrated: ranking.dof_recalibrated,
        p_recalibrated: ranking.p_recalibrated,
        noise_dof: ranked.noise_dof,
        verdict: verdict.clone(),
        verdict_ids,
        sentence,
        fitted,
        fit_converged: full.converged,
        training_before,
        training_after,
        training_after_emulated,
        held_out_before,
        held_out_recalibrated,
        held_out_after,
        held_out_simulated: held_any && held_sim,
        deciding_cuts,
        runs: run.batches,
        runs_made: run.made,
        notes: run.notes,
        margins,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The numbers the ranking decided on, against their levels: the best candidate's score test,
/// the misfit after recalibration, and where a mechanism is named, its lead over the next
/// significant one.
fn ranking_margins(k: &Ranking, c: &[Candidate]) -> Vec<Margin> {
    let mut m = Vec::new();
    if let Some(best) = k.scores.first() {
        m.push(Margin::p_value(
            format!(
                "the best candidate, {}, is significant (its score test, Bonferroni)",
                c[best.index].id
            ),
            best.p_adjusted,
            rank::PATH_ALPHA,
        ));
        if matches!(k.verdict, Verdict::Explained { .. }) {
            if let Some(s) = k.scores.iter().skip(1).find(|s| rank::significant(s)) {
                m.push(Margin::above(
                    format!(
                        "{} leads {} decisively (the difference of their scores)",
                        c[best.index].id, c[s.index].id
                    ),
                    best.score - s.score,
                    rank::DECISIVE,
                ));
            }
        }
    }
    if k.dof_recalibrated > 0 {
        m.push(Margin::p_value(
            "the misfit after recalibration is beyond the noise",
            k.p_recalibrated,
            rank::PATH_ALPHA,
        ));
    }
    m
}

/// A refit's Wald test as a margin: |θ| over its 95 % half-width against 1 (none without an
/// interval).
fn wald_margin(id: &str, theta: f64, half_width_95: f64) -> Option<Margin> {
    (half_width_95.is_finite() && half_width_95 > 0.0).then(|| {
        Margin::above(
            format!("the refit bears {id} out (|θ| over its 95 % half-width)"),
            theta.abs() / half_width_95,
            1.0,
        )
    })
}

/// What the extra cuts tried say: the one to measure, or that none would decide.
fn deciding_sentence(tried: &[super::deciding_cut::Proposal]) -> String {
    match tried.first() {
        None => "; no extra cut could be tried to decide (see the notes).".into(),
        // Two noise levels between the rivals' predictions (divergence 4) is the least that
        // decides.
        Some(p) if p.divergence >= 4.0 => format!(
            "; a cut at {} = {:.3e} {} would decide: there the two, each fitted to these cuts, \
             predict values {:.1} noise levels apart (their |cos| with it: {:.3}).",
            p.condition,
            p.value,
            p.unit,
            p.divergence.sqrt(),
            p.parallel_after
        ),
        Some(p) => format!(
            "; none of the {} extra cuts tried decides: the best, {} = {:.3e} {}, separates \
             their predictions by only {:.1} noise levels (2 needed).",
            tried.len(),
            p.condition,
            p.value,
            p.unit,
            p.divergence.sqrt()
        ),
    }
}

/// A refit bears a mechanism out where "absent" (θ = 0, its stated value) lies outside the
/// fitted strength's 95 % interval (a Wald test); a fit on a bound has no interval and stands.
fn borne_out(theta: f64, half_width_95: f64) -> bool {
    !half_width_95.is_finite() || theta.abs() > half_width_95
}

/// The verdict where the one mechanism the ranking named, `a`, is not borne out by its refit:
/// as if no candidate were significant, the misfit after recalibration decides.
fn unnamed(ranking: &Ranking, a: usize) -> Verdict {
    let best = ranking.scores.iter().find(|s| s.index == a);
    match rank::misfit_decides(ranking.p_recalibrated, best) {
        // The named one is the best even where its score was not kept.
        Verdict::NotInCatalogue { explained, .. } => Verdict::NotInCatalogue {
            best: Some(a),
            explained,
        },
        v => v,
    }
}

/// `dropped`: the candidate the ranking named alone whose refit did not bear it out.
fn sentence(
    k: &Ranking,
    verdict: &Verdict,
    c: &[Candidate],
    fitted: &[Fitted],
    dropped: Option<usize>,
) -> String {
    let of = |i: usize| {
        let s = k.scores.iter().find(|s| s.index == i);
        s.map_or(String::new(), |s| {
            format!(
                "score {:.1}, p = {:.2e} after Bonferroni, {:.0} % of the misfit left after recalibration",
                s.score,
                s.p_adjusted,
                100.0 * s.explained
            )
        })
    };
    let not_borne_out = |b: usize| {
        format!(
            "the one candidate that scored, {} ({}), is not borne out by its refit",
            c[b].name,
            of(b)
        )
    };
    let fit = |id: &str| {
        fitted
            .iter()
            .find(|f| f.id == id)
            .map_or(String::new(), |f| {
                if f.half_width_95.is_finite() {
                    format!(
                        "; fitted {} = {:.4e} ± {:.2e} {} (95 %)",
                        f.id, f.theta, f.half_width_95, f.unit
                    )
                } else {
                    format!(
                        "; fitted {} = {:.4e} {} (on a bound: no interval)",
                        f.id, f.theta, f.unit
                    )
                }
            })
    };
    match verdict {
        Verdict::Explained { candidates } if candidates.len() == 1 => {
            let a = candidates[0];
            format!(
                "{} explains the mismatch ({}){}.",
                c[a].name,
                of(a),
                fit(&c[a].id)
            )
        }
        Verdict::Explained { candidates } => format!(
            "two mechanisms are needed: {} ({}) and {}{}{}.",
            c[candidates[0]].name,
            of(candidates[0]),
            c[candidates[1]].name,
            fit(&c[candidates[0]].id),
            fit(&c[candidates[1]].id)
        ),
        Verdict::Ambiguous { a, b, parallel } => format!(
            "ambiguous between {} ({}) and {} ({}): on these conditions their signatures are \
             parallel to |cos| = {:.3}",
            c[*a].name,
            of(*a),
            c[*b].name,
            of(*b),
            parallel
        ),
        Verdict::NothingMissing => format!(
            "nothing missing: after recalibration the misfit is χ² = {:.1} on {} degrees of \
             freedom (p = {:.2}), and {}.",
            k.chi2_recalibrated,
            k.dof_recalibrated,
            k.p_recalibrated,
            dropped.map_or("no candidate is significant".to_string(), not_borne_out)
        ),
        Verdict::Undetermined => format!(
            "undetermined: the compared values leave no degree of freedom after recalibrating \
             {} parameter(s); more cuts (conditions) are needed before anything can be said.",
            fitted.len()
        ),
        Verdict::NotInCatalogue { best, explained } => {
            let best_score = best.and_then(|b| k.scores.iter().find(|s| s.index == b));
            let tail = match (best, best_score) {
                (Some(b), Some(_)) if dropped == Some(*b) => not_borne_out(*b),
                (Some(b), Some(s)) if s.p_adjusted >= rank::PATH_ALPHA => format!(
                    "no candidate is significant (the best, {}, has p = {:.2e} after Bonferroni)",
                    c[*b].name, s.p_adjusted
                ),
                (Some(b), _) => format!(
                    "the best candidate ({}) takes only {:.0} % of it",
                    c[*b].name,
                    100.0 * explained
                ),
                (None, _) => "no candidate applies".to_string(),
            };
            format!(
                "not in the catalogue: after recalibration the misfit is χ² = {:.1} on {} degrees \
                 of freedom (p = {:.2e}), and {tail}.",
                k.chi2_recalibrated, k.dof_recalibrated, k.p_recalibrated
            )
        }
    }
}

#[cfg(test)]
mod tests {

    /// A fitted edge radius under the particle spacing is noted as the resolution's, naming
    /// both lengths; one at or above the spacing, or another lever, is not.
    #[test]
    fn a_fitted_edge_radius_under_the_spacing_is_noted_as_the_resolutions() {
        let fit = |overrides: &[&str]| Fitted {
            id: "edge-radius".into(),
            parameter: "offset of tool.edge_radius".into(),
            unit: "m".into(),
            theta: 2.6e-7,
            half_width_95: 7.7e-8,
            overrides: overrides.iter().map(|o| o.to_string()).collect(),
        };
        let notes = sub_spacing_notes(
            &[
                fit(&["tool.edge_radius=3.2e-7"]),
                fit(&["tool.edge_radius=9e-7"]),
                fit(&["material.bilinear.yield_stress=7e7"]),
            ],
            0.8e-6,
        );
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].contains("320 nm") && notes[0].contains("800 nm"),
            "{}",
            notes[0]
        );
    }
    use super::*;

    /// verdict.json gives back every number bit for bit (the workbench and `diagnose bench`
    /// read earlier diagnoses from it): serde_json's default float parser can land one ulp
    /// away, as it did for a margin's p-value, 0.22845423637642864, in the planted friction
    /// case of tests/diagnose.rs.
    #[test]
    fn verdict_json_numbers_read_back_bit_for_bit() {
        let mut x = 0.22845423637642864_f64;
        let mut values = vec![
            x,
            0.18866828086028758,
            1.0 / 3.0,
            6.2602e-7,
            5e-324,
            f64::MAX,
        ];
        for _ in 0..2000 {
            x = (x * 3.7 + 0.123_456_789).fract() * 10f64.powi((x * 97.0) as i32 % 40 - 20);
            values.push(x);
        }
        for v in values {
            let back: f64 = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} read back as {back:e}");
        }
    }

    /// The growth of a step's change less the scatter: none where neither step shows any.
    #[test]
    fn a_steps_growth_is_its_change_less_the_scatter() {
        assert!((signal_growth(2.0_f64.sqrt(), 5.0_f64.sqrt()) - 2.0).abs() < 1e-12);
        assert_eq!(signal_growth(0.9, 0.95), 1.0);
        assert!(signal_growth(1.0, 1.5).is_infinite());
    }

    /// The share rule: a named mechanism whose refit takes under half the misfit becomes "not in
    /// the catalogue" with it as the best (Table 1's strain hardening, −16 %), one that takes
    /// more stays named with the remainder noted; both say so in a margin. A verdict that names
    /// nothing is left as it is.
    #[test]
    fn the_share_rule_unnames_a_mechanism_that_takes_under_half_the_misfit() {
        let judge = |share: f64, verdict: Verdict| {
            let (mut v, mut m, mut n) = (verdict, Vec::new(), Vec::new());
            Remainder {
                first: 3,
                share,
                note: "left".into(),
            }
            .judge("strain-hardening", &mut v, &mut m, &mut n);
            (v, m, n)
        };
        let named = || Verdict::Explained {
            candidates: vec![3],
        };
        let (v, m, n) = judge(-0.16, named());
        assert!(
            matches!(v, Verdict::NotInCatalogue { best: Some(3), explained } if explained == 0.0),
            "{v:?}"
        );
        assert_eq!(m.len(), 1);
        assert!(m[0].decision.starts_with("strain-hardening takes most"));
        assert!(n.is_empty());
        let (v, m, n) = judge(0.6, named());
        assert!(matches!(v, Verdict::Explained { .. }), "{v:?}");
        assert_eq!((m.len(), n.len()), (1, 1));
        let (v, m, _) = judge(0.1, Verdict::NothingMissing);
        assert!(
            matches!(v, Verdict::NothingMissing) && m.is_empty(),
            "{v:?}"
        );
    }

    /// The resolution check's difference between two chaotic runs with no discretisation error
    /// at all has an RMS of about √2 σ_sim; taken out, the error is about nil, where the whole
    /// RMS counted the scatter a second time. Seeded draws: the estimate's own scatter over
    /// six cuts is wide, so the check is on the mean over many sets and on the floor.
    #[test]
    fn the_discretisation_error_leaves_out_the_runs_scatter() {
        use rand::{rngs::StdRng, Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(7);
        let mut normal = || {
            // Box–Muller.
            let (u, v): (f64, f64) = (rng.gen::<f64>().max(1e-300), rng.gen());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let (sigma, delta, cuts, sets) = (1.0, 2.0, 6, 4000);
        let (mut whole, mut left) = (0.0, 0.0);
        for _ in 0..sets {
            let d2: f64 = (0..cuts)
                .map(|_| {
                    let d = delta + sigma * normal() - sigma * normal();
                    d * d
                })
                .sum::<f64>()
                / cuts as f64;
            whole += d2;
            left += discretisation_error(d2.sqrt(), sigma).powi(2);
        }
        let (whole, left) = (whole / sets as f64, left / sets as f64);
        // E[RMS²] = δ² + 2σ² = 6; the estimate of δ² = 4 (a little above it: the floor at 0).
        assert!((whole - 6.0).abs() < 0.15, "{whole}");
        assert!((left - 4.0).abs() < 0.2, "{left}");
        assert_eq!(discretisation_error(1.0, 1.0), 0.0, "floored at nil");
        assert_eq!(discretisation_error(3.0, 0.0), 3.0, "no scatter: the RMS");
    }

    fn values(v: &[(&str, f64)]) -> Values {
        v.iter()
            .map(|(c, x)| ((c.to_string(), "f".to_string()), *x))
            .collect()
    }

    #[test]
    fn a_mechanism_whose_refit_takes_in_absent_is_not_named() {
        assert!(borne_out(2.0e-7, 1.4e-7));
        assert!(borne_out(-2.0, 1.0));
        assert!(!borne_out(-0.69, 1.78));
        assert!(!borne_out(0.0, 0.0));
        assert!(
            borne_out(0.3, f64::INFINITY),
            "on a bound: no interval, it stands"
        );
        let mut k = Ranking {
            chi2_base: 20.0,
            chi2_recalibrated: 18.5,
            dof_recalibrated: 9,
            p_recalibrated: 0.13,
            scores: Vec::new(),
            second: Vec::new(),
            verdict: Verdict::Explained {
                candidates: vec![3],
            },
        };
        assert_eq!(unnamed(&k, 3), Verdict::NothingMissing);
        k.p_recalibrated = 0.01;
        assert_eq!(
            unnamed(&k, 3),
            Verdict::NotInCatalogue {
                best: Some(3),
                explained: 0.0
            }
        );
    }

    #[test]
    fn forces_a_thousand_times_the_runs_get_a_note_on_the_width_of_cut() {
        let pair = |m: f64, s: f64| Pair {
            cut: "c".into(),
            observable: "mean_cutting_force".into(),
            condition: 1.0,
            simulated: s,
            measured: m,
            stated_sigma: None,
            group: String::new(),
        };
        let note = scale_note(&[pair(0.8, 1.3e-3), pair(1.1, 1.6e-3)], Some(1.6e-6)).unwrap();
        assert!(
            note.contains("width_of_cut") && note.contains("0.0016 mm"),
            "{note}"
        );
        assert!(scale_note(&[pair(1.4e-3, 1.3e-3)], Some(1.6e-6)).is_none());
    }

    #[test]
    fn one_replica_each_gives_the_base_against_replicate_scatter() {
        let base = [values(&[("a", 1.0), ("b", 5.0)])];
        let rep = [values(&[("a", 3.0), ("b", 4.0)])];
        let keys: Vec<(String, String)> = base[0].keys().cloned().collect();
        let refs: Vec<&(String, String)> = keys.iter().collect();
        let (s, dof) = replica_scatter(&refs, &base, &rep);
        // Σ d² / 2n = (4 + 1) / 4.
        assert!((s * s - 1.25).abs() < 1e-12, "{s}");
        assert_eq!(dof, 2.0);
    }

    #[test]
    fn replicas_pool_their_variance_and_average_the_keys_all_have() {
        let base = [
            values(&[("a", 1.0), ("b", 10.0)]),
            values(&[("a", 2.0), ("b", 10.0)]),
        ];
        let rep = [
            values(&[("a", 3.0), ("b", 12.0)]),
            values(&[("a", 2.0), ("b", 8.0)]),
        ];
        let keys: Vec<(String, String)> = base[0].keys().cloned().collect();
        let refs: Vec<&(String, String)> = keys.iter().collect();
        let (s, dof) = replica_scatter(&refs, &base, &rep);
        // a: mean 2, ss 2; b: mean 10, ss 8; (2 + 8) / (3 + 3).
        assert!((s * s - 10.0 / 6.0).abs() < 1e-12, "{s}");
        assert_eq!(dof, 6.0);
        let mut partial = base.to_vec();
        partial[1].remove(&("b".to_string(), "f".to_string()));
        let m = mean_of(&partial);
        assert_eq!(m.len(), 1, "{m:?}");
        assert!((m[&("a".to_string(), "f".to_string())] - 1.5).abs() < 1e-12);
    }

    /// A step's change is measured in the scatter of a difference of two runs: one run's
    /// scatter 1 gives a difference's √2 (√2 / √2 = 1 at two replicas each).
    #[test]
    fn a_steps_signal_is_its_change_over_the_difference_scatter() {
        let rep = values(&[("a", 1.0), ("b", 2.0)]);
        let step = values(&[
            ("a", 1.0 + 3.0 * 2f64.sqrt()),
            ("b", 2.0 - 3.0 * 2f64.sqrt()),
        ]);
        let one_run: BTreeMap<String, f64> = [("f".to_string(), 1.0)].into();
        let z = step_signal(&step, &rep, &one_run, 1).unwrap();
        assert!((z - 3.0).abs() < 1e-12, "{z}");
        let z2 = step_signal(&step, &rep, &one_run, 2).unwrap();
        assert!((z2 - 3.0 * 2f64.sqrt()).abs() < 1e-12, "{z2}");
        // No scatter to measure by (deterministic runs): no verdict on the step.
        let none: BTreeMap<String, f64> = [("f".to_string(), 0.0)].into();
        assert_eq!(step_signal(&step, &rep, &none, 1), None);
    }

    /// A retaken step grows by `STEP_GROWTH` on its own side, stops at the bound, and is refused
    /// where the bound leaves no room.
    #[test]
    fn a_larger_step_grows_on_its_side_within_the_bounds() {
        assert_eq!(larger_step(0.1, (-0.2, 1.0)), Some(0.1 * STEP_GROWTH));
        assert_eq!(larger_step(0.5, (-0.2, 1.0)), Some(1.0));
        assert_eq!(larger_step(1.0, (-0.2, 1.0)), None);
        assert_eq!(larger_step(-1.0, (-5.0, 5.0)), Some(-STEP_GROWTH));
        assert_eq!(larger_step(-3.0, (-5.0, 5.0)), Some(-5.0));
        assert_eq!(
            larger_step(0.1, (0.0, f64::INFINITY)),
            Some(0.1 * STEP_GROWTH)
        );
    }

    /// A change that grows with the step is kept; one that stays put (friction past sticking)
    /// or falls is not; from pure scatter (z ≈ 1) any real growth counts.
    #[test]
    fn a_retaken_step_is_kept_only_where_its_change_grew() {
        let f = STEP_GROWTH;
        assert!(step_grew(2.0, 5.0, f));
        assert!(!step_grew(2.07, 2.0, f));
        assert!(!step_grew(2.0, 2.5, f));
        assert!(step_grew(1.01, 1.19, f));
        assert!(!step_grew(1.5, 0.9, f));
        // At a step √3 times larger (midway to a failed one) a linear change grows 3 times in
        // z² and √2 times is asked; a saturated one still fails.
        let mid = STEP_GROWTH.sqrt();
        assert!(step_grew(2.0, 2.8, mid));
        assert!(!step_grew(2.0, 2.2, mid));
        assert!(!step_grew(2.0, 2.0, mid));
        // The threshold at the factor STEP_GROWTH is STEP_GROWN itself.
        assert!(step_grew(2.0, (1.0 + STEP_GROWN * 3.0f64).sqrt() + 1e-9, f));
        assert!(!step_grew(
            2.0,
            (1.0 + STEP_GROWN * 3.0f64).sqrt() - 1e-6,
            f
        ));
    }

    /// After a failed larger step the next try is the geometric mean of the two, on the
    /// step's side; none between steps of opposite sides or too close.
    #[test]
    fn a_failed_step_is_retaken_midway() {
        let m = midway_step(1.0, STEP_GROWTH).unwrap();
        assert!((m - STEP_GROWTH.sqrt()).abs() < 1e-12, "{m}");
        let m = midway_step(-2.0, -8.0).unwrap();
        assert!((m + 4.0).abs() < 1e-12, "{m}");
        assert_eq!(midway_step(1.0, -3.0), None);
        assert_eq!(midway_step(1.0, 1.01), None);
    }
}
