//! `swarf diagnose bench`: the blinded benchmark of the diagnosis. Each case is a synthetic
//! recording set made by the generator (`synth`, apart from the diagnosis) from a truth at
//! another resolution than the diagnosis's, with nothing, one mechanism at one of two strengths,
//! two mechanisms, or an effect no candidate has planted, recorded through a chain other than
//! the nominal one (gain, offset, drift, noise) and, in some cases, a confounder (a larger
//! amplifier drift, an error of the stated cutting speed). The answer keys go to `OUT/keys`, a
//! folder the diagnosis is never given: it sees the set's manifest and the base scenario only.
//! After every case is diagnosed, the scorer reads the keys and the verdicts and writes
//! `OUT/bench.md` and `OUT/bench.json`.

mod stability;

use super::catalogue::Lever;
use super::diagnosis::{self, Diagnosis};
use super::synth::{self, Plan};
use crate::recording::set::RecordingSet;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a case plants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    Null,
    Planted,
    TwoMechanisms,
    OutOfCatalogue,
}

/// One case of the benchmark.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Case {
    pub name: String,
    pub kind: Kind,
    /// (candidate id, scenario options) per planted mechanism.
    pub planted: Vec<(String, Vec<String>)>,
    /// Options of the truth that are not a catalogue mechanism (the out-of-catalogue effect).
    pub unlisted: Vec<String>,
    pub strength: String,
    pub gain: f64,
    pub offset: f64,
    pub drift: f64,
    pub noise: f64,
    /// Relative error of the cutting speed the manifest states against the truth's.
    pub speed_error: f64,
    /// The dynamometer's cross-talk (share of F_c in the F_n channel).
    pub crosstalk: f64,
    /// Cut length before each cut (m), in the order recorded, stated as the condition
    /// cut_length_before (a sequence of cuts with one tool); empty: none stated.
    pub cut_lengths: Vec<f64>,
    /// The conditions cut (each once, or `LAB.replicates` times as laboratory files):
    /// [`conditions`] but for the wider design's cases ([`wide_conditions`]).
    pub conditions: Vec<BTreeMap<String, f64>>,
    pub confounder: String,
    /// Recorded as a laboratory records (`synth::Lab`): a dynamometer file per cut, each
    /// condition cut twice, no reduced values and no stated uncertainty.
    pub lab: bool,
    /// The case whose truth runs this one's recordings are made from (the same truth
    /// recorded another way); None: its own.
    pub truth_of: Option<String>,
}

/// The diagnosis's base numerics (coarse) and the truth's (another, finer resolution). The
/// coarse spacing gives the shallowest cut (2 µm) 2.5 spacings: at 1 µm, two spacings once the
/// depth was measured from the filled surface, the 2 µm cuts failed their energy checks in
/// 6 of 12 finite-difference batches.
pub const DIAGNOSIS_SETS: [&str; 3] = [
    "workpiece.spacing=0.8e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
];
pub const TRUTH_SETS: [&str; 3] = [
    "workpiece.spacing=0.7e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
];
pub const SCENARIO: &str = "silk-orthogonal";

/// How the laboratory-format cases are recorded: each condition twice, 50 kHz files of 20 ms
/// quiet, 60 ms of cut and 20 ms quiet, a tare of 5 % and a drift of 2 % of the mean force
/// across a file (one standard deviation each), sample noise of 3 % through a 1.8 kHz amplifier
/// the manifest states as 2 kHz.
pub const LAB: synth::Lab = synth::Lab {
    replicates: 2,
    sampling_rate: 50_000.0,
    quiet: 0.02,
    cut: 0.06,
    tare: 0.05,
    in_file_drift: 0.02,
    sample_noise: 0.03,
    real_cutoff: 1800.0,
    stated_cutoff: 2000.0,
};

#[allow(clippy::too_many_arguments)]
fn case(
    name: &str,
    kind: Kind,
    planted: &[(&str, &[&str])],
    unlisted: &[&str],
    strength: &str,
    (gain, offset, drift, noise): (f64, f64, f64, f64),
    (speed_error, crosstalk): (f64, f64),
    confounder: &str,
) -> Case {
    Case {
        name: name.into(),
        kind,
        planted: planted
            .iter()
            .map(|(id, o)| (id.to_string(), o.iter().map(|s| s.to_string()).collect()))
            .collect(),
        unlisted: unlisted.iter().map(|s| s.to_string()).collect(),
        strength: strength.into(),
        gain,
        offset,
        drift,
        noise,
        speed_error,
        crosstalk,
        cut_lengths: Vec::new(),
        conditions: conditions(),
        confounder: confounder.into(),
        lab: false,
        truth_of: None,
    }
}

