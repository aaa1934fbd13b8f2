//! `swarf compare --scenario`: run the scenario at every measured cut's conditions, or over a
//! design of the conditions the set does not know (`--vary`, compared `--along` a measured
//! observable), as one batch through `batch::run` (locally or on Slurm); pass each run's steady
//! forces through the set's measurement chain and reduction at the experiment's time scale;
//! pair the simulated observables with the measured ones for `compare::locate`.

use super::compare::Pair;
use crate::batch::{self, Backend, Point, PointState, Sweep, VaryDesign};
use crate::recording::chain::{
    engagement_history, steady_force_curve, Engagement, EngagementShape, Reduction,
};
use crate::recording::set::{Cut, Measured, RecordingSet};
use std::collections::BTreeMap;
use std::path::Path;

/// Recording conditions and the scenario keys they set (SI in both).
const CONDITION_KEYS: &[(&str, &str)] = &[
    ("depth_of_cut", "kinematics.depth_of_cut"),
    // Orthogonal cutting's name for the depth of cut.
    ("uncut_chip_thickness", "kinematics.depth_of_cut"),
    // The width of cut a plane-strain run's forces are reported for (a laboratory's forces are
    // for its own: 1 mm of a 1 mm wide workpiece, not the scenario's slab).
    ("width_of_cut", "workpiece.width"),
    ("cutting_speed", "kinematics.cutting_speed"),
    ("edge_radius", "tool.edge_radius"),
    ("cut_length_before", "kinematics.cut_length_before"),
    ("cumulative_cut_length", "kinematics.cut_length_before"),
];

/// The scenario key a recording condition sets.
pub fn condition_key(name: &str) -> Option<&'static str> {
    CONDITION_KEYS
        .iter()
        .find(|(c, _)| *c == name)
        .map(|(_, k)| *k)
}

/// The recording condition a scenario key stands for (the first name that maps to it).
fn condition_of_key(key: &str) -> String {
    CONDITION_KEYS
        .iter()
        .find(|(_, k)| *k == key)
        .map_or_else(|| key.to_string(), |(c, _)| c.to_string())
}

/// The run summary's value for a recording observable, and whether it is a force (then it
/// goes through the chain).
fn summary_value(summary: &toml::Table, observable: &str) -> Option<(f64, bool)> {
    let get = |k: &str| summary.get(k).and_then(|v| v.as_float());
    match observable {
        "specific_cutting_force" => get("specific_cutting_force").map(|v| (v, false)),
        "band_spacing" | "shear_band_spacing" => get("shear_band_spacing").map(|v| (v, false)),
        "chip_thickness_ratio" => get("chip_thickness_ratio").map(|v| (v, false)),
        "residual_depth" => get("residual_depth").map(|v| (v, false)),
        "mean_cutting_force" | "cutting_force" | "peak_cutting_force" => {
            get("cutting_force").map(|v| (v, true))
        }
        "mean_normal_force" | "normal_force" | "peak_normal_force" => {
            get("normal_force").map(|v| (v, true))
        }
        _ => None,
    }
}

/// What the comparison ran and found.
pub struct Simulated {
    pub pairs: Vec<Pair>,
    /// Each measured cut's force time series against the simulated history at its conditions
    /// (cut by cut only: a design along an observable has no run at a cut's own conditions).
    pub series: Vec<super::series::SeriesComparison>,
    /// Measured cuts outside the simulated range along the axis (left out).
    pub outside: usize,
    /// What was left out and why (unknown conditions, observables the runs do not give).
    pub notes: Vec<String>,
    pub sweep: Sweep,
}

