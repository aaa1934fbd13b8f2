//! Scratching with a measured grain: the Alicona fixture meshed on load as the tool of a 3-D
//! scratch, on both back ends. No workpiece particle may end inside the tool, the forces push
//! the tool back and up, and the readers survive arbitrary bytes.

use glam::DVec3;
use swarf::scenario::load;
use swarf::sim::cpu::CpuSolver;
use swarf::sim::gpu::GpuSolver;
use swarf::sim::{build, Particles, Solver};
use swarf::tool::TriMesh;

/// A coarse version of the built-in grain-scratch scenario.
fn coarse() -> swarf::scenario::LoadedScenario {
    load(
        "grain-scratch",
        &[
            "workpiece.spacing=1e-6".into(),
            "workpiece.size=[30e-6, 4e-6, 30e-6]".into(),
            "kinematics.depth_of_cut=0.5e-6".into(),
            "kinematics.cutting_speed=50".into(),
            "kinematics.start_gap=0.0".into(),
            "tool.grain_crop_depth=1.5e-6".into(),
            "tool.grain_triangles=6000".into(),
        ],
    )
    .unwrap()
}

/// Particles inside the tool mesh at its current position (exact ray-parity test).
fn inside(mesh: &TriMesh, position: DVec3, p: &Particles) -> Vec<usize> {
    let (lo, hi) = mesh.bounds();
    (0..p.len())
        .filter(|&i| {
            let x = p.x[i] - position;
            x.cmpge(lo).all() && x.cmple(hi).all() && mesh.contains(x)
        })
        .collect()
}

fn check(solver: &mut dyn Solver, steps: usize) {
    let mut force = DVec3::ZERO;
    for _ in 0..steps {
        force = solver.step().unwrap().tool_force;
    }
    let tool = solver.model().tool.clone().unwrap();
    assert!(
        tool.mesh.triangles.len() > 1000,
        "the imported grain has {} triangles",
        tool.mesh.triangles.len()
    );
    let p = solver.particles().clone();
    let bad = inside(&tool.mesh, tool.position, &p);
    assert!(
        bad.is_empty(),
        "{} particles inside the tool after {steps} steps ({}), e.g. at {:?}",
        bad.len(),
        solver.backend_name(),
        bad.first().map(|&i| p.x[i])
    );
    // The workpiece pushes the grain back against its motion (-x) and up out of the cut.
    assert!(force.x > 0.0 && force.y > 0.0, "tool force {force:?} N");
}

/// The model's build hands back the grain it meshed (so reports read its footprint without a
/// second import): the same descriptors as importing the scenario's grain directly, and no grain
/// for a parametric tool.
#[test]
fn the_build_keeps_the_grain_it_meshed() {
    let l = coarse();
    let (_, m, grain) = swarf::sim::build_with_grain(&l.scenario, &l.base_dir).unwrap();
    let grain = grain.expect("a grain-measurement tool gives its grain");
    let tool = l.scenario.tool.as_ref().unwrap();
    let direct = swarf::tool::grain::import_builtin(
        tool.mesh.as_deref().unwrap(),
        &swarf::sim::grain_options(tool),
    )
    .unwrap();
    let (a, b) = (grain.engagement(0.5e-6), direct.engagement(0.5e-6));
    assert!(a.footprint_area > 0.0 && a.section_area > 0.0, "{a:?}");
    assert_eq!(a.footprint_area, b.footprint_area);
    assert_eq!(a.contact_length, b.contact_length);
    let mesh = &m.tool.as_ref().unwrap().mesh;
    assert_eq!(
        grain.vertices.len(),
        mesh.vertices.len(),
        "the tool is this grain's mesh"
    );
    let silk = load("silk-orthogonal", &[]).unwrap();
    let (_, _, none) = swarf::sim::build_with_grain(&silk.scenario, &silk.base_dir).unwrap();
    assert!(none.is_none(), "a wedge tool has no grain");
}

#[test]
fn cpu_scratch_with_the_imported_grain_keeps_particles_out_of_the_tool() {
    let l = coarse();
    let (p, m) = build(&l.scenario, &l.base_dir).unwrap();
    let mut s = CpuSolver::new(m, p);
    check(&mut s, 400);
}

