//! Closed triangle meshes with signed distance by angle-weighted pseudonormals
//! (Bærentzen & Aanæs 2005) and a uniform grid for fast queries.

use glam::{DVec3, IVec3};
use std::collections::HashMap;

#[derive(Debug, Clone)]
pub struct TriMesh {
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    face_normal: Vec<DVec3>,
    /// Pseudonormal of edge k of triangle t at index 3 t + k (edge k runs from vertex k to k+1).
    edge_normal: Vec<DVec3>,
    vertex_normal: Vec<DVec3>,
    grid: Grid,
}

#[derive(Debug, Clone, Default)]
struct Grid {
    /// Triangles within this distance of a cell are listed in it (m).
    radius: f64,
    lo: DVec3,
    cell: f64,
    dims: IVec3,
    start: Vec<u32>,
    items: Vec<u32>,
    /// Each triangle's bounding box (lo, hi), for skipping the triangles of a cell that cannot
    /// be closer than the best one found so far.
    tri_box: Vec<(DVec3, DVec3)>,
}

/// A point's relation to the mesh surface.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Signed distance (m): negative inside the tool.
    pub distance: f64,
    /// Outward unit normal of the surface at the closest point.
    pub normal: DVec3,
    pub closest: DVec3,
}

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("the mesh is not closed: edge ({0}, {1}) belongs to {2} triangle(s), a closed surface needs exactly 2")]
    NotClosed(u32, u32, usize),
    #[error("the mesh has a non-finite vertex coordinate at vertex {0}")]
    NonFinite(usize),
    #[error(
        "the mesh encloses no volume (signed volume {0:e} m^3); check its orientation and units"
    )]
    NoVolume(f64),
}

