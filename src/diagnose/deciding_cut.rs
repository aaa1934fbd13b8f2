//! The extra cut that would decide between two rivals the set cannot tell apart: cuts at
//! conditions the set does not have (beyond its smallest and largest value of each condition
//! and in its widest gap), simulated with the base scenario, the calibrated parameters' steps
//! and both rivals' steps; each rival fitted to the present data predicts them, and the cut
//! where the predictions part most, over their uncertainty, is the one to measure
//! (`rank::discrimination`).

use super::catalogue::Candidate;
use super::diagnosis::{Row, Runner, Values};
use super::rank::{self, ProbeRows, Problem};
use super::simulate;
use crate::recording::set::{Cut, RecordingSet};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;

/// Most extra cuts tried.
const MOST: usize = 6;

/// One extra cut tried.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Proposal {
    /// The condition it changes, its value (SI) and unit.
    pub condition: String,
    pub value: f64,
    pub unit: String,
    /// All its conditions.
    pub conditions: BTreeMap<String, f64>,
    pub divergence: f64,
    pub parallel_after: f64,
}

fn unit(condition: &str) -> &'static str {
    match condition {
        "cutting_speed" => "m/s",
        _ => "m",
    }
}

/// The extra cuts to try: per condition the scenario takes, half the smallest value, 1.5 times
/// the largest, and the geometric middle of the widest gap between present values; the other
/// conditions those of the nearest present cut. Depths below `min_depth` are left out (the
/// discretisation cannot resolve them).
pub fn proposals(set: &RecordingSet, min_depth: f64) -> Vec<(String, f64, Cut)> {
    let mut names: Vec<&String> = set
        .cuts
        .iter()
        .flat_map(|c| c.conditions.keys())
        .filter(|n| simulate::condition_key(n).is_some())
        .collect();
    names.sort();
    names.dedup();
    let mut out: Vec<(String, f64, Cut)> = Vec::new();
    for name in names {
        if set.cuts.iter().any(|c| c.unknown.contains(name)) {
            continue;
        }
        let mut with: Vec<(f64, &Cut)> = set
            .cuts
            .iter()
            .filter_map(|c| Some((*c.conditions.get(name)?, c)))
            .collect();
        with.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (Some(&(lo, lo_cut)), Some(&(hi, hi_cut))) = (with.first(), with.last()) else {
            continue;
        };
        let mut tries = vec![(0.5 * lo, lo_cut), (1.5 * hi, hi_cut)];
        if let Some(w) = with
            .windows(2)
            .filter(|w| w[0].0 > 0.0 && w[1].0 > w[0].0 * 1.2)
            .max_by(|a, b| (a[1].0 / a[0].0).total_cmp(&(b[1].0 / b[0].0)))
        {
            tries.push(((w[0].0 * w[1].0).sqrt(), w[0].1));
        }
        for (v, template) in tries {
            if v <= 0.0 || (name == "depth_of_cut" && v < min_depth) {
                continue;
            }
            let mut conditions = template.conditions.clone();
            conditions.insert(name.clone(), v);
            if out.iter().any(|(_, _, c)| c.conditions == conditions) {
                continue;
            }
            out.push((
                name.clone(),
                v,
                Cut {
                    id: format!("extra-{}", out.len() + 1),
                    conditions,
                    labels: BTreeMap::new(),
                    unknown: Vec::new(),
                    observables: template.observables.clone(),
                    series: None,
                },
            ));
        }
    }
    out.truncate(MOST);
    out
}

/// Simulate the extra cuts and score them; best first. Runs only what the budget leaves
/// (fewer cuts, or none with a note).
#[allow(clippy::too_many_arguments)]
pub(super) fn search(
    run: &mut Runner,
    problem: &Problem,
    rivals: (usize, usize),
    calibrated: &[Candidate],
    candidates: &[Candidate],
    rows: &[Row],
    min_depth: f64,
) -> Result<Vec<Proposal>, String> {
    let mut tries = proposals(run.set, min_depth);
    if tries.is_empty() {
        run.notes
            .push("no extra cut to try: the set's conditions are none the scenario takes".into());
        return Ok(Vec::new());
    }
    let (a, b) = rivals;
    let levers: Vec<&Candidate> = calibrated
        .iter()
        .chain([&candidates[a], &candidates[b]])
        .collect();
    let per_cut =
        run.o.runs.replicates.max(1) * (1 + levers.iter().filter(|c| !c.on_chain()).count());
    let affordable = run.o.runs.budget.saturating_sub(run.made) / per_cut;
    if affordable == 0 {
        run.notes.push(format!(
            "the budget left no runs to look for the cut that would decide ({per_cut} per cut)"
        ));
        return Ok(Vec::new());
    }
    if affordable < tries.len() {
        run.notes.push(format!(
            "the budget allowed {affordable} of the {} extra cuts",
            tries.len()
        ));
        tries.truncate(affordable);
    }
    let mut extra = run.set.clone();
    extra.cuts = tries.iter().map(|(_, _, c)| c.clone()).collect();
    let (base, _) = run.batch("extra cuts", "extra-base", &[], &extra)?;
    let mut columns: Vec<Values> = Vec::new();
    for c in &levers {
        columns.push(run.lever_on(c, c.step, "extra", &extra)?);
    }
    // The noise expected at an extra cut: each observable's median relative noise here.
    let mut relative: BTreeMap<&str, f64> = BTreeMap::new();
    for obs in rows.iter().map(|r| r.observable.as_str()) {
        if relative.contains_key(obs) {
            continue;
        }
        let mut v: Vec<f64> = rows
            .iter()
            .filter(|r| r.observable == obs && r.measured != 0.0)
            .map(|r| r.sigma / r.measured.abs())
            .collect();
        v.sort_by(f64::total_cmp);
        relative.insert(obs, v.get(v.len() / 2).copied().unwrap_or(0.05));
    }
    let ncal = calibrated.len();
    let mut out = Vec::new();
    for (name, value, cut) in &tries {
        let keys: Vec<(String, String)> = base
            .keys()
            .filter(|k| k.0 == cut.id && columns.iter().all(|v| v.contains_key(*k)))
            .cloned()
            .collect();
        if keys.is_empty() {
            run.notes.push(format!(
                "extra cut at {name} = {value:.3e}: its runs gave no value"
            ));
            continue;
        }
        let sigma: Vec<f64> = keys
            .iter()
            .map(|k| {
                let rel = relative.get(k.1.as_str()).copied().unwrap_or(0.05);
                (rel * base[k].abs()).max(1e-300)
            })
            .collect();
        let col = |l: usize| {
            DVector::from_fn(keys.len(), |i, _| {
                let k = &keys[i];
                (columns[l][k] - base[k]) / (levers[l].step * sigma[i])
            })
        };
        let cal = if ncal == 0 {
            DMatrix::zeros(keys.len(), 0)
        } else {
            DMatrix::from_columns(&(0..ncal).map(col).collect::<Vec<_>>())
        };
        let d = rank::discrimination(
            problem,
            a,
            b,
            &ProbeRows {
                calibrated: cal,
                a: col(ncal),
                b: col(ncal + 1),
            },
        );
        out.push(Proposal {
            condition: name.clone(),
            value: *value,
            unit: unit(name).into(),
            conditions: cut.conditions.clone(),
            divergence: d.divergence,
            parallel_after: d.parallel_after,
        });
    }
    out.sort_by(|x, y| y.divergence.total_cmp(&x.divergence));
    Ok(out)
}
