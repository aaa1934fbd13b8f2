//! The command line against bad input and faults: clear messages, non-zero exits, no panics,
//! and output files that never look complete when they are not.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn swarf(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run swarf")
}

/// A test's own folder under the temp dir: removed when the test passes, kept (for a look)
/// when it fails.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for Scratch {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("swarf-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn assert_clean_failure(o: &Output, must_contain: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, got success: {err}");
    assert!(
        !err.contains("panicked"),
        "panic instead of a message: {err}"
    );
    for m in must_contain {
        assert!(err.contains(m), "message lacks `{m}`: {err}");
    }
}

const SMALL: &str = r#"
name = "small"
[workpiece]
size = [4e-6, 2e-6, 0.0]
spacing = 0.2e-6
fixed_faces = ["left", "bottom"]
[material]
density = 1400.0
youngs_modulus = 5.2e9
poisson_ratio = 0.3
law = "bilinear"
[material.bilinear]
yield_stress = 70e6
[tool]
kind = "wedge"
clearance_angle_deg = 10.0
[kinematics]
cutting_speed = 10.0
depth_of_cut = 0.5e-6
travel = 0.3e-6
[output]
snapshots = 2
"#;

#[test]
fn malformed_toml_names_the_file() {
    let d = scratch("malformed");
    std::fs::write(d.join("bad.toml"), "[workpiece\nspacing = 1").unwrap();
    let o = swarf(&["run", "bad.toml", "--quiet"], &d);
    assert_clean_failure(&o, &["bad.toml", "malformed TOML"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn unknown_key_and_missing_field_are_named() {
    let d = scratch("keys");
    std::fs::write(d.join("s.toml"), SMALL.replace("spacing =", "spacng =")).unwrap();
    let o = swarf(&["check", "s.toml"], &d);
    assert_clean_failure(&o, &["s.toml", "spacng"]);
}

#[test]
fn non_physical_values_name_field_and_range() {
    let d = scratch("ranges");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    for (set, field, range) in [
        (
            "material.youngs_modulus=-5",
            "material.youngs_modulus",
            "allowed range",
        ),
        (
            "material.poisson_ratio=0.5",
            "material.poisson_ratio",
            "(-1, 0.5)",
        ),
        (
            "kinematics.depth_of_cut=0",
            "kinematics.depth_of_cut",
            "> 0",
        ),
        (
            "workpiece.spacing=0.4e-6",
            "workpiece.spacing",
            "too coarse for the depth of cut",
        ),
        // Lengths as a person reads them, the limit's value stated (issue 21): not
        // "0.000003 m" and "0.000002 m".
        (
            "kinematics.depth_of_cut=3e-6",
            "kinematics.depth_of_cut` = 3.00 µm",
            "less than the workpiece height workpiece.size[1] (2.00 µm)",
        ),
    ] {
        let o = swarf(&["run", "s.toml", "--quiet", "--set", set], &d);
        assert_clean_failure(&o, &["s.toml", field, range]);
    }
}

#[test]
fn fracture_spacings_out_of_range_or_for_another_case_are_refused() {
    let d = scratch("spacings");
    for (args, expect) in [
        (
            &[
                "validate",
                "fracture",
                "--size",
                "fast",
                "--spacings",
                "0.7e-6,5e-6",
            ][..],
            &["--spacings", "5.00 µm", "100 nm to 2 µm"][..],
        ),
        (
            &["validate", "fracture", "--spacings", "nan"][..],
            &["--spacings", "outside"][..],
        ),
        (
            &["validate", "wave", "--spacings", "1e-6"][..],
            &["--spacings", "fracture case only"][..],
        ),
    ] {
        let o = swarf(args, &d);
        assert_clean_failure(&o, expect);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    }
}

#[test]
fn unreadable_mesh_is_reported() {
    let d = scratch("mesh");
    let text = SMALL.replace(
        "kind = \"wedge\"",
        "kind = \"mesh\"\nmesh = \"missing.stl\"",
    );
    std::fs::write(d.join("s.toml"), &text).unwrap();
    let o = swarf(&["run", "s.toml", "--quiet"], &d);
    assert_clean_failure(&o, &["missing.stl", "cannot open"]);
    std::fs::write(d.join("junk.stl"), b"solid junk\nthis is not an stl\n").unwrap();
    std::fs::write(d.join("s.toml"), text.replace("missing.stl", "junk.stl")).unwrap();
    let o = swarf(&["run", "s.toml", "--quiet"], &d);
    assert_clean_failure(&o, &["junk.stl"]);
}

#[test]
fn a_complete_run_writes_every_output_under_its_final_name() {
    let d = scratch("complete");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "o"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("o");
    for f in [
        "steps.csv",
        "particles.pvd",
        "frames.swarfsnap",
        "summary.toml",
        "status.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let status = std::fs::read_to_string(out.join("status.toml")).unwrap();
    assert!(status.contains("state = \"complete\""), "{status}");
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".partial")));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("specific cutting force") && stdout.contains("MPa"),
        "{stdout}"
    );
    // The VTK files are readable by a VTK reader and hold every field.
    let vtu = vtkio::Vtk::import(out.join("particles_0000.vtu")).expect("readable .vtu");
    let text = format!("{:?}", vtu.data);
    for field in [
        "velocity_m_s",
        "von_mises_Pa",
        "plastic_strain",
        "temperature_K",
        "damage",
        "pressure_Pa",
    ] {
        assert!(text.contains(field), "{field} missing from the .vtu");
    }
    // The snapshot store holds the frames the run wrote.
    let mut store = swarf::io::SnapshotReader::open(&out.join("frames.swarfsnap")).unwrap();
    assert!(store.frames >= 2, "{} frames", store.frames);
    let last = store.read(store.frames - 1).unwrap();
    assert!(last.time > 0.0 && last.positions.len() == store.particles);
}

