//! The grain descriptors of seed 001 (Sec. 2.2, Fig. 2), from the measured surface in the tool
//! frame (x along the cut, the tool moving toward -x; y height above the tip; z across):
//! protrusion, width, the width-to-height ratio r = width / h_cu of the cross-section at a depth
//! of cut h_cu, the flank radii of the cross-section projected along the cut, and the
//! cutting-edge radius along the edge.

use super::Grain;
use glam::DVec3;

#[derive(Debug, Clone)]
pub struct Report {
    /// Height of the tip above the measurement's zero plane (m).
    pub protrusion: f64,
    /// Width across the cut of the whole measured grain (m).
    pub width: f64,
    /// The grain's engagement at seed 001's four depths of cut.
    pub engagement: Vec<Engagement>,
    /// Flank radii of the projected cross-section, (side at -z, side at +z) (m).
    pub flank_radii: (Option<f64>, Option<f64>),
    /// Cutting-edge radius along the edge: (position across the cut, radius) (m, m).
    pub edge_radii: Vec<(f64, f64)>,
}

/// What a grain presses into the workpiece at one depth of cut, if the surface stayed where
/// it was (no pile-up, no elastic recovery).
#[derive(Debug, Clone, Copy)]
pub struct Engagement {
    /// Depth of cut (m).
    pub depth: f64,
    /// Engaged width across the cut (m).
    pub width: f64,
    /// Width-to-height ratio r = width / depth (seed 001, Sec. 2.2).
    pub ratio: f64,
    /// Cross-section of the groove, projected along the cut (m^2): the area the cutting
    /// force works against.
    pub section_area: f64,
    /// Plan-view footprint, projected on the workpiece surface (m^2): the area the normal
    /// force works against when all of it bears, as a flat riding on the groove floor does.
    pub footprint_area: f64,
    /// Longest extent of the footprint along the cut (m).
    pub contact_length: f64,
}

/// Circle through points by algebraic least squares (Kasa): the radius, if the fit is sound.
pub fn fit_circle(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 5 {
        return None;
    }
    // Centre the data for conditioning.
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let s = pts
        .iter()
        .map(|p| ((p.0 - mx).powi(2) + (p.1 - my).powi(2)).sqrt())
        .fold(0.0, f64::max)
        .max(1e-30);
    // Normal equations of [x y 1] (D E F) = -(x^2 + y^2).
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for p in pts {
        let (x, y) = ((p.0 - mx) / s, (p.1 - my) / s);
        let row = [x, y, 1.0];
        let rhs = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    if d.abs() < 1e-14 {
        return None;
    }
    let solve = |k: usize| {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        det(&m) / d
    };
    let (dd, ee, ff) = (solve(0), solve(1), solve(2));
    let r2 = dd * dd / 4.0 + ee * ee / 4.0 - ff;
    (r2 > 0.0).then(|| r2.sqrt() * s)
}

/// The envelope of `pts` projected along one axis: for each bin of `bin` width along `u`, the
/// lowest `y` (closest to the workpiece). Returns (u, y) sorted by u.
fn envelope(pts: &[(f64, f64)], bin: f64) -> Vec<(f64, f64)> {
    let mut m = std::collections::BTreeMap::<i64, f64>::new();
    for &(u, y) in pts {
        let k = (u / bin).round() as i64;
        let e = m.entry(k).or_insert(y);
        if y < *e {
            *e = y;
        }
    }
    m.into_iter().map(|(k, y)| (k as f64 * bin, y)).collect()
}

/// The rounded shoulder of a profile on the side where u is below (`low`) or above its lowest
/// point: the points whose slope |dy/du| lies between 0.05 (off the flat) and three quarters of
/// the flank's slope (the 90th percentile on that side), i.e. the arc between flat and flank
/// without the straight flank.
fn shoulder(profile: &[(f64, f64)], low: bool) -> Vec<(f64, f64)> {
    let Some(kmin) = (0..profile.len()).min_by(|&a, &b| profile[a].1.total_cmp(&profile[b].1))
    else {
        return Vec::new();
    };
    // Slopes over +-3 samples, so that surface roughness does not pass for curvature.
    // Only samples with W neighbours on both sides have a slope: a tip among the first or
    // last W samples (a flat map, a dome cut by the scan border) leaves that side empty.
    const W: usize = 3;
    let n = profile.len();
    if n < 2 * W + 1 {
        return Vec::new();
    }
    let range: Vec<usize> = if low {
        (W..kmin.min(n - W)).collect()
    } else {
        ((kmin + 1).max(W)..n - W).collect()
    };
    let slope = |k: usize| {
        ((profile[k + W].1 - profile[k - W].1) / (profile[k + W].0 - profile[k - W].0)).abs()
    };
    let mut slopes: Vec<f64> = range.iter().map(|&k| slope(k)).collect();
    if slopes.is_empty() {
        return Vec::new();
    }
    slopes.sort_by(f64::total_cmp);
    let flank = slopes[(slopes.len() * 9 / 10).min(slopes.len() - 1)];
    let top = (0.75 * flank).max(0.1);
    // Walk out from the tip: across the flat, then the first run of shoulder slopes that ends
    // on the flank (a run that falls back to the flat was roughness, and is dropped).
    let order: Vec<usize> = if low {
        range.into_iter().rev().collect()
    } else {
        range
    };
    let mut run = Vec::new();
    for k in order {
        let s = slope(k);
        if s >= top {
            if !run.is_empty() {
                return run;
            }
        } else if s >= 0.05 {
            run.push(profile[k]);
        } else {
            run.clear();
        }
    }
    Vec::new()
}

/// The grain's surface projected once along the cut and once onto the workpiece plane; the
/// engagement at any depth of cut is read from these.
pub struct Projections<'a> {
    surface: &'a [DVec3],
    bin: f64,
    /// The envelope over x of (z, y): the cross-section projected along the cut.
    cross: Vec<(f64, f64)>,
    /// The lowest y of each bin x bin cell of the (x, z) plane, keyed (x, z) in bins.
    plan: Vec<((i64, i64), f64)>,
}

