//! A recorded force series reduced to the value the set's chain reports of a cut, the way a
//! laboratory reduces a dynamometer file: the tare (zero) and the amplifier's drift from the
//! quiet parts before and after the cut, the steady part of the engagement, its mean (or the
//! peak), and the mean's standard error from the data.
//!
//! - Entry and exit: where the excursion from the file's head passes a tenth of the largest and
//!   five times the head's noise, and the exit where it last stands out as far from the file's
//!   tail (a drift between the two is not the cut), both on means of a few time constants'
//!   samples so that one noisy sample does not move them.
//! - Baseline: the mean of the quiet part before entry, less three of the chain's time
//!   constants (at least `MIN_QUIET` samples). With a quiet part after exit as well, the
//!   baseline is the straight line through the two parts' means at their mean times: a charge
//!   amplifier's drift is close to linear over one file, and this is how it is taken out
//!   (e.g. Kistler's guidance on drift compensation by a baseline before and after). Without
//!   a quiet part before entry the file is taken as already tared (said in the notes).
//! - Window: the cut's own `steady = [start, end]` (the file's time) where the manifest marks
//!   one; else by the chain's reduction, in time from the detected entry: `steady-mean` from
//!   `after` (at least three chain time constants) after entry to as long before exit,
//!   `mean` over [start, end], `peak` over the engagement.
//! - Standard error of the mean: the larger of the integrated-autocorrelation estimate
//!   sqrt(s^2 tau / n) (Sokal 1997) and the batch-means estimate over `BATCHES` consecutive
//!   batches (Flegal & Jones 2010, Ann. Stat. 38, 1034: slow wander inside the window that the
//!   autocorrelation window misses shows in the batches' spread), combined with the
//!   baseline's own error at the window's middle. A peak's uncertainty is the noise of one
//!   sample (the quiet part's standard deviation) with the baseline's.
//!
//! This is the within-cut error only. Cut-to-cut scatter (runout, material, the process's own
//! variation) shows only in replicate cuts, so a derived value of a cut that has a replicate in
//! its set states no uncertainty and the comparison takes the replicates' scatter
//! (`diagnose::compare`).

use super::chain::{MeasurementChain, Reduction};
use super::signal::{baseline, head_spread, mean, noise_of};

/// Fewest samples a quiet part needs to give a baseline of its own.
pub const MIN_QUIET: usize = 64;

/// Batches of the batch-means standard error.
pub const BATCHES: usize = 8;

/// How the baseline was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BaselineKind {
    /// A straight line through the quiet parts before entry and after exit (tare and drift).
    BeforeAndAfter,
    /// The quiet part before entry (tare only).
    Before,
    /// None: no quiet part before entry; the file is taken as tared.
    None,
}

/// One channel of one cut, reduced.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeriesReduced {
    /// The reduced value (N, swarf's sign convention).
    pub value: f64,
    /// Its standard error from the series (N).
    pub sigma: f64,
    /// The window the value was taken over (s, the file's time).
    pub window: (f64, f64),
    pub baseline: BaselineKind,
    /// The baseline's drift over the file (N/s; 0 with one quiet part or none).
    pub drift: f64,
    /// Samples in the window, and their integrated autocorrelation time (samples).
    pub samples: usize,
    pub correlation_time: f64,
}

