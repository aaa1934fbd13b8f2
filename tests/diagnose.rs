//! `swarf diagnose` on synthetic sets where the answer is known, at a small size: the truth
//! (finer spacing, a planted mechanism) is made by the generator apart from the diagnosis and
//! recorded through a chain other than the nominal one (gain error, offset, drift, noise);
//! the diagnosis sees only the set and the base scenario. The diagnoses share one cache of
//! batches, so the base and finite-difference runs are made once.

mod support;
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
    "workpiece.spacing=0.8e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
];
/// The truth: the same numerics with the tool's start moved by a thousandth of a spacing (a
/// chaotic replicate, so the truth is not the diagnosis's own base run), the diagnosis told so
/// (no resolution check). At this size the discretisation error (about 7 % of the cutting
/// force and 20 % of the normal force against a 0.8 × spacing run) would hide every planted
/// mechanism: the truth at another resolution is issue 18's benchmark.
const TRUTH: [&str; 4] = [
    "workpiece.spacing=0.8e-6",
    "kinematics.travel=8e-6",
    "contact.friction_decay_speed=4.0",
    "kinematics.start_gap=0.8008e-6",
];

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_swarf"))
}

/// The tests' shared folder (sets, keys, the batch cache), held while a test uses it: the last
/// test to let go removes it unless SWARF_DIAGNOSE_TEST_DIR named it (then the batches are kept
/// for the next run) or a test failed (then it is kept to look at, and its path printed).
struct Root {
    path: PathBuf,
    kept: bool,
}

/// How many tests hold the folder, and whether one of them failed (then it stays for a look).
static ROOT_USERS: std::sync::Mutex<(usize, bool)> = std::sync::Mutex::new((0, false));

