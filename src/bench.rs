//! `swarf bench`: particle-steps per second of the CPU back end, plane strain and 3-D,
//! at three sizes, with thread count and machine.

use crate::scenario;
use crate::sim::cpu::CpuSolver;
use crate::sim::{build, Solver};
use std::time::Instant;

struct Case {
    label: &'static str,
    dimension: &'static str,
    /// Particles along x, y (and z).
    n: [usize; 3],
}

const CASES: &[(&str, Case)] = &[
    (
        "small",
        Case {
            label: "plane strain ~10k",
            dimension: "plane-strain",
            n: [160, 64, 1],
        },
    ),
    (
        "medium",
        Case {
            label: "plane strain ~40k",
            dimension: "plane-strain",
            n: [320, 128, 1],
        },
    ),
    (
        "large",
        Case {
            label: "plane strain ~160k",
            dimension: "plane-strain",
            n: [640, 256, 1],
        },
    ),
    (
        "small",
        Case {
            label: "3-D ~10k",
            dimension: "3d",
            n: [32, 12, 26],
        },
    ),
    (
        "medium",
        Case {
            label: "3-D ~40k",
            dimension: "3d",
            n: [50, 16, 50],
        },
    ),
    (
        "large",
        Case {
            label: "3-D ~160k",
            dimension: "3d",
            n: [80, 25, 80],
        },
    ),
];

/// The CPU's model name and logical core count, for reports.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "{cpu}, {} logical cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    )
}

/// Run the benchmark cases named by `sizes` (small, medium, large, all).
/// With `profile`, each case is followed by its wall time split by pass (ms per step and share).
/// `sets` are scenario overrides (KEY=VALUE) applied after the bench's own.
pub fn run(
    sizes: &str,
    steps: u64,
    threads: usize,
    profile: bool,
    sets: &[String],
) -> Result<(), String> {
    let wanted: Vec<&str> = match sizes {
        "all" => vec!["small", "medium", "large"],
        s => s.split(',').map(str::trim).collect(),
    };
    for w in &wanted {
        if !["small", "medium", "large"].contains(w) {
            return Err(format!(
                "--sizes {w}: allowed values are small, medium, large, all"
            ));
        }
    }
    check_steps_and_threads(steps, threads)?;
    println!("machine: {}", machine());
    println!("case, particles, mean neighbours, threads, steps, wall s, particle-steps/s");
    for (size, case) in CASES.iter().filter(|(s, _)| wanted.contains(s)) {
        let dx = 0.1e-6;
        let three = case.dimension == "3d";
        let size3 = [
            case.n[0] as f64 * dx,
            case.n[1] as f64 * dx,
            if three { case.n[2] as f64 * dx } else { 0.0 },
        ];
        // The silk cut at the bench size, h/dx = 1.55 in plane strain (28 lattice neighbours).
        let h = if three { 1.3 } else { 1.55 };
        let mut overrides = vec![
            format!("workpiece.dimension=\"{}\"", case.dimension),
            format!("workpiece.size=[{}, {}, {}]", size3[0], size3[1], size3[2]),
            format!("workpiece.spacing={dx}"),
            format!("kinematics.depth_of_cut={}", 0.3 * size3[1]),
            format!("solver.h_over_dx={h}"),
            format!("solver.threads={threads}"),
            "kinematics.start_gap=0.0".into(),
        ];
        overrides.extend(sets.iter().cloned());
        let loaded = scenario::load("silk-orthogonal", &overrides).map_err(|e| e.to_string())?;
        let (p, m) = build(&loaded.scenario, &loaded.base_dir).map_err(|e| e.to_string())?;
        let solver = CpuSolver::new(m, p);
        time_case(&format!("{} ({size})", case.label), solver, steps, profile)?;
    }
    Ok(())
}

/// `swarf bench --scenario S`: the CPU step on a user's own scenario (a built-in name or a
/// file, with `sets` applied and `solver.threads` set to `threads`), `steps` steps after a
/// warm-up of five, with `profile` its split by pass.
pub fn run_scenario(
    spec: &str,
    steps: u64,
    threads: usize,
    profile: bool,
    sets: &[String],
) -> Result<(), String> {
    check_steps_and_threads(steps, threads)?;
    let mut overrides = sets.to_vec();
    overrides.push(format!("solver.threads={threads}"));
    let loaded = scenario::load(spec, &overrides).map_err(|e| e.to_string())?;
    let (p, m) = build(&loaded.scenario, &loaded.base_dir).map_err(|e| e.to_string())?;
    println!("machine: {}", machine());
    println!("case, particles, mean neighbours, threads, steps, wall s, particle-steps/s");
    time_case(&loaded.scenario.name, CpuSolver::new(m, p), steps, profile)
}

fn check_steps_and_threads(steps: u64, threads: usize) -> Result<(), String> {
    let max = crate::scenario::MAX_THREADS;
    if threads > max {
        return Err(format!(
            "--threads {threads}: allowed 0 (all cores) to {max}"
        ));
    }
    if steps == 0 || steps > 10_000_000 {
        return Err(format!("--steps {steps}: allowed 1 to 10000000"));
    }
    Ok(())
}

