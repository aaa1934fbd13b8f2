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

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swarf-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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
    ] {
        let o = swarf(&["run", "s.toml", "--quiet", "--set", set], &d);
        assert_clean_failure(&o, &["s.toml", field, range]);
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
    assert!(!out.join("status.toml").exists());
    assert!(!out.join("particles.pvd").exists());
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