impl std::ops::Deref for Root {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl Drop for Root {
    fn drop(&mut self) {
        let mut users = ROOT_USERS.lock().unwrap_or_else(|e| e.into_inner());
        users.0 -= 1;
        if std::thread::panicking() {
            users.1 = true;
            eprintln!("diagnose test folder kept: {}", self.path.display());
        } else if users.0 == 0 && !self.kept && !users.1 {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

fn root() -> Root {
    // SWARF_DIAGNOSE_TEST_DIR keeps the batches between runs of the test (they are reused).
    let named = std::env::var_os("SWARF_DIAGNOSE_TEST_DIR");
    let kept = named.is_some();
    let path = named.map_or_else(
        || std::env::temp_dir().join(format!("swarf-diagnose-test-{}", std::process::id())),
        PathBuf::from,
    );
    ROOT_USERS.lock().unwrap_or_else(|e| e.into_inner()).0 += 1;
    std::fs::create_dir_all(&path).unwrap();
    Root { path, kept }
}

fn case(root: &Path, name: &str, planted: &[(&str, &[&str])], seed: u64) -> Diagnosis {
    let observables = ["mean_cutting_force", "mean_normal_force"];
    case_on(
        root,
        name,
        planted,
        seed,
        swarf::diagnose::bench::conditions(),
        &observables,
        Backend::Local { jobs: 2 },
        None,
    )
}

/// The diagnosis has a note that starts with `start` (all its notes shown if not).
fn assert_noted(d: &Diagnosis, start: &str) {
    assert!(
        d.notes.iter().any(|n| n.starts_with(start)),
        "no note starts with {start:?}: {:?}",
        d.notes
    );
}

/// The suite's diagnosis options (coarse, no resolution check, 200 runs), writing to `out`.
fn options(out: PathBuf, cache: PathBuf, backend: Backend, exe: PathBuf) -> Options {
    Options {
        scenario: SCENARIO.into(),
        sets: COARSE.iter().map(|s| s.to_string()).collect(),
        vary: swarf::batch::VaryDesign::default(),
        along: None,
        calibrated: Vec::new(),
        resolution_check: false,
        out,
        runs: diagnosis::Runs {
            cache,
            budget: 200,
            replicates: 1,
            backend,
            exe,
            quiet: true,
        },
        progress: None,
    }
}

#[allow(clippy::too_many_arguments)]
fn case_on(
    root: &Path,
    name: &str,
    planted: &[(&str, &[&str])],
    seed: u64,
    conditions: Vec<BTreeMap<String, f64>>,
    observables: &[&str],
    backend: Backend,
    lab: Option<synth::Lab>,
) -> Diagnosis {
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
        conditions,
        observables: observables.iter().map(|o| o.to_string()).collect(),
        noise: 0.02,
        stated: 0.02,
        gain: 1.03,
        offset: 0.005,
        drift: 0.002,
        crosstalk: 0.0,
        stated_conditions: None,
        lab,
        truth_of: None,
        seed,
        realisation: 0,
    };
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
    let o = options(
        root.join(name).join("diagnosis"),
        root.join("cache"),
        backend,
        exe(),
    );
    let d = diagnosis::diagnose(&set, &o).unwrap();
    swarf::diagnose::verdict_report::write_diagnosis(&o.out, &d, "depth_of_cut", 1e6, "µm")
        .unwrap();
    // verdict.json reads back (the workbench shows an earlier diagnosis from it).
    let back = diagnosis::Diagnosis::read(&o.out.join("verdict.json")).unwrap();
    assert_eq!(back.sentence, d.sentence);
    assert_eq!(back.verdict, d.verdict);
    assert_eq!(back.rows.len(), d.rows.len());
    assert_eq!(back.margins, d.margins);
    // The numbers that decided the verdict are kept with their levels: at least the misfit
    // after recalibration and the best candidate's test, each near or not by its own rule.
    assert!(
        d.margins
            .iter()
            .any(|m| m.decision.contains("misfit after recalibration"))
            && d.margins
                .iter()
                .any(|m| m.decision.contains("best candidate")),
        "{:?}",
        d.margins
    );
    for m in &d.margins {
        let factor = match m.kind {
            swarf::diagnose::margins::Kind::PValue => swarf::diagnose::margins::P_FACTOR,
            swarf::diagnose::margins::Kind::Ratio => swarf::diagnose::margins::RATIO_FACTOR,
        };
        let near = m.value >= m.threshold / factor && m.value <= m.threshold * factor;
        assert_eq!(m.near, near, "{m:?}");
    }
    let md = std::fs::read_to_string(o.out.join("report.md")).unwrap();
    assert!(
        md.contains("**How firm:** ")
            && md.contains(&swarf::diagnose::margins::sentence(&d.margins)),
        "the report says how firm the verdict is"
    );
    // Every number reads back bit for bit (serde_json's exact float parser; the default one
    // put a margin's p-value one ulp away on 2026-12-24).
    assert_eq!(back.noise_dof.to_bits(), d.noise_dof.to_bits());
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
    ("edge-radius", &["tool.edge_radius=0.8e-6"]),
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
/// planted edge radius (ploughing; 0.8 µm, one spacing: at 0.4 µm its effect was the size of
/// the runs' scatter and the refit's gain turned on the rounding, docs/diagnosis.md) is
/// detected, ranked among the first two and never explained by another name (on 2026-12-21,
/// at 0.4 µm, the tool mount's compliance, whose signature on two force means is close to the
/// edge radius's, ranked first and its confirmed refit took none of the misfit: "not in the
/// catalogue"). Where the edge radius is named, its refit, confirmed by a run, lowers the
/// training error. Then the benchmark at its smallest, on the same cache.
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
    // The null as a laboratory records it (the benchmark's laboratory files: one force file
    // per cut, each condition twice, tare and drift in every file, no stated uncertainty):
    // reduced on reading and judged by the replicates' scatter.
    let lab = case_on(
        &root,
        "null-lab-files",
        &[],
        11,
        swarf::diagnose::bench::conditions(),
        &["mean_cutting_force", "mean_normal_force"],
        Backend::Local { jobs: 2 },
        Some(swarf::diagnose::bench::LAB),
    );
    assert_eq!(lab.rows.len(), 24, "twelve cuts, two forces each");
    assert!(
        lab.noise
            .iter()
            .all(|n| n.source == swarf::diagnose::compare::NoiseSource::Replicates),
        "{:?}",
        lab.noise
    );
    // The replicates' scatter is the recorded noise and the process's together: within a
    // factor of three of the table null's stated noise with the process's scatter added (the
    // replicates found by the depth alone, the speed's effect counted as noise, gave five times
    // it). Its verdict is printed, not asserted: one null at six replicate pairs is one draw
    // (docs/diagnosis.md, "Laboratory files").
    for (l, n) in lab.noise.iter().zip(&results[0].1.noise) {
        let table = n.measurement.hypot(n.process);
        assert!(
            l.measurement > table / 3.0 && l.measurement < 3.0 * table,
            "{}: replicates' scatter {} N against the table's {} N",
            l.observable,
            l.measurement,
            table
        );
    }
    // The two cuts of a condition are compared with the same runs: they count as one value
    // (six conditions, two forces: twelve), so the misfit's degrees of freedom after
    // recalibration are fewer than twelve, not the 24 rows' less the fitted columns.
    assert!(
        lab.dof_recalibrated < 12,
        "degrees of freedom {} from 24 rows: the replicates were weighed as independent",
        lab.dof_recalibrated
    );
    assert_noted(&lab, "12 compared values are replicates");
    eprintln!("null as laboratory files: {}", lab.sentence);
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
    // "Nothing missing" says how large a change these cuts would have shown, per candidate.
    assert_noted(null, "nothing missing holds for what these cuts can show");
    for s in &null.ranked {
        // θ_d |s⊥| is the sum of two quantiles: about 3.6 at eight tests with known noise,
        // more with an estimated one. A lever whose effect saturated between its steps (here
        // friction: its change grew 1.1 times from 0.1 to 0.3) needs more than the linear
        // figure, or cannot be shown at all (infinite); so does one whose change grew faster
        // than its step (the secant through the kept step overstates it below that step).
        let q = s.detectable * s.signature;
        let linear = (2.0..8.0).contains(&q);
        let two_steps = s.saturates_by.is_some() || s.grew_from.is_some();
        assert!(
            s.signature == 0.0 || linear || (two_steps && q >= 2.0),
            "{}: smallest detectable {} at |s⊥| {} per unit (saturates by {:?}, grew from {:?})",
            s.candidate.id,
            s.detectable,
            s.signature,
            s.saturates_by,
            s.grew_from
        );
    }
    let edge = &results[1].1;
    assert!(
        edge.ranked
            .iter()
            .take(2)
            .any(|s| s.candidate.id == "edge-radius"),
        "{}",
        edge.sentence
    );
    let named = edge.verdict_ids.contains(&"edge-radius".to_string());
    assert!(
        named || edge.verdict_ids == ["not-in-catalogue"],
        "detected, and named right or not at all: {}",
        edge.sentence
    );
    if named {
        // Its refit's Wald test is among the deciding numbers.
        assert!(
            edge.margins
                .iter()
                .any(|m| m.decision.contains("bears edge-radius out") && m.passed),
            "{:?}",
            edge.margins
        );
        // The refit, confirmed by a run, fits the training conditions better than the base.
        let before = edge.training_before.rms_sigma;
        let after = edge.training_after.expect("a confirming run").rms_sigma;
        assert!(
            after < 0.8 * before,
            "edge radius: training {before} -> {after} σ"
        );
    }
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
    the_benchmark_runs_and_scores_a_null_and_a_planted_case(&root);
    runs_that_fail_leave_out_their_lever_or_the_emulators_figures(&root);
}

/// The edge radius's diagnosis again on the same cache (whatever its verdict: every verdict's
/// fit is confirmed by a run, the calibrated parameters' at least), with a stand-in binary that
/// fails every confirming and held-out run (as an unstable run at a fitted parameter does: the benchmark's
/// strain-hardening-strong lost its whole diagnosis to one on 2026-12-24): the diagnosis goes
/// on, says so, keeps the emulator's figures and lists the failed batches with its runs.
/// The stand-in fails every run of friction's finite-difference step too (as Table 1's brittle
/// step at 1.5 µm gave no value on 2026-12-24, every run's cutting force below the measured
/// range, and the whole diagnosis ended there): friction is left out of the catalogue, its
/// batch named, and the other candidates are ranked.
fn runs_that_fail_leave_out_their_lever_or_the_emulators_figures(root: &Path) {
    use std::os::unix::fs::PermissionsExt;
    let stand_in = root.join("failing-swarf.sh");
    std::fs::write(
        &stand_in,
        format!(
            "#!/bin/sh\nfor a in \"$@\"; do case \"$a\" in */fit-*|*/heldout-*|*/friction-step-*) \
             echo 'stand-in: this run fails' >&2; exit 3;; esac; done\nexec '{}' \"$@\"\n",
            exe().display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&stand_in, std::fs::Permissions::from_mode(0o755)).unwrap();
    let cache = root.join("failing-cache");
    // The cached batches but friction's step and the confirming and held-out ones, which must
    // run (and fail);
    // made afresh (a kept test folder holds the last run's failed batches).
    if cache.exists() {
        std::fs::remove_dir_all(&cache).unwrap();
    }
    std::fs::create_dir_all(&cache).unwrap();
    for e in std::fs::read_dir(root.join("cache")).unwrap() {
        let e = e.unwrap();
        let n = e.file_name().to_string_lossy().to_string();
        if !(n.starts_with("fit-") || n.starts_with("heldout-") || n.starts_with("friction-step-"))
        {
            std::os::unix::fs::symlink(e.path(), cache.join(&n)).unwrap();
        }
    }
    let set =
        RecordingSet::read(&root.join("edge-radius").join("set").join("recording.toml")).unwrap();
    let o = options(
        root.join("edge-radius").join("diagnosis-failing"),
        cache,
        Backend::Local { jobs: 2 },
        stand_in,
    );
    let d = diagnosis::diagnose(&set, &o)
        .expect("failed runs at a candidate's step or at the fit end no diagnosis");
    assert_noted(
        &d,
        "friction left out: its finite-difference batch `friction step`",
    );
    assert!(
        d.not_applicable
            .iter()
            .any(|(id, why)| id == "friction" && why.contains("no value")),
        "friction among the candidates left out, with why: {:?}",
        d.not_applicable
    );
    assert!(
        d.ranked.iter().all(|s| s.candidate.id != "friction") && d.ranked.len() > 3,
        "the other candidates ranked, friction not: {:?}",
        d.ranked.iter().map(|s| &s.candidate.id).collect::<Vec<_>>()
    );
    assert!(
        d.training_after.is_none(),
        "no confirming run: {:?}",
        d.training_after
    );
    assert_noted(&d, "the confirming run at the fit failed");
    assert!(d.held_out_after.is_some() && !d.held_out_simulated);
    assert!(
        d.rows.iter().all(|r| !r.held_out_simulated),
        "every held-out prediction the emulator's"
    );
    assert_noted(&d, "the held-out run heldout-");
    let failed: Vec<&str> = d
        .runs
        .iter()
        .filter(|b| !b.failed.is_empty())
        .map(|b| b.variant.as_str())
        .collect();
    assert!(
        failed.iter().any(|v| v.starts_with("fit-"))
            && failed.iter().any(|v| v.starts_with("heldout-")),
        "the failed batches are listed: {failed:?}"
    );
}

/// Two cuts and one observable leave one degree of freedom after recalibration, where every
/// candidate's signature is the same: a planted edge radius (1.5 µm; two depths, 2 and 4 µm, so
/// that its ploughing force is not a yield stress's) must come out as ambiguous (never as one
/// name), with an extra cut found by simulation that would tell the first two apart. The
/// planted radius is large enough to be found whatever the rounding: at 1.0 µm it raised the
/// 2 µm cutting force by 9 % against the runs' own scatter of about 5 %: the loops of 8e5f38d
/// passed, the pair-once loops (another rounding) left χ² = 3.0 after recalibration (p = 0.19,
/// "nothing missing"); at 1.5 µm the candidates score 15.0 (p = 0.016 after Bonferroni) and,
/// with the truth's tool start moved by another thousandth of a spacing, 13.2 (2026-12-23).
/// (Planted rate hardening at two speeds,
/// D = 60 1/s, did at 1 µm; at 0.8 µm its effect at 3 and 9 m/s is a yield stress's, χ² = 0.0
/// after recalibration, and so is a speed-dependent friction's.) The truth runs and every batch
/// of this diagnosis go through the Slurm back end (a real single-node Slurm, as
/// `swarf diagnose --backend slurm`).
#[test]
fn two_cuts_are_ambiguous_and_an_extra_cut_that_decides_is_found() {
    support::slurm_is_up();
    let root = root();
    let conditions = [2.0e-6, 4.0e-6]
        .iter()
        .map(|h| {
            BTreeMap::from([
                ("cutting_speed".to_string(), 3.0),
                ("depth_of_cut".to_string(), *h),
            ])
        })
        .collect();
    let d = case_on(
        &root,
        "two-cuts",
        &[("edge-radius", &["tool.edge_radius=1.5e-6"])],
        41,
        conditions,
        &["mean_cutting_force"],
        Backend::Slurm(swarf::batch::SlurmOptions::default()),
        None,
    );
    // Submitted as job arrays: the truth's batch and the diagnosis's (base, finite differences,
    // refits, extra cuts) each hold the ids of the jobs that ran them.
    let submitted = |dir: &Path| {
        let jobs = std::fs::read_to_string(dir.join("slurm/jobs")).unwrap_or_default();
        !jobs.trim().is_empty()
    };
    let truth = root.join("two-cuts/truth");
    assert!(
        submitted(&truth),
        "the truth runs did not go through sbatch ({})",
        truth.display()
    );
    let through_slurm: Vec<&str> = d
        .runs
        .iter()
        .filter(|b| submitted(Path::new(&b.dir)))
        .map(|b| b.variant.as_str())
        .collect();
    assert!(
        through_slurm.len() >= 3 && through_slurm.len() == d.runs.len(),
        "batches submitted to Slurm: {through_slurm:?} of {:?}",
        d.runs
    );
    let swarf::diagnose::rank::Verdict::Ambiguous { parallel, .. } = d.verdict else {
        panic!("expected ambiguous: {}", d.sentence)
    };
    assert!(parallel > 0.99, "{}", d.sentence);
    // Extra cuts were simulated (beyond the set: half, 1.5 times and between its speeds, 4.5 µm
    // deep) and the best is named in the verdict.
    assert!(d.deciding_cuts.len() >= 3, "{:?}", d.deciding_cuts);
    let best = &d.deciding_cuts[0];
    assert!(best.divergence.is_finite() && best.divergence > 0.0);
    assert!(d
        .deciding_cuts
        .windows(2)
        .all(|w| w[0].divergence >= w[1].divergence));
    assert!(
        d.sentence.contains(&best.condition),
        "the verdict names the cut: {}",
        d.sentence
    );
    assert!(d.runs.iter().any(|b| b.variant == "extra cuts"));
    let md = std::fs::read_to_string(root.join("two-cuts/diagnosis/report.md")).unwrap();
    assert!(md.contains("Extra cuts that would decide"));
}

/// The answer keys stay apart: no module of the diagnosis (everything in src/diagnose but the
/// generator and the benchmark's scorer, bench.rs and bench/) refers to the generator, the
/// benchmark or a key's folder, and `diagnosis::Options` has no field that could carry one.
#[test]
fn the_diagnosis_code_never_opens_an_answer_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/diagnose");
    let mut checked = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if ["synth.rs", "bench.rs", "mod.rs"].contains(&name.as_str()) {
            continue;
        }
        // The benchmark's scorer's own parts (src/diagnose/bench/) may read keys; no other
        // folder is expected here.
        if path.is_dir() {
            assert_eq!(
                name, "bench",
                "a folder in src/diagnose other than bench/: {name}"
            );
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for bad in [
            "synth::",
            "bench::",
            "\"keys\"",
            "keys/",
            "key_path",
            "answer key",
        ] {
            assert!(
                !text.contains(bad),
                "{name} refers to `{bad}`: the diagnosis must not see the answer keys"
            );
        }
        checked += 1;
    }
    assert!(
        checked >= 8,
        "only {checked} diagnosis modules found in {}",
        dir.display()
    );
    let src = std::fs::read_to_string(dir.join("diagnosis.rs")).unwrap();
    // The options and the runs' settings they carry.
    for head in ["pub struct Options {", "pub struct Runs {"] {
        let start = src.find(head).unwrap();
        let fields = &src[start..start + src[start..].find("\n}").unwrap()];
        for field in fields
            .lines()
            .filter(|l| l.trim_start().starts_with("pub "))
        {
            assert!(!field.to_lowercase().contains("key"), "{head} {field}");
        }
    }
}

/// `swarf diagnose bench` at its smallest: a null and a strong edge radius, generated apart
/// (truth at 0.7 µm), diagnosed without their keys and scored; the null is no false alarm, the
/// scores add up. Run after the planted cases, whose base and finite-difference batches it
/// reuses (`--cache`).
fn the_benchmark_runs_and_scores_a_null_and_a_planted_case(root: &Path) {
    let out = root.join("bench");
    let o = std::process::Command::new(exe())
        .args([
            "diagnose",
            "bench",
            "--cases",
            "2",
            "--replicates",
            "1",
            "--out",
        ])
        .arg(&out)
        .arg("--cache")
        .arg(root.join("cache"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["kind"], "null");
    assert_eq!(cases[0]["verdict_kind"], "nothing-missing", "{}", cases[0]);
    assert_eq!(cases[0]["right"], true);
    assert_eq!(cases[1]["planted"][0], "edge-radius");
    assert!(cases[1]["error"].is_null(), "{}", cases[1]);
    assert!(
        cases[1]["planted_over_detectable"]
            .as_f64()
            .is_some_and(|r| r > 0.0),
        "{}",
        cases[1]
    );
    let s = &json["summary"];
    assert_eq!(s["nulls"], 1);
    assert_eq!(s["false_alarms"], 0);
    assert_eq!(s["planted"], 1);
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(md.contains("null-1") && md.contains("edge-radius-strong"));
    // The keys were written apart, and no verdict names their folder.
    let keys = out.join("keys");
    assert!(keys.join("null-1.json").is_file());
    for c in ["null-1", "edge-radius-strong"] {
        let v = std::fs::read_to_string(out.join("cases").join(c).join("diagnosis/verdict.json"))
            .unwrap();
        assert!(!v.contains(keys.to_str().unwrap()), "{c}");
    }
}
