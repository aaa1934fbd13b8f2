//! The shipped real recording sets, run beside the blinded benchmark so that its report shows
//! what the diagnosis says on data nobody planted anything in (issue 18, "Real data"): seed 000's
//! silk cuts diagnosed against the built-in silk scenario, and seed 001's Table 1 compared with
//! the fast-size grain scratches shipped as a simulated set (a 3-D diagnosis of it takes hours
//! here). The sets are built into the binary, as the built-in scenarios are, and written out
//! beside the report before they are read.

use super::comparison::{self, Against};
use super::diagnosis::{self, Diagnosis, Runs};
use crate::recording::set::RecordingSet;
use std::path::{Path, PathBuf};

/// A set's files: (name, text).
type Files = &'static [(&'static str, &'static str)];

const SEED000_SILK: Files = &[
    (
        "recording.toml",
        include_str!("../../assets/recordings/seed000-silk/recording.toml"),
    ),
    (
        "silk.csv",
        include_str!("../../assets/recordings/seed000-silk/silk.csv"),
    ),
];
const SEED001_TABLE1: Files = &[
    (
        "recording.toml",
        include_str!("../../assets/recordings/seed001-table1/recording.toml"),
    ),
    (
        "table1.csv",
        include_str!("../../assets/recordings/seed001-table1/table1.csv"),
    ),
];
const SEED001_FAST_RUNS: Files = &[
    (
        "recording.toml",
        include_str!("../../assets/recordings/seed001-fast-runs/recording.toml"),
    ),
    (
        "runs.csv",
        include_str!("../../assets/recordings/seed001-fast-runs/runs.csv"),
    ),
];

/// The silk diagnosis's numerics: docs/diagnosis.md's command (0.7 µm: the set's 1.5 µm cut is
/// two spacings deep there).
pub const SILK_SETS: [&str; 2] = ["workpiece.spacing=0.7e-6", "kinematics.travel=8e-6"];

/// Seed 000's round-nose tool (its Sec. 2.1: R_c = 0.2 mm; the set's provenance).
pub const SILK_NOSE_RADIUS: f64 = 0.2e-3;
/// Seed 000's simulated cutting speed (its Sec. 3: five times the experiment's).
pub const SILK_SEED_SPEED: f64 = 6.75;
/// Depths of the force-against-depth runs the strip model integrates (m), down to two
/// spacings of `NOSE_SETS` (the scenario check's least), up to the deepest measured cut.
pub const SILK_STRIP_DEPTHS: [f64; 4] = [0.7e-6, 1.0e-6, 1.5e-6, 2.0e-6];
/// The section study's numerics: half the diagnosis's spacing, so that the force against depth
/// reaches 0.7 µm at one resolution.
pub const NOSE_SETS: [&str; 2] = ["workpiece.spacing=0.35e-6", "kinematics.travel=8e-6"];

/// Table 1's 3-D diagnosis (`swarf diagnose bench --table1`): the grain scratches at 1.5 µm
/// over the fast size's 24.5 µm travel (docs/diagnosis.md, "A coarser formulation for Table 1's
/// 3-D diagnosis"; 2–3 h on two cores), the n-th depth with the n-th block.
pub const TABLE1_SETS: [&str; 2] = ["workpiece.spacing=1.5e-6", "kinematics.travel=24.5e-6"];
pub const TABLE1_VARY: [&str; 2] = [
    "kinematics.depth_of_cut=2e-7,5e-7,1e-6,1.5e-6",
    "workpiece.size=[28e-6, 4.5e-6, 20e-6], [28e-6, 4.5e-6, 30e-6], [28e-6, 6e-6, 39e-6], \
     [28e-6, 6e-6, 41e-6]",
];
/// Table 1 gives no depth of cut: compared along the measured cutting force.
pub const TABLE1_ALONG: &str = "peak_cutting_force";

/// What one real set gave.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Real {
    pub set: String,
    /// What was run, with its command-line equivalent.
    pub what: String,
    /// The verdict's or the located mismatch's sentence.
    pub sentence: String,
    /// Fitted parameters ("id = θ ± half-width unit"), fitted to this set.
    pub fitted: Vec<String>,
    /// Training error before and after the refit (σ RMS).
    pub training: Option<(f64, f64)>,
    pub runs: usize,
    pub seconds: f64,
    pub error: Option<String>,
}

impl Real {
    /// The row of a set that was diagnosed: its verdict, fitted parameters and training error.
    fn diagnosed(set: &str, what: String, d: &Diagnosis, seconds: f64) -> Real {
        Real {
            set: set.into(),
            what,
            sentence: d.sentence.clone(),
            fitted: fitted_of(d),
            training: d
                .training_after
                .map(|a| (d.training_before.rms_sigma, a.rms_sigma)),
            runs: d.runs_made,
            seconds,
            error: None,
        }
    }
}

