// Pass: x^{n+1} = x^n + dt (v^{n+1/2} + XSPH), and the largest signal speed c sqrt(rho/rho0) + |v|
// as f32 bits in red[0] (non-negative floats order like their bit patterns); a particle that
// leaves the domain is frozen at its edge and counted.
@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let f = flags_of(i);
    var dv = xsph[i].xyz;
    if ((f & FIX_X) != 0u) { dv.x = 0.0; }
    if ((f & FIX_Y) != 0u) { dv.y = 0.0; }
    if ((f & FIX_Z) != 0u) { dv.z = 0.0; }
    let v = vel[i].xyz;
    let x = pos[i].xyz + (v + dv) * P.f2.x;
    pos[i] = vec4<f32>(x, pos[i].w);
    vel[i].w = acc[i].w; // the density the update pass computed
    if (any(x < vec3<f32>(0.0)) || any(x > P.f16.xyz)) {
        // Thrown out of the domain: debris, frozen at its edge (fixed, failed, no stress, no
        // velocity), as the CPU back end does; red[5..8] tell the host.
        pos[i] = vec4<f32>(clamp(x, vec3<f32>(0.0), P.f16.xyz), pos[i].w);
        vel[i] = vec4<f32>(0.0, 0.0, 0.0, vel[i].w);
        vfix[i] = vec4<f32>(0.0);
        s_a[i] = vec4<f32>(0.0);
        s_b[i] = vec4<f32>(0.0, 0.0, 0.0, s_b[i].w);
        back_a[i] = vec4<f32>(0.0);
        back_b[i] = vec4<f32>(0.0, 0.0, back_b[i].z, back_b[i].w);
        aux[i].w = bitcast<f32>(f | FIX_X | FIX_Y | FIX_Z | FAILED);
        atomicAdd(&red[5], 1u);
        if ((f & FAILED) == 0u) {
            atomicAdd(&red[6], 1u);
            atomicMax(&red[7], i + 1u);
        }
    }
    let t = aux[i].x;
    let c = wave_speed(t) * sqrt(max(vel[i].w / P.f2.y, 1.0));
    let speed = c + length(vel[i].xyz);
    atomicMax(&red[0], bitcast<u32>(speed));
    if (P.u3.z != 0u) {
        // Thermal diffusivity for the explicit diffusion limit.
        atomicMax(&red[4], bitcast<u32>(prop(P.pk, t) / (vel[i].w * prop(P.pc, t))));
    }
}
