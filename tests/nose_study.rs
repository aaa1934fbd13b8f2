//! The round-nose section and speed study (`diagnose::nose_study`, issue 17) end to end on
//! coarse silk cuts: its runs are made through the batch, the section's gain is the fitted
//! offset times the strip model's lever, and a measured trend made exactly by the strip model
//! gives its offset back.

use std::path::PathBuf;
use swarf::batch::Backend;
use swarf::diagnose::nose_study::NoseStudy;
use swarf::tool::nose_section::RoundNose;

#[test]
fn the_section_study_runs_and_reads_its_batch() {
    let dir = std::env::temp_dir().join(format!("swarf-nose-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let nose = RoundNose { radius: 0.2e-3 };
    let (a, b) = (0.3, 400e6);
    let lever = |d: f64| nose.offset_weight(d);
    let measured: Vec<(f64, f64)> = [3e-6, 4e-6]
        .iter()
        .map(|&d| (d, b + a * lever(d)))
        .collect();
    let study = NoseStudy {
        scenario: "silk-orthogonal".into(),
        sets: vec![
            "workpiece.spacing=1e-6".into(),
            "kinematics.travel=4e-6".into(),
            "kinematics.start_gap=0.0".into(),
        ],
        radius: nose.radius,
        lab_speed: 6.75,
        other_speed: 13.5,
        strip_depths: vec![2e-6, 3e-6, 4e-6],
        measured: measured.clone(),
    };
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_swarf"));
    let r = study
        .run(&dir, &Backend::Local { jobs: 2 }, &exe, true)
        .unwrap_or_else(|e| panic!("the study: {e}"));
    assert_eq!(
        r.runs, 5,
        "three depths at one speed, two at the other: {r:?}"
    );
    assert_eq!(r.rows.len(), 2, "{r:?}");
    for (row, &(d, m)) in r.rows.iter().zip(&measured) {
        assert_eq!((row.depth, row.measured), (d, m));
        assert!(row.plane.is_finite() && row.plane > 1e6, "{row:?}");
        let o = row.other_speed.expect("the run at the other speed");
        assert!(o.is_finite() && o > 1e6, "{row:?}");
        // The gain is the fitted offset times (2c/A − 1/d).
        let want = r.offset * (lever(d) - 1.0 / d);
        assert!(
            (row.section_gain - want).abs() <= 1e-9 * want.abs(),
            "{row:?} against {want}"
        );
        assert!(row.section_gain_95 >= 0.0 && row.section_gain_95.is_finite());
        // The measured values made as b + a 2c/A read back as plane strain b + a/d.
        let plane = row.measured_plane.expect("two measured depths");
        assert!(
            (plane / (b + a / d) - 1.0).abs() < 1e-9,
            "{plane} against {}",
            b + a / d
        );
    }
    let got = r.measured_offset.expect("the measured offset");
    assert!(
        (got / a - 1.0).abs() < 1e-9,
        "measured offset {got} against {a}"
    );
    assert!(r.sentence().contains("MPa") && r.sentence().contains("N/m"));
    // The same batch again is read from its runs, not rerun: the same numbers.
    let again = study
        .run(&dir, &Backend::Local { jobs: 2 }, &exe, true)
        .unwrap();
    assert_eq!(again.offset, r.offset);
    let bad = NoseStudy {
        radius: 0.0,
        ..study
    };
    let e = bad
        .run(&dir, &Backend::Local { jobs: 2 }, &exe, true)
        .unwrap_err();
    assert!(e.contains("nose radius"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
