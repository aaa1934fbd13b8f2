//! The measurement chain a force passes between the cut and the recorded number: the
//! dynamometer (a second-order system), the charge amplifier's low-pass filter, sampling, and
//! the reduction the experiment applied (peak, mean over a window, steady mean after entry).
//!
//! Simulated forces go through the same chain as the experiment's before any comparison. The
//! filters are the `biquad` crate's bilinear-transform sections (Bristow-Johnson's cookbook
//! forms, pre-warped at the corner): the dynamometer is H(s) = w_n^2 / (s^2 + 2 zeta w_n s +
//! w_n^2), a low-pass biquad at f_n with Q = 1 / (2 zeta); an order-n Butterworth is n/2
//! biquads with Q_k = 1 / (2 sin((2k - 1) pi / (2n))), k = 1..n/2, and for odd n a first-order
//! section (the poles of Butterworth 1930 on the unit circle).

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type};
use serde::{Deserialize, Serialize};

/// The force sensor as a second-order system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dynamometer {
    /// Eigenfrequency (Hz).
    pub eigenfrequency: f64,
    /// Damping ratio (-).
    pub damping: f64,
}

/// The amplifier's anti-aliasing / smoothing filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LowPass {
    /// Filter kind: only "butterworth" today.
    #[serde(default = "butterworth")]
    pub kind: FilterKind,
    /// Order (1-8).
    pub order: usize,
    /// Cut-off (-3 dB) frequency (Hz).
    pub cutoff: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    Butterworth,
}

fn butterworth() -> FilterKind {
    FilterKind::Butterworth
}

/// What the experiment reported of each channel's history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Reduction {
    /// The largest value of the filtered history.
    Peak,
    /// The mean over [start, end] (s, from the history's start).
    Mean { start: f64, end: f64 },
    /// The mean after the entry: from `after` (s) to the end.
    SteadyMean { after: f64 },
}

impl std::fmt::Display for Reduction {
    /// As a person reads it: "peak", "mean from 1.00 ms to 3.00 ms", "steady mean from 5.00 ms
    /// after entry".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::units::time;
        match *self {
            Reduction::Peak => write!(f, "peak"),
            Reduction::Mean { start, end } => {
                write!(f, "mean from {} to {}", time(start), time(end))
            }
            Reduction::SteadyMean { after } => {
                write!(f, "steady mean from {} after entry", time(after))
            }
        }
    }
}

/// The whole chain, as a recording set's manifest states it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementChain {
    #[serde(default)]
    pub dynamometer: Option<Dynamometer>,
    #[serde(default)]
    pub amplifier: Option<LowPass>,
    /// Sampling rate (Hz).
    pub sampling_rate: f64,
    pub reduction: Reduction,
}

/// One filter stage, run sample by sample.
enum Stage {
    Biquad(DirectForm2Transposed<f64>),
}

impl Stage {
    fn run(&mut self, x: f64) -> f64 {
        match self {
            Stage::Biquad(b) => b.run(x),
        }
    }
}

fn lowpass_section(fs: f64, f0: f64, q: f64, first_order: bool) -> Result<Stage, String> {
    let kind = if first_order {
        Type::SinglePoleLowPass
    } else {
        Type::LowPass
    };
    let c = Coefficients::<f64>::from_params(kind, fs.hz(), f0.hz(), q)
        .map_err(|e| format!("filter at {f0} Hz sampled at {fs} Hz: {e:?}"))?;
    Ok(Stage::Biquad(DirectForm2Transposed::<f64>::new(c)))
}

/// Q of each second-order section of an order-n Butterworth low-pass, and whether a
/// first-order section completes it (odd n).
pub fn butterworth_sections(order: usize) -> (Vec<f64>, bool) {
    let n = order as f64;
    let qs = (1..=order / 2)
        .map(|k| 1.0 / (2.0 * ((2.0 * k as f64 - 1.0) * std::f64::consts::PI / (2.0 * n)).sin()))
        .collect();
    (qs, order % 2 == 1)
}