impl TriMesh {
    /// Build from vertices and counter-clockwise (outward) triangles. `query_radius` is the
    /// largest distance at which contact queries must be exact (m).
    pub fn new(
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        query_radius: f64,
    ) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(MeshError::NonFinite(i));
        }
        let mut triangles = triangles;
        triangles.retain(|t| {
            let (a, b, c) = (
                vertices[t[0] as usize],
                vertices[t[1] as usize],
                vertices[t[2] as usize],
            );
            (b - a).cross(c - a).length_squared() > 0.0
        });
        let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push(ti);
            }
        }
        if let Some(((a, b), f)) = edges.iter().find(|(_, f)| f.len() != 2) {
            return Err(MeshError::NotClosed(*a, *b, f.len()));
        }
        let face_normal: Vec<DVec3> = triangles
            .iter()
            .map(|t| {
                let (a, b, c) = tri(&vertices, t);
                (b - a).cross(c - a).normalize()
            })
            .collect();
        let volume: f64 = triangles
            .iter()
            .map(|t| {
                let (a, b, c) = tri(&vertices, t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        if volume <= 0.0 {
            return Err(MeshError::NoVolume(volume));
        }
        let mut edge_normal = vec![DVec3::ZERO; triangles.len() * 3];
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let f = &edges[&(a.min(b), a.max(b))];
                edge_normal[3 * ti + k] = (face_normal[f[0]] + face_normal[f[1]]).normalize();
            }
        }
        let mut vertex_normal = vec![DVec3::ZERO; vertices.len()];
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let p = vertices[t[k] as usize];
                let e1 = (vertices[t[(k + 1) % 3] as usize] - p).normalize();
                let e2 = (vertices[t[(k + 2) % 3] as usize] - p).normalize();
                let angle = e1.dot(e2).clamp(-1.0, 1.0).acos();
                vertex_normal[t[k] as usize] += face_normal[ti] * angle;
            }
        }
        for n in &mut vertex_normal {
            *n = n.normalize_or_zero();
        }
        let mut mesh = TriMesh {
            vertices,
            triangles,
            face_normal,
            edge_normal,
            vertex_normal,
            grid: Grid::default(),
        };
        mesh.build_grid(query_radius);
        Ok(mesh)
    }

    pub fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        (lo, hi)
    }

    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = tri(&self.vertices, t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    fn build_grid(&mut self, query_radius: f64) {
        let (lo, hi) = self.bounds();
        let lo = lo - DVec3::splat(query_radius);
        let hi = hi + DVec3::splat(query_radius);
        let ext = hi - lo;
        // Aim for about 4 triangles per cell, never cells smaller than the query radius.
        let target = (self.triangles.len() as f64 / 4.0).max(1.0);
        let vol = ext.x.max(1e-30) * ext.y.max(1e-30) * ext.z.max(1e-30);
        let mut cell = (vol / target)
            .cbrt()
            .max(query_radius)
            .max(ext.max_element() / 256.0);
        if !(cell.is_finite() && cell > 0.0) {
            cell = ext.max_element().max(1e-12);
        }
        let dims = (ext / cell).ceil().as_ivec3().max(IVec3::ONE);
        let total = (dims.x * dims.y * dims.z) as usize;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); total];
        let tri_box: Vec<(DVec3, DVec3)> = self
            .triangles
            .iter()
            .map(|t| {
                let (a, b, c) = tri(&self.vertices, t);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        for (ti, t) in self.triangles.iter().enumerate() {
            let (a, b, c) = tri(&self.vertices, t);
            let tlo = a.min(b).min(c) - DVec3::splat(query_radius);
            let thi = a.max(b).max(c) + DVec3::splat(query_radius);
            let c0 = ((tlo - lo) / cell)
                .floor()
                .as_ivec3()
                .clamp(IVec3::ZERO, dims - 1);
            let c1 = ((thi - lo) / cell)
                .floor()
                .as_ivec3()
                .clamp(IVec3::ZERO, dims - 1);
            for z in c0.z..=c1.z {
                for y in c0.y..=c1.y {
                    for x in c0.x..=c1.x {
                        lists[(x + dims.x * (y + dims.y * z)) as usize].push(ti as u32);
                    }
                }
            }
        }
        let mut start = Vec::with_capacity(total + 1);
        let mut items = Vec::new();
        start.push(0);
        for l in lists {
            items.extend(l);
            start.push(items.len() as u32);
        }
        self.grid = Grid {
            radius: query_radius,
            lo,
            cell,
            dims,
            start,
            items,
            tri_box,
        };
    }

    /// Signed distance and normal for a point within the query radius of the surface;
    /// None when no triangle is that close.
    pub fn query(&self, p: DVec3) -> Option<Contact> {
        self.query_in_cell(p, true)
    }

    /// [`TriMesh::query`], with `prune` skipping the cell's triangles that cannot be closer
    /// than the best so far (off only to test that skipping changes nothing).
    fn query_in_cell(&self, p: DVec3, prune: bool) -> Option<Contact> {
        let g = &self.grid;
        let c = ((p - g.lo) / g.cell).floor().as_ivec3();
        if c.cmplt(IVec3::ZERO).any() || c.cmpge(g.dims).any() {
            return None;
        }
        let l = (c.x + g.dims.x * (c.y + g.dims.y * c.z)) as usize;
        let cands = &g.items[g.start[l] as usize..g.start[l + 1] as usize];
        let mut best: Option<(f64, DVec3, DVec3)> = None;
        // The squared distance to a triangle's bounding box is a lower bound of the distance
        // to the triangle: a triangle whose bound exceeds the best distance so far (with a
        // margin far above rounding) could not replace it, so the answer is the one the full
        // scan gives, bit for bit.
        let tiny = (1e-12 * g.cell) * (1e-12 * g.cell);
        for &ti in cands {
            if let Some((b2, _, _)) = best.filter(|_| prune) {
                let (lo, hi) = g.tri_box[ti as usize];
                let out = (lo - p).max(p - hi).max(DVec3::ZERO);
                if out.length_squared() > b2 * (1.0 + 1e-9) + tiny {
                    continue;
                }
            }
            let t = &self.triangles[ti as usize];
            let (q, feature) = closest_on_triangle(p, tri(&self.vertices, t));
            let d2 = (p - q).length_squared();
            if best.is_none_or(|b| d2 < b.0) {
                let pn = match feature {
                    Feature::Face => self.face_normal[ti as usize],
                    Feature::Edge(k) => self.edge_normal[3 * ti as usize + k],
                    Feature::Vertex(k) => self.vertex_normal[t[k] as usize],
                };
                best = Some((d2, q, pn));
            }
        }
        let (d2, q, pn) = best?;
        let d = d2.sqrt();
        let inside = (p - q).dot(pn) < 0.0;
        let normal = if d > 1e-12 * g.cell {
            let n = (p - q) / d;
            if inside {
                -n
            } else {
                n
            }
        } else {
            pn
        };
        Some(Contact {
            distance: if inside { -d } else { d },
            normal,
            closest: q,
        })
    }

    /// Exact inside test by ray parity along a slightly skewed ray (for checks, not the hot path).
    pub fn contains(&self, p: DVec3) -> bool {
        let dir = DVec3::new(0.5773, 0.5774, 0.5775).normalize();
        let mut hits = 0;
        for t in &self.triangles {
            let (a, b, c) = tri(&self.vertices, t);
            if ray_hits_triangle(p, dir, a, b, c) {
                hits += 1;
            }
        }
        hits % 2 == 1
    }

    /// Ten vec4 per triangle for the GPU contact pass: the three vertices, the face normal,
    /// the three edge pseudonormals (edges a-b, b-c, c-a... in the order the closest-point
    /// features are numbered: ab, bc, ca) and the three vertex pseudonormals.
    pub fn gpu_records(&self) -> Vec<[f32; 4]> {
        let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        let mut out = Vec::with_capacity(10 * self.triangles.len());
        for (ti, t) in self.triangles.iter().enumerate() {
            for &k in t {
                out.push(v4(self.vertices[k as usize]));
            }
            out.push(v4(self.face_normal[ti]));
            for k in 0..3 {
                out.push(v4(self.edge_normal[3 * ti + k]));
            }
            for &k in t {
                out.push(v4(self.vertex_normal[k as usize]));
            }
        }
        out
    }

    /// The triangle grid for the GPU contact pass, to append after [`TriMesh::gpu_records`]:
    /// `[lo.xyz, cell]`, `[dims.xyz (u32 bits), radius]`, then the cell start offsets
    /// (cells + 1) and the triangle lists as u32 bits, four per vec4.
    pub fn gpu_grid(&self) -> Vec<[f32; 4]> {
        let g = &self.grid;
        let mut out = vec![
            [g.lo.x as f32, g.lo.y as f32, g.lo.z as f32, g.cell as f32],
            [
                f32::from_bits(g.dims.x as u32),
                f32::from_bits(g.dims.y as u32),
                f32::from_bits(g.dims.z as u32),
                g.radius as f32,
            ],
        ];
        let words: Vec<u32> = g.start.iter().chain(&g.items).copied().collect();
        for chunk in words.chunks(4) {
            let mut v = [0.0f32; 4];
            for (k, w) in chunk.iter().enumerate() {
                v[k] = f32::from_bits(*w);
            }
            out.push(v);
        }
        out
    }

    pub fn translated(&self, by: DVec3) -> Vec<DVec3> {
        self.vertices.iter().map(|v| *v + by).collect()
    }
}

