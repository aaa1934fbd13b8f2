//! How much memory a run will take, estimated from the scenario before anything is allocated,
//! and whether this machine has it.
//!
//! Per particle: the state (`Particles`, about 300 B), the CPU solver's scratch arrays (about
//! 350 B), its neighbour lists (36 B per neighbour: index, kernel value and gradient, with
//! room to grow) and the copies the outputs take (the final state for the summary, a frame for
//! the snapshot store). The GPU back end keeps the state and its staging copies on the host;
//! its device buffers are the driver's to refuse. docs/perf.md records the estimate beside
//! measured peaks.

use crate::scenario::{Dimension, KernelKind, Scenario, Shape};

/// Bytes of one particle's state in `Particles`.
const STATE_BYTES: f64 = 305.0;
/// Bytes of the CPU solver's per-particle scratch (correction, artificial stress, gradients).
const CPU_SCRATCH_BYTES: f64 = 352.0;
/// Bytes per stored neighbour: index (4), kernel value (8), gradient (24).
const PAIR_BYTES: f64 = 36.0;
/// Neighbour lists are sized with room for the particles that crowd in under a tool.
const PAIR_SLACK: f64 = 1.5;
/// The process itself: code, the tool mesh's distance grid, buffers (B).
const FIXED_BYTES: f64 = 96.0 * 1024.0 * 1024.0;

/// A run's size before it is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Particles of every body.
    pub particles: f64,
    /// Neighbours per particle in the bulk.
    pub neighbours: f64,
    /// Host memory the run needs (B).
    pub bytes: f64,
}

/// The particle count of every body, as `setup` will lay them out.
pub fn particle_count(s: &Scenario) -> f64 {
    let dx = s.workpiece.spacing;
    let three_d = s.workpiece.dimension == Dimension::ThreeD;
    let mut bodies = vec![s.workpiece.body()];
    bodies.extend(s.extra_bodies.iter().cloned());
    bodies
        .iter()
        .map(|b| {
            let n = |e: f64| (e / dx).round().max(1.0);
            match b.shape {
                Shape::Box => {
                    n(b.size[0]) * n(b.size[1]) * if three_d { n(b.size[2]) } else { 1.0 }
                }
                Shape::Annulus => {
                    std::f64::consts::PI * (b.outer_radius.powi(2) - b.inner_radius.powi(2))
                        / (dx * dx)
                }
                Shape::Cylinder => {
                    std::f64::consts::PI * (b.outer_radius.powi(2) - b.inner_radius.powi(2))
                        / (dx * dx)
                        * n(b.size[1])
                }
            }
        })
        .sum()
}

/// Estimate a run's host memory on the CPU (`gpu = false`) or GPU back end.
pub fn estimate(s: &Scenario, gpu: bool) -> Estimate {
    let particles = particle_count(s);
    let support = match s.solver.kernel {
        KernelKind::CubicSpline | KernelKind::Wendland => 2.0,
    } * s.solver.h_over_dx;
    let neighbours = if s.workpiece.dimension == Dimension::ThreeD {
        4.0 / 3.0 * std::f64::consts::PI * support.powi(3)
    } else {
        std::f64::consts::PI * support.powi(2)
    };
    let per_particle = if gpu {
        // State, its upload and read-back copies, the display frame.
        3.0 * STATE_BYTES + 64.0
    } else {
        2.0 * STATE_BYTES + CPU_SCRATCH_BYTES + neighbours * PAIR_BYTES * PAIR_SLACK + 64.0
    };
    Estimate {
        particles,
        neighbours,
        bytes: FIXED_BYTES + particles * per_particle,
    }
}

/// The environment variable that caps the memory swarf plans a run for (bytes, or with a
/// unit: `8GB`, `512MB`): a share of a workstation, or a cluster job's allocation.
pub const MEMORY_LIMIT_VAR: &str = "SWARF_MEMORY_LIMIT";

/// A size in bytes with an optional unit (B, KB, MB, GB, TB; powers of 1000; KiB..TiB powers of 1024).
pub fn parse_bytes(s: &str) -> Option<f64> {
    let units = [
        ("KiB", 1024f64),
        ("MiB", 1024f64.powi(2)),
        ("GiB", 1024f64.powi(3)),
        ("TiB", 1024f64.powi(4)),
        ("KB", 1e3),
        ("MB", 1e6),
        ("GB", 1e9),
        ("TB", 1e12),
        ("B", 1.0),
    ];
    crate::units::number_with_unit(s, &units).filter(|v| *v > 0.0)
}

