//! The SPH solver: particles, neighbours, kernels, physics terms and the integrator.
//!
//! One API ([`Solver`]) over the back ends; [`cpu::CpuSolver`] is the reference.

pub mod analysis;
pub mod cpu;
pub mod gpu;
pub mod kernel;
pub mod memory;
pub mod neighbours;
pub mod particles;
pub mod setup;
mod tensor;
pub mod timestep;

pub use particles::{flags, Particles};
pub use setup::{build, build_with_grain, grain_options, Model, SetupError, ToolState};
pub use tensor::{eigen_sym, map_principal_plane, outer};

use glam::DVec3;

/// A particle in a message: its id, or "a particle" where a back end cannot tell which
/// (the GPU's reductions report `u32::MAX`).
fn particle_label(id: u32) -> String {
    if id == u32::MAX {
        "a particle".to_string()
    } else {
        format!("particle {id}")
    }
}

/// What one step produced: the reduced quantities recorded every step.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepStats {
    pub step: u64,
    /// Time at the end of the step (s).
    pub time: f64,
    pub dt: f64,
    /// Tool reference position (m).
    pub tool_position: DVec3,
    /// Force the workpiece exerts on the tool (N; plane strain: times the width).
    pub tool_force: DVec3,
    /// Reaction on particles held at a moving prescribed velocity (N).
    pub reaction_moving: DVec3,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Internal energy: elastic, plastic and viscous heat (J).
    pub internal: f64,
    /// Plastic work (J).
    pub plastic: f64,
    /// Friction work plus stored penalty energy (J).
    pub contact: f64,
    /// Friction work alone, accumulated (J).
    pub friction: f64,
    /// Work done by the tool and moving constraints (J).
    pub external: f64,
    pub max_temperature: f64,
    pub max_von_mises: f64,
    pub max_pressure: f64,
    pub particles_in_contact: u32,
}

/// A run that went unstable, with where and when.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SimError {
    #[error("step {step}, t = {time:.4e} s: {} has a non-finite {field}; likely cause: time step too large for the contact stiffness or the material (lower solver.cfl or contact.penalty)", particle_label(*.id))]
    NonFinite {
        step: u64,
        time: f64,
        id: u32,
        field: &'static str,
    },
    #[error("step {step}, t = {time:.4e} s: particle {id} left the domain at ({x:.3e}, {y:.3e}, {z:.3e}) m; likely cause: particles ejected by an instability (raise solver.av_alpha, lower solver.cfl) or by contact penetration (raise contact.penalty)")]
    LeftDomain {
        step: u64,
        time: f64,
        id: u32,
        x: f64,
        y: f64,
        z: f64,
    },
    #[error("step {step}, t = {time:.4e} s: total energy {energy:.4e} J exceeds the energy put in ({input:.4e} J) by more than 50 %; likely cause: numerical instability (lower solver.cfl, enable solver.artificial_stress) or energy made by XSPH (set solver.xsph = 0)")]
    EnergyGrowth {
        step: u64,
        time: f64,
        energy: f64,
        input: f64,
    },
    #[error("step {step}, t = {time:.4e} s: neighbour search failed: {message}")]
    Neighbours {
        step: u64,
        time: f64,
        message: String,
    },
}

/// The one solver API the CLI, the benchmarks and the workbench drive.
pub trait Solver {
    /// Advance one time step.
    fn step(&mut self) -> Result<StepStats, SimError>;
    /// Current simulated time (s).
    fn time(&self) -> f64;
    fn steps_done(&self) -> u64;
    /// Particles thrown out of the domain and frozen at its edge so far (0 where a back end
    /// does not detect them).
    fn ejected(&self) -> u64 {
        0
    }
    /// The particle state (a back end that keeps state elsewhere brings it up to date first).
    fn particles(&mut self) -> &Particles;
    fn model(&self) -> &Model;
    /// Name of the back end and device, for reports.
    fn backend_name(&self) -> String;
    /// Run `steps` — a loop over [`Solver::step`] and whatever it does between steps — where
    /// this back end's steps start cheapest. The CPU back end runs it on a worker of its thread
    /// pool, so that each step starts in place instead of being handed to the pool and waited
    /// for (a hand-over a step, as long as a small run's whole step: docs/perf.md); the GPU
    /// back end runs it in place. The same threads do the same work either way.
    fn stepping(&mut self, steps: &mut (dyn FnMut(&mut dyn Solver) + Send));
}
