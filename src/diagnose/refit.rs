//! The refit: the winning mechanism's parameter together with the calibrated ones, by
//! Levenberg-Marquardt (the `levenberg-marquardt` crate, a port of MINPACK's lmder; Moré 1978)
//! on the linear emulator of the finite-difference batch, y(θ) = y₀ + J θ in standardised units,
//! within bounds by MINUIT's transformation θ = lo + (hi − lo)(sin u + 1)/2 (one-sided:
//! θ = lo − 1 + √(u² + 1); James & Roos 1975, Comput. Phys. Commun. 10, 343). Intervals from the
//! Jacobian at the optimum, s² (JᵀJ)⁻¹ with s² the reduced χ² when it exceeds 1, and Student's t.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// One parameter's bounds as the fit sees them.
#[derive(Debug, Clone, Copy)]
pub struct Bounds {
    pub lo: f64,
    pub hi: f64,
}

impl Bounds {
    fn to_theta(self, u: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => self.lo + (self.hi - self.lo) * (u.sin() + 1.0) / 2.0,
            (true, false) => self.lo - 1.0 + (u * u + 1.0).sqrt(),
            (false, true) => self.hi + 1.0 - (u * u + 1.0).sqrt(),
            (false, false) => u,
        }
    }
    fn dtheta_du(self, u: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => (self.hi - self.lo) * u.cos() / 2.0,
            (true, false) => u / (u * u + 1.0).sqrt(),
            (false, true) => -u / (u * u + 1.0).sqrt(),
            (false, false) => 1.0,
        }
    }
    fn to_u(self, theta: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let x = (2.0 * (theta - self.lo) / (self.hi - self.lo) - 1.0).clamp(-1.0, 1.0);
                x.asin()
            }
            (true, false) => {
                let a = theta - self.lo + 1.0;
                (a * a - 1.0).max(0.0).sqrt()
            }
            (false, true) => {
                let a = self.hi - theta + 1.0;
                (a * a - 1.0).max(0.0).sqrt()
            }
            (false, false) => theta,
        }
    }
}

/// The bounded linear least-squares problem in the transformed parameters.
struct Linear<'a> {
    j: &'a DMatrix<f64>,
    r: &'a DVector<f64>,
    bounds: &'a [Bounds],
    u: DVector<f64>,
}

impl Linear<'_> {
    fn theta(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.u.len(),
            self.u.iter().zip(self.bounds).map(|(u, b)| b.to_theta(*u)),
        )
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Linear<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }
    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.j * self.theta() - self.r)
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut m = self.j.clone();
        for (k, (u, b)) in self.u.iter().zip(self.bounds).enumerate() {
            let d = b.dtheta_du(*u);
            m.column_mut(k).scale_mut(d);
        }
        Some(m)
    }
}

/// A fit's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fit {
    pub theta: Vec<f64>,
    /// Half-widths of the 95 % intervals (NaN where the parameter sits on a bound or the
    /// conditions do not determine it).
    pub half_width: Vec<f64>,
    /// χ² of the emulated residual at the optimum.
    pub chi2: f64,
    pub dof: usize,
    pub converged: bool,
}

/// Fit θ minimising |J θ − r|² within `bounds`, from θ = 0 (the base run). `scale` is each
/// parameter's natural size (its finite-difference step): the fit runs in θ / scale, so that
/// the transformation's start off a bound is the same small fraction of a step for all.
/// `values`: the independent values among the rows (the groups of replicates,
/// [`super::pooling`]), for the residual's degrees of freedom.
pub fn fit(
    j: &DMatrix<f64>,
    r: &DVector<f64>,
    values: usize,
    bounds: &[Bounds],
    scale: &[f64],
) -> Fit {
    let mut js = j.clone();
    for (k, s) in scale.iter().enumerate() {
        js.column_mut(k).scale_mut(*s);
    }
    let scaled: Vec<Bounds> = bounds
        .iter()
        .zip(scale)
        .map(|(b, s)| {
            let (lo, hi) = (b.lo / s, b.hi / s);
            Bounds {
                lo: lo.min(hi),
                hi: lo.max(hi),
            }
        })
        .collect();
    let start = DVector::from_iterator(
        bounds.len(),
        scaled.iter().map(|b| {
            let u = b.to_u(0.0);
            // On a bound the transformation's slope is zero: start a little inside.
            if b.dtheta_du(u).abs() < 1e-9 {
                u + 0.1
            } else {
                u
            }
        }),
    );
    let problem = Linear {
        j: &js,
        r,
        bounds: &scaled,
        u: start,
    };
    let (done, report) = LevenbergMarquardt::new().minimize(problem);
    let phi = done.theta();
    let theta = DVector::from_iterator(phi.len(), phi.iter().zip(scale).map(|(p, s)| p * s));
    let resid = j * &theta - r;
    let chi2 = resid.norm_squared();
    let p = bounds.len();
    let dof = values.min(r.len()).saturating_sub(p);
    let s2 = if dof > 0 {
        (chi2 / dof as f64).max(1.0)
    } else {
        f64::NAN
    };
    let t = if dof > 0 {
        StudentsT::new(0.0, 1.0, dof as f64).map_or(f64::NAN, |d| d.inverse_cdf(0.975))
    } else {
        f64::NAN
    };
    let jtj = j.transpose() * j;
    let cov = jtj.try_inverse();
    let half_width = (0..p)
        .map(|k| {
            let on_bound = {
                let b = bounds[k];
                let span = if b.lo.is_finite() && b.hi.is_finite() {
                    b.hi - b.lo
                } else {
                    theta[k].abs().max(1.0)
                };
                (theta[k] - b.lo).abs() < 1e-6 * span || (b.hi - theta[k]).abs() < 1e-6 * span
            };
            match &cov {
                Some(c) if !on_bound && c[(k, k)] > 0.0 => t * (s2 * c[(k, k)]).sqrt(),
                _ => f64::NAN,
            }
        })
        .collect();
    Fit {
        theta: theta.iter().copied().collect(),
        half_width,
        chi2,
        dof,
        converged: report.termination.was_successful(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_fit_recovers_its_parameters_and_respects_a_bound() {
        let n = 12;
        let j = DMatrix::from_fn(n, 2, |i, k| if k == 0 { 1.0 } else { i as f64 });
        let noise = |i: usize| 0.05 * ((i as f64) * 2.7).sin();
        let r = DVector::from_fn(n, |i, _| 0.5 + 0.25 * i as f64 + noise(i));
        let free = [
            Bounds {
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
            },
            Bounds { lo: 0.0, hi: 10.0 },
        ];
        let f = fit(&j, &r, n, &free, &[1.0, 1.0]);
        assert!((f.theta[0] - 0.5).abs() < 0.05, "{:?}", f.theta);
        assert!((f.theta[1] - 0.25).abs() < 0.01, "{:?}", f.theta);
        // Standardised residuals (σ = 1): the slope's half-width is t(0.975, 10) / √Σ(x − x̄)².
        let expected = 2.228 / 143f64.sqrt();
        assert!(
            (f.half_width[1] / expected - 1.0).abs() < 0.01,
            "{:?}",
            f.half_width
        );
        // The slope forced to the other sign: it stops at its bound 0.
        let r = DVector::from_fn(n, |i, _| 0.5 - 0.25 * i as f64 + noise(i));
        let f = fit(&j, &r, n, &free, &[1.0, 1.0]);
        assert!(f.theta[1].abs() < 1e-3, "{:?}", f.theta);
        assert!(f.half_width[1].is_nan());
    }
}
