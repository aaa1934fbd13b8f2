//! The generator of synthetic recording sets, apart from the diagnosis: a truth scenario (a
//! planted mechanism as ordinary scenario options, usually at a finer resolution than the
//! diagnosis uses) run at a design of conditions, its steady forces passed through a measurement
//! chain other than the one the manifest states (an amplifier gain error, an offset, a slow
//! drift from cut to cut, noise), written as a recording set (manifest + CSV, the format of
//! docs/recordings.md) and, apart from it, the answer key. Nothing of the diagnosis is used.

use super::simulate::condition_key;
use crate::batch::{self, Backend, Point, PointState, Sweep};
use rand::{rngs::StdRng, Rng, SeedableRng};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What to synthesise.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Plan {
    pub name: String,
    pub scenario: String,
    /// Overrides of the truth: resolution and the planted mechanism(s).
    pub truth_sets: Vec<String>,
    /// What was planted, for the key: (mechanism id, scenario options).
    pub planted: Vec<(String, Vec<String>)>,
    /// Per cut, its conditions by recording name (SI): depth_of_cut, cutting_speed, ...
    pub conditions: Vec<BTreeMap<String, f64>>,
    /// Force observables recorded (mean_cutting_force, mean_normal_force).
    pub observables: Vec<String>,
    /// Noise of each value, relative to it (one standard deviation).
    pub noise: f64,
    /// The uncertainty the manifest states, relative to each observable's mean.
    pub stated: f64,
    /// The real chain's gain over the nominal one (1: none).
    pub gain: f64,
    /// Offset relative to the observable's mean (the amplifier's zero).
    pub offset: f64,
    /// Drift per cut in the order recorded, relative to the mean.
    pub drift: f64,
    /// Cross-talk of the dynamometer: this share of the cutting force appears in the normal
    /// channel (an effect of the chain that no candidate models).
    pub crosstalk: f64,
    /// The conditions the manifest states, when they differ from those the truth ran at (an
    /// error of the stated cutting speed); None: the truth's.
    pub stated_conditions: Option<Vec<BTreeMap<String, f64>>>,
    pub seed: u64,
}

fn normal(rng: &mut StdRng) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn summary_force(summary: &toml::Table, observable: &str) -> Option<f64> {
    let key = match observable {
        "mean_cutting_force" | "cutting_force" => "cutting_force",
        "mean_normal_force" | "normal_force" => "normal_force",
        "specific_cutting_force" => "specific_cutting_force",
        _ => return None,
    };
    summary.get(key).and_then(|v| v.as_float())
}

