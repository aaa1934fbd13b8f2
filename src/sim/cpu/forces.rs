//! Neighbour loops: correction matrices, artificial stress, momentum and energy rates,
//! heat conduction, velocity gradient and XSPH.

use super::CpuSolver;
use crate::scenario::Conduction;
use crate::sim::particles::flags;
use crate::sim::{eigen_sym, outer};
use glam::{DMat3, DVec3};
use rayon::prelude::*;

impl CpuSolver {
    /// Randles & Libersky (1996) correction: M_i = sum_j V_j (x_j - x_i) ⊗ grad_i W_ij, stored inverted.
    pub(super) fn correction_matrices(&mut self) {
        let n = self.particles.len();
        self.minv.resize(n, DMat3::IDENTITY);
        if !self.model.scenario.solver.correction {
            self.minv.iter_mut().for_each(|m| *m = DMat3::IDENTITY);
            return;
        }
        let p = &self.particles;
        let nb = &self.nb;
        let two_d = self.model.dim == 2;
        self.minv.par_iter_mut().enumerate().for_each(|(i, out)| {
            let mut m = DMat3::ZERO;
            for k in nb.neighbours_of(i) {
                let j = nb.j[k] as usize;
                let vj = p.m[j] / p.rho[j];
                m += outer((p.x[j] - p.x[i]) * vj, nb.grad[k]);
            }
            if two_d {
                m.z_axis.z = 1.0;
            }
            let det = m.determinant();
            *out = if det.is_finite() && det > 1e-3 {
                m.inverse()
            } else {
                DMat3::IDENTITY
            };
        });
    }

    /// Gray, Monaghan & Swift (2001) artificial stress: R = -eps sigma'/rho^2 on tensile principal components.
    pub(super) fn artificial_stress(&mut self) {
        let eps = self.model.scenario.solver.artificial_stress;
        let n = self.particles.len();
        self.art.resize(n, DMat3::ZERO);
        if eps == 0.0 {
            self.art.iter_mut().for_each(|a| *a = DMat3::ZERO);
            return;
        }
        let p = &self.particles;
        self.art.par_iter_mut().enumerate().for_each(|(i, out)| {
            let sigma = p.stress(i);
            let (l, q) = eigen_sym(&sigma);
            let r2 = p.rho[i] * p.rho[i];
            let r = DVec3::new(
                if l.x > 0.0 { -eps * l.x / r2 } else { 0.0 },
                if l.y > 0.0 { -eps * l.y / r2 } else { 0.0 },
                if l.z > 0.0 { -eps * l.z / r2 } else { 0.0 },
            );
            *out = if r == DVec3::ZERO {
                DMat3::ZERO
            } else {
                q * DMat3::from_diagonal(r) * q.transpose()
            };
        });
    }