#[test]
fn an_unstable_run_stops_with_the_step_and_keeps_its_results_marked_incomplete() {
    let d = scratch("unstable");
    // A CFL factor of 1 with no artificial viscosity and a stiff penalty blows up.
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = swarf(
        &[
            "run",
            "s.toml",
            "--quiet",
            "--out",
            "o",
            "--set",
            "solver.cfl=1.0",
            "--set",
            "solver.av_alpha=0",
            "--set",
            "solver.av_beta=0",
            "--set",
            "contact.penalty=1.0",
            "--set",
            "kinematics.travel=3e-6",
            "--set",
            "kinematics.cutting_speed=2000",
        ],
        &d,
    );
    assert_clean_failure(&o, &["step", "likely cause"]);
    assert_eq!(o.status.code(), Some(3));
    let out = d.join("o");
    let status = std::fs::read_to_string(out.join("status.toml")).unwrap();
    assert!(status.contains("state = \"failed\""), "{status}");
    assert!(out.join("steps-incomplete.csv").exists());
    assert!(
        !out.join("steps.csv").exists(),
        "a failed run must not leave a complete-looking CSV"
    );
    assert_every_file_marked_incomplete(&out);
}

/// Every file of an unfinished run carries `-incomplete` (the snapshots, the scenario and the
/// collection included) and none is left `.partial`; the collection names the marked files.
fn assert_every_file_marked_incomplete(out: &Path) {
    let names: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for n in &names {
        if n == "status.toml" || n == ".swarf-lock" {
            continue;
        }
        assert!(n.contains("-incomplete"), "{n} looks complete: {names:?}");
        assert!(!n.ends_with(".partial"), "{n} left partial");
    }
    for n in [
        "scenario-used-incomplete.toml",
        "particles_0000-incomplete.vtu",
        "particles-incomplete.pvd",
        "summary-incomplete.toml",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing: {names:?}");
    }
    let pvd = std::fs::read_to_string(out.join("particles-incomplete.pvd")).unwrap();
    assert!(
        pvd.contains("particles_0000-incomplete.vtu") && !pvd.contains(".partial"),
        "{pvd}"
    );
}

