//! Run summary: steady forces, specific cutting force, chip thickness ratio, shear band
//! spacing and peak temperature.

use super::particles::Particles;
use super::setup::Model;
use super::StepStats;
use glam::DVec3;

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Summary {
    /// Mean cutting force over the steady window (N), positive against the motion.
    pub cutting_force: f64,
    /// Mean normal force (N), positive pushing the tool out of the workpiece.
    pub normal_force: f64,
    /// Mean passive force (N).
    pub passive_force: f64,
    /// Relative standard deviation of the cutting force over the window (-).
    pub cutting_force_spread: f64,
    /// Cutting force / (depth of cut x width) (Pa).
    pub specific_cutting_force: f64,
    /// Chip thickness / depth of cut (-), None without a chip.
    pub chip_thickness_ratio: Option<f64>,
    /// Shear band spacing along the chip (m), None when no periodic bands are found.
    pub shear_band_spacing: Option<f64>,
    pub peak_temperature: f64,
    pub peak_von_mises: f64,
    pub peak_pressure: f64,
    /// Start of the steady window (s).
    pub window_start: f64,
    /// 3-D scratch: the groove's deepest residual depth (median along the cut, m).
    pub residual_depth: Option<f64>,
    /// 3-D scratch: engaged depth minus residual depth (m).
    pub elastic_recovery: Option<f64>,
}

/// Summarise a run from its step history and final particles.
pub fn summarise(model: &Model, history: &[StepStats], p: &Particles) -> Summary {
    let frac = model.scenario.output.steady_fraction;
    let mut s = Summary::default();
    if let Some(last) = history.last() {
        let t0 = last.time * (1.0 - frac);
        s.window_start = t0;
        let win: Vec<&StepStats> = history.iter().filter(|h| h.time >= t0).collect();
        let n = win.len().max(1) as f64;
        s.cutting_force = win.iter().map(|h| h.tool_force.x).sum::<f64>() / n;
        s.normal_force = win.iter().map(|h| h.tool_force.y).sum::<f64>() / n;
        s.passive_force = win.iter().map(|h| h.tool_force.z).sum::<f64>() / n;
        let var = win
            .iter()
            .map(|h| (h.tool_force.x - s.cutting_force).powi(2))
            .sum::<f64>()
            / n;
        s.cutting_force_spread = if s.cutting_force != 0.0 {
            var.sqrt() / s.cutting_force.abs()
        } else {
            0.0
        };
        s.peak_temperature = history
            .iter()
            .map(|h| h.max_temperature)
            .fold(f64::NAN, f64::max);
        s.peak_von_mises = history.iter().map(|h| h.max_von_mises).fold(0.0, f64::max);
        s.peak_pressure = history.iter().map(|h| h.max_pressure).fold(0.0, f64::max);
    }
    let area = model.depth_of_cut * model.cut_width;
    if area > 0.0 {
        s.specific_cutting_force = s.cutting_force / area;
    }
    if let Some(chip) = chip_geometry(model, p) {
        s.chip_thickness_ratio = Some(chip.thickness / model.depth_of_cut);
        s.shear_band_spacing = dominant_period(&chip.profile, chip.bin);
    }
    if let Some(g) = groove(model, p) {
        s.residual_depth = Some(g.depth);
        s.elastic_recovery = Some(g.recovery);
    }
    s
}

/// Chip particles measured from the rake face.
pub struct Chip {
    pub thickness: f64,
    /// Mean plastic strain at mid-thickness against distance up the rake face.
    pub profile: Vec<f64>,
    pub bin: f64,
}

