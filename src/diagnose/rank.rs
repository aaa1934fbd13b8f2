//! Rank the candidates from simulations: each candidate's standardised signature (the change of
//! every observable per unit of its parameter, from finite differences of simulation batches,
//! over the noise), with what the calibrated parameters could absorb projected out, tested
//! against the standardised residual by a score (Lagrange-multiplier) test: S = (s⊥·r⊥)² / |s⊥|²,
//! χ²₁ under "nothing missing" (Rao 1948; Silvey 1959), one-sided where the physics fixes the sign
//! (then a ½χ²₀ + ½χ²₁ mixture, Self & Liang 1987). The verdict follows from the scores, the
//! misfit left after recalibration (χ² with n − p degrees of freedom) and the angle between the
//! leading signatures.

use nalgebra::{DMatrix, DVector};
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor, Normal, StudentsT};

/// Significance level of the verdict's tests (family-wise over the catalogue, Bonferroni).
pub const ALPHA: f64 = 0.05;
/// The level of each of the two ways a verdict can raise an alarm on the first mechanism —
/// a candidate's score (Bonferroni over the catalogue) and the misfit left after
/// recalibration — half of [`ALPHA`] each (Bonferroni over the two), so that a set with
/// nothing missing is called anything else at most `ALPHA` of the time. Since 2026-12-24
/// (until then each at `ALPHA`, up to twice that over the two).
pub const PATH_ALPHA: f64 = ALPHA / 2.0;
/// Signatures more parallel than this (|cos| of the projected ones) cannot be told apart.
pub const PARALLEL: f64 = 0.95;
/// Score differences below this (2 ln of a likelihood ratio; "not worth more than a bare
/// mention", Kass & Raftery 1995) leave two candidates ambiguous.
pub const DECISIVE: f64 = 2.0;
/// A mechanism "explains" the mismatch when it takes at least this share of the χ² left after
/// recalibration.
pub const EXPLAINS: f64 = 0.5;
/// The power at which [`Score::detectable`] is stated: the conventional 80 % (Cohen 1988).
pub const POWER: f64 = 0.8;

/// The linearised problem: standardised residuals r = (measured − simulated) / σ and the
/// standardised sensitivity columns of the calibrated parameters and of the candidates.
#[derive(Debug, Clone)]
pub struct Problem {
    pub r: DVector<f64>,
    pub calibrated: DMatrix<f64>,
    pub candidates: DMatrix<f64>,
    /// Per candidate, whether θ must be ≥ 0.
    pub non_negative: Vec<bool>,
    /// Degrees of freedom of the noise level the residuals are standardised by (infinite when
    /// it is known, e.g. stated; finite when part of it is estimated from runs or scatter).
    /// The tests are then F tests: χ²/k against F(k, noise_dof).
    pub noise_dof: f64,
    /// The independent values among the rows: fewer than the rows where replicates share one
    /// simulated value ([`super::pooling`]).
    pub values: usize,
}

/// One candidate's score.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Score {
    pub index: usize,
    /// The score statistic (0 when the best step has the forbidden sign).
    pub score: f64,
    pub p: f64,
    /// Bonferroni-adjusted over the effective number of candidates scored (their signatures'
    /// correlation counted: [`effective_tests`]).
    pub p_adjusted: f64,
    /// Share of the χ² left after recalibration that it takes.
    pub explained: f64,
    /// The parameter of the one-step linear fit (θ units).
    pub theta: f64,
    /// |s⊥| (how strongly the conditions show the mechanism at unit θ, in σ).
    pub signature: f64,
    /// |s⊥| / |s|: the part of its signature that the columns projected out (the
    /// recalibration, the discretisation's shape, the included candidates) cannot take; near 0
    /// the conditions cannot tell the mechanism from them. 0 for a signature of zero length.
    pub signature_left: f64,
    /// The smallest |θ| (θ units) that this score test detects with probability [`POWER`] at
    /// the ranking's level (α over the effective number of tests, one-sided where the sign is
    /// fixed), on the linearised problem and its noise: [`detectable`]. Infinite when the
    /// conditions cannot show the candidate (|s⊥| = 0).
    pub detectable: f64,
}

/// Below this share of its signature left after projection (RMS; under 9 % of its power) a
/// candidate is reported as one the conditions cannot tell from the recalibration. A round
/// number, set before any benchmark was read with it.
pub const ALIASED: f64 = 0.3;

/// v with the span of the columns of `n` taken out (least squares through the SVD, so that
/// collinear calibrated columns do no harm).
pub fn project_out(n: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    if n.ncols() == 0 {
        return v.clone();
    }
    let svd = n.clone().svd(true, true);
    match svd.solve(v, 1e-10) {
        Ok(c) => v - n * c,
        Err(_) => v.clone(),
    }
}