#[test]
fn a_killed_run_leaves_only_partial_files() {
    let d = scratch("killed");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args([
            "run",
            "s.toml",
            "--quiet",
            "--out",
            "o",
            "--set",
            "kinematics.travel=1e-3",
        ])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let csv = d.join("o").join("steps.csv.partial");
    for _ in 0..200 {
        if csv.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let out = d.join("o");
    assert!(csv.exists(), "the run never started writing");
    assert!(!out.join("steps.csv").exists());
    assert!(!out.join("particles.pvd").exists());
    assert!(!out.join("particles_0000.vtu").exists());
    assert!(!out.join("scenario-used.toml").exists());
    // SIGKILL leaves the status the run started with: running, never complete.
    let status = std::fs::read_to_string(out.join("status.toml")).unwrap();
    assert!(status.contains("state = \"running\""), "{status}");
}

#[test]
fn no_matching_gpu_adapter_is_a_clear_message_and_the_cpu_still_runs() {
    let d = scratch("noadapter");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args(["run", "s.toml", "--quiet", "--gpu", "--out", "g"])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-anywhere")
        .current_dir(&d)
        .output()
        .unwrap();
    assert_clean_failure(
        &o,
        &["no GPU adapter", "mesa-vulkan-drivers", "CPU back end"],
    );
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "c"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `swarf grain import`: the fixture to an STL with its report; a corrupt file, a bad option and
/// an unknown format get messages naming them, and no STL is left behind.
#[test]
fn grain_import_writes_a_mesh_and_refuses_bad_input() {
    let d = scratch("grain");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d");
    let f = fixture.to_str().unwrap();
    let o = swarf(
        &[
            "grain",
            "import",
            f,
            "--crop-depth",
            "2um",
            "--triangles",
            "4000",
            "--report",
            "--out",
            "g.stl",
        ],
        &d,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        out.contains("width-to-height ratio") && out.contains("flank radii"),
        "{out}"
    );
    let stl = d.join("g.stl");
    let mut file = std::fs::File::open(&stl).expect("the STL is written");
    let mesh = stl_io::read_stl(&mut file).unwrap();
    assert!(
        mesh.faces.len() <= 4000 && mesh.faces.len() > 500,
        "{}",
        mesh.faces.len()
    );
    // The mesh reads back as a closed tool.
    assert!(swarf::tool::load_stl(&stl, 1.0, 1e-7).is_ok());

    let mut bad = std::fs::read(&fixture).unwrap();
    bad.truncate(5000);
    std::fs::write(d.join("cut.al3d"), &bad).unwrap();
    let o = swarf(&["grain", "import", "cut.al3d", "--out", "cut.stl"], &d);
    assert_clean_failure(&o, &["cut.al3d", "DepthImageOffset"]);
    assert!(!d.join("cut.stl").exists());
    let o = swarf(&["grain", "import", f, "--crop-depth", "deep"], &d);
    assert_clean_failure(&o, &["--crop-depth", "deep"]);
    std::fs::write(d.join("g.obj"), b"v 0 0 0").unwrap();
    let o = swarf(&["grain", "import", "g.obj"], &d);
    assert_clean_failure(&o, &["g.obj", ".al3d"]);
}

/// The README's main command on a machine with no display: a message saying what is missing
/// and what to run instead, a non-zero exit, no panic.
#[cfg(feature = "workbench")]
#[test]
fn the_workbench_without_a_display_says_so() {
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("run swarf");
    assert_clean_failure(&o, &["no display", "swarf run"]);
    assert_eq!(o.status.code(), Some(2));
}

fn status_of(out: &Path) -> String {
    std::fs::read_to_string(out.join("status.toml")).unwrap_or_default()
}

/// Start a long run into `o` and wait until it writes.
fn start_long_run(d: &Path) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args([
            "run",
            "s.toml",
            "--quiet",
            "--out",
            "o",
            "--set",
            "kinematics.travel=1e-3",
        ])
        .current_dir(d)
        .spawn()
        .unwrap();
    let csv = d.join("o").join("steps.csv.partial");
    for _ in 0..400 {
        if csv.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(csv.exists(), "the run never started writing");
    child
}

/// Grain measurements that are valid but awkward: a flat map, a dome whose top is on the scan
/// border, an .al3d whose invalid pixels are NaN. `grain import --report` describes each or
/// says why not, and never panics.
#[test]
fn grain_import_of_flat_border_and_nan_maps_does_not_panic() {
    use swarf::tool::grain::{al3d, HeightMap};
    let d = scratch("grainmaps");
    let (cols, rows) = (40, 30);
    let map = |f: &dyn Fn(usize, usize) -> Option<f64>| HeightMap {
        cols,
        rows,
        dx: 0.5e-6,
        dy: 0.5e-6,
        z: (0..cols * rows).map(|k| f(k % cols, k / cols)).collect(),
    };
    let cases: Vec<(&str, HeightMap, f32)> = vec![
        ("flat.al3d", map(&|_, _| Some(5e-6)), -1e10),
        (
            "border-dome.al3d",
            map(&|c, r| Some(8e-6 - 1e-8 * ((c * c + r * r) as f64))),
            -1e10,
        ),
        (
            "nan.al3d",
            map(&|c, r| {
                ((c + r) % 7 != 0)
                    .then(|| 6e-6 - 2e-8 * ((c as f64 - 20.0).powi(2) + (r as f64 - 15.0).powi(2)))
            }),
            f32::NAN,
        ),
    ];
    for (name, m, invalid) in cases {
        std::fs::write(d.join(name), al3d::write(&m, invalid)).unwrap();
        let o = swarf(&["grain", "import", name, "--report"], &d);
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(o.status.success(), "{name}: {err}");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("width-to-height ratio"), "{name}: {out}");
    }
}

/// A run that cannot fit in memory is refused before anything is allocated, by `check` and
/// by `run`, with the estimate and the machine's memory in the message.
#[test]
fn a_run_too_big_for_memory_is_refused_up_front() {
    let d = scratch("memory");
    for cmd in ["check", "run"] {
        let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
            .args([cmd, "silk-orthogonal", "--set", "workpiece.spacing=3e-9"])
            .env("SWARF_MEMORY_LIMIT", "4GB")
            .current_dir(&d)
            .output()
            .unwrap();
        assert_clean_failure(
            &o,
            &[
                "workpiece.spacing",
                "GB",
                "available",
                "use a spacing of at least",
            ],
        );
        assert_eq!(o.status.code(), Some(2));
    }
    assert!(
        !d.join("out").exists(),
        "nothing is written for a refused run"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args(["check", "silk-orthogonal"])
        .env("SWARF_MEMORY_LIMIT", "4GB")
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("GB on the CPU back end"));
}

/// Two runs into one directory: the second is refused while the first writes; a finished
/// directory is not reused without --force, and --force clears the old run's files.
#[test]
fn an_output_directory_is_owned_by_one_run() {
    let d = scratch("owned");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let mut first = start_long_run(&d);
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "o"], &d);
    assert_clean_failure(&o, &["another swarf run", &first.id().to_string()]);
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "o", "--force"], &d);
    assert_clean_failure(&o, &["another swarf run"]);
    first.kill().unwrap();
    first.wait().unwrap();

    let d = scratch("reused");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = swarf(
        &[
            "run",
            "s.toml",
            "--quiet",
            "--out",
            "o",
            "--set",
            "output.snapshots=8",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("o/particles_0006.vtu").exists());
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "o"], &d);
    assert_clean_failure(&o, &["already holds", "--force"]);
    assert!(
        status_of(&d.join("o")).contains("complete"),
        "the old run is untouched"
    );
    std::fs::write(d.join("o/notes.txt"), "mine").unwrap();
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "o", "--force"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("o");
    assert!(
        !out.join("particles_0006.vtu").exists(),
        "a stale snapshot stayed"
    );
    assert!(
        out.join("notes.txt").exists(),
        "a file swarf did not write was removed"
    );
    let used = std::fs::read_to_string(out.join("scenario-used.toml")).unwrap();
    assert!(used.contains("snapshots = 2"), "{used}");
    // --out naming a file says so.
    std::fs::write(d.join("afile"), "x").unwrap();
    let o = swarf(&["run", "s.toml", "--quiet", "--out", "afile"], &d);
    assert_clean_failure(&o, &["afile", "not a directory"]);
}

/// SIGINT and SIGTERM: the run finishes its step, closes its files, marks them incomplete
/// and records the step reached; exit 130.
#[test]
fn an_interrupted_run_closes_its_files_and_says_so() {
    for signal in ["-INT", "-TERM"] {
        let d = scratch(&format!("signal{signal}"));
        std::fs::write(d.join("s.toml"), SMALL).unwrap();
        let mut child = start_long_run(&d);
        std::thread::sleep(std::time::Duration::from_millis(300));
        let k = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "{signal}");
        let out = d.join("o");
        let st = status_of(&out);
        assert!(
            st.contains("state = \"interrupted\"") && st.contains("step = "),
            "{st}"
        );
        assert_every_file_marked_incomplete(&out);
        // The CSV ends on a whole row.
        let csv = std::fs::read_to_string(out.join("steps-incomplete.csv")).unwrap();
        assert!(csv.ends_with('\n'), "the CSV was cut mid-row");
    }
}