/// Find the chip in front of the rake face and measure its thickness and strain profile.
pub fn chip_geometry(model: &Model, p: &Particles) -> Option<Chip> {
    let tool = model.tool.as_ref()?;
    let doc = model.depth_of_cut;
    if doc <= 0.0 {
        return None;
    }
    let dx = model.spacing;
    let t = &model.scenario.tool.as_ref()?;
    let rake = t.rake_angle_deg.to_radians();
    let r = t.worn_edge_radius(model.scenario.kinematics.cut_length_before);
    // Rake face line: through the upper end of the edge arc, direction (sin, cos), outward normal (-cos, sin).
    let origin = tool.position + DVec3::new(-r * rake.cos(), r + r * rake.sin(), 0.0);
    let up = DVec3::new(rake.sin(), rake.cos(), 0.0);
    let normal = DVec3::new(-rake.cos(), rake.sin(), 0.0);
    // (distance from rake face, distance up the rake face, plastic strain)
    let pts: Vec<(f64, f64, f64)> = (0..p.len())
        .filter(|&i| p.x[i].y > model.surface_y + 0.5 * dx)
        .map(|i| {
            let d = p.x[i] - origin;
            (d.dot(normal), d.dot(up), p.eps_p[i])
        })
        .filter(|&(dn, du, _)| dn > -dx && du > 0.0 && dn < 20.0 * doc)
        .collect();
    if pts.len() < 10 {
        return None;
    }
    let bin = 0.5 * dx;
    let top = pts.iter().map(|q| q.1).fold(0.0, f64::max);
    let nbins = (top / bin).ceil() as usize + 1;
    // Per slice, the chip is the contiguous run of particles from the rake face outwards:
    // a gap of more than 1.5 spacings ends it (a curled chip's far side does not count).
    // Slices two spacings high hold enough particles for the gap test.
    let slice = 2.0 * dx;
    let mut per_bin: Vec<Vec<f64>> = vec![Vec::new(); nbins];
    for &(dn, du, _) in &pts {
        let b = ((du / slice).floor() * slice / bin) as usize;
        per_bin[b.min(nbins - 1)].push(dn);
    }
    let thick: Vec<f64> = per_bin
        .iter_mut()
        .map(|v| {
            v.sort_by(f64::total_cmp);
            match v.first() {
                Some(&first) if first < 1.5 * dx => {
                    let mut end = first;
                    for &d in v.iter().skip(1) {
                        if d - end > 2.0 * dx {
                            break;
                        }
                        end = d;
                    }
                    end + 0.5 * dx
                }
                _ => 0.0,
            }
        })
        .collect();
    // The chip root against the rake face: from 0.5 to 2 depths of cut above the uncut
    // surface (and 2 spacings below the chip's top); higher up a curled chip's roof would
    // read as thickness.
    let lo = ((model.surface_y + 0.5 * doc - origin.y).max(0.0) / bin) as usize;
    let root_top = ((model.surface_y + 2.0 * doc - origin.y).max(0.0) / bin) as usize;
    let hi = nbins
        .saturating_sub((2.0 * dx / bin) as usize)
        .min(root_top);
    if hi <= lo + 2 {
        return None;
    }
    let mut widths: Vec<f64> = thick[lo..hi].iter().copied().filter(|&v| v > 0.0).collect();
    if widths.is_empty() {
        return None;
    }
    widths.sort_by(f64::total_cmp);
    let thickness = widths[widths.len() / 2];
    let mut sum = vec![0.0; nbins];
    let mut cnt = vec![0usize; nbins];
    for &(dn, du, e) in &pts {
        if dn > 0.25 * thickness && dn < 0.75 * thickness {
            let b = (du / bin) as usize;
            sum[b] += e;
            cnt[b] += 1;
        }
    }
    let profile: Vec<f64> = (lo..hi)
        .map(|b| {
            if cnt[b] > 0 {
                sum[b] / cnt[b] as f64
            } else {
                f64::NAN
            }
        })
        .collect();
    Some(Chip {
        thickness,
        profile,
        bin,
    })
}

