//! The time step: CFL on the signal speed, and the explicit diffusion limit when heat conducts.
//! Both back ends use it (the GPU back end for its first step; later steps from its reductions
//! with the same formula).

use super::particles::Particles;
use super::setup::Model;
use crate::scenario::Conduction;
use rayon::prelude::*;

/// dt = cfl h / max(c sqrt(rho/rho0) + |v|, tool speed), and with conduction
/// dt <= 0.1 h^2 rho c_p / k (the diffusion limit alone for a heat-only run).
pub fn stable_dt(model: &Model, p: &Particles) -> f64 {
    let mat = &model.material;
    let h = model.kernel.h;
    let vt = model.tool.as_ref().map_or(0.0, |t| t.velocity.length());
    let sv = &model.scenario.solver;
    let max_speed = (0..p.len())
        .into_par_iter()
        .map(|i| {
            mat.wave_speed(p.temp[i]) * (p.rho[i] / mat.rho0).max(1.0).sqrt() + p.v[i].length()
        })
        .reduce(|| 0.0, f64::max)
        .max(vt);
    let dt = sv.cfl * h / max_speed.max(1e-30);
    let th = &model.scenario.thermal;
    if th.enabled && th.conduction != Conduction::None {
        let limit = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let t = p.temp[i];
                0.1 * h * h * p.rho[i] * mat.cp(t) / mat.conductivity_at(t)
            })
            .reduce(|| f64::INFINITY, f64::min);
        return if sv.mechanics { dt.min(limit) } else { limit };
    }
    dt
}