/// The columns of `a` then those of `b` picked by `pick`.
pub fn with_columns(a: &DMatrix<f64>, b: &DMatrix<f64>, pick: &[usize]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows(), a.ncols() + pick.len());
    for j in 0..a.ncols() {
        m.set_column(j, &a.column(j));
    }
    for (k, &j) in pick.iter().enumerate() {
        m.set_column(a.ncols() + k, &b.column(j));
    }
    m
}

/// χ² of the residual left after fitting the calibrated columns and the candidates in
/// `included` (unconstrained, linear), and its degrees of freedom.
pub fn remaining(p: &Problem, included: &[usize]) -> (f64, usize) {
    let n = with_columns(&p.calibrated, &p.candidates, included);
    let r = project_out(&n, &p.r);
    let rank = if n.ncols() == 0 {
        0
    } else {
        n.clone().svd(false, false).rank(1e-10)
    };
    (r.norm_squared(), p.values.saturating_sub(rank))
}

/// p of a χ² with `dof` degrees of freedom being at least `x`, when the noise it is measured
/// in has `noise_dof` degrees of freedom itself: χ²/dof against F(dof, noise_dof), which is
/// the χ² test when the noise is known (noise_dof infinite).
pub fn chi2_p(x: f64, dof: usize, noise_dof: f64) -> f64 {
    if dof == 0 {
        return 1.0;
    }
    let x = x.max(0.0);
    if noise_dof.is_finite() && noise_dof < 1e6 {
        return FisherSnedecor::new(dof as f64, noise_dof.max(1.0))
            .map_or(1.0, |d| d.sf(x / dof as f64));
    }
    ChiSquared::new(dof as f64).map_or(1.0, |d| d.sf(x))
}

/// Score every candidate not in `included`, with the calibrated columns and the included
/// candidates projected out.
pub fn scores(p: &Problem, included: &[usize]) -> Vec<Score> {
    let n = with_columns(&p.calibrated, &p.candidates, included);
    let r = project_out(&n, &p.r);
    let left = r.norm_squared();
    let others: Vec<usize> = (0..p.candidates.ncols())
        .filter(|j| !included.contains(j))
        .collect();
    let projected: Vec<DVector<f64>> = others
        .iter()
        .map(|&j| project_out(&n, &p.candidates.column(j).into_owned()))
        .collect();
    let m = effective_tests(&projected);
    others
        .iter()
        .zip(&projected)
        .map(|(&j, s)| {
            let ss = s.norm_squared();
            let raw = p.candidates.column(j).norm();
            let sr = s.dot(&r);
            let theta = if ss > 0.0 { sr / ss } else { 0.0 };
            let forbidden = p.non_negative[j] && theta < 0.0;
            let score = if ss > 0.0 && !forbidden {
                sr * sr / ss
            } else {
                0.0
            };
            let p1 = chi2_p(score, 1, p.noise_dof);
            let pv = if p.non_negative[j] {
                if score > 0.0 {
                    0.5 * p1
                } else {
                    1.0
                }
            } else {
                p1
            };
            Score {
                index: j,
                score,
                p: pv,
                p_adjusted: (pv * m).min(1.0),
                explained: if left > 0.0 { score / left } else { 0.0 },
                theta: if forbidden { 0.0 } else { theta },
                signature: ss.sqrt(),
                signature_left: if raw > 0.0 { ss.sqrt() / raw } else { 0.0 },
                detectable: detectable(
                    ss.sqrt(),
                    PATH_ALPHA / m,
                    p.non_negative[j],
                    p.noise_dof,
                    POWER,
                ),
            }
        })
        .collect()
}

/// The smallest |θ| a score test with projected signature length `signature` (σ per unit θ)
/// detects with probability `power` at level `alpha` (one-sided when `one_sided`), the noise
/// having `noise_dof` degrees of freedom: under θ the statistic's root is θ|s⊥| plus a unit
/// noise (the score test's local power, Cox & Hinkley 1974 §9.3), so
/// θ_d = (q_{1−α'} + q_{power}) / |s⊥| with α' = α (one-sided) or α/2, and q the quantiles
/// of Student's t with the noise's degrees of freedom (the normal's when it is known): the
/// textbook approximation for a t test's power (it neglects the far tail and the
/// non-centrality's spread; exact for known noise up to the far tail).
pub fn detectable(signature: f64, alpha: f64, one_sided: bool, noise_dof: f64, power: f64) -> f64 {
    if signature <= 0.0 || !signature.is_finite() {
        return f64::INFINITY;
    }
    let a = if one_sided { alpha } else { 0.5 * alpha };
    let q = |p: f64| {
        if noise_dof.is_finite() && noise_dof < 1e6 {
            StudentsT::new(0.0, 1.0, noise_dof.max(1.0)).map_or(f64::NAN, |t| t.inverse_cdf(p))
        } else {
            Normal::new(0.0, 1.0).map_or(f64::NAN, |n| n.inverse_cdf(p))
        }
    };
    (q(1.0 - a) + q(power)) / signature
}