/// A run that reaches solver.max_steps before its end time is stopped, not complete.
#[test]
fn a_run_stopped_by_max_steps_is_marked_stopped() {
    let d = scratch("stopped");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = swarf(
        &[
            "run",
            "s.toml",
            "--quiet",
            "--out",
            "o",
            "--set",
            "solver.max_steps=5",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let out = d.join("o");
    let st = status_of(&out);
    assert!(
        st.contains("state = \"stopped\"") && st.contains("step = 5"),
        "{st}"
    );
    let summary = std::fs::read_to_string(out.join("summary-incomplete.toml")).unwrap();
    assert!(summary.contains("state = \"stopped\""), "{summary}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("STOPPED"));
    assert_every_file_marked_incomplete(&out);
}

/// Values that used to pass validation and fail later (or finish with zero forces): each is
/// refused up front naming its field.
#[test]
fn bad_values_are_refused_before_the_run() {
    let d = scratch("badvalues");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let box_tool = SMALL.replace(
        "kind = \"wedge\"\nclearance_angle_deg = 10.0",
        "kind = \"box\"\nbox_min = [1e-3, 0.0, -1e-6]\nbox_max = [1.1e-3, 1e-6, 1e-6]",
    );
    std::fs::write(d.join("box.toml"), box_tool).unwrap();
    for (file, set, field) in [
        (
            "s.toml",
            "workpiece.velocity=[nan, 0.0, 0.0]",
            "workpiece.velocity[0]",
        ),
        (
            "s.toml",
            "workpiece.origin=[inf, 0.0, 0.0]",
            "workpiece.origin[0]",
        ),
        (
            "s.toml",
            "workpiece.origin=[1e300, 0.0, 0.0]",
            "workpiece.origin[0]",
        ),
        (
            "s.toml",
            "workpiece.velocity=[1e9, 0.0, 0.0]",
            "workpiece.velocity",
        ),
        (
            "grain-scratch",
            "kinematics.depth_of_cut=nan",
            "kinematics.depth_of_cut",
        ),
        (
            "grain-scratch",
            "kinematics.depth_of_cut=1.0",
            "kinematics.depth_of_cut",
        ),
        (
            "grain-scratch",
            "kinematics.depth_of_cut=-1e-6",
            "kinematics.depth_of_cut",
        ),
        (
            "grain-scratch",
            "tool.grain_smooth=1000000000",
            "tool.grain_smooth",
        ),
        ("box.toml", "solver.cfl=0.3", "tool.box_min"),
        (
            "s.toml",
            "kinematics.start_gap=1e-3",
            "kinematics.start_gap",
        ),
        ("s.toml", "solver.threads=100000", "solver.threads"),
        ("s.toml", "output.snapshots=100000000", "output.snapshots"),
    ] {
        let o = swarf(&["check", file, "--set", set], &d);
        assert_clean_failure(&o, &[field]);
        assert_eq!(o.status.code(), Some(2), "{set}");
    }
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d");
    let o = swarf(
        &[
            "grain",
            "import",
            fixture.to_str().unwrap(),
            "--smooth",
            "1000000000",
        ],
        &d,
    );
    assert_clean_failure(&o, &["smoothing passes", "0 to 100"]);
    std::fs::write(d.join("two.xyz"), "0 0 0\n1 1 1\n").unwrap();
    let o = swarf(&["grain", "import", "two.xyz"], &d);
    assert_clean_failure(&o, &["two.xyz", "only 2 point"]);
    assert!(!stderr(&o).contains("crop depth"), "{}", stderr(&o));
}

/// Messages point at the user's own file and line, or at the --set that caused them, and a
/// file named like a built-in is the one used.
#[test]
fn messages_point_to_the_users_file_line_and_set() {
    let d = scratch("lines");
    // An unknown key on line 14 of the user's file.
    let mut lines: Vec<&str> = SMALL.lines().collect();
    let at = lines.iter().position(|l| *l == "[material]").unwrap() + 1;
    lines.insert(at, "youngs_modulos = 1.0");
    let text = lines.join("\n");
    let line = text
        .lines()
        .position(|l| l.starts_with("youngs_modulos"))
        .unwrap()
        + 1;
    std::fs::write(d.join("s.toml"), &text).unwrap();
    let o = swarf(&["check", "s.toml"], &d);
    assert_clean_failure(&o, &["s.toml", &format!("line {line}"), "youngs_modulos"]);
    // A --set that breaks the schema of a built-in names the --set, not a line.
    let o = swarf(
        &["check", "silk-orthogonal", "--set", "material.cs.q=5"],
        &d,
    );
    assert_clean_failure(&o, &["--set material.cs.q=5", "q"]);
    assert!(!stderr(&o).contains("line "), "{}", stderr(&o));
    // A file named like a built-in wins, and the run says which it used.
    std::fs::write(
        d.join("silk-orthogonal"),
        SMALL.replace("name = \"small\"", "name = \"mine\""),
    )
    .unwrap();
    let o = swarf(&["check", "silk-orthogonal"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("name = \"mine\"") && out.contains("not the built-in"),
        "{out}"
    );
}

/// Output piped into a reader that stops early (`swarf check ... | head -1`) ends swarf
/// quietly, without a panic on the broken pipe.
#[test]
fn a_closed_output_pipe_is_no_panic() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .args(["check", "silk-orthogonal"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before swarf writes.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
}

/// `swarf recording check` prints the shipped seed sets with units, and names the file and
/// line of a broken table with a non-zero exit.
#[test]
fn recording_check_prints_the_seed_sets_and_refuses_a_broken_one() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = swarf(
        &[
            "recording",
            "check",
            "assets/recordings/seed001-table1/recording.toml",
        ],
        root,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        out.contains("20 cuts") && out.contains("depth_of_cut = unknown"),
        "{out}"
    );
    assert!(
        out.contains("cut 20:") && out.contains("peak_normal_force = 2.35 N"),
        "{out}"
    );
    let o = swarf(
        &[
            "recording",
            "check",
            "assets/recordings/seed000-silk/recording.toml",
        ],
        root,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("specific_cutting_force = 640.2 MPa"), "{out}");
    let d = scratch("recording");
    let src = root.join("assets/recordings/seed001-table1");
    std::fs::copy(src.join("recording.toml"), d.join("recording.toml")).unwrap();
    let table = std::fs::read_to_string(src.join("table1.csv")).unwrap();
    std::fs::write(d.join("table1.csv"), table.replace("0.984", "n/a")).unwrap();
    let o = swarf(&["recording", "check", "recording.toml"], &d);
    assert_clean_failure(&o, &["table1.csv", "line 19", "normal_force_N", "`n/a`"]);
}

/// Runs whose cutting forces all lie below the measured ones leave nothing to compare along the
/// cutting force: the compare says so and what to widen (as a Table 1 comparison with runs that
/// fracture through, 2026-12-22), with exit status 2.
#[test]
fn a_compare_with_every_cut_outside_the_runs_range_says_what_to_widen() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = scratch("compare-outside");
    std::fs::write(
        d.join("runs.csv"),
        "run,doc_nm,fn_N,fc_N\nd200,200,0.065,0.018\nd1500,1500,0.025,0.015\n",
    )
    .unwrap();
    std::fs::write(
        d.join("runs.toml"),
        "name = \"low\"\n[chain]\nsampling_rate = 211640.0\nreduction = { kind = \"peak\" }\n\
         [reduced]\nfile = \"runs.csv\"\ncut_column = \"run\"\n\
         conditions = [{ name = \"depth_of_cut\", column = \"doc_nm\", unit = \"nm\" }]\n\
         observables = [{ name = \"peak_normal_force\", column = \"fn_N\", unit = \"N\" },\n\
         { name = \"peak_cutting_force\", column = \"fc_N\", unit = \"N\" }]\n",
    )
    .unwrap();
    let table1 = root.join("assets/recordings/seed001-table1/recording.toml");
    let o = swarf(
        &[
            "compare",
            "--recording",
            table1.to_str().unwrap(),
            "--simulated",
            "runs.toml",
            "--along",
            "peak_cutting_force",
        ],
        &d,
    );
    assert_clean_failure(
        &o,
        &[
            "no observable could be compared",
            "outside the simulated range along peak_cutting_force",
            "widen the design",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A near-normal deviate of unit variance (a sum of twelve uniforms from a linear congruential
/// generator): test data that every platform reproduces.
fn near_normal(seed: &mut u64) -> f64 {
    let mut s = 0.0;
    for _ in 0..12 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        s += (*seed >> 11) as f64 / (1u64 << 53) as f64;
    }
    s - 6.0
}

/// `swarf compare` on time series where the answer is known: a recorded normal force 10 %
/// higher over the last fifth of a 4 ms engagement, with noise, against a simulated history that
/// starts 9.5 ms earlier: aligned, the mismatch is located in that window (and nowhere before
/// the engagement's end), the report plots the series and compare.json flags it.
#[test]
fn compare_locates_a_time_series_mismatch_in_its_window() {
    let d = scratch("compare-series");
    let manifest = |name: &str| {
        format!(
            "name = \"{name}\"\n[chain]\nsampling_rate = 100000.0\nreduction = {{ kind = \"peak\" }}\n\
             [chain.amplifier]\norder = 2\ncutoff = 5000.0\n\
             [[cuts]]\nid = \"c1\"\n\
             series = {{ file = \"{name}.txt\", time_column = \"t\", time_unit = \"ms\", channels = [{{ column = \"Fz\", quantity = \"normal_force\", unit = \"N\" }}] }}\n"
        )
    };
    let shape = |t: f64, start: f64| {
        let u = t - start;
        if (0.0..4e-3).contains(&u) {
            (std::f64::consts::PI * u / 4e-3).sin().min(0.8) / 0.8
        } else {
            0.0
        }
    };
    let mut seed = 11u64;
    let mut noise = || near_normal(&mut seed);
    // Both as the chain records them; the files hold 30 ms at 100 kS/s.
    let (mut m, mut s) = (String::from("t Fz\n"), String::from("t Fz\n"));
    for i in 0..3000 {
        let t = i as f64 * 1e-5;
        let bump = if (15.2e-3..16e-3).contains(&t) {
            0.1
        } else {
            0.0
        };
        m += &format!("{} {}\n", t * 1e3, shape(t, 12e-3) + bump + 0.01 * noise());
        s += &format!("{} {}\n", t * 1e3, shape(t, 2.5e-3));
    }
    std::fs::write(d.join("m.txt"), m).unwrap();
    std::fs::write(d.join("s.txt"), s).unwrap();
    std::fs::write(d.join("m.toml"), manifest("m")).unwrap();
    std::fs::write(d.join("s.toml"), manifest("s")).unwrap();
    let o = swarf(
        &[
            "compare",
            "--recording",
            "m.toml",
            "--simulated",
            "s.toml",
            "--report",
            "report",
        ],
        &d,
    );
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    let line = out
        .lines()
        .find(|l| l.starts_with("time series: cut `c1`, normal_force"))
        .unwrap_or_else(|| panic!("no time-series line: {out}"));
    assert!(line.contains("engagement 5/5"), "{line}");
    for w in [
        "before entry",
        "engagement 1/5",
        "engagement 2/5",
        "engagement 3/5",
    ] {
        assert!(!line.contains(w), "{w} flagged: {line}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report/compare.json")).unwrap())
            .unwrap();
    let c = &json["series"][0]["comparison"];
    let shift = c["shift"].as_f64().unwrap();
    assert!((shift - 9.5e-3).abs() < 3e-5, "shift {shift} s");
    let windows = c["windows"].as_array().unwrap();
    let k = windows
        .iter()
        .position(|w| w["name"] == "engagement 5/5")
        .unwrap();
    assert_eq!(json["series"][0]["significant"][k], true);
    let html = std::fs::read_to_string(d.join("report/report.html")).unwrap();
    assert!(html.contains("plots/series-c1-normal_force.png"), "{html}");
    let png = std::fs::read(d.join("report/plots/series-c1-normal_force.png")).unwrap();
    assert!(png.len() > 5000 && png.starts_with(b"\x89PNG"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// `swarf compare` on sets where the answer is known: a simulated set with an offset planted in
/// the normal force at the deep cuts only is located there; one that differs by noise alone is
/// within the noise; the JSON is written.
#[test]
fn compare_locates_a_planted_offset_and_passes_noise() {
    let d = scratch("compare");
    let manifest = |file: &str| {
        format!(
            "name = \"{file}\"\n[chain]\nsampling_rate = 10000.0\nreduction = {{ kind = \"peak\" }}\n\
             [reduced]\nfile = \"{file}.csv\"\ncut_column = \"cut\"\n\
             conditions = [{{ name = \"depth_of_cut\", column = \"doc_um\", unit = \"um\" }}]\n\
             observables = [{{ name = \"peak_normal_force\", column = \"fn\", unit = \"N\" }},\n\
             {{ name = \"peak_cutting_force\", column = \"fc\", unit = \"N\" }}]\n"
        )
    };
    let mut seed = 7u64;
    let mut noise = || near_normal(&mut seed);
    let (mut meas, mut planted, mut same) = (String::new(), String::new(), String::new());
    for t in [&mut meas, &mut planted, &mut same] {
        t.push_str("cut,doc_um,fn,fc\n");
    }
    for i in 0..20 {
        let doc = 0.2 + 0.1 * i as f64;
        let (fn_, fc) = (0.3 * doc, 0.1 * doc);
        meas.push_str(&format!(
            "{i},{doc},{},{}\n",
            fn_ + 0.01 * noise(),
            fc + 0.01 * noise()
        ));
        let extra = if doc > 1.5 { 0.08 } else { 0.0 };
        planted.push_str(&format!("{i},{doc},{},{fc}\n", fn_ + extra));
        same.push_str(&format!("{i},{doc},{fn_},{fc}\n"));
    }
    for (name, text) in [("meas", &meas), ("planted", &planted), ("same", &same)] {
        std::fs::write(d.join(format!("{name}.csv")), text).unwrap();
        std::fs::write(d.join(format!("{name}.toml")), manifest(name)).unwrap();
    }
    let o = swarf(
        &[
            "compare",
            "--recording",
            "meas.toml",
            "--simulated",
            "planted.toml",
            "--along",
            "depth_of_cut",
            "--json",
            "c.json",
        ],
        &d,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        out.contains("peak_normal_force is simulated higher"),
        "{out}"
    );
    assert!(
        out.contains("peak_cutting_force is within the noise"),
        "{out}"
    );
    let json = std::fs::read_to_string(d.join("c.json")).unwrap();
    assert!(
        json.contains("\"sentence\"") && json.contains("\"false_discovery_rate\""),
        "{json}"
    );
    let o = swarf(
        &[
            "compare",
            "--recording",
            "meas.toml",
            "--simulated",
            "same.toml",
        ],
        &d,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("peak_normal_force is within the noise"),
        "{out}"
    );
    assert!(
        out.contains("peak_cutting_force is within the noise"),
        "{out}"
    );
    let o = swarf(
        &[
            "compare",
            "--recording",
            "meas.toml",
            "--simulated",
            "nope.toml",
        ],
        &d,
    );
    assert_clean_failure(&o, &["nope.toml"]);
}

/// The coarse silk cut the compare tests run at.
const COARSE: [&str; 4] = [
    "--set",
    "workpiece.spacing=1e-6",
    "--set",
    "kinematics.travel=4e-6",
];

/// The coarse runs' own steady [cutting, normal] forces (N) at 2 and 3 µm depth of cut: a
/// two-point sweep of the scenario the compare tests then run, into `dir/ref`.
fn reference_forces(dir: &Path) -> Vec<[f64; 2]> {
    let o = swarf(
        &[
            &[
                "sweep",
                "silk-orthogonal",
                "--vary",
                "kinematics.depth_of_cut=2e-6,3e-6",
            ][..],
            &COARSE,
            &["--quiet", "--out", dir.join("ref").to_str().unwrap()],
        ]
        .concat(),
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.join("ref/results.csv")).unwrap();
    let mut rows = table.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (kc, kn) = (col("cutting_force [N]"), col("normal_force [N]"));
    rows.map(|r| {
        let f: Vec<&str> = r.split(',').collect();
        [f[kc].parse().unwrap(), f[kn].parse().unwrap()]
    })
    .collect()
}

/// `compare --scenario` runs the scenario at each cut's depth of cut (a resumable batch), takes
/// the steady cutting force through the set's chain (dynamometer, Butterworth, steady mean:
/// unit gain at a steady force) and compares: a "measured" set made 30 % above the coarse
/// runs' own forces, with a 2 % stated uncertainty, is located as simulated lower, at every cut.
#[test]
fn compare_runs_a_scenario_at_the_sets_conditions_and_locates_the_offset() {
    let d = scratch("compare-scenario");
    let forces: Vec<f64> = reference_forces(&d).iter().map(|f| f[0]).collect();
    let mut csv = String::from("cut,doc_um,fc_mN\n");
    for (i, (doc, f)) in [2.0, 3.0].iter().zip(&forces).enumerate() {
        csv.push_str(&format!("c{i},{doc},{}\n", 1.3 * f * 1e3));
    }
    std::fs::write(d.join("m.csv"), csv).unwrap();
    std::fs::write(
        d.join("m.toml"),
        "name = \"planted\"\n[chain]\nsampling_rate = 100000.0\nreduction = { kind = \"steady-mean\", after = 0.05 }\n\
         [chain.dynamometer]\neigenfrequency = 6000.0\ndamping = 0.05\n\
         [chain.amplifier]\nkind = \"butterworth\"\norder = 2\ncutoff = 1000.0\n\
         [reduced]\nfile = \"m.csv\"\ncut_column = \"cut\"\n\
         conditions = [{ name = \"depth_of_cut\", column = \"doc_um\", unit = \"um\" }]\n\
         observables = [{ name = \"mean_cutting_force\", column = \"fc_mN\", unit = \"mN\", uncertainty = 0.01 }]\n\
         [[cuts]]\nid = \"c0\"\n\
         series = { file = \"c0.txt\", time_column = \"t\", time_unit = \"s\", channels = [{ column = \"Fc\", quantity = \"cutting_force\", unit = \"N\" }] }\n",
    )
    .unwrap();
    // Cut c0's recorded cutting force: 1.3 times the run's from 40 to 160 ms of a 200 ms file,
    // through the set's chain, with a little noise.
    {
        use swarf::recording::chain::{
            Dynamometer, FilterKind, LowPass, MeasurementChain, Reduction,
        };
        let chain = MeasurementChain {
            dynamometer: Some(Dynamometer {
                eigenfrequency: 6000.0,
                damping: 0.05,
            }),
            amplifier: Some(LowPass {
                kind: FilterKind::Butterworth,
                order: 2,
                cutoff: 1000.0,
            }),
            sampling_rate: 1e5,
            reduction: Reduction::SteadyMean { after: 0.05 },
        };
        let t: Vec<f64> = (0..20001).map(|i| i as f64 * 1e-5).collect();
        let f: Vec<f64> = t
            .iter()
            .map(|&t| {
                if (0.04..0.16).contains(&t) {
                    1.3 * forces[0]
                } else {
                    0.0
                }
            })
            .collect();
        let (tr, fr) = chain.record(&t, &f).unwrap();
        let mut seed = 5u64;
        let mut text = String::from("t Fc\n");
        for (t, v) in tr.iter().zip(&fr) {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            text += &format!("{t} {}\n", v + 2e-3 * forces[0] * u);
        }
        std::fs::write(d.join("c0.txt"), text).unwrap();
    }
    let report = d.join("report");
    let compare = || {
        swarf(
            &[
                &[
                    "compare",
                    "--recording",
                    "m.toml",
                    "--scenario",
                    "silk-orthogonal",
                ][..],
                &COARSE,
                &["--report", report.to_str().unwrap()],
            ]
            .concat(),
            &d,
        )
    };
    let o = compare();
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(
        out.contains("mean_cutting_force is simulated lower than measured by 23 %"),
        "{out}"
    );
    assert!(out.contains("at 2 of 2 cuts"), "{out}");
    // The recorded series is 30 % over the run's steady force through the same chain: aligned
    // (the simulated history is quiet for five time constants, 1/300 s each, before entry), it
    // is higher in the engagement's windows.
    let line = out
        .lines()
        .find(|l| l.starts_with("time series: cut `c0`, cutting_force"))
        .unwrap_or_else(|| panic!("no time-series line: {out}"));
    assert!(
        line.contains("engagement 3/5") && line.contains("recorded higher"),
        "{line}"
    );
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("### Cut c0, cutting_force"), "{md}");
    assert!(md.contains("| c0 | mean_cutting_force |"), "{md}");
    let html = std::fs::read_to_string(report.join("report.html")).unwrap();
    for f in [
        "plots/mean_cutting_force-values.png",
        "plots/mean_cutting_force-residuals.png",
    ] {
        assert!(html.contains(f), "report.html does not show {f}");
        let png = std::fs::read(report.join(f)).unwrap();
        assert!(png.len() > 5000 && png.starts_with(b"\x89PNG"), "{f}");
    }
    // Run again: the batch resumes and runs nothing.
    let summary = report.join("runs/runs/0000/summary.toml");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let o = compare();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        before,
        "the second compare ran the cut again"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("compare.json")).unwrap())
            .unwrap();
    let shift = json["series"][0]["comparison"]["shift"].as_f64().unwrap();
    assert!(
        (shift - (0.04 - 5.0 / 300.0)).abs() < 5e-4,
        "shift {shift} s"
    );
    let sim = json["pairs"][0]["simulated"].as_f64().unwrap();
    assert!(
        (sim / forces[0] - 1.0).abs() < 1e-3,
        "the chain changed a steady force: {sim} N against {} N",
        forces[0]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Seed 001's situation in plane strain: the set does not know each cut's depth and reduces to
/// the peak over a 4 ms half-sine engagement. `compare --scenario --vary depth --along
/// peak_cutting_force` runs a ladder of depths, takes each through the engagement and chain,
/// and compares the normal force at equal cutting force: a set whose normal force is 1.5 times
/// the runs' own (2 % stated uncertainty) is located as simulated lower by about a third.
#[test]
fn compare_along_an_observable_where_the_depth_is_unknown() {
    let d = scratch("compare-along");
    let rows = reference_forces(&d);
    let mut csv = String::from("cut,fc_mN,fn_mN,fn_sd\n");
    for (k, w) in [0.25, 0.5, 0.75].iter().enumerate() {
        let fc = rows[0][0] + w * (rows[1][0] - rows[0][0]);
        let fn_ = 1.5 * (rows[0][1] + w * (rows[1][1] - rows[0][1]));
        csv.push_str(&format!(
            "s{k},{},{},{}\n",
            fc * 1e3,
            fn_ * 1e3,
            0.02 * fn_ * 1e3
        ));
    }
    std::fs::write(d.join("m.csv"), csv).unwrap();
    std::fs::write(
        d.join("m.toml"),
        "name = \"unknown-depth\"\n[chain]\nsampling_rate = 211640.0\nreduction = { kind = \"peak\" }\n\
         [chain.dynamometer]\neigenfrequency = 6000.0\ndamping = 0.05\n\
         [chain.amplifier]\nkind = \"butterworth\"\norder = 2\ncutoff = 1000.0\n\
         [engagement]\nshape = \"half-sine\"\nduration = 0.004\n\
         [conditions]\ncutting_speed = \"6.75 m/s\"\ndepth_of_cut = \"unknown\"\n\
         [reduced]\nfile = \"m.csv\"\ncut_column = \"cut\"\n\
         observables = [{ name = \"peak_cutting_force\", column = \"fc_mN\", unit = \"mN\" },\n\
         { name = \"peak_normal_force\", column = \"fn_mN\", unit = \"mN\", uncertainty_column = \"fn_sd\" }]\n",
    )
    .unwrap();
    // Without a design of the unknown depth (or with --together and nothing to take
    // together), the compare says what to give.
    for (extra, says) in [
        (None, "--vary kinematics.depth_of_cut"),
        (Some("--together"), "--together"),
    ] {
        let mut args = vec![
            "compare",
            "--recording",
            "m.toml",
            "--scenario",
            "silk-orthogonal",
        ];
        args.extend(extra);
        let o = swarf(&args, &d);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
    // The depth ladder along the cutting force, with `extra` design flags, into `report`.
    let along = |extra: &[&str], report: &str| {
        let report = d.join(report);
        let args = [
            &[
                "compare",
                "--recording",
                "m.toml",
                "--scenario",
                "silk-orthogonal",
                "--vary",
                "kinematics.depth_of_cut=2e-6,3e-6",
                "--along",
                "peak_cutting_force",
            ][..],
            extra,
            &COARSE,
            &["--report", report.to_str().unwrap()],
        ]
        .concat();
        swarf(&args, &d)
    };
    let o = along(&[], "report");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(out.contains("3 pairs"), "{out}");
    assert!(
        out.contains("peak_normal_force is simulated lower than measured"),
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report/compare.json")).unwrap())
            .unwrap();
    let rel = json["located"]["observables"][0]["mean_relative"]
        .as_f64()
        .unwrap();
    assert!(
        (-0.38..=-0.28).contains(&rel),
        "mean relative residual {rel}"
    );
    // The depth with its block, taken together (`--together`; here the scenario's own block at
    // both depths, so the same two runs and the same answer; a grid would make four).
    let o = along(
        &[
            "--vary",
            "workpiece.size=[24e-6, 9.6e-6, 0.0], [24e-6, 9.6e-6, 0.0]",
            "--together",
        ],
        "together",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let results = std::fs::read_to_string(d.join("together/runs/results.csv")).unwrap();
    assert_eq!(results.lines().count(), 3, "two runs: {results}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("together/compare.json")).unwrap())
            .unwrap();
    assert_eq!(
        json["located"]["observables"][0]["mean_relative"].as_f64(),
        Some(rel)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `swarf diagnose` refuses what it cannot do before running anything: a budget below the
/// least a diagnosis needs (naming the allowed budget), a missing manifest, --vary without
/// --along; nothing is left looking like a report.
#[test]
fn diagnose_refuses_a_short_budget_a_missing_set_and_an_axisless_design() {
    let dir = scratch("diagnose-refuse");
    let set =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/recordings/seed000-silk/recording.toml");
    let set = set.to_str().unwrap();
    // The diagnosis of the seed 000 set with further arguments.
    let diagnose = |more: &[&str]| {
        let mut args = vec![
            "diagnose",
            "--scenario",
            "silk-orthogonal",
            "--recording",
            set,
        ];
        args.extend_from_slice(more);
        swarf(&args, &dir)
    };
    let o = diagnose(&["--budget", "5", "--report", "r"]);
    assert_clean_failure(&o, &["--budget 5", "needs at least", "allowed"]);
    // The budget counts runs per replica, and says so with replicas.
    let o = diagnose(&["--budget", "5", "--replicates", "3", "--report", "r"]);
    assert_clean_failure(&o, &["--budget 5", "per replica", "3 replica(s)"]);
    let o = diagnose(&["--replicates", "0"]);
    assert_clean_failure(&o, &["--replicates", "0"]);
    assert!(
        !dir.join("r/verdict.json").exists()
            && !dir
                .join("r/runs")
                .read_dir()
                .is_ok_and(|mut d| d.next().is_some())
    );
    let o = swarf(
        &[
            "diagnose",
            "--scenario",
            "silk-orthogonal",
            "--recording",
            "no/such/recording.toml",
        ],
        &dir,
    );
    assert_clean_failure(&o, &["no/such/recording.toml"]);
    let o = swarf(
        &[
            "diagnose",
            "--scenario",
            "silk-orthogonal",
            "--recording",
            set,
            "--vary",
            "kinematics.depth_of_cut=1e-6,2e-6",
        ],
        &dir,
    );
    assert_clean_failure(&o, &["--along"]);
}

/// `swarf bench --scenario` times the CPU step on a user's own scenario with its split by pass,
/// and a bad override is refused naming the field.
#[test]
fn bench_times_a_scenario_of_ones_own_with_its_split_by_pass() {
    let dir = scratch("bench-scenario");
    let o = swarf(
        &[
            "bench",
            "--scenario",
            "silk-orthogonal",
            "--steps",
            "4",
            "--threads",
            "1",
            "--profile",
            "--set",
            "workpiece.spacing=1e-6",
        ],
        &dir,
    );
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    let row = out
        .lines()
        .find(|l| l.starts_with("silk-orthogonal, "))
        .unwrap_or_else(|| panic!("no row for the scenario: {out}"));
    let cells: Vec<&str> = row.split(", ").collect();
    assert_eq!(cells[3], "cpu (1 threads)", "{row}");
    assert_eq!(cells[4], "4", "{row}");
    let rate: f64 = cells[6].parse().unwrap();
    assert!(rate > 0.0, "{row}");
    assert!(
        out.contains("per step: ") && out.contains("forces "),
        "{out}"
    );
    let o = swarf(
        &[
            "bench",
            "--scenario",
            "silk-orthogonal",
            "--set",
            "workpiece.spacing=-1e-6",
        ],
        &dir,
    );
    assert_clean_failure(&o, &["workpiece.spacing"]);
}