/// The reduced value the set's instrument gives of a cut at depth `depth` whose steady force
/// against depth is `curve` (sorted (depth, force) points of the simulated runs).
///
/// With an `[engagement]` in the manifest the depth follows it (depth × shape factor over its
/// duration) and the force follows the curve (linear between simulated depths, zero at zero
/// depth); the history goes through the dynamometer and filter and the set's reduction. Without
/// one, a steady or windowed mean is taken of the force held long enough for the chain to settle
/// and for the reduction's window (it comes back unchanged: the chain's static gain is one); a
/// peak is refused, because it depends on the engagement.
pub fn reduced_force(set: &RecordingSet, curve: &[(f64, f64)], depth: f64) -> Result<f64, String> {
    let (tr, fr) = recorded_history(set, curve, depth)?;
    set.manifest.chain.reduce(&tr, &fr)
}

/// The force history the set's instrument records of a cut at depth `depth` whose steady force
/// against depth is `curve`: the engagement (as in [`reduced_force`]) through the chain, on the
/// chain's sample times from the tool's entry.
pub fn recorded_history(
    set: &RecordingSet,
    curve: &[(f64, f64)],
    depth: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let c = &set.manifest.chain;
    let settle = 10.0 * c.time_constant();
    // The engagement and the history's length: the set's own engagement and the chain's
    // settling after it; without one, the full depth held for the settling and the reduction's
    // window (a steady engagement over the whole history).
    let (engagement, duration) = match &set.manifest.engagement {
        Some(e) => (*e, e.duration + settle),
        None => {
            let window_end = match c.reduction {
                Reduction::SteadyMean { after } => after + settle,
                Reduction::Mean { end, .. } => end,
                Reduction::Peak => {
                    return Err(format!(
                        "{}: the set reduces each cut to its peak, which depends on how the cut \
                         engages (the depth along the grain's path in and out): describe it in \
                         the manifest, e.g. [engagement] shape = \"half-sine\", duration = 0.004 \
                         (s) (docs/recordings.md)",
                        set.path.display()
                    ))
                }
            };
            let d = settle.max(1000.0 / c.sampling_rate).max(window_end);
            (
                Engagement {
                    shape: EngagementShape::Steady,
                    duration: d,
                },
                d,
            )
        }
    };
    let n = ((duration * c.sampling_rate) as usize + 1).clamp(1000, 2_000_000);
    let (t, f) = engagement_history(
        duration,
        n,
        |t| depth * engagement.depth_factor(t),
        steady_force_curve(curve),
    );
    c.record(&t, &f)
}

/// The force history the set's instrument records of a cut at depth `depth` (steady force
/// against depth `curve`), to compare with the cut's recorded series `(t, y)`: quiet for five of
/// the chain's time constants, the engagement (the set's own, or without one the full depth for
/// as long as the recording shows the tool engaged), quiet again for five time constants.
pub fn recorded_series(
    set: &RecordingSet,
    curve: &[(f64, f64)],
    depth: f64,
    (t, y): (&[f64], &[f64]),
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let c = &set.manifest.chain;
    let engagement = match &set.manifest.engagement {
        Some(e) => *e,
        None => Engagement {
            shape: EngagementShape::Steady,
            duration: super::series::engaged_span(t, y)
                .filter(|d| *d > 0.0)
                .ok_or("the recording shows no engagement to match")?,
        },
    };
    let quiet = 5.0 * c.time_constant();
    let total = 2.0 * quiet + engagement.duration;
    let n = ((total * c.sampling_rate) as usize + 1).clamp(1000, 2_000_000);
    let (th, fh) = engagement_history(
        total,
        n,
        |t| depth * engagement.depth_factor(t - quiet),
        steady_force_curve(curve),
    );
    c.record(&th, &fh)
}

