//! `swarf compare --scenario`: run the scenario at every measured cut's conditions (a batch
//! through `batch::run`, locally or on Slurm), pass each run's steady forces through the
//! set's measurement chain and reduction, and pair the simulated observables with the
//! measured ones for `compare::locate`.

use super::compare::Pair;
use crate::batch::{self, Backend, Point, PointState, Sweep};
use crate::recording::set::RecordingSet;
use std::path::Path;

/// The scenario key a recording condition sets (SI in both).
pub fn condition_key(name: &str) -> Option<&'static str> {
    match name {
        "depth_of_cut" => Some("kinematics.depth_of_cut"),
        "cutting_speed" => Some("kinematics.cutting_speed"),
        "edge_radius" => Some("tool.edge_radius"),
        _ => None,
    }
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
        "mean_cutting_force" | "cutting_force" => get("cutting_force").map(|v| (v, true)),
        "mean_normal_force" | "normal_force" => get("normal_force").map(|v| (v, true)),
        _ => None,
    }
}

/// What the comparison ran and found.
pub struct Simulated {
    pub pairs: Vec<Pair>,
    /// What was left out and why (unknown conditions, observables the runs do not give).
    pub notes: Vec<String>,
    pub sweep: Sweep,
}

/// A steady force through the chain and its reduction: the force is held over an engagement
/// long enough for the dynamometer and the filter to settle (ten of their time constants,
/// at least a thousand samples), so what comes back is what the instrument reports of a
/// steady cut. A peak reduction needs the engagement's own depth history, which the set
/// does not describe: refused with that said.
fn through_chain(set: &RecordingSet, force: f64) -> Result<f64, String> {
    let c = &set.manifest.chain;
    if matches!(c.reduction, crate::recording::chain::Reduction::Peak) {
        return Err(format!(
            "{}: the set reduces each cut to its peak, which depends on the engagement's depth \
             history (the grain's path in and out), not described in the manifest: compare \
             these observables with --simulated (values made along that engagement)",
            set.path.display()
        ));
    }
    let mut slowest: f64 = 0.0;
    if let Some(d) = &c.dynamometer {
        slowest = slowest.max(1.0 / (d.damping.max(0.01) * d.eigenfrequency));
    }
    if let Some(a) = &c.amplifier {
        slowest = slowest.max(1.0 / a.cutoff);
    }
    // Long enough to settle and to hold the reduction's own window.
    let window_end = match c.reduction {
        crate::recording::chain::Reduction::SteadyMean { after } => after + 10.0 * slowest,
        crate::recording::chain::Reduction::Mean { end, .. } => end,
        crate::recording::chain::Reduction::Peak => 0.0,
    };
    let duration = (10.0 * slowest)
        .max(1000.0 / c.sampling_rate)
        .max(window_end);
    let n = ((duration * c.sampling_rate) as usize + 1).clamp(1000, 2_000_000);
    let (t, f) = crate::recording::chain::engagement_history(duration, n, |_| 1.0, |_| force);
    let (tr, fr) = c.record(&t, &f)?;
    c.reduce(&tr, &fr)
}

/// Plan, run and pair. `out` holds the batch (a sweep directory, resumable).
pub fn run(
    set: &RecordingSet,
    scenario: &str,
    sets: &[String],
    out: &Path,
    backend: &Backend,
    exe: &Path,
    quiet: bool,
) -> Result<Simulated, String> {
    let mut notes = Vec::new();
    // One point per distinct set of known, mapped conditions.
    let mut keys: Vec<String> = Vec::new();
    for cut in &set.cuts {
        for name in cut.conditions.keys() {
            if let Some(k) = condition_key(name) {
                if !keys.iter().any(|x| x == k) {
                    keys.push(k.to_string());
                }
            }
        }
        for name in &cut.unknown {
            if condition_key(name).is_some() {
                return Err(format!(
                    "{}: cut `{}`: {name} is unknown, and the scenario needs it: compare with \
                     --simulated along a measured observable (docs/recordings.md)",
                    set.path.display(),
                    cut.id
                ));
            }
        }
    }
    keys.sort();
    let mut points: Vec<Point> = Vec::new();
    let mut of_cut = Vec::new();
    for cut in &set.cuts {
        let p = Point {
            values: keys
                .iter()
                .map(|k| {
                    let name = cut
                        .conditions
                        .keys()
                        .find(|n| condition_key(n) == Some(k.as_str()));
                    let v = name.and_then(|n| cut.conditions.get(n));
                    (k.clone(), v.map_or("nan".into(), |v| format!("{v:?}")))
                })
                .collect(),
        };
        if p.values.iter().any(|(_, v)| v == "nan") {
            return Err(format!(
                "{}: cut `{}` lacks one of the conditions other cuts give ({})",
                set.path.display(),
                cut.id,
                keys.join(", ")
            ));
        }
        let i = match points.iter().position(|q| *q == p) {
            Some(i) => i,
            None => {
                points.push(p);
                points.len() - 1
            }
        };
        of_cut.push(i);
    }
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
    let design = format!("the cuts of recording set {}", set.manifest.name);
    let sweep =
        Sweep::open(out, scenario, sets, &design, &keys, points, &[]).map_err(|e| e.to_string())?;
    batch::run(&sweep, backend, exe, false, quiet).map_err(|e| e.to_string())?;
    let mut pairs = Vec::new();
    let mut skipped = std::collections::BTreeSet::new();
    for (cut, &i) in set.cuts.iter().zip(&of_cut) {
        let state = sweep.state(i);
        let PointState::Done(_) = state else {
            notes.push(format!(
                "cut `{}`: its run (point {i}) is {}: {}",
                cut.id,
                state.word(),
                match &state {
                    PointState::Failed(w) | PointState::Invalid(w) => w.as_str(),
                    _ => "",
                }
            ));
            continue;
        };
        let path = sweep.run_dir(i).join("summary.toml");
        let summary: toml::Table = std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let condition = cut
            .conditions
            .get("depth_of_cut")
            .or_else(|| cut.conditions.values().next())
            .copied()
            .unwrap_or(0.0);
        for (obs, m) in &cut.observables {
            let Some((v, force)) = summary_value(&summary, obs) else {
                skipped.insert(obs.clone());
                continue;
            };
            let simulated = if force { through_chain(set, v)? } else { v };
            pairs.push(Pair {
                cut: cut.id.clone(),
                observable: obs.clone(),
                condition,
                simulated,
                measured: m.value,
                stated_sigma: m.sigma,
            });
        }
    }
    if !skipped.is_empty() {
        notes.push(format!(
            "observables missing from some runs' summaries (e.g. no periodic shear bands found), left out there: {}",
            skipped.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    Ok(Simulated {
        pairs,
        notes,
        sweep,
    })
}