/// The cases, in the order `--cases N` takes them (the first four hold a null, a strong and a
/// weak planted mechanism and the out-of-catalogue case). A quarter are nulls.
pub fn cases() -> Vec<Case> {
    use Kind::*;
    let chain = (1.03, 0.005, 0.002, 0.02);
    let mut all = vec![
        case("null-1", Null, &[], &[], "-", chain, (0.0, 0.0), ""),
        case(
            "edge-radius-strong",
            Planted,
            &[("edge-radius", &["tool.edge_radius=0.5e-6"])],
            &[],
            "strong",
            chain,
            (0.0, 0.0),
            "",
        ),
        // The dynamometer's cross-talk: 15 % of the cutting force in the normal channel, an
        // effect of the chain no candidate models.
        case(
            "out-of-catalogue-crosstalk",
            OutOfCatalogue,
            &[],
            &[],
            "-",
            chain,
            (0.0, 0.15),
            "",
        ),
        case(
            "strain-hardening-weak",
            Planted,
            &[(
                "strain-hardening",
                &["material.bilinear.tangent_modulus=0.3e9"],
            )],
            &[],
            "weak (misfit near the noise)",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "null-2-drift",
            Null,
            &[],
            &[],
            "-",
            (0.97, 0.01, 0.006, 0.02),
            (0.0, 0.0),
            "amplifier drift 0.6 % per cut",
        ),
        case(
            "edge-radius-weak",
            Planted,
            &[("edge-radius", &["tool.edge_radius=0.25e-6"])],
            &[],
            "weak (misfit near the noise)",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "strain-hardening-strong",
            Planted,
            &[(
                "strain-hardening",
                &["material.bilinear.tangent_modulus=0.8e9"],
            )],
            &[],
            "strong",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "rate-hardening-speed-error",
            Planted,
            &[("rate-hardening", &["material.cs.d=60.0"])],
            &[],
            "strong",
            chain,
            (0.05, 0.0),
            "the stated cutting speed 5 % below the truth's",
        ),
        case(
            "null-3-noisy",
            Null,
            &[],
            &[],
            "-",
            (1.0, 0.0, 0.0, 0.03),
            (0.0, 0.0),
            "3 % noise, 2 % stated",
        ),
        case(
            "two-mechanisms",
            TwoMechanisms,
            &[
                ("edge-radius", &["tool.edge_radius=0.5e-6"]),
                ("friction", &["contact.friction=0.35"]),
            ],
            &[],
            "strong",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "friction-strong",
            Planted,
            &[("friction", &["contact.friction=0.4"])],
            &[],
            "strong",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "friction-weak",
            Planted,
            &[("friction", &["contact.friction=0.25"])],
            &[],
            "weak (misfit near the noise)",
            chain,
            (0.0, 0.0),
            "",
        ),
        case(
            "rate-hardening-weak",
            Planted,
            &[("rate-hardening", &["material.cs.d=300.0"])],
            &[],
            "weak (misfit near the noise)",
            chain,
            (0.0, 0.0),
            "",
        ),
        // Six cuts in sequence with one tool, 0.2 mm of cut each: the edge radius grows by
        // 1 µm over them while the amplifier drifts 0.6 % a cut, both with the cut index.
        Case {
            cut_lengths: (0..6).map(|i| 2e-4 * i as f64).collect(),
            ..case(
                "tool-wear-drift",
                Planted,
                &[("tool-wear", &["tool.edge_radius_wear=1e-3"])],
                &[],
                "strong",
                (1.03, 0.005, 0.006, 0.02),
                (0.0, 0.0),
                "amplifier drift 0.6 % per cut alongside the wear",
            )
        },
        case(
            "null-4-speed-error",
            Null,
            &[],
            &[],
            "-",
            chain,
            (0.05, 0.0),
            "the stated cutting speed 5 % below the truth's",
        ),
        // Thermal softening (2026-12-21, appended so that the other cases keep their seeds):
        // the truth's temperature on and its yield stress falling 2e-3 per kelvin above room
        // temperature (Johnson-Cook's term with m = 1, a melting point 500 K above it).
        case(
            "thermal-softening",
            Planted,
            &[(
                "thermal-softening",
                &[
                    "thermal.enabled=true",
                    "material.bilinear.thermal_softening=2e-3",
                ],
            )],
            &[],
            "strong",
            chain,
            (0.0, 0.0),
            "",
        ),
    ];
    // Recorded as a laboratory records (2026-12-22, appended): a dynamometer file per cut, each
    // condition twice, reduced by the diagnosis's reading of the set (tare, drift, steady
    // mean, the replicates' scatter as the noise). Each shares the truth runs of its twin above.
    for (twin, name) in [
        ("null-1", "null-lab-files"),
        (
            "strain-hardening-strong",
            "strain-hardening-strong-lab-files",
        ),
    ] {
        let mut c = twin_of(
            &all,
            twin,
            name,
            "laboratory files: tare, drift across each file, amplifier 1.8 kHz stated 2 kHz",
            "laboratory files",
        );
        c.lab = true;
        c.truth_of = Some(twin.into());
        all.push(c);
    }
    // The same truths cut at fifteen conditions instead of six (2026-12-22, appended): three
    // speeds × five depths over the same ranges, as a laboratory studying the effect would
    // record them. A planted change's signature grows about as √n with the cuts at a fixed
    // pattern, so a weak case below what six cuts show may come within reach; each keeps its
    // twin's planted options and chain, with truth runs of its own (other conditions).
    for twin in [
        "null-1",
        "edge-radius-strong",
        "edge-radius-weak",
        "strain-hardening-strong",
    ] {
        let mut c = twin_of(
            &all,
            twin,
            &format!("{twin}-wide"),
            "fifteen cuts (3, 6, 9 m/s × 2–4 µm)",
            "fifteen cuts",
        );
        c.conditions = wide_conditions();
        all.push(c);
    }
    all
}

