//! Each pair once, its terms added to both particles, in parallel and in a fixed order.
//!
//! The neighbour list keeps a pair (i, j) in i's list only, with j > i, and every j within
//! `span` places after i. The particles are cut into blocks of `w ≥ span` consecutive
//! indices; block b's pairs then write only into blocks b and b + 1. The even blocks run in
//! parallel first (each with the window of its own block and the next, windows that do not
//! overlap), then the odd blocks. Every sum is therefore formed in one order fixed by the
//! neighbour list alone: the same run gives the same bits at any thread count, and no
//! per-thread copies of the sums are needed.

use crate::sim::neighbours::Neighbours;
use rayon::prelude::*;

/// Smallest block, so that short spans do not make thousands of tiny tasks.
pub(super) const MIN_BLOCK: usize = 256;

/// Calls `pair_sums(i, base, window)` once for every particle i, where `window` is
/// `sums[base..]` up to at least i + `span` (or the end): the caller adds i's pair terms to
/// `window[i - base]` and `window[j - base]`. The calls within a window run in index order.
pub(super) fn scatter_in_blocks<T, F>(sums: &mut [T], span: usize, pair_sums: F)
where
    T: Send,
    F: Fn(usize, usize, &mut [T]) + Sync,
{
    let n = sums.len();
    if n == 0 {
        return;
    }
    let w = span.max(MIN_BLOCK);
    let run = |first: usize, windows: &mut [T]| {
        windows
            .par_chunks_mut(2 * w)
            .enumerate()
            .for_each(|(c, window)| {
                let base = first + c * 2 * w;
                for i in base..(base + w).min(n) {
                    pair_sums(i, base, window);
                }
            });
    };
    run(0, sums);
    if n > w {
        run(w, &mut sums[w..]);
    }
}

/// Every pair of `nb` once: `pair(k, i, j, side_i, side_j, sums_i, sums_j)` for the pair
/// (i, j) in slot k of i's list, with what the pass reads of each particle (`side`) and the
/// sums it adds to.
pub(super) fn pair_sums<P, T, F>(nb: &Neighbours, side: &[P], sums: &mut [T], pair: F)
where
    P: Sync,
    T: Copy + Send,
    F: Fn(usize, usize, usize, &P, &P, &mut T, &mut T) + Sync,
{
    scatter_in_blocks(sums, nb.span, |i, base, win| {
        let si = &side[i];
        let mut own = win[i - base];
        for k in nb.neighbours_of(i) {
            let j = nb.j[k] as usize;
            pair(k, i, j, si, &side[j], &mut own, &mut win[j - base]);
        }
        win[i - base] = own;
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair (i, j) with 0 < j − i ≤ span added to both ends, from windows: the sums
    /// are those of a plain serial loop over the pairs, in any pool.
    #[test]
    fn blocks_add_every_pair_to_both_ends() {
        for (n, span) in [(10, 3), (1000, 7), (3000, 600), (5, 40), (700, 256)] {
            let weight = |i: usize, j: usize| ((i * 31 + j * 17) % 13) as u64 + 1;
            let mut serial = vec![0u64; n];
            for i in 0..n {
                for j in i + 1..(i + span + 1).min(n) {
                    serial[i] += weight(i, j);
                    serial[j] += 2 * weight(i, j);
                }
            }
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut sums = vec![0u64; n];
                pool.install(|| {
                    scatter_in_blocks(&mut sums, span, |i, base, win| {
                        for j in i + 1..(i + span + 1).min(n) {
                            win[i - base] += weight(i, j);
                            win[j - base] += 2 * weight(i, j);
                        }
                    })
                });
                assert_eq!(sums, serial, "n {n}, span {span}, {threads} threads");
            }
        }
    }
}