/// The entry and the exit: the start of the first and the end of the last run of `k` samples
/// whose mean stands out from the file's head (for the entry) or tail (for the exit) by a tenth
/// of the largest excursion and five times the noise of such a mean there, so that neither an
/// amplifier's drift between head and tail nor one noisy sample is taken for the cut. Where the
/// tail is more than half the largest excursion from the head, the file ends in the cut: the
/// exit is its last sample.
fn entry_and_exit(y: &[f64], k: usize) -> Option<(usize, usize)> {
    let head = baseline(y)?;
    let peak = y.iter().map(|v| (v - head).abs()).fold(0.0, f64::max);
    if peak <= 0.0 {
        return None;
    }
    let tail: Vec<f64> = y.iter().rev().copied().collect();
    let end = baseline(&tail)?;
    let k = k.clamp(1, y.len());
    // The mean of each run of k samples, by its first sample.
    let mut runs = Vec::with_capacity(y.len() + 1 - k);
    let mut sum: f64 = y[..k].iter().sum();
    for i in 0..=y.len() - k {
        runs.push(sum / k as f64);
        if i + k < y.len() {
            sum += y[i + k] - y[i];
        }
    }
    let beyond = |level: f64, spread: f64| {
        let threshold = (0.1 * peak).max(5.0 * spread / (k as f64).sqrt());
        move |m: &f64| (m - level).abs() > threshold
    };
    let sample = |level: f64| move |v: &f64| (v - level).abs() > 0.1 * peak;
    let first = runs.iter().position(beyond(head, head_spread(y)))?;
    let entry = first + y[first..].iter().position(sample(head))?;
    if (end - head).abs() > 0.5 * peak {
        return Some((entry, y.len() - 1));
    }
    let last = runs
        .iter()
        .rposition(beyond(end, head_spread(&tail)))
        .map(|i| i + k - 1)?;
    let exit = y[..=last]
        .iter()
        .rposition(sample(end))
        .filter(|&x| x >= entry)?;
    Some((entry, exit))
}