/// What `swarf diagnose bench` is asked to do.
pub struct BenchOptions {
    pub cases: usize,
    pub out: PathBuf,
    /// The cases' runs: the cache is shared between them (the base and finite-difference
    /// batches are the same for all; usually OUT/cache), the budget is per case's diagnosis
    /// of six conditions.
    pub runs: diagnosis::Runs,
    /// Also run the shipped real sets beside the cases (`diagnose::real`) and report them.
    pub real_data: bool,
    /// Realisations of every case (1: the benchmark as scored). Each further one is the same
    /// cases again from another sample of each truth (`synth::Plan::realisation`) and another
    /// draw of the chain's noise, in `OUT/realisation-R`; with two or more, `OUT/stability.md`
    /// says how often each verdict held.
    pub realisations: usize,
    /// With the real sets, Table 1's 3-D diagnosis too (`real::TABLE1_SETS`: hours).
    pub table1_diagnosis: bool,
}

/// One case's score.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Scored {
    pub case: String,
    pub kind: Kind,
    pub planted: Vec<String>,
    pub strength: String,
    pub confounder: String,
    pub verdict: Vec<String>,
    pub verdict_kind: String,
    pub detected: bool,
    /// Right as the issue counts it: a null nothing missing, a planted mechanism named first
    /// (or ambiguous with it), two mechanisms both or ambiguous, the unlisted effect "not in the
    /// catalogue".
    pub right: bool,
    pub top1: bool,
    /// (fitted θ, its 95 % half-width, planted θ) of the planted mechanism, when fitted.
    pub recovery: Option<(f64, f64, f64)>,
    /// |planted θ| over the smallest θ the diagnosis's ranking would detect with 80 % power
    /// (`rank::Score::detectable`, linearised; from both finite-difference steps where the
    /// lever's effect saturated, `rank::detectable_saturating`, or grew faster than its step,
    /// `rank::detectable_grown`) for the first planted mechanism: below 1 the
    /// planted change is smaller than these cuts can show; 0 where they cannot show it.
    pub planted_over_detectable: Option<f64>,
    pub held_out_before: Option<f64>,
    pub held_out_after: Option<f64>,
    /// Whether a number that decided the verdict sat near its threshold (`margins`).
    #[serde(default)]
    pub near_threshold: bool,
    pub runs: usize,
    pub seconds: f64,
    pub error: Option<String>,
}

