//! Damage and failure: Johnson-Cook cumulative damage (Johnson & Cook 1985),
//! a constant failure strain, brittle tensile failure, and regularised brittle fracture
//! (crack band, Bazant & Oh 1983, with the fracture energy from K_IC; see docs/physics.md).

use crate::scenario::Damage;
use glam::DMat3;

#[derive(Debug, Clone, Copy)]
pub enum DamageModel {
    None,
    FailureStrain(f64),
    JohnsonCook { d: [f64; 5] },
    Tensile(f64),
    Brittle(BrittleFracture),
}

/// Regularised brittle fracture: isotropic damage D driven by the largest principal effective
/// stress, with linear softening over a crack band so that a band of width `band_width` takes
/// the fracture energy G_f = K_IC^2 (1 - nu^2) / E per unit crack area whatever the spacing.
/// Damage removes tensile pressure and shear; under compression the crack closes (pressure is
/// kept) and the cracked material keeps a frictional shear strength `residual_friction` p.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrittleFracture {
    /// Stress at which softening starts (Pa).
    pub tensile_strength: f64,
    /// Mode I fracture toughness K_IC (Pa m^0.5).
    pub toughness: f64,
    /// Friction coefficient of the cracked material's residual strength (-).
    pub residual_friction: f64,
    /// Width of the crack band (m); unless the scenario gives one, the smoothing length h
    /// (fitted: docs/physics.md says against what, and what 2h gave).
    pub band_width: f64,
}

/// The constrained (P-wave) modulus K + 4G/3 of Young's modulus `e` and Poisson ratio `nu`.
pub fn p_wave_modulus(e: f64, nu: f64) -> f64 {
    e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))
}

/// Damage at or above this is complete (the tensile stress left is below 1e-4 of the intact one).
pub const FULL_DAMAGE: f64 = 1.0 - 1e-4;

impl BrittleFracture {
    /// Fracture energy per unit crack area (J/m^2) in plane strain at Young's modulus `e`.
    pub fn fracture_energy(&self, e: f64, nu: f64) -> f64 {
        self.toughness * self.toughness * (1.0 - nu * nu) / e
    }

    /// Equivalent strains at the onset of softening and at full damage, (eps_0, eps_f). The
    /// equivalent strain is the largest principal effective stress over the constrained
    /// (P-wave) modulus M = K + 4G/3: a band opening in mode I is in uniaxial strain, so that
    /// there it is the opening strain and the band dissipates G_f / band width per volume.
    pub fn strains(&self, e: f64, nu: f64) -> (f64, f64) {
        let m = p_wave_modulus(e, nu);
        let e0 = self.tensile_strength / m;
        let ef = 2.0 * self.fracture_energy(e, nu) / (self.tensile_strength * self.band_width);
        (e0, ef.max(e0 * (1.0 + 1e-6)))
    }

    /// The largest band width that softens without snap-back: 2 M G_f / sigma_t^2 (m).
    pub fn max_band_width(&self, e: f64, nu: f64) -> f64 {
        let m = p_wave_modulus(e, nu);
        2.0 * m * self.fracture_energy(e, nu) / (self.tensile_strength * self.tensile_strength)
    }

    /// Damage for the largest equivalent strain `kappa` seen so far: the stress (1 - D) E kappa
    /// falls linearly from the strength at eps_0 to zero at eps_f.
    pub fn damage_at(kappa: f64, (e0, ef): (f64, f64)) -> f64 {
        if kappa <= e0 {
            0.0
        } else if kappa >= ef {
            1.0
        } else {
            let d = 1.0 - e0 * (ef - kappa) / (kappa * (ef - e0));
            if d >= FULL_DAMAGE {
                1.0
            } else {
                d
            }
        }
    }

    /// The history strain kappa that gives damage `d` (the inverse of `damage_at`; eps_0 at 0).
    pub fn kappa_of(d: f64, (e0, ef): (f64, f64)) -> f64 {
        if d >= 1.0 {
            ef
        } else {
            e0 * ef / ((1.0 - d) * (ef - e0) + e0)
        }
    }

    /// Nominal over effective von Mises stress: the intact part (1 - D) plus the cracked part's
    /// frictional strength mu p+ (never more than the effective stress).
    pub fn deviator_factor(&self, d: f64, q_eff: f64, p_plus: f64) -> f64 {
        if d <= 0.0 {
            return 1.0;
        }
        let fric = if q_eff > 0.0 {
            (self.residual_friction * p_plus / q_eff).min(1.0)
        } else {
            1.0
        };
        (1.0 - d) + d * fric
    }

