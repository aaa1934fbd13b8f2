//! Penalty contact with Coulomb friction between the particles and the rigid tool mesh.

use super::CpuSolver;
use crate::sim::particles::flags;
use glam::DVec3;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy, Default)]
pub struct ContactResult {
    /// Force on the tool (per metre in plane strain).
    pub force_on_tool: DVec3,
    /// Friction work dissipated this step (J, per metre in plane strain).
    pub dissipated: f64,
    /// Stored penalty energy (J, per metre in plane strain).
    pub stored: f64,
    pub count: u32,
}

impl CpuSolver {
    /// Penalty force f_n = kappa m delta / dt^2 along the outward normal, friction
    /// f_t = -min(mu f_n, kappa m |v_t| / dt) t; adds contact accelerations and friction heat.
    pub(super) fn contact(&mut self, dt: f64) -> ContactResult {
        let Some(tool) = self.model.tool.as_ref() else {
            return ContactResult::default();
        };
        let c = &self.model.scenario.contact;
        let th = &self.model.scenario.thermal;
        let heat_fraction = if th.enabled {
            th.friction_heat_fraction
        } else {
            0.0
        };
        let offset = c.offset * self.model.spacing;
        let (kappa, mu) = (c.penalty, c.friction);
        let (mlo, mhi) = tool.mesh.bounds();
        let reach = DVec3::splat(offset + self.model.spacing);
        let (lo, hi) = (tool.position + mlo - reach, tool.position + mhi + reach);
        let p = &self.particles;
        let mat = &self.model.material;
        let heat = &mut self.heat;
        let results: Vec<(usize, DVec3, f64, f64, f64)> = (0..p.len())
            .into_par_iter()
            .filter_map(|i| {
                let x = p.x[i];
                if x.cmplt(lo).any()
                    || x.cmpgt(hi).any()
                    || p.flags[i] & flags::FIX_ALL == flags::FIX_ALL
                {
                    return None;
                }
                let q = tool.mesh.query(x - tool.position)?;
                let gap = q.distance - offset;
                if gap >= 0.0 {
                    return None;
                }
                let delta = -gap;
                let m = p.m[i];
                let fn_ = kappa * m * delta / (dt * dt);
                let n = q.normal;
                let vrel = p.v[i] - tool.velocity;
                let vt = vrel - n * vrel.dot(n);
                let vts = vt.length();
                let mut f = n * fn_;
                let mut power = 0.0;
                if mu > 0.0 && vts > 0.0 {
                    let ft = (mu * fn_).min(kappa * m * vts / dt);
                    f -= vt * (ft / vts);
                    power = ft * vts;
                }
                Some((i, f, power, 0.5 * fn_ * delta, m))
            })
            .collect();
        let mut out = ContactResult::default();
        self.particles
            .flags
            .par_iter_mut()
            .for_each(|f| *f &= !flags::CONTACT);
        let p = &mut self.particles;
        for &(i, f, power, stored, m) in &results {
            p.flags[i] |= flags::CONTACT;
            self.acc[i] += f / m;
            out.force_on_tool -= f;
            out.dissipated += power * dt;
            out.stored += stored;
            out.count += 1;
            if heat_fraction > 0.0 {
                heat[i] += heat_fraction * power / (m * mat.cp(p.temp[i]));
            }
        }
        out
    }
}