fn write_set(files: Files, dir: &Path) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for (name, text) in files {
        crate::io::RunDir::write_atomic(&dir.join(name), text.as_bytes())
            .map_err(|e| format!("{}: {e}", dir.join(name).display()))?;
    }
    Ok(dir.join("recording.toml"))
}

fn silk(out: &Path, o: &Runs) -> Result<(Diagnosis, PathBuf), String> {
    let root = out.join("seed000-silk");
    let set = RecordingSet::read(&write_set(SEED000_SILK, &root.join("set"))?)?;
    let dir = root.join("diagnosis");
    let d = diagnosis::diagnose(
        &set,
        &diagnosis::Options::plain("silk-orthogonal", &SILK_SETS, dir.clone(), o),
    )?;
    super::verdict_report::write_along(&dir, &d, None)?;
    Ok((d, dir))
}

/// What the comparison itself contributes to seed 000's shortfall (issue 17): the round-nose
/// section against the plane-strain cut, and the paper's simulated speed against the
/// experiment's, from the built-in silk scenario at the diagnosis's numerics.
fn silk_comparison(out: &Path, o: &Runs) -> Result<(String, usize), String> {
    let root = out.join("seed000-silk");
    let set = RecordingSet::read(&write_set(SEED000_SILK, &root.join("set"))?)?;
    let mut measured = Vec::new();
    let mut speeds = Vec::new();
    for c in &set.cuts {
        let (Some(d), Some(v), Some(fs)) = (
            c.conditions.get("depth_of_cut"),
            c.conditions.get("cutting_speed"),
            c.observables.get("specific_cutting_force"),
        ) else {
            continue;
        };
        measured.push((*d, fs.value));
        speeds.push(*v);
    }
    measured.sort_by(|a, b| b.0.total_cmp(&a.0));
    let lab_speed = *speeds
        .first()
        .ok_or("seed 000's set has no cut with a speed, depth and specific cutting force")?;
    if speeds.iter().any(|v| *v != lab_speed) {
        return Err("seed 000's cuts are at more than one speed".into());
    }
    let study = super::nose_study::NoseStudy {
        scenario: "silk-orthogonal".into(),
        sets: NOSE_SETS.iter().map(|s| s.to_string()).collect(),
        radius: SILK_NOSE_RADIUS,
        lab_speed,
        other_speed: SILK_SEED_SPEED,
        strip_depths: SILK_STRIP_DEPTHS.to_vec(),
        measured,
    };
    // Named by what decides its runs, so that a cache from other numerics is not taken for it.
    let what = format!("{study:?}");
    let dir = o.cache.join(format!(
        "seed000-nose-study-{:016x}",
        super::diagnosis::fnv1a(what.as_bytes())
    ));
    let r = study.run(&dir, &o.backend, &o.exe, o.quiet)?;
    r.write(&root)?;
    Ok((r.sentence(), r.runs))
}

fn table1(out: &Path) -> Result<(String, PathBuf), String> {
    let root = out.join("seed001-table1");
    let m = RecordingSet::read(&write_set(SEED001_TABLE1, &root.join("set"))?)?;
    let sim = write_set(SEED001_FAST_RUNS, &root.join("simulated"))?;
    let c = comparison::run(
        &m,
        &Against::Simulated(sim),
        Some("peak_cutting_force"),
        0.05,
    )?;
    let dir = root.join("compare");
    c.write_report(&dir, &m.manifest.name)?;
    Ok((c.located.sentence.clone(), dir))
}

/// Table 1 diagnosed in 3-D at 1.5 µm against the built-in grain scratch.
fn diagnose_table1(out: &Path, o: &Runs) -> Result<(Diagnosis, PathBuf), String> {
    let root = out.join("seed001-table1");
    let set = RecordingSet::read(&write_set(SEED001_TABLE1, &root.join("set"))?)?;
    let dir = root.join("diagnosis");
    let vary: Vec<String> = TABLE1_VARY.iter().map(|v| v.to_string()).collect();
    let opts = diagnosis::Options {
        vary: crate::batch::VaryDesign::parse(&vary, true)?,
        along: Some(TABLE1_ALONG.into()),
        ..diagnosis::Options::plain("grain-scratch", &TABLE1_SETS, dir.clone(), o)
    };
    let d = diagnosis::diagnose(&set, &opts)?;
    super::verdict_report::write_along(&dir, &d, Some(TABLE1_ALONG))?;
    Ok((d, dir))
}

/// A diagnosis's fitted parameters as the table shows them.
fn fitted_of(d: &Diagnosis) -> Vec<String> {
    d.fitted
        .iter()
        .map(|f| {
            let (id, what, theta, unit) = (&f.id, &f.parameter, f.theta, &f.unit);
            if f.half_width_95.is_finite() {
                format!(
                    "{id} ({what}) = {theta:.4e} ± {:.2e} {unit}",
                    f.half_width_95
                )
            } else {
                format!("{id} ({what}) = {theta:.4e} {unit} (on a bound: no interval)")
            }
        })
        .collect()
}