/// `pts` (x ascending) sampled at `n` points from `start`, every `bin`, by linear
/// interpolation (held flat beyond the ends): the even grid [`dominant_period`] needs.
pub fn resample(pts: &[(f64, f64)], start: f64, bin: f64, n: usize) -> Vec<f64> {
    if pts.is_empty() {
        return Vec::new();
    }
    let mut j = 0;
    (0..n)
        .map(|k| {
            let at = start + k as f64 * bin;
            while j + 2 < pts.len() && pts[j + 1].0 < at {
                j += 1;
            }
            let (a, b) = (pts[j], pts[(j + 1).min(pts.len() - 1)]);
            if b.0 > a.0 {
                a.1 + (b.1 - a.1) * ((at - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
            } else {
                a.1
            }
        })
        .collect()
}

/// Dominant period of a profile sampled every `bin` (metres along a chip, seconds in a force
/// history), from the first autocorrelation peak after detrending; None if not periodic.
pub fn dominant_period(profile: &[f64], bin: f64) -> Option<f64> {
    // Fill gaps by neighbour values.
    let mut y: Vec<f64> = profile.to_vec();
    let mut last = y.iter().copied().find(|v| v.is_finite())?;
    for v in y.iter_mut() {
        if v.is_finite() {
            last = *v;
        } else {
            *v = last;
        }
    }
    let n = y.len();
    if n < 8 {
        return None;
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    // Remove a linear trend.
    let xm = (n as f64 - 1.0) / 2.0;
    let sxy: f64 = y
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - xm) * (v - mean))
        .sum();
    let sxx: f64 = (0..n).map(|i| (i as f64 - xm).powi(2)).sum();
    let slope = sxy / sxx;
    let z: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| v - mean - slope * (i as f64 - xm))
        .collect();
    let var: f64 = z.iter().map(|v| v * v).sum();
    if var <= 1e-12 * (mean * mean * n as f64).max(1e-300) {
        return None;
    }
    let ac: Vec<f64> = (0..n / 2)
        .map(|lag| (0..n - lag).map(|i| z[i] * z[i + lag]).sum::<f64>() / var)
        .collect();
    // After the first zero crossing: the first local maximum that reaches 80 % of the highest
    // one (small ripples from resampling do not count; neither does twice the period).
    let first_neg = ac.iter().position(|&c| c < 0.0)?;
    let peaks: Vec<usize> = (first_neg.max(1)..ac.len().saturating_sub(1))
        .filter(|&lag| ac[lag] > ac[lag - 1] && ac[lag] >= ac[lag + 1])
        .collect();
    let highest = peaks
        .iter()
        .map(|&l| ac[l])
        .fold(f64::NEG_INFINITY, f64::max);
    let best_lag = peaks.into_iter().find(|&l| ac[l] >= 0.8 * highest)?;
    if ac[best_lag] < 0.1 {
        return None;
    }
    // Parabolic refinement of the peak.
    let (a, b, c) = (ac[best_lag - 1], ac[best_lag], ac[best_lag + 1]);
    let denom = a - 2.0 * b + c;
    let shift = if denom.abs() > 1e-12 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    Some((best_lag as f64 + shift) * bin)
}

/// Shear bands of a plane-strain chip, measured along a material line.
#[derive(Debug, Clone, Default)]
pub struct ChipBands {
    /// The material line at the uncut layer's mid-depth, from the chip root to its free end:
    /// (arc length along the deformed line (m), equivalent plastic strain).
    pub line: Vec<(f64, f64)>,
    /// Shear band spacing on the chip, along that line (m); None when not periodic.
    pub spacing: Option<f64>,
    /// Spread of the plastic strain along the line, (P90 - P10) / P50 (-): high where the
    /// strain is localised in bands, low for a uniformly strained chip.
    pub contrast: f64,
    /// Pieces the chip has broken into (connected sets of at least 10 particles above the
    /// uncut surface).
    pub pieces: usize,
}

impl ChipBands {
    /// Seed 000's three chip morphologies (Figs. 10-11), by this measure: fractured blocks
    /// (more than one piece), serrated (bands found and contrast at least 0.5), or continuous.
    pub fn morphology(&self) -> &'static str {
        if self.pieces > 1 {
            "fractured blocks"
        } else if self.spacing.is_some() && self.contrast >= 0.5 {
            "serrated"
        } else {
            "continuous"
        }
    }
}

