//! Per-particle update: continuity, Jaumann stress rate, radial return, damage,
//! thermal update and equation of state.

use super::CpuSolver;
use crate::material::{ddot, BrittleFracture};
use crate::sim::particles::flags;
use glam::DMat3;
use rayon::prelude::*;

impl CpuSolver {
    /// Returns the plastic work of the step (J, per metre in plane strain).
    pub(super) fn constitutive(&mut self, dt: f64) -> f64 {
        let mat = &self.model.material;
        let sv = &self.model.scenario.solver;
        let th = &self.model.scenario.thermal;
        let mech = sv.mechanics;
        let thermal = th.enabled;
        let tq = th.taylor_quinney;
        let grad_v = &self.grad_v;
        let grad_e = &self.grad_v_energy;
        let heat = &self.heat;
        let visc = &self.visc_heat;
        let p = &mut self.particles;
        let n = p.len();
        let brittle = mat.damage.brittle().copied();
        let jc_temps = match mat.flow {
            crate::material::FlowLaw::JohnsonCook { t_ref, t_melt, .. } => Some((t_ref, t_melt)),
            _ => None,
        };
        // Split borrows so that each array is updated in place in one parallel loop.
        let crate::sim::Particles {
            rho,
            e,
            p: pres,
            s,
            back,
            eps_p,
            eps_p_rate,
            strain_rate,
            temp,
            damage,
            flags: fl,
            m,
            ..
        } = p;
        let m: &Vec<f64> = m;
        (0..n)
            .into_par_iter()
            .zip(rho.par_iter_mut())
            .zip(e.par_iter_mut())
            .zip(pres.par_iter_mut())
            .zip(s.par_iter_mut())
            .zip(back.par_iter_mut())
            .zip(eps_p.par_iter_mut())
            .zip(eps_p_rate.par_iter_mut())
            .zip(strain_rate.par_iter_mut())
            .zip(temp.par_iter_mut())
            .zip(damage.par_iter_mut())
            .zip(fl.par_iter_mut())
            .map(
                |(((((((((((i, rho), e), pr), s), back), ep), epr), sr), t), dmg), f)| {
                    let t0 = *t;
                    let mut d_wp = 0.0;
                    if mech {
                        let l = grad_v[i];
                        let d = (l + l.transpose()) * 0.5;
                        let w = (l - l.transpose()) * 0.5;
                        let tr = d.x_axis.x + d.y_axis.y + d.z_axis.z;
                        let dev = d - DMat3::IDENTITY * (tr / 3.0);
                        *rho *= 1.0 - dt * tr;
                        let failed = *f & flags::FAILED != 0;
                        if failed {
                            // A failed particle is a fragment: the opening around it is a
                            // crack (void), not dilated material (docs/physics.md).
                            *rho = rho.max(mat.rho0);
                        }
                        // Fragments of the other damage kinds have no strength; a cracked
                        // particle of the brittle model keeps compression and friction.
                        let fragment = failed && brittle.is_none();
                        let ge = grad_e[i];
                        let (g, k) = mat.moduli(t0);
                        let rref = mat.reference_density(t0);
                        let rate = (2.0 / 3.0 * ddot(&dev, &dev)).sqrt();
                        *sr = rate;
                        let s_old = *s;
                        // The brittle model stores the nominal deviator; the flow rule acts on
                        // the effective one behind it.
                        let s_eff_old = match brittle {
                            Some(b) if *dmg > 0.0 => {
                                let qn = crate::material::flow_von_mises(s);
                                let qe = b.effective_q(*dmg, qn, pr.max(0.0));
                                if qn > 0.0 {
                                    *s * (qe / qn)
                                } else {
                                    *s
                                }
                            }
                            _ => *s,
                        };
                        let s_trial =
                            s_eff_old + (dev * (2.0 * g) + w * s_eff_old - s_eff_old * w) * dt;
                        let back_rot = *back + (w * *back - *back * w) * dt;
                        let (mut s_new, back_new, d_eps, sy) = if fragment {
                            (DMat3::ZERO, DMat3::ZERO, 0.0, 0.0)
                        } else {
                            let r = mat.flow.radial_return(
                                s_trial,
                                back_rot,
                                *ep,
                                crate::material::StepRates {
                                    total: rate / mat.rate_divisor,
                                    dt: dt * mat.rate_divisor,
                                },
                                t0,
                                g,
                            );
                            (r.s, r.back, r.d_eps_p, r.yield_stress)
                        };
                        // Crack band: damage from the largest principal effective stress, with
                        // the pressure of the step's start energy (the energy needs the
                        // nominal stress, which needs the damage).
                        let mut dev_factor = 1.0;
                        if let Some(b) = brittle {
                            let young = 9.0 * k * g / (3.0 * k + g);
                            let st = b.strains(young, mat.poisson);
                            let m_mod = k + 4.0 / 3.0 * g;
                            let p_eff = mat.eos.pressure(*rho, rref, k, *e);
                            let sig_eff = s_new - DMat3::IDENTITY * p_eff;
                            let e1 = crate::material::max_principal(&sig_eff) / m_mod;
                            let kappa = BrittleFracture::kappa_of(*dmg, st).max(e1);
                            *dmg = BrittleFracture::damage_at(kappa, st).max(*dmg);
                            if *dmg > 0.0 {
                                let q = crate::material::flow_von_mises(&s_new);
                                dev_factor = b.deviator_factor(*dmg, q, p_eff.max(0.0));
                                s_new *= dev_factor;
                            }
                            if *dmg >= 1.0 {
                                *f |= flags::FAILED;
                            }
                        }
                        *s = s_new;
                        *back = back_new;
                        *ep += d_eps;
                        *epr = d_eps / dt;
                        d_wp = if d_eps > 0.0 {
                            dev_factor * sy * d_eps / *rho
                        } else {
                            0.0
                        };
                        // Internal energy from the stress power at the mid-step stress.
                        let sigma_mid = (s_old + s_new) * 0.5 - DMat3::IDENTITY * *pr;
                        let d_energy = (ge + ge.transpose()) * 0.5;
                        *e += dt * (ddot(&sigma_mid, &d_energy) / *rho + visc[i]);
                        let mut p_new = mat.eos.pressure(*rho, rref, k, *e);
                        if brittle.is_some() {
                            p_new = BrittleFracture::nominal_pressure(*dmg, p_new);
                        } else if !failed && mat.damage.is_active() {
                            let q = crate::material::flow_von_mises(&s_new);
                            let t_star = jc_temps
                                .map_or(0.0, |(tr, tm)| ((t0 - tr) / (tm - tr)).clamp(0.0, 1.0));
                            *dmg = (*dmg
                                + mat.damage.increment(
                                    d_eps,
                                    p_new,
                                    q,
                                    rate / mat.rate_divisor,
                                    t_star,
                                ))
                            .min(1.0);
                            let sigma = s_new - DMat3::IDENTITY * p_new;
                            if *dmg >= 1.0 || mat.damage.fails_in_tension(&sigma) {
                                *dmg = 1.0;
                                *f |= flags::FAILED;
                                *s = DMat3::ZERO;
                                *back = DMat3::ZERO;
                            }
                        }
                        if *f & flags::FAILED != 0 {
                            p_new = p_new.max(0.0);
                        }
                        *pr = p_new;
                    }
                    if thermal && *f & flags::FIX_T == 0 {
                        let cp = mat.cp(t0);
                        *t = if mat.melting.is_none() {
                            t0 + dt * heat[i] + tq * d_wp / cp
                        } else {
                            mat.heat_to_temperature(t0, cp * dt * heat[i] + tq * d_wp, cp)
                        };
                    }
                    m[i] * d_wp
                },
            )
            .sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use crate::sim::cpu::coarse_silk_cut as cut;

    /// The diagnosis's thermal-softening lever: at a slope of 0 the cut with its temperature on
    /// is the plain cut bit for bit (nothing mechanical reads the temperature of this law), the
    /// chip heats, and a slope that halves the yield stress some 150 K above room temperature
    /// lowers the cutting force.
    #[test]
    fn thermal_softening_at_zero_is_the_plain_cut_and_softening_lowers_the_force() {
        let steps = 3000;
        let (plain, f_plain) = cut(&[], steps);
        let (warm, f_warm) = cut(&["thermal.enabled=true"], steps);
        assert_eq!(f_plain, f_warm);
        assert_eq!(plain.particles.x, warm.particles.x);
        assert_eq!(plain.particles.s, warm.particles.s);
        let hottest = warm.particles.temp.iter().cloned().fold(0.0, f64::max);
        assert!(hottest > 330.0, "the chip did not heat: {hottest} K");
        let (_, f_soft) = cut(
            &[
                "thermal.enabled=true",
                "material.bilinear.thermal_softening=3.3e-3",
            ],
            steps,
        );
        assert!(
            f_soft < 0.95 * f_plain,
            "softening did not lower the cutting force: {f_soft} N against {f_plain} N"
        );
    }
}
