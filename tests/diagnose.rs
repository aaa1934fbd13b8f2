//! `swarf diagnose` on synthetic sets where the answer is known, at a small size: the truth
//! (finer spacing, a planted mechanism) is made by the generator apart from the diagnosis and
//! recorded through a chain other than the nominal one (gain error, offset, drift, noise);
//! the diagnosis sees only the set and the base scenario. The diagnoses share one cache of
//! batches, so the base and finite-difference runs are made once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use swarf::batch::Backend;
use swarf::diagnose::diagnosis::{self, Diagnosis, Options};
use swarf::diagnose::synth::{self, Plan};
use swarf::recording::set::RecordingSet;

const SCENARIO: &str = "silk-orthogonal";
/// The diagnosis's resolution (coarse) and the truth's (finer).
/// Both state the decay speed of speed-dependent friction (4 m/s), which the candidate's Δμ uses.
const COARSE: [&str; 3] = [
    "workpiece.spacing=1e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
];
/// The truth: the same numerics with the tool's start moved by a thousandth of a spacing (a
/// chaotic replicate, so the truth is not the diagnosis's own base run), the diagnosis told so
/// (no resolution check). At this size the discretisation error (about 7 % of the cutting
/// force and 20 % of the normal force against a 0.8 × spacing run) would hide every planted
/// mechanism: the truth at another resolution is issue 18's benchmark.
const TRUTH: [&str; 4] = [
    "workpiece.spacing=1e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
    "kinematics.start_gap=1.001e-6",
];

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_swarf"))
}

