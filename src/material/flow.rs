//! J2 flow laws and the radial-return map (Wilkins 1964; Simo & Hughes 1998, Box 3.2).

use crate::scenario::{self, Law};
use glam::DMat3;

#[derive(Debug, Clone, Copy)]
pub enum FlowLaw {
    Elastic,
    /// Bilinear elastic-plastic with mixed hardening (seed 000 eq. 3-4), optionally
    /// with Cowper-Symonds rate scaling of the yield stress (seed 000 eq. 4).
    Bilinear {
        sigma0: f64,
        /// Plastic hardening modulus E_p = E_tan E / (E - E_tan).
        ep: f64,
        beta: f64,
        /// Cowper-Symonds (p, D); None: rate independent.
        cs: Option<(f64, f64)>,
        /// Thermal softening (β, m, T_r): the yield stress times 1 − (β (T − T_r))^m above
        /// T_r; None: temperature independent.
        soft: Option<(f64, f64, f64)>,
    },
    /// Johnson-Cook (seed 001 eq. 8).
    JohnsonCook {
        a: f64,
        b: f64,
        n: f64,
        c: f64,
        m: f64,
        eps0: f64,
        t_ref: f64,
        t_melt: f64,
    },
}

/// Outcome of one constitutive update.
#[derive(Debug, Clone, Copy)]
pub struct ReturnResult {
    /// Deviatoric stress after the return (Pa).
    pub s: DMat3,
    /// Back stress after the return (Pa).
    pub back: DMat3,
    /// Increment of equivalent plastic strain (-).
    pub d_eps_p: f64,
    /// Current yield stress (Pa); infinite for elastic. Where the step stays inside the
    /// static surface of a rate-dependent bilinear law, that static yield stress (the rate
    /// factor, which only raises it, is not evaluated): the step does no plastic work.
    pub yield_stress: f64,
}

/// What the rate laws see of a step, in the rate law's time (divided by any time scaling).
#[derive(Debug, Clone, Copy)]
pub struct StepRates {
    /// Effective total strain rate sqrt(2/3 D':D') (1/s): what Cowper–Symonds sees (LS-DYNA
    /// MAT_003).
    pub total: f64,
    /// The step's length (s): Johnson–Cook's plastic rate is the increment over it.
    pub dt: f64,
}

/// Von Mises equivalent of a deviatoric tensor: sqrt(3/2 s:s).
pub fn von_mises(s: &DMat3) -> f64 {
    (1.5 * ddot(s, s)).sqrt()
}

pub fn ddot(a: &DMat3, b: &DMat3) -> f64 {
    a.x_axis.dot(b.x_axis) + a.y_axis.dot(b.y_axis) + a.z_axis.dot(b.z_axis)
}

impl FlowLaw {
    pub fn from_scenario(m: &scenario::Material) -> Self {
        match m.law {
            Law::Elastic => FlowLaw::Elastic,
            Law::Bilinear | Law::CowperSymonds => {
                let b = m.bilinear.as_ref().expect("validated: bilinear table");
                let e = m.youngs_modulus;
                let et = b.tangent_modulus;
                let ep = if et > 0.0 { et * e / (e - et) } else { 0.0 };
                let cs = if m.law == Law::CowperSymonds {
                    m.cs.as_ref().map(|c| (c.p, c.d))
                } else {
                    None
                };
                FlowLaw::Bilinear {
                    sigma0: b.yield_stress,
                    ep,
                    beta: b.beta,
                    cs,
                    soft: (b.thermal_softening > 0.0).then_some((
                        b.thermal_softening,
                        b.softening_exponent,
                        b.softening_reference_temperature,
                    )),
                }
            }
            Law::JohnsonCook => {
                let j = m.jc.as_ref().expect("validated: jc table");
                FlowLaw::JohnsonCook {
                    a: j.a,
                    b: j.b,
                    n: j.n,
                    c: j.c,
                    m: j.m,
                    eps0: j.reference_strain_rate,
                    t_ref: j.reference_temperature,
                    t_melt: j.melting_temperature,
                }
            }
        }
    }

    /// Isotropic yield stress (Pa) at plastic strain `eps_p`, strain rate `rate` (1/s), temperature `t` (K).
    pub fn yield_stress(&self, eps_p: f64, rate: f64, t: f64) -> f64 {
        match *self {
            FlowLaw::Elastic => f64::INFINITY,
            FlowLaw::Bilinear {
                sigma0,
                ep,
                beta,
                cs,
                soft,
            } => soft_factor(soft, t) * cs_factor(cs, rate) * (sigma0 + beta * ep * eps_p),
            FlowLaw::JohnsonCook {
                a,
                b,
                n,
                c,
                m,
                eps0,
                t_ref,
                t_melt,
            } => {
                let hard = a + b * eps_p.max(0.0).powf(n);
                let rate_f = 1.0 + c * (rate / eps0).max(1.0).ln();
                let ts = ((t - t_ref) / (t_melt - t_ref)).clamp(0.0, 1.0);
                let therm = (1.0 - ts.powf(m)).max(0.0);
                hard * rate_f * therm
            }
        }
    }

