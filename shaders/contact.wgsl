// Pass: penalty contact with Coulomb friction against the rigid tool mesh, for particles inside
// the tool's box: the triangles of the particle's cell of the triangle grid (all of them where
// the cell cannot decide), signed distance by angle-weighted pseudonormals; friction heat into
// the particle; force on the tool summed per workgroup.
var<workgroup> fsum: array<vec4<f32>, 256>;
var<workgroup> esum: array<vec2<f32>, 256>;

struct Closest {
    q: vec3<f32>,
    feature: u32, // 0 face, 1..3 edge k-1, 4..6 vertex k-4
}

fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> Closest {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) { return Closest(a, 4u); }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) { return Closest(b, 5u); }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) { return Closest(a + ab * (d1 / (d1 - d3)), 1u); }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) { return Closest(c, 6u); }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) { return Closest(a + ac * (d2 / (d2 - d6)), 3u); }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        return Closest(b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), 2u);
    }
    let den = 1.0 / (va + vb + vc);
    return Closest(a + ab * (vb * den) + ac * (vc * den), 0u);
}

struct Nearest {
    d2: f32,
    q: vec3<f32>,
    n: vec3<f32>,
}

// Word k of the triangle grid stored after the triangle records (u32 bits in vec4s).
fn grid_word(gbase: u32, k: u32) -> u32 {
    let v = tri[gbase + 2u + k / 4u];
    return bitcast<u32>(v[k % 4u]);
}

// The nearer of `best` and triangle t to the point x (tool frame).
fn nearer(best: Nearest, t: u32, x: vec3<f32>) -> Nearest {
    let base = 10u * t;
    let cl = closest_on_triangle(x, tri[base].xyz, tri[base + 1u].xyz, tri[base + 2u].xyz);
    let dd = x - cl.q;
    let d2 = dot(dd, dd);
    if (d2 < best.d2) {
        return Nearest(d2, cl.q, tri[base + 3u + cl.feature].xyz);
    }
    return best;
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>,
        @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    var f_tool = vec4<f32>(0.0);
    var e_sum = vec2<f32>(0.0);
    if (i < n_particles() && P.u4.x == 1u && P.u3.w == 1u) {
        var ax = aux[i];
        var fl = bitcast<u32>(ax.w) & ~CONTACT;
        let offset = P.f11.w;
        let reach = vec3<f32>(offset + P.f1.w * 0.5);
        let xt = pos[i].xyz - P.f11.xyz; // particle in the tool frame
        let fixed_all = (fl & (FIX_X | FIX_Y | FIX_Z)) == (FIX_X | FIX_Y | FIX_Z);
        if (!fixed_all && all(xt >= P.f13.xyz - reach) && all(xt <= P.f14.xyz + reach)) {
            var best = Nearest(1e30, vec3<f32>(0.0), vec3<f32>(0.0, 1.0, 0.0));
            // The triangle grid lists every triangle within its radius of a cell: a nearest
            // triangle found there within that radius is the nearest of all. Otherwise (deep
            // inside the tool, or outside the grid) every triangle is tried.
            var found = false;
            if (P.u4.z == 1u) {
                let gbase = 10u * P.u4.y;
                let g0 = tri[gbase];
                let g1 = tri[gbase + 1u];
                let dims = vec3<i32>(bitcast<vec3<u32>>(g1.xyz));
                let c = vec3<i32>(floor((xt - g0.xyz) / g0.w));
                if (all(c >= vec3<i32>(0)) && all(c < dims)) {
                    let ncell = u32(dims.x * dims.y * dims.z);
                    let l = u32(c.x + dims.x * (c.y + dims.y * c.z));
                    let s0 = grid_word(gbase, l);
                    let s1 = grid_word(gbase, l + 1u);
                    for (var j = s0; j < s1; j = j + 1u) {
                        best = nearer(best, grid_word(gbase, ncell + 1u + j), xt);
                    }
                    found = best.d2 <= g1.w * g1.w;
                }
            }
            if (!found) {
                for (var t = 0u; t < P.u4.y; t = t + 1u) {
                    best = nearer(best, t, xt);
                }
            }
            let best_d2 = best.d2;
            let best_q = best.q;
            let best_n = best.n;
            let d = sqrt(best_d2);
            let inside = dot(xt - best_q, best_n) < 0.0;
            var n = best_n;
            if (d > 1e-12 * P.f1.w) {
                n = (xt - best_q) / d;
                if (inside) { n = -n; }
            }
            var dist = d;
            if (inside) { dist = -d; }
            let gap = dist - offset;
            if (gap < 0.0) {
                let delta = -gap;
                let m = pos[i].w;
                let dt = P.f2.x;
                let kappa = P.f12.w;
                let fn_ = kappa * m * delta / (dt * dt);
                let vrel = vel[i].xyz - P.f12.xyz;
                let vt = vrel - n * dot(vrel, n);
                let vts = length(vt);
                var f = n * fn_;
                var power = 0.0;
                // Speed-dependent friction (Contact::friction_at on the CPU).
                var mu = P.f13.w;
                if (P.f17.x != 0.0) {
                    mu = mu + P.f17.x * exp(-vts / P.f17.y);
                }
                if (mu > 0.0 && vts > 0.0) {
                    let ft = min(mu * fn_, kappa * m * vts / dt);
                    f = f - vt * (ft / vts);
                    power = ft * vts;
                }
                acc[i] = vec4<f32>(acc[i].xyz + f / m, acc[i].w);
                fl = fl | CONTACT;
                if (P.u3.x == 1u && P.f14.w > 0.0 && (fl & FIX_T) == 0u) {
                    xsph[i].w = xsph[i].w + P.f14.w * power / (m * prop(P.pc, ax.x));
                }
                f_tool = vec4<f32>(-f, power * dt);
                e_sum = vec2<f32>(0.5 * fn_ * delta, 1.0);
            }
        }
        aux[i] = vec4<f32>(ax.xyz, bitcast<f32>(fl));
    }
    fsum[lid.x] = f_tool;
    esum[lid.x] = e_sum;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (lid.x < s) {
            fsum[lid.x] = fsum[lid.x] + fsum[lid.x + s];
            esum[lid.x] = esum[lid.x] + esum[lid.x + s];
        }
        workgroupBarrier();
    }
    if (lid.x == 0u) {
        cpart[2u * wid.x] = fsum[0];
        cpart[2u * wid.x + 1u] = vec4<f32>(esum[0], 0.0, 0.0);
    }
}