    /// The effective von Mises stress behind a nominal one (inverse of `deviator_factor`); at
    /// full damage the nominal is all there is.
    pub fn effective_q(&self, d: f64, q_nom: f64, p_plus: f64) -> f64 {
        let fric = self.residual_friction * p_plus;
        if d <= 0.0 || d >= 1.0 || q_nom <= fric {
            q_nom
        } else {
            (q_nom - d * fric) / (1.0 - d)
        }
    }

    /// Nominal pressure: compression passes whole (the crack is closed), tension is carried
    /// by the intact part only.
    pub fn nominal_pressure(d: f64, p_eff: f64) -> f64 {
        if p_eff >= 0.0 {
            p_eff
        } else {
            (1.0 - d) * p_eff
        }
    }
}

impl DamageModel {
    pub fn from_scenario(d: &Damage) -> Self {
        match *d {
            Damage::None => DamageModel::None,
            Damage::FailureStrain { failure_strain } => DamageModel::FailureStrain(failure_strain),
            Damage::JohnsonCook { d1, d2, d3, d4, d5 } => DamageModel::JohnsonCook {
                d: [d1, d2, d3, d4, d5],
            },
            Damage::Tensile { tensile_strength } => DamageModel::Tensile(tensile_strength),
            Damage::Brittle {
                tensile_strength,
                fracture_toughness,
                residual_friction,
                band_width,
            } => DamageModel::Brittle(BrittleFracture {
                tensile_strength,
                toughness: fracture_toughness,
                residual_friction,
                band_width: band_width.unwrap_or(f64::NAN),
            }),
        }
    }

    /// A brittle model without its own band width takes `support` (m), the kernel's 2h.
    pub fn resolve_band_width(&mut self, support: f64) {
        if let DamageModel::Brittle(b) = self {
            if b.band_width.is_nan() {
                b.band_width = support;
            }
        }
    }

    /// The regularised brittle model, if that is the kind.
    pub fn brittle(&self) -> Option<&BrittleFracture> {
        match self {
            DamageModel::Brittle(b) => Some(b),
            _ => None,
        }
    }

    pub fn is_active(&self) -> bool {
        !matches!(self, DamageModel::None)
    }

    /// Damage increment for a plastic strain increment `d_eps_p`, given pressure `p`
    /// (positive in compression), von Mises stress `q`, strain rate `rate`, homologous temperature `t_star`.
    pub fn increment(&self, d_eps_p: f64, p: f64, q: f64, rate: f64, t_star: f64) -> f64 {
        match *self {
            DamageModel::None | DamageModel::Tensile(_) | DamageModel::Brittle(_) => 0.0,
            DamageModel::FailureStrain(ef) => d_eps_p / ef,
            DamageModel::JohnsonCook { d } => {
                if d_eps_p <= 0.0 {
                    return 0.0;
                }
                let triax = if q > 0.0 { -p / q } else { 0.0 };
                let ef = (d[0] + d[1] * (d[2] * triax).exp())
                    * (1.0 + d[3] * rate.max(1.0).ln())
                    * (1.0 + d[4] * t_star);
                d_eps_p / ef.max(1e-6)
            }
        }
    }

    /// Brittle failure check on the full stress tensor `sigma` (Pa, tension positive).
    pub fn fails_in_tension(&self, sigma: &DMat3) -> bool {
        match *self {
            DamageModel::Tensile(st) => max_principal(sigma) > st,
            _ => false,
        }
    }
}

/// Largest eigenvalue of a symmetric 3x3 matrix (closed form, Smith 1961).
pub fn max_principal(a: &DMat3) -> f64 {
    eigenvalues_sym(a)[0]
}

