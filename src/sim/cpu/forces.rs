//! Neighbour loops: artificial stress, momentum and energy rates (with the correction matrices),
//! heat conduction, velocity gradient and XSPH.

use super::scatter::pair_sums;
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
    /// M_i = sum_j V_j (x_j - x_i) ⊗ grad_i W_ij, stored inverted, for the velocity gradient.
    /// Each pair is evaluated once and its terms added to both particles (momentum exchanged
    /// as ±m t_ij, so it is conserved pair by pair), in blocks that fix the order of every sum.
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
        let inv_w_dp = 1.0 / self.w_dp;
        let pse = self.pse_factor;
        let thermal = conduction != Conduction::None;
        // What a pair reads of each particle, side by side in one array: a pair then touches
        // one run of memory per row of cells instead of one per quantity.
        let side: Vec<ForceSide<S>> = (0..n)
            .into_par_iter()
            .map(|i| ForceSide {
                x: S::v(p.x[i]),
                v: S::v(p.v[i]),
                a: S::sym(&(p.stress(i) * (1.0 / (p.rho[i] * p.rho[i])))),
                r: S::sym(&art[i]),
                m: p.m[i],
                vol: vol[i],
                rho: p.rho[i],
                sound: mat.wave_speed(p.temp[i]),
                has_art: art[i] != DMat3::ZERO,
            })
            .collect();
        // Temperature and conductivity (W/(m K)) apart: only conduction reads them.
        let heat_side: Vec<[f64; 2]> = if thermal {
            (0..n)
                .into_par_iter()
                .map(|i| [p.temp[i], mat.conductivity_at(p.temp[i])])
                .collect()
        } else {
            Vec::new()
        };
        let mut sums = vec![ForceSums::<S>::ZERO; n];
        pair_sums(nb, &side, &mut sums, |k, i, j, si, sj, own, other| {
            let xij = si.x - sj.x;
            let g = xij * nb.dw_r[k];
            let r2 = S::dot(xij, xij);
            if correct {
                // M_i gets V_j (x_j − x_i) ⊗ grad_i W_ij, M_j the same with V_i.
                // Symmetric: grad_i W_ij is parallel to x_ij.
                let o = S::sym_outer(xij, g);
                own.m -= o * sj.vol;
                other.m -= o * si.vol;
            }
            if mech {
                // a_i = Σ_j m_j t_ij and a_j = −Σ_i m_i t_ij with
                // t_ij = (A_i + A_j − Π_ij + f_ij (R_i + R_j)) grad_i W_ij, A = σ/ρ².
                let vij = si.v - sj.v;
                let mut t = S::sym_mul(si.a + sj.a, g);
                // Heating of both particles per unit mass of the other.
                let mut de = 0.0;
                let vx = S::dot(vij, xij);
                if vx < 0.0 {
                    let mu = h * vx / (r2 + eta2);
                    let c = 0.5 * (si.sound + sj.sound);
                    let rho = 0.5 * (si.rho + sj.rho);
                    let pi = (-alpha * c * mu + beta * mu * mu) / rho;
                    // Π_ij enters as −Π_ij I, its heating as +Π v_ij·g / 2.
                    t -= g * pi;
                    de += 0.5 * pi * S::dot(vij, g);
                }
                if use_art && (si.has_art || sj.has_art) {
                    let ratio = nb.w[k] * inv_w_dp;
                    let f = match n_int {
                        Some(n) => int_power(ratio, n),
                        None => ratio.powf(n_exp),
                    };
                    let rg = S::sym_mul(si.r + sj.r, g) * f;
                    t += rg;
                    de -= 0.5 * S::dot(vij, rg);
                }
                own.a += t * sj.m;
                other.a -= t * si.m;
                own.de += de * sj.m;
                other.de += de * si.m;
            }
            if thermal {
                let ([ti, ci], [tj, cj]) = (heat_side[i], heat_side[j]);
                let dtemp = tj - ti;
                // lap_i gets V_j q_ij, lap_j gets −V_i q_ij.
                let q = match conduction {
                    Conduction::Brookshaw => -(ci + cj) * dtemp * S::dot(xij, g) / (r2 + eta2),
                    Conduction::Pse => {
                        let kbar = 2.0 * ci * cj / (ci + cj);
                        kbar * dtemp * pse * nb.w[k]
                    }
                    Conduction::None => 0.0,
                };
                own.lap += sj.vol * q;
                other.lap -= si.vol * q;
            }
        });
        self.acc
            .par_iter_mut()
            .zip(self.heat.par_iter_mut())
            .zip(self.visc_heat.par_iter_mut())
            .zip(self.minv.par_iter_mut())
            .zip(sums.par_iter())
            .enumerate()
            .for_each(|(i, ((((acc, heat), vh), minv), sum))| {
                *acc = S::to_v3(sum.a);
                *minv = if correct {
                    let m = S::sym_full(sum.m);
                    let det = S::det(&m);
                    if det.is_finite() && det > 1e-3 {
                        S::to_m3(S::inverse(&m), 1.0)
                    } else {
                        DMat3::IDENTITY
                    }
                } else {
                    DMat3::IDENTITY
                };
                *vh = sum.de;
                *heat = if p.flags[i] & flags::FIX_T != 0 {
                    0.0
                } else {
                    sum.lap / (p.rho[i] * mat.cp(p.temp[i]))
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
        let vol = &self.vol;
        let side: Vec<GradientSide<S>> = (0..p.len())
            .into_par_iter()
            .map(|i| GradientSide {
                x: S::v(p.x[i]),
                v: S::v(p.v[i]),
                m: p.m[i],
                vol: vol[i],
            })
            .collect();
        let rho = &p.rho;
        let mut sums = vec![GradientSums::<S>::ZERO; p.len()];
        pair_sums(nb, &side, &mut sums, |k, i, j, si, sj, own, other| {
            let vji = sj.v - si.v;
            let grad = (si.x - sj.x) * nb.dw_r[k];
            // (v_j − v_i) ⊗ grad_i W_ij is the same from both sides (two signs flip).
            let o = S::outer(vji, grad);
            own.g += o * sj.vol;
            other.g += o * si.vol;
            own.g_energy += o * sj.m;
            other.g_energy += o * si.m;
            if eps > 0.0 {
                let c = 2.0 * nb.w[k] / (rho[i] + rho[j]);
                own.dv += vji * (c * sj.m);
                other.dv -= vji * (c * si.m);
            }
        });
        self.grad_v
            .par_iter_mut()
            .zip(self.grad_v_energy.par_iter_mut())
            .zip(self.xsph.par_iter_mut())
            .zip(sums.par_iter())
            .enumerate()
            .for_each(|(i, (((gv, ge), xsph), sum))| {
                // At the penalty wall the velocity field is not smooth enough for the
                // one-sided correction: it amplifies the contact jitter into spurious
                // compression. Contact particles keep the plain SPH gradient.
                *gv = if p.flags[i] & flags::CONTACT != 0 {
                    S::to_m3(sum.g, 0.0)
                } else {
                    S::to_m3(sum.g * S::m(&minv[i]), 0.0)
                };
                // The gradient the momentum equation is the dual of: stress power with it
                // conserves total energy exactly in the semi-discrete equations.
                *ge = S::to_m3(sum.g_energy * (1.0 / p.rho[i]), 0.0);
                *xsph = S::to_v3(sum.dv * eps);
            });
    }
}

/// What the force pass's pairs read of a particle: 192 bytes in 3-D, 128 in the plane,
/// aligned to a cache line, so that a pair's reads of its other particle touch three (two)
/// lines, not four.
#[derive(Clone, Copy)]
#[repr(align(64))]
struct ForceSide<S: Space> {
    x: S::V,
    v: S::V,
    /// σ/ρ² (Pa m⁶/kg²), symmetric.
    a: S::Sym,
    /// Gray et al.'s artificial stress R (same unit), symmetric.
    r: S::Sym,
    m: f64,
    vol: f64,
    rho: f64,
    sound: f64,
    has_art: bool,
}

/// A particle's sums over its pairs in the force pass (88 bytes in 3-D padded to 96, so that
/// the other particle's read-modify-write touches two cache lines, never three).
#[derive(Clone, Copy)]
#[repr(align(32))]
struct ForceSums<S: Space> {
    /// Acceleration (m/s²).
    a: S::V,
    /// Viscous and artificial-stress heating (W/kg).
    de: f64,
    /// Conduction: ∇·(λ∇T) (W/m³).
    lap: f64,
    /// The Randles–Libersky moment matrix (symmetric).
    m: S::Sym,
}

impl<S: Space> ForceSums<S> {
    const ZERO: Self = ForceSums {
        a: S::ZERO_V,
        de: 0.0,
        lap: 0.0,
        m: S::ZERO_SYM,
    };
}

/// What the velocity-gradient pass's pairs read of a particle: one cache line (the density,
/// which only XSPH reads, apart).
#[derive(Clone, Copy)]
#[repr(align(64))]
struct GradientSide<S: Space> {
    x: S::V,
    v: S::V,
    m: f64,
    vol: f64,
}

/// A particle's sums over its pairs in the velocity-gradient pass (168 bytes in 3-D padded to
/// 192 and aligned to a line: three cache lines, never four).
#[derive(Clone, Copy)]
#[repr(align(64))]
struct GradientSums<S: Space> {
    /// Σ V_j (v_j − v_i) ⊗ grad_i W_ij (1/s, before the correction).
    g: S::M,
    /// Σ m_j (v_j − v_i) ⊗ grad_i W_ij (kg/(m³ s)).
    g_energy: S::M,
    /// XSPH's velocity difference (m/s, before ε).
    dv: S::V,
}

impl<S: Space> GradientSums<S> {
    const ZERO: Self = GradientSums {
        g: S::ZERO_M,
        g_energy: S::ZERO_M,
        dv: S::ZERO_V,
    };
}

#[cfg(test)]
mod tests {
    /// The sizes the layout's comments state: each pass's per-particle side and sums fill
    /// whole cache lines (or an exact half), so that a pair's reads of its other particle
    /// touch no more lines than the data needs.
    #[test]
    fn the_pair_loop_sides_and_sums_fill_whole_cache_lines() {
        use super::super::space::{Plane, Solid};
        use super::{ForceSide, ForceSums, GradientSide, GradientSums};
        use std::mem::{align_of, size_of};
        assert_eq!(size_of::<ForceSide<Solid>>(), 192);
        assert_eq!(size_of::<ForceSide<Plane>>(), 128);
        assert_eq!(size_of::<ForceSums<Solid>>(), 96);
        assert_eq!(size_of::<GradientSide<Solid>>(), 64);
        assert_eq!(size_of::<GradientSums<Solid>>(), 192);
        assert_eq!(align_of::<ForceSide<Solid>>(), 64);
        assert_eq!(align_of::<GradientSums<Plane>>(), 64);
    }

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