/// Measure the shear bands of a chip. `initial` is the particle set as built (ids index it),
/// `p` the deformed one. The line is the row of particles that started nearest the uncut
/// layer's mid-depth; those now above the uncut surface, ordered by where they started (the
/// last cut nearest the root), give the chip's length by the deformed distances between
/// neighbours and the plastic strain along it, sampled every quarter spacing.
pub fn chip_bands(model: &Model, initial: &Particles, p: &Particles) -> Option<ChipBands> {
    let doc = model.depth_of_cut;
    let dx = model.spacing;
    if doc <= 0.0 || model.dim != 2 {
        return None;
    }
    let mut start = vec![DVec3::NAN; initial.len()];
    for i in 0..initial.len() {
        if let Some(slot) = start.get_mut(initial.id[i] as usize) {
            *slot = initial.x[i];
        }
    }
    let target = model.surface_y - 0.5 * doc;
    let row = (0..initial.len())
        .filter(|&i| initial.body[i] == 0)
        .map(|i| initial.x[i].y)
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))?;
    let lifted = model.surface_y + 0.5 * dx;
    let mut line: Vec<(f64, DVec3, f64)> = (0..p.len())
        .filter_map(|i| {
            let x0 = *start.get(p.id[i] as usize)?;
            ((x0.y - row).abs() < 0.25 * dx && p.x[i].y > lifted)
                .then_some((x0.x, p.x[i], p.eps_p[i]))
        })
        .collect();
    if line.len() < 8 {
        return None;
    }
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Arc length along the deformed line, measured on positions averaged over five neighbours
    // along it (particle-scale jitter across the line would otherwise lengthen it); a gap wider
    // than three spacings (a crack between pieces) counts as one spacing.
    let raw: Vec<DVec3> = line.iter().map(|q| q.1).collect();
    let smooth: Vec<DVec3> = (0..raw.len())
        .map(|k| {
            let (a, b) = (k.saturating_sub(2), (k + 3).min(raw.len()));
            let near: Vec<DVec3> = raw[a..b]
                .iter()
                .copied()
                .filter(|q| (*q - raw[k]).length() <= 3.0 * dx)
                .collect();
            near.iter().copied().sum::<DVec3>() / near.len() as f64
        })
        .collect();
    let mut s = 0.0;
    let mut pts = Vec::with_capacity(line.len());
    for k in 0..line.len() {
        if k > 0 {
            let gap = (raw[k] - raw[k - 1]).length();
            s += if gap > 3.0 * dx {
                dx
            } else {
                (smooth[k] - smooth[k - 1]).length()
            };
        }
        pts.push((s, line[k].2));
    }
    let bin = 0.25 * dx;
    let profile = resample(&pts, 0.0, bin, (s / bin).floor() as usize + 1);
    let mut sorted: Vec<f64> = pts.iter().map(|q| q.1).collect();
    sorted.sort_by(f64::total_cmp);
    let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
    let contrast = if q(0.5) > 0.0 {
        (q(0.9) - q(0.1)) / q(0.5)
    } else {
        0.0
    };
    Some(ChipBands {
        line: pts,
        spacing: dominant_period(&profile, bin),
        contrast,
        pieces: chip_pieces(model, p),
    })
}

