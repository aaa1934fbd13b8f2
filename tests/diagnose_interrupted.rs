//! A diagnosis asked to stop (SIGTERM, Ctrl-C) ends at once with "interrupted" (so `swarf
//! diagnose` writes no report and exits non-zero): an interrupted batch is not runs that failed at their parameters, which the
//! diagnosis would note and go on from (a retaken step, the emulator's figures), leaving a report
//! that looks complete when it is not. Its own test binary: the interrupt flag is the process's.

use std::path::{Path, PathBuf};
use swarf::batch::Backend;
use swarf::diagnose::diagnosis::{self, Options};
use swarf::recording::set::RecordingSet;

/// Three cuts of the built-in silk scenario at 1 µm (runs of about a second), their values
/// near what such runs give: the diagnosis runs its whole ranking and reaches the refit's
/// confirming batch, where the stand-in binary interrupts it.
fn write_set(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("recording.toml"),
        r#"name = "interrupted"
description = "three cuts, values near the coarse runs'"
[chain]
sampling_rate = 250000.0
reduction = { kind = "steady-mean", after = 0.0 }
[reduced]
file = "table.csv"
cut_column = "cut"
conditions = [
  { name = "cutting_speed", column = "v", unit = "m/s" },
  { name = "depth_of_cut", column = "h", unit = "um" },
]
observables = [
  { name = "mean_cutting_force", column = "Fc", unit = "mN", uncertainty = 0.03 },
  { name = "mean_normal_force", column = "Fn", unit = "mN", uncertainty = 0.01 },
]
"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("table.csv"),
        "cut,v,h,Fc,Fn\n1,3,2,0.95,0.23\n2,9,2,0.90,0.21\n3,3,3,1.40,0.26\n",
    )
    .unwrap();
    dir.join("recording.toml")
}

#[test]
fn an_interrupted_diagnosis_ends_with_an_error_not_a_verdict() {
    use std::os::unix::fs::PermissionsExt;
    swarf::run::install_interrupt_handler().unwrap();
    let root =
        std::env::temp_dir().join(format!("swarf-diagnose-interrupted-{}", std::process::id()));
    if root.exists() {
        std::fs::remove_dir_all(&root).unwrap();
    }
    let set = RecordingSet::read(&write_set(&root.join("set"))).unwrap();
    // The stand-in runs every batch with the real binary but the refit's confirming one, whose
    // first run asks this process to stop (once: the marker folder) and fails, as a run cut
    // short by a signal does.
    let stand_in = root.join("interrupting-swarf.sh");
    std::fs::write(
        &stand_in,
        format!(
            "#!/bin/sh\nfor a in \"$@\"; do case \"$a\" in */fit-*) \
             mkdir '{marker}' 2>/dev/null && kill -TERM $PPID; \
             echo 'stand-in: interrupted' >&2; exit 130;; esac; done\nexec '{exe}' \"$@\"\n",
            marker = root.join("signalled").display(),
            exe = env!("CARGO_BIN_EXE_swarf"),
        ),
    )
    .unwrap();
    std::fs::set_permissions(&stand_in, std::fs::Permissions::from_mode(0o755)).unwrap();
    let o = Options {
        scenario: "silk-orthogonal".into(),
        sets: ["workpiece.spacing=1e-6", "kinematics.travel=3e-6"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        vary: swarf::batch::VaryDesign::default(),
        along: None,
        calibrated: Vec::new(),
        resolution_check: false,
        out: root.join("report"),
        runs: diagnosis::Runs {
            cache: root.join("cache"),
            budget: 200,
            replicates: 1,
            backend: Backend::Local { jobs: 1 },
            exe: stand_in,
            quiet: true,
        },
        progress: None,
    };
    let r = diagnosis::diagnose(&set, &o);
    assert!(
        root.join("signalled").exists(),
        "the diagnosis never reached its confirming batch (the stand-in's trigger): {:?}",
        r.as_ref().map(|d| &d.notes)
    );
    assert!(
        swarf::run::interrupted(),
        "the stand-in's SIGTERM was not seen"
    );
    let e = match r {
        Ok(d) => panic!(
            "an interrupted diagnosis went on to a verdict ({:?}); its notes: {:#?}",
            d.verdict_ids, d.notes
        ),
        Err(e) => e,
    };
    assert!(
        e.contains("interrupted") && e.contains("resume"),
        "the error does not say it was interrupted and how to resume: {e}"
    );
    // What the diagnosis had made is in the cache for the same command to resume from.
    assert!(root.join("cache").read_dir().unwrap().count() > 3);
    std::fs::remove_dir_all(&root).ok();
}