impl MeasurementChain {
    /// Check the chain's numbers; `at` names where it was read (file and table).
    pub fn check(&self, at: &str) -> Result<(), String> {
        let fs = self.sampling_rate;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(format!(
                "{at}.sampling_rate = {fs}: must be a positive number of samples per second (Hz)"
            ));
        }
        let nyquist = 0.5 * fs;
        if let Some(d) = &self.dynamometer {
            if !(d.eigenfrequency > 0.0 && d.eigenfrequency < nyquist) {
                return Err(format!(
                    "{at}.dynamometer.eigenfrequency = {} Hz: must be in (0, {nyquist}) Hz, below half the sampling rate",
                    d.eigenfrequency
                ));
            }
            if !(d.damping > 0.0 && d.damping <= 10.0) {
                return Err(format!(
                    "{at}.dynamometer.damping = {}: allowed (0, 10] (a real sensor: 0.005-0.1)",
                    d.damping
                ));
            }
        }
        if let Some(a) = &self.amplifier {
            if !(1..=8).contains(&a.order) {
                return Err(format!("{at}.amplifier.order = {}: allowed 1-8", a.order));
            }
            if !(a.cutoff > 0.0 && a.cutoff < nyquist) {
                return Err(format!(
                    "{at}.amplifier.cutoff = {} Hz: must be in (0, {nyquist}) Hz, below half the sampling rate",
                    a.cutoff
                ));
            }
        }
        match self.reduction {
            Reduction::Mean { start, end } if !(start >= 0.0 && end > start) => Err(format!(
                "{at}.reduction: mean over [{start}, {end}] s needs 0 <= start < end"
            )),
            Reduction::SteadyMean { after } if after.is_nan() || after < 0.0 => {
                Err(format!("{at}.reduction.after = {after} s: must be >= 0"))
            }
            _ => Ok(()),
        }
    }

    fn stages(&self) -> Result<Vec<Stage>, String> {
        let fs = self.sampling_rate;
        let mut stages = Vec::new();
        if let Some(d) = &self.dynamometer {
            stages.push(lowpass_section(
                fs,
                d.eigenfrequency,
                1.0 / (2.0 * d.damping),
                false,
            )?);
        }
        if let Some(a) = &self.amplifier {
            let (qs, odd) = butterworth_sections(a.order);
            for q in qs {
                stages.push(lowpass_section(fs, a.cutoff, q, false)?);
            }
            if odd {
                stages.push(lowpass_section(fs, a.cutoff, 0.5, true)?);
            }
        }
        Ok(stages)
    }

    /// The history `(t, f)` (s, any force unit; t increasing) as the chain records it: sampled
    /// at the sampling rate (linear interpolation between the given points, the first value held
    /// before them: the filters start at rest on it), then through the dynamometer and the
    /// amplifier. Returns the sampled times and the recorded values.
    pub fn record(&self, t: &[f64], f: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
        if t.len() != f.len() || t.len() < 2 {
            return Err(format!(
                "a history needs at least two (time, value) points of equal count (got {} times, {} values)",
                t.len(),
                f.len()
            ));
        }
        if t.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err("the history's times must increase".into());
        }
        let dt = 1.0 / self.sampling_rate;
        let n = ((t[t.len() - 1] - t[0]) / dt).floor() as usize + 1;
        if n > 50_000_000 {
            return Err(format!(
                "{n} samples at {} Hz: the history is too long for the chain",
                self.sampling_rate
            ));
        }
        let mut stages = self.stages()?;
        // Start every filter at rest on the first value (a DC gain of one throughout).
        let f0 = f[0];
        for _ in 0..(20.0 * self.sampling_rate / self.slowest_corner()).min(2e6) as usize {
            stages.iter_mut().fold(f0, |x, s| s.run(x));
        }
        let (mut ts, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut k = 0;
        for i in 0..n {
            let ti = t[0] + i as f64 * dt;
            while k + 2 < t.len() && t[k + 1] < ti {
                k += 1;
            }
            let w = ((ti - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
            let x = f[k] + w * (f[k + 1] - f[k]);
            ts.push(ti);
            ys.push(stages.iter_mut().fold(x, |v, s| s.run(v)));
        }
        Ok((ts, ys))
    }

    /// The chain's slowest time constant (s): one over its lowest corner frequency.
    pub fn time_constant(&self) -> f64 {
        1.0 / self.slowest_corner()
    }

    fn slowest_corner(&self) -> f64 {
        let a = self.amplifier.map_or(f64::INFINITY, |a| a.cutoff);
        let d = self
            .dynamometer
            .map_or(f64::INFINITY, |d| d.eigenfrequency * d.damping.min(1.0));
        let c = a.min(d);
        if c.is_finite() {
            c
        } else {
            self.sampling_rate
        }
    }

    /// The reduced value of a recorded history.
    pub fn reduce(&self, t: &[f64], y: &[f64]) -> Result<f64, String> {
        let t0 = t.first().copied().unwrap_or(0.0);
        let window = |a: f64, b: f64| -> Result<f64, String> {
            let v: Vec<f64> = t
                .iter()
                .zip(y)
                .filter(|(ti, _)| **ti - t0 >= a && **ti - t0 <= b)
                .map(|(_, v)| *v)
                .collect();
            if v.is_empty() {
                Err(format!(
                    "the reduction's window [{a}, {b}] s holds no sample of a {} s history",
                    t.last().copied().unwrap_or(t0) - t0
                ))
            } else {
                Ok(v.iter().sum::<f64>() / v.len() as f64)
            }
        };
        match self.reduction {
            Reduction::Peak => y
                .iter()
                .copied()
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
                .ok_or_else(|| "an empty history has no peak".to_string()),
            Reduction::Mean { start, end } => window(start, end),
            Reduction::SteadyMean { after } => window(after, f64::INFINITY),
        }
    }
}

/// How a cut engages at the experiment's time scale, for building the force history the chain
/// records from the simulation's steady forces: the depth of cut along the engagement is the
/// cut's depth times a shape factor in [0, 1] over `duration` (s), zero after it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Engagement {
    pub shape: EngagementShape,
    /// Contact time of one cut (s).
    pub duration: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngagementShape {
    /// The full depth from entry to exit.
    Steady,
    /// Depth rising and falling as sin(π t / duration): a surface tilted against the path (a
    /// perpendicularity error) or a shallow arc.
    HalfSine,
}

impl Engagement {
    pub fn check(&self, at: &str) -> Result<(), String> {
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 100.0) {
            return Err(format!(
                "{at}.duration = {} s: allowed (0, 100] s",
                self.duration
            ));
        }
        Ok(())
    }

    /// The share of the cut's depth engaged at time t (s) after entry.
    pub fn depth_factor(&self, t: f64) -> f64 {
        if !(0.0..=self.duration).contains(&t) {
            return 0.0;
        }
        match self.shape {
            EngagementShape::Steady => 1.0,
            EngagementShape::HalfSine => (std::f64::consts::PI * t / self.duration).sin(),
        }
    }
}