impl<'a> Projections<'a> {
    /// `bin` is the sampling of the measurement (m).
    pub fn new(g: &'a Grain, bin: f64) -> Self {
        let s: &[DVec3] = &g.surface;
        let cross = envelope(&s.iter().map(|p| (p.z, p.y)).collect::<Vec<_>>(), bin);
        let mut plan = std::collections::HashMap::<(i64, i64), f64>::new();
        for p in s {
            let key = ((p.x / bin).round() as i64, (p.z / bin).round() as i64);
            let e = plan.entry(key).or_insert(p.y);
            *e = e.min(p.y);
        }
        Self {
            surface: s,
            bin,
            cross,
            plan: plan.into_iter().collect(),
        }
    }

    /// What the grain presses into the workpiece at depth of cut `depth` (m).
    pub fn engagement(&self, depth: f64) -> Engagement {
        let bin = self.bin;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in self.surface.iter().filter(|p| p.y <= depth) {
            lo = lo.min(p.z);
            hi = hi.max(p.z);
        }
        let width = if hi >= lo { hi - lo } else { 0.0 };
        let section_area = self
            .cross
            .iter()
            .map(|c| (depth - c.1).max(0.0) * bin)
            .sum();
        // Per strip across the cut, the extent along it of the cells below the depth.
        let mut cells = 0usize;
        let mut strips = std::collections::HashMap::<i64, (i64, i64)>::new();
        for &((i, k), _) in self.plan.iter().filter(|(_, y)| *y <= depth) {
            cells += 1;
            let e = strips.entry(k).or_insert((i, i));
            e.0 = e.0.min(i);
            e.1 = e.1.max(i);
        }
        let contact_length = strips
            .values()
            .map(|e| (e.1 - e.0 + 1) as f64 * bin)
            .fold(0.0, f64::max);
        Engagement {
            depth,
            width,
            ratio: width / depth,
            section_area,
            footprint_area: cells as f64 * bin * bin,
            contact_length,
        }
    }
}