/// A lever's change at two steps: at the `larger` step it was `growth` times its change at
/// `step` (each less the runs' scatter, `diagnosis::signal_growth`). Either too little to have
/// grown as a mechanism's does (the effect saturates; the larger step was not kept), or more
/// than in proportion to the step (a threshold, a sub-spacing edge; the larger step was kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoSteps {
    pub step: f64,
    pub larger: f64,
    pub growth: f64,
}

/// The smallest detectable |θ| of a saturating lever, from the linearised one (`linear`, made
/// with the signature at `sat.step`): the change is taken linear in θ up to the step, then
/// growing linearly in θ from its value at the step to `growth` times it at the larger step,
/// and no larger beyond (nothing was simulated there). θ where that change reaches the one
/// the linear θ_d needs (θ_d / step times the step's), or infinite where it never does inside
/// the larger step: a saturating effect the cuts cannot show at any strength they probed.
pub fn detectable_saturating(linear: f64, sat: &TwoSteps) -> f64 {
    let (s, big) = (sat.step.abs(), sat.larger.abs());
    if !linear.is_finite() || linear <= s || s <= 0.0 || !sat.growth.is_finite() {
        return linear;
    }
    let need = linear / s;
    if sat.growth <= 1.0 || need > sat.growth {
        return f64::INFINITY;
    }
    s + (big - s) * (need - 1.0) / (sat.growth - 1.0)
}

/// The smaller step's change in units of the larger's (0 where the smaller showed nothing).
fn step_share(two: &TwoSteps) -> f64 {
    if two.growth.is_infinite() {
        0.0
    } else {
        1.0 / two.growth
    }
}

/// Whether the change grew faster than the step between the two (a proportional change's
/// share at the smaller step is step / larger).
pub fn grew_faster(two: &TwoSteps) -> bool {
    let (s, big) = (two.step.abs(), two.larger.abs());
    s > 0.0 && big > s && two.growth > 0.0 && step_share(two) < s / big
}

/// The smallest detectable |θ| of a lever whose change grew more than in proportion to its
/// step (the larger step kept), from the linearised one (`linear`, made with the signature at
/// `two.larger`, the secant from 0 to it, which overstates the change at smaller θ): the change
/// taken piecewise linear in θ through 0, its value at the smaller step (1 / `growth` of the
/// larger's) and its value at the larger step, the last piece extended beyond. θ where that
/// change reaches the one the linear θ_d needs (θ_d / larger times the larger step's). A first
/// step that showed nothing (growth infinite) puts the first piece at zero change: θ_d is then
/// at least the smaller step. Where the change did not grow faster than the step, the linear
/// figure stands.
pub fn detectable_grown(linear: f64, two: &TwoSteps) -> f64 {
    if !linear.is_finite() || !grew_faster(two) {
        return linear;
    }
    let (s, big) = (two.step.abs(), two.larger.abs());
    let at_step = step_share(two);
    let need = linear / big;
    if need <= at_step {
        s * need / at_step
    } else {
        s + (big - s) * (need - at_step) / (1.0 - at_step)
    }
}

/// The effective number of tests among score tests whose statistics are correlated as their
/// signatures are (the cosine between two projected signatures is the correlation of their
/// scores under "nothing missing"): Li & Ji (2005, Heredity 95, 221), M_eff = Σ f(|λ_i|) over
/// the eigenvalues of that correlation matrix, f(x) = [x ≥ 1] + (x − ⌊x⌋). k candidates with
/// one signature are one test (M_eff = 1), k orthogonal ones k. Signatures of zero length (the
/// conditions cannot show the candidate; its score is 0) are left out. At least 1.
pub fn effective_tests(signatures: &[DVector<f64>]) -> f64 {
    let unit: Vec<DVector<f64>> = signatures
        .iter()
        .filter(|s| s.norm() > 0.0)
        .map(|s| s / s.norm())
        .collect();
    if unit.len() <= 1 {
        return 1.0;
    }
    let k = unit.len();
    let c = DMatrix::from_fn(k, k, |a, b| unit[a].dot(&unit[b]));
    let m: f64 = c
        .symmetric_eigenvalues()
        .iter()
        .map(|l| {
            // f jumps at whole numbers: rounding noise of the eigenvalues (3 − 4e-16 for three
            // parallel signatures) must not count a whole test.
            let x = (l.abs() * 1e9).round() / 1e9;
            f64::from(u8::from(x >= 1.0)) + (x - x.floor())
        })
        .sum();
    m.clamp(1.0, k as f64)
}

/// |cos| of the angle between two candidates' signatures after projecting out the calibrated
/// columns (1: the conditions cannot tell them apart).
pub fn parallelism(p: &Problem, a: usize, b: usize) -> f64 {
    let sa = project_out(&p.calibrated, &p.candidates.column(a).into_owned());
    let sb = project_out(&p.calibrated, &p.candidates.column(b).into_owned());
    let d = sa.norm() * sb.norm();
    if d > 0.0 {
        (sa.dot(&sb) / d).abs()
    } else {
        0.0
    }
}

