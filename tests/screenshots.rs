//! Screenshot tests: the built-in scenarios rendered headless at fixed steps, compared with the
//! lavapipe references in `screenshots/` by RMS colour difference. A failing comparison writes
//! the new image and a difference image and prints their paths. Re-bless the references with
//! `SWARF_BLESS=1 cargo test --release --test screenshots`.
#![cfg(feature = "workbench")]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Allowed RMS difference per channel (0-255). The references are lavapipe renders of the CPU
/// back end on one thread, or of the GPU back end where a shot says so (bit-reproducible on one
/// adapter: cells are sorted after the atomic scatter), so on the reference machine the
/// difference is zero but for the panel's measured rates (steps/s, frames/s). The tolerance leaves room for another Mesa/LLVM version's
/// rounding and text rasterisation.
const TOLERANCE: f64 = 6.0;

struct Shot<'a> {
    name: &'a str,
    scenario: &'a str,
    steps: u64,
    sets: &'a [&'a str],
    size: &'a str,
    panel: bool,
    /// More command-line arguments.
    extra: &'a [&'a str],
}

fn render(shot: &Shot, out: &Path, extra: &[&str]) -> String {
    let Shot {
        name,
        scenario,
        steps,
        sets,
        size,
        panel,
        ..
    } = *shot;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarf"));
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd.args([
        "screenshot",
        scenario,
        "--steps",
        &steps.to_string(),
        "--size",
        size,
        "--out",
    ])
    .arg(out)
    .env("XDG_RUNTIME_DIR", std::env::temp_dir());
    for s in sets {
        cmd.args(["--set", s]);
    }
    if panel {
        cmd.arg("--panel");
    }
    // The CPU back end (the workbench's choice on a software adapter) on one thread, which is
    // bit-reproducible; a shot of the GPU back end (bit-reproducible on one adapter) says so in
    // its extra arguments.
    if !shot.extra.contains(&"--backend") && !extra.contains(&"--backend") {
        cmd.args(["--backend", "cpu"]);
    }
    cmd.args(["--set", "solver.threads=1"]);
    cmd.args(extra);
    cmd.args(shot.extra);
    let o = cmd.output().expect("run swarf screenshot");
    assert!(
        o.status.success(),
        "{name}: swarf screenshot failed (a Vulkan driver is needed: apt-get install mesa-vulkan-drivers libvulkan1):\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn rms(a: &image::RgbaImage, b: &image::RgbaImage) -> (f64, image::RgbaImage) {
    let mut diff = image::RgbaImage::new(a.width(), a.height());
    let mut sum = 0.0;
    for (x, y, pa) in a.enumerate_pixels() {
        let pb = b.get_pixel(x, y);
        let mut d = [0u8; 4];
        for c in 0..3 {
            let e = pa[c] as f64 - pb[c] as f64;
            sum += e * e;
            d[c] = (e.abs() * 4.0).min(255.0) as u8;
        }
        d[3] = 255;
        diff.put_pixel(x, y, image::Rgba(d));
    }
    ((sum / (3.0 * (a.width() * a.height()) as f64)).sqrt(), diff)
}

fn check(shot: Shot) {
    let name = shot.name;
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("screenshots")
        .join(format!("{name}.png"));
    // One folder per shot: the shots run in parallel, and a passing one removes its own.
    let out_dir = std::env::temp_dir()
        .join(format!("swarf-screens-{}", std::process::id()))
        .join(name);
    std::fs::create_dir_all(&out_dir).unwrap();
    let new: PathBuf = out_dir.join(format!("{name}-new.png"));
    render(&shot, &new, &[]);
    if std::env::var("SWARF_BLESS").is_ok() {
        std::fs::copy(&new, &reference).unwrap();
        println!("blessed {}", reference.display());
        return;
    }
    let a = image::open(&new).expect("rendered PNG").to_rgba8();
    let b = image::open(&reference)
        .unwrap_or_else(|e| {
            panic!(
                "{name}: no reference {} ({e}); bless with SWARF_BLESS=1",
                reference.display()
            )
        })
        .to_rgba8();
    assert_eq!(
        a.dimensions(),
        b.dimensions(),
        "{name}: size differs from the reference"
    );
    let (d, diff) = rms(&a, &b);
    let blank = a.pixels().all(|p| p == a.get_pixel(0, 0));
    assert!(!blank, "{name}: the render is blank: {}", new.display());
    if d > TOLERANCE {
        let diff_path = out_dir.join(format!("{name}-diff.png"));
        diff.save(&diff_path).unwrap();
        panic!(
            "{name}: RMS difference {d:.2} > {TOLERANCE} from {}\nnew image: {}\ndifference: {}\nre-bless: SWARF_BLESS=1 cargo test --release --test screenshots",
            reference.display(),
            new.display(),
            diff_path.display()
        );
    }
    // The colour bar and its labels on their own: over the whole image a wrong label (a
    // uniform error in the field, a wrong unit) is a few hundred pixels and could pass.
    let strip = |im: &image::RgbaImage| {
        let w = im.width().min(COLOUR_BAR_STRIP);
        image::imageops::crop_imm(im, im.width() - w, 0, w, im.height()).to_image()
    };
    let (ds, strip_diff) = rms(&strip(&a), &strip(&b));
    if ds > TOLERANCE {
        let diff_path = out_dir.join(format!("{name}-colour-bar-diff.png"));
        strip_diff.save(&diff_path).unwrap();
        panic!(
            "{name}: the colour bar (the right {COLOUR_BAR_STRIP} pixels) differs by RMS {ds:.2} > {TOLERANCE} from {}\nnew image: {}\ndifference: {}",
            reference.display(),
            new.display(),
            diff_path.display()
        );
    }
    println!("{name}: RMS difference {d:.2}, colour bar {ds:.2} (allowed {TOLERANCE})");
    // Passed: the new image is not kept (a failure keeps it and its difference).
    let _ = std::fs::remove_dir_all(&out_dir);
    // The shots' common folder too, once the last passing shot has removed its own (a failing
    // shot's files stay for a look, and keep it).
    if let Some(parent) = out_dir.parent() {
        let _ = std::fs::remove_dir(parent);
    }
}

/// Width of the strip at the right edge that holds the colour bar and its labels.
const COLOUR_BAR_STRIP: u32 = 150;

const SILK: &[&str] = &["workpiece.spacing=0.4e-6", "kinematics.cutting_speed=50"];

#[test]
fn silk_orthogonal_von_mises() {
    check(Shot {
        name: "silk-orthogonal-von-mises",
        scenario: "silk-orthogonal",
        steps: 1500,
        sets: SILK,
        size: "512x288",
        panel: false,
        extra: &["--backend", "gpu"],
    });
}

/// The whole workbench window: panel, plots and viewport.
#[test]
fn silk_orthogonal_workbench_panel() {
    check(Shot {
        name: "silk-orthogonal-panel",
        scenario: "silk-orthogonal",
        steps: 1500,
        sets: SILK,
        size: "1280x720",
        panel: true,
        extra: &[],
    });
}

#[test]
fn silicon_scratch_von_mises() {
    check(Shot {
        name: "silicon-scratch-von-mises",
        scenario: "silicon-scratch",
        steps: 300,
        sets: &[
            "workpiece.spacing=1e-6",
            "workpiece.size=[16e-6, 4e-6, 8e-6]",
            "tool.height=2e-6",
            "tool.flat_length=4e-6",
            "kinematics.cutting_speed=200",
        ],
        size: "512x288",
        panel: false,
        extra: &["--backend", "gpu"],
    });
}

fn load(p: &Path) -> image::RgbaImage {
    image::open(p).expect("rendered PNG").to_rgba8()
}

/// Scrubbing the timeline back shows the state the run had then, without re-simulating: the
/// scrubbed view of a 1500-step run matches a run stopped at the frame's step, and differs
/// from the live view at step 1500.
#[test]
fn scrubbing_back_shows_the_state_the_run_had_then() {
    let dir = std::env::temp_dir().join(format!("swarf-scrub-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = |steps| Shot {
        name: "scrub",
        scenario: "silk-orthogonal",
        steps,
        sets: SILK,
        size: "512x288",
        panel: false,
        extra: &[],
    };
    let (scrubbed, live_end, live_then) = (
        dir.join("scrubbed.png"),
        dir.join("live-1500.png"),
        dir.join("live-then.png"),
    );
    let out = render(&shot(1500), &scrubbed, &["--scrub", "5e-8"]);
    let step: u64 = out
        .split("step ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no shown step in: {out}"));
    assert!(step > 0 && step < 1500, "scrubbed to step {step}");
    render(&shot(1500), &live_end, &[]);
    render(&shot(step), &live_then, &[]);
    // The time label differs ("frame k/N (timeline)" against "step N (live)"): compare below it.
    let below_label = |p: &Path| {
        let mut im = load(p);
        for y in 0..26 {
            for x in 0..im.width() {
                im.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
            }
        }
        im
    };
    let (a, b, c) = (
        below_label(&scrubbed),
        below_label(&live_then),
        below_label(&live_end),
    );
    let (same, _) = rms(&a, &b);
    let (moved, _) = rms(&a, &c);
    assert!(
        same < 1.0,
        "scrubbed against the run stopped at step {step}: RMS {same:.2}"
    );
    assert!(
        moved > 2.0 * same.max(1.0),
        "the scrub changed nothing: RMS {moved:.2} against step 1500"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Importing a measured grain from the panel: the preview window (plan view by height, the
/// closed mesh, the descriptors) shows before the grain becomes the tool.
#[test]
fn grain_import_preview() {
    // Relative to the crate root (the renders run there), so the path shown is the same on
    // every clone.
    let grain = "assets/grains/grain-trapezoid.al3d";
    check(Shot {
        name: "grain-import-preview",
        scenario: "silicon-scratch",
        steps: 0,
        sets: &["workpiece.spacing=1e-6"],
        size: "1280x800",
        panel: true,
        extra: &["--import-tool", grain],
    });
}

/// The diagnosis window showing an earlier diagnosis (a synthetic two-cut set with a planted
/// edge radius: ambiguous, with the extra cuts that would decide), and its measured, base and
/// refitted cutting force on the force plot.
#[test]
fn diagnosis_window() {
    check(Shot {
        name: "diagnosis-window",
        scenario: "silk-orthogonal",
        steps: 300,
        sets: SILK,
        size: "1280x800",
        panel: true,
        extra: &[
            "--recording-set",
            "screenshots/diagnosis-two-cuts/set/recording.toml",
            "--diagnosis",
            "screenshots/diagnosis-two-cuts/verdict.json",
        ],
    });
}

/// The compare window: a recording set's cut chosen, its peak forces beside what the set's
/// dynamometer, filter and peak reduction read of the run at the moment shown, its recorded
/// time series overlaid with the run's history through the chain (at the recording's
/// millisecond scale), and both pairs of forces on the live force plot. A cut the set does not
/// have is refused by name before anything renders.
#[test]
fn compare_window() {
    let set = "screenshots/compare-cut/recording.toml";
    check(Shot {
        name: "compare-window",
        scenario: "silk-orthogonal",
        steps: 1500,
        sets: SILK,
        size: "1280x800",
        panel: true,
        extra: &["--recording-set", set, "--compare-cut", "c2"],
    });
    let o = Command::new(env!("CARGO_BIN_EXE_swarf"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["screenshot", "silk-orthogonal", "--out", "/dev/null"])
        .args(["--recording-set", set, "--compare-cut", "c9"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "a cut that is not in the set was accepted"
    );
    assert!(
        err.contains("--compare-cut c9") && err.contains("its cuts: c1, c2"),
        "{err}"
    );
}

/// Plots in windows of their own: the force plot and the histogram float over the viewport
/// (resizable, with a "dock" button), the other two widen to share the strip.
#[test]
fn plots_in_windows() {
    check(Shot {
        name: "plots-in-windows",
        scenario: "silk-orthogonal",
        steps: 1500,
        sets: SILK,
        size: "1280x720",
        panel: true,
        extra: &["--plot-window", "forces", "--plot-window", "histogram"],
    });
}

/// A full-size 3-D workpiece on the CPU back end: only its visible shell is drawn (70 816 of
/// 259 200 spheres), and it looks as a solid block (the render test compares shell and whole).
#[test]
fn silicon_scratch_shell_on_the_cpu_back_end() {
    check(Shot {
        name: "silicon-scratch-shell",
        scenario: "silicon-scratch",
        steps: 1,
        sets: &[],
        size: "512x288",
        panel: false,
        extra: &[],
    });
}
