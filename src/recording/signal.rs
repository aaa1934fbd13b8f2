//! Small robust statistics of a sampled force signal, shared by the reduction of a recorded
//! series (`recording::reduce`) and the time-series comparison (`diagnose::series`): a
//! recording's baseline and noise from its head, where the tool is engaged, and the standard
//! deviation with the integrated autocorrelation time.

/// A recording's first tenth (at least four samples): before any engagement if the file
/// starts before the cut.
pub fn head(y: &[f64]) -> &[f64] {
    &y[..(y.len() / 10).max(4).min(y.len())]
}

pub fn median(v: &[f64]) -> Option<f64> {
    let mut h = v.to_vec();
    h.sort_by(f64::total_cmp);
    h.get(h.len() / 2).copied()
}

/// A recording's baseline: the median of its head.
pub fn baseline(y: &[f64]) -> Option<f64> {
    median(head(y))
}

/// The noise of a recording's head, robustly: 1.4826 times the median absolute deviation
/// (the standard deviation of Gaussian noise; a spike or two do not move it).
pub fn head_spread(y: &[f64]) -> f64 {
    let h = head(y);
    median(h)
        .and_then(|m| median(&h.iter().map(|v| (v - m).abs()).collect::<Vec<_>>()))
        .map_or(0.0, |mad| 1.4826 * mad)
}

/// The engaged part of a recording: where its excursion from the baseline exceeds a tenth of
/// the largest and five times the head's noise (so that a noise sample before the entry is
/// not taken for it).
pub fn engaged_recording(y: &[f64]) -> Option<(usize, usize)> {
    engaged(y, baseline(y)?, 5.0 * head_spread(y))
}

/// How long a recording shows the tool engaged (s): from the first to the last sample whose
/// excursion from the baseline exceeds a tenth of the largest.
pub fn engaged_span(t: &[f64], y: &[f64]) -> Option<f64> {
    let (a, b) = engaged_recording(y)?;
    Some(t[b] - t[a])
}

/// The first and last index where |y - base| exceeds a tenth of its largest excursion and
/// `floor`.
pub fn engaged(y: &[f64], base: f64, floor: f64) -> Option<(usize, usize)> {
    let peak = y.iter().map(|v| (v - base).abs()).fold(0.0, f64::max);
    if peak <= 0.0 {
        return None;
    }
    let threshold = (0.1 * peak).max(floor);
    let on = |v: &f64| (v - base).abs() > threshold;
    Some((y.iter().position(on)?, y.iter().rposition(on)?))
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Standard deviation and integrated autocorrelation time (samples) of the samples `v`:
/// tau = 1 + 2 sum of the autocorrelations up to the smallest window M >= 5 tau(M) (Sokal's
/// automatic window: Sokal 1997, Monte Carlo methods in statistical mechanics, Sec. 3), at
/// least one. Untapered: the taper that suits the band powers biases tau low. Each lag's
/// autocovariance is summed only when the window reaches it, so white noise costs a few passes
/// over `v`, not n/2.
pub fn noise_of(v: &[f64]) -> (f64, f64) {
    let m = mean(v);
    let d: Vec<f64> = v.iter().map(|x| x - m).collect();
    let n = d.len() as f64;
    let lag = |k: usize| d.iter().zip(&d[k..]).map(|(a, b)| a * b).sum::<f64>() / n;
    if d.is_empty() {
        return (0.0, 1.0);
    }
    let c0 = lag(0);
    if c0 <= 0.0 {
        return (0.0, 1.0);
    }
    let mut tau = 1.0;
    for k in 1..=(d.len() / 2).min(d.len() - 1) {
        tau += 2.0 * lag(k) / c0;
        if k as f64 >= 5.0 * tau {
            break;
        }
    }
    (c0.sqrt(), tau.max(1.0))
}

/// The autocovariance of `v` about its mean at lags 0..=`lags` (divided by n).
pub fn autocovariance_raw(v: &[f64], lags: usize) -> Vec<f64> {
    let m = mean(v);
    let d: Vec<f64> = v.iter().map(|x| x - m).collect();
    let n = d.len() as f64;
    (0..=lags.min(d.len().saturating_sub(1)))
        .map(|k| d.iter().zip(&d[k..]).map(|(a, b)| a * b).sum::<f64>() / n)
        .collect()
}
