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
    /// Recorded as a laboratory records: one dynamometer file per cut (see [`Lab`]) instead of
    /// a table of reduced values; None: the table.
    pub lab: Option<Lab>,
    /// The name the truth's batch goes by, where two sets are recorded from one truth (its
    /// runs made once); None: the set's own name.
    pub truth_of: Option<String>,
    pub seed: u64,
    /// Which realisation of the truth: 0 the truth as set; r ≥ 1 another sample of the same
    /// physics, the tool's start moved by [`REALISATION_SHIFT`]·r of the gap (the process's
    /// chaotic scatter, as a laboratory's second set of the same cuts would differ).
    #[serde(default)]
    pub realisation: usize,
}

/// The relative move of the tool's start per realisation of a truth (beside it, a laboratory
/// replicate cut's 1e-6 per replicate, which stays apart from every realisation's).
pub const REALISATION_SHIFT: f64 = 1e-4;

/// The truth's start-gap override of realisation `r`, replicate cut `k` (None for the first
/// cut of realisation 0: the truth as set).
fn start_gap_set(gap: f64, r: usize, k: usize) -> Option<String> {
    (r > 0 || k > 0).then(|| {
        format!(
            "kinematics.start_gap={:?}",
            gap * (1.0 + REALISATION_SHIFT * r as f64) * (1.0 + 1e-6 * k as f64)
        )
    })
}

/// A laboratory's recording of the cuts: each condition cut `replicates` times (all conditions
/// once, then again), each cut one force file of both channels sampled at `sampling_rate`:
/// quiet for `quiet` s, the cut for `cut` s (the recorded level, rising over half a millisecond),
/// quiet again; a tare (the amplifier's zero, not reset) and a drift across the file, each
/// normal with the given standard deviation relative to the observable's mean; sample noise of
/// `sample_noise` relative to the mean through the real amplifier (a Butterworth of order 2 at
/// `real_cutoff` Hz, where the manifest states `stated_cutoff`). The dynamometer's normal channel
/// is written with the opposite sign (its z axis points into the workpiece), as the manifest
/// says. The cut-to-cut scatter is the plan's `noise`, each file's level drawn apart; the manifest
/// states no uncertainty.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Lab {
    pub replicates: usize,
    pub sampling_rate: f64,
    pub quiet: f64,
    pub cut: f64,
    pub tare: f64,
    pub in_file_drift: f64,
    pub sample_noise: f64,
    pub real_cutoff: f64,
    pub stated_cutoff: f64,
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

/// The unit a condition is written in.
fn unit_of(name: &str) -> &'static str {
    match name {
        "depth_of_cut" | "edge_radius" | "cut_length_before" => "m",
        "cutting_speed" => "m/s",
        _ => "-",
    }
}

/// The levels the real chain records of cut `i` (in the order recorded) whose truth values
/// are `v`: the gain, the cross-talk, the offset, the drift from cut to cut and the noise
/// (drawn from `rng`, one draw per observable, in their order).
fn recorded_levels(plan: &Plan, v: &[f64], means: &[f64], i: usize, rng: &mut StdRng) -> Vec<f64> {
    let cutting = plan
        .observables
        .iter()
        .position(|o| o.contains("cutting_force") && !o.contains("specific"));
    v.iter()
        .enumerate()
        .map(|(k, x)| {
            let m = means[k];
            let talk = match cutting {
                Some(j) if plan.observables[k].contains("normal_force") => plan.crosstalk * v[j],
                _ => 0.0,
            };
            plan.gain * (x + talk)
                + plan.offset * m
                + plan.drift * m * i as f64
                + plan.noise * x.abs() * normal(rng)
        })
        .collect()
}