/// Connected pieces (at least 10 particles, neighbours within 1.5 spacings) above the uncut
/// surface.
fn chip_pieces(model: &Model, p: &Particles) -> usize {
    let dx = model.spacing;
    let r = 1.5 * dx;
    let idx: Vec<usize> = (0..p.len())
        .filter(|&i| p.x[i].y > model.surface_y + 0.5 * dx)
        .collect();
    let cell = |x: DVec3| ((x.x / r).floor() as i64, (x.y / r).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, &i) in idx.iter().enumerate() {
        grid.entry(cell(p.x[i])).or_default().push(k);
    }
    let mut seen = vec![false; idx.len()];
    let mut pieces = 0;
    for first in 0..idx.len() {
        if seen[first] {
            continue;
        }
        seen[first] = true;
        let mut stack = vec![first];
        let mut size = 0;
        while let Some(k) = stack.pop() {
            size += 1;
            let x = p.x[idx[k]];
            let (cx, cy) = cell(x);
            for gx in cx - 1..=cx + 1 {
                for gy in cy - 1..=cy + 1 {
                    for &m in grid.get(&(gx, gy)).map_or(&[][..], |v| &v[..]) {
                        if !seen[m] && (p.x[idx[m]] - x).length() <= r {
                            seen[m] = true;
                            stack.push(m);
                        }
                    }
                }
            }
        }
        if size >= 10 {
            pieces += 1;
        }
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_spacing_recovers_a_known_period() {
        let bin = 0.05e-6;
        for lambda in [1.3e-6, 1.8e-6, 2.4e-6] {
            let profile: Vec<f64> = (0..400)
                .map(|i| {
                    let s = i as f64 * bin;
                    1.0 + 0.3 * s / 20e-6 + 0.5 * (2.0 * std::f64::consts::PI * s / lambda).sin()
                })
                .collect();
            let got = dominant_period(&profile, bin).unwrap();
            assert!((got / lambda - 1.0).abs() < 0.03, "{lambda} -> {got}");
        }
    }

    #[test]
    fn flat_profile_has_no_bands() {
        assert!(dominant_period(&vec![1.0; 100], 1e-7).is_none());
    }
}

#[cfg(test)]
mod chip_tests {
    use super::*;
    use crate::sim::{build, flags};

    /// A chip made by hand: the uncut layer behind a root point mapped onto a curled arc
    /// (thickness ratio 1.2, radius 6 um), plastic strain `strain(arc length)`; `gap` (m) opens
    /// a crack across the chip halfway along it; `jitter` (spacings) moves particles across it.
    fn synthetic_chip(
        strain: &dyn Fn(f64) -> f64,
        gap: f64,
        jitter: f64,
    ) -> (Model, Particles, Particles) {
        let loaded =
            crate::scenario::load("silk-orthogonal", &["workpiece.spacing=0.2e-6".into()]).unwrap();
        let (initial, model) = build(&loaded.scenario, &loaded.base_dir).unwrap();
        let doc = model.depth_of_cut;
        let (ratio, radius) = (1.2, 6e-6);
        let root = 8e-6;
        let x_max = (0..initial.len())
            .map(|i| initial.x[i].x)
            .fold(0.0, f64::max);
        let half = 0.5 * (x_max - root) / ratio;
        let mut p = initial.clone();
        for i in 0..p.len() {
            let x0 = initial.x[i];
            let depth = model.surface_y - x0.y;
            if x0.x <= root || depth < 0.0 || depth > doc {
                continue;
            }
            let mut arc = (x0.x - root) / ratio;
            let eps = strain(arc);
            if arc > half {
                arc += gap;
            }
            // Outward from the arc's centre line by the distance from mid-thickness.
            let off = (0.5 * doc - depth) * ratio;
            let theta = arc / radius;
            let centre = DVec3::new(root - radius, model.surface_y + 0.5 * doc * ratio, 0.0);
            // Particle-scale disorder across the chip, as a simulated chip has it.
            // (zig-zag, the worst case for the line's length).
            let odd = ((x0.x / model.spacing).round() as i64) % 2 == 1;
            let jitter = jitter * if odd { 1.0 } else { -1.0 } * model.spacing;
            let r = radius + off + jitter;
            p.x[i] = centre + DVec3::new(r * theta.cos(), r * theta.sin(), 0.0);
            p.eps_p[i] = eps;
        }
        (model, initial, p)
    }

    /// The spacing measure on chips whose band spacing is known.
    #[test]
    fn shear_band_spacing_of_a_synthetic_serrated_chip() {
        for spacing in [1.3e-6, 2.1e-6] {
            let bands =
                |s: f64| 1.0 + 2.0 * (std::f64::consts::PI * s / spacing).cos().powi(2).powi(8);
            for jitter in [0.0, 0.3] {
                let (model, initial, p) = synthetic_chip(&bands, 0.0, jitter);
                let b = chip_bands(&model, &initial, &p).expect("chip found");
                let got = b.spacing.expect("bands found");
                assert!(
                    (got / spacing - 1.0).abs() < 0.05,
                    "known spacing {spacing}, jitter {jitter}, measured {got}"
                );
            }
            let (model, initial, p) = synthetic_chip(&bands, 0.0, 0.0);
            let b = chip_bands(&model, &initial, &p).unwrap();
            assert_eq!(b.pieces, 1);
            assert_eq!(b.morphology(), "serrated", "contrast {}", b.contrast);
        }
        let (model, initial, p) = synthetic_chip(&|_| 1.5, 0.0, 0.0);
        let b = chip_bands(&model, &initial, &p).unwrap();
        assert!(b.spacing.is_none() && b.contrast < 0.05);
        assert_eq!(b.morphology(), "continuous");
        let (model, initial, p) = synthetic_chip(&|_| 1.5, 2e-6, 0.0);
        let b = chip_bands(&model, &initial, &p).unwrap();
        assert_eq!(b.pieces, 2);
        assert_eq!(b.morphology(), "fractured blocks");
    }

    /// A straight chip of known thickness against the rake face (and a curled-back tail that
    /// must not count) gives back that thickness.
    #[test]
    fn chip_thickness_of_a_synthetic_chip() {
        let loaded =
            crate::scenario::load("silk-orthogonal", &["workpiece.spacing=0.2e-6".into()]).unwrap();
        let (_, model) = build(&loaded.scenario, &loaded.base_dir).unwrap();
        let dx = model.spacing;
        let tool = model.tool.as_ref().unwrap();
        let r = loaded.scenario.tool.as_ref().unwrap().edge_radius;
        let rake_x = tool.position.x - r;
        let thickness = 3.0e-6;
        let mut p = Particles::default();
        let mut y = model.surface_y + 0.5 * dx;
        while y < model.surface_y + 8e-6 {
            let mut x = rake_x - 0.5 * dx;
            while x > rake_x - thickness {
                p.push(
                    0,
                    DVec3::new(x, y, 0.0),
                    DVec3::ZERO,
                    1.0,
                    1.0,
                    300.0,
                    flags::FIX_Z,
                );
                x -= dx;
            }
            // A curled tail far from the chip, beyond a gap.
            if y > model.surface_y + 5e-6 {
                p.push(
                    0,
                    DVec3::new(rake_x - thickness - 3e-6, y, 0.0),
                    DVec3::ZERO,
                    1.0,
                    1.0,
                    300.0,
                    0,
                );
            }
            y += dx;
        }
        let chip = chip_geometry(&model, &p).expect("chip found");
        let ratio = chip.thickness / model.depth_of_cut;
        let expect = thickness / model.depth_of_cut;
        assert!(
            (ratio - expect).abs() <= dx / model.depth_of_cut,
            "ratio {ratio}, expected {expect}"
        );
    }
}

/// The groove a 3-D scratch leaves, measured as seed 001 measured it (Sec. 2.3, Fig. 5): for
/// each lateral position the median, along the cutting direction, of the surface height over
/// the scratched length behind the tool.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Groove {
    /// Lateral positions across the cut (m).
    pub lateral: Vec<f64>,
    /// Residual depth below the uncut surface at each lateral position (m); negative where
    /// material piled up.
    pub residual: Vec<f64>,
    /// Deepest residual depth (m) and where it is (m).
    pub depth: f64,
    pub centre: f64,
    /// Engaged depth: the tool tip's depth below the uncut surface (m).
    pub engaged: f64,
    /// Elastic recovery: engaged depth minus residual depth (m).
    pub recovery: f64,
    /// Length along the cut the medians were taken over (m).
    pub length: f64,
}

