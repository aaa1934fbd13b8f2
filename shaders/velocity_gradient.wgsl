// Pass: corrected velocity gradient L_i, the energy-consistent gradient, and the XSPH velocity.
@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let xi = pos[i].xyz;
    let vi = vel[i].xyz;
    let rhoi = vel[i].w;
    var g = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var ge = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var dv = vec3<f32>(0.0);
    let c = cell_coord(xi);
    let zr = z_range();
    let sup2 = P.f0.y * P.f0.y;
    for (var dz = zr.x; dz <= zr.y; dz = dz + 1) {
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            for (var dx = -1; dx <= 1; dx = dx + 1) {
                let cc = c + vec3<i32>(dx, dy, dz);
                if (any(cc < vec3<i32>(0)) || any(cc >= vec3<i32>(P.u2.xyz))) { continue; }
                let l = cell_index(cc);
                for (var k = cell_start[l]; k < cell_start[l + 1u]; k = k + 1u) {
                    let j = sorted[k];
                    if (j == i) { continue; }
                    let xij = xi - pos[j].xyz;
                    let r2 = dot(xij, xij);
                    if (r2 >= sup2) { continue; }
                    let r = sqrt(r2);
                    let kw = kernel(r);
                    let grad = xij * (kw.y / max(r, 1e-30));
                    let mj = pos[j].w;
                    let vji = vel[j].xyz - vi;
                    g = g + outer3(vji * (mj / vel[j].w), grad);
                    ge = ge + outer3(vji * mj, grad);
                    dv = dv + vji * (2.0 * mj / (rhoi + vel[j].w) * kw.x);
                }
            }
        }
    }
    // Particles at the penalty wall keep the plain SPH gradient (as on the CPU).
    if ((flags_of(i) & CONTACT) != 0u) { gradv[i] = g; } else { gradv[i] = g * minv[i]; }
    grade[i] = ge * (1.0 / rhoi);
    xsph[i] = vec4<f32>(dv * P.f4.x, xsph[i].w);
}
