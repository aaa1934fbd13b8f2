//! `swarf sweep` end to end: the local back end in every run of the suite, and the Slurm back
//! end against a real single-node Slurm (`scripts/slurm-local.sh start`, which `.ci/run` does).

mod support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant, SystemTime};

const COARSE: &[&str] = &[
    "--set",
    "workpiece.spacing=1e-6",
    "--set",
    "kinematics.travel=4e-6",
];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swarf-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        "silk-orthogonal",
        "--vary",
        "material.cs.p=5,7",
        "--vary",
        "contact.friction=0.1,0.2",
        "--quiet",
        "--out",
    ];
    let o = out.to_str().unwrap();
    args.push(o);
    args.extend_from_slice(COARSE);
    args.extend_from_slice(extra);
    Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args(&args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// results.csv without the wall-time column (the one thing two back ends may differ in).
fn table(dir: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let wall = header.iter().position(|h| h == "wall [s]").unwrap();
    let mut rows = vec![header];
    for rec in r.records() {
        rows.push(rec.unwrap().iter().map(String::from).collect());
    }
    for row in &mut rows {
        row.remove(wall);
    }
    rows
}

fn modified(dir: &Path, i: usize) -> SystemTime {
    std::fs::metadata(dir.join(format!("runs/{i:04}/summary.toml")))
        .unwrap()
        .modified()
        .unwrap()
}

fn state_column(rows: &[Vec<String>]) -> Vec<String> {
    let k = rows[0].iter().position(|h| h == "state").unwrap();
    rows[1..].iter().map(|r| r[k].clone()).collect()
}

#[test]
fn a_local_sweep_runs_every_point_and_resumes_only_what_is_missing() {
    let dir = scratch("local");
    let o = sweep(&dir, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let rows = table(&dir);
    assert_eq!(rows.len(), 5, "header and four points: {rows:?}");
    assert_eq!(state_column(&rows), ["done"; 4]);
    let force = rows[0]
        .iter()
        .position(|h| h == "cutting_force [N]")
        .unwrap();
    let f: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r[force].parse().unwrap())
        .collect();
    assert!(
        f.iter().all(|&f| f > 1e-4 && f < 1e-2),
        "cutting forces {f:?} N"
    );
    // Cowper–Symonds p = 5 (points 0, 1) is stiffer than p = 7 (points 2, 3).
    assert!(f[0] > f[2] && f[1] > f[3], "cutting forces {f:?} N");
    assert!(dir
        .join("plots/cutting_force-vs-material_cs_p.png")
        .is_file());
    // Resume: nothing is rerun; then a lost run and a failed one are, and only they.
    let before: Vec<SystemTime> = (0..4).map(|i| modified(&dir, i)).collect();
    std::thread::sleep(Duration::from_millis(1100));
    let o = sweep(&dir, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        (0..4).map(|i| modified(&dir, i)).collect::<Vec<_>>(),
        before
    );
    std::fs::remove_dir_all(dir.join("runs/0001")).unwrap();
    let status = dir.join("runs/0003/status.toml");
    let s = std::fs::read_to_string(&status).unwrap();
    std::fs::write(
        &status,
        s.replace("state = \"complete\"", "state = \"failed\""),
    )
    .unwrap();
    let o = sweep(&dir, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(modified(&dir, 0), before[0]);
    assert_eq!(modified(&dir, 2), before[2]);
    assert_ne!(
        modified(&dir, 3),
        before[3],
        "the failed point was not rerun"
    );
    assert_eq!(table(&dir), rows, "the rerun points gave other results");
    // Another design into the same directory is refused, naming it.
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args([
            "sweep",
            "silk-orthogonal",
            "--vary",
            "material.cs.p=5,9",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("holds another sweep"), "{}", text(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--design zip`: the n-th value of every key together (a depth of cut with its own block),
/// an array value kept whole; unequal lists refused.
#[test]
fn a_zip_sweep_takes_the_listed_values_together() {
    let dir = scratch("zip");
    let run = |dir: &Path, sizes: &str| {
        Command::new(env!("CARGO_BIN_EXE_swarf"))
            .args([
                "sweep",
                "silk-orthogonal",
                "--design",
                "zip",
                "--vary",
                "kinematics.depth_of_cut=2e-6,3e-6",
                "--vary",
                sizes,
                "--quiet",
                "--out",
            ])
            .arg(dir)
            .args(COARSE)
            .output()
            .unwrap()
    };
    let o = run(
        &dir,
        "workpiece.size=[20e-6, 8e-6, 0.0], [24e-6, 9.6e-6, 0.0]",
    );
    assert!(o.status.success(), "{}", text(&o));
    let rows = table(&dir);
    assert_eq!(rows.len(), 3, "two points, not a grid of four: {rows:?}");
    assert_eq!(state_column(&rows), ["done"; 2]);
    for (i, (depth, size)) in [(2e-6, [20e-6, 8e-6]), (3e-6, [24e-6, 9.6e-6])]
        .into_iter()
        .enumerate()
    {
        let used =
            std::fs::read_to_string(dir.join(format!("runs/{i:04}/scenario-used.toml"))).unwrap();
        let used: toml::Value = toml::from_str(&used).unwrap();
        let got = used["kinematics"]["depth_of_cut"].as_float().unwrap();
        let block: Vec<f64> = used["workpiece"]["size"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(got, depth, "point {i}");
        assert_eq!(&block[..2], &size, "point {i}");
    }
    let o = run(&scratch("zip-bad"), "workpiece.size=[20e-6, 8e-6, 0.0]");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("1 value(s)"), "{}", text(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_point_that_cannot_run_is_a_row_with_its_reason_and_the_rest_goes_on() {
    let dir = scratch("invalid");
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args([
            "sweep",
            "silk-orthogonal",
            "--vary",
            "contact.friction=0.1,-3",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .args(COARSE)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let rows = table(&dir);
    assert_eq!(state_column(&rows), ["done", "invalid"]);
    let reason = rows[0].iter().position(|h| h == "reason").unwrap();
    assert!(
        rows[2][reason].contains("contact.friction"),
        "{:?}",
        rows[2]
    );
    for bad in [
        &["--vary", "contact.friction"][..],
        &["--vary", "contact.friction=0:1"],
        &["--vary", "contact.friction=0.1", "--design", "lhs", "1"],
        &["--vary", "contact.friction=0.1", "--backend", "cloud"],
        &["--vary", "contact.friction=0.1", "--jobs", "0"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
            .args(["sweep", "silk-orthogonal", "--quiet", "--out"])
            .arg(scratch("bad"))
            .args(bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o));
        assert!(text(&o).contains("error:"), "{bad:?}: {}", text(&o));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn jobs(dir: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(dir.join("slurm/jobs"))
        .unwrap_or_default()
        .lines()
        .map(|l| {
            let (a, b) = l.split_once(' ').unwrap();
            (a.to_string(), b.to_string())
        })
        .collect()
}

#[test]
fn slurm_runs_the_same_table_as_local_and_resumes_only_what_is_missing() {
    support::slurm_is_up();
    let local = scratch("ref-local");
    let o = sweep(&local, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let dir = scratch("slurm");
    let o = sweep(&dir, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(table(&dir), table(&local), "Slurm and local tables differ");
    let submitted = jobs(&dir);
    assert_eq!(submitted.len(), 1, "{submitted:?}");
    assert_eq!(submitted[0].1, "0,1,2,3");
    let script = std::fs::read_to_string(dir.join("slurm/array.sh")).unwrap();
    assert!(
        script.contains("#SBATCH --output=") && script.contains("points/$i.args"),
        "{script}"
    );
    // Resume after a lost run: only it is submitted.
    std::fs::remove_dir_all(dir.join("runs/0002")).unwrap();
    let o = sweep(&dir, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    let submitted = jobs(&dir);
    assert_eq!(submitted.len(), 2, "{submitted:?}");
    assert_eq!(submitted[1].1, "2");
    assert_eq!(table(&dir), table(&local));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&local).unwrap();
}

#[test]
fn a_cancelled_slurm_task_is_resubmitted_and_the_sweep_completes() {
    support::slurm_is_up();
    let dir = scratch("cancel");
    // Runs of several seconds, so that one can be cancelled while it runs.
    let child = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args([
            "sweep",
            "silk-orthogonal",
            "--vary",
            "contact.friction=0.1,0.15,0.2",
            "--set",
            "workpiece.spacing=0.5e-6",
            "--set",
            "kinematics.travel=8e-6",
            "--backend",
            "slurm",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until task 2 runs (its status.toml says so), then cancel it.
    let status = dir.join("runs/0002/status.toml");
    let start = Instant::now();
    while !std::fs::read_to_string(&status).is_ok_and(|s| s.contains("state = \"running\"")) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "task 2 did not start within 120 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let job = jobs(&dir)[0].0.clone();
    let o = Command::new("scancel")
        .arg(format!("{job}_2"))
        .output()
        .unwrap();
    assert!(o.status.success(), "scancel: {}", text(&o));
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let submitted = jobs(&dir);
    assert!(
        submitted.len() >= 2 && submitted[1].1 == "2",
        "task 2 was not resubmitted: {submitted:?}"
    );
    assert_eq!(state_column(&table(&dir)), ["done"; 3]);
    std::fs::remove_dir_all(&dir).unwrap();
}
