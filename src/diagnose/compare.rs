//! Compare and locate: standardised residuals of simulated against measured observables, the
//! noise they are measured against (stated, from replicates, or from the scatter about the
//! trend along a condition), tests for an offset and for a trend along the condition per
//! observable, Benjamini-Hochberg control of the false discovery rate over everything looked at,
//! and the located mismatch in a sentence.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use std::collections::BTreeMap;

/// Where an observable's noise level came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseSource {
    /// The recording set's stated standard uncertainty.
    Stated,
    /// The scatter of cuts at the same condition.
    Replicates,
    /// The scatter of the measurements about a smooth trend along the condition.
    TrendScatter,
    /// None of these: no stated uncertainty, no replicates, fewer than four cuts. Nothing can
    /// be said about whether the misfit is more than noise.
    Unknown,
}

/// One cut's observable: simulated beside measured, at a condition value (the axis along which
/// the set is compared: a depth of cut, or a measured observable when the condition is unknown).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pair {
    pub cut: String,
    pub observable: String,
    pub condition: f64,
    pub simulated: f64,
    pub measured: f64,
    /// Stated standard uncertainty of the measurement, if the set has one.
    pub stated_sigma: Option<f64>,
    /// The cut's known conditions as text: cuts are replicates where these and the condition
    /// agree (a set at two speeds and three depths, compared along the depth, has no
    /// replicates unless a speed and depth were cut twice). Empty: the condition alone.
    #[serde(default)]
    pub group: String,
}

/// One test in the family: an observable's offset or trend, or one cut's residual.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Test {
    pub observable: String,
    /// "offset", "trend" or "cut NAME".
    pub what: String,
    pub z: f64,
    pub p: f64,
    /// Benjamini-Hochberg adjusted p-value over the whole family.
    pub q: f64,
    pub significant: bool,
}

/// An observable's residuals.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObservableSummary {
    pub observable: String,
    pub noise: f64,
    pub noise_source: NoiseSource,
    /// Mean of (simulated - measured) / noise.
    pub mean_z: f64,
    /// Mean of (simulated - measured) / measured.
    pub mean_relative: f64,
    pub cuts: usize,
    /// Cuts whose own residual is significant, and the condition range they span.
    pub flagged: Vec<String>,
    pub flagged_range: Option<(f64, f64)>,
    pub offset_significant: bool,
    pub trend_significant: bool,
}

/// The answer: tests, per-observable summaries and a sentence.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Located {
    pub false_discovery_rate: f64,
    pub tests: Vec<Test>,
    pub observables: Vec<ObservableSummary>,
    pub sentence: String,
}

/// Benjamini-Hochberg adjusted p-values (Benjamini & Hochberg 1995, J. R. Stat. Soc. B 57, 289).
pub fn benjamini_hochberg(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut q = vec![1.0; m];
    let mut running = 1.0f64;
    for (rank, &i) in order.iter().enumerate().rev() {
        running = running.min(p[i] * m as f64 / (rank + 1) as f64);
        q[i] = running.min(1.0);
    }
    q
}

/// Two-sided p-value of a standardised residual whose noise level was estimated with `dof`
/// degrees of freedom (Student's t; the normal for a stated uncertainty, dof = infinity).
fn two_sided(z: f64, dof: f64) -> f64 {
    if !z.is_finite() {
        return 1.0;
    }
    let tail = if dof.is_finite() && dof >= 1.0 {
        StudentsT::new(0.0, 1.0, dof).map_or(f64::NAN, |t| 1.0 - t.cdf(z.abs()))
    } else {
        1.0 - Normal::standard().cdf(z.abs())
    };
    2.0 * tail
}