/// Each recorded channel of `cut` against the history the set's instrument records of a cut
/// whose steady force against depth is `curve_of(quantity)` = (points, the cut's depth): the
/// comparisons into `series`, what could not be compared into `notes`.
fn series_of_cut(
    set: &RecordingSet,
    cut: &Cut,
    curve_of: impl Fn(&str) -> (Vec<(f64, f64)>, f64),
    series: &mut Vec<super::series::SeriesComparison>,
    notes: &mut Vec<String>,
) {
    let Some((t, channels)) = &cut.series else {
        return;
    };
    for (quantity, y) in channels {
        let (pts, d) = curve_of(quantity);
        let compared = if pts.is_empty() {
            Err(format!("the runs give no {quantity}"))
        } else {
            recorded_series(set, &pts, d, (t, y)).and_then(|(ts, ys)| {
                super::series::compare_series(
                    &cut.id,
                    quantity,
                    (t, y),
                    (&ts, &ys),
                    set.manifest.chain.sampling_rate,
                    set.manifest.chain.time_constant(),
                )
            })
        };
        match compared {
            Ok(c) => series.push(c),
            Err(e) => notes.push(format!(
                "cut `{}`, {quantity}: time series not compared: {e}",
                cut.id
            )),
        }
    }
}

/// One observable of a cut: measured (with its stated uncertainty) beside what the set's
/// instrument would read of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedBeside {
    pub observable: String,
    pub measured: f64,
    pub sigma: Option<f64>,
    pub simulated: f64,
}

/// One cut against one run (e.g. the workbench's live run): its force observables through the
/// chain and reduction, its recorded channels against the run's history through the chain.
#[derive(Debug, Clone, Default)]
pub struct OneCut {
    pub reduced: Vec<ReducedBeside>,
    pub series: Vec<super::series::SeriesComparison>,
    /// Per window and band of `series` (in `series::p_values` order): significant at a false
    /// discovery rate of 5 % over this cut's windows and bands (Benjamini-Hochberg).
    pub series_flags: Vec<bool>,
    pub notes: Vec<String>,
}

impl OneCut {
    /// The window and band flags of series `k`.
    pub fn flags_of(&self, k: usize) -> &[bool] {
        super::series::flags_of(&self.series, &self.series_flags, k)
    }
}

/// `cut` of `set` against a run at depth `depth` (m) whose summary (steady values, SI, keyed
/// as in summary.toml: cutting_force, normal_force, ...) is `summary`. The steady force is taken
/// proportional to the depth along the set's engagement (the one run's force through zero).
pub fn one_cut(set: &RecordingSet, cut: &Cut, depth: f64, summary: &toml::Table) -> OneCut {
    let mut out = OneCut::default();
    if !(depth > 0.0 && depth.is_finite()) {
        out.notes.push(format!(
            "the run's depth of cut {depth:e} m is not positive"
        ));
        return out;
    }
    for (obs, m) in &cut.observables {
        let Some((v, force)) = summary_value(summary, obs) else {
            out.notes.push(format!(
                "{obs}: the run does not give it (run `compare` for it)"
            ));
            continue;
        };
        let simulated = if force {
            match reduced_force(set, &[(depth, v)], depth) {
                Ok(r) => r,
                Err(e) => {
                    out.notes.push(format!("{obs}: {e}"));
                    continue;
                }
            }
        } else {
            v
        };
        out.reduced.push(ReducedBeside {
            observable: obs.clone(),
            measured: m.value,
            sigma: m.sigma,
            simulated,
        });
    }
    let curve_of = |quantity: &str| {
        (
            summary_value(summary, quantity)
                .map(|(v, _)| vec![(depth, v)])
                .unwrap_or_default(),
            depth,
        )
    };
    series_of_cut(set, cut, curve_of, &mut out.series, &mut out.notes);
    out.series_flags = super::compare::benjamini_hochberg(&super::series::p_values(&out.series))
        .into_iter()
        .map(|q| q <= 0.05)
        .collect();
    out
}

/// The points to run: one per distinct set of the cuts' known conditions, or the `vary` grid
/// with the conditions every cut shares. Returns the keys, points and, per measured cut, its
/// point (None with `vary`).
type Plan = (Vec<String>, Vec<Point>, Vec<Option<usize>>, Vec<String>);

