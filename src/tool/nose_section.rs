//! A round-nose tool's uncut chip section, as a plane-strain cut sees it (the strip model).
//!
//! A round-nose tool of radius R cutting non-overlapping at depth d removes a circular segment:
//! its height across the chord x ∈ [−c, c], c = √(2Rd − d²), is h(x) = √(R² − x²) − (R − d).
//! Cut into strips along the edge (Altintas 2012, *Manufacturing Automation*, 2nd ed., ch. 2:
//! the edge discretised into elements, each an orthogonal cut at its local chip thickness), each
//! strip is a plane-strain cut at depth h(x), so the section's cutting force is
//! F_c = ∫ f(h(x)) dx with f(t) the plane-strain cutting force per unit width at depth t, and
//! its specific cutting force F_s = F_c / A_c (the exact segment area; seed 000's
//! A_c = (4√2/3)√(R d³) is its small-d form). Where f has an offset (f = a + b t: ploughing at
//! the edge, Albrecht 1960), the section's thin flanks raise F_s above the plane-strain cut's
//! f(d)/d: F_s = b + 2ac/A_c ≈ b + 1.5 a/d against b + a/d. docs/physics.md, "A round-nose
//! section".

use nalgebra::{DMatrix, DVector};

/// A round-nose tool's section at a depth of cut.
#[derive(Debug, Clone, Copy)]
pub struct RoundNose {
    /// Nose radius (m).
    pub radius: f64,
}

/// f(t) = a + b t fitted to plane-strain runs (least squares), with standard errors.
#[derive(Debug, Clone, Copy)]
pub struct LinearForce {
    /// Force per width at zero depth, the ploughing offset (N/m).
    pub offset: f64,
    /// Specific cutting force of the shearing part (Pa).
    pub slope: f64,
    pub offset_se: f64,
    pub slope_se: f64,
    /// Residual degrees of freedom (runs − 2).
    pub dof: usize,
}

/// A least-squares problem solved: design matrix, observations and (offset, slope).
type Solved = (DMatrix<f64>, DVector<f64>, DVector<f64>);

impl LinearForce {
    /// The least-squares line through (x, y) points, at least `least` of them at two or more
    /// x: its design matrix, y and (offset, slope).
    fn solve(points: &[(f64, f64)], least: usize) -> Result<Solved, String> {
        let n = points.len();
        let distinct = points
            .iter()
            .map(|p| p.0)
            .fold(Vec::<f64>::new(), |mut v, d| {
                if !v.contains(&d) {
                    v.push(d);
                }
                v
            });
        if n < least || distinct.len() < 2 {
            return Err(format!(
                "the force against depth needs at least {least} runs at 2 or more depths (got {n} at {})",
                distinct.len()
            ));
        }
        if points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
            return Err("a run's depth or force is not finite".into());
        }
        let a = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { points[i].0 });
        let y = DVector::from_iterator(n, points.iter().map(|p| p.1));
        let beta = a.clone().svd(true, true).solve(&y, 1e-14)?;
        Ok((a, y, beta))
    }

    /// (offset, slope) of the least-squares line through two or more points at two or more x
    /// (no standard errors: two points leave no residual).
    pub fn line(points: &[(f64, f64)]) -> Result<(f64, f64), String> {
        let (_, _, beta) = Self::solve(points, 2)?;
        Ok((beta[0], beta[1]))
    }

    /// Least squares through (depth m, force per width N/m), at least three runs at two or more
    /// depths (the standard errors need a residual).
    pub fn fit(points: &[(f64, f64)]) -> Result<LinearForce, String> {
        let (a, y, beta) = Self::solve(points, 3)?;
        let dof = points.len() - 2;
        let s2 = (&y - &a * &beta).norm_squared() / dof as f64;
        let cov = (a.transpose() * &a)
            .try_inverse()
            .ok_or("the depths do not determine a line")?
            * s2;
        Ok(LinearForce {
            offset: beta[0],
            slope: beta[1],
            offset_se: cov[(0, 0)].sqrt(),
            slope_se: cov[(1, 1)].sqrt(),
            dof,
        })
    }
}

