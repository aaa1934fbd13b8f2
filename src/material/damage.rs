//! Damage and failure: Johnson-Cook cumulative damage (Johnson & Cook 1985),
//! a constant failure strain, and brittle tensile failure.

use crate::scenario::Damage;
use glam::DMat3;

#[derive(Debug, Clone, Copy)]
pub enum DamageModel {
    None,
    FailureStrain(f64),
    JohnsonCook { d: [f64; 5] },
    Tensile(f64),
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
        }
    }

    pub fn is_active(&self) -> bool {
        !matches!(self, DamageModel::None)
    }

    /// Damage increment for a plastic strain increment `d_eps_p`, given pressure `p`
    /// (positive in compression), von Mises stress `q`, strain rate `rate`, homologous temperature `t_star`.
    pub fn increment(&self, d_eps_p: f64, p: f64, q: f64, rate: f64, t_star: f64) -> f64 {
        match *self {
            DamageModel::None | DamageModel::Tensile(_) => 0.0,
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