/// An extra cut's rows: the standardised columns there (per unit θ, in the noise expected
/// there) of the calibrated parameters and of two rival candidates.
#[derive(Debug, Clone)]
pub struct ProbeRows {
    pub calibrated: DMatrix<f64>,
    pub a: DVector<f64>,
    pub b: DVector<f64>,
}

/// How well an extra cut would tell two rivals apart.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Discrimination {
    /// Σ over the cut's values of (ŷ_A − ŷ_B)² / (2 + var ŷ_A + var ŷ_B), in noise levels²:
    /// each rival fitted (with the calibrated parameters) to the present data predicts the
    /// extra cut; the difference over the variance of a difference of two measurements' worth
    /// of noise and both predictions' uncertainty (Box & Hill 1967, Technometrics 9, 57;
    /// Hunter & Reiner 1965, Technometrics 7, 307).
    pub divergence: f64,
    /// |cos| of the rivals' projected signatures with the extra cut added to the present ones.
    pub parallel_after: f64,
}

/// The discrimination an extra cut offers between candidates `a` and `b` of `p`.
pub fn discrimination(p: &Problem, a: usize, b: usize, probe: &ProbeRows) -> Discrimination {
    let predict = |h: usize, x_h: &DVector<f64>| -> (DVector<f64>, DVector<f64>) {
        let j = with_columns(&p.calibrated, &p.candidates, &[h]);
        let m = probe.calibrated.nrows();
        let mut x = DMatrix::zeros(m, j.ncols());
        for c in 0..probe.calibrated.ncols() {
            x.set_column(c, &probe.calibrated.column(c));
        }
        x.set_column(j.ncols() - 1, x_h);
        let cov = (j.transpose() * &j)
            .pseudo_inverse(1e-12)
            .unwrap_or_else(|_| DMatrix::zeros(j.ncols(), j.ncols()));
        let theta = &cov * j.transpose() * &p.r;
        let y = &x * theta;
        let var = DVector::from_fn(m, |i, _| {
            let xi = x.row(i).transpose();
            (xi.transpose() * &cov * &xi)[(0, 0)].max(0.0)
        });
        (y, var)
    };
    let (ya, va) = predict(a, &probe.a);
    let (yb, vb) = predict(b, &probe.b);
    let divergence = (0..ya.len())
        .map(|i| (ya[i] - yb[i]).powi(2) / (2.0 + va[i] + vb[i]))
        .sum();
    let stack = |top: &DMatrix<f64>, bottom: &DMatrix<f64>| {
        let mut m = DMatrix::zeros(top.nrows() + bottom.nrows(), top.ncols());
        m.view_mut((0, 0), top.shape()).copy_from(top);
        m.view_mut((top.nrows(), 0), bottom.shape())
            .copy_from(bottom);
        m
    };
    let column = |j: usize, extra: &DVector<f64>| {
        let top = p.candidates.column(j).into_owned();
        DVector::from_iterator(
            top.len() + extra.len(),
            top.iter().chain(extra.iter()).copied(),
        )
    };
    let cal = stack(&p.calibrated, &probe.calibrated);
    let sa = project_out(&cal, &column(a, &probe.a));
    let sb = project_out(&cal, &column(b, &probe.b));
    let d = sa.norm() * sb.norm();
    Discrimination {
        divergence,
        parallel_after: if d > 0.0 {
            (sa.dot(&sb) / d).abs()
        } else {
            0.0
        },
    }
}

/// What the ranking concludes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Verdict {
    /// One or more mechanisms (more than one: all are needed) explain the mismatch.
    Explained { candidates: Vec<usize> },
    /// The two cannot be told apart on these conditions.
    Ambiguous { a: usize, b: usize, parallel: f64 },
    /// The misfit left after recalibration is within the noise and no candidate is significant.
    NothingMissing,
    /// Something is missing but no candidate (or pair) takes most of it.
    NotInCatalogue { best: Option<usize>, explained: f64 },
    /// The compared values leave no degree of freedom after recalibration: nothing can be
    /// decided (more cuts, or fewer calibrated parameters, are needed).
    Undetermined,
}

/// The ranking and the verdict.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Ranking {
    /// χ² of the residual before anything is fitted, and its n.
    pub chi2_base: f64,
    /// After recalibrating the calibrated parameters: χ², degrees of freedom, p.
    pub chi2_recalibrated: f64,
    pub dof_recalibrated: usize,
    pub p_recalibrated: f64,
    /// Scores with only the calibrated parameters projected out, best first.
    pub scores: Vec<Score>,
    /// Scores of the rest after the first mechanism is included (for a second one).
    pub second: Vec<Score>,
    pub verdict: Verdict,
}

/// A second mechanism on top of `first`: the best of the others scored against `p.r` (the
/// residual left after the first was fitted and confirmed by a run) with the calibrated
/// columns and the first's projected out, if that remainder is significant and it is too.
pub fn second_mechanism(p: &Problem, first: usize) -> Option<Score> {
    let (left, dof) = remaining(p, &[first]);
    if chi2_p(left, dof, p.noise_dof) >= ALPHA {
        return None;
    }
    let mut sc = scores(p, &[first]);
    sc.sort_by(|a, b| b.score.total_cmp(&a.score));
    sc.into_iter()
        .next()
        .filter(|s| s.p_adjusted < ALPHA && s.score > 0.0)
}