/// The groove behind the tool, or None (plane strain, no tool, or no scratched length yet).
pub fn groove(model: &Model, p: &Particles) -> Option<Groove> {
    let tool = model.tool.as_ref()?;
    if model.dim != 3 || p.is_empty() {
        return None;
    }
    let dx = model.spacing;
    let (tlo, thi) = tool.mesh.bounds();
    // Behind the tool (it moves toward -x): from its trailing end to the workpiece's far end,
    // less a margin of one spacing behind the tool and two at the workpiece's end.
    // The uncut workpiece's box (particles thrown clear of it do not widen the grid).
    let w = &model.scenario.workpiece;
    let wlo = DVec3::from_array(w.origin);
    let whi = wlo + DVec3::from_array(w.size);
    // The groove is free behind the trailing end of the part of the tool below the uncut
    // surface (a grain's flanks above it do not cover the groove).
    let below = tool
        .mesh
        .vertices
        .iter()
        .filter(|v| tool.position.y + v.y < model.surface_y)
        .map(|v| v.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let trailing = if below.is_finite() { below } else { thi.x };
    let x0 = tool.position.x + trailing + dx;
    let x1 = whi.x - 2.0 * dx;
    if !(x1 - x0 >= 4.0 * dx && whi.z > wlo.z) {
        return None;
    }
    // Top of each (x, z) column of particles in the scratched length.
    let nx = ((x1 - x0) / dx).ceil() as usize;
    let nz = ((whi.z - wlo.z) / dx).ceil() as usize + 1;
    let mut top = vec![f64::NEG_INFINITY; nx * nz];
    for i in 0..p.len() {
        let x = p.x[i];
        if x.x < x0
            || x.x >= x1
            || x.z < wlo.z
            || x.z >= whi.z
            || p.flags[i] & super::particles::flags::FAILED != 0
        {
            continue;
        }
        let (ix, iz) = (
            (((x.x - x0) / dx) as usize).min(nx - 1),
            (((x.z - wlo.z) / dx) as usize).min(nz - 1),
        );
        let t = &mut top[iz * nx + ix];
        *t = t.max(x.y);
    }
    let (mut lateral, mut residual) = (Vec::new(), Vec::new());
    for iz in 0..nz {
        let mut col: Vec<f64> = top[iz * nx..(iz + 1) * nx]
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        if col.len() < nx / 2 {
            continue;
        }
        col.sort_by(f64::total_cmp);
        lateral.push(wlo.z + (iz as f64 + 0.5) * dx);
        // A particle's centre sits half a spacing below the surface it represents.
        residual.push(model.surface_y - (col[col.len() / 2] + 0.5 * dx));
    }
    let k = (0..residual.len()).max_by(|&a, &b| residual[a].total_cmp(&residual[b]))?;
    let depth = residual[k];
    // The centre: the middle of the positions within 90 % of the deepest.
    let deep: Vec<f64> = (0..residual.len())
        .filter(|&j| residual[j] >= 0.9 * depth)
        .map(|j| lateral[j])
        .collect();
    let centre = deep.iter().sum::<f64>() / deep.len() as f64;
    let engaged = model.surface_y - (tool.position.y + tlo.y);
    Some(Groove {
        depth,
        centre,
        engaged,
        recovery: engaged - depth,
        length: x1 - x0,
        lateral,
        residual,
    })
}

#[cfg(test)]
mod groove_tests {
    use super::*;

    /// A 3-D scratch state made by hand: a flat block with a groove 0.6 um deep behind the
    /// tool, a few chip particles above it; the median along the cut reads the groove's depth
    /// and ignores the chip.
    #[test]
    fn the_groove_is_read_as_the_median_along_the_cut() {
        let loaded = crate::scenario::load(
            "grain-scratch",
            &[
                "workpiece.spacing=0.5e-6".into(),
                "workpiece.size=[30e-6, 3e-6, 12e-6]".into(),
                "kinematics.depth_of_cut=0.8e-6".into(),
                "tool.grain_triangles=1000".into(),
            ],
        )
        .unwrap();
        let (mut p, mut m) = crate::sim::build(&loaded.scenario, &loaded.base_dir).unwrap();
        // Move the tool to the front (-x) end, so the groove behind it spans most of the block.
        let t = m.tool.as_mut().unwrap();
        let (tlo, _) = t.mesh.bounds();
        t.position.x = -tlo.x - 10e-6;
        let top = m.surface_y;
        let zc = 6e-6;
        let mut chips = 0;
        for i in 0..p.len() {
            let x = &mut p.x[i];
            // Groove 0.6 um deep, 1.6 um wide at the bottom, 3.2 um at the surface, at z = 6 um.
            let depth = (0.6e-6 * (2.0 - (x.z - zc).abs() / 0.8e-6)).clamp(0.0, 0.6e-6);
            // Particle centres of the top layer sit half a spacing below the surface.
            let floor = top - 0.25e-6 - depth;
            if x.y > floor - 1e-9 {
                x.y = floor;
            }
            // Chip debris on a few columns above the groove.
            if (x.z - zc).abs() < 0.3e-6 && x.y > top - 0.8e-6 && chips < 6 && x.x > 20e-6 {
                x.y = top + 2e-6;
                chips += 1;
            }
        }
        let g = groove(&m, &p).expect("a groove behind the tool");
        assert!((g.depth - 0.6e-6).abs() < 0.05e-6, "depth {}", g.depth);
        assert!((g.centre - zc).abs() < 0.5e-6, "centre {}", g.centre);
        assert!((g.engaged - 0.8e-6).abs() < 1e-9, "engaged {}", g.engaged);
        assert!((g.recovery - (g.engaged - g.depth)).abs() < 1e-15);
        assert!(g.length > 10e-6);
        // Away from the groove the surface is uncut.
        assert!(g.residual.first().unwrap().abs() < 1e-9);
    }
}
