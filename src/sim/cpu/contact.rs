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
    /// f_t = -min(mu(|v_t|) f_n, kappa m |v_t| / dt) t (mu speed-dependent, `Contact::friction_at`); adds contact accelerations and friction heat.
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
        let kappa = c.penalty;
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
                let mu = c.friction_at(vts);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A coarse silk cut at μ = 0.1 with `extra`, `steps` steps: the solver and the mean
    /// cutting force over the last half.
    fn cut(extra: &[&str], steps: usize) -> (CpuSolver, f64) {
        let mut sets = vec!["contact.friction=0.1"];
        sets.extend_from_slice(extra);
        crate::sim::cpu::coarse_silk_cut(&sets, steps)
    }

    #[test]
    fn the_friction_coefficient_falls_with_sliding_speed_and_is_coulombs_without_a_drop() {
        let mut c = crate::scenario::Contact {
            friction: 0.1,
            ..Default::default()
        };
        assert_eq!(c.friction_at(0.0), 0.1);
        assert_eq!(c.friction_at(50.0), 0.1);
        c.friction_speed_drop = 0.3;
        c.friction_decay_speed = 2.0;
        assert!((c.friction_at(0.0) - 0.4).abs() < 1e-15);
        assert!((c.friction_at(2.0) - (0.1 + 0.3 / std::f64::consts::E)).abs() < 1e-15);
        assert!((c.friction_at(100.0) - 0.1).abs() < 1e-12);
    }

    /// No speed drop is the Coulomb run bit for bit (whatever the decay speed); with a decay
    /// speed far above every sliding speed the law is Coulomb friction at friction + drop. (A
    /// mean force over a short coarse cut is no test of the law in between: a change of 1e-7
    /// in mu moves it by 3 %, friction 0.1 against 0.6 by 5 %.)
    #[test]
    fn speed_dependent_friction_at_zero_drop_is_the_base_run_and_coulomb_in_its_limit() {
        let steps = 3000;
        let (a, low) = cut(&[], steps);
        let (b, fb) = cut(&["contact.friction_decay_speed=3.0"], steps);
        assert_eq!(low, fb);
        assert_eq!(a.particles.x, b.particles.x);
        assert_eq!(a.particles.s, b.particles.s);
        assert!(low > 0.0, "the tool is not cutting: {low} N");
        // With a decay speed far above every sliding speed the law is Coulomb friction at
        // friction + drop: the same state after a few hundred steps (before the cut's own
        // sensitivity amplifies the 1e-7 difference in mu).
        let (c, _) = cut(&["contact.friction=0.6"], 300);
        let (d, _) = cut(
            &[
                "contact.friction_speed_drop=0.5",
                "contact.friction_decay_speed=1e7",
            ],
            300,
        );
        let dx = c
            .particles
            .x
            .iter()
            .zip(&d.particles.x)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(
            dx < 1e-6 * 1e-6,
            "positions differ by up to {dx} m after 300 steps"
        );
    }
}
