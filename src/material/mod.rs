//! Material laws: elasticity, J2 flow laws with radial return, equation of state,
//! damage, and temperature-dependent properties. Free of any engine code.

mod damage;
mod eos;
mod flow;
mod props;

pub use damage::{max_principal, BrittleFracture, DamageModel};
pub use eos::EquationOfState;
pub use flow::{ddot, von_mises as flow_von_mises, FlowLaw, ReturnResult, StepRates};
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
    /// Secant thermal expansion coefficient alpha(T) (1/K) and its reference temperature (K).
    pub expansion: Option<(Property, f64)>,
    /// Melting: (temperature K, latent heat J/kg divided by any mass scaling, range K).
    pub melting: Option<(f64, f64, f64)>,
}

impl Material {
    /// `t0` is the initial temperature (K), the reference of the thermal strain.
    pub fn from_scenario(
        m: &scenario::Material,
        mass_scaling: f64,
        time_scaling: f64,
        t0: f64,
    ) -> Self {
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
            expansion: m.thermal_expansion.clone().map(|a| (a, t0)),
            // Like c_p, the latent heat per particle stays the real material's.
            melting: m
                .melting
                .as_ref()
                .map(|ml| (ml.temperature, ml.latent_heat / mass_scaling, ml.range)),
        }
    }

    /// The density at which the material is stress-free at temperature `t` (K): the reference
    /// density shrunk by the free thermal strain alpha(T) (T - T0) in each direction.
    pub fn reference_density(&self, t: f64) -> f64 {
        match &self.expansion {
            None => self.rho0,
            Some((a, t0)) => {
                let e = 1.0 + Props::eval(a, t) * (t - t0);
                self.rho0 / (e * e * e)
            }
        }
    }

    /// The temperature after adding heat `q` (J/kg, negative: cooling) at `t0` with the
    /// specific heat `cp` held for the step: through the melting range the apparent capacity
    /// is c_p + L / range, integrated exactly segment by segment so that no step skips the
    /// latent heat however large it is.
    pub fn heat_to_temperature(&self, t0: f64, q: f64, cp: f64) -> f64 {
        let Some((tm, latent, range)) = self.melting else {
            return t0 + q / cp;
        };
        let (ts, tl) = (tm - 0.5 * range, tm + 0.5 * range);
        let c_mush = cp + latent / range;
        let (mut t, mut q) = (t0, q);
        for _ in 0..3 {
            let (c, lo, hi) = if t < ts || (t == ts && q < 0.0) {
                (cp, f64::NEG_INFINITY, ts)
            } else if t < tl || (t == tl && q < 0.0) {
                (c_mush, ts, tl)
            } else {
                (cp, tl, f64::INFINITY)
            };
            let target = t + q / c;
            if (lo..=hi).contains(&target) {
                return target;
            }
            let edge = if q > 0.0 { hi } else { lo };
            q -= c * (edge - t);
            t = edge;
        }
        t + q / cp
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

#[cfg(test)]
mod tests {
    use super::*;

    fn silicon_like(melting: bool, expansion: Option<Property>) -> Material {
        let mut m = crate::scenario::load("grain-scratch", &[])
            .unwrap()
            .scenario
            .material;
        m.melting = melting.then_some(scenario::Melting {
            temperature: 1687.0,
            latent_heat: 1.8e6,
            range: 20.0,
        });
        m.thermal_expansion = expansion;
        Material::from_scenario(&m, 1.0, 1.0, 300.0)
    }

    /// Heated at a steady rate, a particle's temperature stops at the melting range for as
    /// long as the latent heat takes (L / q_dot), whatever the step, and cooling gives it back.
    #[test]
    fn latent_heat_holds_the_temperature_on_a_plateau() {
        let m = silicon_like(true, None);
        let cp = 1000.0;
        for q_step in [1e3, 3.7e4, 5e6] {
            let (mut t, mut steps_in_range, mut steps) = (1500.0, 0usize, 0usize);
            while t < 1900.0 && steps < 100_000 {
                let next = m.heat_to_temperature(t, q_step, cp);
                assert!(next > t);
                if (1677.0..1697.0).contains(&t) || (1677.0..1697.0).contains(&next) {
                    steps_in_range += 1;
                }
                t = next;
                steps += 1;
            }
            // Total heat = sensible + latent, exactly.
            let total = q_step * steps as f64;
            let need = cp * (t - 1500.0) + 1.8e6;
            assert!(
                (total - need).abs() < 1e-6 * need,
                "{q_step}: {total} vs {need}"
            );
            if q_step < 1e5 {
                let plateau = steps_in_range as f64 * q_step;
                let expect = 1.8e6 + cp * 20.0;
                assert!(
                    (plateau - expect).abs() < 2.0 * q_step + 1e-9,
                    "{plateau} vs {expect}"
                );
            }
        }
        // Cooling back through the range releases the same heat.
        let hot = m.heat_to_temperature(1600.0, 3e6, cp);
        let back = m.heat_to_temperature(hot, -3e6, cp);
        assert!((back - 1600.0).abs() < 1e-9, "{back}");
        // Without melting, plain c_p.
        let plain = silicon_like(false, None);
        assert_eq!(plain.heat_to_temperature(1600.0, 1e5, cp), 1700.0);
    }

    #[test]
    fn the_stress_free_density_follows_the_thermal_strain() {
        let m = silicon_like(false, Some(Property::Constant { value: 3e-6 }));
        assert_eq!(m.reference_density(300.0), m.rho0);
        let r = m.reference_density(1300.0);
        let expect = m.rho0 / (1.0f64 + 3e-3).powi(3);
        assert!((r - expect).abs() < 1e-9 * expect);
        assert_eq!(silicon_like(false, None).reference_density(1300.0), m.rho0);
    }
}