/// The set as a table of reduced values with the stated uncertainty; the manifest's path.
fn write_table(
    plan: &Plan,
    names: &[String],
    values: &[Vec<f64>],
    means: &[f64],
    stated: &[BTreeMap<String, f64>],
    rng: &mut StdRng,
    set_dir: &Path,
) -> Result<PathBuf, String> {
    let mut csv = String::from("cut");
    for c in names {
        csv += &format!(",{c}");
    }
    for o in &plan.observables {
        csv += &format!(",{o}_N");
    }
    csv += "\n";
    for (i, (v, c)) in values.iter().zip(stated).enumerate() {
        csv += &format!("cut-{i:02}");
        for name in names {
            let x = c
                .get(name)
                .ok_or_else(|| format!("synthetic set {}: cut {i} states no {name}", plan.name))?;
            csv += &format!(",{x:e}");
        }
        for recorded in recorded_levels(plan, v, means, i, rng) {
            csv += &format!(",{recorded:e}");
        }
        csv += "\n";
    }
    let mut toml = format!(
        "# Synthetic recording set (swarf diagnose's generator; its answer key is kept apart).\n\
         name = \"{}\"\ndescription = \"synthetic cuts of {}\"\n\n[chain]\nsampling_rate = 250000.0\n\
         reduction = {{ kind = \"steady-mean\", after = 0.0 }}\n\n[reduced]\nfile = \"table.csv\"\n\
         cut_column = \"cut\"\nconditions = [\n",
        plan.name, plan.scenario
    );
    for c in names {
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
    Ok(manifest)
}

/// The set as a laboratory records it ([`Lab`]): a force file per cut, the manifest naming
/// each with its conditions and channels, no reduced values and no stated uncertainty.
#[allow(clippy::too_many_arguments)]
fn write_lab(
    plan: &Plan,
    lab: &Lab,
    names: &[String],
    replicas: &[Vec<Vec<f64>>],
    means: &[f64],
    stated: &[BTreeMap<String, f64>],
    rng: &mut StdRng,
    set_dir: &Path,
) -> Result<PathBuf, String> {
    use crate::recording::chain::{FilterKind, LowPass, MeasurementChain, Reduction};
    let (ic, inn) = (
        plan.observables
            .iter()
            .position(|o| o == "mean_cutting_force"),
        plan.observables
            .iter()
            .position(|o| o == "mean_normal_force"),
    );
    let (Some(ic), Some(inn)) = (ic, inn) else {
        return Err(format!(
            "synthetic set {}: a laboratory's files hold mean_cutting_force and mean_normal_force",
            plan.name
        ));
    };
    let real = MeasurementChain {
        dynamometer: None,
        amplifier: Some(LowPass {
            kind: FilterKind::Butterworth,
            order: 2,
            cutoff: lab.real_cutoff,
        }),
        sampling_rate: lab.sampling_rate,
        reduction: Reduction::SteadyMean { after: 0.005 },
    };
    let total = 2.0 * lab.quiet + lab.cut;
    let n = (total * lab.sampling_rate) as usize;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / lab.sampling_rate).collect();
    let ramp = 5e-4;
    let on = |x: f64| {
        ((x - lab.quiet) / ramp).clamp(0.0, 1.0)
            * ((lab.quiet + lab.cut - x) / ramp).clamp(0.0, 1.0)
    };
    let mut toml = format!(
        "# Synthetic recording set (swarf diagnose's generator; its answer key is kept apart),\n\
         # recorded as a laboratory records: one dynamometer file per cut, as a Windows\n\
         # instrument exports it (settings above the columns, tabs, decimal commas, Windows-1252).\n\
         name = \"{}\"\ndescription = \"synthetic cuts of {}, each condition cut {} times\"\n\n\
         [chain]\nsampling_rate = {:?}\nreduction = {{ kind = \"steady-mean\", after = 0.005 }}\n\n\
         [chain.amplifier]\nkind = \"butterworth\"\norder = 2\ncutoff = {:?}\n",
        plan.name, plan.scenario, lab.replicates, lab.sampling_rate, lab.stated_cutoff
    );
    let per = stated.len();
    // Each replicate cut is a realisation of its own: one missing is a fault, not a copy.
    if replicas.len() != lab.replicates {
        return Err(format!(
            "synthetic set {}: {} truth realisation(s) for {} replicate cuts of each condition",
            plan.name,
            replicas.len(),
            lab.replicates
        ));
    }
    for (r, values) in replicas.iter().enumerate() {
        for (i, (v, c)) in values.iter().zip(stated).enumerate() {
            let j = r * per + i;
            let level = recorded_levels(plan, v, means, j, rng);
            let mut channel = |k: usize| -> Result<Vec<f64>, String> {
                let m = means[k];
                let (tare, drift) = (
                    lab.tare * m * normal(rng),
                    lab.in_file_drift * m * normal(rng) / total,
                );
                let f: Vec<f64> = t
                    .iter()
                    .map(|&x| level[k] * on(x) + lab.sample_noise * m * normal(rng))
                    .collect();
                let (_, y) = real.record(&t, &f)?;
                Ok(y.iter()
                    .zip(&t)
                    .map(|(y, x)| y + tare + drift * x)
                    .collect())
            };
            let (fc, fnn) = (channel(ic)?, channel(inn)?);
            let file = format!("cut-{j:02}.txt");
            let text = instrument_export(&format!("cut-{j:02}"), lab.sampling_rate, &t, &fc, &fnn);
            crate::io::RunDir::write_atomic(&set_dir.join(&file), &text)
                .map_err(|e| format!("{}: {e}", set_dir.display()))?;
            let conds: Vec<String> = names
                .iter()
                .map(|name| {
                    c.get(name)
                        .map(|x| format!("{name} = \"{x:e} {}\"", unit_of(name)))
                        .ok_or_else(|| {
                            format!("synthetic set {}: cut {i} states no {name}", plan.name)
                        })
                })
                .collect::<Result<_, _>>()?;
            toml += &format!(
                "\n[[cuts]]\nid = \"cut-{j:02}\"\nconditions = {{ {} }}\nseries = {{ file = \"{file}\", \
                 time_column = \"Time\", time_unit = \"ms\", channels = [\
                 {{ column = \"Fx\", quantity = \"cutting_force\", unit = \"N\" }}, \
                 {{ column = \"Fz\", quantity = \"normal_force\", unit = \"N\", sign = -1 }}] }}\n",
                conds.join(", ")
            );
        }
    }
    let manifest = set_dir.join("recording.toml");
    crate::io::RunDir::write_atomic(&manifest, toml.as_bytes())
        .map_err(|e| format!("{}: {e}", manifest.display()))?;
    Ok(manifest)
}