impl Scored {
    /// The verdict as one label: its kind and, where it names mechanisms, their names.
    pub fn verdict_label(&self) -> String {
        if self.verdict == [self.verdict_kind.clone()] {
            self.verdict_kind.clone()
        } else {
            format!("{} ({})", self.verdict_kind, self.verdict.join(", "))
        }
    }
}

/// The planted θ in the lever's terms, from the planted scenario options.
fn planted_theta(lever: &Lever, options: &[String]) -> Option<f64> {
    let value = |key: &str| -> Option<f64> {
        options.iter().find_map(|o| {
            let (k, v) = o.split_once('=')?;
            (k == key).then(|| v.parse().ok()).flatten()
        })
    };
    match lever {
        Lever::Offset { key, base } => Some(value(key)? - base),
        Lever::LogScale { key, base } => Some((value(key)? / base).ln()),
        Lever::Value { key } => value(key),
        Lever::FailureStrain => Some(1.0 / value("material.damage.failure_strain")?),
        Lever::ThermalSoftening { .. } => value("material.bilinear.thermal_softening"),
        _ => None,
    }
}

fn kind_word(d: &Diagnosis) -> String {
    use super::rank::Verdict::*;
    match d.verdict {
        Explained { .. } => "explained",
        Ambiguous { .. } => "ambiguous",
        NothingMissing => "nothing-missing",
        NotInCatalogue { .. } => "not-in-catalogue",
        Undetermined => "undetermined",
    }
    .into()
}

/// Score one verdict against its key.
pub fn score(case: &Case, d: &Diagnosis) -> Scored {
    use super::rank::Verdict::*;
    let ids: Vec<&str> = case.planted.iter().map(|(i, _)| i.as_str()).collect();
    let detected = !matches!(d.verdict, NothingMissing | Undetermined);
    let named: Vec<&str> = d.verdict_ids.iter().map(String::as_str).collect();
    let top1 = matches!(d.verdict, Explained { .. }) && named.first() == ids.first();
    let right = match case.kind {
        Kind::Null => !detected,
        Kind::Planted => top1 || (matches!(d.verdict, Ambiguous { .. }) && named.contains(&ids[0])),
        Kind::TwoMechanisms => {
            matches!(d.verdict, Ambiguous { .. })
                || (matches!(d.verdict, Explained { .. })
                    && ids.iter().all(|i| named.contains(i))
                    && named.len() == ids.len())
        }
        Kind::OutOfCatalogue => matches!(d.verdict, NotInCatalogue { .. }),
    };
    let recovery = case.planted.first().and_then(|(id, options)| {
        let f = d.fitted.iter().find(|f| &f.id == id)?;
        let lever = &d
            .ranked
            .iter()
            .find(|s| &s.candidate.id == id)?
            .candidate
            .lever;
        Some((f.theta, f.half_width_95, planted_theta(lever, options)?))
    });
    let planted_over_detectable = case.planted.first().and_then(|(id, options)| {
        let s = d.ranked.iter().find(|s| &s.candidate.id == id)?;
        let planted = planted_theta(&s.candidate.lever, options)?.abs();
        Some(if s.detectable.is_finite() {
            planted / s.detectable
        } else {
            0.0
        })
    });
    Scored {
        case: case.name.clone(),
        kind: case.kind,
        planted: ids.iter().map(|s| s.to_string()).collect(),
        strength: case.strength.clone(),
        confounder: case.confounder.clone(),
        verdict: d.verdict_ids.clone(),
        verdict_kind: kind_word(d),
        detected,
        right,
        top1,
        recovery,
        planted_over_detectable,
        held_out_before: d.held_out_before.map(|e| e.rms_sigma),
        held_out_after: d.held_out_after.map(|e| e.rms_sigma),
        near_threshold: super::margins::any_near(&d.margins),
        runs: d.runs_made,
        seconds: d.seconds,
        error: None,
    }
}

/// The six depth/speed conditions of every case (two speeds × three depths; the planted
/// cases of `tests/diagnose.rs` use them too, and so share the benchmark's batches).
pub fn conditions() -> Vec<BTreeMap<String, f64>> {
    grid(&[3.0, 9.0], &[2.0e-6, 3.0e-6, 4.0e-6])
}

