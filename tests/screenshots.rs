//! Screenshot tests: the built-in scenarios rendered headless at fixed steps, compared with the
//! lavapipe references in `screenshots/` by RMS colour difference. A failing comparison writes
//! the new image and a difference image and prints their paths. Re-bless the references with
//! `SWARF_BLESS=1 cargo test --release --test screenshots`.
#![cfg(feature = "workbench")]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Allowed RMS difference per channel (0-255). The references are lavapipe renders of the GPU
/// back end, which is bit-reproducible on one adapter (cells are sorted after the atomic
/// scatter), so on the reference machine the difference is zero but for the panel's measured
/// rates (steps/s, frames/s). The tolerance leaves room for another Mesa/LLVM version's
/// rounding and text rasterisation.
const TOLERANCE: f64 = 6.0;

struct Shot<'a> {
    name: &'a str,
    scenario: &'a str,
    steps: u64,
    sets: &'a [&'a str],
    size: &'a str,
    panel: bool,
}

fn render(shot: &Shot, out: &Path) {
    let Shot {
        name,
        scenario,
        steps,
        sets,
        size,
        panel,
    } = *shot;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarf"));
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
    let o = cmd.output().expect("run swarf screenshot");
    assert!(
        o.status.success(),
        "{name}: swarf screenshot failed (a Vulkan driver is needed: apt-get install mesa-vulkan-drivers libvulkan1):\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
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
    let out_dir = std::env::temp_dir().join(format!("swarf-screens-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let new: PathBuf = out_dir.join(format!("{name}-new.png"));
    render(&shot, &new);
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
    println!("{name}: RMS difference {d:.2} (allowed {TOLERANCE})");
}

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
    });
}
