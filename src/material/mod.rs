//! Material laws: elasticity, J2 flow laws with radial return, equation of state,
//! damage, and temperature-dependent properties. Free of any engine code.

mod damage;
mod eos;
mod flow;
mod props;

pub use damage::DamageModel;
pub use eos::EquationOfState;
pub use flow::{ddot, von_mises as flow_von_mises, FlowLaw, ReturnResult};
pub use props::Props;

use crate::scenario::{self, Property};

/// A material ready for the solver: everything a particle update needs.
#[derive(Debug, Clone)]
pub struct Material {
    /// Reference density (kg/m^3), already multiplied by any mass scaling.
    pub rho0: f64,
    /// Young's modulus at the reference state (Pa).
    pub youngs: f64,
    pub poisson: f64,
    /// Young's modulus against temperature; None: constant.
    pub youngs_of_t: Option<Property>,
    pub flow: FlowLaw,
    pub eos: EquationOfState,
    pub damage: DamageModel,
    /// Specific heat (J/(kg K)), divided by any mass scaling.
    pub specific_heat: Property,
    pub conductivity: Property,
    /// Rate laws see strain rates divided by this (time scaling).
    pub rate_divisor: f64,
}

impl Material {
    pub fn from_scenario(m: &scenario::Material, mass_scaling: f64, time_scaling: f64) -> Self {
        Material {
            rho0: m.density * mass_scaling,
            youngs: m.youngs_modulus,
            poisson: m.poisson_ratio,
            youngs_of_t: m.elastic_temperature.clone(),
            flow: FlowLaw::from_scenario(m),
            eos: EquationOfState::from_scenario(&m.eos),
            damage: DamageModel::from_scenario(&m.damage),
            // Mass scaling is for inertia only: the heat capacity per volume (rho c_p) and per
            // particle (m c_p) stay those of the real material.
            specific_heat: Props::scaled(&m.specific_heat, 1.0 / mass_scaling),
            conductivity: m.conductivity.clone(),
            rate_divisor: time_scaling,
        }
    }

    /// Young's modulus at temperature `t` (K).
    pub fn youngs_at(&self, t: f64) -> f64 {
        match &self.youngs_of_t {
            Some(p) => Props::eval(p, t),
            None => self.youngs,
        }
    }

    /// Shear and bulk modulus (Pa) at temperature `t` (K).
    pub fn moduli(&self, t: f64) -> (f64, f64) {
        let e = self.youngs_at(t);
        let g = e / (2.0 * (1.0 + self.poisson));
        let k = e / (3.0 * (1.0 - 2.0 * self.poisson));
        (g, k)
    }

    /// Longitudinal elastic wave speed (m/s) at temperature `t`.
    pub fn wave_speed(&self, t: f64) -> f64 {
        let (g, k) = self.moduli(t);
        ((k + 4.0 / 3.0 * g) / self.rho0).sqrt()
    }

    pub fn cp(&self, t: f64) -> f64 {
        Props::eval(&self.specific_heat, t)
    }

    pub fn conductivity_at(&self, t: f64) -> f64 {
        Props::eval(&self.conductivity, t)
    }
}
