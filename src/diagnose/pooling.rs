//! Replicate cuts share one simulated value. Cuts made again at the same known conditions are
//! compared with one run (or one mean of runs), so the simulation's scatter and the
//! discretisation's error are the same in each of their residuals; only the measurement's noise
//! (and the recorded cut's own chaotic scatter) is their own. Weighed as independent rows, n
//! replicates count that shared error n times over, and a difference the runs' own scatter
//! explains reads as √n times as significant.
//!
//! A group's residuals have the compound-symmetric covariance σ_i² δ_ij + c² (σ_i a cut's own
//! noise, c the shared part). Where every column is the same on the rows of a group (they are
//! the same runs), generalised least squares and its score tests reduce to the group's
//! inverse-variance weighted mean, of variance 1/Σ σ_i⁻² + c² (Searle, Casella & McCulloch
//! 1992, *Variance Components*, ch. 3; Aitken 1935 for generalised least squares). Each row
//! keeps its cut for the reports and the held-out split: it carries the group's mean over
//! √n_g times the mean's standard deviation, so that a sum of squares over the rows of a group
//! is the mean's term once. The independent values are the groups, not the rows.

use nalgebra::DVector;

/// How the rows of a comparison pool into groups of replicates.
#[derive(Debug, Clone)]
pub struct Pooling {
    /// Per row: its group.
    group: Vec<usize>,
    /// Per row: its weight in its group's mean (the weights of a group sum to 1).
    weight: Vec<f64>,
    /// Per row: √n_g times the standard deviation of its group's mean.
    scale: Vec<f64>,
    /// Per group: its rows.
    count: Vec<usize>,
}

/// What makes rows replicates: the same observable, the same known conditions (a cut's
/// conditions and labels as text) and the same condition value, by the rule the replicate
/// scatter uses (`compare::same_condition`).
#[derive(Debug, Clone, PartialEq)]
pub struct Member<'a> {
    pub observable: &'a str,
    pub conditions: &'a str,
    pub condition: f64,
}

impl<'a> Member<'a> {
    fn same(&self, o: &Member) -> bool {
        self.observable == o.observable
            && self.conditions == o.conditions
            && super::compare::same_condition(self.condition, o.condition)
    }
}

impl Pooling {
    /// Rows `members`, each with its own noise `own` and the noise `shared` with its replicates
    /// (standard deviations). `fallback` is a row's σ as the comparison has it (its noises in
    /// quadrature, or a floor where they are zero): a row without replicates keeps it, and a
    /// group whose pooled σ is zero or undefined scales by it.
    pub fn new(members: &[Member], own: &[f64], shared: &[f64], fallback: &[f64]) -> Pooling {
        let n = members.len();
        let mut group = vec![0; n];
        let mut first: Vec<usize> = Vec::new();
        for i in 0..n {
            match first.iter().position(|&f| members[f].same(&members[i])) {
                Some(g) => group[i] = g,
                None => {
                    group[i] = first.len();
                    first.push(i);
                }
            }
        }
        let mut count = vec![0; first.len()];
        for &g in &group {
            count[g] += 1;
        }
        let mut weight = vec![0.0; n];
        let mut scale = vec![0.0; n];
        for g in 0..first.len() {
            let rows: Vec<usize> = (0..n).filter(|&i| group[i] == g).collect();
            let m = rows.len() as f64;
            let all_positive = rows.iter().all(|&i| own[i] > 0.0 && own[i].is_finite());
            // The weighted mean's own variance: 1/Σ σ_i⁻² (equal weights where a σ is 0).
            let (w, own_var): (Vec<f64>, f64) = if all_positive {
                let inv: Vec<f64> = rows.iter().map(|&i| own[i].powi(-2)).collect();
                let s: f64 = inv.iter().sum();
                (inv.iter().map(|x| x / s).collect(), 1.0 / s)
            } else {
                let v = rows.iter().map(|&i| own[i] * own[i]).sum::<f64>() / m;
                (vec![1.0 / m; rows.len()], v / m)
            };
            let c2 = rows.iter().map(|&i| shared[i] * shared[i]).sum::<f64>() / m;
            let sd = (own_var + c2).sqrt();
            for (k, &i) in rows.iter().enumerate() {
                weight[i] = w[k];
                // A cut without replicates keeps its row's σ as it was (to the last bit, so
                // that a fit's θ, and the cached runs named by it, are those of before).
                scale[i] = if rows.len() > 1 && sd.is_finite() && sd > 0.0 {
                    m.sqrt() * sd
                } else {
                    m.sqrt() * fallback[i]
                };
            }
        }
        Pooling {
            group,
            weight,
            scale,
            count,
        }
    }

    /// The rows.
    pub fn len(&self) -> usize {
        self.group.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.group.is_empty()
    }