/// Every speed (m/s) at every depth of cut (m), speed by speed.
fn grid(speeds: &[f64], depths: &[f64]) -> Vec<BTreeMap<String, f64>> {
    speeds
        .iter()
        .flat_map(|&speed| {
            depths.iter().map(move |&depth| {
                BTreeMap::from([
                    ("cutting_speed".to_string(), speed),
                    ("depth_of_cut".to_string(), depth),
                ])
            })
        })
        .collect()
}

/// A copy of case `twin` named `name`, its confounder `alone` (if it had none) or its own
/// followed by `added`.
fn twin_of(all: &[Case], twin: &str, name: &str, alone: &str, added: &str) -> Case {
    let mut c = all
        .iter()
        .find(|c| c.name == twin)
        .expect("the twin case")
        .clone();
    c.name = name.into();
    c.confounder = if c.confounder.is_empty() {
        alone.into()
    } else {
        format!("{}; {added}", c.confounder)
    };
    c
}

/// The report's section on the real sets (empty when they were not run).
fn real_section(real: &[super::real::Real]) -> String {
    if real.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "\n## Real data beside the benchmark\n\nNothing planted, no answer key: what the \
         diagnosis (or, for the 3-D set, the comparison) says on the shipped sets.\n\n\
         | set | run | verdict / located mismatch | fitted (fitted, not predicted) | training error before → after (σ RMS) | runs | s |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in real {
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {:.0} |\n",
            r.set,
            r.what,
            r.error
                .as_ref()
                .map_or(r.sentence.clone(), |e| format!("failed: {e}")),
            if r.fitted.is_empty() {
                "-".into()
            } else {
                r.fitted.join("; ")
            },
            r.training
                .map_or("-".into(), |(b, a)| format!("{b:.2} → {a:.2}")),
            r.runs,
            r.seconds
        );
    }
    md
}

/// The wider design: three speeds × five depths over the ranges of [`conditions`].
pub fn wide_conditions() -> Vec<BTreeMap<String, f64>> {
    grid(&[3.0, 6.0, 9.0], &[2.0e-6, 2.5e-6, 3.0e-6, 3.5e-6, 4.0e-6])
}

/// The folder of realisation `r`: OUT for the first (the benchmark as scored), OUT/realisation-R
/// for each further one.
pub fn realisation_root(out: &Path, r: usize) -> PathBuf {
    if r == 0 {
        out.to_path_buf()
    } else {
        out.join(format!("realisation-{r}"))
    }
}

/// The set of case `k` in realisation `r`: generated apart from the diagnosis, key in `keys`.
fn generate(
    case: &Case,
    k: usize,
    r: usize,
    root: &Path,
    o: &BenchOptions,
) -> Result<PathBuf, String> {
    let mut truth: Vec<String> = TRUTH_SETS.iter().map(|s| s.to_string()).collect();
    for (_, opts) in &case.planted {
        truth.extend(opts.iter().cloned());
    }
    truth.extend(case.unlisted.iter().cloned());
    let mut stated = case.conditions.clone();
    for (c, l) in stated.iter_mut().zip(&case.cut_lengths) {
        c.insert("cut_length_before".into(), *l);
    }
    // The truth runs at the real speed; the manifest states the nominal one.
    let real: Vec<BTreeMap<String, f64>> = stated
        .iter()
        .map(|c| {
            let mut c = c.clone();
            if let Some(v) = c.get_mut("cutting_speed") {
                *v *= 1.0 + case.speed_error;
            }
            c
        })
        .collect();
    let plan = Plan {
        name: case.name.clone(),
        scenario: SCENARIO.into(),
        truth_sets: truth,
        planted: case.planted.clone(),
        conditions: real,
        observables: vec!["mean_cutting_force".into(), "mean_normal_force".into()],
        noise: case.noise,
        stated: 0.02,
        gain: case.gain,
        offset: case.offset,
        drift: case.drift,
        crosstalk: case.crosstalk,
        stated_conditions: Some(stated),
        lab: case.lab.then_some(LAB),
        truth_of: case.truth_of.clone(),
        // Realisation 0 keeps the seeds the benchmark was first scored with.
        seed: 1000 + k as u64 + 100 * r as u64,
        realisation: r,
    };
    let set_dir = root.join("cases").join(&case.name).join("set");
    let key = root.join("keys").join(format!("{}.json", case.name));
    let manifest = synth::generate(
        &plan,
        &set_dir,
        &key,
        &root
            .join("truth")
            .join(case.truth_of.as_ref().unwrap_or(&case.name)),
        &o.runs.backend,
        &o.runs.exe,
        o.runs.quiet,
    )?;
    Ok(manifest)
}

