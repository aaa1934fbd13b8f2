//! Cell-list neighbour search (Hockney & Eastwood 1988) with cached kernel values.

use super::kernel::Kernel;
use glam::DVec3;
use rayon::prelude::*;

/// Neighbour lists in fixed-stride slots, with W and grad_i W cached per pair.
#[derive(Debug, Default, Clone)]
pub struct Neighbours {
    pub stride: usize,
    pub count: Vec<u32>,
    pub j: Vec<u32>,
    pub w: Vec<f64>,
    /// grad_i W(x_i - x_j)
    pub grad: Vec<DVec3>,
    /// Particle indices in cell order, from the last build (for re-sorting).
    pub cell_order: Vec<u32>,
}

#[derive(Debug, thiserror::Error)]
pub enum NeighbourError {
    #[error("a particle has more than {0} neighbours: the particles have clumped (unstable run) or h/dx is too large")]
    TooMany(usize),
    #[error("the particle cloud spans {0} cells: particles have left the domain")]
    DomainTooLarge(usize),
}

const MAX_STRIDE: usize = 1024;

impl Neighbours {
    pub fn neighbours_of(&self, i: usize) -> std::ops::Range<usize> {
        let base = i * self.stride;
        base..base + self.count[i] as usize
    }

    /// Rebuild for positions `x` with kernel `k`. `dim` 2 ignores z.
    pub fn build(&mut self, x: &[DVec3], k: &Kernel) -> Result<(), NeighbourError> {
        let n = x.len();
        let cell = k.support();
        let three = k.dim == 3;
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in x {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if n == 0 {
            return Ok(());
        }
        let dims = ((hi - lo) / cell).floor().as_ivec3() + glam::IVec3::ONE;
        let dims = if three { dims } else { dims.with_z(1) };
        let total = dims.x as usize * dims.y as usize * dims.z as usize;
        if total > 8 * n + 1_000_000 {
            return Err(NeighbourError::DomainTooLarge(total));
        }
        let cell_of = |p: DVec3| -> glam::IVec3 {
            let c = ((p - lo) / cell).floor().as_ivec3();
            if three {
                c
            } else {
                c.with_z(0)
            }
        };
        let lin = |c: glam::IVec3| (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
        // Counting sort of particles by cell.
        let cells: Vec<u32> = x.par_iter().map(|p| lin(cell_of(*p)) as u32).collect();
        let mut start = vec![0u32; total + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for c in 0..total {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![0u32; n];
        for (i, &c) in cells.iter().enumerate() {
            sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        let support2 = cell * cell;
        let zr = if three { -1..=1 } else { 0..=0 };
        loop {
            let stride = self.stride.max(if three { 96 } else { 40 });
            self.stride = stride;
            self.count.resize(n, 0);
            self.j.resize(n * stride, 0);
            self.w.resize(n * stride, 0.0);
            self.grad.resize(n * stride, DVec3::ZERO);
            let overflow = std::sync::atomic::AtomicBool::new(false);
            self.count
                .par_iter_mut()
                .zip(self.j.par_chunks_mut(stride))
                .zip(self.w.par_chunks_mut(stride))
                .zip(self.grad.par_chunks_mut(stride))
                .enumerate()
                .for_each(|(i, (((cnt, js), ws), gs))| {
                    let xi = x[i];
                    let c = cell_of(xi);
                    let mut m = 0usize;
                    for dz in zr.clone() {
                        for dy in -1..=1 {
                            for dx in -1..=1 {
                                let cc = c + glam::IVec3::new(dx, dy, dz);
                                if cc.x < 0
                                    || cc.y < 0
                                    || cc.z < 0
                                    || cc.x >= dims.x
                                    || cc.y >= dims.y
                                    || cc.z >= dims.z
                                {
                                    continue;
                                }
                                let l = lin(cc);
                                for &jj in &sorted[start[l] as usize..start[l + 1] as usize] {
                                    let j = jj as usize;
                                    if j == i {
                                        continue;
                                    }
                                    let d = xi - x[j];
                                    let r2 = d.length_squared();
                                    if r2 >= support2 {
                                        continue;
                                    }
                                    if m == stride {
                                        overflow.store(true, std::sync::atomic::Ordering::Relaxed);
                                        *cnt = m as u32;
                                        return;
                                    }
                                    let r = r2.sqrt();
                                    let (w, dw) = k.eval(r);
                                    js[m] = jj;
                                    ws[m] = w;
                                    gs[m] = if r > 0.0 { d * (dw / r) } else { DVec3::ZERO };
                                    m += 1;
                                }
                            }
                        }
                    }
                    *cnt = m as u32;
                });
            if !overflow.load(std::sync::atomic::Ordering::Relaxed) {
                break;
            }
            if stride * 2 > MAX_STRIDE {
                return Err(NeighbourError::TooMany(stride));
            }
            self.stride = stride * 2;
        }
        self.cell_order = sorted;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::KernelKind;

    #[test]
    fn finds_the_same_pairs_as_brute_force() {
        let mut x = Vec::new();
        let mut s: u64 = 7;
        for _ in 0..600 {
            let mut r = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            x.push(DVec3::new(r(), r(), r()));
        }
        let k = Kernel::new(KernelKind::CubicSpline, 0.06, 3);
        let mut nb = Neighbours::default();
        nb.build(&x, &k).unwrap();
        for i in 0..x.len() {
            let mut found: Vec<u32> = nb.j[nb.neighbours_of(i)].to_vec();
            found.sort();
            let brute: Vec<u32> = (0..x.len() as u32)
                .filter(|&j| j as usize != i && x[i].distance(x[j as usize]) < k.support())
                .collect();
            assert_eq!(found, brute, "particle {i}");
        }
    }
}
