//! The workbench's compare window without a window: its worker runs `diagnose::comparison` for
//! the whole set (a batch of `swarf run` processes) against the scenario as it is now, overrides
//! included, and its answer is the one `swarf compare --scenario` gives.
#![cfg(feature = "workbench")]

use std::path::PathBuf;
use swarf::app::compare_panel::CompareState;
use swarf::recording::set::RecordingSet;

#[test]
fn the_compare_window_compares_the_whole_set_with_the_running_scenario() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let set = RecordingSet::read(&root.join("screenshots/compare-cut/recording.toml")).unwrap();
    // The scenario as the screenshot test runs it: overrides on a built-in.
    let loaded = swarf::scenario::load(
        "silk-orthogonal",
        &[
            "workpiece.spacing=0.4e-6".into(),
            "kinematics.cutting_speed=50".into(),
        ],
    )
    .unwrap();
    let out = std::env::temp_dir().join(format!("swarf-workbench-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut st = CompareState::default();
    let msg = st
        .start_in(
            &set,
            &loaded,
            out.clone(),
            PathBuf::from(env!("CARGO_BIN_EXE_swarf")),
        )
        .unwrap();
    assert!(msg.contains("up to 2 runs"), "{msg}");
    assert!(st.running());
    // A second start while one runs is refused.
    assert!(st
        .start_in(&set, &loaded, out.clone(), PathBuf::from("swarf"))
        .is_err());
    let started = std::time::Instant::now();
    let done = loop {
        if let Some(r) = st.poll() {
            break r;
        }
        assert!(
            started.elapsed().as_secs() < 900,
            "the comparison did not finish within 15 minutes"
        );
        std::thread::sleep(std::time::Duration::from_millis(200));
    };
    let msg = done.unwrap_or_else(|e| panic!("compare failed: {e}"));
    assert!(msg.starts_with("Compared: "), "{msg}");
    // The overrides reached the runs: the scenario was written beside them, not the built-in
    // named.
    let written = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(written.contains("spacing = 0.0000004"), "{written}");
    let (dir, c) = st.result.as_ref().unwrap();
    assert_eq!(dir, &out);
    // Two cuts, two peak forces each, along the depth of cut (µm), and cut c2's two channels.
    assert_eq!(c.axis, "depth_of_cut");
    assert_eq!(c.pairs.len(), 4);
    let mut depths: Vec<f64> = c.pairs.iter().map(|p| p.condition * c.scale).collect();
    depths.dedup();
    assert_eq!(depths.len(), 2, "{depths:?}");
    assert!(depths.iter().all(|d| *d == 1.5 || *d == 2.0), "{depths:?}");
    assert_eq!(c.series.len(), 2);
    assert!(c
        .pairs
        .iter()
        .all(|p| p.simulated > 0.0 && p.measured > 0.0));
    // The report is there, as `swarf compare` writes it.
    for f in ["report.md", "report.html", "compare.json"] {
        assert!(out.join(f).is_file(), "{f} missing in {}", out.display());
    }
    // The same set compared by the command line gives the same residuals.
    let cli = std::process::Command::new(env!("CARGO_BIN_EXE_swarf"))
        .current_dir(&root)
        .args([
            "compare",
            "--recording",
            "screenshots/compare-cut/recording.toml",
        ])
        .arg("--scenario")
        .arg(out.join("scenario.toml"))
        .arg("--report")
        .arg(out.join("cli"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&cli.stdout);
    assert!(
        cli.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&cli.stderr)
    );
    assert!(
        text.contains(&c.located.sentence),
        "{}\n---\n{text}",
        c.located.sentence
    );
    let _ = std::fs::remove_dir_all(&out);
}
