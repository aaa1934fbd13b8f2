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
    /// A symmetric tensor by its independent components.
    type Sym: Copy
        + Send
        + Sync
        + Add<Output = Self::Sym>
        + AddAssign
        + SubAssign
        + Mul<f64, Output = Self::Sym>;
    const ZERO_V: Self::V;
    const ZERO_M: Self::M;
    const ZERO_SYM: Self::Sym;
    fn v(x: DVec3) -> Self::V;
    fn m(x: &DMat3) -> Self::M;
    fn dot(a: Self::V, b: Self::V) -> f64;
    /// a ⊗ b
    fn outer(a: Self::V, b: Self::V) -> Self::M;
    /// The symmetric part of `m` (in the plane, of its (x, y) block).
    fn sym(m: &DMat3) -> Self::Sym;
    /// x ⊗ y for parallel x and y (a symmetric tensor): its upper triangle x_a y_b, a ≤ b.
    fn sym_outer(x: Self::V, y: Self::V) -> Self::Sym;
    fn sym_mul(s: Self::Sym, v: Self::V) -> Self::V;
    fn sym_full(s: Self::Sym) -> Self::M;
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
    /// (xx, yy, xy).
    type Sym = DVec3;
    const ZERO_V: DVec2 = DVec2::ZERO;
    const ZERO_M: DMat2 = DMat2::ZERO;
    const ZERO_SYM: DVec3 = DVec3::ZERO;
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
    fn sym(m: &DMat3) -> DVec3 {
        DVec3::new(m.x_axis.x, m.y_axis.y, 0.5 * (m.y_axis.x + m.x_axis.y))
    }
    #[inline(always)]
    fn sym_outer(x: DVec2, y: DVec2) -> DVec3 {
        DVec3::new(x.x * y.x, x.y * y.y, x.x * y.y)
    }
    #[inline(always)]
    fn sym_mul(s: DVec3, v: DVec2) -> DVec2 {
        DVec2::new(s.x * v.x + s.z * v.y, s.z * v.x + s.y * v.y)
    }
    #[inline(always)]
    fn sym_full(s: DVec3) -> DMat2 {
        DMat2::from_cols(DVec2::new(s.x, s.z), DVec2::new(s.z, s.y))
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
    type Sym = Sym3;
    const ZERO_V: DVec3 = DVec3::ZERO;
    const ZERO_M: DMat3 = DMat3::ZERO;
    const ZERO_SYM: Sym3 = Sym3 {
        d: DVec3::ZERO,
        o: DVec3::ZERO,
    };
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
    fn sym(m: &DMat3) -> Sym3 {
        Sym3 {
            d: DVec3::new(m.x_axis.x, m.y_axis.y, m.z_axis.z),
            o: DVec3::new(
                0.5 * (m.y_axis.x + m.x_axis.y),
                0.5 * (m.z_axis.y + m.y_axis.z),
                0.5 * (m.z_axis.x + m.x_axis.z),
            ),
        }
    }
    #[inline(always)]
    fn sym_outer(x: DVec3, y: DVec3) -> Sym3 {
        Sym3 {
            d: x * y,
            o: DVec3::new(x.x * y.y, x.y * y.z, x.x * y.z),
        }
    }
    #[inline(always)]
    fn sym_mul(s: Sym3, v: DVec3) -> DVec3 {
        let (d, o) = (s.d, s.o);
        DVec3::new(
            d.x * v.x + o.x * v.y + o.z * v.z,
            o.x * v.x + d.y * v.y + o.y * v.z,
            o.z * v.x + o.y * v.y + d.z * v.z,
        )
    }
    #[inline(always)]
    fn sym_full(s: Sym3) -> DMat3 {
        let (d, o) = (s.d, s.o);
        DMat3::from_cols(
            DVec3::new(d.x, o.x, o.z),
            DVec3::new(o.x, d.y, o.y),
            DVec3::new(o.z, o.y, d.z),
        )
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

/// A symmetric 3 × 3 tensor: its diagonal (xx, yy, zz) and off-diagonal (xy, yz, xz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sym3 {
    pub d: DVec3,
    pub o: DVec3,
}

impl Add for Sym3 {
    type Output = Sym3;
    #[inline(always)]
    fn add(self, b: Sym3) -> Sym3 {
        Sym3 {
            d: self.d + b.d,
            o: self.o + b.o,
        }
    }
}

impl AddAssign for Sym3 {
    #[inline(always)]
    fn add_assign(&mut self, b: Sym3) {
        self.d += b.d;
        self.o += b.o;
    }
}

impl SubAssign for Sym3 {
    #[inline(always)]
    fn sub_assign(&mut self, b: Sym3) {
        self.d -= b.d;
        self.o -= b.o;
    }
}

impl Mul<f64> for Sym3 {
    type Output = Sym3;
    #[inline(always)]
    fn mul(self, k: f64) -> Sym3 {
        Sym3 {
            d: self.d * k,
            o: self.o * k,
        }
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
        let sym3 = (a3 + a3.transpose()) * 0.5;
        let v3 = DVec3::new(0.25, -1.5, 2.0);
        let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() < 1e-14;
        assert!(close(Solid::sym_mul(Solid::sym(&a3), v3), sym3 * v3));
        assert_eq!(Solid::sym_full(Solid::sym(&a3)), sym3);
        assert_eq!(
            Plane::to_m3(Plane::sym_full(Plane::sym(&a3)), 0.0),
            Plane::to_m3(Plane::m(&sym3), 0.0)
        );
        assert!(close(
            Plane::to_v3(Plane::sym_mul(Plane::sym(&a3), Plane::v(g3))),
            Plane::to_v3(Plane::m(&sym3) * Plane::v(g3))
        ));
        let x = DVec3::new(0.5, -2.0, 3.0);
        let y = x * 1.7;
        assert!(
            (Solid::sym_full(Solid::sym_outer(x, y)) - Solid::outer(x, y))
                .abs()
                .to_cols_array()
                .iter()
                .all(|e| *e < 1e-14)
        );
        assert!((inv * a3 - DMat3::IDENTITY)
            .abs()
            .to_cols_array()
            .iter()
            .all(|e| *e < 1e-14));
    }
}