/// Run both real sets (with `table1_diagnosis`, Table 1's 3-D diagnosis too: hours); a
/// failure is reported in its row, not raised.
pub fn run(out: &Path, o: &Runs, table1_diagnosis: bool) -> Vec<Real> {
    let mut rows = Vec::new();
    let t = std::time::Instant::now();
    rows.push(match silk(out, o) {
        Ok((d, dir)) => Real::diagnosed(
            "seed 000's silk cuts (2 cuts)",
            format!(
                "`swarf diagnose --scenario silk-orthogonal --recording \
                 assets/recordings/seed000-silk/recording.toml --set {}` ({})",
                SILK_SETS.join(" --set "),
                dir.display()
            ),
            &d,
            t.elapsed().as_secs_f64(),
        ),
        Err(e) => failed("seed 000's silk cuts", t.elapsed().as_secs_f64(), e),
    });
    let t = std::time::Instant::now();
    rows.push(match silk_comparison(out, o) {
        Ok((sentence, runs)) => Real {
            set: "seed 000: what the comparison itself contributes".into(),
            what: format!(
                "**predicted** (the built-in silk scenario, nothing tuned to the measured values): \
                 plane-strain cuts (--set {}) at {} µm and the set's speed, the round-nose section (R {} mm) \
                 by the strip model on their force against depth, and the measured depths at \
                 {SILK_SEED_SPEED} m/s, seed 000's simulated speed (`diagnose::nose_study`; \
                 seed000-silk/nose-study.json)",
                NOSE_SETS.join(" --set "),
                SILK_STRIP_DEPTHS
                    .iter()
                    .map(|d| format!("{}", d * 1e6))
                    .collect::<Vec<_>>()
                    .join(", "),
                SILK_NOSE_RADIUS * 1e3
            ),
            sentence,
            fitted: Vec::new(),
            training: None,
            runs,
            seconds: t.elapsed().as_secs_f64(),
            error: None,
        },
        Err(e) => failed(
            "seed 000: what the comparison itself contributes",
            t.elapsed().as_secs_f64(),
            e,
        ),
    });
    let t = std::time::Instant::now();
    rows.push(match table1(out) {
        Ok((sentence, dir)) => Real {
            set: "seed 001's Table 1 (20 scratches)".into(),
            what: format!(
                "compared, not diagnosed (**predicted**: the built-in silicon and the fixture \
                 grain, nothing tuned to Table 1): `swarf compare --recording \
                 assets/recordings/seed001-table1/recording.toml --simulated \
                 assets/recordings/seed001-fast-runs/recording.toml --along peak_cutting_force` \
                 ({}); its 3-D diagnosis at 1.5 µm (2–3 h here) runs with --table1",
                dir.display()
            ),
            sentence,
            fitted: Vec::new(),
            training: None,
            runs: 0,
            seconds: t.elapsed().as_secs_f64(),
            error: None,
        },
        Err(e) => failed("seed 001's Table 1", t.elapsed().as_secs_f64(), e),
    });
    if table1_diagnosis {
        let t = std::time::Instant::now();
        rows.push(match diagnose_table1(out, o) {
            Ok((d, dir)) => Real::diagnosed(
                "seed 001's Table 1, diagnosed in 3-D (1.5 µm)",
                format!(
                    "`swarf diagnose --scenario grain-scratch --recording \
                     assets/recordings/seed001-table1/recording.toml --set {} --vary {} --vary \
                     '{}' --together --along {TABLE1_ALONG}` ({})",
                    TABLE1_SETS.join(" --set "),
                    TABLE1_VARY[0],
                    TABLE1_VARY[1],
                    dir.display()
                ),
                &d,
                t.elapsed().as_secs_f64(),
            ),
            Err(e) => failed(
                "seed 001's Table 1, diagnosed in 3-D",
                t.elapsed().as_secs_f64(),
                e,
            ),
        });
    }
    rows
}

fn failed(set: &str, seconds: f64, e: String) -> Real {
    Real {
        set: set.into(),
        what: "failed".into(),
        sentence: String::new(),
        fitted: Vec::new(),
        training: None,
        runs: 0,
        seconds,
        error: Some(e),
    }
}

#[cfg(test)]
mod tests {
    /// The built-in copies of the shipped sets read as the files do, and Table 1's comparison
    /// with the fast-size runs (no run needed) says the normal force is simulated higher.
    #[test]
    fn the_built_in_real_sets_read_and_table_1_is_compared() {
        let dir = crate::io::scratch_dir::ScratchDir::new("real-sets");
        for files in [super::SEED000_SILK, super::SEED001_TABLE1] {
            let path = super::write_set(files, &dir.join(files[1].0)).unwrap();
            crate::recording::set::RecordingSet::read(&path).unwrap();
        }
        let (sentence, report) = super::table1(&dir).unwrap();
        assert!(
            sentence.contains("peak_normal_force is simulated higher than measured"),
            "{sentence}"
        );
        assert!(report.join("report.md").is_file());
    }
}
