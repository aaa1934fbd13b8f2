//! What of a 3-D workpiece can be seen: the particles of its outer shell. Sphere impostors are
//! opaque and drawn wide enough to close the gaps of a lattice plane ([`SPHERE_RADIUS`]), so a
//! particle with both neighbours occupied along every axis never shows; a
//! software rasteriser spends most of a frame on them (259 200 spheres: about 0.3 s a frame on
//! two cores). The display data is reordered so that the shell comes first and only it is drawn.

/// The drawn radius of a 3-D particle, in lattice spacings: at least 1/√2, so that the
/// spheres of one lattice plane leave no gap (the farthest point of a plane from its particles
/// is a square's centre) and a free surface's first layer hides all beneath it.
pub const SPHERE_RADIUS: f32 = 0.72;

/// Below this many particles every particle is drawn (the saving is not worth a pass).
pub const SHELL_MIN_PARTICLES: usize = 20_000;

/// How many layers of the lattice are kept under a free surface.
const LAYERS: i64 = 1;

/// The display data of a set of dimension `dim` and lattice `spacing` (m), reordered so that
/// what is drawn comes first; returns how many to draw: a 3-D set's shell ([`shell_first`]),
/// every particle in plane strain.
pub fn visible_first(data: &mut [[f32; 4]], dim: u32, spacing: f64) -> usize {
    if dim == 3 {
        shell_first(data, spacing as f32)
    } else {
        data.len()
    }
}

/// Reorder `data` (one `[x, y, z, value]` per particle, display space) so that the particles
/// that can be seen come first, and return how many they are. A particle is hidden when the
/// lattice cells (edge `spacing`) of the `LAYERS` neighbours on each side along each axis are
/// all occupied; a deformed region, where cells empty, keeps more. Where the cells of the
/// bounding box would be too many (particles flung far), nothing is hidden.
pub fn shell_first(data: &mut [[f32; 4]], spacing: f32) -> usize {
    let n = data.len();
    if n < SHELL_MIN_PARTICLES || spacing.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return n;
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in data.iter() {
        for a in 0..3 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    if lo[0] > hi[0] {
        return n;
    }
    // Cells centred on the initial lattice's points (the lowest particle is on one).
    let dims: [i64; 3] = std::array::from_fn(|a| ((hi[a] - lo[a]) / spacing).round() as i64 + 1);
    let cells = dims.iter().product::<i64>();
    if cells > 16 * n as i64 {
        return n;
    }
    let cell = |p: &[f32; 4]| -> Option<[i64; 3]> {
        p[..3]
            .iter()
            .all(|v| v.is_finite())
            .then(|| std::array::from_fn(|a| ((p[a] - lo[a]) / spacing).round() as i64))
    };
    let index = |c: [i64; 3]| ((c[2] * dims[1] + c[1]) * dims[0] + c[0]) as usize;
    let mut occupied = vec![false; cells as usize];
    for p in data.iter() {
        if let Some(c) = cell(p) {
            occupied[index(c)] = true;
        }
    }
    let full = |c: [i64; 3]| (0..3).all(|a| c[a] >= 0 && c[a] < dims[a]) && occupied[index(c)];
    let hidden = |p: &[f32; 4]| {
        cell(p).is_some_and(|c| {
            (0..3).all(|a| {
                (1..=LAYERS).all(|k| {
                    let mut up = c;
                    let mut down = c;
                    up[a] += k;
                    down[a] -= k;
                    full(up) && full(down)
                })
            })
        })
    };
    let flags: Vec<bool> = data.iter().map(hidden).collect();
    // A stable partition: the shell first, in id order, then the hidden ones.
    let mut shell = Vec::with_capacity(n);
    let mut rest = Vec::new();
    for (p, h) in data.iter().zip(&flags) {
        if *h {
            rest.push(*p);
        } else {
            shell.push(*p);
        }
    }
    let drawn = shell.len();
    shell.extend(rest);
    data.copy_from_slice(&shell);
    drawn
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(nx: usize, ny: usize, nz: usize, dx: f32) -> Vec<[f32; 4]> {
        let mut v = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let id = v.len() as f32;
                    v.push([i as f32 * dx, j as f32 * dx, k as f32 * dx, id]);
                }
            }
        }
        v
    }

    #[test]
    fn a_block_keeps_its_surface_layer_and_loses_nothing() {
        let dx = 0.5e-6;
        let mut d = block(40, 30, 20, dx);
        let before = d.clone();
        let drawn = shell_first(&mut d, dx);
        assert_eq!(drawn, 40 * 30 * 20 - 38 * 28 * 18);
        // A permutation: every particle still there once.
        let mut ids: Vec<u32> = d.iter().map(|p| p[3] as u32).collect();
        ids.sort_unstable();
        assert!(ids.iter().enumerate().all(|(i, &id)| i as u32 == id));
        // Everything drawn is on a face; nothing hidden is.
        let near_face = |p: &[f32; 4]| {
            let c = [p[0] / dx, p[1] / dx, p[2] / dx].map(|v| v.round() as i64);
            let n = [40, 30, 20];
            (0..3).any(|a| c[a] < 1 || c[a] >= n[a] - 1)
        };
        assert!(d[..drawn].iter().all(near_face));
        assert!(!d[drawn..].iter().any(near_face));
        assert_eq!(before.len(), d.len());
    }

    #[test]
    fn a_cavity_and_small_sets_keep_their_particles() {
        let dx = 1.0;
        // A hole in the middle: its walls show (its six neighbours).
        let mut d: Vec<[f32; 4]> = block(30, 30, 30, dx)
            .into_iter()
            .filter(|p| !(p[0] == 15.0 && p[1] == 15.0 && p[2] == 15.0))
            .collect();
        let drawn = shell_first(&mut d, dx);
        let solid = 30 * 30 * 30 - 28 * 28 * 28;
        assert_eq!(drawn, solid + 6, "the cavity's 6 axis neighbours show");
        // Fewer particles than the threshold: all drawn, order kept.
        let mut small = block(10, 10, 10, dx);
        let copy = small.clone();
        assert_eq!(shell_first(&mut small, dx), 1000);
        assert_eq!(small, copy);
    }
}