#[test]
fn gpu_scratch_with_the_imported_grain_keeps_particles_out_of_the_tool() {
    let l = coarse();
    let (p, m) = build(&l.scenario, &l.base_dir).unwrap();
    let mut s = GpuSolver::with_default_adapter(m, p).unwrap_or_else(|e| {
        panic!("GPU back end unavailable ({e}); install a Vulkan driver: apt-get install mesa-vulkan-drivers libvulkan1")
    });
    check(&mut s, 400);
}

/// Mutation fuzzing of the `.al3d` and `.ply` readers: truncations, byte flips and overwritten
/// header fields of valid files must give an error or a map, never a panic. Iterations:
/// SWARF_FUZZ_ITERS (default 3000 per reader); docs/grains.md records a long run.
#[test]
fn readers_survive_mutated_files() {
    use swarf::tool::grain::{al3d, points};
    let iters: usize = std::env::var("SWARF_FUZZ_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let al3d_seed = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d"),
    )
    .unwrap();
    let mut ply_seed = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    for v in [0.0f32, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.0, 2.0] {
        ply_seed.extend_from_slice(&v.to_le_bytes());
    }
    ply_seed.push(3);
    for i in [0i32, 1, 2] {
        ply_seed.extend_from_slice(&i.to_le_bytes());
    }
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut outcomes = [0usize; 2];
    for (k, seed) in [&al3d_seed, &ply_seed].into_iter().enumerate() {
        for _ in 0..iters {
            let mut b = seed.clone();
            match rnd() % 4 {
                0 => b.truncate((rnd() as usize) % (b.len() + 1)),
                1 => {
                    for _ in 0..1 + rnd() % 8 {
                        let i = (rnd() as usize) % b.len();
                        b[i] = rnd() as u8;
                    }
                }
                2 => {
                    // Overwrite a stretch of the header (tags, lengths, counts) with digits.
                    let end = b.len().min(if k == 0 { 952 } else { 200 });
                    let i = (rnd() as usize) % end;
                    let stop = (i + 1 + (rnd() as usize) % 12).min(end);
                    for byte in &mut b[i..stop] {
                        *byte = b"0123456789-e.9"[(rnd() % 14) as usize];
                    }
                }
                _ => {
                    let extra = (rnd() % 64) as usize;
                    b.extend((0..extra).map(|_| rnd() as u8));
                }
            }
            let ok = if k == 0 {
                al3d::parse(&b, "fuzz.al3d").is_ok()
            } else {
                points::parse_ply(&b, 1.0, "fuzz.ply").is_ok()
            };
            outcomes[ok as usize] += 1;
        }
    }
    assert!(outcomes[0] > 0 && outcomes[1] > 0, "{outcomes:?}");
}

