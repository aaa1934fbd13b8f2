//! The pair loops' vector space: plane strain works in the (x, y) plane with 2-vectors and
//! 2 x 2 tensors (its z components are zero in every pair term), 3-D with 3-vectors. The
//! particle state stays 3-D; the loops gather compact copies once per step.

use glam::{DMat2, DMat3, DVec2, DVec3};
use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};

pub trait Space: Copy + Send + Sync + 'static {
    type V: Copy
        + Send
        + Sync
        + Add<Output = Self::V>
        + Sub<Output = Self::V>
        + Mul<f64, Output = Self::V>
        + AddAssign
        + SubAssign;
    type M: Copy
        + Send
        + Sync
        + Add<Output = Self::M>
        + AddAssign
        + SubAssign
        + Mul<Self::V, Output = Self::V>
        + Mul<Self::M, Output = Self::M>
        + Mul<f64, Output = Self::M>;
    const ZERO_V: Self::V;
    const ZERO_M: Self::M;
    fn v(x: DVec3) -> Self::V;
    fn m(x: &DMat3) -> Self::M;
    fn dot(a: Self::V, b: Self::V) -> f64;
    /// a ⊗ b
    fn outer(a: Self::V, b: Self::V) -> Self::M;
    fn det(m: &Self::M) -> f64;
    fn inverse(m: &Self::M) -> Self::M;
    fn to_v3(v: Self::V) -> DVec3;
    /// The tensor in 3-D with `zz` in the out-of-plane diagonal (3-D ignores it).
    fn to_m3(m: Self::M, zz: f64) -> DMat3;
}

/// Plane strain: the (x, y) plane.
#[derive(Debug, Clone, Copy)]
pub struct Plane;

/// Three dimensions.
#[derive(Debug, Clone, Copy)]
pub struct Solid;

impl Space for Plane {
    type V = DVec2;
    type M = DMat2;
    const ZERO_V: DVec2 = DVec2::ZERO;
    const ZERO_M: DMat2 = DMat2::ZERO;
    #[inline(always)]
    fn v(x: DVec3) -> DVec2 {
        x.truncate()
    }
    #[inline(always)]
    fn m(x: &DMat3) -> DMat2 {
        DMat2::from_cols(x.x_axis.truncate(), x.y_axis.truncate())
    }
    #[inline(always)]
    fn dot(a: DVec2, b: DVec2) -> f64 {
        a.dot(b)
    }
    #[inline(always)]
    fn outer(a: DVec2, b: DVec2) -> DMat2 {
        DMat2::from_cols(a * b.x, a * b.y)
    }
    fn det(m: &DMat2) -> f64 {
        m.determinant()
    }
    fn inverse(m: &DMat2) -> DMat2 {
        m.inverse()
    }
    #[inline(always)]
    fn to_v3(v: DVec2) -> DVec3 {
        v.extend(0.0)
    }
    #[inline(always)]
    fn to_m3(m: DMat2, zz: f64) -> DMat3 {
        DMat3::from_cols(
            m.x_axis.extend(0.0),
            m.y_axis.extend(0.0),
            DVec3::new(0.0, 0.0, zz),
        )
    }
}

impl Space for Solid {
    type V = DVec3;
    type M = DMat3;
    const ZERO_V: DVec3 = DVec3::ZERO;
    const ZERO_M: DMat3 = DMat3::ZERO;
    #[inline(always)]
    fn v(x: DVec3) -> DVec3 {
        x
    }
    #[inline(always)]
    fn m(x: &DMat3) -> DMat3 {
        *x
    }
    #[inline(always)]
    fn dot(a: DVec3, b: DVec3) -> f64 {
        a.dot(b)
    }
    #[inline(always)]
    fn outer(a: DVec3, b: DVec3) -> DMat3 {
        crate::sim::outer(a, b)
    }
    fn det(m: &DMat3) -> f64 {
        m.determinant()
    }
    fn inverse(m: &DMat3) -> DMat3 {
        m.inverse()
    }
    #[inline(always)]
    fn to_v3(v: DVec3) -> DVec3 {
        v
    }
    #[inline(always)]
    fn to_m3(m: DMat3, _zz: f64) -> DMat3 {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plane's products are the 3-D ones restricted to (x, y) when z components vanish.
    #[test]
    fn the_plane_is_the_solid_without_z() {
        let a3 = DMat3::from_cols(
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(-3.0, 0.5, 0.0),
            DVec3::new(0.0, 0.0, 7.0),
        );
        let g3 = DVec3::new(0.25, -1.5, 0.0);
        let p = Plane::to_v3(Plane::m(&a3) * Plane::v(g3));
        assert_eq!(p, Solid::m(&a3) * Solid::v(g3));
        let o = Plane::to_m3(Plane::outer(Plane::v(g3), Plane::v(a3.x_axis)), 0.0);
        assert_eq!(o, Solid::outer(g3, a3.x_axis));
        let inv = Plane::to_m3(Plane::inverse(&Plane::m(&a3)), 1.0 / 7.0);
        assert!((inv * a3 - DMat3::IDENTITY)
            .abs()
            .to_cols_array()
            .iter()
            .all(|e| *e < 1e-14));
    }
}
