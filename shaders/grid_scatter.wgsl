// Pass: place each particle index into its cell's slot range.
@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let c = cell_index(cell_coord(pos[i].xyz));
    let k = atomicAdd(&cell_count[c], 1u);
    sorted[cell_start[c] + k] = i;
}