    /// Momentum rate from sigma^n with artificial viscosity and artificial stress (Monaghan 1992;
    /// Gray et al. 2001), viscous heating, and the conduction term (Brookshaw 1985 or PSE).
    pub(super) fn forces(&mut self) {
        let n = self.particles.len();
        self.acc.resize(n, DVec3::ZERO);
        self.heat.resize(n, 0.0);
        self.visc_heat.resize(n, 0.0);
        let p = &self.particles;
        let nb = &self.nb;
        let art = &self.art;
        let mat = &self.model.material;
        let sv = &self.model.scenario.solver;
        let th = &self.model.scenario.thermal;
        let mech = sv.mechanics;
        let conduction = if th.enabled {
            th.conduction
        } else {
            Conduction::None
        };
        let (alpha, beta) = (sv.av_alpha, sv.av_beta);
        let h = self.model.kernel.h;
        let eta2 = 0.01 * h * h;
        let n_exp = sv.artificial_stress_exponent;
        let n_int = (n_exp.fract() == 0.0).then_some(n_exp as i32);
        let use_art = sv.artificial_stress > 0.0;
        let has_art: Vec<bool> = art.par_iter().map(|a| *a != DMat3::ZERO).collect();
        let w_dp = self.w_dp;
        let pse = self.pse_factor;
        let sound: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| mat.wave_speed(p.temp[i]))
            .collect();
        let cond: Vec<f64> = if conduction != Conduction::None {
            (0..n)
                .into_par_iter()
                .map(|i| mat.conductivity_at(p.temp[i]))
                .collect()
        } else {
            Vec::new()
        };
        let sigma_over_rho2: Vec<DMat3> = (0..n)
            .into_par_iter()
            .map(|i| p.stress(i) * (1.0 / (p.rho[i] * p.rho[i])))
            .collect();
        self.acc
            .par_iter_mut()
            .zip(self.heat.par_iter_mut())
            .zip(self.visc_heat.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((acc, heat), vh))| {
                let (xi, vi, ai) = (p.x[i], p.v[i], sigma_over_rho2[i]);
                let mut a = DVec3::ZERO;
                let mut de = 0.0;
                let mut lap = 0.0;
                for k in nb.neighbours_of(i) {
                    let j = nb.j[k] as usize;
                    let g = nb.grad[k];
                    let xij = xi - p.x[j];
                    let r2 = xij.length_squared();
                    if mech {
                        let vij = vi - p.v[j];
                        let mut t = ai + sigma_over_rho2[j];
                        let vx = vij.dot(xij);
                        let mut t_extra = DMat3::ZERO;
                        if vx < 0.0 {
                            let mu = h * vx / (r2 + eta2);
                            let c = 0.5 * (sound[i] + sound[j]);
                            let rho = 0.5 * (p.rho[i] + p.rho[j]);
                            let pi = (-alpha * c * mu + beta * mu * mu) / rho;
                            t_extra -= DMat3::IDENTITY * pi;
                        }
                        if use_art && (has_art[i] || has_art[j]) {
                            let ratio = nb.w[k] / w_dp;
                            let f = match n_int {
                                Some(n) => ratio.powi(n),
                                None => ratio.powf(n_exp),
                            };
                            t_extra += (art[i] + art[j]) * f;
                        }
                        t += t_extra;
                        a += (t * g) * p.m[j];
                        de -= 0.5 * p.m[j] * vij.dot(t_extra * g);
                    }
                    if conduction != Conduction::None {
                        let vj = p.m[j] / p.rho[j];
                        let dtemp = p.temp[j] - p.temp[i];
                        lap += match conduction {
                            Conduction::Brookshaw => {
                                -vj * (cond[i] + cond[j]) * dtemp * xij.dot(g) / (r2 + eta2)
                            }
                            Conduction::Pse => {
                                let kbar = 2.0 * cond[i] * cond[j] / (cond[i] + cond[j]);
                                vj * kbar * dtemp * pse * nb.w[k]
                            }
                            Conduction::None => 0.0,
                        };
                    }
                }
                *acc = a;
                *vh = de;
                *heat = if p.flags[i] & flags::FIX_T != 0 {
                    0.0
                } else {
                    lap / (p.rho[i] * mat.cp(p.temp[i]))
                };
            });
    }

    /// Velocity gradient L_i = [sum_j V_j (v_j - v_i) ⊗ grad_i W_ij] M_i^{-1} and the XSPH correction.
    pub(super) fn velocity_gradient(&mut self) {
        let n = self.particles.len();
        self.grad_v.resize(n, DMat3::ZERO);
        self.xsph.resize(n, DVec3::ZERO);
        let p = &self.particles;
        let nb = &self.nb;
        let minv = &self.minv;
        let eps = self.model.scenario.solver.xsph;
        self.grad_v_energy.resize(n, DMat3::ZERO);
        self.grad_v
            .par_iter_mut()
            .zip(self.grad_v_energy.par_iter_mut())
            .zip(self.xsph.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((gv, ge), xs))| {
                let vi = p.v[i];
                let mut g = DMat3::ZERO;
                let mut g_energy = DMat3::ZERO;
                let mut dv = DVec3::ZERO;
                for k in nb.neighbours_of(i) {
                    let j = nb.j[k] as usize;
                    let vji = p.v[j] - vi;
                    g += outer(vji * (p.m[j] / p.rho[j]), nb.grad[k]);
                    g_energy += outer(vji * p.m[j], nb.grad[k]);
                    if eps > 0.0 {
                        dv += vji * (2.0 * p.m[j] / (p.rho[i] + p.rho[j]) * nb.w[k]);
                    }
                }
                // At the penalty wall the velocity field is not smooth enough for the
                // one-sided correction: it amplifies the contact jitter into spurious
                // compression. Contact particles keep the plain SPH gradient.
                *gv = if p.flags[i] & flags::CONTACT != 0 {
                    g
                } else {
                    g * minv[i]
                };
                // The gradient the momentum equation is the dual of: stress power with it
                // conserves total energy exactly in the semi-discrete equations.
                *ge = g_energy * (1.0 / p.rho[i]);
                *xs = dv * eps;
            });
    }
}