/// Arbitrary but valid measurements through the whole import: meshing, the closed tool, the
/// descriptors and their report, the engagement and (with the workbench) the preview. Height
/// maps of every awkward kind (flat, a single pixel, one row, a dome whose top is on the scan
/// border, valid pixels only on the border, NaN holes, spikes, random noise) and point clouds
/// of 0 to a few hundred points must give a tool or a message, never a panic.
/// Iterations: SWARF_FUZZ_ITERS (default 400 maps and 400 clouds).
#[test]
fn import_survives_arbitrary_height_maps_and_point_clouds() {
    use swarf::tool::grain::{self, al3d, CutDirection, HeightMap, ImportOptions};
    let iters: usize = std::env::var("SWARF_FUZZ_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(400);
    let mut state = 0x2545f4914f6cdd1du64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let options = |rnd: &mut dyn FnMut() -> f64| ImportOptions {
        crop_depth: 10f64.powf(-9.0 + 5.0 * rnd()),
        triangles: 64 + (rnd() * 6000.0) as usize,
        smooth: (rnd() * 3.0) as usize,
        fill_holes: rnd() < 0.7,
        cut_direction: [
            CutDirection::PlusX,
            CutDirection::MinusX,
            CutDirection::PlusY,
            CutDirection::MinusY,
        ][(rnd() * 4.0) as usize % 4],
        tilt: (rnd() * 60.0 - 30.0).to_radians(),
        unit: 1.0,
    };
    let exercise = |g: &grain::Grain, rnd: &mut dyn FnMut() -> f64| {
        let _ = TriMesh::new(g.vertices.clone(), g.triangles.clone(), 1e-7);
        let report = g.report().to_string();
        assert!(report.contains("protrusion"), "{report}");
        let e = g.engagement(rnd() * 3e-6);
        assert!(e.width >= 0.0 && e.footprint_area >= 0.0 && e.section_area >= 0.0);
        #[cfg(feature = "workbench")]
        let _ = swarf::app::grain_preview::GrainPreview::new("fuzz".into(), g.clone(), 1e-6);
    };
    let (mut maps_ok, mut maps_refused) = (0, 0);
    for it in 0..iters {
        let cols = 1 + (rnd() * 40.0) as usize;
        let rows = 1 + (rnd() * 40.0) as usize;
        let dx = 10f64.powf(-8.0 + 3.0 * rnd());
        let kind = it % 8;
        // The dome's top: anywhere, the border included.
        let (tc, tr) = (rnd() * cols as f64, rnd() * rows as f64);
        let amp = 10f64.powf(-8.0 + 4.0 * rnd());
        let z: Vec<Option<f64>> = (0..cols * rows)
            .map(|k| {
                let (c, r) = ((k % cols) as f64, (k / cols) as f64);
                let border =
                    c == 0.0 || r == 0.0 || c as usize == cols - 1 || r as usize == rows - 1;
                match kind {
                    0 => Some(1e-6),
                    1 => (k == 0).then_some(2e-6),
                    2 => Some(amp * (1.0 - ((c - tc).powi(2) + (r - tr).powi(2)) / 400.0)),
                    3 => border.then(|| amp * rnd()),
                    4 => (rnd() > 0.3).then(|| amp * rnd()),
                    5 => Some(if k == (rnd() * (cols * rows) as f64) as usize {
                        amp
                    } else {
                        0.0
                    }),
                    6 => (rnd() > 0.5).then_some(0.0),
                    _ => Some(amp * (c * 0.3).sin() * (r * 0.2).cos()),
                }
            })
            .collect();
        let map = HeightMap {
            cols,
            rows,
            dx,
            dy: dx * (0.5 + rnd()),
            z,
        };
        let invalid = if rnd() < 0.5 { f32::NAN } else { -1e10 };
        let bytes = al3d::write(&map, invalid);
        let o = options(&mut rnd);
        match grain::import_al3d(&bytes, "fuzz.al3d", &o) {
            Ok(g) => {
                maps_ok += 1;
                exercise(&g, &mut rnd);
            }
            Err(e) => {
                maps_refused += 1;
                assert!(e.contains("fuzz.al3d"), "{e}");
            }
        }
    }
    let (mut clouds_ok, mut clouds_refused) = (0, 0);
    for it in 0..iters {
        let n = match it % 5 {
            0 => (rnd() * 4.0) as usize,
            _ => (rnd() * 400.0) as usize,
        };
        let scale = 10f64.powf(-7.0 + 2.0 * rnd());
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|k| match it % 4 {
                // Collinear in plan view.
                0 => [k as f64 * scale, 0.0, rnd() * scale],
                // Duplicates of one point.
                1 => [scale, scale, scale],
                _ => [rnd() * 20.0 * scale, rnd() * 20.0 * scale, rnd() * scale],
            })
            .collect();
        let o = options(&mut rnd);
        match grain::solid::from_points(&pts, &o, "fuzz.xyz") {
            Ok(g) => {
                clouds_ok += 1;
                exercise(&g, &mut rnd);
            }
            Err(e) => {
                clouds_refused += 1;
                assert!(e.contains("fuzz.xyz"), "{e}");
            }
        }
    }
    // Both outcomes occur, so the generator reaches past the first check.
    assert!(maps_ok > 0 && maps_refused > 0, "{maps_ok} {maps_refused}");
    assert!(
        clouds_ok > 0 && clouds_refused > 0,
        "{clouds_ok} {clouds_refused}"
    );
}
