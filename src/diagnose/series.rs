//! Time series compared: a recorded force history against the simulated one (both as the
//! measurement chain records them), aligned in time and sign, with standardised residuals per
//! time window of the engagement and per frequency band.
//!
//! - Alignment: the simulated history is resampled onto the recording's sample times (zero
//!   outside it: the tool is out of the cut); its entry (first sample above a tenth of the peak)
//!   is put on the recording's, then the shift is refined to the largest cross-correlation over
//!   the entry (a force level that differs later does not move it) within a quarter of the
//!   engagement either side (parabolic interpolation between samples).
//!   A recording whose best correlation is negative has the opposite sign: it is flipped and
//!   the comparison says so (a wrong `sign` in the manifest is the usual cause).
//! - Noise: from the recording's quiet part before entry (less three of the chain's time
//!   constants): sigma and the integrated autocorrelation time (Sokal's automatic window: a
//!   filter's correlated noise counts as fewer independent samples), and from its
//!   Bartlett-tapered autocovariance (Blackman & Tukey 1958) the noise power in each band;
//!   without a quiet part, the first differences (median absolute difference / (0.6745
//!   sqrt 2), white noise assumed). Which was used is reported. The longer the quiet part, the
//!   better: a lab file holds tens of milliseconds before the cut.
//! - Windows: the engagement (entry to exit) in `WINDOWS` equal parts, and the parts before
//!   entry and after exit: z = mean residual / sqrt(sigma^2 tau / n + (s_w sigma_shift)^2),
//!   two-sided normal p; the second term is the alignment's own uncertainty (sigma_shift from
//!   the least-squares covariance of shift, gain and offset over the entry, s_w the window's
//!   mean slope of the simulated history).
//! - Bands: octaves from two cycles over the engagement to a quarter of the sampling rate. The
//!   residual less each engagement window's mean (the windows test the level) passes through a
//!   band filter (fourth-order Butterworth high- and low-pass at the octave's edges, the
//!   `biquad` crate's sections); the ratio of its mean power to the noise's is chi-square over
//!   its degrees of freedom 2 B T (B the band's width, T the engagement after the filter's
//!   start-up) under noise alone, one-sided p; the noise's power in the band is the sum over
//!   lags of its autocovariance times the filter's impulse-response autocorrelation.

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

pub use crate::recording::signal::engaged_span;
use crate::recording::signal::{autocovariance_raw, engaged, engaged_recording, mean, noise_of};

/// Equal windows the engagement is split into.
pub const WINDOWS: usize = 5;

/// Fewest quiet samples (before entry) that give a noise level of their own.
const MIN_QUIET: usize = 64;

/// Where the noise level of a time series came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SeriesNoise {
    /// The recording's quiet part before the tool enters.
    QuietPart,
    /// The recording's first differences (no quiet part; white noise assumed).
    Differences,
}

/// The residual (recorded - simulated) over one time window.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowResidual {
    /// "before entry", "engagement k/5" or "after exit".
    pub name: String,
    /// Start and end (s, the recording's time).
    pub start: f64,
    pub end: f64,
    /// Mean residual (N) and its share of the window's mean recorded force.
    pub mean: f64,
    pub relative: f64,
    pub z: f64,
    pub p: f64,
}

/// The residual's power in one frequency band against the noise's.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandResidual {
    /// Band edges (Hz).
    pub low: f64,
    pub high: f64,
    /// Residual power over noise power in the band (about 1 under noise alone).
    pub ratio: f64,
    pub dof: f64,
    pub p: f64,
}