/// The scatter of `y` about a smooth trend in `x`: the residual standard deviation of a
/// straight line through each point's two nearest neighbours in x (the point left out),
/// scaled for the prediction's own variance (a line through two points at the ends of the
/// point's neighbourhood predicts with variance sigma^2 (1 + 1/2) on average).
pub fn trend_scatter(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len();
    if n < 4 {
        return None;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut ss = 0.0;
    let mut k = 0;
    for w in 1..n - 1 {
        let (a, i, b) = (order[w - 1], order[w], order[w + 1]);
        let dx = x[b] - x[a];
        let pred = if dx.abs() > 0.0 {
            y[a] + (y[b] - y[a]) * (x[i] - x[a]) / dx
        } else {
            0.5 * (y[a] + y[b])
        };
        ss += (y[i] - pred).powi(2);
        k += 1;
    }
    Some((ss / k as f64 / 1.5).sqrt())
}

/// Replicate scatter: the pooled standard deviation of groups of cuts at the same condition
/// (within 1e-9 relative), if at least one group has two or more.
pub fn replicate_scatter(x: &[f64], y: &[f64]) -> Option<f64> {
    replicate_scatter_dof(x, &vec![""; x.len()], y).map(|(s, _)| s)
}

/// Whether two condition values are one (within 1e-9 relative): with the same known
/// conditions, their cuts are replicates.
pub fn same_condition(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

/// The replicate scatter and its degrees of freedom; cuts are replicates where their condition
/// `x` and their `group` (the cut's known conditions) agree.
fn replicate_scatter_dof(x: &[f64], group: &[&str], y: &[f64]) -> Option<(f64, usize)> {
    let mut groups: Vec<(f64, &str, Vec<f64>)> = Vec::new();
    for ((&xi, &gi), &yi) in x.iter().zip(group).zip(y) {
        match groups
            .iter_mut()
            .find(|(g, k, _)| *k == gi && same_condition(*g, xi))
        {
            Some((_, _, v)) => v.push(yi),
            None => groups.push((xi, gi, vec![yi])),
        }
    }
    let (mut ss, mut dof) = (0.0, 0usize);
    for (_, _, v) in &groups {
        if v.len() >= 2 {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            ss += v.iter().map(|y| (y - m).powi(2)).sum::<f64>();
            dof += v.len() - 1;
        }
    }
    (dof > 0).then(|| ((ss / dof as f64).sqrt(), dof))
}

/// The unit a comparison's axis is shown in and its factor from SI: a depth of cut in µm, a
/// measured force (a set compared along its cutting force) in N, anything else as it is.
pub fn axis_unit(axis: &str) -> (&'static str, f64) {
    if axis.contains("depth") {
        ("µm", 1e6)
    } else if axis.contains("force") {
        ("N", 1.0)
    } else {
        ("", 1.0)
    }
}

/// [`locate`] along `axis` (a condition or a measured observable, by its name), the pairs'
/// conditions (SI) shown in the axis's unit ([`axis_unit`]).
pub fn locate_along(pairs: &[Pair], fdr: f64, axis: &str) -> Located {
    locate_along_with(pairs, &[], fdr, axis).0
}

/// [`locate_with`] along `axis` in its unit, as [`locate_along`].
pub fn locate_along_with(
    pairs: &[Pair],
    extra: &[f64],
    fdr: f64,
    axis: &str,
) -> (Located, Vec<bool>) {
    let (unit, scale) = axis_unit(axis);
    let scaled: Vec<Pair> = pairs
        .iter()
        .cloned()
        .map(|mut p| {
            p.condition *= scale;
            p
        })
        .collect();
    locate_with(&scaled, extra, fdr, axis, unit)
}

/// Compare and locate over every observable in `pairs`, at false discovery rate `fdr`.
/// The noise of an observable is its stated uncertainty where every cut has one, else the
/// replicate scatter, else the scatter about the trend along the condition.
pub fn locate(pairs: &[Pair], fdr: f64, condition_name: &str, unit: &str) -> Located {
    locate_with(pairs, &[], fdr, condition_name, unit).0
}

/// [`locate`] with `extra` p-values (e.g. the time series' windows and bands,
/// `series::p_values`) in the same false-discovery family; also returns whether each extra
/// test is significant.
pub fn locate_with(
    pairs: &[Pair],
    extra: &[f64],
    fdr: f64,
    condition_name: &str,
    unit: &str,
) -> (Located, Vec<bool>) {
    let mut by_obs: BTreeMap<&str, Vec<&Pair>> = BTreeMap::new();
    for p in pairs {
        by_obs.entry(&p.observable).or_default().push(p);
    }
    let mut tests = Vec::new();
    let mut noises = BTreeMap::new();
    for (obs, ps) in &by_obs {
        let x: Vec<f64> = ps.iter().map(|p| p.condition).collect();
        let y: Vec<f64> = ps.iter().map(|p| p.measured).collect();
        let (noise, source, dof) = if ps.iter().all(|p| p.stated_sigma.is_some()) {
            let s = ps
                .iter()
                .map(|p| p.stated_sigma.unwrap().powi(2))
                .sum::<f64>()
                / ps.len() as f64;
            (s.sqrt(), NoiseSource::Stated, f64::INFINITY)
        } else if let Some((s, dof)) = replicate_scatter_dof(
            &x,
            &ps.iter().map(|p| p.group.as_str()).collect::<Vec<_>>(),
            &y,
        ) {
            (s, NoiseSource::Replicates, dof as f64)
        } else if let Some(s) = trend_scatter(&x, &y) {
            // n - 2 residuals about the trend, correlated by their shared neighbours.
            (s, NoiseSource::TrendScatter, (ps.len() as f64 - 2.0) / 1.5)
        } else {
            (f64::NAN, NoiseSource::Unknown, 1.0)
        };
        noises.insert(obs.to_string(), (noise, source));
        let sigma = |p: &Pair| {
            p.stated_sigma
                .filter(|_| source == NoiseSource::Stated)
                .unwrap_or(noise)
        };
        let z: Vec<f64> = ps
            .iter()
            .map(|p| (p.simulated - p.measured) / sigma(p))
            .collect();
        let n = z.len() as f64;
        // Offset: the mean standardised residual, N(0, 1/n) under no mismatch.
        let mean_z = z.iter().sum::<f64>() / n;
        tests.push((
            obs.to_string(),
            "offset".to_string(),
            mean_z * n.sqrt(),
            dof,
        ));
        // Trend: the correlation of the residuals with the condition (Fisher: z ~ atanh(r) sqrt(n - 3)).
        if z.len() >= 4 {
            let mx = x.iter().sum::<f64>() / n;
            let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
            for (xi, zi) in x.iter().zip(&z) {
                sxy += (xi - mx) * (zi - mean_z);
                sxx += (xi - mx).powi(2);
                syy += (zi - mean_z).powi(2);
            }
            if sxx > 0.0 && syy > 0.0 {
                let r = (sxy / (sxx * syy).sqrt()).clamp(-0.999999, 0.999999);
                tests.push((
                    obs.to_string(),
                    "trend".to_string(),
                    r.atanh() * (n - 3.0).sqrt(),
                    f64::INFINITY,
                ));
            }
        }
        for (p, zi) in ps.iter().zip(&z) {
            tests.push((obs.to_string(), format!("cut {}", p.cut), *zi, dof));
        }
    }
    let mut p: Vec<f64> = tests.iter().map(|t| two_sided(t.2, t.3)).collect();
    p.extend_from_slice(extra);
    let mut q = benjamini_hochberg(&p);
    let extra_flags: Vec<bool> = q.split_off(tests.len()).iter().map(|&q| q <= fdr).collect();
    p.truncate(tests.len());
    let tests: Vec<Test> = tests
        .into_iter()
        .zip(p.iter().zip(&q))
        .map(|((observable, what, z, _), (&p, &q))| Test {
            observable,
            what,
            z,
            p,
            q,
            significant: q <= fdr && z.is_finite(),
        })
        .collect();
    let mut observables = Vec::new();
    let mut parts = Vec::new();
    for (obs, ps) in &by_obs {
        let (noise, noise_source) = noises[*obs];
        let of = |what: &str| {
            tests
                .iter()
                .find(|t| t.observable == *obs && t.what == what)
        };
        let flagged: Vec<&Pair> = ps
            .iter()
            .copied()
            .filter(|p| of(&format!("cut {}", p.cut)).is_some_and(|t| t.significant))
            .collect();
        let range = flagged.iter().fold(None, |r: Option<(f64, f64)>, p| {
            Some(r.map_or((p.condition, p.condition), |(a, b)| {
                (a.min(p.condition), b.max(p.condition))
            }))
        });
        let mean_z = of("offset").map_or(f64::NAN, |t| t.z / (ps.len() as f64).sqrt());
        let mean_relative = ps
            .iter()
            .map(|p| (p.simulated - p.measured) / p.measured)
            .sum::<f64>()
            / ps.len() as f64;
        let s = ObservableSummary {
            observable: obs.to_string(),
            noise,
            noise_source,
            mean_z,
            mean_relative,
            cuts: ps.len(),
            flagged: flagged.iter().map(|p| p.cut.clone()).collect(),
            flagged_range: range,
            offset_significant: of("offset").is_some_and(|t| t.significant),
            trend_significant: of("trend").is_some_and(|t| t.significant),
        };
        parts.push(describe(&s, condition_name, unit));
        observables.push(s);
    }
    (
        Located {
            false_discovery_rate: fdr,
            tests,
            observables,
            sentence: if parts.is_empty() {
                "No reduced observable was compared.".to_string()
            } else {
                parts.join("; ") + "."
            },
        },
        extra_flags,
    )
}

fn describe(s: &ObservableSummary, condition: &str, unit: &str) -> String {
    if s.noise_source == NoiseSource::Unknown {
        return format!(
            "{} is simulated {:+.0} % against measured, but the set gives no noise level to \
             judge that by (no stated uncertainty, no replicates, {} cut(s): a trend scatter \
             needs four); state the uncertainty in the manifest",
            s.observable,
            100.0 * s.mean_relative,
            s.cuts
        );
    }
    let pattern = s.offset_significant || s.trend_significant;
    if !pattern && s.flagged.len() <= 1 {
        let outlier = s.flagged.first().map_or(String::new(), |c| {
            format!(" apart from one outlying cut, {c}")
        });
        return format!(
            "{} is within the noise{outlier} ({} cuts, mean residual {:+.1} sigma)",
            s.observable, s.cuts, s.mean_z
        );
    }
    let dir = if s.mean_z > 0.0 { "higher" } else { "lower" };
    let mut t = format!(
        "{} is simulated {dir} than measured by {:.0} % ({:+.1} sigma on average)",
        s.observable,
        100.0 * s.mean_relative.abs(),
        s.mean_z
    );
    if let Some((a, b)) = s.flagged_range {
        t += &format!(
            ", at {} of {} cuts, {condition} {:.3}-{:.3} {unit}",
            s.flagged.len(),
            s.cuts,
            a,
            b
        );
    }
    if s.trend_significant {
        t += &format!(", growing along {condition}");
    }
    t
}

/// A cut's known conditions and labels as text, for [`Pair::group`].
pub fn conditions_key(c: &crate::recording::set::Cut) -> String {
    format!("{:?} {:?}", c.conditions, c.labels)
}

/// A cut's value of `axis`: a numeric condition, or else a measured observable.
fn axis_value(c: &crate::recording::set::Cut, axis: &str) -> Option<f64> {
    c.conditions
        .get(axis)
        .copied()
        .or_else(|| c.observables.get(axis).map(|m| m.value))
}

/// Pairs of simulated and measured observables. Without `along`, cuts are matched by id (the
/// simulated set made at the measured cuts' conditions). With `along` (a condition, or a
/// measured observable when a condition is unknown, e.g. forces against residual depth as seed
/// 001's Fig. 13), each simulated observable is interpolated linearly in the axis at each
/// measured cut's axis value; cuts outside the simulated range are left out and counted.
pub fn pairs_between(
    measured: &crate::recording::set::RecordingSet,
    simulated: &crate::recording::set::RecordingSet,
    along: Option<&str>,
) -> Result<(Vec<Pair>, usize), String> {
    let mut out = Vec::new();
    let mut outside = 0;
    let names: Vec<String> = measured
        .cuts
        .iter()
        .flat_map(|c| c.observables.keys().cloned())
        .filter(|k| Some(k.as_str()) != along)
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let shared: Vec<&String> = names
        .iter()
        .filter(|n| {
            simulated
                .cuts
                .iter()
                .any(|c| c.observables.contains_key(*n))
        })
        .collect();
    if shared.is_empty() {
        return Err(format!(
            "the simulated set {} has none of the measured observables ({})",
            simulated.path.display(),
            names.join(", ")
        ));
    }
    for m in &measured.cuts {
        for obs in &shared {
            let Some(meas) = m.observables.get(*obs) else {
                continue;
            };
            let (sim, x) = match along {
                None => {
                    let Some(s) = simulated.cuts.iter().find(|c| c.id == m.id) else {
                        return Err(format!(
                            "cut `{}` of {} has no simulated cut of that id in {} (or compare --along a condition)",
                            m.id,
                            measured.path.display(),
                            simulated.path.display()
                        ));
                    };
                    let Some(v) = s.observables.get(*obs) else {
                        continue;
                    };
                    (
                        v.value,
                        m.conditions.values().next().copied().unwrap_or(0.0),
                    )
                }
                Some(axis) => {
                    let Some(x) = axis_value(m, axis) else {
                        return Err(format!(
                            "cut `{}` of {} has no condition or observable `{axis}` to compare along",
                            m.id,
                            measured.path.display()
                        ));
                    };
                    let mut pts: Vec<(f64, f64)> = simulated
                        .cuts
                        .iter()
                        .filter_map(|c| {
                            Some((axis_value(c, axis)?, c.observables.get(*obs)?.value))
                        })
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    if pts.len() < 2 || x < pts[0].0 || x > pts[pts.len() - 1].0 {
                        outside += 1;
                        continue;
                    }
                    let k = pts.windows(2).position(|w| x <= w[1].0).unwrap_or(0);
                    let (a, b) = (pts[k], pts[k + 1]);
                    let w = if b.0 > a.0 {
                        (x - a.0) / (b.0 - a.0)
                    } else {
                        0.5
                    };
                    (a.1 + w * (b.1 - a.1), x)
                }
            };
            out.push(Pair {
                cut: m.id.clone(),
                observable: obs.to_string(),
                condition: x,
                simulated: sim,
                measured: meas.value,
                stated_sigma: meas.sigma,
                group: conditions_key(m),
            });
        }
    }
    Ok((out, outside))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic normal-ish noise (sum of uniforms from a linear congruential sequence).
    fn noise(seed: &mut u64) -> f64 {
        let mut s = 0.0;
        for _ in 0..12 {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s += (*seed >> 11) as f64 / (1u64 << 53) as f64;
        }
        s - 6.0
    }

    fn set(planted: impl Fn(f64) -> f64, seed: u64) -> Vec<Pair> {
        let mut s = seed;
        let mut out = Vec::new();
        for i in 0..20 {
            let d = 0.2 + 0.1 * i as f64;
            let truth_fn = 0.3 * d;
            let truth_fc = 0.1 * d;
            out.push(Pair {
                cut: format!("{i}"),
                observable: "peak_normal_force".into(),
                condition: d,
                simulated: truth_fn + planted(d),
                measured: truth_fn + 0.01 * noise(&mut s),
                stated_sigma: None,
                group: String::new(),
            });
            out.push(Pair {
                cut: format!("{i}"),
                observable: "peak_cutting_force".into(),
                condition: d,
                simulated: truth_fc,
                measured: truth_fc + 0.01 * noise(&mut s),
                stated_sigma: None,
                group: String::new(),
            });
        }
        out
    }

    /// Two speeds at each depth, each cut twice, compared along the depth: the replicates are
    /// the cuts of one speed and depth, not every cut at a depth (which would count the speed's
    /// effect as noise).
    #[test]
    fn replicates_are_cuts_of_every_same_condition_not_of_the_axis_alone() {
        let mut pairs = Vec::new();
        for (k, (speed, depth)) in [(3.0, 2.0), (9.0, 2.0), (3.0, 4.0), (9.0, 4.0)]
            .iter()
            .enumerate()
        {
            for r in 0..2 {
                let f = depth * (1.0 + 0.1 * speed) + if r == 0 { 0.01 } else { -0.01 };
                pairs.push(Pair {
                    cut: format!("{k}-{r}"),
                    observable: "mean_cutting_force".into(),
                    condition: *depth,
                    simulated: f,
                    measured: f,
                    stated_sigma: None,
                    group: format!("v = {speed}"),
                });
            }
        }
        let l = locate(&pairs, 0.05, "depth of cut", "µm");
        let o = &l.observables[0];
        assert_eq!(o.noise_source, NoiseSource::Replicates);
        // Each pair differs by 0.02: the pooled sd is 0.02/sqrt 2.
        assert!((o.noise - 0.02 / 2f64.sqrt()).abs() < 1e-12, "{}", o.noise);
    }

    #[test]
    fn without_any_noise_level_nothing_is_called_within_the_noise() {
        let pairs: Vec<Pair> = [(1.5e-6, 300e6, 650e6), (2e-6, 240e6, 530e6)]
            .iter()
            .enumerate()
            .map(|(k, &(d, sim, meas))| Pair {
                cut: format!("c{k}"),
                observable: "specific_cutting_force".into(),
                condition: d,
                simulated: sim,
                measured: meas,
                stated_sigma: None,
                group: String::new(),
            })
            .collect();
        let l = locate(&pairs, 0.05, "depth_of_cut", "m");
        assert_eq!(l.observables[0].noise_source, NoiseSource::Unknown);
        assert!(!l.sentence.contains("within the noise"), "{}", l.sentence);
        assert!(l.sentence.contains("no noise level"), "{}", l.sentence);
        assert!(l.tests.iter().all(|t| !t.significant));
    }

    /// Located along a measured force (`--along peak_cutting_force`), the sentence names the
    /// axis and its unit, N (it said "condition 0.059-0.400 ," in Table 1's diagnosis); along
    /// the depth of cut the range is in µm.
    #[test]
    fn the_located_range_names_its_axis_and_unit() {
        let along = |axis: &str, scale: f64| {
            let mut pairs = set(|_| 0.08, 3);
            for p in &mut pairs {
                p.condition /= scale;
            }
            locate_along(&pairs, 0.05, axis).sentence
        };
        let s = along("peak_cutting_force", 1.0);
        assert!(
            s.contains("cuts, peak_cutting_force ") && s.contains(" N"),
            "{s}"
        );
        assert!(
            s.contains("growing along peak_cutting_force") || !s.contains("growing"),
            "{s}"
        );
        let s = along("depth of cut", 1e6);
        assert!(
            s.contains("cuts, depth of cut ") && s.contains(" µm"),
            "{s}"
        );
    }

    #[test]
    fn benjamini_hochberg_matches_the_hand_computation() {
        // Sorted 0.01, 0.03, 0.04, 0.5: p m / rank = 0.04, 0.06, 0.0533, 0.5, then the running
        // minimum from the top.
        let q = benjamini_hochberg(&[0.01, 0.04, 0.03, 0.5]);
        let want = [0.04, 0.04 * 4.0 / 3.0, 0.04 * 4.0 / 3.0, 0.5];
        for (a, b) in q.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{q:?}");
        }
    }

    /// Only noise: on 40 noise draws, a false alarm (any test significant at a false discovery
    /// rate of 5 %, which under no mismatch at all is a family-wise rate of 5 %) in at most 4, and
    /// the noise read from the trend scatter within 30 % of the planted 0.01.
    #[test]
    fn noise_alone_is_within_the_noise() {
        let mut alarms = 0;
        for seed in 1..=40 {
            let l = locate(&set(|_| 0.0, seed), 0.05, "depth", "um");
            if l.tests.iter().any(|t| t.significant) {
                alarms += 1;
            } else {
                assert!(
                    l.sentence.contains("peak_normal_force is within the noise"),
                    "{}",
                    l.sentence
                );
            }
            let s = &l.observables[0];
            assert_eq!(s.noise_source, NoiseSource::TrendScatter);
            assert!(
                s.noise > 0.005 && s.noise < 0.016,
                "seed {seed}: noise {}",
                s.noise
            );
        }
        assert!(alarms <= 4, "{alarms} false alarms in 40 noise-only sets");
    }

    /// An offset of 8 noise levels planted in the normal force at the high conditions only
    /// (depth > 1.5): located there (at most one flagged cut outside it), in that observable,
    /// and the cutting force stays within the noise.
    #[test]
    fn a_planted_offset_at_high_conditions_is_located_where_it_was_planted() {
        for seed in 1..=5 {
            let l = locate(
                &set(|d| if d > 1.5 { 0.08 } else { 0.0 }, seed),
                0.05,
                "depth",
                "um",
            );
            let f = l
                .observables
                .iter()
                .find(|o| o.observable == "peak_normal_force")
                .unwrap();
            let c = l
                .observables
                .iter()
                .find(|o| o.observable == "peak_cutting_force")
                .unwrap();
            let planted = |cut: &String| 0.2 + 0.1 * cut.parse::<f64>().unwrap() > 1.5;
            let inside = f.flagged.iter().filter(|c| planted(c)).count();
            assert!(inside >= 5, "seed {seed}: {}", l.sentence);
            assert!(f.flagged.len() - inside <= 1, "seed {seed}: {}", l.sentence);
            assert!(
                f.trend_significant || f.offset_significant,
                "{}",
                l.sentence
            );
            // BH's threshold relaxes with the true discoveries: one noise cut may be flagged.
            assert!(c.flagged.len() <= 1 && !c.offset_significant && !c.trend_significant);
            assert!(
                l.sentence
                    .contains("peak_cutting_force is within the noise"),
                "{}",
                l.sentence
            );
            assert!(
                l.sentence.contains("peak_normal_force is simulated higher"),
                "{}",
                l.sentence
            );
        }
    }

    #[test]
    fn stated_and_replicate_noise_are_used_when_there() {
        let mut ps = set(|_| 0.0, 3);
        for p in ps.iter_mut() {
            p.stated_sigma = Some(0.01);
        }
        let l = locate(&ps, 0.05, "depth", "um");
        assert!(l
            .observables
            .iter()
            .all(|o| o.noise_source == NoiseSource::Stated));
        let x = [1.0, 1.0, 2.0, 2.0];
        let y = [0.0, 2.0, 5.0, 7.0];
        assert!((replicate_scatter(&x, &y).unwrap() - 2.0f64.sqrt()).abs() < 1e-12);
    }
}