/// A cut's force file as a Windows instrument's export writes it: lines of settings above the
/// column names (with `±` and `µ`), a row of units under the names, tabs between cells,
/// decimal commas, CRLF line ends, in Windows-1252 (not UTF-8), the normal force in the
/// dynamometer's axis (the sign reversed).
/// The digits are those of `{:.6e}`, so the reader gets the same numbers as from a plain CSV.
fn instrument_export(id: &str, fs: f64, t: &[f64], fc: &[f64], fnn: &[f64]) -> Vec<u8> {
    let decimal = |v: f64| format!("{v:.6e}").replace('.', ",").replace('e', "E");
    let mut text = format!(
        "Multichannel measurement\tsynthetic dynamometer export\r\nMeasurement\t{id}\r\n\
         Sampling rate\t{} Hz\r\nRange Fx\t±500 N\r\nRange Fz\t±500 N\r\n\
         Sensitivity\t-7,8 pC/N (µ-range)\r\nTime\tFx\tFz\r\nms\tN\tN\r\n",
        fs.to_string().replace('.', ",")
    );
    for ((x, a), b) in t.iter().zip(fc).zip(fnn) {
        text += &format!(
            "{}\t{}\t{}\r\n",
            format!("{:.5}", x * 1e3).replace('.', ","),
            decimal(*a),
            decimal(-b)
        );
    }
    encoding_rs::WINDOWS_1252.encode(&text).0.into_owned()
}

