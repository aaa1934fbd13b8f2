//! Neighbour loops: artificial stress, momentum and energy rates (with the correction matrices),
//! heat conduction, velocity gradient and XSPH.

use super::space::{Plane, Solid, Space};
use super::CpuSolver;
use crate::scenario::Conduction;
use crate::sim::particles::flags;
use crate::sim::{eigen_sym, map_principal_plane};
use glam::{DMat3, DVec3};
use rayon::prelude::*;

/// x^n for a small non-negative integer n by repeated squaring, inline (`f64::powi` is a
/// library call, and this is in the innermost pair loop).
#[inline(always)]
fn int_power(x: f64, n: i32) -> f64 {
    let (mut base, mut e, mut out) = (x, n.unsigned_abs(), 1.0);
    while e > 0 {
        if e & 1 == 1 {
            out *= base;
        }
        base *= base;
        e >>= 1;
    }
    if n < 0 {
        1.0 / out
    } else {
        out
    }
}

/// All eigenvalues of the symmetric `a` negative: −a positive definite, by its leading
/// principal minors (Sylvester's criterion).
fn negative_definite(a: &DMat3) -> bool {
    let m1 = -a.x_axis.x;
    let m2 = a.x_axis.x * a.y_axis.y - a.x_axis.y * a.y_axis.x;
    let m3 = -a.determinant();
    m1 > 0.0 && m2 > 0.0 && m3 > 0.0
}