fn tri(v: &[DVec3], t: &[u32; 3]) -> (DVec3, DVec3, DVec3) {
    (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize])
}

#[derive(Debug, Clone, Copy)]
enum Feature {
    Face,
    /// Edge k from vertex k to vertex k+1.
    Edge(usize),
    Vertex(usize),
}

/// Closest point on triangle abc to p (Ericson 2005, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: DVec3, (a, b, c): (DVec3, DVec3, DVec3)) -> (DVec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

/// Möller-Trumbore ray/triangle intersection for t > 0.
fn ray_hits_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let e1 = b - a;
    let e2 = c - a;
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let tv = o - a;
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    e2.dot(qv) * inv > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tool::box_mesh;

    #[test]
    fn signed_distance_of_a_box() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, 0.3);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        let c = m.query(DVec3::new(0.5, 0.5, 1.1)).unwrap();
        assert!((c.distance - 0.1).abs() < 1e-12);
        assert!((c.normal - DVec3::Z).length() < 1e-12);
        let c = m.query(DVec3::new(0.5, 0.9, 0.5)).unwrap();
        assert!((c.distance + 0.1).abs() < 1e-12, "{c:?}");
        assert!((c.normal - DVec3::Y).length() < 1e-12);
        // Near an edge and a corner, outside.
        let c = m.query(DVec3::new(1.1, 1.1, 0.5)).unwrap();
        assert!((c.distance - 0.02f64.sqrt()).abs() < 1e-12);
        let c = m.query(DVec3::new(-0.1, -0.1, -0.1)).unwrap();
        assert!(c.distance > 0.0);
        assert!(m.contains(DVec3::splat(0.5)));
        assert!(!m.contains(DVec3::splat(1.5)));
    }

    /// Skipping the triangles whose bounding box lies farther than the best one so far gives
    /// the full scan's answer bit for bit, at points around a faceted cylinder (many
    /// triangles per cell, near-ties at its edges).
    #[test]
    fn pruned_queries_are_the_full_scan_bit_for_bit() {
        let profile: Vec<glam::DVec2> = (0..48)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 48.0;
                glam::DVec2::new(a.cos(), a.sin())
            })
            .collect();
        let m = crate::tool::parametric::extrude(&profile, 2.0, 0.4).unwrap();
        let mut s: u64 = 11;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut found = 0;
        for _ in 0..4000 {
            let p = DVec3::new(2.8 * r() - 1.4, 2.8 * r() - 1.4, 2.8 * r() - 1.4);
            let (a, b) = (m.query_in_cell(p, true), m.query_in_cell(p, false));
            match (a, b) {
                (Some(a), Some(b)) => {
                    assert_eq!(a.distance.to_bits(), b.distance.to_bits(), "{p}");
                    assert_eq!(a.normal, b.normal, "{p}");
                    assert_eq!(a.closest, b.closest, "{p}");
                    found += 1;
                }
                (None, None) => {}
                _ => panic!("{p}: {a:?} against {b:?}"),
            }
        }
        assert!(found > 1000, "{found} points near the mesh");
    }

    #[test]
    fn open_mesh_is_rejected() {
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        let err = TriMesh::new(v, vec![[0, 1, 2]], 0.1).unwrap_err();
        assert!(matches!(err, MeshError::NotClosed(..)));
    }
}