impl RoundNose {
    /// The radius positive and `depth` in (0, radius); the message names what is wrong.
    pub fn check(&self, depth: f64) -> Result<(), String> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!(
                "nose radius {} m: must be positive and finite",
                self.radius
            ));
        }
        if !(depth.is_finite() && depth > 0.0 && depth < self.radius) {
            return Err(format!(
                "depth of cut {depth} m: must be positive and less than the nose radius ({} m)",
                self.radius
            ));
        }
        Ok(())
    }

    /// Half the chord the section spans at `depth` (m).
    pub fn half_chord(&self, depth: f64) -> f64 {
        (2.0 * self.radius * depth - depth * depth).sqrt()
    }

    /// The section's height (the local depth of cut) at `x` across the chord (m).
    pub fn height(&self, depth: f64, x: f64) -> f64 {
        ((self.radius * self.radius - x * x).max(0.0).sqrt() - (self.radius - depth)).max(0.0)
    }

    /// 2c/A_c (1/m): the section's specific cutting force per unit offset of the plane-strain
    /// force per width (f = a + b t gives F_s = b + a 2c/A_c).
    pub fn offset_weight(&self, depth: f64) -> f64 {
        2.0 * self.half_chord(depth) / self.area(depth)
    }

    /// The segment's area (m²), exactly.
    pub fn area(&self, depth: f64) -> f64 {
        let r = self.radius;
        r * r * ((r - depth) / r).acos() - (r - depth) * self.half_chord(depth)
    }

    /// The section's cutting force (N): ∫ f(h(x)) dx over the chord, f the plane-strain force
    /// per unit width (N/m) at a depth (m). Composite Gauss–Legendre (3 points on 512 panels in
    /// u, x = c(1 − u²) towards each end, where h falls to zero like the square of u).
    pub fn force(&self, depth: f64, f: impl Fn(f64) -> f64) -> Result<f64, String> {
        self.check(depth)?;
        let c = self.half_chord(depth);
        const PANELS: usize = 512;
        let nodes = [
            (-(0.6f64).sqrt(), 5.0 / 9.0),
            (0.0, 8.0 / 9.0),
            ((0.6f64).sqrt(), 5.0 / 9.0),
        ];
        // x = c (1 − u²), u ∈ [0, 1]: dx = 2 c u du; the half x ∈ [0, c], doubled (symmetric).
        let mut sum = 0.0;
        for k in 0..PANELS {
            let (u0, u1) = (k as f64 / PANELS as f64, (k + 1) as f64 / PANELS as f64);
            let (mid, half) = (0.5 * (u0 + u1), 0.5 * (u1 - u0));
            for (z, w) in nodes {
                let u = mid + half * z;
                let x = c * (1.0 - u * u);
                sum += w * half * f(self.height(depth, x)) * 2.0 * c * u;
            }
        }
        Ok(2.0 * sum)
    }

    /// The section's specific cutting force F_c / A_c (Pa) for plane-strain force per width f.
    pub fn specific_force(&self, depth: f64, f: impl Fn(f64) -> f64) -> Result<f64, String> {
        Ok(self.force(depth, f)? / self.area(depth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact area against seed 000's small-depth formula, and the strip integral against
    /// the closed forms: f = b t gives F_s = b at any depth; f = a + b t gives b + 2ac/A.
    #[test]
    fn the_section_integrates_to_the_closed_forms() {
        let nose = RoundNose { radius: 0.2e-3 };
        for d in [0.5e-6, 1.5e-6, 2e-6, 20e-6] {
            let seed = 4.0 * 2f64.sqrt() / 3.0 * (nose.radius * d * d * d).sqrt();
            let area = nose.area(d);
            assert!(
                (area / seed - 1.0).abs() < 0.5 * d / nose.radius + 1e-9,
                "d {d}: area {area} against the seed's {seed}"
            );
            // ∫ h dx is the area.
            let ones = nose.force(d, |t| t).unwrap();
            assert!((ones / area - 1.0).abs() < 1e-9, "d {d}: {ones} vs {area}");
            let b = 300e6;
            let fs = nose.specific_force(d, |t| b * t).unwrap();
            assert!((fs / b - 1.0).abs() < 1e-9, "d {d}: {fs}");
            let a = 0.4; // N/m
            let fs = nose.specific_force(d, |t| a + b * t).unwrap();
            let exact = b + a * nose.offset_weight(d);
            assert!((fs / exact - 1.0).abs() < 1e-9, "d {d}: {fs} vs {exact}");
            // ... which is b + 1.5 a / d for d << R.
            assert!(
                ((fs - b) / (1.5 * a / d) - 1.0).abs() < d / nose.radius,
                "d {d}"
            );
        }
        assert!(nose.force(0.0, |t| t).is_err());
        assert!(nose.force(0.3e-3, |t| t).is_err());
        assert!(RoundNose { radius: -1.0 }.force(1e-6, |t| t).is_err());
    }

    /// The line through exact points comes back with zero errors; through scattered ones, with
    /// the textbook standard errors' size; too few runs are refused.
    #[test]
    fn the_force_line_fits() {
        let pts: Vec<(f64, f64)> = [0.75e-6, 1e-6, 1.5e-6, 2e-6]
            .iter()
            .map(|&d| (d, 0.3 + 250e6 * d))
            .collect();
        let l = LinearForce::fit(&pts).unwrap();
        assert!((l.offset - 0.3).abs() < 1e-9 && (l.slope / 250e6 - 1.0).abs() < 1e-9);
        assert!(l.offset_se < 1e-9 && l.dof == 2);
        let noisy: Vec<(f64, f64)> = pts
            .iter()
            .zip([0.01, -0.01, -0.01, 0.01])
            .map(|(p, e)| (p.0, p.1 + e))
            .collect();
        let l = LinearForce::fit(&noisy).unwrap();
        assert!(l.offset_se > 0.005 && l.offset_se < 0.1, "{l:?}");
        assert!(LinearForce::fit(&pts[..2]).is_err());
        assert!(LinearForce::fit(&[(1e-6, 1.0), (1e-6, 1.1), (1e-6, 0.9)]).is_err());
    }
}