/// The reduced value of the recorded channel `(t, y)` (s, N) under `chain`'s reduction, over
/// `steady` (s, the file's time) where the cut marks its steady part.
pub fn reduce_series(
    t: &[f64],
    y: &[f64],
    chain: &MeasurementChain,
    steady: Option<[f64; 2]>,
) -> Result<SeriesReduced, String> {
    if t.len() != y.len() || t.len() < 32 {
        return Err(format!(
            "a series needs at least 32 samples to reduce (has {})",
            t.len().min(y.len())
        ));
    }
    let tc = chain.time_constant();
    let fs = chain.sampling_rate;
    let guard = (3.0 * tc * fs).ceil() as usize;
    let engaged = entry_and_exit(y, guard.max(8));
    // The quiet parts.
    let before = engaged
        .map(|(a, _)| a.saturating_sub(guard))
        .filter(|&n| n >= MIN_QUIET)
        .map(|n| 0..n);
    let after = engaged
        .map(|(_, b)| (b + guard + 1).min(y.len()))
        .filter(|&s| y.len() - s >= MIN_QUIET)
        .map(|s| s..y.len());
    // A quiet part's mean time, mean, the variance of its mean and its noise's sd, the noise
    // taken about the part's own straight line (the drift across it is not noise).
    let part = |r: &std::ops::Range<usize>| {
        let (tp, v) = (&t[r.clone()], &y[r.clone()]);
        let (mt, mv) = (mean(tp), mean(v));
        let sxx: f64 = tp.iter().map(|x| (x - mt).powi(2)).sum();
        let sxy: f64 = tp.iter().zip(v).map(|(x, y)| (x - mt) * (y - mv)).sum();
        let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
        let d: Vec<f64> = tp
            .iter()
            .zip(v)
            .map(|(x, y)| y - mv - slope * (x - mt))
            .collect();
        let (s, tau) = noise_of(&d);
        (mt, mv, s * s * tau / v.len() as f64, s)
    };
    let pre = before.as_ref().map(part);
    let post = after.as_ref().map(part);
    // The two quiet parts' (mean time, mean value, variance of the mean, sd), where both are.
    let line = match (pre, post) {
        (Some(p0), Some(p1)) if p1.0 > p0.0 => Some((p0, p1)),
        _ => None,
    };
    let kind = match (line, pre) {
        (Some(_), _) => BaselineKind::BeforeAndAfter,
        (None, Some(_)) => BaselineKind::Before,
        _ => BaselineKind::None,
    };
    // The baseline at time x and its variance.
    let base = |x: f64| -> (f64, f64) {
        match (line, pre) {
            (Some((p0, p1)), _) => {
                let w = (x - p0.0) / (p1.0 - p0.0);
                (
                    p0.1 + w * (p1.1 - p0.1),
                    (1.0 - w).powi(2) * p0.2 + w * w * p1.2,
                )
            }
            (None, Some(p0)) => (p0.1, p0.2),
            _ => (0.0, 0.0),
        }
    };
    let drift = line.map_or(0.0, |(p0, p1)| (p1.1 - p0.1) / (p1.0 - p0.0));
    let quiet_sd = pre.map(|p| p.3);
    // The window.
    let (w0, w1) = match (steady, chain.reduction) {
        (Some([a, b]), _) => (a, b),
        (None, reduction) => {
            let (a, b) = engaged.ok_or(
                "the series shows no engagement (no excursion above a tenth of its largest and \
                 five times the noise of its head): mark the steady part with \
                 `steady = [start, end]` in the cut's series",
            )?;
            let (entry, exit) = (t[a], t[b]);
            match reduction {
                Reduction::SteadyMean { after } => {
                    let settle = after.max(3.0 * tc);
                    (entry + settle, exit - settle)
                }
                Reduction::Mean { start, end } => (entry + start, entry + end),
                Reduction::Peak => (entry, exit),
            }
        }
    };
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= w0 && t[i] <= w1).collect();
    if idx.len() < 2 * BATCHES {
        return Err(format!(
            "the reduction's window [{w0:.6}, {w1:.6}] s holds {} samples (at least {} needed) \
             of a series over [{:.6}, {:.6}] s",
            idx.len(),
            2 * BATCHES,
            t[0],
            t[t.len() - 1]
        ));
    }
    let r: Vec<f64> = idx.iter().map(|&i| y[i] - base(t[i]).0).collect();
    let mid = 0.5 * (t[idx[0]] + t[idx[idx.len() - 1]]);
    let base_var = base(mid).1;
    let (s, tau) = noise_of(&r);
    let (value, sigma) = if chain.reduction == Reduction::Peak {
        let (k, peak) =
            r.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |m, (k, v)| if *v > m.1 { (k, *v) } else { m },
            );
        let one = quiet_sd.unwrap_or(0.0);
        (peak, (one * one + base(t[idx[k]]).1).sqrt())
    } else {
        let n = r.len();
        let m = mean(&r);
        let per = n / BATCHES;
        let batch_means: Vec<f64> = (0..BATCHES)
            .map(|b| mean(&r[b * per..(b + 1) * per]))
            .collect();
        let bm = mean(&batch_means);
        let batch_var = batch_means.iter().map(|x| (x - bm).powi(2)).sum::<f64>()
            / ((BATCHES - 1) * BATCHES) as f64;
        let acf_var = s * s * tau / n as f64;
        (m, (acf_var.max(batch_var) + base_var).sqrt())
    };
    Ok(SeriesReduced {
        value,
        sigma,
        window: (t[idx[0]], t[idx[idx.len() - 1]]),
        baseline: kind,
        drift,
        samples: idx.len(),
        correlation_time: tau,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::chain::{FilterKind, LowPass, MeasurementChain};

    /// A reproducible standard normal sample (Box-Muller on a 64-bit LCG).
    fn normal(state: &mut u64) -> f64 {
        let mut u = || {
            *state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn chain(reduction: Reduction) -> MeasurementChain {
        MeasurementChain {
            dynamometer: None,
            amplifier: Some(LowPass {
                kind: FilterKind::Butterworth,
                order: 2,
                cutoff: 2000.0,
            }),
            sampling_rate: 50_000.0,
            reduction,
        }
    }

    /// A lab file: 40 ms quiet, a 100 ms cut at `force` N rising over 1 ms, 40 ms quiet; a
    /// tare `offset`, a drift of `drift` N/s over the file, white noise of `noise` N.
    fn file(force: f64, offset: f64, drift: f64, noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let fs = 50_000.0;
        let n = (0.18 * fs) as usize;
        let mut s = seed;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let y = t
            .iter()
            .map(|&x| {
                let on = ((x - 0.04) / 1e-3).clamp(0.0, 1.0) * ((0.14 - x) / 1e-3).clamp(0.0, 1.0);
                force * on + offset + drift * x + noise * normal(&mut s)
            })
            .collect();
        (t, y)
    }

    #[test]
    fn a_drifting_tared_file_gives_its_steady_force_within_its_error() {
        let c = chain(Reduction::SteadyMean { after: 0.005 });
        // 2 N steady, a 0.3 N tare, drift 1.5 N/s (0.27 N over the file), 0.05 N noise.
        let mut z = Vec::new();
        for seed in 1..=20 {
            let (t, y) = file(2.0, 0.3, 1.5, 0.05, seed);
            let r = reduce_series(&t, &y, &c, None).unwrap();
            assert_eq!(r.baseline, BaselineKind::BeforeAndAfter);
            assert!((r.drift - 1.5).abs() < 0.2, "drift {}", r.drift);
            assert!(r.window.0 > 0.044 && r.window.1 < 0.14, "{:?}", r.window);
            z.push((r.value - 2.0) / r.sigma);
        }
        // Standardised errors of 20 files: mean near 0, spread near 1 (not 10 times off).
        let m = z.iter().sum::<f64>() / 20.0;
        let sd = (z.iter().map(|v| (v - m).powi(2)).sum::<f64>() / 19.0).sqrt();
        assert!(m.abs() < 0.8, "mean z {m}");
        assert!(
            sd > 0.5 && sd < 2.0,
            "sd of z {sd}: the stated error is wrong"
        );
        // Without the drift correction the value would be 0.135 N (the drift at mid-cut
        // less the tare's) off: many standard errors.
        let (t, y) = file(2.0, 0.3, 1.5, 0.05, 99);
        let r = reduce_series(&t, &y, &c, None).unwrap();
        assert!(0.135 / r.sigma > 10.0, "sigma {}", r.sigma);
    }

    #[test]
    fn slow_wander_inside_the_window_widens_the_error() {
        let c = chain(Reduction::SteadyMean { after: 0.005 });
        let (t, mut y) = file(2.0, 0.0, 0.0, 0.02, 7);
        let plain = reduce_series(&t, &y, &c, None).unwrap();
        // A 20 Hz wander of 0.1 N over the cut only: the batch means see it.
        for (x, v) in t.iter().zip(y.iter_mut()) {
            if *x > 0.041 && *x < 0.139 {
                *v += 0.1 * (std::f64::consts::TAU * 20.0 * x).sin();
            }
        }
        let wander = reduce_series(&t, &y, &c, None).unwrap();
        assert!(
            wander.sigma > 3.0 * plain.sigma,
            "{} against {}",
            wander.sigma,
            plain.sigma
        );
    }

    #[test]
    fn a_marked_window_a_mean_window_and_a_peak() {
        let (t, y) = file(2.0, 0.1, 0.0, 0.01, 3);
        let marked = reduce_series(
            &t,
            &y,
            &chain(Reduction::SteadyMean { after: 0.0 }),
            Some([0.06, 0.08]),
        )
        .unwrap();
        assert!((marked.window.0 - 0.06).abs() < 1e-4 && (marked.window.1 - 0.08).abs() < 1e-4);
        assert!((marked.value - 2.0).abs() < 0.01, "{}", marked.value);
        let windowed = reduce_series(
            &t,
            &y,
            &chain(Reduction::Mean {
                start: 0.01,
                end: 0.02,
            }),
            None,
        )
        .unwrap();
        assert!(
            (windowed.window.0 - 0.05).abs() < 2e-4,
            "{:?}",
            windowed.window
        );
        assert!((windowed.value - 2.0).abs() < 0.01);
        let peak = reduce_series(&t, &y, &chain(Reduction::Peak), None).unwrap();
        assert!(peak.value > 2.0 && peak.value < 2.06, "{}", peak.value);
        assert!((peak.sigma - 0.01).abs() < 0.003, "{}", peak.sigma);
    }

    #[test]
    fn a_file_without_quiet_parts_or_engagement_says_so() {
        let c = chain(Reduction::SteadyMean { after: 0.0 });
        // All engaged from the first sample: no quiet part, taken as tared.
        let t: Vec<f64> = (0..5000).map(|i| i as f64 / 50_000.0).collect();
        let flat: Vec<f64> = t.iter().map(|_| 1.0).collect();
        let e = reduce_series(&t, &flat, &c, None).unwrap_err();
        assert!(e.contains("steady = [start, end]"), "{e}");
        let r = reduce_series(&t, &flat, &c, Some([0.01, 0.09])).unwrap();
        assert_eq!(r.baseline, BaselineKind::None);
        assert_eq!(r.value, 1.0);
        let e = reduce_series(&t, &flat, &c, Some([0.5, 0.6])).unwrap_err();
        assert!(e.contains("holds 0 samples"), "{e}");
    }
}