impl CpuSolver {
    /// V_j = m_j / rho_j, once per step (the density changes only in the update) instead of
    /// once per pair; the correction, force and velocity-gradient passes read it.
    pub(super) fn volumes(&mut self) {
        let p = &self.particles;
        self.vol.clear();
        self.vol
            .par_extend(p.m.par_iter().zip(p.rho.par_iter()).map(|(m, r)| m / r));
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
        let plane = self.model.dim == 2;
        self.art.par_iter_mut().enumerate().for_each(|(i, out)| {
            let sigma = p.stress(i);
            if plane {
                let r2 = p.rho[i] * p.rho[i];
                *out = map_principal_plane(&sigma, |l| if l > 0.0 { -eps * l / r2 } else { 0.0 });
                return;
            }
            if negative_definite(&sigma) || sigma == DMat3::ZERO {
                // No tensile principal stress: nothing to add (and no eigen-solve).
                *out = DMat3::ZERO;
                return;
            }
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
    /// The same pair loop forms the Randles & Libersky (1996) correction
    /// M_i = sum_j V_j (x_j - x_i) ⊗ grad_i W_ij, stored inverted, for the velocity gradient
    /// (one walk over the pairs instead of two; the sums are the ones a separate pass made, bit
    /// for bit: (x_j - x_i) V_j ⊗ (x_j - x_i)(−dW/dr)/r = −(x_ij V_j ⊗ grad_i W_ij) exactly).
    pub(super) fn forces(&mut self) {
        let n = self.particles.len();
        self.minv.resize(n, DMat3::IDENTITY);
        self.acc.resize(n, DVec3::ZERO);
        self.heat.resize(n, 0.0);
        self.visc_heat.resize(n, 0.0);
        if self.model.dim == 2 {
            self.forces_in::<Plane>();
        } else {
            self.forces_in::<Solid>();
        }
    }

    fn forces_in<S: Space>(&mut self) {
        let n = self.particles.len();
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
        let correct = mech && sv.correction;
        let vol = &self.vol;
        let has_art: Vec<bool> = art.par_iter().map(|a| *a != DMat3::ZERO).collect();
        let art: Vec<S::M> = art.par_iter().map(S::m).collect();
        let xs: Vec<S::V> = p.x.par_iter().map(|x| S::v(*x)).collect();
        let vs: Vec<S::V> = p.v.par_iter().map(|v| S::v(*v)).collect();
        let inv_w_dp = 1.0 / self.w_dp;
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
        let sigma_over_rho2: Vec<S::M> = (0..n)
            .into_par_iter()
            .map(|i| S::m(&(p.stress(i) * (1.0 / (p.rho[i] * p.rho[i])))))
            .collect();
        self.acc
            .par_iter_mut()
            .zip(self.heat.par_iter_mut())
            .zip(self.visc_heat.par_iter_mut())
            .zip(self.minv.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((acc, heat), vh), minv))| {
                let (xi, vi, ai) = (xs[i], vs[i], sigma_over_rho2[i]);
                let art_i = has_art[i];
                // a_i = sum_j m_j (A_i + A_j + Pi_ij + R_ij f_ij) grad_i W_ij with A = sigma/rho^2:
                // the A_i term is A_i (sum_j m_j grad_i W_ij), applied once after the loop.
                let mut mg = S::ZERO_V;
                let mut a = S::ZERO_V;
                let mut de = 0.0;
                let mut lap = 0.0;
                let mut m = S::ZERO_M;
                for k in nb.neighbours_of(i) {
                    let j = nb.j[k] as usize;
                    let xij = xi - xs[j];
                    let g = xij * nb.dw_r[k];
                    let r2 = S::dot(xij, xij);
                    if correct {
                        m -= S::outer(xij * vol[j], g);
                    }
                    if mech {
                        let mj = p.m[j];
                        let vij = vi - vs[j];
                        mg += g * mj;
                        a += (sigma_over_rho2[j] * g) * mj;
                        let vx = S::dot(vij, xij);
                        if vx < 0.0 {
                            let mu = h * vx / (r2 + eta2);
                            let c = 0.5 * (sound[i] + sound[j]);
                            let rho = 0.5 * (p.rho[i] + p.rho[j]);
                            let pi = (-alpha * c * mu + beta * mu * mu) / rho;
                            // Pi_ij enters as -Pi_ij I: a -= m_j Pi g, heating +m_j Pi v_ij.g / 2.
                            let mpi = mj * pi;
                            a -= g * mpi;
                            de += 0.5 * mpi * S::dot(vij, g);
                        }
                        if use_art && (art_i || has_art[j]) {
                            let ratio = nb.w[k] * inv_w_dp;
                            let f = match n_int {
                                Some(n) => int_power(ratio, n),
                                None => ratio.powf(n_exp),
                            };
                            let rg = ((art[i] + art[j]) * g) * (f * mj);
                            a += rg;
                            de -= 0.5 * S::dot(vij, rg);
                        }
                    }
                    if conduction != Conduction::None {
                        let vj = vol[j];
                        let dtemp = p.temp[j] - p.temp[i];
                        lap += match conduction {
                            Conduction::Brookshaw => {
                                -vj * (cond[i] + cond[j]) * dtemp * S::dot(xij, g) / (r2 + eta2)
                            }
                            Conduction::Pse => {
                                let kbar = 2.0 * cond[i] * cond[j] / (cond[i] + cond[j]);
                                vj * kbar * dtemp * pse * nb.w[k]
                            }
                            Conduction::None => 0.0,
                        };
                    }
                }
                a += ai * mg;
                *acc = S::to_v3(a);
                *minv = if correct {
                    let det = S::det(&m);
                    if det.is_finite() && det > 1e-3 {
                        S::to_m3(S::inverse(&m), 1.0)
                    } else {
                        DMat3::IDENTITY
                    }
                } else {
                    DMat3::IDENTITY
                };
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
        self.grad_v_energy.resize(n, DMat3::ZERO);
        if self.model.dim == 2 {
            self.velocity_gradient_in::<Plane>();
        } else {
            self.velocity_gradient_in::<Solid>();
        }
    }

    fn velocity_gradient_in<S: Space>(&mut self) {
        let p = &self.particles;
        let nb = &self.nb;
        let minv = &self.minv;
        let eps = self.model.scenario.solver.xsph;
        let vs: Vec<S::V> = p.v.par_iter().map(|v| S::v(*v)).collect();
        let xs: Vec<S::V> = p.x.par_iter().map(|x| S::v(*x)).collect();
        let vol = &self.vol;
        self.grad_v
            .par_iter_mut()
            .zip(self.grad_v_energy.par_iter_mut())
            .zip(self.xsph.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((gv, ge), xsph))| {
                let (vi, xi) = (vs[i], xs[i]);
                let mut g = S::ZERO_M;
                let mut g_energy = S::ZERO_M;
                let mut dv = S::ZERO_V;
                for k in nb.neighbours_of(i) {
                    let j = nb.j[k] as usize;
                    let vji = vs[j] - vi;
                    let grad = (xi - xs[j]) * nb.dw_r[k];
                    g += S::outer(vji * vol[j], grad);
                    g_energy += S::outer(vji * p.m[j], grad);
                    if eps > 0.0 {
                        dv += vji * (2.0 * p.m[j] / (p.rho[i] + p.rho[j]) * nb.w[k]);
                    }
                }
                // At the penalty wall the velocity field is not smooth enough for the
                // one-sided correction: it amplifies the contact jitter into spurious
                // compression. Contact particles keep the plain SPH gradient.
                *gv = if p.flags[i] & flags::CONTACT != 0 {
                    S::to_m3(g, 0.0)
                } else {
                    S::to_m3(g * S::m(&minv[i]), 0.0)
                };
                // The gradient the momentum equation is the dual of: stress power with it
                // conserves total energy exactly in the semi-discrete equations.
                *ge = S::to_m3(g_energy * (1.0 / p.rho[i]), 0.0);
                *xsph = S::to_v3(dv * eps);
            });
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn negative_definite_is_all_eigenvalues_negative() {
        use glam::{DMat3, DVec3};
        let r = DMat3::from_rotation_x(0.4) * DMat3::from_rotation_z(1.1);
        for (l, expect) in [
            ([-1.0, -2.0, -3.0], true),
            ([-1.0, -2.0, 1e-9], false),
            ([-1.0, 1e-6, -3.0], false),
            ([4.0, -2.0, -3.0], false),
        ] {
            let a = r * DMat3::from_diagonal(DVec3::from_array(l)) * r.transpose();
            assert_eq!(super::negative_definite(&a), expect, "{l:?}");
        }
    }

    #[test]
    fn int_power_is_powi() {
        for x in [0.0, 0.3, 1.0, 1.7] {
            for n in [-3, 0, 1, 2, 3, 4, 6] {
                let (a, b) = (super::int_power(x, n), f64::powi(x, n));
                assert!(
                    (a - b).abs() <= 1e-15 * b.abs() || a == b,
                    "{x}^{n}: {a} against {b}"
                );
            }
        }
    }
}
