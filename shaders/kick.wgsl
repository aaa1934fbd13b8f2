// Pass: v^{n+1/2} = v^{n-1/2} + dt a^n with prescribed components held; kinetic energy at step n
// (1/2 m v^{n-1/2} . v^{n+1/2}) summed per workgroup into partials.x.
var<workgroup> ke: array<vec4<f32>, 256>;
var<workgroup> react: array<vec4<f32>, 256>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>,
        @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    var e = vec4<f32>(0.0);
    var r_moving = vec4<f32>(0.0);
    if (i < n_particles()) {
        let dt = P.f2.x;
        let f = flags_of(i);
        let old = vel[i].xyz;
        var nv = old + acc[i].xyz * dt;
        let fx = vfix[i].xyz;
        let m = pos[i].w;
        // Reaction of the constraint on held components: -m a.
        var r = vec3<f32>(0.0);
        if ((f & FIX_X) != 0u) { nv.x = fx.x; r.x = -m * acc[i].x; }
        if ((f & FIX_Y) != 0u) { nv.y = fx.y; r.y = -m * acc[i].y; }
        if ((f & FIX_Z) != 0u) { nv.z = fx.z; r.z = -m * acc[i].z; }
        vel[i] = vec4<f32>(nv, vel[i].w);
        e = vec4<f32>(0.5 * m * dot(old, nv), dot(r, fx), 0.0, 0.0);
        let moving = any(fx != vec3<f32>(0.0)) && (f & (FIX_X | FIX_Y | FIX_Z)) != 0u;
        if (moving) { r_moving = vec4<f32>(r, 0.0); }
    }
    ke[lid.x] = e;
    react[lid.x] = r_moving;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (lid.x < s) {
            ke[lid.x] = ke[lid.x] + ke[lid.x + s];
            react[lid.x] = react[lid.x] + react[lid.x + s];
        }
        workgroupBarrier();
    }
    if (lid.x == 0u) {
        // partials: [2w] = KE, IE, plastic work, constraint power; [2w+1] = moving reaction xyz.
        partials[2u * wid.x].x = ke[0].x;
        partials[2u * wid.x].w = ke[0].y;
        partials[2u * wid.x + 1u] = react[0];
    }
}