/// The truth's runs at the plan's points with `sets` (resumable in `work`), and each run's
/// observables in the plan's order.
#[allow(clippy::too_many_arguments)]
fn truth_values(
    plan: &Plan,
    sets: &[String],
    keys: &[String],
    points: Vec<Point>,
    work: &Path,
    backend: &Backend,
    exe: &Path,
    quiet: bool,
) -> Result<Vec<Vec<f64>>, String> {
    let sweep = Sweep::open(
        work,
        &plan.scenario,
        sets,
        &format!(
            "truth of synthetic set {}",
            plan.truth_of.as_deref().unwrap_or(&plan.name)
        ),
        keys,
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
        let s = sweep.summary(i)?;
        values.push(
            plan.observables
                .iter()
                .map(|o| summary_force(&s, o).ok_or_else(|| format!("{}: no {o}", path.display())))
                .collect::<Result<_, _>>()?,
        );
    }
    Ok(values)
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
    // The truth's gap, for another realisation or a laboratory's replicate cut.
    let gap = if plan.realisation > 0 || plan.lab.is_some() {
        crate::scenario::load(&plan.scenario, &plan.truth_sets)
            .map_err(|e| format!("synthetic set {}: {e}", plan.name))?
            .scenario
            .start_gap()
    } else {
        0.0
    };
    let sets_of = |k: usize| -> Vec<String> {
        let mut sets = plan.truth_sets.clone();
        sets.extend(start_gap_set(gap, plan.realisation, k));
        sets
    };
    let values = truth_values(
        plan,
        &sets_of(0),
        &keys,
        points.clone(),
        work,
        backend,
        exe,
        quiet,
    )?;
    // A laboratory's replicate cut is another realisation of the process: its own truth runs,
    // the tool's start moved by 1e-6 of the gap per replicate (the runs' chaotic scatter, as
    // the diagnosis's own replicate batch), beside the first's folder.
    let mut replicas = vec![values.clone()];
    if let Some(lab) = &plan.lab {
        for k in 1..lab.replicates {
            let name = work
                .file_name()
                .map_or_else(|| "truth".into(), |n| n.to_string_lossy().to_string());
            replicas.push(truth_values(
                plan,
                &sets_of(k),
                &keys,
                points.clone(),
                &work.with_file_name(format!("{name}-replicate-{k}")),
                backend,
                exe,
                quiet,
            )?);
        }
    }
    let mut rng = StdRng::seed_from_u64(plan.seed);
    let n = values.len() as f64;
    let means: Vec<f64> = (0..plan.observables.len())
        .map(|k| values.iter().map(|v| v[k].abs()).sum::<f64>() / n)
        .collect();
    let stated = plan.stated_conditions.as_ref().unwrap_or(&plan.conditions);
    if stated.len() != plan.conditions.len() {
        return Err(format!(
            "synthetic set {}: {} stated conditions for {} cuts",
            plan.name,
            stated.len(),
            plan.conditions.len()
        ));
    }
    std::fs::create_dir_all(set_dir).map_err(|e| format!("{}: {e}", set_dir.display()))?;
    let manifest = match &plan.lab {
        None => write_table(plan, &names, &values, &means, stated, &mut rng, set_dir)?,
        Some(lab) => write_lab(
            plan, lab, &names, &replicas, &means, stated, &mut rng, set_dir,
        )?,
    };
    if let Some(p) = key_path.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let key = serde_json::to_string_pretty(plan).map_err(|e| e.to_string())?;
    crate::io::RunDir::write_atomic(key_path, key.as_bytes())
        .map_err(|e| format!("{}: {e}", key_path.display()))?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::set::RecordingSet;

    /// Realisation 0's first cut is the truth as set; its replicate cuts keep the start gaps
    /// they were first made with (1e-6 of the gap per replicate); another realisation's cuts
    /// start elsewhere than any of realisation 0's.
    #[test]
    fn each_realisation_starts_the_tool_apart() {
        let gap = 2.5e-6;
        assert_eq!(start_gap_set(gap, 0, 0), None);
        assert_eq!(
            start_gap_set(gap, 0, 1).unwrap(),
            format!("kinematics.start_gap={:?}", gap * (1.0 + 1e-6))
        );
        let mut all: Vec<String> = (0..3)
            .flat_map(|r| (0..3).filter_map(move |k| start_gap_set(gap, r, k)))
            .collect();
        let n = all.len();
        all.sort();
        all.dedup();
        assert_eq!(
            all.len(),
            n,
            "two cuts of different realisations start alike"
        );
    }

    /// The laboratory's files, read back by the recording set's reader: every cut reduced to
    /// its recorded level within its own standard error (tare, drift across the file and the
    /// filtered noise taken out), the replicates leaving their error to the replicates' scatter.
    #[test]
    fn a_laboratorys_files_read_back_to_the_levels_recorded() {
        let dir = crate::io::scratch_dir::ScratchDir::new("synth-lab");
        let conditions: Vec<BTreeMap<String, f64>> = [(3.0, 2e-6), (9.0, 4e-6)]
            .iter()
            .map(|&(v, d)| {
                BTreeMap::from([
                    ("cutting_speed".to_string(), v),
                    ("depth_of_cut".to_string(), d),
                ])
            })
            .collect();
        let plan = Plan {
            name: "lab".into(),
            scenario: "silk-orthogonal".into(),
            truth_sets: Vec::new(),
            planted: Vec::new(),
            conditions: conditions.clone(),
            observables: vec!["mean_cutting_force".into(), "mean_normal_force".into()],
            noise: 0.0,
            stated: 0.02,
            gain: 1.03,
            offset: 0.005,
            drift: 0.002,
            crosstalk: 0.0,
            stated_conditions: None,
            lab: Some(crate::diagnose::bench::LAB),
            truth_of: None,
            seed: 5,
            realisation: 0,
        };
        let values = vec![vec![1.0e-3, 0.2e-3], vec![2.5e-3, 0.3e-3]];
        // The replicate cuts' own realisation of the process, a little apart.
        let again = vec![vec![1.02e-3, 0.21e-3], vec![2.46e-3, 0.29e-3]];
        let means = [1.75e-3, 0.25e-3];
        let names = vec!["cutting_speed".to_string(), "depth_of_cut".to_string()];
        let mut rng = StdRng::seed_from_u64(plan.seed);
        let lab = plan.lab.clone().unwrap();
        let manifest = write_lab(
            &plan,
            &lab,
            &names,
            &[values.clone(), again.clone()],
            &means,
            &conditions,
            &mut rng,
            &dir,
        )
        .unwrap();
        // A replicate cut without a realisation of its own is refused, not copied.
        let one = write_lab(
            &plan,
            &lab,
            &names,
            std::slice::from_ref(&values),
            &means,
            &conditions,
            &mut StdRng::seed_from_u64(plan.seed),
            &dir.join("one"),
        );
        assert!(
            one.as_ref()
                .is_err_and(|e| e.contains("1 truth realisation(s) for 2 replicate cuts")),
            "{one:?}"
        );
        // Written as a Windows instrument exports (not UTF-8), read as such.
        let bytes = std::fs::read(dir.join("cut-00.txt")).unwrap();
        assert!(std::str::from_utf8(&bytes).is_err() && bytes.contains(&b'\t'));
        let set = RecordingSet::read(&manifest).unwrap();
        assert_eq!(set.cuts.len(), 4, "{}", set.describe());
        assert!(set.notes.is_empty(), "{:?}", set.notes);
        for (j, cut) in set.cuts.iter().enumerate() {
            let v = if j < 2 { &values[j] } else { &again[j - 2] };
            for (k, name) in ["mean_cutting_force", "mean_normal_force"]
                .iter()
                .enumerate()
            {
                let level = 1.03 * v[k] + 0.005 * means[k] + 0.002 * means[k] * j as f64;
                let m = cut.observables[*name];
                assert_eq!(m.sigma, None, "replicates leave the error to their scatter");
                let d = set
                    .derived
                    .iter()
                    .find(|d| d.cut == cut.id && d.observable == *name)
                    .unwrap();
                assert!(
                    (m.value - level).abs() < 4.0 * d.reduced.sigma,
                    "{} {name}: {} against {level} ± {}",
                    cut.id,
                    m.value,
                    d.reduced.sigma
                );
                // The within-file error is small against the level: under 1 %.
                assert!(d.reduced.sigma < 0.01 * level, "{}", d.reduced.sigma);
            }
        }
    }
}
