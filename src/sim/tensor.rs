//! Small symmetric-tensor helpers.

use glam::{DMat3, DVec3};

/// Outer product a ⊗ b, (a ⊗ b)_rc = a_r b_c.
#[inline(always)]
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations:
/// returns (eigenvalues, matrix whose columns are the eigenvectors).
pub fn eigen_sym(a: &DMat3) -> (DVec3, DMat3) {
    let mut m = [
        [a.x_axis.x, a.y_axis.x, a.z_axis.x],
        [a.x_axis.y, a.y_axis.y, a.z_axis.y],
        [a.x_axis.z, a.y_axis.z, a.z_axis.z],
    ];
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..12 {
        let off = m[0][1].abs() + m[0][2].abs() + m[1][2].abs();
        let diag = m[0][0].abs() + m[1][1].abs() + m[2][2].abs();
        if off <= 1e-15 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if m[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in m.iter_mut() {
                let (mkp, mkq) = (row[p], row[q]);
                row[p] = c * mkp - s * mkq;
                row[q] = s * mkp + c * mkq;
            }
            let (rp, rq) = (m[p], m[q]);
            for k in 0..3 {
                m[p][k] = c * rp[k] - s * rq[k];
                m[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let vals = DVec3::new(m[0][0], m[1][1], m[2][2]);
    let vecs = DMat3::from_cols(
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    );
    (vals, vecs)
}

/// f applied to a plane-strain tensor's principal values, Σ f(λ_k) n_k ⊗ n_k, in closed form:
/// z is a principal direction (no xz, yz terms), and in the (x, y) plane the projectors are
/// P_1 = (A − λ_2 I)/(λ_1 − λ_2), P_2 = I − P_1 (Sylvester's formula). Equal in-plane values
/// give f(λ) I. The xz, yz components of `a` are ignored.
pub fn map_principal_plane(a: &DMat3, f: impl Fn(f64) -> f64) -> DMat3 {
    let (xx, xy, yy) = (a.x_axis.x, 0.5 * (a.x_axis.y + a.y_axis.x), a.y_axis.y);
    let mean = 0.5 * (xx + yy);
    let half = 0.5 * (xx - yy);
    let rad = (half * half + xy * xy).sqrt();
    let (f1, f2) = (f(mean + rad), f(mean - rad));
    let zz = f(a.z_axis.z);
    let (pxx, pxy, pyy) = if rad > 0.0 {
        (
            (half + rad) / (2.0 * rad),
            xy / (2.0 * rad),
            (rad - half) / (2.0 * rad),
        )
    } else {
        (1.0, 0.0, 0.0)
    };
    // f1 P_1 + f2 (I − P_1)
    let d = f1 - f2;
    DMat3::from_cols(
        DVec3::new(f2 + d * pxx, d * pxy, 0.0),
        DVec3::new(d * pxy, f2 + d * pyy, 0.0),
        DVec3::new(0.0, 0.0, zz),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_reconstructs_the_matrix() {
        let r = DMat3::from_rotation_y(0.7) * DMat3::from_rotation_z(-0.3);
        let a = r * DMat3::from_diagonal(DVec3::new(5.0, -2.0, 1.0)) * r.transpose();
        let (l, q) = eigen_sym(&a);
        let back = q * DMat3::from_diagonal(l) * q.transpose();
        for c in 0..3 {
            assert!((back.col(c) - a.col(c)).length() < 1e-10);
        }
    }

    #[test]
    fn the_plane_closed_form_is_the_jacobi_map() {
        let tension = |l: f64| if l > 0.0 { -0.3 * l } else { 0.0 };
        for (xx, xy, yy, zz) in [
            (5.0, 1.5, -2.0, 0.7),
            (-1.0, 0.0, -1.0, -3.0),
            (2.0, 0.0, 2.0, 1.0),
            (1e-9, 3e-12, -4e-9, 0.0),
        ] {
            let a = DMat3::from_cols(
                DVec3::new(xx, xy, 0.0),
                DVec3::new(xy, yy, 0.0),
                DVec3::new(0.0, 0.0, zz),
            );
            let (l, q) = eigen_sym(&a);
            let jacobi = q * DMat3::from_diagonal(l.map(tension)) * q.transpose();
            let closed = map_principal_plane(&a, tension);
            let scale = a
                .abs()
                .to_cols_array()
                .iter()
                .fold(0.0f64, |m, e| m.max(*e));
            for c in 0..3 {
                assert!(
                    (closed.col(c) - jacobi.col(c)).length() <= 1e-12 * scale,
                    "{a:?}: {closed:?} against {jacobi:?}"
                );
            }
        }
    }
}