/// Generate, diagnose and score the first `o.cases` cases, in every realisation (realisation
/// by realisation, each scored in its own folder as it ends); returns the scores of all
/// realisations together (pooled).
pub fn run(o: &BenchOptions) -> Result<Vec<Scored>, String> {
    let all = cases();
    if o.cases == 0 || o.cases > all.len() {
        return Err(format!(
            "--cases {}: allowed 1 to {} (the benchmark has {} cases)",
            o.cases,
            all.len(),
            all.len()
        ));
    }
    if o.realisations == 0 {
        return Err("--realisations 0: allowed 1 or more (1: the benchmark as scored)".into());
    }
    let mut by_realisation: Vec<Vec<Scored>> = Vec::new();
    for r in 0..o.realisations {
        let root = realisation_root(&o.out, r);
        let scored = run_realisation(&all[..o.cases], r, &root, o)?;
        // Scored as it ends, so that a stop in a later realisation loses none of it (the
        // first's is written again with the real sets below).
        write(&root, &scored, &[])?;
        by_realisation.push(scored);
    }
    let real = if o.real_data {
        if !o.runs.quiet {
            println!("bench: the real sets (seed 000's silk cuts, seed 001's Table 1)");
        }
        let real = super::real::run(&o.out.join("real"), &o.runs, o.table1_diagnosis);
        stopped(&o.out)?;
        real
    } else {
        Vec::new()
    };
    write(&o.out, &by_realisation[0], &real)?;
    if o.realisations > 1 {
        stability::write(&o.out, &by_realisation)?;
    }
    Ok(by_realisation.concat())
}

/// An error where the process was asked to stop (SIGINT, SIGTERM): the benchmark ends there,
/// so that the cases a stop cut short are not scored as failed diagnoses in a bench.md that
/// looks whole.
fn stopped(out: &Path) -> Result<(), String> {
    if crate::run::interrupted() {
        Err(format!(
            "interrupted; run the same command again to resume (the batches made are cached \
             under {})",
            out.display()
        ))
    } else {
        Ok(())
    }
}

/// One realisation of the cases, each diagnosed and scored (a failed one scored as failed);
/// an error where a stop was asked for.
fn run_realisation(
    cases: &[Case],
    r: usize,
    root: &Path,
    o: &BenchOptions,
) -> Result<Vec<Scored>, String> {
    let mut scored = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        if !o.runs.quiet {
            if o.realisations > 1 {
                println!(
                    "bench: realisation {} of {}, case {} of {}: {}",
                    r + 1,
                    o.realisations,
                    k + 1,
                    cases.len(),
                    case.name
                );
            } else {
                println!("bench: case {} of {}: {}", k + 1, cases.len(), case.name);
            }
        }
        let started = std::time::Instant::now();
        // The diagnosis sees the manifest and the base scenario, nothing of the case.
        let result = generate(case, k, r, root, o).and_then(|manifest| {
            let set = RecordingSet::read(&manifest)?;
            let dir = root.join("cases").join(&case.name).join("diagnosis");
            // --budget is per six conditions (the benchmark's design): the wider design's
            // cases get as much per condition.
            let runs = diagnosis::Runs {
                budget: o.runs.budget * case.conditions.len().max(6) / 6,
                ..o.runs.clone()
            };
            let opts = diagnosis::Options::plain(SCENARIO, &DIAGNOSIS_SETS, dir.clone(), &runs);
            let d = diagnosis::diagnose(&set, &opts)?;
            super::verdict_report::write_along(&dir, &d, None)?;
            Ok(d)
        });
        stopped(&o.out)?;
        scored.push(match result {
            Ok(d) => score(case, &d),
            Err(e) => Scored {
                case: case.name.clone(),
                kind: case.kind,
                planted: case.planted.iter().map(|(i, _)| i.clone()).collect(),
                strength: case.strength.clone(),
                confounder: case.confounder.clone(),
                verdict: vec!["failed".into()],
                verdict_kind: "failed".into(),
                detected: false,
                right: false,
                top1: false,
                recovery: None,
                planted_over_detectable: None,
                held_out_before: None,
                held_out_after: None,
                near_threshold: false,
                runs: 0,
                seconds: started.elapsed().as_secs_f64(),
                error: Some(e),
            },
        });
    }
    Ok(scored)
}