fn plan(set: &RecordingSet, vary: &VaryDesign) -> Result<Plan, String> {
    let name = set.path.display();
    let mut common = Vec::new();
    if !vary.is_empty() {
        // The design names the conditions; the set's shared known ones are applied to all.
        let varied: Vec<&str> = vary.varies.iter().map(|v| v.key.as_str()).collect();
        let mut shared: BTreeMap<&'static str, f64> = BTreeMap::new();
        for cut in &set.cuts {
            for (c, v) in &cut.conditions {
                let Some(k) = condition_key(c) else { continue };
                if varied.contains(&k) {
                    continue;
                }
                match shared.get(k) {
                    Some(old) if (old - v).abs() > 1e-12 * old.abs().max(v.abs()) => {
                        return Err(format!(
                            "{name}: {c} differs between cuts; with --vary the other \
                             conditions must be the same for every cut"
                        ))
                    }
                    _ => {
                        shared.insert(k, *v);
                    }
                }
            }
        }
        for (k, v) in &shared {
            common.push(format!("{k}={v:?}"));
        }
        let points = vary.points()?;
        let keys = vary.varies.iter().map(|v| v.key.clone()).collect();
        return Ok((keys, points, vec![None; set.cuts.len()], common));
    }
    let mut keys: Vec<String> = Vec::new();
    for cut in &set.cuts {
        for c in cut.conditions.keys() {
            if let Some(k) = condition_key(c) {
                if !keys.iter().any(|x| x == k) {
                    keys.push(k.to_string());
                }
            }
        }
        if let Some(c) = cut.unknown.iter().find(|c| condition_key(c).is_some()) {
            return Err(format!(
                "{name}: cut `{}`: {c} is unknown, and the scenario needs it: give a design of \
                 it and an axis to compare along, e.g. --vary {}=V1,V2,V3 --along residual_depth \
                 (docs/recordings.md)",
                cut.id,
                condition_key(c).unwrap_or(c)
            ));
        }
    }
    keys.sort();
    let mut points: Vec<Point> = Vec::new();
    let mut of_cut = Vec::new();
    for cut in &set.cuts {
        let mut values = Vec::new();
        for k in &keys {
            let v = cut
                .conditions
                .iter()
                .find(|(c, _)| condition_key(c) == Some(k.as_str()))
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    format!(
                        "{name}: cut `{}` lacks one of the conditions other cuts give ({})",
                        cut.id,
                        keys.join(", ")
                    )
                })?;
            values.push((k.clone(), format!("{v:?}")));
        }
        let p = Point { values };
        let i = points.iter().position(|q| *q == p).unwrap_or_else(|| {
            points.push(p);
            points.len() - 1
        });
        of_cut.push(Some(i));
    }
    Ok((keys, points, of_cut, common))
}

/// Every run the set's cuts (or the design) ask of `scenario` with `sets` is a valid
/// scenario, checked before any is simulated: a cut whose conditions the scenario cannot take
/// (a depth of cut beyond the workpiece) is an error naming the set's file, the cut and the
/// scenario's message, not a failed run found at the end of a batch.
pub fn check_runs(
    set: &RecordingSet,
    scenario: &str,
    sets: &[String],
    vary: &VaryDesign,
) -> Result<(), String> {
    let (_, points, of_cut, common) = plan(set, vary)?;
    let spec = crate::batch::sweep::resolve_spec(scenario).map_err(|e| e.to_string())?;
    let mut all = sets.to_vec();
    all.extend(common);
    for (i, p) in points.iter().enumerate() {
        if let Some(e) = crate::batch::sweep::point_refused(&spec, &all, p) {
            let cuts: Vec<&str> = set
                .cuts
                .iter()
                .zip(&of_cut)
                .filter(|(_, k)| **k == Some(i))
                .map(|(c, _)| c.id.as_str())
                .collect();
            let which = if cuts.is_empty() {
                format!("the design's point {i} ({})", p.overrides().join(" "))
            } else {
                format!("cut(s) {}", cuts.join(", "))
            };
            return Err(format!(
                "{}: {which}: the scenario cannot be run at these conditions: {e}",
                set.path.display()
            ));
        }
    }
    Ok(())
}

