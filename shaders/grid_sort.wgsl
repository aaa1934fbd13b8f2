// Sort each cell's particle list by particle index (insertion sort; a cell holds a handful).
// The scatter pass fills a cell in the order its atomics happen to run; sorting makes every
// neighbour sum run in the same order on every run and adapter, so results are reproducible.

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if (c >= P.u2.w) { return; }
    let lo = cell_start[c];
    let hi = cell_start[c + 1u];
    for (var a = lo + 1u; a < hi; a = a + 1u) {
        let v = sorted[a];
        var b = a;
        while (b > lo && sorted[b - 1u] > v) {
            sorted[b] = sorted[b - 1u];
            b = b - 1u;
        }
        sorted[b] = v;
    }
}