/// What the grain presses into the workpiece at depth of cut `depth` (m); `bin` is the
/// sampling of the measurement (m).
pub fn engagement(g: &Grain, depth: f64, bin: f64) -> Engagement {
    Projections::new(g, bin).engagement(depth)
}

/// Descriptors of an imported grain; `bin` is the sampling of the measurement (m).
pub fn describe(g: &Grain, tip_height: f64, bin: f64) -> Report {
    let s: &[DVec3] = &g.surface;
    let (zlo, zhi) = s.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
        (a.0.min(p.z), a.1.max(p.z))
    });
    let proj = Projections::new(g, bin);
    let engagement = [0.2e-6, 0.5e-6, 1.0e-6, 1.5e-6]
        .iter()
        .map(|&d| proj.engagement(d))
        .collect();
    let flank_radii = (
        fit_circle(&shoulder(&proj.cross, true)),
        fit_circle(&shoulder(&proj.cross, false)),
    );
    // Along the edge: in each lateral strip engaged at 1.5 um, the longitudinal profile's
    // leading shoulder (the -x side, which meets the material first).
    let mut edge_radii = Vec::new();
    let strip = 4.0 * bin;
    let mut z = zlo;
    while z < zhi {
        let prof: Vec<(f64, f64)> = s
            .iter()
            .filter(|p| p.z >= z && p.z < z + strip && p.y <= 3e-6)
            .map(|p| (p.x, p.y))
            .collect();
        let env = envelope(&prof, bin);
        if env.iter().any(|e| e.1 <= 1.5e-6) {
            if let Some(r) = fit_circle(&shoulder(&env, true)) {
                edge_radii.push((z + 0.5 * strip, r));
            }
        }
        z += strip;
    }
    Report {
        protrusion: tip_height,
        width: zhi - zlo,
        engagement,
        flank_radii,
        edge_radii,
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let um = |v: f64| v * 1e6;
        writeln!(
            f,
            "protrusion (tip above the map's zero plane): {:.3} um",
            um(self.protrusion)
        )?;
        writeln!(f, "width across the cut: {:.3} um", um(self.width))?;
        for e in &self.engagement {
            writeln!(
                f,
                "at depth of cut {:.2} um: engaged width {:.3} um, width-to-height ratio r = {:.1}, groove section {:.3} um^2, footprint {:.1} um^2 ({:.2} um along the cut), footprint / section {:.1}",
                um(e.depth),
                um(e.width),
                e.ratio,
                e.section_area * 1e12,
                e.footprint_area * 1e12,
                um(e.contact_length),
                e.footprint_area / e.section_area.max(1e-30)
            )?;
        }
        let fr = |r: Option<f64>| r.map_or("not found".into(), |r| format!("{:.3} um", um(r)));
        writeln!(
            f,
            "flank radii of the projected cross-section: {} (-z side), {} (+z side)",
            fr(self.flank_radii.0),
            fr(self.flank_radii.1)
        )?;
        if self.edge_radii.is_empty() {
            writeln!(f, "cutting-edge radius: no strip fitted")?;
        } else {
            let mut r: Vec<f64> = self.edge_radii.iter().map(|e| e.1).collect();
            r.sort_by(f64::total_cmp);
            writeln!(
                f,
                "cutting-edge radius along the edge ({} strips): min {:.3}, median {:.3}, max {:.3} um",
                r.len(),
                um(r[0]),
                um(r[r.len() / 2]),
                um(r[r.len() - 1])
            )?;
            for (z, r) in &self.edge_radii {
                writeln!(f, "  z = {:+.2} um: r_edge = {:.3} um", um(*z), um(*r))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_fit_recovers_the_radius() {
        let pts: Vec<(f64, f64)> = (0..20)
            .map(|k| {
                let a = 0.1 * k as f64;
                (3e-6 * a.cos() + 1e-6, 3e-6 * a.sin() - 2e-6)
            })
            .collect();
        let r = fit_circle(&pts).unwrap();
        assert!((r - 3e-6).abs() < 1e-12, "{r}");
        assert!(fit_circle(&pts[..3]).is_none());
    }
}