/// Run the truth and write the set into `set_dir` (recording.toml, table.csv) and the answer key
/// to `key_path`. `work` holds the truth's batch (resumable).
pub fn generate(
    plan: &Plan,
    set_dir: &Path,
    key_path: &Path,
    work: &Path,
    backend: &Backend,
    exe: &Path,
    quiet: bool,
) -> Result<PathBuf, String> {
    let names: Vec<String> = plan
        .conditions
        .first()
        .map(|c| c.keys().cloned().collect())
        .unwrap_or_default();
    let keys: Vec<String> = names
        .iter()
        .map(|n| {
            condition_key(n).map(str::to_string).ok_or_else(|| {
                format!(
                    "synthetic set {}: condition {n} has no scenario key",
                    plan.name
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let points: Vec<Point> = plan
        .conditions
        .iter()
        .map(|c| Point {
            values: names
                .iter()
                .zip(&keys)
                .map(|(n, k)| (k.clone(), format!("{:?}", c[n])))
                .collect(),
        })
        .collect();
    let sweep = Sweep::open(
        work,
        &plan.scenario,
        &plan.truth_sets,
        &format!("truth of synthetic set {}", plan.name),
        &keys,
        points,
        &[],
    )
    .map_err(|e| e.to_string())?;
    batch::run(&sweep, backend, exe, false, quiet).map_err(|e| e.to_string())?;
    let mut values: Vec<Vec<f64>> = Vec::new();
    for i in 0..sweep.len() {
        match sweep.state(i) {
            PointState::Done(_) => {}
            PointState::Failed(w) | PointState::Invalid(w) => {
                return Err(format!(
                    "synthetic set {}: truth run {i} did not complete: {w}",
                    plan.name
                ))
            }
            s => {
                return Err(format!(
                    "synthetic set {}: truth run {i} did not complete ({})",
                    plan.name,
                    s.word()
                ))
            }
        }
        let path = sweep.run_dir(i).join("summary.toml");
        let s: toml::Table = std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        values.push(
            plan.observables
                .iter()
                .map(|o| summary_force(&s, o).ok_or_else(|| format!("{}: no {o}", path.display())))
                .collect::<Result<_, _>>()?,
        );
    }
    let mut rng = StdRng::seed_from_u64(plan.seed);
    let n = values.len() as f64;
    let means: Vec<f64> = (0..plan.observables.len())
        .map(|k| values.iter().map(|v| v[k].abs()).sum::<f64>() / n)
        .collect();
    let mut csv = String::from("cut");
    for c in &names {
        csv += &format!(",{c}");
    }
    for o in &plan.observables {
        csv += &format!(",{o}_N");
    }
    csv += "\n";
    let stated = plan.stated_conditions.as_ref().unwrap_or(&plan.conditions);
    if stated.len() != plan.conditions.len() {
        return Err(format!(
            "synthetic set {}: {} stated conditions for {} cuts",
            plan.name,
            stated.len(),
            plan.conditions.len()
        ));
    }
    let cutting = plan
        .observables
        .iter()
        .position(|o| o.contains("cutting_force") && !o.contains("specific"));
    for (i, (v, c)) in values.iter().zip(stated).enumerate() {
        csv += &format!("cut-{i:02}");
        for name in &names {
            let x = c
                .get(name)
                .ok_or_else(|| format!("synthetic set {}: cut {i} states no {name}", plan.name))?;
            csv += &format!(",{x:e}");
        }
        for (k, x) in v.iter().enumerate() {
            let m = means[k];
            let talk = match cutting {
                Some(j) if plan.observables[k].contains("normal_force") => plan.crosstalk * v[j],
                _ => 0.0,
            };
            let recorded = plan.gain * (x + talk)
                + plan.offset * m
                + plan.drift * m * i as f64
                + plan.noise * x.abs() * normal(&mut rng);
            csv += &format!(",{recorded:e}");
        }
        csv += "\n";
    }
    std::fs::create_dir_all(set_dir).map_err(|e| format!("{}: {e}", set_dir.display()))?;
    let unit_of = |name: &str| match name {
        "depth_of_cut" | "edge_radius" | "cut_length_before" => "m",
        "cutting_speed" => "m/s",
        _ => "-",
    };
    let mut toml = format!(
        "# Synthetic recording set (swarf diagnose's generator; its answer key is kept apart).\n\
         name = \"{}\"\ndescription = \"synthetic cuts of {}\"\n\n[chain]\nsampling_rate = 250000.0\n\
         reduction = {{ kind = \"steady-mean\", after = 0.0 }}\n\n[reduced]\nfile = \"table.csv\"\n\
         cut_column = \"cut\"\nconditions = [\n",
        plan.name, plan.scenario
    );
    for c in &names {
        toml += &format!(
            "  {{ name = \"{c}\", column = \"{c}\", unit = \"{}\" }},\n",
            unit_of(c)
        );
    }
    toml += "]\nobservables = [\n";
    for (k, o) in plan.observables.iter().enumerate() {
        toml += &format!(
            "  {{ name = \"{o}\", column = \"{o}_N\", unit = \"N\", uncertainty = {:e} }},\n",
            plan.stated * means[k]
        );
    }
    toml += "]\n";
    let manifest = set_dir.join("recording.toml");
    crate::io::RunDir::write_atomic(&set_dir.join("table.csv"), csv.as_bytes())
        .map_err(|e| format!("{}: {e}", set_dir.display()))?;
    crate::io::RunDir::write_atomic(&manifest, toml.as_bytes())
        .map_err(|e| format!("{}: {e}", manifest.display()))?;
    if let Some(p) = key_path.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let key = serde_json::to_string_pretty(plan).map_err(|e| e.to_string())?;
    crate::io::RunDir::write_atomic(key_path, key.as_bytes())
        .map_err(|e| format!("{}: {e}", key_path.display()))?;
    Ok(manifest)
}
