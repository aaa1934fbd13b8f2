//! From a measured surface to a closed tool: triangulate the top part (grid triangulation of a
//! height map, Delaunay for scattered points), keep the largest connected piece, close it with
//! side walls down to the crop plane and a flat bottom, and turn it into the tool frame.

use super::{Grain, HeightMap, ImportOptions};
use glam::DVec3;
use std::collections::HashMap;

/// The top surface in the measurement frame (x, y, z up) and its triangles, counter-clockwise
/// seen from +z.
struct Top {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

/// Keep the triangles of the largest edge-connected piece.
fn largest_piece(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(t);
        }
    }
    let mut piece = vec![usize::MAX; tris.len()];
    let mut sizes = Vec::new();
    for start in 0..tris.len() {
        if piece[start] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        let mut n = 0;
        let mut stack = vec![start];
        piece[start] = id;
        while let Some(t) = stack.pop() {
            n += 1;
            let tri = tris[t];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                for &u in &by_edge[&(a.min(b), a.max(b))] {
                    if piece[u] == usize::MAX {
                        piece[u] = id;
                        stack.push(u);
                    }
                }
            }
        }
        sizes.push(n);
    }
    let Some(best) = (0..sizes.len()).max_by_key(|&k| sizes[k]) else {
        return Vec::new();
    };
    tris.iter()
        .zip(&piece)
        .filter(|(_, &p)| p == best)
        .map(|(t, _)| *t)
        .collect()
}

/// The boundary edges of a triangle set, as directed edges a -> b with no twin b -> a, sorted.
fn boundary_edges(tris: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut directed = std::collections::HashSet::new();
    for t in tris {
        for k in 0..3 {
            directed.insert((t[k], t[(k + 1) % 3]));
        }
    }
    let mut edges: Vec<(u32, u32)> = directed
        .iter()
        .filter(|&&(a, b)| !directed.contains(&(b, a)))
        .copied()
        .collect();
    edges.sort_unstable();
    edges
}

/// Triangles of the closed mesh [`close`] makes of a piece: top, bottom and two per wall.
fn closed_triangle_count(piece: &[[u32; 3]]) -> usize {
    2 * piece.len() + 2 * boundary_edges(piece).len()
}

/// Close a top surface (one connected piece): the same triangles reversed on the plane `z0` as
/// the bottom, and a wall quad under every boundary edge. Returns vertices and outward
/// triangles (measurement frame).
fn close(top: &Top, z0: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    // Renumber the vertices the piece uses: top k, bottom k + n.
    let mut index = vec![u32::MAX; top.vertices.len()];
    let mut verts = Vec::new();
    for t in &top.triangles {
        for &v in t {
            if index[v as usize] == u32::MAX {
                index[v as usize] = verts.len() as u32;
                verts.push(top.vertices[v as usize]);
            }
        }
    }
    let n = verts.len() as u32;
    let bottom: Vec<[f64; 3]> = verts.iter().map(|v| [v[0], v[1], z0]).collect();
    verts.extend(bottom);
    let tris: Vec<[u32; 3]> = top
        .triangles
        .iter()
        .map(|t| t.map(|v| index[v as usize]))
        .collect();
    let mut out = Vec::with_capacity(tris.len() * 2 + 64);
    for t in &tris {
        out.push(*t);
        out.push([t[0] + n, t[2] + n, t[1] + n]);
    }
    for (a, b) in boundary_edges(&tris) {
        out.push([b, a, a + n]);
        out.push([b, a + n, b + n]);
    }
    (verts, out)
}

/// Measurement frame to tool frame: tip at the origin pointing -y, travel along -x, across the
/// cut along z (a proper rotation, so triangle orientation is kept).
fn to_tool(v: [f64; 3], tip: [f64; 3], o: &ImportOptions) -> DVec3 {
    let (a, b) = o.cut_direction.split(v[0] - tip[0], v[1] - tip[1]);
    DVec3::new(-a, tip[2] - v[2], -b)
}

