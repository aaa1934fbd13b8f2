//! Real grains: measured height maps (Alicona `.al3d`) and point clouds (`.xyz`/`.txt`/`.csv`,
//! `.ply`) turned into a closed tool mesh pointing into the workpiece, with the descriptors of
//! seed 001 (protrusion, width, width-to-height ratio at a depth of cut, flank radii, cutting-edge
//! radius along the edge).

pub mod al3d;
pub mod describe;
pub mod points;
pub mod solid;

use glam::DVec3;
use std::path::Path;

/// A height map: `rows` x `cols` heights (m) on a regular grid of `dx` x `dy`; `None` = hole.
/// Pixel (c, r) sits at (c dx, r dy); z points out of the surface, toward the microscope.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    pub cols: usize,
    pub rows: usize,
    pub dx: f64,
    pub dy: f64,
    pub z: Vec<Option<f64>>,
}

impl HeightMap {
    pub fn at(&self, c: usize, r: usize) -> Option<f64> {
        self.z[r * self.cols + c]
    }

    pub fn valid(&self) -> usize {
        self.z.iter().flatten().count()
    }

    pub fn max(&self) -> Option<f64> {
        self.z.iter().flatten().copied().reduce(f64::max)
    }

    /// Fill holes that do not reach the border of the map (dropouts inside the grain) by
    /// repeated averaging of their valid neighbours; invalid regions touching the border are
    /// outside the grain and stay holes. Returns the number of pixels filled.
    pub fn fill_holes(&mut self) -> usize {
        let (w, h) = (self.cols, self.rows);
        // Invalid pixels connected to the border.
        let mut outside = vec![false; w * h];
        let mut stack: Vec<usize> = (0..w * h)
            .filter(|&k| {
                let (c, r) = (k % w, k / w);
                self.z[k].is_none() && (c == 0 || r == 0 || c == w - 1 || r == h - 1)
            })
            .collect();
        while let Some(k) = stack.pop() {
            if outside[k] {
                continue;
            }
            outside[k] = true;
            let (c, r) = (k % w, k / w);
            for (dc, dr) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                if cc >= 0 && rr >= 0 && (cc as usize) < w && (rr as usize) < h {
                    let j = rr as usize * w + cc as usize;
                    if self.z[j].is_none() && !outside[j] {
                        stack.push(j);
                    }
                }
            }
        }
        let mut holes: Vec<usize> = (0..w * h)
            .filter(|&k| self.z[k].is_none() && !outside[k])
            .collect();
        let filled = holes.len();
        while !holes.is_empty() {
            let mut next = Vec::new();
            let mut set = Vec::new();
            for &k in &holes {
                let (c, r) = (k % w, k / w);
                let (mut sum, mut n) = (0.0, 0);
                for (dc, dr) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                    let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                    if cc >= 0 && rr >= 0 && (cc as usize) < w && (rr as usize) < h {
                        if let Some(v) = self.z[rr as usize * w + cc as usize] {
                            sum += v;
                            n += 1;
                        }
                    }
                }
                if n > 0 {
                    set.push((k, sum / n as f64));
                } else {
                    next.push(k);
                }
            }
            if set.is_empty() {
                break;
            }
            for (k, v) in set {
                self.z[k] = Some(v);
            }
            holes = next;
        }
        filled
    }

    /// `passes` passes of a 3x3 mean over valid pixels (measurement noise off the surface).
    pub fn smooth(&mut self, passes: usize) {
        let (w, h) = (self.cols, self.rows);
        for _ in 0..passes {
            let old = self.z.clone();
            for r in 0..h {
                for c in 0..w {
                    if old[r * w + c].is_none() {
                        continue;
                    }
                    let (mut sum, mut n) = (0.0, 0);
                    for rr in r.saturating_sub(1)..(r + 2).min(h) {
                        for cc in c.saturating_sub(1)..(c + 2).min(w) {
                            if let Some(v) = old[rr * w + cc] {
                                sum += v;
                                n += 1;
                            }
                        }
                    }
                    self.z[r * w + c] = Some(sum / n as f64);
                }
            }
        }
    }

    /// Average `k` x `k` blocks (a block with fewer than half its pixels valid is a hole).
    pub fn coarsen(&self, k: usize) -> HeightMap {
        if k <= 1 {
            return self.clone();
        }
        let (w, h) = (self.cols.div_ceil(k), self.rows.div_ceil(k));
        let mut z = Vec::with_capacity(w * h);
        for r in 0..h {
            for c in 0..w {
                let (mut sum, mut n, mut all) = (0.0, 0, 0);
                for rr in r * k..((r + 1) * k).min(self.rows) {
                    for cc in c * k..((c + 1) * k).min(self.cols) {
                        all += 1;
                        if let Some(v) = self.at(cc, rr) {
                            sum += v;
                            n += 1;
                        }
                    }
                }
                z.push((2 * n >= all && n > 0).then(|| sum / n as f64));
            }
        }
        HeightMap {
            cols: w,
            rows: h,
            dx: self.dx * k as f64,
            dy: self.dy * k as f64,
            z,
        }
    }
}