/// Warm up (neighbour buffers, first re-sort), then time `steps` steps and print one row (and
/// with `profile` the split by pass: ms per step and share of the wall time).
fn time_case(label: &str, mut solver: CpuSolver, steps: u64, profile: bool) -> Result<(), String> {
    for _ in 0..5 {
        solver.step().map_err(|e| e.to_string())?;
    }
    let n = solver.particles.len();
    solver.times.reset();
    let start = Instant::now();
    solver.stepping_in_pool(|s| -> Result<(), String> {
        for _ in 0..steps {
            s.step().map_err(|e| e.to_string())?;
        }
        Ok(())
    })?;
    let wall = start.elapsed().as_secs_f64();
    let nb = solver.mean_neighbours();
    println!(
        "{label}, {n}, {nb:.1}, {}, {steps}, {wall:.3}, {:.3e}",
        solver.backend_name(),
        n as f64 * steps as f64 / wall
    );
    if profile {
        let parts: Vec<String> = solver
            .times
            .seconds()
            .iter()
            .map(|(name, t)| {
                format!(
                    "{name} {:.3} ms ({:.0} %)",
                    1e3 * t / steps as f64,
                    100.0 * t / wall
                )
            })
            .collect();
        println!("  per step: {}", parts.join(", "));
    }
    Ok(())
}

/// `swarf bench --gpu`: a free plastic block (no tool: contact is not on the GPU yet) at about
/// 10k, 100k and 1M particles in plane strain and 3-D, with the time split by pass and the
/// GPU memory per particle. The same block runs on the CPU at the smallest size for comparison.
pub fn run_gpu(sizes: &str, steps: u64) -> Result<(), String> {
    use crate::sim::gpu::{GpuContext, GpuSolver};
    let wanted: Vec<&str> = match sizes {
        "all" => vec!["small", "medium", "large"],
        s => s.split(',').map(str::trim).collect(),
    };
    let ctx = GpuContext::new().map_err(|e| e.to_string())?;
    println!("machine: {}", machine());
    println!("adapter: {}", ctx.describe());
    let cases: &[(&str, &str, [usize; 3])] = &[
        ("small", "plane-strain", [100, 100, 1]),
        ("medium", "plane-strain", [320, 320, 1]),
        ("large", "plane-strain", [1000, 1000, 1]),
        ("small", "3d", [22, 22, 22]),
        ("medium", "3d", [46, 46, 46]),
        ("large", "3d", [100, 100, 100]),
    ];
    println!("case, particles, steps, wall s, particle-steps/s, GPU bytes/particle, pass split (ms/step)");
    for (size, dim, n) in cases.iter().filter(|(s, _, _)| wanted.contains(s)) {
        let dx = 1e-6;
        let three = *dim == "3d";
        let text = format!(
            r#"
name = "gpu-bench"
[workpiece]
dimension = "{dim}"
size = [{}, {}, {}]
spacing = {dx}
fixed_faces = ["bottom"]
[material]
density = 2700.0
youngs_modulus = 70e9
poisson_ratio = 0.33
law = "cowper-symonds"
[material.bilinear]
yield_stress = 200e6
tangent_modulus = 1e9
[material.cs]
p = 7.0
d = 1140.0
[kinematics]
end_time = 1.0
"#,
            n[0] as f64 * dx,
            n[1] as f64 * dx,
            if three { n[2] as f64 * dx } else { 0.0 }
        );
        let s = scenario::parse(&text, "gpu bench", &[]).map_err(|e| e.to_string())?;
        let (mut p, m) = build(&s, std::path::Path::new(".")).map_err(|e| e.to_string())?;
        let c = p.x.iter().fold(glam::DVec3::ZERO, |a, b| a + *b) / p.len() as f64;
        for i in 0..p.len() {
            let r = p.x[i] - c;
            p.v[i] = glam::DVec3::new(-r.y, r.x, if three { 0.3 * r.x } else { 0.0 }) * 2e6;
        }
        let count = p.len();
        if *size == "small" {
            let mut cpu = CpuSolver::new(m.clone(), p.clone());
            let t0 = Instant::now();
            for _ in 0..steps {
                cpu.step().map_err(|e| e.to_string())?;
            }
            let w = t0.elapsed().as_secs_f64();
            println!(
                "{dim} {size} on {}, {count}, {steps}, {w:.3}, {:.3e}, -, -",
                cpu.backend_name(),
                count as f64 * steps as f64 / w
            );
        }
        let mut gpu = GpuSolver::new(ctx.device.clone(), ctx.queue.clone(), ctx.describe(), m, p)
            .map_err(|e| e.to_string())?;
        for _ in 0..3 {
            gpu.step().map_err(|e| e.to_string())?;
        }
        let t0 = Instant::now();
        for _ in 0..steps {
            gpu.step().map_err(|e| e.to_string())?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let split_steps = (steps / 5).max(2) as u32;
        let split = gpu.profile_passes(split_steps).map_err(|e| e.to_string())?;
        let split_text: Vec<String> = split
            .iter()
            .map(|(name, t)| format!("{name} {:.3}", 1e3 * t / split_steps as f64))
            .collect();
        println!(
            "{dim} {size} on gpu, {count}, {steps}, {wall:.3}, {:.3e}, {:.0}, {}",
            count as f64 * steps as f64 / wall,
            gpu.gpu_bytes() as f64 / count as f64,
            split_text.join(" ")
        );
    }
    Ok(())
}
