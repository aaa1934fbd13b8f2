//! Parametric tool shapes, all closed triangle meshes in the tool frame.
//!
//! Frame: the tool cuts along -x, +y points out of the workpiece, the lowest point of
//! the cutting edge is at the origin.

use super::mesh::{MeshError, TriMesh};
use glam::{DVec2, DVec3};

/// Orthogonal-cutting wedge profile, counter-clockwise, lowest edge point at the origin.
/// Angles in radians; `height` of the rake face, `length` of the clearance face (m).
pub fn wedge_profile(
    rake: f64,
    clearance: f64,
    edge_radius: f64,
    height: f64,
    length: f64,
) -> Vec<DVec2> {
    let r = edge_radius;
    let centre = DVec2::new(0.0, r);
    let rake_dir = DVec2::new(rake.sin(), rake.cos());
    let flank_dir = DVec2::new(clearance.cos(), clearance.sin());
    let th0 = std::f64::consts::PI - rake;
    let th1 = 1.5 * std::f64::consts::PI + clearance;
    let mut arc = Vec::new();
    if r > 0.0 {
        let segments = (((th1 - th0) / (std::f64::consts::PI / 24.0)).ceil() as usize).max(2);
        for k in 0..=segments {
            let th = th0 + (th1 - th0) * k as f64 / segments as f64;
            arc.push(centre + r * DVec2::new(th.cos(), th.sin()));
        }
    } else {
        arc.push(DVec2::ZERO);
    }
    let start = arc[0];
    let end = *arc.last().unwrap();
    let rake_top = start + rake_dir * ((height - start.y) / rake.cos());
    let length = length.max(rake_top.x - end.x + r + 1e-3 * height);
    let flank_end = end + flank_dir * length;
    let back_top = DVec2::new(flank_end.x, height);
    let mut poly = vec![rake_top];
    poly.extend(arc);
    poly.push(flank_end);
    if back_top.y > flank_end.y + 1e-12 * height {
        poly.push(back_top);
    }
    poly
}

/// A convex profile extruded over z in [-width/2, width/2].
pub fn extrude(profile: &[DVec2], width: f64, query_radius: f64) -> Result<TriMesh, MeshError> {
    let n = profile.len() as u32;
    let mut v = Vec::new();
    for p in profile {
        v.push(DVec3::new(p.x, p.y, -0.5 * width));
    }
    for p in profile {
        v.push(DVec3::new(p.x, p.y, 0.5 * width));
    }
    let mut t = Vec::new();
    for k in 1..n - 1 {
        t.push([n, n + k, n + k + 1]); // front cap (+z)
        t.push([0, k + 1, k]); // back cap (-z)
    }
    for k in 0..n {
        let k1 = (k + 1) % n;
        t.push([k, k1, n + k1]);
        t.push([k, n + k1, n + k]);
    }
    TriMesh::new(v, t, query_radius)
}

/// Orthogonal cutting wedge extruded over `width`.
#[allow(clippy::too_many_arguments)]
pub fn wedge_mesh(
    rake: f64,
    clearance: f64,
    edge_radius: f64,
    height: f64,
    length: f64,
    width: f64,
    query_radius: f64,
) -> Result<TriMesh, MeshError> {
    extrude(
        &wedge_profile(rake, clearance, edge_radius, height, length),
        width,
        query_radius,
    )
}

/// Hexahedron from 8 corners (bottom 4 then top 4, each in the same rotational order);
/// faces are oriented outward automatically.
fn hexahedron(c: [DVec3; 8], query_radius: f64) -> Result<TriMesh, MeshError> {
    let centre = c.iter().copied().sum::<DVec3>() / 8.0;
    let quads = [
        [0, 1, 2, 3],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let mut t = Vec::new();
    for q in quads {
        let (a, b, cc) = (c[q[0]], c[q[1]], c[q[2]]);
        let n = (b - a).cross(cc - a);
        let face_centre = (a + b + cc + c[q[3]]) / 4.0;
        let q = if n.dot(face_centre - centre) < 0.0 {
            [q[0], q[3], q[2], q[1]]
        } else {
            q
        };
        t.push([q[0] as u32, q[1] as u32, q[2] as u32]);
        t.push([q[0] as u32, q[2] as u32, q[3] as u32]);
    }
    TriMesh::new(c.to_vec(), t, query_radius)
}

/// Axis-aligned box.
pub fn box_mesh(lo: DVec3, hi: DVec3, query_radius: f64) -> TriMesh {
    let c = [
        DVec3::new(lo.x, lo.y, lo.z),
        DVec3::new(hi.x, lo.y, lo.z),
        DVec3::new(hi.x, lo.y, hi.z),
        DVec3::new(lo.x, lo.y, hi.z),
        DVec3::new(lo.x, hi.y, lo.z),
        DVec3::new(hi.x, hi.y, lo.z),
        DVec3::new(hi.x, hi.y, hi.z),
        DVec3::new(lo.x, hi.y, hi.z),
    ];
    hexahedron(c, query_radius).expect("a box with positive extent is a valid mesh")
}

/// Parametric grain: a truncated pyramid with its flat (`flat_length` along x, `flat_width`
/// along z) at y = 0, front face inclined by the rake angle, sides and back by the flank angle,
/// `height` high (m; angles in radians).
pub fn grain_mesh(
    flat_length: f64,
    flat_width: f64,
    rake: f64,
    flank: f64,
    height: f64,
    query_radius: f64,
) -> Result<TriMesh, MeshError> {
    let (l, w) = (0.5 * flat_length, 0.5 * flat_width);
    let xf = -l + height * rake.tan();
    let xb = l + height * flank.tan();
    let zw = w + height * flank.tan();
    let c = [
        DVec3::new(-l, 0.0, -w),
        DVec3::new(l, 0.0, -w),
        DVec3::new(l, 0.0, w),
        DVec3::new(-l, 0.0, w),
        DVec3::new(xf, height, -zw),
        DVec3::new(xb, height, -zw),
        DVec3::new(xb, height, zw),
        DVec3::new(xf, height, zw),
    ];
    hexahedron(c, query_radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wedge_is_closed_and_has_its_edge_at_the_origin() {
        let m = wedge_mesh(0.0, 15f64.to_radians(), 60e-9, 5e-6, 5e-6, 1e-6, 1e-7).unwrap();
        let (lo, _) = m.bounds();
        assert!(lo.y.abs() < 1e-15, "lowest point at y = 0: {lo}");
        assert!(
            (lo.x + 60e-9).abs() < 1e-12,
            "rake face at x = -r for zero rake: {lo}"
        );
        assert!(m.volume() > 0.0);
        // A point just below the edge is outside, one just above it inside.
        assert!(m.query(DVec3::new(0.0, -1e-8, 0.0)).unwrap().distance > 0.0);
        assert!(m.query(DVec3::new(0.0, 1e-8, 0.0)).unwrap().distance < 0.0);
        // The clearance face rises behind the edge.
        let behind = m.query(DVec3::new(2e-6, 0.0, 0.0)).unwrap();
        assert!(behind.distance > 0.0 && behind.normal.y < -0.9);
    }

    #[test]
    fn grain_is_a_valid_closed_mesh() {
        let m = grain_mesh(12e-6, 4e-6, -0.5, 1.36, 10e-6, 1e-6).unwrap();
        assert!(m.contains(DVec3::new(0.0, 1e-6, 0.0)));
        assert!(!m.contains(DVec3::new(0.0, -1e-7, 0.0)));
    }
}