/// A tool-frame point turned by `tilt` (rad) about the across-cut axis through the tip:
/// positive raises the trailing side (+x). A proper rotation, so orientation is kept.
fn tilted(v: DVec3, tilt: f64) -> DVec3 {
    let (s, c) = tilt.sin_cos();
    DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn finish(
    top: Top,
    surface: &[[f64; 3]],
    tip: [f64; 3],
    o: &ImportOptions,
    notes: Vec<String>,
    sampling: f64,
) -> Grain {
    let z0 = tip[2] - o.crop_depth;
    let (verts, triangles) = close(&top, z0);
    let mount = |v: [f64; 3]| tilted(to_tool(v, tip, o), o.tilt);
    let vs: Vec<DVec3> = verts.iter().map(|&v| mount(v)).collect();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for v in &vs {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    // A tilted grain's new tip: the lowest measured point of the kept part (0 untilted).
    let tip_y = surface
        .iter()
        .filter(|v| v[2] > z0)
        .map(|&v| mount(v).y)
        .fold(f64::INFINITY, f64::min);
    // Centre the tool laterally and along the cut on its cropped footprint.
    let shift = DVec3::new(0.5 * (lo.x + hi.x), tip_y, 0.5 * (lo.z + hi.z));
    Grain {
        vertices: vs.iter().map(|v| *v - shift).collect(),
        triangles,
        surface: surface.iter().map(|&v| mount(v) - shift).collect(),
        tip_height: tip[2],
        sampling,
        notes,
    }
}

fn top_of_map(map: &HeightMap, z_cut: f64) -> Top {
    let (w, h) = (map.cols, map.rows);
    // Strictly above the crop plane: a pixel on it would make zero-height walls, whose
    // degenerate triangles the mesh drops, and the tool would not close.
    let keep = |c: usize, r: usize| map.at(c, r).filter(|&z| z > z_cut);
    let mut vertices = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            vertices.push([
                c as f64 * map.dx,
                r as f64 * map.dy,
                map.at(c, r).unwrap_or(0.0),
            ]);
        }
    }
    let id = |c: usize, r: usize| (r * w + c) as u32;
    let mut triangles = Vec::new();
    for r in 0..h.saturating_sub(1) {
        for c in 0..w.saturating_sub(1) {
            if keep(c, r).is_some()
                && keep(c + 1, r).is_some()
                && keep(c, r + 1).is_some()
                && keep(c + 1, r + 1).is_some()
            {
                triangles.push([id(c, r), id(c + 1, r), id(c + 1, r + 1)]);
                triangles.push([id(c, r), id(c + 1, r + 1), id(c, r + 1)]);
            }
        }
    }
    Top {
        vertices,
        triangles,
    }
}

pub fn from_height_map(
    map: &HeightMap,
    o: &ImportOptions,
    file: &str,
    mut notes: Vec<String>,
) -> Result<Grain, String> {
    let tip_z = map
        .max()
        .ok_or_else(|| format!("{file}: the height map has no valid pixel"))?;
    let z_cut = tip_z - o.crop_depth;
    // Coarsen until the closed mesh fits the triangle budget.
    let mut k = 1;
    let (coarse, top) = loop {
        let m = map.coarsen(k);
        let mut top = top_of_map(&m, z_cut);
        top.triangles = largest_piece(&top.triangles);
        if closed_triangle_count(&top.triangles) <= o.triangles || m.cols < 4 || m.rows < 4 {
            break (m, top);
        }
        k += 1;
    };
    if top.triangles.is_empty() {
        let valid = map.valid();
        if valid < 4 || map.cols < 2 || map.rows < 2 {
            return Err(format!(
                "{file}: {} x {} pixels with {valid} valid: a height map needs at least 2 x 2 neighbouring valid pixels to make a surface",
                map.cols, map.rows
            ));
        }
        return Err(format!(
            "{file}: no 2 x 2 block of valid pixels lies within {:.3} um of the tip at this resolution (the grain is a spike, or its pixels are scattered among holes); raise the crop depth or the triangle count",
            o.crop_depth * 1e6
        ));
    }
    if k > 1 {
        notes.push(format!(
            "coarsened {k}x{k} to fit {} triangles ({:.3} um pixels)",
            o.triangles,
            coarse.dx * 1e6
        ));
    }
    // The tip: the highest pixel of the full-resolution map.
    let kmax = (0..map.z.len())
        .max_by(|&a, &b| {
            map.z[a]
                .unwrap_or(f64::MIN)
                .total_cmp(&map.z[b].unwrap_or(f64::MIN))
        })
        .unwrap();
    let tip = [
        (kmax % map.cols) as f64 * map.dx,
        (kmax / map.cols) as f64 * map.dy,
        tip_z,
    ];
    let surface: Vec<[f64; 3]> = (0..map.z.len())
        .filter_map(|k| {
            map.z[k].map(|z| {
                [
                    (k % map.cols) as f64 * map.dx,
                    (k / map.cols) as f64 * map.dy,
                    z,
                ]
            })
        })
        .collect();
    Ok(finish(top, &surface, tip, o, notes, map.dx.max(map.dy)))
}