/// The overall scores.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub cases: usize,
    pub nulls: usize,
    pub false_alarms: usize,
    pub planted: usize,
    pub detected: usize,
    pub top1: usize,
    /// Cases with a single planted mechanism: what top-1 is counted among.
    #[serde(default)]
    pub single: usize,
    pub right: usize,
    /// Planted cases whose planted change is at least the smallest the cuts can show
    /// (`Scored::planted_over_detectable` ≥ 1), and how many of them were detected.
    pub showable: usize,
    pub showable_detected: usize,
    /// Median over the cases with both of held-out error after / before.
    pub median_held_out_ratio: Option<f64>,
    /// Verdicts with a deciding number near its threshold, and how many of them were right;
    /// the same for the others (what the report's "how firm" line is worth).
    #[serde(default)]
    pub near: usize,
    #[serde(default)]
    pub near_right: usize,
    #[serde(default)]
    pub firm: usize,
    #[serde(default)]
    pub firm_right: usize,
    pub seconds: f64,
}

/// The planted change is at least the smallest these cuts would show.
fn showable(c: &Scored) -> bool {
    c.planted_over_detectable.is_some_and(|r| r >= 1.0)
}

pub fn summary(s: &[Scored]) -> Summary {
    let nulls: Vec<&Scored> = s.iter().filter(|c| c.kind == Kind::Null).collect();
    let planted: Vec<&Scored> = s
        .iter()
        .filter(|c| matches!(c.kind, Kind::Planted | Kind::TwoMechanisms))
        .collect();
    // Verdicts with a deciding number near its threshold and the others (a failed diagnosis
    // has no verdict, so neither).
    let (near, firm): (Vec<&Scored>, Vec<&Scored>) = s
        .iter()
        .filter(|c| c.error.is_none())
        .partition(|c| c.near_threshold);
    let mut ratios: Vec<f64> = planted
        .iter()
        .filter_map(|c| Some(c.held_out_after? / c.held_out_before?))
        .collect();
    ratios.sort_by(f64::total_cmp);
    let median = (!ratios.is_empty()).then(|| {
        let n = ratios.len();
        if n % 2 == 1 {
            ratios[n / 2]
        } else {
            0.5 * (ratios[n / 2 - 1] + ratios[n / 2])
        }
    });
    Summary {
        cases: s.len(),
        nulls: nulls.len(),
        false_alarms: nulls.iter().filter(|c| c.detected).count(),
        planted: planted.len(),
        detected: planted.iter().filter(|c| c.detected).count(),
        top1: planted
            .iter()
            .filter(|c| c.kind == Kind::Planted && c.top1)
            .count(),
        single: planted.iter().filter(|c| c.kind == Kind::Planted).count(),
        right: s.iter().filter(|c| c.right).count(),
        showable: planted.iter().filter(|c| showable(c)).count(),
        showable_detected: planted.iter().filter(|c| showable(c) && c.detected).count(),
        median_held_out_ratio: median,
        near: near.len(),
        near_right: near.iter().filter(|c| c.right).count(),
        firm: firm.len(),
        firm_right: firm.iter().filter(|c| c.right).count(),
        seconds: s.iter().map(|c| c.seconds).sum(),
    }
}