/// Eigenvalues of a symmetric 3x3 matrix, largest first.
pub fn eigenvalues_sym(a: &DMat3) -> [f64; 3] {
    let (a11, a22, a33) = (a.x_axis.x, a.y_axis.y, a.z_axis.z);
    let (a12, a13, a23) = (a.y_axis.x, a.z_axis.x, a.z_axis.y);
    let p1 = a12 * a12 + a13 * a13 + a23 * a23;
    if p1 <= 1e-30 * (a11 * a11 + a22 * a22 + a33 * a33).max(1e-300) {
        let mut e = [a11, a22, a33];
        e.sort_by(|x, y| y.total_cmp(x));
        return e;
    }
    let q = (a11 + a22 + a33) / 3.0;
    let p2 = (a11 - q).powi(2) + (a22 - q).powi(2) + (a33 - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (*a - DMat3::IDENTITY * q) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e2 = 3.0 * q - e1 - e3;
    [e1, e2, e3]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn eigenvalues_of_rotated_diagonal() {
        let d = DMat3::from_diagonal(DVec3::new(3.0, -1.0, 2.0));
        let r = DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(0.3);
        let a = r * d * r.transpose();
        let e = eigenvalues_sym(&a);
        assert!(
            (e[0] - 3.0).abs() < 1e-9 && (e[1] - 2.0).abs() < 1e-9 && (e[2] + 1.0).abs() < 1e-9
        );
    }

    #[test]
    fn tensile_failure_uses_the_largest_principal_stress() {
        let m = DamageModel::Tensile(100e6);
        let r = DMat3::from_rotation_z(0.5);
        let pull = r * DMat3::from_diagonal(DVec3::new(120e6, -300e6, 0.0)) * r.transpose();
        let push = r * DMat3::from_diagonal(DVec3::new(80e6, -300e6, 0.0)) * r.transpose();
        assert!(m.fails_in_tension(&pull));
        assert!(!m.fails_in_tension(&push));
        assert!(!DamageModel::None.fails_in_tension(&pull));
    }

    fn silicon() -> BrittleFracture {
        BrittleFracture {
            tensile_strength: 2e9,
            toughness: 0.8e6,
            residual_friction: 0.5,
            band_width: 0.1e-6,
        }
    }

    /// The softening branch dissipates G_f / band width per volume: the area under the
    /// uniaxial-strain curve (1 - D) M kappa from 0 to eps_f, times the band width, is the
    /// fracture energy, and the inverse gives back the history strain.
    #[test]
    fn crack_band_takes_the_fracture_energy() {
        let b = silicon();
        let (e, nu) = (130e9, 0.28);
        let st = b.strains(e, nu);
        let n = 200_000;
        let mut area = 0.0;
        for k in 0..n {
            let kap = (k as f64 + 0.5) / n as f64 * st.1;
            let d = BrittleFracture::damage_at(kap, st);
            area += (1.0 - d) * p_wave_modulus(e, nu) * kap * st.1 / n as f64;
            if d > 0.0 && d < 1.0 {
                let back = BrittleFracture::kappa_of(d, st);
                assert!(
                    (back - kap).abs() < 1e-9 * kap,
                    "kappa {kap} -> {d} -> {back}"
                );
            }
        }
        let gf = b.fracture_energy(e, nu);
        assert!(
            (area * b.band_width - gf).abs() < 1e-3 * gf,
            "{} vs {gf}",
            area * b.band_width
        );
        assert_eq!(BrittleFracture::damage_at(0.99 * st.0, st), 0.0);
        assert_eq!(BrittleFracture::damage_at(st.1, st), 1.0);
    }

    /// Crack closure and friction: compression passes whole; the deviator of a cracked
    /// particle keeps mu p, and the effective stress is recovered from the nominal one.
    #[test]
    fn cracked_material_closes_in_compression_and_keeps_friction() {
        let b = silicon();
        assert_eq!(BrittleFracture::nominal_pressure(0.7, 1e9), 1e9);
        assert!((BrittleFracture::nominal_pressure(0.7, -1e9) + 0.3e9).abs() < 1.0);
        assert_eq!(b.deviator_factor(0.0, 3e9, 0.0), 1.0);
        assert!((b.deviator_factor(1.0, 3e9, 2e9) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(b.deviator_factor(1.0, 3e9, 0.0), 0.0);
        for (d, q, p) in [(0.3, 3e9, 1e9), (0.9, 1e9, 5e9), (0.5, 4e9, 0.0)] {
            let q_nom = b.deviator_factor(d, q, p) * q;
            assert!(
                (b.effective_q(d, q_nom, p) - q).abs() < 1e-6 * q,
                "{d} {q} {p}"
            );
        }
    }

    #[test]
    fn johnson_cook_damage_grows_faster_in_tension() {
        let m = DamageModel::JohnsonCook {
            d: [0.05, 3.44, -2.12, 0.002, 0.61],
        };
        let tension = m.increment(0.01, -100.0, 100.0, 1.0, 0.0);
        let compression = m.increment(0.01, 100.0, 100.0, 1.0, 0.0);
        assert!(tension > compression);
    }
}