/// A force history at the experiment's time scale from the simulation's steady forces: a
/// simulated cut lasts microseconds, a scratch's engagement milliseconds, so the chain acts on
/// the engagement the experiment had, not on the raw trace. `depth(t)` is the depth of cut along
/// the engagement (e.g. a grain on a wheel of radius R at speed v: h(t) = h_max - (v t)^2 /
/// (2 R) while positive), `steady` gives the simulated steady force at a depth (interpolated
/// between simulated depths, zero at zero depth). Sampled at `n` points over [0, duration].
pub fn engagement_history(
    duration: f64,
    n: usize,
    depth: impl Fn(f64) -> f64,
    steady: impl Fn(f64) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = n.max(2);
    (0..n)
        .map(|i| {
            let t = duration * i as f64 / (n - 1) as f64;
            let h = depth(t).max(0.0);
            (t, if h > 0.0 { steady(h) } else { 0.0 })
        })
        .unzip()
}

/// Piecewise-linear interpolation of a steady force against depth through the points
/// `(depth, force)` (sorted by depth), with (0, 0) added, held at the last value beyond them.
pub fn steady_force_curve(points: &[(f64, f64)]) -> impl Fn(f64) -> f64 + '_ {
    move |h: f64| {
        let mut prev = (0.0, 0.0);
        for &(d, f) in points {
            if h <= d {
                let w = if d > prev.0 {
                    (h - prev.0) / (d - prev.0)
                } else {
                    1.0
                };
                return prev.1 + w * (f - prev.1);
            }
            prev = (d, f);
        }
        prev.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(d: Option<Dynamometer>, a: Option<LowPass>, fs: f64) -> MeasurementChain {
        MeasurementChain {
            dynamometer: d,
            amplifier: a,
            sampling_rate: fs,
            reduction: Reduction::Peak,
        }
    }

    /// Seed 001's chain: Kistler 9256C (6 kHz, damping 0.05 assumed), 1 kHz Butterworth of
    /// order 2 (assumed), 211.64 kS/s, peak values.
    fn seed001_chain() -> MeasurementChain {
        chain(
            Some(Dynamometer {
                eigenfrequency: 6000.0,
                damping: 0.05,
            }),
            Some(LowPass {
                kind: FilterKind::Butterworth,
                order: 2,
                cutoff: 1000.0,
            }),
            211_640.0,
        )
    }

    /// A unit step through the dynamometer alone follows the analytic response of an
    /// underdamped second-order system, 1 - e^(-zeta w t) (cos w_d t + zeta / sqrt(1 - zeta^2)
    /// sin w_d t), with its overshoot exp(-pi zeta / sqrt(1 - zeta^2)).
    #[test]
    fn dynamometer_step_response_is_the_second_order_systems() {
        let (fnat, zeta, fs) = (6000.0, 0.05, 1.0e7);
        let c = chain(
            Some(Dynamometer {
                eigenfrequency: fnat,
                damping: zeta,
            }),
            None,
            fs,
        );
        let t = [-1e-3, 0.0, 1e-9, 5e-3];
        let f = [0.0, 0.0, 1.0, 1.0];
        let (ts, ys) = c.record(&t, &f).unwrap();
        let w = 2.0 * std::f64::consts::PI * fnat;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let mut worst = 0.0f64;
        for (ti, yi) in ts.iter().zip(&ys) {
            if *ti <= 0.0 {
                assert!(yi.abs() < 1e-9);
                continue;
            }
            let exact = 1.0
                - (-zeta * w * ti).exp()
                    * ((wd * ti).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * ti).sin());
            worst = worst.max((yi - exact).abs());
        }
        assert!(
            worst < 0.01,
            "largest deviation from the analytic step response {worst}"
        );
        let peak = ys.iter().copied().fold(f64::MIN, f64::max);
        let overshoot = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (peak - 1.0 - overshoot).abs() < 0.01,
            "peak {peak}, expected {}",
            1.0 + overshoot
        );
    }

    /// A sine through an order-n Butterworth keeps 1 / sqrt(1 + (f / f_c)^(2n)) of its
    /// amplitude, measured in the steady state at four frequencies for orders 1-4.
    #[test]
    fn butterworth_gain_follows_the_analytic_magnitude() {
        // The known section Qs: order 4: 1.307 and 0.541; order 5: 1.618, 0.618 and a real pole.
        let (q4, odd4) = butterworth_sections(4);
        assert!((q4[0] - 1.3066).abs() < 1e-3 && (q4[1] - 0.5412).abs() < 1e-3 && !odd4);
        let (q5, odd5) = butterworth_sections(5);
        assert!((q5[0] - 1.618).abs() < 1e-3 && (q5[1] - 0.618).abs() < 1e-3 && odd5);
        let (fc, fs) = (1000.0, 211_640.0);
        for order in 1..=4 {
            let c = chain(
                None,
                Some(LowPass {
                    kind: FilterKind::Butterworth,
                    order,
                    cutoff: fc,
                }),
                fs,
            );
            for f in [100.0, 1000.0, 2000.0, 5000.0] {
                let n = (0.2 * fs) as usize;
                let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
                let x: Vec<f64> = t
                    .iter()
                    .map(|t| (2.0 * std::f64::consts::PI * f * t).sin())
                    .collect();
                let (_, y) = c.record(&t, &x).unwrap();
                let amp = y[n / 2..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let exact = 1.0 / (1.0 + (f / fc).powi(2 * order as i32)).sqrt();
                assert!(
                    (amp - exact).abs() < 0.01 * exact.max(0.01),
                    "order {order} at {f} Hz: gain {amp}, expected {exact}"
                );
            }
        }
    }

    /// The time scales: seed 001's 1 kHz amplifier passes almost nothing of a 3 us force pulse
    /// (a raw simulated trace) and almost all of a 4 ms engagement.
    #[test]
    fn a_1_khz_filter_passes_a_millisecond_engagement_not_a_microsecond_trace() {
        let c = seed001_chain();
        let pulse = ([0.0, 1e-6, 4e-6, 5e-6, 2e-3], [0.0, 1.0, 1.0, 0.0, 0.0]);
        let (t, y) = c.record(&pulse.0, &pulse.1).unwrap();
        let p = c.reduce(&t, &y).unwrap();
        assert!(p < 0.03, "a 3 us pulse reads {p} of its height");
        // A grain at 10 m/s on an arc 40 mm long in the surface, 1 um deep at its middle: a
        // 4 ms engagement (arc radius L^2 / (8 h)).
        let (l, v, hmax): (f64, f64, f64) = (0.04, 10.0, 1e-6);
        let r = l * l / (8.0 * hmax);
        let half = 0.5 * l / v;
        let (t, f) = engagement_history(
            4.0 * half,
            4000,
            |t| hmax - (v * (t - 2.0 * half)).powi(2) / (2.0 * r),
            |h| h / hmax,
        );
        let (ts, ys) = c.record(&t, &f).unwrap();
        let p = c.reduce(&ts, &ys).unwrap();
        assert!(p > 0.9 && p < 1.05, "a 4 ms engagement peaks at {p}");
    }

    #[test]
    fn reductions_and_bad_chains() {
        let mut c = chain(None, None, 1000.0);
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = (0..100).map(|i| if i < 20 { 0.0 } else { 2.0 }).collect();
        c.reduction = Reduction::SteadyMean { after: 0.03 };
        assert_eq!(c.reduce(&t, &y).unwrap(), 2.0);
        c.reduction = Reduction::Mean {
            start: 0.0,
            end: 0.0395,
        };
        assert!((c.reduce(&t, &y).unwrap() - 1.0).abs() < 1e-12);
        c.reduction = Reduction::Mean {
            start: 1.0,
            end: 2.0,
        };
        assert!(c.reduce(&t, &y).unwrap_err().contains("holds no sample"));
        c.amplifier = Some(LowPass {
            kind: FilterKind::Butterworth,
            order: 2,
            cutoff: 600.0,
        });
        let e = c.check("set.chain").unwrap_err();
        assert!(
            e.contains("set.chain.amplifier.cutoff") && e.contains("500"),
            "{e}"
        );
        c.amplifier = None;
        c.dynamometer = Some(Dynamometer {
            eigenfrequency: 100.0,
            damping: -0.1,
        });
        assert!(c.check("x").unwrap_err().contains("x.dynamometer.damping"));
        assert!(c.record(&[0.0, 0.0], &[1.0, 1.0]).is_err());
    }

    /// A half-sine engagement of 4 ms (seed 001's 4 cm at 10 m/s) through the 6 kHz dynamometer
    /// and the 1 kHz Butterworth keeps its peak (within 3 % of the steady force at the deepest
    /// point); a 0.2 ms engagement (a cut 50 times shorter) is cut down by the filter. The
    /// engagement's depth factor is zero outside its duration.
    #[test]
    fn an_engagement_at_the_experiments_time_scale_keeps_its_peak_through_the_chain() {
        let c = seed001_chain();
        let curve = [(0.5e-6, 0.4), (1.0e-6, 0.7), (1.5e-6, 1.0)];
        let peak = |duration: f64| {
            let e = Engagement {
                shape: EngagementShape::HalfSine,
                duration,
            };
            assert_eq!(e.depth_factor(-1e-9), 0.0);
            assert_eq!(e.depth_factor(duration * 1.01), 0.0);
            assert!((e.depth_factor(0.5 * duration) - 1.0).abs() < 1e-12);
            let total = duration + 0.01;
            let n = (total * c.sampling_rate) as usize;
            let (t, f) = engagement_history(
                total,
                n,
                |t| 1.5e-6 * e.depth_factor(t),
                steady_force_curve(&curve),
            );
            let (tr, fr) = c.record(&t, &f).unwrap();
            c.reduce(&tr, &fr).unwrap()
        };
        let slow = peak(4e-3);
        assert!(
            (slow - 1.0).abs() < 0.03,
            "4 ms engagement: peak {slow} N of 1 N"
        );
        let fast = peak(0.2e-3);
        assert!(
            fast < 0.6,
            "0.2 ms engagement: peak {fast} N, the filter should cut it"
        );
    }
}
