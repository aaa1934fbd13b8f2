//! Equations of state: pressure from density (and specific internal energy).

use crate::scenario::Eos;

#[derive(Debug, Clone, Copy)]
pub enum EquationOfState {
    /// p = K (rho/rho0 - 1)
    Linear,
    /// Mie-Grüneisen, linear Us-up Hugoniot reference.
    MieGruneisen { c0: f64, s: f64, gamma0: f64 },
}

impl EquationOfState {
    pub fn from_scenario(e: &Eos) -> Self {
        match *e {
            Eos::Linear => EquationOfState::Linear,
            Eos::MieGruneisen { c0, s, gamma0 } => EquationOfState::MieGruneisen { c0, s, gamma0 },
        }
    }

    /// Pressure (Pa, positive in compression) at density `rho`, specific internal energy `e` (J/kg).
    pub fn pressure(&self, rho: f64, rho0: f64, bulk: f64, e: f64) -> f64 {
        let mu = rho / rho0 - 1.0;
        match *self {
            EquationOfState::Linear => bulk * mu,
            EquationOfState::MieGruneisen { c0, s, gamma0 } => {
                let k0 = rho0 * c0 * c0;
                if mu > 0.0 {
                    let denom = 1.0 - (s - 1.0) * mu;
                    k0 * mu * (1.0 + (1.0 - 0.5 * gamma0) * mu) / (denom * denom)
                        + gamma0 * rho0 * e
                } else {
                    k0 * mu + gamma0 * rho0 * e
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mie_gruneisen_reduces_to_linear_for_small_strain() {
        let eos = EquationOfState::MieGruneisen {
            c0: 3940.0,
            s: 1.49,
            gamma0: 2.0,
        };
        let rho0 = 8930.0;
        let k0 = rho0 * 3940.0 * 3940.0;
        let rho = rho0 * 1.0001;
        let p = eos.pressure(rho, rho0, 0.0, 0.0);
        assert!((p / (k0 * 1e-4) - 1.0).abs() < 1e-3);
        assert!(
            eos.pressure(rho0 * 1.1, rho0, 0.0, 0.0) > k0 * 0.1,
            "stiffens in compression"
        );
    }
}