fn root() -> PathBuf {
    // SWARF_DIAGNOSE_TEST_DIR keeps the batches between runs of the test (they are reused).
    let d = std::env::var_os("SWARF_DIAGNOSE_TEST_DIR").map_or_else(
        || std::env::temp_dir().join(format!("swarf-diagnose-test-{}", std::process::id())),
        PathBuf::from,
    );
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn conditions() -> Vec<BTreeMap<String, f64>> {
    let mut c = Vec::new();
    for speed in [3.0, 9.0] {
        for depth in [2.0e-6, 3.0e-6, 4.0e-6] {
            c.push(BTreeMap::from([
                ("cutting_speed".to_string(), speed),
                ("depth_of_cut".to_string(), depth),
            ]));
        }
    }
    c
}

fn case(root: &Path, name: &str, planted: &[(&str, &[&str])], seed: u64) -> Diagnosis {
    let mut truth: Vec<String> = TRUTH.iter().map(|s| s.to_string()).collect();
    for (_, o) in planted {
        truth.extend(o.iter().map(|s| s.to_string()));
    }
    let plan = Plan {
        name: name.into(),
        scenario: SCENARIO.into(),
        truth_sets: truth,
        planted: planted
            .iter()
            .map(|(id, o)| (id.to_string(), o.iter().map(|s| s.to_string()).collect()))
            .collect(),
        conditions: conditions(),
        observables: vec!["mean_cutting_force".into(), "mean_normal_force".into()],
        noise: 0.02,
        stated: 0.02,
        gain: 1.03,
        offset: 0.005,
        drift: 0.002,
        seed,
    };
    let backend = Backend::Local { jobs: 2 };
    let set_dir = root.join(name).join("set");
    let key = root.join("keys").join(format!("{name}.json"));
    let manifest = synth::generate(
        &plan,
        &set_dir,
        &key,
        &root.join(name).join("truth"),
        &backend,
        &exe(),
        true,
    )
    .unwrap();
    let set = RecordingSet::read(&manifest).unwrap();
    let o = Options {
        scenario: SCENARIO.into(),
        sets: COARSE.iter().map(|s| s.to_string()).collect(),
        vary: Vec::new(),
        along: None,
        calibrated: Vec::new(),
        budget: 200,
        resolution_check: false,
        out: root.join(name).join("diagnosis"),
        cache: root.join("cache"),
        backend,
        exe: exe(),
        quiet: true,
    };
    let d = diagnosis::diagnose(&set, &o).unwrap();
    swarf::diagnose::verdict_report::write_diagnosis(&o.out, &d, "depth_of_cut", 1e6, "µm")
        .unwrap();
    eprintln!("{name}: {} | {:?}", d.sentence, d.verdict_ids);
    for s in &d.ranked {
        eprintln!(
            "  {:18} score {:7.2} p_adj {:.2e} explained {:.2} theta {:.3e}",
            s.candidate.id, s.score, s.p_adjusted, s.explained, s.theta_linear
        );
    }
    d
}

/// The planted cases. The suite runs the null and the edge radius (about four minutes on two
/// cores); SWARF_DIAGNOSE_ALL=1 runs all eight (about eight minutes), whose verdicts are in
/// docs/diagnosis.md: at this size several are missed, and the assertions below hold for all
/// eight only where they are marked so.
const CASES: [(&str, &[&str]); 8] = [
    ("null", &[]),
    ("edge-radius", &["tool.edge_radius=0.4e-6"]),
    ("friction", &["contact.friction=0.4"]),
    ("friction-speed", &["contact.friction_speed_drop=0.6"]),
    ("rate-hardening", &["material.cs.d=60.0"]),
    (
        "strain-hardening",
        &["material.bilinear.tangent_modulus=0.8e9"],
    ),
    (
        "ductile-damage",
        &[
            "material.damage.kind=\"failure-strain\"",
            "material.damage.failure_strain=0.8",
        ],
    ),
    ("compliance", &["tool.compliance=0.8e-3"]),
];

/// A null (only the chain's gain, offset, drift and noise) comes out as nothing missing; a
/// planted edge radius (ploughing) is ranked first and named, and its refit, confirmed by a
/// run, lowers the training error.
#[test]
fn planted_cases_and_a_null_at_a_small_size() {
    let root = root();
    let all = std::env::var_os("SWARF_DIAGNOSE_ALL").is_some();
    let mut results = Vec::new();
    for (k, (id, planted)) in CASES.iter().enumerate() {
        if !all && k > 1 {
            break;
        }
        let p: Vec<(&str, &[&str])> = if planted.is_empty() {
            vec![]
        } else {
            vec![(*id, *planted)]
        };
        let d = case(&root, id, &p, 11 + k as u64);
        results.push((id.to_string(), d));
    }
    eprintln!("| case | verdict | held-out before (σ RMS) | after |");
    for (id, d) in &results {
        eprintln!(
            "| {id} | {:?} | {:?} | {:?} |",
            d.verdict_ids,
            d.held_out_before.map(|e| e.rms_sigma),
            d.held_out_after.map(|e| e.rms_sigma)
        );
    }
    let null = &results[0].1;
    assert_eq!(
        null.verdict_ids,
        vec!["nothing-missing"],
        "{}",
        null.sentence
    );
    let edge = &results[1].1;
    assert_eq!(
        edge.ranked[0].candidate.id, "edge-radius",
        "{}",
        edge.sentence
    );
    assert!(
        edge.verdict_ids.contains(&"edge-radius".to_string()),
        "{}",
        edge.sentence
    );
    // The refit, confirmed by a run, fits the training conditions better than the base.
    let before = edge.training_before.rms_sigma;
    let after = edge.training_after.expect("a confirming run").rms_sigma;
    assert!(
        after < 0.8 * before,
        "edge radius: training {before} -> {after} σ"
    );
    // Held-out predictions were made and confirmed by runs (whether they improve is not
    // asserted at this size: see docs/diagnosis.md).
    assert!(edge.held_out_simulated && edge.held_out_after.is_some());
    // verdict.json and the report were written; the diagnosis never names the key's folder.
    let key_dir = root.join("keys");
    for (id, d) in &results {
        let dir = root.join(id).join("diagnosis");
        for f in ["verdict.json", "report.md", "report.html"] {
            assert!(dir.join(f).is_file(), "{id}: {f}");
        }
        let json = serde_json::to_string(d).unwrap();
        assert!(!json.contains(key_dir.to_str().unwrap()));
    }
}