/// Plan, run and pair. `out` holds the batch (a sweep directory, resumable).
#[allow(clippy::too_many_arguments)]
pub fn run(
    set: &RecordingSet,
    scenario: &str,
    sets: &[String],
    vary: &VaryDesign,
    along: Option<&str>,
    out: &Path,
    backend: &Backend,
    exe: &Path,
    quiet: bool,
) -> Result<Simulated, String> {
    if !vary.is_empty() && along.is_none() {
        return Err("with --vary give --along AXIS: the measured observable (or condition) the simulated values are interpolated in, e.g. residual_depth".into());
    }
    let mut notes = set.series_notes();
    let (keys, points, of_cut, common) = plan(set, vary)?;
    let unmapped: std::collections::BTreeSet<&String> = set
        .cuts
        .iter()
        .flat_map(|c| c.conditions.keys())
        .filter(|n| condition_key(n).is_none())
        .collect();
    if !unmapped.is_empty() {
        notes.push(format!(
            "conditions the scenario does not take, left as the scenario has them: {}",
            unmapped.into_iter().cloned().collect::<Vec<_>>().join(", ")
        ));
    }
    let mut all_sets = sets.to_vec();
    all_sets.extend(common);
    // Not named after the set: batches at the same conditions are the same batch (reused).
    let design = "the conditions of a recording set's cuts".to_string();
    let sweep = Sweep::open(out, scenario, &all_sets, &design, &keys, points, &[])
        .map_err(|e| e.to_string())?;
    batch::run(&sweep, backend, exe, false, quiet).map_err(|e| e.to_string())?;
    // Each done run as a simulated cut: its conditions and raw summary values.
    let depth_key = "kinematics.depth_of_cut";
    let wanted: std::collections::BTreeSet<&String> =
        set.cuts.iter().flat_map(|c| c.observables.keys()).collect();
    let mut runs: Vec<Option<(BTreeMap<String, f64>, toml::Table)>> = Vec::new();
    for i in 0..sweep.len() {
        let state = sweep.state(i);
        if !matches!(state, PointState::Done(_)) {
            notes.push(format!(
                "point {i} ({}) is {}: {}",
                sweep.points[i].overrides().join(" "),
                state.word(),
                match &state {
                    PointState::Failed(w) | PointState::Invalid(w) => w.as_str(),
                    _ => "",
                }
            ));
            runs.push(None);
            continue;
        }
        let summary = sweep.summary(i)?;
        let conditions = sweep.points[i]
            .values
            .iter()
            .filter_map(|(k, v)| Some((condition_of_key(k), v.parse::<f64>().ok()?)))
            .collect();
        runs.push(Some((conditions, summary)));
    }
    let depth_of = |i: usize| {
        let p = &sweep.points[i];
        p.values
            .iter()
            .find(|(k, _)| k == depth_key)
            .and_then(|(_, v)| v.parse::<f64>().ok())
    };
    // The steady force against depth among runs that agree in every other key.
    let curve = |i: usize, obs: &str| -> Vec<(f64, f64)> {
        let others = |j: usize| -> Vec<&(String, String)> {
            sweep.points[j]
                .values
                .iter()
                .filter(|(k, _)| k != depth_key)
                .collect()
        };
        let mut pts: Vec<(f64, f64)> = (0..sweep.len())
            .filter(|&j| others(j) == others(i))
            .filter_map(|j| {
                let (_, s) = runs[j].as_ref()?;
                Some((depth_of(j)?, summary_value(s, obs)?.0))
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let mut skipped = std::collections::BTreeSet::new();
    let mut sim_cuts = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let Some((conditions, summary)) = run else {
            continue;
        };
        let mut observables = BTreeMap::new();
        for obs in &wanted {
            let Some((v, force)) = summary_value(summary, obs) else {
                skipped.insert(obs.to_string());
                continue;
            };
            let value = if force {
                match depth_of(i) {
                    Some(d) => reduced_force(set, &curve(i, obs), d)?,
                    None => reduced_force(set, &[(1.0, v)], 1.0)?,
                }
            } else {
                v
            };
            observables.insert(obs.to_string(), Measured { value, sigma: None });
        }
        sim_cuts.push((
            i,
            Cut {
                id: format!("run-{i:04}"),
                conditions: conditions.clone(),
                labels: BTreeMap::new(),
                unknown: Vec::new(),
                observables,
                series: None,
            },
        ));
    }
    if !skipped.is_empty() {
        notes.push(format!(
            "observables missing from some runs' summaries (e.g. no periodic shear bands found, \
             no groove in plane strain), left out there: {}",
            skipped.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    let mut series = Vec::new();
    let (pairs, outside) = if vary.is_empty() {
        // Cut by cut: each measured cut against the run at its own conditions.
        let mut pairs = Vec::new();
        for (cut, point) in set.cuts.iter().zip(&of_cut) {
            let Some((i, sim)) = sim_cuts.iter().find(|(i, _)| Some(*i) == *point) else {
                notes.push(format!("cut `{}`: its run did not complete", cut.id));
                continue;
            };
            // The steady force against depth, as for the reduced forces (one point at a unit
            // depth when the runs do not vary it).
            let curve_of = |quantity: &str| match depth_of(*i) {
                Some(d) => (curve(*i, quantity), d),
                None => (
                    runs[*i]
                        .as_ref()
                        .and_then(|(_, s)| summary_value(s, quantity))
                        .map(|(v, _)| vec![(1.0, v)])
                        .unwrap_or_default(),
                    1.0,
                ),
            };
            series_of_cut(set, cut, curve_of, &mut series, &mut notes);
            let condition = cut
                .conditions
                .get("depth_of_cut")
                .or_else(|| cut.conditions.values().next())
                .copied()
                .unwrap_or(0.0);
            for (obs, m) in &cut.observables {
                let Some(s) = sim.observables.get(obs) else {
                    continue;
                };
                pairs.push(Pair {
                    cut: cut.id.clone(),
                    observable: obs.clone(),
                    condition,
                    simulated: s.value,
                    measured: m.value,
                    stated_sigma: m.sigma,
                    group: super::compare::conditions_key(cut),
                });
            }
        }
        (pairs, 0)
    } else {
        let simulated = RecordingSet {
            manifest: set.manifest.clone(),
            cuts: sim_cuts.into_iter().map(|(_, c)| c).collect(),
            path: sweep.dir.clone(),
            derived: Vec::new(),
            notes: Vec::new(),
        };
        super::compare::pairs_between(set, &simulated, along)?
    };
    Ok(Simulated {
        pairs,
        series,
        outside,
        notes,
        sweep,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A set of one cut at 1 µm: peak normal force 1.5 N in its table, and a time series that is
    /// the instrument's record of a steady 2 N (half-sine engagement over 4 ms).
    fn one_cut_set(dir: &Path) -> RecordingSet {
        std::fs::create_dir_all(dir).unwrap();
        let manifest = "name = \"one\"\n\
             [chain]\nsampling_rate = 100000.0\nreduction = { kind = \"peak\" }\n\
             [chain.amplifier]\norder = 2\ncutoff = 5000.0\n\
             [engagement]\nshape = \"half-sine\"\nduration = 0.004\n\
             [reduced]\nfile = \"table.csv\"\ncut_column = \"cut\"\n\
             conditions = [{ name = \"depth_of_cut\", column = \"d_um\", unit = \"um\" }]\n\
             observables = [{ name = \"peak_normal_force\", column = \"fn_N\", unit = \"N\" }]\n\
             [[cuts]]\nid = \"c1\"\n\
             series = { file = \"c1.txt\", time_column = \"t\", time_unit = \"s\", channels = [{ column = \"Fn\", quantity = \"normal_force\", unit = \"N\" }] }\n";
        std::fs::write(dir.join("set.toml"), manifest).unwrap();
        std::fs::write(dir.join("table.csv"), "cut,d_um,fn_N\nc1,1.0,1.5\n").unwrap();
        // A first read with a flat file, to record the 2 N history through the set's chain.
        std::fs::write(dir.join("c1.txt"), "t Fn\n0 0\n0.001 0\n").unwrap();
        let set = RecordingSet::read(&dir.join("set.toml")).unwrap();
        let (t, f) = recorded_series(&set, &[(1e-6, 2.0)], 1e-6, (&[], &[])).unwrap();
        let mut text = String::from("t Fn\n");
        for (t, f) in t.iter().zip(&f) {
            text += &format!("{t:e} {f:e}\n");
        }
        std::fs::write(dir.join("c1.txt"), text).unwrap();
        RecordingSet::read(&dir.join("set.toml")).unwrap()
    }

    #[test]
    fn one_cut_passes_a_runs_steady_force_through_the_chain() {
        let dir = crate::io::scratch_dir::ScratchDir::new("one-cut");
        let set = one_cut_set(&dir);
        let cut = &set.cuts[0];
        let summary = |fn_: f64| -> toml::Table {
            format!("cutting_force = 1.0\nnormal_force = {fn_:e}\n")
                .parse()
                .unwrap()
        };
        let a = one_cut(&set, cut, 1e-6, &summary(2.0));
        assert!(a.notes.is_empty(), "{:?}", a.notes);
        assert_eq!(a.reduced.len(), 1);
        let r = &a.reduced[0];
        assert_eq!(
            (r.observable.as_str(), r.measured),
            ("peak_normal_force", 1.5)
        );
        // The half-sine's peak through a 5 kHz filter over 4 ms: close to the steady force.
        assert!(
            r.simulated > 1.9 && r.simulated < 2.05,
            "peak through the chain {} N",
            r.simulated
        );
        // The chain is linear: twice the force reads twice.
        let b = one_cut(&set, cut, 1e-6, &summary(4.0));
        assert!((b.reduced[0].simulated / r.simulated - 2.0).abs() < 1e-9);
        // The recorded series is this run's record: aligned, correlated, nothing flagged.
        assert_eq!(a.series.len(), 1);
        let s = &a.series[0];
        assert!(s.correlation > 0.999, "correlation {}", s.correlation);
        assert!(s.shift.abs() < 2e-5, "shift {} s", s.shift);
        assert!(s.windows.iter().all(|w| w.z.abs() < 0.1), "{:?}", s.windows);
        assert!(a.series_flags.iter().all(|f| !f), "{:?}", a.series_flags);
        // Twice the force: every engaged window is half the recording too high.
        let engaged: Vec<f64> = b.series[0]
            .windows
            .iter()
            .filter(|w| w.name.starts_with("engagement"))
            .map(|w| w.relative)
            .collect();
        assert!(
            engaged.iter().all(|r| (r + 1.0).abs() < 0.05),
            "{engaged:?}"
        );
        // A depth that is not positive is said so, nothing compared.
        let z = one_cut(&set, cut, 0.0, &summary(2.0));
        assert!(z.reduced.is_empty() && z.notes[0].contains("not positive"));
    }

    /// Conditions the scenario cannot take are found before anything runs: the set's file,
    /// the cut and the scenario's own message (its limit) are named.
    #[test]
    fn cuts_the_scenario_cannot_take_are_refused_before_any_run() {
        let dir = crate::io::scratch_dir::ScratchDir::new("check-runs");
        let set = one_cut_set(&dir);
        let none = VaryDesign::default();
        check_runs(&set, "silk-orthogonal", &[], &none).unwrap();
        std::fs::write(dir.join("table.csv"), "cut,d_um,fn_N\nc1,200.0,1.5\n").unwrap();
        let deep = RecordingSet::read(&dir.join("set.toml")).unwrap();
        let e = check_runs(&deep, "silk-orthogonal", &[], &none).unwrap_err();
        assert!(
            e.contains("set.toml")
                && e.contains("cut(s) c1")
                && e.contains("kinematics.depth_of_cut"),
            "{e}"
        );
    }
}