/// One cut's channel compared.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeriesComparison {
    pub cut: String,
    pub quantity: String,
    /// Time added to the simulated history to align it (s), and its standard uncertainty.
    pub shift: f64,
    pub shift_sigma: f64,
    /// The recording had the simulated history's opposite sign and was flipped.
    pub sign_flipped: bool,
    /// Correlation of the aligned histories over the engagement (-).
    pub correlation: f64,
    /// Noise standard deviation (N), its source and integrated autocorrelation time (samples).
    pub noise: f64,
    pub noise_source: SeriesNoise,
    pub correlation_time: f64,
    /// The recording's entry and exit (s).
    pub entry: f64,
    pub exit: f64,
    pub windows: Vec<WindowResidual>,
    pub bands: Vec<BandResidual>,
    /// (time s, recorded N with the sign compared, simulated N aligned), at most
    /// `TRACE_POINTS` of them, for plots.
    #[serde(skip)]
    pub traces: Vec<[f64; 3]>,
}

/// Most points kept of the aligned histories for plotting.
pub const TRACE_POINTS: usize = 2000;

/// Linear interpolation of `(t, y)` at `x`, zero outside the history.
fn sample_at(t: &[f64], y: &[f64], x: f64) -> f64 {
    if t.is_empty() || x < t[0] || x > t[t.len() - 1] {
        return 0.0;
    }
    let k = t.partition_point(|&ti| ti <= x).clamp(1, t.len() - 1);
    let (t0, t1) = (t[k - 1], t[k]);
    let w = if t1 > t0 { (x - t0) / (t1 - t0) } else { 0.0 };
    y[k - 1] + w * (y[k] - y[k - 1])
}

/// The (lag, correlation) of largest |correlation|.
fn strongest(lags: &[(i64, f64)]) -> (i64, f64) {
    *lags
        .iter()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .expect("at least one lag")
}

/// The autocovariance of `v` about its mean at lags 0..=`lags`, Bartlett-tapered (the
/// Blackman-Tukey estimate's lag window: it keeps the implied spectrum non-negative).
fn autocovariance(v: &[f64], lags: usize) -> Vec<f64> {
    autocovariance_raw(v, lags)
        .into_iter()
        .enumerate()
        .map(|(k, c)| c * (1.0 - k as f64 / (lags as f64 + 1.0)))
        .collect()
}

/// The octave [low, high] as a fourth-order Butterworth high-pass at `low` followed by a
/// fourth-order Butterworth low-pass at `high` (the `biquad` crate's sections): steep enough
/// that a tone an octave outside carries a few per cent of its power into the band.
fn band_filter(fs: f64, low: f64, high: f64) -> Option<Vec<DirectForm2Transposed<f64>>> {
    let (qs, _) = crate::recording::chain::butterworth_sections(4);
    let mut stages = Vec::new();
    for (kind, f) in [(Type::HighPass, low), (Type::LowPass, high)] {
        for &q in &qs {
            let c = Coefficients::<f64>::from_params(kind, fs.hz(), f.hz(), q).ok()?;
            stages.push(DirectForm2Transposed::<f64>::new(c));
        }
    }
    Some(stages)
}

/// Mean power of `v` through the band's filter, after `settle` samples of start-up.
fn band_power(v: &[f64], fs: f64, (low, high): (f64, f64), settle: usize) -> Option<f64> {
    let mut f = band_filter(fs, low, high)?;
    let out: Vec<f64> = v
        .iter()
        .map(|&x| f.iter_mut().fold(x, |y, s| s.run(y)))
        .collect();
    let tail = out.get(settle..).filter(|t| t.len() >= 8)?;
    Some(tail.iter().map(|x| x * x).sum::<f64>() / tail.len() as f64)
}

