// Pass: count particles per cell (cell_count cleared before).
@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let c = cell_index(cell_coord(pos[i].xyz));
    atomicAdd(&cell_count[c], 1u);
}