/// Which way the tool moves over the workpiece, in the measurement's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CutDirection {
    PlusX,
    MinusX,
    PlusY,
    MinusY,
}

impl CutDirection {
    pub fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "x" | "+x" => CutDirection::PlusX,
            "-x" => CutDirection::MinusX,
            "y" | "+y" => CutDirection::PlusY,
            "-y" => CutDirection::MinusY,
            _ => return Err(format!("cut direction `{s}`: allowed x, -x, y, -y")),
        })
    }

    /// (along the cut, across the cut) of a measurement-frame point, a proper rotation.
    pub fn split(self, x: f64, y: f64) -> (f64, f64) {
        match self {
            CutDirection::PlusY => (y, -x),
            CutDirection::MinusY => (-y, x),
            CutDirection::PlusX => (x, y),
            CutDirection::MinusX => (-x, -y),
        }
    }
}

/// Largest inclination of a mounted grain (deg).
pub const MAX_TILT_DEG: f64 = 30.0;

/// How a measurement becomes a tool.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Keep the part within this depth below the tip (m); seed 001 keeps the top part.
    pub crop_depth: f64,
    /// Largest triangle count of the closed mesh (the map is coarsened until it fits).
    pub triangles: usize,
    /// 3x3 smoothing passes.
    pub smooth: usize,
    /// Fill holes inside the grain (otherwise they stay open down to the crop plane).
    pub fill_holes: bool,
    pub cut_direction: CutDirection,
    /// Inclination of the mounted grain about the across-cut axis (rad): positive raises its
    /// trailing part (a clearance behind the lowest point), negative its leading part. The
    /// lowest point after tilting is the new tip.
    pub tilt: f64,
    /// Point clouds: metres per file unit.
    pub unit: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            crop_depth: 3e-6,
            triangles: 20_000,
            smooth: 0,
            fill_holes: true,
            cut_direction: CutDirection::PlusY,
            tilt: 0.0,
            unit: 1.0,
        }
    }
}

/// An imported grain: the closed mesh in the tool frame (tip at the origin pointing -y, cutting
/// along -x, across the cut along z) and the measured surface it came from.
#[derive(Debug, Clone)]
pub struct Grain {
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// The measured top surface in the tool frame (x along the cut, y height above the tip,
    /// z across), before cropping: what the descriptors are computed from.
    pub surface: Vec<DVec3>,
    /// Height of the tip in the measurement's frame (m): its protrusion above the zero plane.
    pub tip_height: f64,
    /// Sampling of the measurement (pixel size or mean point spacing, m).
    pub sampling: f64,
    /// Holes filled, coarsening factor used, source description.
    pub notes: Vec<String>,
}

impl Grain {
    pub fn report(&self) -> describe::Report {
        describe::describe(self, self.tip_height, self.sampling)
    }

    /// What it presses into the workpiece at a depth of cut (m).
    pub fn engagement(&self, depth: f64) -> describe::Engagement {
        describe::engagement(self, depth, self.sampling)
    }
}

/// Grains compiled into the binary, named `builtin:NAME` in `tool.mesh`.
pub const BUILTIN: &[(&str, &[u8])] = &[(
    "grain-trapezoid.al3d",
    include_bytes!("../../../assets/grains/grain-trapezoid.al3d"),
)];