/// Power of noise with autocovariance `c` (lags 0..) through the band's filter: the sum over
/// lags of c(k) times the filter's impulse-response autocorrelation (white noise: c(0) times
/// the sum of the squared impulse response).
fn noise_band_power(c: &[f64], fs: f64, (low, high): (f64, f64)) -> Option<f64> {
    let mut f = band_filter(fs, low, high)?;
    let n = (40.0 * fs / low).min(1e6) as usize;
    let h: Vec<f64> = (0..n)
        .map(|i| {
            f.iter_mut()
                .fold(if i == 0 { 1.0 } else { 0.0 }, |y, s| s.run(y))
        })
        .collect();
    let r = |k: usize| {
        h.iter()
            .zip(&h[k.min(h.len())..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
    };
    Some(
        c.iter()
            .enumerate()
            .map(|(k, ck)| if k == 0 { ck * r(0) } else { 2.0 * ck * r(k) })
            .sum(),
    )
}

/// Compare one recorded channel `(rec_t, rec_y)` with the simulated `(sim_t, sim_y)`, both as
/// the chain records them, sampled at `fs` (Hz) for the recording. `chain_time` (s) is the
/// chain's slowest time constant (the guard before entry).
pub fn compare_series(
    cut: &str,
    quantity: &str,
    (rec_t, rec_y): (&[f64], &[f64]),
    (sim_t, sim_y): (&[f64], &[f64]),
    fs: f64,
    chain_time: f64,
) -> Result<SeriesComparison, String> {
    let at = format!("cut `{cut}`, {quantity}");
    if rec_t.len() < 32 || rec_t.len() != rec_y.len() {
        return Err(format!(
            "{at}: the recording needs at least 32 samples of time and force (has {} and {})",
            rec_t.len(),
            rec_y.len()
        ));
    }
    if sim_t.len() < 2 || sim_t.len() != sim_y.len() {
        return Err(format!("{at}: the simulated history has too few points"));
    }
    let dt = 1.0 / fs;
    // The simulated history's entry onto the recording's.
    let (e_rec, x_rec) = engaged_recording(rec_y)
        .ok_or_else(|| format!("{at}: the recording is flat: no engagement to compare"))?;
    let (e_sim, _) = engaged(sim_y, 0.0, 0.0)
        .ok_or_else(|| format!("{at}: the simulated history is all zero"))?;
    let guess = rec_t[e_rec] - sim_t[e_sim];
    let engaged_span = (rec_t[x_rec] - rec_t[e_rec]).max(dt);
    // The simulated history shifted by `shift`, on the recording's sample times `times`.
    let sim_on = |shift: f64, times: &[f64]| -> Vec<f64> {
        times
            .iter()
            .map(|&t| sample_at(sim_t, sim_y, t - shift))
            .collect()
    };
    let corr = |a: &[f64], b: &[f64]| -> f64 {
        let (ma, mb) = (mean(a), mean(b));
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (x, y) in a.iter().zip(b) {
            sab += (x - ma) * (y - mb);
            saa += (x - ma) * (x - ma);
            sbb += (y - mb) * (y - mb);
        }
        if saa > 0.0 && sbb > 0.0 {
            sab / (saa * sbb).sqrt()
        } else {
            0.0
        }
    };
    // Cross-correlation over the entry (from a tenth of the engagement before it to a fifth
    // after: a force level that differs later must not move the alignment) at lags within a
    // quarter of the engagement of the entry guess.
    let reach = ((0.25 * engaged_span / dt).ceil() as i64).clamp(1, 2000);
    let step = ((reach as f64 / 200.0).ceil() as i64).max(1);
    let span_n = x_rec + 1 - e_rec;
    let (ea, eb) = (
        e_rec.saturating_sub(span_n / 10),
        (e_rec + span_n / 5).min(rec_y.len() - 1),
    );
    let score = |lag: i64| {
        corr(
            &rec_y[ea..=eb],
            &sim_on(guess + lag as f64 * dt, &rec_t[ea..=eb]),
        )
    };
    let mut lags: Vec<(i64, f64)> = (-reach..=reach)
        .step_by(step as usize)
        .map(|l| (l, score(l)))
        .collect();
    let (coarse, _) = strongest(&lags);
    if step > 1 {
        lags = (coarse - step..=coarse + step)
            .map(|l| (l, score(l)))
            .collect();
    }
    let (best, c_best) = strongest(&lags);
    let sign_flipped = c_best < 0.0;
    let sign = if sign_flipped { -1.0 } else { 1.0 };
    let (cm, cp) = (score(best - 1) * sign, score(best + 1) * sign);
    let c0 = c_best * sign;
    let curv = cm - 2.0 * c0 + cp;
    let frac = if curv < 0.0 {
        (0.5 * (cm - cp) / curv).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let shift = guess + (best as f64 + frac) * dt;
    let sim = sim_on(shift, rec_t);
    let rec: Vec<f64> = rec_y.iter().map(|v| sign * v).collect();
    let residual: Vec<f64> = rec.iter().zip(&sim).map(|(r, s)| r - s).collect();
    let (entry, exit) = (e_rec, x_rec);

    // Noise.
    let guard = (3.0 * chain_time / dt).ceil() as usize;
    let quiet_end = entry.saturating_sub(guard);
    let (cov, noise, tau, noise_source) = if quiet_end >= MIN_QUIET {
        let q = &rec[..quiet_end];
        let (noise, tau) = noise_of(q);
        (
            autocovariance(q, quiet_end / 4),
            noise,
            tau,
            SeriesNoise::QuietPart,
        )
    } else {
        let mut d: Vec<f64> = rec.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        d.sort_by(f64::total_cmp);
        let s = d[d.len() / 2] / (0.6745 * std::f64::consts::SQRT_2);
        (vec![s * s], s, 1.0, SeriesNoise::Differences)
    };
    if noise.is_nan() || noise <= 0.0 {
        return Err(format!(
            "{at}: the recording has no noise to judge by (a quiet part of identical samples): \
             is it a simulated or a rounded file?"
        ));
    }
    // The shift is itself estimated from noisy data: maximising the correlation over the entry
    // is least squares in shift, gain and offset there, so its variance is the (shift, shift)
    // element of sigma^2 tau (J^T J)^-1 with J's columns the slope, the simulated history and
    // one over the entry window; a shift error d moves a window's mean residual by its mean
    // slope times d.
    let slope: Vec<f64> = (0..sim.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(sim.len() - 1));
            (sim[b] - sim[a]) / ((b - a).max(1) as f64 * dt)
        })
        .collect();
    let shift_sigma = {
        let mut jtj = nalgebra::Matrix3::<f64>::zeros();
        for i in ea..=eb {
            let j = nalgebra::Vector3::new(slope[i], sim[i], 1.0);
            jtj += j * j.transpose();
        }
        jtj.try_inverse().map_or(0.0, |inv| {
            (noise * noise * tau * inv[(0, 0)]).max(0.0).sqrt()
        })
    };
    let normal = Normal::new(0.0, 1.0).expect("standard normal");
    let mut windows = Vec::new();
    let mut push_window = |name: String, a: usize, b: usize| {
        if b <= a + 8 {
            return;
        }
        let r = &residual[a..b];
        let m = mean(r);
        let level = mean(&rec[a..b]);
        let from_shift = mean(&slope[a..b]) * shift_sigma;
        let z = m / (noise * noise * tau / r.len() as f64 + from_shift * from_shift).sqrt();
        windows.push(WindowResidual {
            name,
            start: rec_t[a],
            end: rec_t[b - 1],
            mean: m,
            relative: if level.abs() > 0.0 {
                m / level.abs()
            } else {
                f64::NAN
            },
            z,
            p: 2.0 * (1.0 - normal.cdf(z.abs())),
        });
    };
    push_window("before entry".into(), 0, quiet_end);
    let span = exit + 1 - entry;
    for k in 0..WINDOWS {
        let a = entry + k * span / WINDOWS;
        let b = entry + (k + 1) * span / WINDOWS;
        push_window(format!("engagement {}/{WINDOWS}", k + 1), a, b);
    }
    let after = (exit + 1 + guard).min(rec.len());
    push_window("after exit".into(), after, rec.len());

    // Bands, over the engagement, of the residual less each window's mean: the windows test
    // the level, the bands what fluctuates within them (a chatter, a resonance).
    let eng: Vec<f64> = {
        let mut r = residual[entry..=exit].to_vec();
        let n = r.len();
        for k in 0..WINDOWS {
            let (a, b) = (k * n / WINDOWS, (k + 1) * n / WINDOWS);
            let m = mean(&r[a..b]);
            r[a..b].iter_mut().for_each(|v| *v -= m);
        }
        r
    };
    let eng = &eng[..];
    let t_eng = eng.len() as f64 * dt;
    let mut bands = Vec::new();
    let mut low = 2.0 / t_eng;
    while 2.0 * low <= 0.25 * fs {
        let band = (low, 2.0 * low);
        let settle = ((3.0 * fs / low).ceil() as usize).min(eng.len() / 2);
        let p_res = band_power(eng, fs, band, settle);
        let p_noise = noise_band_power(&cov, fs, band);
        if let (Some(pr), Some(pn)) = (p_res, p_noise) {
            if pn > 0.0 {
                let dof = (2.0 * low * (eng.len() - settle) as f64 * dt).max(2.0);
                let ratio = pr / pn;
                let chi = ChiSquared::new(dof).expect("positive degrees of freedom");
                bands.push(BandResidual {
                    low,
                    high: band.1,
                    ratio,
                    dof,
                    p: 1.0 - chi.cdf(ratio * dof),
                });
            }
        }
        low = band.1;
    }
    Ok(SeriesComparison {
        cut: cut.to_string(),
        quantity: quantity.to_string(),
        shift,
        shift_sigma,
        sign_flipped,
        correlation: corr(&rec[entry..=exit], &sim[entry..=exit]),
        noise,
        noise_source,
        correlation_time: tau,
        entry: rec_t[entry],
        exit: rec_t[exit],
        windows,
        bands,
        traces: {
            let every = rec.len().div_ceil(TRACE_POINTS).max(1);
            (0..rec.len())
                .step_by(every)
                .map(|i| [rec_t[i], rec[i], sim[i]])
                .collect()
        },
    })
}

/// The flags of comparison `k` among the family flags of all (in [`p_values`] order).
pub fn flags_of<'a>(all: &[SeriesComparison], flags: &'a [bool], k: usize) -> &'a [bool] {
    let start: usize = all[..k]
        .iter()
        .map(|s| s.windows.len() + s.bands.len())
        .sum();
    let n = all[k].windows.len() + all[k].bands.len();
    &flags[start.min(flags.len())..(start + n).min(flags.len())]
}