pub fn from_points(pts: &[[f64; 3]], o: &ImportOptions, file: &str) -> Result<Grain, String> {
    let tip = *pts
        .iter()
        .max_by(|a, b| a[2].total_cmp(&b[2]))
        .ok_or_else(|| format!("{file}: no points"))?;
    if pts.len() < 3 {
        return Err(format!(
            "{file}: only {} point(s): a point cloud needs at least 3 points (a grain measurement has thousands)",
            pts.len()
        ));
    }
    let z_cut = tip[2] - o.crop_depth;
    let kept: Vec<[f64; 3]> = pts.iter().copied().filter(|p| p[2] > z_cut).collect();
    if kept.len() < 3 {
        return Err(format!(
            "{file}: fewer than 3 points within {:.3} um of the tip; raise the crop depth",
            o.crop_depth * 1e6
        ));
    }
    // Decimate by binning: the highest point of each bin, bins sized so that the closed mesh
    // (about four triangles per point) fits the budget.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &kept {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut notes = vec![format!(
        "{file}: {} points, {} within the crop depth",
        pts.len(),
        kept.len()
    )];
    let target = (o.triangles / 4).max(16);
    let kept = if kept.len() > target {
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-30);
        let mut s = (area / target as f64).sqrt();
        loop {
            let mut bins: HashMap<(i64, i64), [f64; 3]> = HashMap::new();
            for p in &kept {
                let key = (
                    ((p[0] - lo[0]) / s).floor() as i64,
                    ((p[1] - lo[1]) / s).floor() as i64,
                );
                let e = bins.entry(key).or_insert(*p);
                if p[2] > e[2] {
                    *e = *p;
                }
            }
            if bins.len() <= target {
                let mut v: Vec<[f64; 3]> = bins.into_values().collect();
                v.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
                notes.push(format!(
                    "decimated to {} points on a {:.3} um grid",
                    v.len(),
                    s * 1e6
                ));
                break v;
            }
            s *= 1.15;
        }
    } else {
        kept
    };
    let d_pts: Vec<delaunator::Point> = kept
        .iter()
        .map(|p| delaunator::Point { x: p[0], y: p[1] })
        .collect();
    let d = delaunator::triangulate(&d_pts);
    let mut tris: Vec<[u32; 3]> = d
        .triangles
        .chunks_exact(3)
        .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32])
        .collect();
    if tris.is_empty() {
        return Err(format!(
            "{file}: the points are collinear in plan view; no surface can be triangulated"
        ));
    }
    // Drop long-edged triangles (the convex hull over concave outlines and gaps).
    let len = |a: u32, b: u32| {
        let (p, q) = (kept[a as usize], kept[b as usize]);
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
    };
    let mut edges: Vec<f64> = tris
        .iter()
        .flat_map(|t| [len(t[0], t[1]), len(t[1], t[2]), len(t[2], t[0])])
        .collect();
    edges.sort_by(f64::total_cmp);
    let limit = 3.0 * edges[edges.len() / 2];
    tris.retain(|t| {
        len(t[0], t[1]) <= limit && len(t[1], t[2]) <= limit && len(t[2], t[0]) <= limit
    });
    // Counter-clockwise seen from +z.
    for t in &mut tris {
        let (a, b, c) = (
            kept[t[0] as usize],
            kept[t[1] as usize],
            kept[t[2] as usize],
        );
        let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if cross < 0.0 {
            t.swap(1, 2);
        }
    }
    let top = Top {
        vertices: kept.clone(),
        triangles: largest_piece(&tris),
    };
    if top.triangles.is_empty() {
        return Err(format!(
            "{file}: the points within {:.3} um of the tip make no connected surface (too sparse or scattered in plan view)",
            o.crop_depth * 1e6
        ));
    }
    let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-30);
    let spacing = (area / pts.len().max(1) as f64).sqrt();
    Ok(finish(top, pts, tip, o, notes, spacing))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tool::TriMesh;

    fn dome(cols: usize, rows: usize) -> HeightMap {
        let (cx, cy) = (cols as f64 / 2.0, rows as f64 / 2.0);
        HeightMap {
            cols,
            rows,
            dx: 1e-7,
            dy: 1e-7,
            z: (0..cols * rows)
                .map(|k| {
                    let (x, y) = ((k % cols) as f64 - cx, (k / cols) as f64 - cy);
                    let r2 = (x * x + y * y) / (cx * cx);
                    (r2 < 1.0).then_some(2e-6 * (1.0 - r2))
                })
                .collect(),
        }
    }

    #[test]
    fn a_height_map_becomes_a_closed_tool_pointing_down() {
        let o = ImportOptions {
            crop_depth: 1e-6,
            ..Default::default()
        };
        let g = from_height_map(&dome(41, 41), &o, "dome", vec![]).unwrap();
        let mesh = TriMesh::new(g.vertices.clone(), g.triangles.clone(), 1e-7)
            .expect("a closed, outward mesh");
        assert!(mesh.volume() > 0.0);
        let ymin = g.vertices.iter().map(|v| v.y).fold(f64::MAX, f64::min);
        let ymax = g.vertices.iter().map(|v| v.y).fold(f64::MIN, f64::max);
        assert!(ymin.abs() < 1e-12, "the tip is at y = 0: {ymin}");
        assert!(
            (ymax - 1e-6).abs() < 1e-9,
            "cropped 1 um above the tip: {ymax}"
        );
        // Inside just above the tip, outside below it.
        assert!(mesh.contains(DVec3::new(0.0, 0.5e-6, 0.0)));
        assert!(!mesh.contains(DVec3::new(0.0, -0.1e-6, 0.0)));
    }

    /// A V-shaped ridge 10 um along the cut, flanks of slope 1/2 (and pixels exactly on the crop
    /// plane, which must not stop the tool closing): at depth d the groove section
    /// is d^2 / (1/2) and, level, the footprint is the ridge's whole length times 4 d; tilted by
    /// 5 degrees (trailing end up) only d / tan 5 deg of it bears, and the tip moves to the
    /// leading end.
    #[test]
    fn engagement_of_a_ridge_level_and_tilted() {
        let (cols, rows, dx) = (81, 101, 1e-7);
        let map = HeightMap {
            cols,
            rows,
            dx,
            dy: dx,
            z: (0..cols * rows)
                .map(|k| Some(-0.5 * ((k % cols) as f64 - 40.0).abs() * dx))
                .collect(),
        };
        let d = 0.5e-6;
        let near = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs();
        for tilt_deg in [0.0f64, 5.0] {
            let o = ImportOptions {
                crop_depth: 1.5e-6,
                triangles: 200_000,
                tilt: tilt_deg.to_radians(),
                ..Default::default()
            };
            let g = from_height_map(&map, &o, "ridge", vec![]).unwrap();
            let mesh = TriMesh::new(g.vertices.clone(), g.triangles.clone(), 1e-7).unwrap();
            assert!(mesh.volume() > 0.0);
            let (lo, hi) = mesh.bounds();
            assert!(lo.y.abs() < 1e-12, "tip at y = 0: {}", lo.y);
            let e = g.report().engagement[1];
            assert_eq!(e.depth, d);
            assert!(near(e.width, 4.0 * d, 0.1), "{tilt_deg}: width {}", e.width);
            assert!(
                near(e.section_area, 2.0 * d * d, 0.1),
                "{tilt_deg}: section {}",
                e.section_area
            );
            if tilt_deg == 0.0 {
                assert!(near(e.contact_length, 10e-6, 0.03), "{}", e.contact_length);
                assert!(near(e.footprint_area, 10e-6 * 4.0 * d, 0.1));
            } else {
                let l = d / tilt_deg.to_radians().tan();
                assert!(
                    near(e.contact_length, l, 0.05),
                    "{} vs {l}",
                    e.contact_length
                );
                // A triangle in plan: half of length x width.
                assert!(
                    near(e.footprint_area, 0.5 * l * 4.0 * d, 0.15),
                    "{}",
                    e.footprint_area
                );
                // The tip is the leading end (-x); the trailing end is raised.
                let tip = g
                    .vertices
                    .iter()
                    .min_by(|a, b| a.y.total_cmp(&b.y))
                    .unwrap();
                assert!(tip.x < lo.x + 0.2e-6, "tip at x = {}", tip.x);
                let trail = g
                    .surface
                    .iter()
                    .filter(|v| v.x > hi.x - 0.2e-6)
                    .map(|v| v.y)
                    .fold(f64::INFINITY, f64::min);
                assert!(trail > 0.8e-6, "trailing end {trail}");
            }
        }
    }

    #[test]
    fn the_triangle_budget_coarsens_the_map() {
        let o = ImportOptions {
            crop_depth: 1.5e-6,
            triangles: 800,
            ..Default::default()
        };
        let g = from_height_map(&dome(81, 81), &o, "dome", vec![]).unwrap();
        assert!(g.triangles.len() <= 800, "{}", g.triangles.len());
        assert!(g.triangles.len() > 200, "{}", g.triangles.len());
        TriMesh::new(g.vertices, g.triangles, 1e-7).unwrap();
    }

    #[test]
    fn scattered_points_are_triangulated_and_closed() {
        // A dome sampled at jittered points, with a concave bite out of it.
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 10_000.0
        };
        for _ in 0..3000 {
            let (x, y) = (rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0);
            let r2 = x * x + y * y;
            if r2 < 1.0 && !(x > 0.3 && y.abs() < 0.2) {
                pts.push([x * 4e-6, y * 4e-6, 2e-6 * (1.0 - r2)]);
            }
        }
        let o = ImportOptions {
            crop_depth: 1.5e-6,
            triangles: 4000,
            ..Default::default()
        };
        let g = from_points(&pts, &o, "cloud").unwrap();
        assert!(g.triangles.len() <= 4000 + 400, "{}", g.triangles.len());
        let mesh = TriMesh::new(g.vertices, g.triangles, 1e-7).expect("closed");
        assert!(mesh.volume() > 0.0);
    }
}