    /// Radial return for trial deviatoric stress `s_trial` with back stress `back`; `g` is the
    /// shear modulus and `rates` the step's total strain rate and length (see [`StepRates`]).
    ///
    /// Johnson–Cook sees the plastic strain rate at the end of the step (seed 001 eq. 8):
    /// the yield check is against the static surface (no rate term), and the increment solves
    /// q* − 3G Δε = σ_y(ε_p + Δε, Δε/Δt, T) (backward Euler, consistent in the rate), so
    /// elastically loading or unloading material never sees the rate term.
    pub fn radial_return(
        &self,
        s_trial: DMat3,
        back: DMat3,
        eps_p: f64,
        rates: StepRates,
        t: f64,
        g: f64,
    ) -> ReturnResult {
        let StepRates {
            total: rate,
            dt: dt_rate,
        } = rates;
        let check_rate = match self {
            FlowLaw::JohnsonCook { .. } => 0.0,
            _ => rate,
        };
        let xi = s_trial - back;
        let q = von_mises(&xi);
        // Inside the static surface the step is elastic whatever the rate (Cowper–Symonds'
        // factor is at least 1): most of a workpiece, without the rate law's power.
        if let FlowLaw::Bilinear {
            sigma0,
            ep,
            beta,
            cs: Some(_),
            soft,
        } = *self
        {
            let static_yield = soft_factor(soft, t) * (sigma0 + beta * ep * eps_p);
            if q <= static_yield {
                return ReturnResult {
                    s: s_trial,
                    back,
                    d_eps_p: 0.0,
                    yield_stress: static_yield,
                };
            }
        }
        let sy_now = self.yield_stress(eps_p, check_rate, t);
        if q <= sy_now || !sy_now.is_finite() {
            return ReturnResult {
                s: s_trial,
                back,
                d_eps_p: 0.0,
                yield_stress: sy_now,
            };
        }
        let (d_eps, h_kin) = match *self {
            FlowLaw::Elastic => unreachable!(),
            FlowLaw::Bilinear {
                ep, beta, cs, soft, ..
            } => {
                let r = cs_factor(cs, rate) * soft_factor(soft, t);
                let h_kin = (1.0 - beta) * ep;
                let h_iso = r * beta * ep;
                ((q - sy_now) / (3.0 * g + h_kin + h_iso), h_kin)
            }
            FlowLaw::JohnsonCook { .. } => (self.solve_jc(q, eps_p, t, g, dt_rate), 0.0),
        };
        let scale = 1.0 - (3.0 * g + h_kin) * d_eps / q;
        let n = xi * (1.0 / q);
        let end_rate = match self {
            FlowLaw::JohnsonCook { .. } => d_eps / dt_rate,
            _ => rate,
        };
        ReturnResult {
            s: back + xi * scale + n * (h_kin * d_eps),
            back: back + n * (h_kin * d_eps),
            d_eps_p: d_eps,
            yield_stress: self.yield_stress(eps_p + d_eps, end_rate, t),
        }
    }

    /// Solve q - 3 G d - sigma_y(eps_p + d, d / dt_rate) = 0 for d >= 0 (safeguarded Newton:
    /// f falls monotonically in d, so the bracket [0, q / 3G] always holds the one root).
    fn solve_jc(&self, q: f64, eps_p: f64, t: f64, g: f64, dt_rate: f64) -> f64 {
        let f = |d: f64| q - 3.0 * g * d - self.yield_stress(eps_p + d, d / dt_rate, t);
        let (mut lo, mut hi) = (0.0, q / (3.0 * g));
        let mut d = 0.5 * (q - self.yield_stress(eps_p, 0.0, t)) / (3.0 * g);
        for _ in 0..60 {
            let fd = f(d);
            if fd.abs() <= 1e-10 * q {
                break;
            }
            if fd > 0.0 {
                lo = d;
            } else {
                hi = d;
            }
            let step = (1e-8 * (eps_p + d)).max(1e-14);
            let slope = (f(d + step) - fd) / step;
            let newton = d - fd / slope;
            d = if slope < 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo < 1e-15 {
                break;
            }
        }
        d.max(0.0)
    }
}

/// Thermal softening factor 1 − (β (T − T_r))^m above T_r, 1 below, never negative: Johnson &
/// Cook's (1983) temperature term with β = 1/(T_m − T_r); 1 without softening.
fn soft_factor(soft: Option<(f64, f64, f64)>, t: f64) -> f64 {
    match soft {
        Some((beta, m, t_ref)) if t > t_ref => {
            let ts = (beta * (t - t_ref)).min(1.0);
            (1.0 - ts.powf(m)).max(0.0)
        }
        _ => 1.0,
    }
}

