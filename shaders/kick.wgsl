// Pass: v^{n+1/2} = v^{n-1/2} + dt a^n with prescribed components held; kinetic energy at step n
// (1/2 m v^{n-1/2} . v^{n+1/2}) summed per workgroup into partials.x.
var<workgroup> ke: array<f32, 256>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>,
        @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    var e = 0.0;
    if (i < n_particles()) {
        let dt = P.f2.x;
        let f = flags_of(i);
        let old = vel[i].xyz;
        var nv = old + acc[i].xyz * dt;
        let fx = vfix[i].xyz;
        if ((f & FIX_X) != 0u) { nv.x = fx.x; }
        if ((f & FIX_Y) != 0u) { nv.y = fx.y; }
        if ((f & FIX_Z) != 0u) { nv.z = fx.z; }
        vel[i] = vec4<f32>(nv, vel[i].w);
        e = 0.5 * pos[i].w * dot(old, nv);
    }
    ke[lid.x] = e;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (lid.x < s) { ke[lid.x] = ke[lid.x] + ke[lid.x + s]; }
        workgroupBarrier();
    }
    if (lid.x == 0u) {
        partials[wid.x].x = ke[0];
    }
}
