//! Smoothing kernels with support radius 2h: Monaghan's cubic spline
//! (Monaghan & Lattanzio 1985) and Wendland C2 (Wendland 1995; Dehnen & Aly 2012).

use crate::scenario::KernelKind;

#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    pub kind: KernelKind,
    pub h: f64,
    /// Spatial dimension, 2 (plane strain) or 3.
    pub dim: u32,
    norm: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: f64, dim: u32) -> Self {
        use std::f64::consts::PI;
        let norm = match (kind, dim) {
            (KernelKind::CubicSpline, 2) => 10.0 / (7.0 * PI * h * h),
            (KernelKind::CubicSpline, _) => 1.0 / (PI * h * h * h),
            (KernelKind::Wendland, 2) => 7.0 / (4.0 * PI * h * h),
            (KernelKind::Wendland, _) => 21.0 / (16.0 * PI * h * h * h),
        };
        Kernel { kind, h, dim, norm }
    }

    /// Support radius (m).
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W(r) and dW/dr at distance r.
    #[inline(always)]
    pub fn eval(&self, r: f64) -> (f64, f64) {
        let q = r / self.h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        let n = self.norm;
        match self.kind {
            KernelKind::CubicSpline => {
                if q < 1.0 {
                    (
                        n * (1.0 - 1.5 * q * q + 0.75 * q * q * q),
                        n / self.h * (-3.0 * q + 2.25 * q * q),
                    )
                } else {
                    let t = 2.0 - q;
                    (n * 0.25 * t * t * t, -n / self.h * 0.75 * t * t)
                }
            }
            KernelKind::Wendland => {
                let t = 1.0 - 0.5 * q;
                let t3 = t * t * t;
                (n * t3 * t * (2.0 * q + 1.0), -n / self.h * 5.0 * q * t3)
            }
        }
    }

    /// W and (dW/dr)/r at squared distance r2, for the pair loop: grad_i W = x_ij (dW/dr)/r
    /// needs no division by r (none at all for Wendland and the cubic spline's inner part).
    /// Zero beyond the support; at r = 0 the gradient is zero.
    #[inline(always)]
    pub fn eval_r2(&self, r2: f64) -> (f64, f64) {
        let inv_h = 1.0 / self.h;
        let q = r2.sqrt() * inv_h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        let n = self.norm;
        let n_h2 = n * inv_h * inv_h;
        match self.kind {
            KernelKind::CubicSpline => {
                if q < 1.0 {
                    (
                        n * (1.0 - 1.5 * q * q + 0.75 * q * q * q),
                        n_h2 * (-3.0 + 2.25 * q),
                    )
                } else {
                    let t = 2.0 - q;
                    (n * 0.25 * t * t * t, -n_h2 * 0.75 * t * t / q)
                }
            }
            KernelKind::Wendland => {
                let t = 1.0 - 0.5 * q;
                let t3 = t * t * t;
                (n * t3 * t * (2.0 * q + 1.0), -n_h2 * 5.0 * t3)
            }
        }
    }

    pub fn w(&self, r: f64) -> f64 {
        self.eval(r).0
    }

    /// Second moment m2 with  integral W(x) x_1^2 dV = m2 h^2 (for the PSE Laplacian).
    pub fn second_moment(&self) -> f64 {
        let n = 4000;
        let dr = self.support() / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let r = (i as f64 + 0.5) * dr;
            let w = self.w(r);
            sum += if self.dim == 2 {
                std::f64::consts::PI * w * r * r * r * dr
            } else {
                4.0 * std::f64::consts::PI / 3.0 * w * r.powi(4) * dr
            };
        }
        sum / (self.h * self.h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integral(k: &Kernel) -> f64 {
        let n = 20000;
        let dr = k.support() / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let shell = if k.dim == 2 {
                    2.0 * std::f64::consts::PI * r
                } else {
                    4.0 * std::f64::consts::PI * r * r
                };
                k.w(r) * shell * dr
            })
            .sum()
    }

    #[test]
    fn kernels_are_normalised_and_derivative_consistent() {
        for kind in [KernelKind::CubicSpline, KernelKind::Wendland] {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 0.7, dim);
                assert!((integral(&k) - 1.0).abs() < 1e-6, "{kind:?} {dim}");
                for r in [0.1, 0.5, 0.9, 1.2, 1.9] {
                    let e = 1e-6;
                    let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                    assert!(
                        (fd - k.eval(r).1).abs() < 1e-5 * k.eval(0.0).0,
                        "{kind:?} {r}"
                    );
                    let (w, dw_r) = k.eval_r2(r * r);
                    assert!((w - k.w(r)).abs() < 1e-14 * k.eval(0.0).0, "{kind:?} {r}");
                    assert!(
                        (dw_r * r - k.eval(r).1).abs() < 1e-12 * k.eval(0.0).0,
                        "{kind:?} {r}"
                    );
                }
            }
        }
    }
}
