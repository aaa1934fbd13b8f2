//! Particle state, stored as a structure of arrays.

use glam::{DMat3, DVec3};

/// Per-particle flag bits.
pub mod flags {
    /// Velocity component x is prescribed (held at `v_fixed`).
    pub const FIX_X: u8 = 1;
    pub const FIX_Y: u8 = 2;
    pub const FIX_Z: u8 = 4;
    pub const FIX_ALL: u8 = FIX_X | FIX_Y | FIX_Z;
    /// Temperature held at its initial value.
    pub const FIX_T: u8 = 8;
    /// Failed: carries no tension and no shear.
    pub const FAILED: u8 = 16;
    /// In contact with the tool during the current step.
    pub const CONTACT: u8 = 32;
}

#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Stable identity (index at creation), kept through re-sorting.
    pub id: Vec<u32>,
    /// Body index the particle was created in.
    pub body: Vec<u16>,
    pub x: Vec<DVec3>,
    /// Velocity at the last half step (m/s).
    pub v: Vec<DVec3>,
    /// Prescribed velocity for the fixed components.
    pub v_fixed: Vec<DVec3>,
    pub m: Vec<f64>,
    pub rho: Vec<f64>,
    /// Specific internal energy (J/kg).
    pub e: Vec<f64>,
    pub p: Vec<f64>,
    /// Deviatoric Cauchy stress (Pa).
    pub s: Vec<DMat3>,
    /// Kinematic-hardening back stress (Pa).
    pub back: Vec<DMat3>,
    /// Equivalent plastic strain.
    pub eps_p: Vec<f64>,
    /// Equivalent plastic strain rate (1/s).
    pub eps_p_rate: Vec<f64>,
    /// Effective total strain rate (1/s).
    pub strain_rate: Vec<f64>,
    pub temp: Vec<f64>,
    pub damage: Vec<f64>,
    pub flags: Vec<u8>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, body: u16, x: DVec3, v: DVec3, m: f64, rho: f64, temp: f64, flags: u8) {
        self.id.push(self.x.len() as u32);
        self.body.push(body);
        self.x.push(x);
        self.v.push(v);
        self.v_fixed.push(if flags & flags::FIX_ALL != 0 {
            DVec3::ZERO
        } else {
            v
        });
        self.m.push(m);
        self.rho.push(rho);
        self.e.push(0.0);
        self.p.push(0.0);
        self.s.push(DMat3::ZERO);
        self.back.push(DMat3::ZERO);
        self.eps_p.push(0.0);
        self.eps_p_rate.push(0.0);
        self.strain_rate.push(0.0);
        self.temp.push(temp);
        self.damage.push(0.0);
        self.flags.push(flags);
    }

    /// Reorder every array so that new index k holds old index `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let old = std::mem::take(v);
            *v = perm.iter().map(|&i| old[i as usize]).collect();
        }
        apply(&mut self.id, perm);
        apply(&mut self.body, perm);
        apply(&mut self.x, perm);
        apply(&mut self.v, perm);
        apply(&mut self.v_fixed, perm);
        apply(&mut self.m, perm);
        apply(&mut self.rho, perm);
        apply(&mut self.e, perm);
        apply(&mut self.p, perm);
        apply(&mut self.s, perm);
        apply(&mut self.back, perm);
        apply(&mut self.eps_p, perm);
        apply(&mut self.eps_p_rate, perm);
        apply(&mut self.strain_rate, perm);
        apply(&mut self.temp, perm);
        apply(&mut self.damage, perm);
        apply(&mut self.flags, perm);
    }

    /// Full Cauchy stress of particle i.
    pub fn stress(&self, i: usize) -> DMat3 {
        self.s[i] - DMat3::IDENTITY * self.p[i]
    }

    /// Von Mises stress of particle i (Pa).
    pub fn von_mises(&self, i: usize) -> f64 {
        crate::material::flow_von_mises(&self.s[i])
    }

    /// Index of each id: `order[id] = current index`.
    pub fn index_of_ids(&self) -> Vec<u32> {
        let mut order = vec![0u32; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            order[id as usize] = k as u32;
        }
        order
    }
}