/// Comparisons of the same cuts' series in two sets (matched by cut id and quantity): the
/// simulated set's series are taken as the chain records them. `fs` and `chain_time` are the
/// measured set's sampling rate and chain time constant. Failures come back as notes.
pub fn between_sets(
    measured: &crate::recording::set::RecordingSet,
    simulated: &crate::recording::set::RecordingSet,
) -> (Vec<SeriesComparison>, Vec<String>) {
    let chain = &measured.manifest.chain;
    let (mut out, mut notes) = (Vec::new(), Vec::new());
    for cut in &measured.cuts {
        let Some((t, channels)) = &cut.series else {
            continue;
        };
        let Some((st, sc)) = simulated
            .cuts
            .iter()
            .find(|c| c.id == cut.id)
            .and_then(|c| c.series.as_ref())
        else {
            notes.push(format!(
                "cut `{}`: the simulated set has no time series of it; its series not compared",
                cut.id
            ));
            continue;
        };
        for (quantity, y) in channels {
            let Some(sy) = sc.get(quantity) else {
                notes.push(format!(
                    "cut `{}`: the simulated set's series has no {quantity}",
                    cut.id
                ));
                continue;
            };
            match compare_series(
                &cut.id,
                quantity,
                (t, y),
                (st, sy),
                chain.sampling_rate,
                chain.time_constant(),
            ) {
                Ok(c) => out.push(c),
                Err(e) => notes.push(format!("time series not compared: {e}")),
            }
        }
    }
    (out, notes)
}

