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