/// Cowper-Symonds factor 1 + (rate/D)^(1/p), 1 without the rate law.
fn cs_factor(cs: Option<(f64, f64)>, rate: f64) -> f64 {
    match cs {
        Some((p, d)) if rate > 0.0 => 1.0 + (rate / d).powf(1.0 / p),
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn uniaxial_dev(sigma: f64) -> DMat3 {
        DMat3::from_diagonal(DVec3::new(2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0) * sigma)
    }

    /// Cowper–Symonds raises the yield stress with the rate: a stress between the static and
    /// the rate-raised surface is elastic (the static short cut must not return it plastic
    /// nor skip a return beyond the raised surface), and inside the static one the stress is
    /// the trial's, bit for bit.
    #[test]
    fn a_rate_dependent_step_is_elastic_up_to_the_rate_raised_surface() {
        let law = FlowLaw::Bilinear {
            sigma0: 70e6,
            ep: 1e8,
            beta: 0.5,
            cs: Some((7.0, 1140.0)),
            soft: Some((1.0 / 1400.0, 0.8, 293.15)),
        };
        let (eps_p, t, rate) = (0.2, 500.0, 1e6);
        let rates = StepRates {
            total: rate,
            dt: 1e-9,
        };
        let dynamic = law.yield_stress(eps_p, rate, t);
        let statical = law.yield_stress(eps_p, 0.0, t);
        assert!(dynamic > 1.5 * statical, "{dynamic} {statical}");
        let back = uniaxial_dev(5e6);
        for (q, plastic) in [
            (0.5 * statical, false),
            (statical, false),
            (0.5 * (statical + dynamic), false),
            (0.999 * dynamic, false),
            (1.001 * dynamic, true),
        ] {
            let trial = back + uniaxial_dev(q);
            let r = law.radial_return(trial, back, eps_p, rates, t, 2e9);
            assert_eq!(r.d_eps_p > 0.0, plastic, "q = {q}");
            if !plastic {
                assert_eq!((r.s, r.back), (trial, back), "q = {q}");
            }
        }
    }

    #[test]
    fn return_lands_on_yield_surface() {
        let laws = [
            FlowLaw::Bilinear {
                sigma0: 70e6,
                ep: 1e8,
                beta: 1.0,
                cs: None,
                soft: None,
            },
            FlowLaw::Bilinear {
                sigma0: 70e6,
                ep: 1e8,
                beta: 0.0,
                cs: Some((7.0, 1140.0)),
                soft: None,
            },
            FlowLaw::Bilinear {
                sigma0: 70e6,
                ep: 1e8,
                beta: 0.5,
                cs: Some((7.0, 1140.0)),
                soft: Some((1.0 / 1400.0, 0.8, 293.15)),
            },
            FlowLaw::JohnsonCook {
                a: 896e6,
                b: 529e6,
                n: 0.3758,
                c: 0.4242,
                m: 1.0,
                eps0: 1.0,
                t_ref: 300.0,
                t_melt: 1688.0,
            },
        ];
        for law in laws {
            let g = 2e9;
            let s = uniaxial_dev(20e9);
            let r = law.radial_return(
                s,
                DMat3::ZERO,
                0.01,
                StepRates {
                    total: 1e5,
                    dt: 1e-9,
                },
                400.0,
                g,
            );
            let q = von_mises(&(r.s - r.back));
            assert!(r.d_eps_p > 0.0);
            assert!(
                (q - r.yield_stress).abs() < 1e-6 * r.yield_stress,
                "{law:?}"
            );
        }
    }

    /// The bilinear law's thermal softening is Johnson–Cook's temperature term: with
    /// β = 1/(T_m − T_r) a perfectly plastic bilinear law yields where a Johnson–Cook law with
    /// A = σ₀ and no hardening or rate term does, at every temperature; below T_r it is the
    /// law without softening bit for bit, and from T_r + 1/β on the yield stress is 0.
    #[test]
    fn thermal_softening_is_johnson_cooks_temperature_term() {
        let (t_ref, t_melt, m) = (293.15, 1693.15, 0.8);
        let soft = FlowLaw::Bilinear {
            sigma0: 300e6,
            ep: 0.0,
            beta: 1.0,
            cs: None,
            soft: Some((1.0 / (t_melt - t_ref), m, t_ref)),
        };
        let plain = FlowLaw::Bilinear {
            sigma0: 300e6,
            ep: 0.0,
            beta: 1.0,
            cs: None,
            soft: None,
        };
        let jc = FlowLaw::JohnsonCook {
            a: 300e6,
            b: 0.0,
            n: 1.0,
            c: 0.0,
            m,
            eps0: 1.0,
            t_ref,
            t_melt,
        };
        for t in [200.0, 293.15, 400.0, 800.0, 1200.0, 1600.0] {
            let (a, b) = (soft.yield_stress(0.1, 1e6, t), jc.yield_stress(0.1, 1e6, t));
            assert!(
                (a - b).abs() <= 1e-12 * b.max(1.0),
                "T = {t} K: {a} Pa against {b} Pa"
            );
        }
        assert_eq!(
            soft.yield_stress(0.1, 1e6, 250.0),
            plain.yield_stress(0.1, 1e6, 250.0)
        );
        assert!(soft.yield_stress(0.1, 1e6, 800.0) < 0.8 * plain.yield_stress(0.1, 1e6, 800.0));
        assert_eq!(soft.yield_stress(0.1, 1e6, t_melt), 0.0);
        assert_eq!(soft.yield_stress(0.1, 1e6, t_melt + 500.0), 0.0);
    }

    #[test]
    fn elastic_state_is_untouched() {
        let law = FlowLaw::Bilinear {
            sigma0: 70e6,
            ep: 0.0,
            beta: 0.0,
            cs: None,
            soft: None,
        };
        let s = uniaxial_dev(10e6);
        let r = law.radial_return(
            s,
            DMat3::ZERO,
            0.0,
            StepRates {
                total: 0.0,
                dt: 1e-9,
            },
            300.0,
            1e9,
        );
        assert_eq!(r.d_eps_p, 0.0);
        assert_eq!(r.s, s);
    }

    /// A material point in isochoric uniaxial compression at a total strain rate that jumps
    /// from 1e3 to 1e5 1/s: Johnson–Cook's flow stress follows the plastic rate (seed 001
    /// eq. 8) at each level, and the first yield under fast loading comes at the static
    /// strength, not at the rate-inflated one the total rate would give.
    #[test]
    fn johnson_cook_follows_the_plastic_strain_rate_through_a_rate_jump() {
        let (a, b, n, c) = (896.394e6, 529.273e6, 0.3758, 0.4242);
        let law = FlowLaw::JohnsonCook {
            a,
            b,
            n,
            c,
            m: 1.0,
            eps0: 1.0,
            t_ref: 300.0,
            t_melt: 1688.15,
        };
        let g = 50e9;
        let flow = |eps: f64, rate: f64| (a + b * eps.powf(n)) * (1.0 + c * rate.ln());
        // Deviatoric rate of uniaxial compression with equivalent rate `rate`.
        let dev = |rate: f64| DMat3::from_diagonal(DVec3::new(-1.0, 0.5, 0.5) * rate);
        let (mut s, mut eps) = (DMat3::ZERO, 0.0);
        let mut first_yield = None;
        let run =
            |rate: f64, strain: f64, s: &mut DMat3, eps: &mut f64, first: &mut Option<f64>| {
                let dt = 2e-4 / rate;
                let steps = (strain / (rate * dt)) as usize;
                for _ in 0..steps {
                    let trial = *s + dev(rate) * (2.0 * g * dt);
                    let r = law.radial_return(
                        trial,
                        DMat3::ZERO,
                        *eps,
                        StepRates { total: rate, dt },
                        300.0,
                        g,
                    );
                    if r.d_eps_p > 0.0 && first.is_none() {
                        *first = Some(von_mises(&r.s));
                    }
                    *s = r.s;
                    *eps += r.d_eps_p;
                }
            };
        run(1e5, 0.1, &mut s, &mut eps, &mut first_yield);
        let q0 = first_yield.unwrap();
        assert!(
            q0 < 1.05 * a,
            "first yield at {:.0} MPa, A = {:.0} MPa",
            q0 / 1e6,
            a / 1e6
        );
        let q = von_mises(&s);
        let expect = flow(eps, 1e5);
        assert!(
            (q - expect).abs() < 0.01 * expect,
            "{q:e} vs {expect:e} at 1e5 1/s"
        );
        // Down to 1e3 1/s: the flow stress falls to that rate's curve once the elastic strain
        // has relaxed (it unloads elastically, without the 1e5 rate term).
        run(1e3, 0.05, &mut s, &mut eps, &mut first_yield);
        let (q, expect) = (von_mises(&s), flow(eps, 1e3));
        assert!(
            (q - expect).abs() < 0.01 * expect,
            "{q:e} vs {expect:e} at 1e3 1/s"
        );
        // And back up to 1e5 1/s.
        run(1e5, 0.05, &mut s, &mut eps, &mut first_yield);
        let (q, expect) = (von_mises(&s), flow(eps, 1e5));
        assert!(
            (q - expect).abs() < 0.01 * expect,
            "{q:e} vs {expect:e} after the jump"
        );
    }
}