/// Every window's and band's p-value in one family, in order: each comparison's windows, then
/// its bands (for Benjamini-Hochberg beside the reduced observables' tests).
pub fn p_values(c: &[SeriesComparison]) -> Vec<f64> {
    c.iter()
        .flat_map(|s| {
            s.windows
                .iter()
                .map(|w| w.p)
                .chain(s.bands.iter().map(|b| b.p))
        })
        .collect()
}

/// A sentence on one comparison, given which of its windows and bands were significant after
/// the false-discovery control (`flags` in the order of [`p_values`] for this comparison).
pub fn describe(s: &SeriesComparison, flags: &[bool]) -> String {
    let (wf, bf) = flags.split_at(s.windows.len().min(flags.len()));
    let mut parts = Vec::new();
    if s.sign_flipped {
        parts.push("the recording's sign is the opposite of the simulation's (flipped to compare: check the channel's sign in the manifest)".to_string());
    }
    let hot: Vec<&WindowResidual> = s
        .windows
        .iter()
        .zip(wf)
        .filter(|(_, f)| **f)
        .map(|(w, _)| w)
        .collect();
    for w in &hot {
        parts.push(format!(
            "{} ({:.3}-{:.3} ms): recorded {} than simulated by {:.3e} N ({:+.0} %, {:+.1} sigma)",
            w.name,
            w.start * 1e3,
            w.end * 1e3,
            if w.mean > 0.0 { "higher" } else { "lower" },
            w.mean.abs(),
            100.0 * w.relative,
            w.z
        ));
    }
    for (b, _) in s.bands.iter().zip(bf).filter(|(_, f)| **f) {
        parts.push(format!(
            "{:.3e}-{:.3e} Hz: the residual carries {:.1} times the noise's power",
            b.low, b.high, b.ratio
        ));
    }
    if parts.is_empty() {
        format!(
            "cut `{}`, {}: the time series agree within the noise (noise {:.2e} N from the {}, shift {:+.3e} s)",
            s.cut,
            s.quantity,
            s.noise,
            match s.noise_source {
                SeriesNoise::QuietPart => "quiet part before entry",
                SeriesNoise::Differences => "first differences",
            },
            s.shift
        )
    } else {
        format!("cut `{}`, {}: {}", s.cut, s.quantity, parts.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::chain::{LowPass, MeasurementChain, Reduction};
    use rand::{rngs::StdRng, Rng, SeedableRng};

    const FS: f64 = 100e3;

    fn chain() -> MeasurementChain {
        MeasurementChain {
            dynamometer: None,
            amplifier: Some(LowPass {
                kind: crate::recording::chain::FilterKind::Butterworth,
                order: 2,
                cutoff: 5e3,
            }),
            sampling_rate: FS,
            reduction: Reduction::Peak,
        }
    }

    /// A 4 ms engagement starting at `start` (s) in a 10 ms record: a half-sine of 1 N with a
    /// steady part, through the chain; `extra(t)` added before the chain.
    fn history(start: f64, extra: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let n = 2000;
        let (t, f): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| {
                let t = 10e-3 * i as f64 / (n - 1) as f64;
                let u = t - start;
                let f = if (0.0..4e-3).contains(&u) {
                    (std::f64::consts::PI * u / 4e-3).sin().min(0.8) / 0.8
                } else {
                    0.0
                };
                (t, f + extra(t))
            })
            .unzip();
        chain().record(&t, &f).unwrap()
    }

    /// A standard normal deviate (Box-Muller; the generator's own is the answer-key side's).
    fn normal(rng: &mut StdRng) -> f64 {
        let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
        let u2: f64 = rng.gen();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn noisy(y: &[f64], sigma: f64, seed: u64) -> Vec<f64> {
        let mut rng = StdRng::seed_from_u64(seed);
        y.iter().map(|v| v + sigma * normal(&mut rng)).collect()
    }

    /// A normal-force comparison at the test chain.
    fn compared(cut: &str, rec: (&[f64], &[f64]), sim: (&[f64], &[f64])) -> SeriesComparison {
        compare_series(cut, "normal_force", rec, sim, FS, chain().time_constant()).unwrap()
    }

    fn family_flags(c: &SeriesComparison) -> Vec<bool> {
        let q = crate::diagnose::compare::benjamini_hochberg(&p_values(std::slice::from_ref(c)));
        q.iter().map(|&q| q <= 0.05).collect()
    }

    /// The simulated history against a recording of the same engagement with `extra` added
    /// before the chain and white noise of 0.01 N after it: the comparison and its flags.
    fn against(
        cut: &str,
        extra: impl Fn(f64) -> f64,
        seed: u64,
        flip: bool,
    ) -> (SeriesComparison, Vec<bool>) {
        let (ts, ys) = history(2.5e-3, |_| 0.0);
        let (tr, yr) = history(2.5e-3, extra);
        let sign = if flip { -1.0 } else { 1.0 };
        let yr: Vec<f64> = noisy(&yr, 0.01, seed).iter().map(|v| sign * v).collect();
        let c = compared(cut, (&tr, &yr), (&ts, &ys));
        let flags = family_flags(&c);
        (c, flags)
    }

    #[test]
    fn the_same_history_shifted_and_noisy_agrees_within_the_noise_at_the_right_shift() {
        let (ts, ys) = history(1e-3, |_| 0.0);
        let (tr, yr) = history(3.2e-3, |_| 0.0);
        let yr = noisy(&yr, 0.01, 1);
        // Simulated at 1 ms, recorded at 3.2 ms: the simulated history moves 2.2 ms later.
        let c = compared("c1", (&tr, &yr), (&ts, &ys));
        assert!((c.shift - 2.2e-3).abs() < 2.0 / FS, "shift {}", c.shift);
        assert!(!c.sign_flipped);
        assert_eq!(c.noise_source, SeriesNoise::QuietPart);
        assert!((c.noise - 0.01).abs() < 0.002, "noise {}", c.noise);
        assert!(c.correlation > 0.99, "{}", c.correlation);
        let flags = family_flags(&c);
        assert!(flags.iter().all(|f| !f), "{}", describe(&c, &flags));
        assert!(describe(&c, &flags).contains("within the noise"));
    }

    /// Noise of 4 % of the peak: a tenth of the peak is only 2.5 noise levels, so a dozen quiet
    /// samples before the entry pass it; the entry must still be the engagement's, not the
    /// first noise spike's (a lab recording's common case).
    #[test]
    fn a_noisy_quiet_part_does_not_move_the_entry() {
        let (ts, ys) = history(1e-3, |_| 0.0);
        let (tr, yr) = history(3.2e-3, |_| 0.0);
        let yr = noisy(&yr, 0.04, 3);
        let spikes = yr[..600].iter().filter(|v| v.abs() > 0.1).count();
        assert!(
            spikes >= 3,
            "the test needs noise over a tenth of the peak ({spikes})"
        );
        let c = compared("c1", (&tr, &yr), (&ts, &ys));
        assert!((c.shift - 2.2e-3).abs() < 3e-5, "shift {} s", c.shift);
        assert!(c.correlation > 0.95, "{}", c.correlation);
        let flags = family_flags(&c);
        assert!(flags.iter().all(|f| !f), "{}", describe(&c, &flags));
    }

    /// Noise before the amplifier (correlated by its filter) and after it (white): over 20
    /// noise-only recordings, at a 5 % false discovery rate per recording, about one should
    /// raise an alarm; more than four means the noise level or its correlation is misjudged.
    #[test]
    fn noise_alone_raises_few_alarms_also_when_the_filter_correlates_it() {
        // A 30 ms file with the 4 ms cut at 12 ms (a lab file has its quiet part).
        let shape = |t: f64| {
            let u = t - 12e-3;
            if (0.0..4e-3).contains(&u) {
                (std::f64::consts::PI * u / 4e-3).sin().min(0.8) / 0.8
            } else {
                0.0
            }
        };
        let n = 12000;
        let times: Vec<f64> = (0..n).map(|i| 30e-3 * i as f64 / (n - 1) as f64).collect();
        let clean: Vec<f64> = times.iter().map(|&t| shape(t)).collect();
        let (ts, ys) = chain().record(&times, &clean).unwrap();
        let mut alarms = Vec::new();
        for seed in 0..20u64 {
            let mut rng = StdRng::seed_from_u64(100 + seed);
            let (t, f): (Vec<f64>, Vec<f64>) = times
                .iter()
                .zip(&clean)
                .map(|(&t, &f)| (t, f + 0.03 * normal(&mut rng)))
                .unzip();
            let (tr, yr) = chain().record(&t, &f).unwrap();
            let yr = noisy(&yr, 0.003, 200 + seed);
            let c = compared("n", (&tr, &yr), (&ts, &ys));
            assert!(
                c.correlation_time > 1.5,
                "filtered noise is correlated: tau {}",
                c.correlation_time
            );
            let flags = family_flags(&c);
            if flags.iter().any(|f| *f) {
                alarms.push(describe(&c, &flags));
            }
        }
        assert!(
            alarms.len() <= 4,
            "{} alarms in 20:\n{}",
            alarms.len(),
            alarms.join("\n")
        );
    }

    #[test]
    fn a_force_higher_late_in_the_engagement_is_located_in_its_window() {
        // 10 % more force over the last fifth of the engagement (5.7-6.5 ms of the record).
        let bump = |t: f64| {
            if (5.7e-3..6.5e-3).contains(&t) {
                0.1
            } else {
                0.0
            }
        };
        let (c, flags) = against("c2", bump, 2, false);
        let hot: Vec<&str> = c
            .windows
            .iter()
            .zip(&flags)
            .filter(|(_, f)| **f)
            .map(|(w, _)| w.name.as_str())
            .collect();
        assert_eq!(hot, vec!["engagement 5/5"], "{}", describe(&c, &flags));
        let w = c
            .windows
            .iter()
            .find(|w| w.name == "engagement 5/5")
            .unwrap();
        assert!(w.mean > 0.05 && w.mean < 0.12, "{w:?}");
    }

    #[test]
    fn an_oscillation_the_simulation_lacks_is_located_in_its_band() {
        let tone = |t: f64| {
            if (2.5e-3..6.5e-3).contains(&t) {
                0.05 * (2.0 * std::f64::consts::PI * 3e3 * t).sin()
            } else {
                0.0
            }
        };
        let (c, flags) = against("c3", tone, 3, false);
        let (_, bf) = flags.split_at(c.windows.len());
        let hot: Vec<(f64, f64)> = c
            .bands
            .iter()
            .zip(bf)
            .filter(|(_, f)| **f)
            .map(|(b, _)| (b.low, b.high))
            .collect();
        assert!(!hot.is_empty(), "{}", describe(&c, &flags));
        // The strongest band holds 3 kHz; its neighbours may carry some of it (the filters'
        // skirts) and of the alignment's residual at the edges.
        let top = c
            .bands
            .iter()
            .max_by(|a, b| a.ratio.total_cmp(&b.ratio))
            .unwrap();
        assert!(
            top.low <= 3e3 && top.high >= 3e3,
            "strongest {top:?}; flagged {hot:?}"
        );
    }

    #[test]
    fn a_recording_of_the_opposite_sign_is_flipped_and_said_so() {
        let (c, flags) = against("c4", |_| 0.0, 4, true);
        assert!(c.sign_flipped);
        assert!(describe(&c, &flags).contains("opposite"));
        assert!(flags.iter().all(|f| !f), "{}", describe(&c, &flags));
    }

    #[test]
    fn a_flat_or_short_recording_is_refused_with_the_cut_named() {
        let (ts, ys) = history(1e-3, |_| 0.0);
        let flat = vec![0.0; ts.len()];
        let e =
            compare_series("c5", "normal_force", (&ts, &flat), (&ts, &ys), FS, 1e-4).unwrap_err();
        assert!(e.contains("c5") && e.contains("flat"), "{e}");
        let e = compare_series(
            "c6",
            "normal_force",
            (&ts[..10], &ys[..10]),
            (&ts, &ys),
            FS,
            1e-4,
        )
        .unwrap_err();
        assert!(e.contains("c6") && e.contains("32 samples"), "{e}");
    }
}