fn write(out: &Path, s: &[Scored], real: &[super::real::Real]) -> Result<(), String> {
    let sum = summary(s);
    let json = serde_json::to_string_pretty(
        &serde_json::json!({ "summary": sum, "cases": s, "real": real }),
    )
    .map_err(|e| e.to_string())?;
    crate::io::RunDir::write_atomic(&out.join("bench.json"), json.as_bytes())
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "-".to_string()
        } else {
            format!("{a}/{b} ({:.0} %)", 100.0 * a as f64 / b as f64)
        }
    };
    let mut md = format!(
        "# swarf diagnose bench\n\nTruth: `{SCENARIO}` with {}; diagnosis: {}; chain: gain, \
         offset, drift, noise per case (bench.json).\n\n\
         | score | value | goal |\n|---|---|---|\n\
         | detection (planted cases) | {} | - |\n\
         | detection where the planted change is at least the smallest the cuts show (80 % power, linearised; from both steps where a lever's change is not in proportion to them) | {} | - |\n\
         | false alarms (nulls) | {} | ≤ 5 % |\n\
         | top-1 (single planted mechanism) | {} | ≥ 90 % |\n\
         | right as the issue counts it (all cases) | {} | - |\n\
         | median held-out error after / before (planted) | {} | ≤ 0.5 |\n\
         | right among the verdicts with no deciding number near its threshold (\"firm\") | {} | - |\n\
         | right among the verdicts with one near its threshold (the report says so) | {} | - |\n\
         | time | {:.0} s | - |\n\n",
        TRUTH_SETS.join(" "),
        DIAGNOSIS_SETS.join(" "),
        pct(sum.detected, sum.planted),
        pct(sum.showable_detected, sum.showable),
        pct(sum.false_alarms, sum.nulls),
        pct(sum.top1, sum.single),
        pct(sum.right, sum.cases),
        sum.median_held_out_ratio
            .map_or("-".into(), |r| format!("{r:.2}")),
        pct(sum.firm_right, sum.firm),
        pct(sum.near_right, sum.near),
        sum.seconds
    );
    md += "| case | planted | strength | confounder | verdict | near a threshold | right | planted / smallest detectable | fitted θ ± 95 % (planted) | held out before → after (σ RMS) | runs | s |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for c in s {
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            c.case,
            if c.planted.is_empty() {
                "-".into()
            } else {
                c.planted.join(" + ")
            },
            c.strength,
            if c.confounder.is_empty() {
                "-"
            } else {
                &c.confounder
            },
            c.verdict_label(),
            if c.near_threshold { "near" } else { "-" },
            if c.right { "yes" } else { "no" },
            c.planted_over_detectable
                .map_or("-".into(), |r| format!("{r:.2}")),
            c.recovery.map_or("-".into(), |(t, h, p)| format!(
                "{t:.3e} ± {h:.1e} ({p:.3e})"
            )),
            match (c.held_out_before, c.held_out_after) {
                (Some(b), Some(a)) => format!("{b:.2} → {a:.2}"),
                _ => "-".into(),
            },
            c.runs,
            c.seconds
        );
        if let Some(e) = &c.error {
            md += &format!("|  | failed: {e} |||||||||||\n");
        }
    }
    md += &real_section(real);
    crate::io::RunDir::write_atomic(&out.join("bench.md"), md.as_bytes())
        .map_err(|e| format!("{}: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The case list is what issue 18 asks of it: at least a quarter nulls, an out-of-catalogue
    /// case and one with two mechanisms, each name once; the wider design's cases are their
    /// twins at fifteen conditions, and every other case keeps the six it was scored on.
    #[test]
    fn the_cases_hold_nulls_an_unlisted_effect_two_mechanisms_and_the_wider_design() {
        let all = cases();
        let nulls = all.iter().filter(|c| c.kind == Kind::Null).count();
        assert!(4 * nulls >= all.len(), "{nulls} nulls of {}", all.len());
        assert!(all.iter().any(|c| c.kind == Kind::OutOfCatalogue));
        assert!(all.iter().any(|c| c.kind == Kind::TwoMechanisms));
        let mut names: Vec<&str> = all.iter().map(|c| c.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len(), "a name twice");
        for c in &all {
            match c.name.strip_suffix("-wide") {
                Some(twin) => {
                    let t = all.iter().find(|t| t.name == twin).expect("its twin");
                    assert_eq!(c.conditions.len(), 15, "{}", c.name);
                    assert_eq!(c.planted, t.planted, "{}", c.name);
                    assert_eq!((c.gain, c.noise), (t.gain, t.noise), "{}", c.name);
                }
                None => assert_eq!(c.conditions, conditions(), "{}", c.name),
            }
        }
    }
}