/// The verdict where no mechanism is named: the misfit after recalibration (its p) decides
/// between "not in the catalogue", with the best candidate and its share, and "nothing missing".
pub fn misfit_decides(p_recalibrated: f64, best: Option<&Score>) -> Verdict {
    if p_recalibrated < PATH_ALPHA {
        Verdict::NotInCatalogue {
            best: best.map(|s| s.index),
            explained: best.map_or(0.0, |s| s.explained),
        }
    } else {
        Verdict::NothingMissing
    }
}

/// A candidate's score test is significant: its Bonferroni p under the level of its way to an
/// alarm, and its score positive.
pub fn significant(s: &Score) -> bool {
    s.p_adjusted < PATH_ALPHA && s.score > 0.0
}

/// Rank and decide on the first mechanism (a second one is looked for after the first is
/// refitted: `second_mechanism`).
pub fn rank(p: &Problem) -> Ranking {
    let chi2_base = p.r.norm_squared();
    let (chi2, dof) = remaining(p, &[]);
    let p_rec = chi2_p(chi2, dof, p.noise_dof);
    let mut sc = scores(p, &[]);
    // Best first: by the (adjusted) p-value, then by score (a one-sided test halves p).
    sc.sort_by(|a, b| {
        a.p_adjusted
            .total_cmp(&b.p_adjusted)
            .then(b.score.total_cmp(&a.score))
    });
    let mut second = Vec::new();
    let verdict = match sc.first() {
        _ if dof == 0 => Verdict::Undetermined,
        None => misfit_decides(p_rec, None),
        Some(best) if !significant(best) => misfit_decides(p_rec, Some(best)),
        Some(best) => {
            let a = best.index;
            // A rival whose signature the conditions cannot separate from the best's.
            let rival = sc.iter().skip(1).find(|s| {
                significant(s)
                    && (best.score - s.score < DECISIVE || parallelism(p, a, s.index) > PARALLEL)
            });
            second = scores(p, &[a]);
            second.sort_by(|x, y| y.score.total_cmp(&x.score));
            match rival {
                Some(r) => Verdict::Ambiguous {
                    a,
                    b: r.index,
                    parallel: parallelism(p, a, r.index),
                },
                None => Verdict::Explained {
                    candidates: vec![a],
                },
            }
        }
    };
    Ranking {
        chi2_base,
        chi2_recalibrated: chi2,
        dof_recalibrated: dof,
        p_recalibrated: p_rec,
        scores: sc,
        second,
        verdict,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn parallel_signatures_count_as_one_test_and_orthogonal_ones_each() {
        let v = |x: &[f64]| DVector::from_column_slice(x);
        let same = [
            v(&[1.0, 2.0, 0.0]),
            v(&[-2.0, -4.0, 0.0]),
            v(&[0.5, 1.0, 0.0]),
        ];
        let m = effective_tests(&same);
        assert!((m - 1.0).abs() < 1e-9, "{m}");
        let apart = [
            v(&[1.0, 0.0, 0.0]),
            v(&[0.0, 3.0, 0.0]),
            v(&[0.0, 0.0, 2.0]),
        ];
        assert!((effective_tests(&apart) - 3.0).abs() < 1e-9);
        // Two alike and one apart: two tests; a zero signature is no test.
        let mixed = [
            v(&[1.0, 0.0, 0.0]),
            v(&[1.0, 1e-9, 0.0]),
            v(&[0.0, 1.0, 0.0]),
            v(&[0.0; 3]),
        ];
        let m = effective_tests(&mixed);
        assert!((m - 2.0).abs() < 1e-6, "{m}");
        // Three correlated 0.97 pairwise (eigenvalues 2.94, 0.03, 0.03): two tests.
        let partly = [
            v(&[4.0, 3.0, 3.0]),
            v(&[3.0, 4.0, 3.0]),
            v(&[3.0, 3.0, 4.0]),
        ];
        let m = effective_tests(&partly);
        assert!((m - 2.0).abs() < 1e-6, "{m}");
    }

    use super::*;

    fn problem(r: Vec<f64>, cal: Vec<Vec<f64>>, cand: Vec<Vec<f64>>, nonneg: Vec<bool>) -> Problem {
        let n = r.len();
        let col = |cols: &[Vec<f64>]| DMatrix::from_fn(n, cols.len(), |i, j| cols[j][i]);
        Problem {
            r: DVector::from_vec(r),
            calibrated: col(&cal),
            candidates: col(&cand),
            non_negative: nonneg,
            noise_dof: f64::INFINITY,
            values: n,
        }
    }

    /// A candidate's signature left by the recalibration: all of one orthogonal to it, none
    /// of one parallel to it, and of one in between the share its sine says.
    #[test]
    fn the_signature_left_is_the_part_the_recalibration_cannot_take() {
        let level = vec![1.0; 4];
        let slope = vec![-1.5, -0.5, 0.5, 1.5];
        let mixed: Vec<f64> = (0..4).map(|i| 5.0 * level[i] + slope[i]).collect();
        let p = problem(
            vec![0.1, -0.2, 0.3, 0.0],
            vec![level.clone()],
            vec![
                slope.clone(),
                level.iter().map(|x| 2.0 * x).collect(),
                mixed,
            ],
            vec![false; 3],
        );
        let s = scores(&p, &[]);
        assert!(
            (s[0].signature_left - 1.0).abs() < 1e-12,
            "{}",
            s[0].signature_left
        );
        assert!(s[1].signature_left < 1e-12, "{}", s[1].signature_left);
        // |slope| = √5, |5·level| = 10, orthogonal: sin = √5 / √105.
        let expect = (5.0f64 / 105.0).sqrt();
        assert!(
            (s[2].signature_left - expect).abs() < 1e-12,
            "{}",
            s[2].signature_left
        );
        assert!(s[2].signature_left < ALIASED);
    }

    /// A pattern along the conditions that a level shift cannot absorb is named; the same
    /// pattern with the forbidden sign is not; a level shift alone is nothing missing.
    #[test]
    fn a_projected_pattern_is_named_and_a_level_shift_is_absorbed() {
        let level = vec![1.0; 8];
        let slope: Vec<f64> = (0..8).map(|i| i as f64 - 3.5).collect();
        let bump: Vec<f64> = (0..8)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let noise = [0.3, -0.5, 0.2, 0.9, -0.4, 0.1, -0.8, 0.6];
        let r: Vec<f64> = (0..8).map(|i| 3.0 + 2.0 * slope[i] + noise[i]).collect();
        let p = problem(
            r.clone(),
            vec![level.clone()],
            vec![slope.clone(), bump.clone()],
            vec![true, false],
        );
        let k = rank(&p);
        assert_eq!(
            k.verdict,
            Verdict::Explained {
                candidates: vec![0]
            }
        );
        // The same residual pattern reversed: the one-sided candidate cannot take it.
        let rn: Vec<f64> = r.iter().zip(&slope).map(|(x, s)| x - 4.0 * s).collect();
        let k = rank(&problem(
            rn,
            vec![level.clone()],
            vec![slope.clone(), bump.clone()],
            vec![true, false],
        ));
        assert!(
            !matches!(k.verdict, Verdict::Explained { .. }),
            "{:?}",
            k.verdict
        );
        // A level shift plus noise: the calibrated level absorbs it.
        let rl: Vec<f64> = (0..8).map(|i| 5.0 + noise[i]).collect();
        let k = rank(&problem(
            rl,
            vec![level],
            vec![slope, bump],
            vec![true, false],
        ));
        assert_eq!(k.verdict, Verdict::NothingMissing);
    }

    /// Two parallel signatures are ambiguous; two distinct ones both present come out as both.
    #[test]
    fn parallel_signatures_are_ambiguous_and_two_mechanisms_are_both() {
        let level = vec![1.0; 10];
        let a: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let a2: Vec<f64> = a.iter().map(|x| 2.0 * x + 0.01 * (x * 7.0).sin()).collect();
        let b: Vec<f64> = (0..10).map(|i| ((i as f64) * 1.3).cos() * 3.0).collect();
        let noise: Vec<f64> = (0..10).map(|i| 0.3 * ((i as f64) * 2.1).sin()).collect();
        let r: Vec<f64> = (0..10).map(|i| a[i] * 1.5 + noise[i]).collect();
        let k = rank(&problem(
            r,
            vec![level.clone()],
            vec![a.clone(), a2, b.clone()],
            vec![false; 3],
        ));
        assert!(
            matches!(k.verdict, Verdict::Ambiguous { .. }),
            "{:?}",
            k.verdict
        );
        let r: Vec<f64> = (0..10).map(|i| a[i] + 2.0 * b[i] + noise[i]).collect();
        let p = problem(r, vec![level], vec![a, b], vec![false; 2]);
        let k = rank(&p);
        let Verdict::Explained { candidates } = k.verdict else {
            panic!("{:?}", k.verdict)
        };
        let second = second_mechanism(&p, candidates[0]).expect("a second mechanism");
        assert_ne!(second.index, candidates[0]);
    }

    /// Two rivals parallel on the present conditions but apart beyond them: an extra cut
    /// where they part is found to discriminate, one where they agree is not.
    #[test]
    fn an_extra_cut_where_rivals_part_discriminates() {
        let level = vec![1.0; 6];
        // Signatures of ten noise levels per step; b follows a on the present cuts (to a few
        // per cent) but bends away beyond them.
        let bend = |x: f64| 1.02 * x + 0.001 * x * x;
        let a: Vec<f64> = (0..6).map(|i| 10.0 * i as f64).collect();
        let b: Vec<f64> = a.iter().map(|x| bend(*x)).collect();
        let noise = [0.2, -0.3, 0.1, 0.25, -0.15, 0.05];
        let r: Vec<f64> = (0..6).map(|i| 1.2 * a[i] + noise[i]).collect();
        let p = problem(r, vec![level], vec![a, b], vec![false; 2]);
        assert!(parallelism(&p, 0, 1) > PARALLEL);
        let probe = |x: f64, bx: f64| ProbeRows {
            calibrated: DMatrix::from_element(1, 1, 1.0),
            a: DVector::from_element(1, x),
            b: DVector::from_element(1, bx),
        };
        // Far beyond the present cuts a's fit and b's predict values some 30 noise levels
        // apart; between two present cuts they agree.
        let far = discrimination(&p, 0, 1, &probe(200.0, bend(200.0)));
        let near = discrimination(&p, 0, 1, &probe(25.0, bend(25.0)));
        assert!(far.divergence > 4.0, "{far:?}");
        assert!(near.divergence < 1.0, "{near:?}");
        assert!(far.parallel_after < parallelism(&p, 0, 1), "{far:?}");
        assert!(far.divergence > 10.0 * near.divergence);
    }

    /// With nothing missing (the residual pure noise of the stated size) the verdict is
    /// anything but "nothing missing" at most `ALPHA` of the time, over both of its ways to
    /// raise an alarm (a candidate's score, the misfit after recalibration): 12 values, a
    /// calibrated level, five candidates (two of them one-sided), 4000 draws.
    #[test]
    fn a_null_raises_an_alarm_at_most_alpha_of_the_time() {
        use rand::{Rng, SeedableRng};
        let n = 12;
        let x = |i: usize| i as f64 / (n - 1) as f64;
        let level = vec![1.0; n];
        let cands: Vec<Vec<f64>> = vec![
            (0..n).map(|i| x(i) - 0.5).collect(),
            (0..n).map(|i| (x(i) - 0.5).powi(2)).collect(),
            (0..n)
                .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
                .collect(),
            (0..n).map(|i| (6.0 * x(i)).sin()).collect(),
            (0..n).map(|i| if i < n / 2 { 1.0 } else { 0.2 }).collect(),
        ];
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let mut gauss = move || {
            let (u, v): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen_range(0.0..1.0));
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let draws = 4000;
        let alarms = (0..draws)
            .filter(|_| {
                let r: Vec<f64> = (0..n).map(|_| gauss()).collect();
                let p = problem(
                    r,
                    vec![level.clone()],
                    cands.clone(),
                    vec![true, false, true, false, false],
                );
                !matches!(rank(&p).verdict, Verdict::NothingMissing)
            })
            .count();
        let share = alarms as f64 / draws as f64;
        eprintln!("{alarms} alarms in {draws} nulls");
        // The level plus three binomial standard errors of the share.
        let bound = ALPHA + 3.0 * (ALPHA * (1.0 - ALPHA) / draws as f64).sqrt();
        assert!(share <= bound, "{alarms} alarms in {draws} nulls: {share}");
    }

    /// A misfit no candidate has the shape of leaves no candidate significant, or (the first
    /// taken) a significant remainder that no second one takes.
    #[test]
    fn a_shape_outside_the_catalogue_is_said_so() {
        let level = vec![1.0; 8];
        let slope: Vec<f64> = (0..8).map(|i| i as f64 - 3.5).collect();
        let quad: Vec<f64> = slope.iter().map(|x| x * x - 5.25).collect();
        let r: Vec<f64> = quad.iter().map(|q| 2.0 * q).collect();
        let p = problem(r, vec![level], vec![slope], vec![false]);
        let k = rank(&p);
        assert!(
            matches!(k.verdict, Verdict::NotInCatalogue { .. }),
            "{:?}",
            k.verdict
        );
        let (left, dof) = remaining(&p, &[0]);
        assert!(chi2_p(left, dof, p.noise_dof) < ALPHA);
        assert!(second_mechanism(&p, 0).is_none());
    }

    /// A saturating lever: inside its step the linear figure stands; beyond it the θ where
    /// the interpolated change between the two steps reaches what is needed; infinite where
    /// the larger step's change falls short of it (or did not grow at all).
    #[test]
    fn a_saturating_levers_smallest_detectable_change() {
        let sat = TwoSteps {
            step: -0.1,
            larger: -0.3,
            growth: 1.5,
        };
        assert_eq!(detectable_saturating(0.08, &sat), 0.08);
        // Needs 1.25 times the step's change: a quarter of the way from 1 to 1.5 → midway.
        assert!((detectable_saturating(0.125, &sat) - 0.2).abs() < 1e-12);
        assert!((detectable_saturating(0.15, &sat) - 0.3).abs() < 1e-12);
        assert!(detectable_saturating(0.16, &sat).is_infinite());
        let flat = TwoSteps { growth: 0.9, ..sat };
        assert!(detectable_saturating(0.11, &flat).is_infinite());
        assert!(detectable_saturating(f64::INFINITY, &sat).is_infinite());
        // A first step that showed nothing gives no interpolation: the linear figure stands.
        let from_nothing = TwoSteps {
            growth: f64::INFINITY,
            ..sat
        };
        assert_eq!(detectable_saturating(0.5, &from_nothing), 0.5);
    }

    /// A lever whose change grew faster than its step: the secant's figure is raised to where
    /// the piecewise-linear change through both steps reaches what is needed; in proportion,
    /// it stands; a first step that showed nothing puts the figure past it.
    #[test]
    fn a_lever_that_grew_faster_than_its_step_is_harder_to_show_than_its_secant_says() {
        // Three times the step, six times the change: the smaller step shows 1/6 of the larger.
        let two = TwoSteps {
            step: 0.1,
            larger: 0.3,
            growth: 6.0,
        };
        // The secant says 0.03 (a tenth of the larger step's change): in the first piece, at
        // 0.6 of the smaller step's change.
        assert!((detectable_grown(0.03, &two) - 0.06).abs() < 1e-12);
        // The secant says 0.15 (half the larger's change): 0.1 + 0.2 · (1/2 − 1/6) / (5/6).
        assert!((detectable_grown(0.15, &two) - 0.18).abs() < 1e-12);
        // Beyond the larger step the last piece goes on.
        assert!((detectable_grown(0.6, &two) - 0.54).abs() < 1e-12);
        assert_eq!(detectable_grown(0.3, &two), 0.3);
        // In proportion (or slower): the secant stands.
        assert_eq!(
            detectable_grown(0.15, &TwoSteps { growth: 3.0, ..two }),
            0.15
        );
        assert_eq!(
            detectable_grown(0.15, &TwoSteps { growth: 2.0, ..two }),
            0.15
        );
        // Nothing at the smaller step: at least that step.
        let from_nothing = TwoSteps {
            growth: f64::INFINITY,
            ..two
        };
        assert!((detectable_grown(0.15, &from_nothing) - 0.2).abs() < 1e-12);
        assert!(detectable_grown(f64::INFINITY, &two).is_infinite());
        // Negative steps (a lever that lowers θ) by their sizes.
        let down = TwoSteps {
            step: -0.1,
            larger: -0.3,
            growth: 6.0,
        };
        assert!((detectable_grown(0.15, &down) - 0.18).abs() < 1e-12);
    }

    /// The stated smallest detectable θ is detected at the stated power: 2 000 noise draws
    /// (known unit noise) with θ = θ_d planted along one candidate of two, a level calibrated
    /// away; the share significant after Bonferroni is 0.8 within its sampling error (±0.03 is
    /// 3.4 standard errors), and half the θ_d is detected far less often. Two-sided and one-sided.
    #[test]
    fn the_smallest_detectable_change_is_detected_at_the_stated_power() {
        use rand::{Rng, SeedableRng};
        let n = 10;
        let level = vec![1.0; n];
        let a: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 - 4.5)).collect();
        let b: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 0.4 } else { -0.4 })
            .collect();
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        // Box-Muller: the vendored rand has no normal distribution.
        let mut gauss = move || {
            let (u, v): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen_range(0.0..1.0));
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        for one_sided in [false, true] {
            let base = problem(
                vec![0.0; n],
                vec![level.clone()],
                vec![a.clone(), b.clone()],
                vec![one_sided, false],
            );
            let theta_d = scores(&base, &[])
                .into_iter()
                .find(|s| s.index == 0)
                .unwrap()
                .detectable;
            assert!(theta_d.is_finite() && theta_d > 0.0, "{theta_d}");
            let share = |theta: f64, gauss: &mut dyn FnMut() -> f64| {
                let draws = 2000;
                let hits = (0..draws)
                    .filter(|_| {
                        let r: Vec<f64> = a.iter().map(|x| theta * x + gauss()).collect();
                        let p = problem(
                            r,
                            vec![level.clone()],
                            vec![a.clone(), b.clone()],
                            vec![one_sided, false],
                        );
                        scores(&p, &[])
                            .iter()
                            .any(|s| s.index == 0 && s.p_adjusted < PATH_ALPHA)
                    })
                    .count();
                hits as f64 / draws as f64
            };
            let at = share(theta_d, &mut gauss);
            assert!(
                (at - POWER).abs() < 0.03,
                "one-sided {one_sided}: power {at} at θ_d {theta_d}"
            );
            let half = share(0.5 * theta_d, &mut gauss);
            assert!(
                half < 0.45,
                "one-sided {one_sided}: power {half} at θ_d / 2"
            );
        }
        // No signature, nothing detectable; an estimated noise asks for more.
        assert!(detectable(0.0, ALPHA, false, f64::INFINITY, POWER).is_infinite());
        assert!(
            detectable(1.0, ALPHA, false, 8.0, POWER)
                > detectable(1.0, ALPHA, false, f64::INFINITY, POWER)
        );
    }
}
