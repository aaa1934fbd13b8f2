//! Neighbour search: a cell list (Hockney & Eastwood 1988) builds a Verlet list of candidates
//! within the support plus a skin (Verlet 1967); each step filters it to the pairs inside the
//! support and caches W and grad_i W per pair. The candidate list is rebuilt when a particle
//! has moved more than half the skin since it was built, or when asked (after a re-sort).
//! Each pair is kept once, in the list of its lower index (j > i): the pair loops evaluate it
//! once and add its terms to both particles ([`super::cpu`]'s blocked scatter).

use super::kernel::Kernel;
use glam::{DVec3, IVec3};
use rayon::prelude::*;

/// Skin of the Verlet list as a fraction of the smoothing length.
pub const SKIN_OVER_H: f64 = 0.2;

/// Neighbour lists in fixed-stride slots, each pair once (in the list of i for j > i), with W
/// and (dW/dr)/r cached per pair:
/// grad_i W_ij = (x_i − x_j) (dW/dr)/r, formed where it is used from positions the pass has
/// at hand (a scalar per pair moves a third of the memory a stored gradient would).
#[derive(Debug, Default, Clone)]
pub struct Neighbours {
    pub stride: usize,
    pub count: Vec<u32>,
    pub j: Vec<u32>,
    pub w: Vec<f64>,
    /// (dW/dr)/r at the pair's distance.
    pub dw_r: Vec<f64>,
    /// The largest j − i of a pair: a particle's partners all lie within this many places
    /// after it (particles in cell order keep it to about one layer of cells).
    pub span: usize,
    /// Verlet candidates (within support + skin at `x_built`), fixed stride.
    cand_stride: usize,
    cand_count: Vec<u32>,
    cand: Vec<u32>,
    /// Positions the candidates were built at; empty when they must be rebuilt.
    x_built: Vec<DVec3>,
    /// Candidate builds since creation (for tests and reports).
    pub rebuilds: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum NeighbourError {
    #[error("a particle has more than {0} neighbours after it in cell order (about half its neighbours): the particles have clumped (unstable run) or h/dx is too large")]
    TooMany(usize),
    #[error("the particle cloud spans {0} cells: particles have left the domain")]
    DomainTooLarge(usize),
}

const MAX_STRIDE: usize = 1024;

/// Particles binned in cubic cells (a counting sort): `sorted[start[c]..start[c + 1]]` are
/// the particles of linear cell c, x fastest.
struct CellGrid {
    lo: DVec3,
    cell: f64,
    dims: IVec3,
    three: bool,
    start: Vec<u32>,
    sorted: Vec<u32>,
}

impl CellGrid {
    fn new(x: &[DVec3], cell: f64, three: bool) -> Result<Self, NeighbourError> {
        let n = x.len();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in x {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if n == 0 {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let dims = ((hi - lo) / cell).floor().as_ivec3() + IVec3::ONE;
        let dims = if three { dims } else { dims.with_z(1) };
        let total = dims.x as usize * dims.y as usize * dims.z as usize;
        if total > 8 * n + 1_000_000 {
            return Err(NeighbourError::DomainTooLarge(total));
        }
        let mut g = CellGrid {
            lo,
            cell,
            dims,
            three,
            start: vec![0u32; total + 1],
            sorted: vec![0u32; n],
        };
        let cells: Vec<u32> = x.par_iter().map(|p| g.lin(g.cell_of(*p)) as u32).collect();
        for &c in &cells {
            g.start[c as usize + 1] += 1;
        }
        for c in 0..total {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            g.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Ok(g)
    }

    fn cell_of(&self, p: DVec3) -> IVec3 {
        let c = ((p - self.lo) / self.cell).floor().as_ivec3();
        if self.three {
            c
        } else {
            c.with_z(0)
        }
    }

    fn lin(&self, c: IVec3) -> usize {
        (c.x + self.dims.x * (c.y + self.dims.y * c.z)) as usize
    }

    /// Calls `f(j)` for every particle in the 3 x 3 (x 3) cells around `p`, row by row: the
    /// three cells of a row are one contiguous run of `sorted`.
    #[inline(always)]
    fn for_each_near(&self, p: DVec3, mut f: impl FnMut(u32) -> bool) {
        let c = self.cell_of(p);
        let d = self.dims;
        let (x0, x1) = ((c.x - 1).max(0), (c.x + 1).min(d.x - 1));
        let zr = if self.three { -1..=1 } else { 0..=0 };
        for dz in zr {
            let cz = c.z + dz;
            if cz < 0 || cz >= d.z {
                continue;
            }
            for dy in -1..=1 {
                let cy = c.y + dy;
                if cy < 0 || cy >= d.y {
                    continue;
                }
                let row = self.lin(IVec3::new(0, cy, cz));
                let run = self.start[row + x0 as usize] as usize
                    ..self.start[row + x1 as usize + 1] as usize;
                for &j in &self.sorted[run] {
                    if !f(j) {
                        return;
                    }
                }
            }
        }
    }
}

impl Neighbours {
    pub fn neighbours_of(&self, i: usize) -> std::ops::Range<usize> {
        let base = i * self.stride;
        base..base + self.count[i] as usize
    }

    /// The particles in cell order (x fastest) with cells of the kernel's support, for
    /// re-sorting the particle arrays; the candidate list is invalidated (the indices change).
    pub fn cell_order(&mut self, x: &[DVec3], k: &Kernel) -> Result<Vec<u32>, NeighbourError> {
        self.x_built.clear();
        Ok(CellGrid::new(x, k.support(), k.dim == 3)?.sorted)
    }

    /// Mean number of neighbours a particle has (each pair counts for both of its particles).
    pub fn mean_neighbours(&self) -> f64 {
        let pairs: f64 = self.count.iter().map(|&v| v as f64).sum();
        2.0 * pairs / self.count.len().max(1) as f64
    }

    /// Pairs within the support at positions `x`, with W and (dW/dr)/r, each once (j > i).
    /// `dim` 2 ignores z.
    pub fn build(&mut self, x: &[DVec3], k: &Kernel) -> Result<(), NeighbourError> {
        let n = x.len();
        let skin = SKIN_OVER_H * k.h;
        if self.x_built.len() != n || self.moved_more_than(x, 0.5 * skin) {
            self.build_candidates(x, k.support() + skin, k.dim == 3)?;
        }
        let support2 = k.support() * k.support();
        let three = k.dim == 3;
        loop {
            let stride = self.stride.max(if three { 48 } else { 24 });
            self.stride = stride;
            self.count.resize(n, 0);
            self.j.resize(n * stride, 0);
            self.w.resize(n * stride, 0.0);
            self.dw_r.resize(n * stride, 0.0);
            let overflow = std::sync::atomic::AtomicBool::new(false);
            let (cand, cand_count, cs) = (&self.cand, &self.cand_count, self.cand_stride);
            self.count
                .par_iter_mut()
                .zip(self.j.par_chunks_mut(stride))
                .zip(self.w.par_chunks_mut(stride))
                .zip(self.dw_r.par_chunks_mut(stride))
                .enumerate()
                .for_each(|(i, (((cnt, js), ws), gs))| {
                    let xi = x[i];
                    let mut m = 0usize;
                    for &jj in &cand[i * cs..i * cs + cand_count[i] as usize] {
                        let d = xi - x[jj as usize];
                        let r2 = d.length_squared();
                        if r2 >= support2 {
                            continue;
                        }
                        if m == stride {
                            overflow.store(true, std::sync::atomic::Ordering::Relaxed);
                            break;
                        }
                        let (w, dw_r) = k.eval_r2(r2);
                        js[m] = jj;
                        ws[m] = w;
                        gs[m] = dw_r;
                        m += 1;
                    }
                    *cnt = m as u32;
                });
            if !overflow.load(std::sync::atomic::Ordering::Relaxed) {
                self.span = self.span_of_pairs();
                return Ok(());
            }
            if stride * 2 > MAX_STRIDE {
                return Err(NeighbourError::TooMany(stride));
            }
            self.stride = stride * 2;
        }
    }

    /// The largest j − i over the pairs (0 without pairs).
    fn span_of_pairs(&self) -> usize {
        let stride = self.stride;
        self.count
            .par_iter()
            .enumerate()
            .map(|(i, &c)| {
                let js = &self.j[i * stride..i * stride + c as usize];
                js.iter().map(|&j| j as usize - i).max().unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
    }

    fn moved_more_than(&self, x: &[DVec3], limit: f64) -> bool {
        let l2 = limit * limit;
        x.par_iter()
            .zip(self.x_built.par_iter())
            .any(|(a, b)| (*a - *b).length_squared() > l2 || !a.is_finite())
    }

    /// The Verlet list: every particle after i (j > i) within `reach` of particle i.
    fn build_candidates(
        &mut self,
        x: &[DVec3],
        reach: f64,
        three: bool,
    ) -> Result<(), NeighbourError> {
        let n = x.len();
        let grid = CellGrid::new(x, reach, three)?;
        let reach2 = reach * reach;
        loop {
            let stride = self.cand_stride.max(if three { 64 } else { 24 });
            self.cand_stride = stride;
            self.cand_count.resize(n, 0);
            self.cand.resize(n * stride, 0);
            let overflow = std::sync::atomic::AtomicBool::new(false);
            self.cand_count
                .par_iter_mut()
                .zip(self.cand.par_chunks_mut(stride))
                .enumerate()
                .for_each(|(i, (cnt, js))| {
                    let xi = x[i];
                    let mut m = 0usize;
                    grid.for_each_near(xi, |jj| {
                        let j = jj as usize;
                        if j <= i || (xi - x[j]).length_squared() >= reach2 {
                            return true;
                        }
                        if m == stride {
                            overflow.store(true, std::sync::atomic::Ordering::Relaxed);
                            return false;
                        }
                        js[m] = jj;
                        m += 1;
                        true
                    });
                    *cnt = m as u32;
                });
            if !overflow.load(std::sync::atomic::Ordering::Relaxed) {
                break;
            }
            if stride * 2 > MAX_STRIDE {
                return Err(NeighbourError::TooMany(stride));
            }
            self.cand_stride = stride * 2;
        }
        self.x_built.clear();
        self.x_built.extend_from_slice(x);
        self.rebuilds += 1;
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
        let mut span = 0;
        for i in 0..x.len() {
            let mut found: Vec<u32> = nb.j[nb.neighbours_of(i)].to_vec();
            found.sort();
            let brute: Vec<u32> = (i as u32 + 1..x.len() as u32)
                .filter(|&j| x[i].distance(x[j as usize]) < k.support())
                .collect();
            assert_eq!(found, brute, "particle {i}");
            span = brute.iter().fold(span, |s, &j| s.max(j as usize - i));
        }
        assert_eq!(nb.span, span);
        let all: usize = (0..x.len())
            .map(|i| {
                (0..x.len())
                    .filter(|&j| j != i && x[i].distance(x[j]) < k.support())
                    .count()
            })
            .sum();
        assert_eq!(nb.mean_neighbours(), all as f64 / x.len() as f64);
    }
}
