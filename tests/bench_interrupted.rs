//! `swarf diagnose bench` asked to stop (SIGTERM, Ctrl-C) ends with "interrupted" and writes no
//! bench.md: a case the stop cut short is not scored as a failed diagnosis in a table that looks
//! whole. Its own test binary: the interrupt flag is the process's.

use swarf::batch::Backend;
use swarf::diagnose::{bench, diagnosis};

#[test]
fn an_interrupted_benchmark_ends_with_an_error_and_no_scores() {
    use std::os::unix::fs::PermissionsExt;
    swarf::run::install_interrupt_handler().unwrap();
    let root = std::env::temp_dir().join(format!("swarf-bench-interrupted-{}", std::process::id()));
    if root.exists() {
        std::fs::remove_dir_all(&root).unwrap();
    }
    std::fs::create_dir_all(&root).unwrap();
    // The stand-in asks this process to stop at the first run it is given (the first case's
    // truth runs) and fails, as a run cut short by a signal does.
    let stand_in = root.join("interrupting-swarf.sh");
    std::fs::write(
        &stand_in,
        "#!/bin/sh\nkill -TERM $PPID\necho 'stand-in: interrupted' >&2\nexit 130\n",
    )
    .unwrap();
    std::fs::set_permissions(&stand_in, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = root.join("bench");
    let o = bench::BenchOptions {
        cases: 2,
        out: out.clone(),
        runs: diagnosis::Runs {
            cache: out.join("cache"),
            budget: 200,
            replicates: 1,
            backend: Backend::Local { jobs: 1 },
            exe: stand_in,
            quiet: true,
        },
        real_data: false,
        realisations: 1,
        table1_diagnosis: false,
    };
    let r = bench::run(&o);
    assert!(
        swarf::run::interrupted(),
        "the stand-in's SIGTERM was not seen"
    );
    let e = match r {
        Ok(scored) => panic!(
            "an interrupted benchmark went on to score its cases: {:?}",
            scored
                .iter()
                .map(|s| (&s.case, &s.verdict))
                .collect::<Vec<_>>()
        ),
        Err(e) => e,
    };
    assert!(
        e.contains("interrupted") && e.contains("resume"),
        "the error does not say it was interrupted and how to resume: {e}"
    );
    for f in ["bench.md", "bench.json"] {
        assert!(
            !out.join(f).exists(),
            "an interrupted benchmark left {f}, which looks like a whole benchmark's scores"
        );
    }
    std::fs::remove_dir_all(&root).ok();
}
