// Pass: momentum rate from sigma^n with artificial viscosity and artificial stress, and the
// viscous / artificial-stress heating rate (acc.w).
// Sound speed at the particle's temperature, left in xsph.x by the correction pass.
fn sound_speed(i: u32) -> f32 {
    return xsph[i].x;
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let xi = pos[i].xyz;
    let vi = vel[i].xyz;
    let rhoi = vel[i].w;
    let ai = stress_of(i) * (1.0 / (rhoi * rhoi));
    let arti = art_get(i);
    let h = P.f0.x;
    let eta2 = 0.01 * h * h;
    let alpha = P.f3.x;
    let beta = P.f3.y;
    let nexp = P.f3.w;
    let use_art = P.f3.z > 0.0;
    let ci = sound_speed(i);
    var a = vec3<f32>(0.0);
    var de = 0.0;
    var lap = 0.0;
    let cond = P.u3.z;
    let ti = aux[i].x;
    var ki = 0.0;
    if (cond != 0u) { ki = prop(P.pk, ti); }
    let c = cell_coord(xi);
    let slots = neighbour_slots();
    for (var s = slots.x; s < slots.y; s = s + 1u) {
        let l = neighbour_cell(c, s);
        if (l == NO_CELL) { continue; }
        for (var k = cell_start[l]; k < cell_start[l + 1u]; k = k + 1u) {
            let j = sorted[k];
            if (j == i) { continue; }
            let pr = pair(xi, j);
            if (!pr.inside) { continue; }
            let xij = pr.xij;
            let r2 = pr.r2;
            let kw = pr.kw;
            let g = pr.grad;
            let rhoj = vel[j].w;
            let mj = pos[j].w;
            if (P.u3.w == 1u) {
                let vij = vi - vel[j].xyz;
                var t = ai + stress_of(j) * (1.0 / (rhoj * rhoj));
                var extra = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
                let vx = dot(vij, xij);
                if (vx < 0.0) {
                    let mu = h * vx / (r2 + eta2);
                    let cbar = 0.5 * (ci + sound_speed(j));
                    let rbar = 0.5 * (rhoi + rhoj);
                    let pi = (-alpha * cbar * mu + beta * mu * mu) / rbar;
                    extra = extra - ident() * pi;
                }
                if (use_art) {
                    let f = pow(kw.x / P.f0.w, nexp);
                    extra = extra + (arti + art_get(j)) * f;
                }
                t = t + extra;
                a = a + (t * g) * mj;
                de = de - 0.5 * mj * dot(vij, extra * g);
            }
            if (cond != 0u) {
                let kj = prop(P.pk, aux[j].x);
                let vj = mj / rhoj;
                let dtemp = aux[j].x - ti;
                if (cond == 1u) {
                    lap = lap - vj * (ki + kj) * dtemp * dot(xij, g) / (r2 + eta2);
                } else {
                    lap = lap + vj * (2.0 * ki * kj / (ki + kj)) * dtemp * P.f15.y * kw.x;
                }
            }
        }
    }
    acc[i] = vec4<f32>(a, de);
    // Conduction heating rate (K/s), kept in xsph.w until the update pass.
    var heat = 0.0;
    if (cond != 0u && (flags_of(i) & FIX_T) == 0u) { heat = lap / (rhoi * prop(P.pc, ti)); }
    xsph[i].w = heat;
}