/// This machine's memory for a run: (available, total) in bytes. Available is the least of
/// the OS's MemAvailable (Linux), the control group's limit (a container or a Slurm job) and
/// `SWARF_MEMORY_LIMIT`; None where none of these can be read.
pub fn machine_memory() -> Option<(f64, f64)> {
    let text = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let field = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<f64>().ok())
            .map(|kb| kb * 1024.0)
    };
    let total = field("MemTotal:");
    let mut available = field("MemAvailable:").or(total);
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok());
    let limit = std::env::var(MEMORY_LIMIT_VAR)
        .ok()
        .and_then(|s| parse_bytes(&s));
    for cap in [cgroup, limit].into_iter().flatten() {
        available = Some(available.map_or(cap, |a| a.min(cap)));
    }
    let available = available?;
    Some((available, total.unwrap_or(available)))
}

fn gb(b: f64) -> String {
    format!("{:.2} GB", b / 1e9)
}

/// Refuse a run that cannot fit in `available` bytes, with the estimate in the message.
pub fn check_fits(
    s: &Scenario,
    gpu: bool,
    file: &str,
    memory: Option<(f64, f64)>,
) -> Result<Estimate, String> {
    let e = estimate(s, gpu);
    let Some((available, total)) = memory else {
        return Ok(e);
    };
    if e.bytes <= available {
        return Ok(e);
    }
    // The spacing at which it would fit, from particles ~ spacing^-dim.
    let dim = if s.workpiece.dimension == Dimension::ThreeD {
        3.0
    } else {
        2.0
    };
    let per = (e.bytes - FIXED_BYTES) / e.particles.max(1.0);
    let fits = ((available - FIXED_BYTES).max(0.0) / per).max(1.0);
    let spacing = s.workpiece.spacing * (e.particles / fits).powf(1.0 / dim);
    Err(format!(
        "{file}: field `workpiece.spacing` = {:e} m: the run needs about {} for {:.3e} particles on the {} back end, and this machine has {} available ({} in all; {MEMORY_LIMIT_VAR} lowers it); use a spacing of at least {:.3e} m or a smaller workpiece",
        s.workpiece.spacing,
        gb(e.bytes),
        e.particles,
        if gpu { "GPU" } else { "CPU" },
        gb(available),
        gb(total),
        spacing * 1.05
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_with_their_units() {
        assert_eq!(parse_bytes("8GB"), Some(8e9));
        assert_eq!(parse_bytes("512 MiB"), Some(512.0 * 1024.0 * 1024.0));
        assert_eq!(parse_bytes("2e9"), Some(2e9));
        assert_eq!(parse_bytes("lots"), None);
        assert_eq!(parse_bytes("-1GB"), None);
    }

    #[test]
    fn the_estimate_counts_every_body_and_refuses_what_cannot_fit() {
        let l = crate::scenario::load("silk-orthogonal", &[]).unwrap();
        let e = estimate(&l.scenario, false);
        let (p, _) = crate::sim::build(&l.scenario, &l.base_dir).unwrap();
        assert!(
            (e.particles - p.len() as f64).abs() <= 0.01 * p.len() as f64,
            "{e:?} {}",
            p.len()
        );
        assert!(e.bytes > FIXED_BYTES && e.bytes < 1e9, "{e:?}");
        let fine =
            crate::scenario::load("silk-orthogonal", &["workpiece.spacing=3e-9".into()]).unwrap();
        let err = check_fits(&fine.scenario, false, "f.toml", Some((20e9, 24e9))).unwrap_err();
        assert!(
            err.contains("f.toml") && err.contains("workpiece.spacing") && err.contains("20.00 GB"),
            "{err}"
        );
        assert!(check_fits(&l.scenario, false, "f.toml", Some((20e9, 24e9))).is_ok());
        // The suggested spacing fits.
        let s: f64 = err
            .rsplit("at least ")
            .next()
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let ok =
            crate::scenario::load("silk-orthogonal", &[format!("workpiece.spacing={s}")]).unwrap();
        assert!(check_fits(&ok.scenario, false, "f.toml", Some((20e9, 24e9))).is_ok());
        // Ring bodies have particles too.
        let rings = crate::scenario::parse(
            r#"
[workpiece]
shape = "annulus"
origin = [-0.05, 0.0, 0.0]
inner_radius = 0.03
outer_radius = 0.04
spacing = 1.25e-3
[[extra_bodies]]
shape = "annulus"
origin = [0.05, 0.0, 0.0]
inner_radius = 0.03
outer_radius = 0.04
[material]
density = 1200.0
youngs_modulus = 1.0e7
poisson_ratio = 0.3975
law = "elastic"
[kinematics]
end_time = 1e-3
"#,
            "rings",
            &[],
        )
        .unwrap();
        let (p, _) = crate::sim::build(&rings, std::path::Path::new(".")).unwrap();
        let n = particle_count(&rings);
        assert!(
            (n - p.len() as f64).abs() < 0.1 * p.len() as f64,
            "{n} {}",
            p.len()
        );
    }
}