/// A built-in grain by its `builtin:NAME`.
pub fn import_builtin(spec: &str, o: &ImportOptions) -> Result<Grain, String> {
    let name = spec.trim_start_matches("builtin:");
    let (_, data) = BUILTIN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
        format!(
            "tool.mesh = `{spec}`: no such built-in grain; built in: {}",
            BUILTIN
                .iter()
                .map(|(n, _)| format!("builtin:{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    import_al3d(data, spec, o)
}

/// An `.al3d` measurement's bytes to a tool.
pub fn import_al3d(data: &[u8], file: &str, o: &ImportOptions) -> Result<Grain, String> {
    check_options(o, file)?;
    al3d_grain(data, file, o)
}

/// [`import_al3d`] once the options are checked.
fn al3d_grain(data: &[u8], file: &str, o: &ImportOptions) -> Result<Grain, String> {
    let mut map = al3d::parse(data, file)?;
    let mut notes = vec![format!(
        "{file}: {} x {} pixels of {:.3} x {:.3} um, {} valid",
        map.cols,
        map.rows,
        map.dx * 1e6,
        map.dy * 1e6,
        map.valid()
    )];
    if o.fill_holes {
        notes.push(format!("{} hole pixels filled", map.fill_holes()));
    }
    map.smooth(o.smooth);
    solid::from_height_map(&map, o, file, notes)
}

fn check_options(o: &ImportOptions, file: &str) -> Result<(), String> {
    if !(o.crop_depth.is_finite() && o.crop_depth > 0.0) {
        return Err(format!(
            "{file}: crop depth {} m: must be > 0",
            o.crop_depth
        ));
    }
    if !(o.tilt.is_finite() && o.tilt.to_degrees().abs() <= MAX_TILT_DEG + 1e-9) {
        return Err(format!(
            "{file}: tilt {:.2} deg: allowed -{MAX_TILT_DEG} to {MAX_TILT_DEG} deg",
            o.tilt.to_degrees()
        ));
    }
    let max_smooth = crate::scenario::MAX_SMOOTH_PASSES;
    if o.smooth > max_smooth {
        return Err(format!(
            "{file}: {} smoothing passes: allowed 0 to {max_smooth} (each pass is a 3x3 mean; 10 already flattens features of 3 pixels)",
            o.smooth
        ));
    }
    if o.triangles < 64 {
        return Err(format!(
            "{file}: target of {} triangles: at least 64 are needed",
            o.triangles
        ));
    }
    Ok(())
}

/// Whether a path names a grain measurement (rather than a mesh).
pub fn is_measurement(path: &Path) -> bool {
    path.extension().is_some_and(|e| {
        matches!(
            e.to_string_lossy().to_ascii_lowercase().as_str(),
            "al3d" | "xyz" | "txt" | "csv" | "ply"
        )
    })
}

/// Read a measurement by its extension and make the tool of it.
pub fn import(path: &Path, o: &ImportOptions) -> Result<Grain, String> {
    let file = path.display().to_string();
    check_options(o, &file)?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "al3d" => {
            let data = std::fs::read(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
            al3d_grain(&data, &file, o)
        }
        "xyz" | "txt" | "csv" => {
            let pts = points::read_xyz(path, o.unit)?;
            solid::from_points(&pts, o, &file)
        }
        "ply" => {
            let pts = points::read_ply(path, o.unit)?;
            solid::from_points(&pts, o, &file)
        }
        _ => Err(format!(
            "{file}: unknown grain format `.{ext}`; allowed: .al3d (height map), .xyz/.txt/.csv or .ply (point cloud); meshes (.stl) go in tool.mesh"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tool::TriMesh;

    fn fixture() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d")
    }

    /// The outside fixture, imported as seed 001 did by hand: a closed tool within the budget,
    /// and the descriptors its README states (protrusion about 10 um, flank radius 3 um).
    #[test]
    fn the_fixture_grain_becomes_a_tool_with_its_stated_descriptors() {
        let o = ImportOptions {
            crop_depth: 3e-6,
            triangles: 8000,
            ..Default::default()
        };
        let g = import(&fixture(), &o).unwrap();
        assert!(g.triangles.len() <= 8000, "{}", g.triangles.len());
        let mesh = TriMesh::new(g.vertices.clone(), g.triangles.clone(), 1e-7).unwrap();
        let (lo, hi) = mesh.bounds();
        // The coarsened surface's lowest point lies within a block's averaging of the tip.
        assert!(lo.y >= 0.0 && lo.y < 0.1e-6, "{}", lo.y);
        assert!((hi.y - 3e-6).abs() < 1e-9, "{}", hi.y);
        // 24 um across the cut and 12 um along it at the flat, wider 3 um down the flanks.
        assert!(
            hi.z - lo.z > 24e-6 && hi.z - lo.z < 36e-6,
            "{}",
            hi.z - lo.z
        );
        assert!(
            hi.x - lo.x > 12e-6 && hi.x - lo.x < 24e-6,
            "{}",
            hi.x - lo.x
        );
        let r = g.report();
        assert!((r.protrusion - 1.0467e-5).abs() < 1e-9);
        let (a, b) = r.flank_radii;
        for f in [a.unwrap(), b.unwrap()] {
            assert!((f - 3e-6).abs() < 0.5e-6, "flank radius {f}");
        }
        // The engaged width grows with the depth of cut, the ratio r falls.
        for w in r.engagement.windows(2) {
            assert!(
                w[1].width >= w[0].width && w[1].ratio < w[0].ratio,
                "{:?}",
                r.engagement
            );
            assert!(
                w[1].section_area > w[0].section_area && w[1].footprint_area > w[0].footprint_area
            );
        }
        assert!(!r.edge_radii.is_empty());
        // Other cutting directions are proper rotations too: still a closed, outward mesh.
        for d in ["x", "-x", "-y"] {
            let o = ImportOptions {
                cut_direction: CutDirection::parse(d).unwrap(),
                triangles: 3000,
                ..Default::default()
            };
            let g = import(&fixture(), &o).unwrap();
            assert!(
                TriMesh::new(g.vertices, g.triangles, 1e-7)
                    .unwrap()
                    .volume()
                    > 0.0
            );
        }
    }

    #[test]
    fn unknown_formats_and_bad_options_are_refused() {
        let e = import(Path::new("grain.obj"), &ImportOptions::default()).unwrap_err();
        assert!(e.contains(".al3d"), "{e}");
        let o = ImportOptions {
            crop_depth: -1.0,
            ..Default::default()
        };
        assert!(import(&fixture(), &o).unwrap_err().contains("crop depth"));
        let o = ImportOptions {
            tilt: 0.6,
            ..Default::default()
        };
        let e = import(&fixture(), &o).unwrap_err();
        assert!(e.contains("tilt") && e.contains("30 deg"), "{e}");
    }
}

#[cfg(test)]
mod contact_tests {
    use super::*;
    use crate::tool::TriMesh;

    /// The full-resolution fixture grain (tens of thousands of triangles, sliver walls where the
    /// crop meets the flanks): the grid's signed distance agrees in sign with exact ray parity
    /// at points scattered around the surface, and its magnitude with the nearest vertex bound.
    #[test]
    fn signed_distance_on_a_big_sliver_rich_mesh_agrees_with_ray_parity() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d");
        let o = ImportOptions {
            crop_depth: 3e-6,
            triangles: 60_000,
            ..Default::default()
        };
        let g = import(&path, &o).unwrap();
        assert!(
            g.triangles.len() > 20_000,
            "{} triangles",
            g.triangles.len()
        );
        let radius = 0.5e-6;
        let mesh = TriMesh::new(g.vertices.clone(), g.triangles.clone(), radius).unwrap();
        let mut s = 0x2545f4914f6cdd1du64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut checked, mut inside) = (0, 0);
        for _ in 0..3000 {
            // A random vertex, pushed off the surface by up to 0.4 um in a random direction.
            let v = g.vertices[(rnd() * g.vertices.len() as f64) as usize % g.vertices.len()];
            let d = DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize_or_zero();
            let p = v + d * (0.05e-6 + 0.35e-6 * rnd());
            let Some(c) = mesh.query(p) else { continue };
            if c.distance.abs() < 1e-9 {
                continue; // on the surface: either answer is right
            }
            checked += 1;
            let truth = mesh.contains(p);
            inside += truth as usize;
            assert_eq!(
                c.distance < 0.0,
                truth,
                "sign at {p:?}: distance {:e}, ray parity says inside = {truth}",
                c.distance
            );
            assert!(c.distance.abs() <= (p - v).length() + 1e-12);
        }
        assert!(
            checked > 2000 && inside > 100 && checked - inside > 100,
            "{checked} {inside}"
        );
    }
}