    /// The independent values: the groups.
    pub fn values(&self) -> usize {
        self.count.len()
    }

    /// The independent values among `rows` (the groups they touch).
    pub fn values_in(&self, rows: &[usize]) -> usize {
        let mut g: Vec<usize> = rows.iter().map(|&i| self.group[i]).collect();
        g.sort_unstable();
        g.dedup();
        g.len()
    }

    /// The rows `pick` selects and the groups among them (a pooled variance's degrees of
    /// freedom are their difference).
    pub fn rows_and_values(&self, pick: impl Fn(usize) -> bool) -> (usize, usize) {
        let rows: Vec<usize> = (0..self.len()).filter(|&i| pick(i)).collect();
        (rows.len(), self.values_in(&rows))
    }

    /// Row i's scale: what its standardised value is divided by.
    pub fn scale(&self, i: usize) -> f64 {
        self.scale[i]
    }

    /// A raw vector over the rows (a residual) standardised: each row its group's weighted
    /// mean over the row's scale.
    pub fn standardised(&self, raw: impl Fn(usize) -> f64) -> DVector<f64> {
        self.standardised_per(raw, 1.0)
    }

    /// [`Self::standardised`] per `unit` of a parameter (a column's change over its step).
    pub fn standardised_per(&self, raw: impl Fn(usize) -> f64, unit: f64) -> DVector<f64> {
        let mut mean = vec![0.0; self.count.len()];
        for i in 0..self.len() {
            mean[self.group[i]] += self.weight[i] * raw(i);
        }
        DVector::from_fn(self.len(), |i, _| {
            mean[self.group[i]] / (unit * self.scale[i])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(obs: &str, cond: f64) -> Member<'_> {
        Member {
            observable: obs,
            conditions: "",
            condition: cond,
        }
    }

    /// Three replicates of noise σ sharing an error c: their pooled χ² is the mean's, (ē)² /
    /// (σ²/3 + c²), once; one cut alone is its own row as before.
    #[test]
    fn replicates_count_their_shared_error_once() {
        let m = [
            member("f", 1.0),
            member("f", 1.0),
            member("f", 1.0),
            member("f", 2.0),
            member("g", 1.0),
        ];
        let own = [0.3, 0.3, 0.3, 0.3, 0.3];
        let shared = [0.4, 0.4, 0.4, 0.4, 0.4];
        let p = Pooling::new(&m, &own, &shared, &[0.5; 5]);
        assert_eq!(p.values(), 3);
        assert_eq!(p.values_in(&[0, 1, 4]), 2);
        let e = [1.0, 1.3, 0.7, 2.0, -1.0];
        let r = p.standardised(|i| e[i]);
        let chi2_group = r.iter().take(3).map(|x| x * x).sum::<f64>();
        let want = 1.0 / (0.09 / 3.0 + 0.16);
        assert!((chi2_group - want).abs() < 1e-12, "{chi2_group} {want}");
        // A lone cut: its residual over σ = √(own² + shared²).
        assert!((r[3] - 2.0 / 0.5).abs() < 1e-12);
        assert!((r[4] + 1.0 / 0.5).abs() < 1e-12);
        // Counted as independent rows, the same group would have weighed 3 / (0.09 + 0.16)
        // = 12: pooled it weighs 1 / 0.19 = 5.3.
        assert!(chi2_group < 3.0 * 1.0 / 0.25);
    }

    /// Unequal noises weigh the mean by their inverses: a precise replicate dominates.
    #[test]
    fn a_precise_replicate_weighs_more() {
        let m = [member("f", 1.0), member("f", 1.0)];
        let p = Pooling::new(&m, &[0.1, 1.0], &[0.0, 0.0], &[1.0; 2]);
        let r = p.standardised(|i| [1.0, 5.0][i]);
        let mean = (1.0 / 0.01 + 5.0 / 1.0) / (1.0 / 0.01 + 1.0);
        let sd = (1.0 / (1.0 / 0.01 + 1.0f64)).sqrt();
        assert!((r[0] - mean / (2f64.sqrt() * sd)).abs() < 1e-12);
        assert!((r[0] - r[1]).abs() < 1e-15);
    }

    #[test]
    fn without_replicates_nothing_changes() {
        let m = [member("f", 1.0), member("f", 2.0)];
        let own = [0.3, 0.4];
        let shared = [0.4, 0.3];
        let p = Pooling::new(&m, &own, &shared, &[0.5; 2]);
        let a = p.standardised(|i| [1.0, -2.0][i]);
        assert!((a[0] - 1.0 / 0.5).abs() < 1e-12 && (a[1] + 2.0 / 0.5).abs() < 1e-12);
        assert_eq!(p.values(), 2);
        assert_eq!(p.rows_and_values(|_| true), (2, 2));
    }
}
