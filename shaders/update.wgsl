// Pass: continuity, Jaumann stress rate, radial return (bilinear / Cowper-Symonds / Johnson-Cook),
// damage, equation of state, plastic heating; internal energy and plastic work per workgroup.
var<workgroup> sums: array<vec2<f32>, 256>;

fn cs_factor(rate: f32) -> f32 {
    if (P.u1.w == 1u && rate > 0.0) { return 1.0 + pow(rate / P.f6.y, 1.0 / P.f6.x); }
    return 1.0;
}

fn yield_stress(eps: f32, rate: f32, t: f32) -> f32 {
    if (P.u0.w == 1u) {
        return cs_factor(rate) * (P.f5.x + P.f5.z * P.f5.y * eps);
    }
    // Johnson-Cook
    let hard = P.f7.x + P.f7.y * pow(max(eps, 0.0), P.f7.z);
    let rate_f = 1.0 + P.f7.w * log(max(rate / P.f8.y, 1.0));
    let ts = clamp((t - P.f8.z) / (P.f8.w - P.f8.z), 0.0, 1.0);
    let therm = max(1.0 - pow(ts, P.f8.x), 0.0);
    return hard * rate_f * therm;
}

fn von_mises(s: mat3x3<f32>) -> f32 {
    return sqrt(1.5 * ddot3(s, s));
}

// Largest principal value of a symmetric 3x3 matrix (closed form, Smith 1961).
fn max_principal(sig: mat3x3<f32>) -> f32 {
    let p1 = sig[1].x * sig[1].x + sig[2].x * sig[2].x + sig[2].y * sig[2].y;
    let qm = (sig[0].x + sig[1].y + sig[2].z) / 3.0;
    var e1 = max(sig[0].x, max(sig[1].y, sig[2].z));
    if (p1 > 0.0) {
        let p2 = (sig[0].x - qm) * (sig[0].x - qm) + (sig[1].y - qm) * (sig[1].y - qm) + (sig[2].z - qm) * (sig[2].z - qm) + 2.0 * p1;
        let pp = sqrt(p2 / 6.0);
        let b = (sig - ident() * qm) * (1.0 / pp);
        let rr = clamp(determinant(b) / 2.0, -1.0, 1.0);
        e1 = qm + 2.0 * pp * cos(acos(rr) / 3.0);
    }
    return e1;
}

// Pressure of the equation of state (linear or Mie-Gruneisen) at density rho, energy e.
fn eos_pressure(rho: f32, rref: f32, k_mod: f32, e: f32) -> f32 {
    let mu = rho / rref - 1.0;
    if (P.u1.y == 1u) {
        let k0 = rref * P.f6.z * P.f6.z;
        let g0 = P.f9.x;
        if (mu > 0.0) {
            let den = 1.0 - (P.f6.w - 1.0) * mu;
            return k0 * mu * (1.0 + (1.0 - 0.5 * g0) * mu) / (den * den) + g0 * rref * e;
        }
        return k0 * mu + g0 * rref * e;
    }
    return k_mod * mu;
}

// Brittle fracture (damage kind 4): f10.z tensile strength, f9.y K_IC, f9.z residual friction,
// f9.w band width. Strains at the onset of softening and at full damage for Young's modulus e
// and P-wave modulus m (the equivalent strain is the largest principal effective stress over m).
fn brittle_strains(e: f32, m: f32) -> vec2<f32> {
    let nu = P.f15.x;
    let gf = P.f9.y * P.f9.y * (1.0 - nu * nu) / e;
    let e0 = P.f10.z / m;
    let ef = 2.0 * gf / (P.f10.z * P.f9.w);
    return vec2<f32>(e0, max(ef, e0 * (1.0 + 1e-6)));
}

fn brittle_damage_at(kappa: f32, st: vec2<f32>) -> f32 {
    if (kappa <= st.x) { return 0.0; }
    if (kappa >= st.y) { return 1.0; }
    let d = 1.0 - st.x * (st.y - kappa) / (kappa * (st.y - st.x));
    if (d >= 1.0 - 1e-4) { return 1.0; }
    return d;
}

fn brittle_kappa_of(d: f32, st: vec2<f32>) -> f32 {
    if (d >= 1.0) { return st.y; }
    return st.x * st.y / ((1.0 - d) * (st.y - st.x) + st.x);
}

fn brittle_deviator_factor(d: f32, q_eff: f32, p_plus: f32) -> f32 {
    if (d <= 0.0) { return 1.0; }
    var fric = 1.0;
    if (q_eff > 0.0) { fric = min(P.f9.z * p_plus / q_eff, 1.0); }
    return (1.0 - d) + d * fric;
}

fn brittle_effective_q(d: f32, q_nom: f32, p_plus: f32) -> f32 {
    let fric = P.f9.z * p_plus;
    if (d <= 0.0 || d >= 1.0 || q_nom <= fric) { return q_nom; }
    return (q_nom - d * fric) / (1.0 - d);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>,
        @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    var contrib = vec2<f32>(0.0, 0.0);
    if (i < n_particles() && P.u3.w == 0u) {
        // Heat only (solver.mechanics = false): conduction, nothing mechanical.
        var ax = aux[i];
        if (P.u3.x == 1u && (bitcast<u32>(ax.w) & FIX_T) == 0u) {
            let cp = prop(P.pc, ax.x);
            if (P.f16.w > 0.0) {
                ax.x = heat_to_temperature(ax.x, cp * P.f2.x * xsph[i].w, cp);
            } else {
                ax.x = ax.x + P.f2.x * xsph[i].w;
            }
        }
        aux[i] = ax;
        acc[i].w = vel[i].w;
        // No XSPH (xsph.x still holds the sound speed the correction pass left there).
        xsph[i] = vec4<f32>(0.0, 0.0, 0.0, xsph[i].w);
        contrib = vec2<f32>(pos[i].w * ax.y, 0.0);
    } else if (i < n_particles()) {
        let dt = P.f2.x;
        var ax = aux[i];
        let gk = moduli(ax.x);
        let g_mod = gk.x;
        let k_mod = gk.y;
        var f = bitcast<u32>(ax.w);
        let t0 = ax.x;
        // Velocity gradient from v^{n+1/2} (neighbours' densities are still those of step n:
        // the new density goes to acc.w and into vel.w only in the drift pass).
        let xi = pos[i].xyz;
        let vi = vel[i].xyz;
        let rhoi = vel[i].w;
        var g = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
        var ge = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
        var dv = vec3<f32>(0.0);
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
                let kw = pr.kw;
                let grad = pr.grad;
                let mj = pos[j].w;
                let vji = vel[j].xyz - vi;
                g = g + outer3(vji * (mj / vel[j].w), grad);
                ge = ge + outer3(vji * mj, grad);
                dv = dv + vji * (2.0 * mj / (rhoi + vel[j].w) * kw.x);
            }
        }
        // Particles at the penalty wall keep the plain SPH gradient (as on the CPU).
        var l = g;
        if ((f & CONTACT) == 0u) { l = g * minv_get(i); }
        xsph[i] = vec4<f32>(dv * P.f4.x, xsph[i].w);
        let d = (l + transpose(l)) * 0.5;
        let w = (l - transpose(l)) * 0.5;
        let tr = d[0].x + d[1].y + d[2].z;
        let dev = d - ident() * (tr / 3.0);
        var rho = vel[i].w * (1.0 - dt * tr);
        // A failed particle is a fragment: the opening around it is a crack, not dilated material.
        if ((f & FAILED) != 0u) { rho = max(rho, P.f2.y); }
        let rate = sqrt(2.0 / 3.0 * ddot3(dev, dev));
        let s_old = sym_a(s_a[i], s_b[i]);
        let brittle = P.u1.z == 4u;
        var dmg = ax.z;
        // The brittle model stores the nominal deviator; the flow rule acts on the effective one.
        var s_eff = s_old;
        if (brittle && dmg > 0.0) {
            let qn = von_mises(s_old);
            if (qn > 0.0) { s_eff = s_old * (brittle_effective_q(dmg, qn, max(s_b[i].z, 0.0)) / qn); }
        }
        let s_trial = s_eff + (dev * (2.0 * g_mod) + w * s_eff - s_eff * w) * dt;
        var back = sym_a(back_a[i], back_b[i]);
        back = back + (w * back - back * w) * dt;
        var eps_p = s_b[i].w;
        var s_new = s_trial;
        var d_eps = 0.0;
        var sy = 0.0;
        // Fragments of the other damage kinds have no strength; a cracked particle of the
        // brittle model keeps compression and friction.
        let failed = (f & FAILED) != 0u && !brittle;
        let mrate = rate / P.f4.y;
        if (failed) {
            s_new = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
            back = s_new;
        } else if (P.u0.w != 0u) {
            // Johnson-Cook sees the plastic rate at the end of the step: the yield check is
            // against the static surface and the increment solves for its own rate.
            let jc = P.u0.w == 2u;
            let dtr = dt * P.f4.y;
            var check_rate = mrate;
            if (jc) { check_rate = 0.0; }
            let sy_now = yield_stress(eps_p, check_rate, t0);
            let xi = s_trial - back;
            let q = von_mises(xi);
            if (q > sy_now) {
                var h_kin = 0.0;
                if (P.u0.w == 1u) {
                    let r = cs_factor(mrate);
                    h_kin = (1.0 - P.f5.z) * P.f5.y;
                    let h_iso = r * P.f5.z * P.f5.y;
                    d_eps = (q - sy_now) / (3.0 * g_mod + h_kin + h_iso);
                } else {
                    // Safeguarded Newton on q - 3 G d - sigma_y(eps + d, d / dtr) = 0.
                    var lo = 0.0;
                    var hi = q / (3.0 * g_mod);
                    var dd = 0.5 * (q - sy_now) / (3.0 * g_mod);
                    for (var it = 0; it < 40; it = it + 1) {
                        let fd = q - 3.0 * g_mod * dd - yield_stress(eps_p + dd, dd / dtr, t0);
                        if (abs(fd) <= 1e-6 * q) { break; }
                        if (fd > 0.0) { lo = dd; } else { hi = dd; }
                        let step = max(1e-4 * (eps_p + dd), 1e-9);
                        let slope = (q - 3.0 * g_mod * (dd + step) - yield_stress(eps_p + dd + step, (dd + step) / dtr, t0) - fd) / step;
                        let newton = dd - fd / slope;
                        if (slope < 0.0 && newton > lo && newton < hi) { dd = newton; } else { dd = 0.5 * (lo + hi); }
                    }
                    d_eps = max(dd, 0.0);
                }
                let n = xi * (1.0 / q);
                s_new = s_trial - n * (3.0 * g_mod * d_eps);
                back = back + n * (h_kin * d_eps);
                eps_p = eps_p + d_eps;
                var end_rate = mrate;
                if (jc) { end_rate = d_eps / dtr; }
                sy = yield_stress(eps_p, end_rate, t0);
            }
        }
        let rref = reference_density(t0);
        // Crack band: damage from the largest principal effective stress, with the pressure of
        // the step's start energy (the energy needs the nominal stress, which needs the damage).
        var dev_factor = 1.0;
        if (brittle) {
            let young = 9.0 * k_mod * g_mod / (3.0 * k_mod + g_mod);
            let m_mod = k_mod + 4.0 / 3.0 * g_mod;
            let st = brittle_strains(young, m_mod);
            let p_eff = eos_pressure(rho, rref, k_mod, ax.y);
            let e1 = max_principal(s_new - ident() * p_eff) / m_mod;
            let kappa = max(brittle_kappa_of(dmg, st), e1);
            dmg = max(brittle_damage_at(kappa, st), dmg);
            if (dmg > 0.0) {
                dev_factor = brittle_deviator_factor(dmg, von_mises(s_new), max(p_eff, 0.0));
                s_new = s_new * dev_factor;
            }
            if (dmg >= 1.0) { f = f | FAILED; }
        }
        var d_wp = 0.0;
        if (d_eps > 0.0) { d_wp = dev_factor * sy * d_eps / rho; }
        let p_old = s_b[i].z;
        let gen = ge * (1.0 / rhoi);
        let de = (gen + transpose(gen)) * 0.5;
        let sigma_mid = (s_old + s_new) * 0.5 - ident() * p_old;
        var e = ax.y + dt * (ddot3(sigma_mid, de) / rho + acc[i].w);
        var p_new = eos_pressure(rho, rref, k_mod, e);
        if (brittle) {
            if (p_new < 0.0) { p_new = (1.0 - dmg) * p_new; }
        } else if (!failed && P.u1.z != 0u) {
            if (P.u1.z == 1u) {
                dmg = min(dmg + d_eps / P.f10.z, 1.0);
            } else if (P.u1.z == 2u && d_eps > 0.0) {
                let q = von_mises(s_new);
                var triax = 0.0;
                if (q > 0.0) { triax = -p_new / q; }
                var tstar = 0.0;
                if (P.u0.w == 2u) { tstar = clamp((t0 - P.f8.z) / (P.f8.w - P.f8.z), 0.0, 1.0); }
                let ef = (P.f9.y + P.f9.z * exp(P.f9.w * triax)) * (1.0 + P.f10.x * log(max(mrate, 1.0))) * (1.0 + P.f10.y * tstar);
                dmg = min(dmg + d_eps / max(ef, 1e-6), 1.0);
            }
            var fails = dmg >= 1.0;
            if (P.u1.z == 3u) {
                fails = fails || max_principal(s_new - ident() * p_new) > P.f10.z;
            }
            if (fails) {
                dmg = 1.0;
                f = f | FAILED;
                s_new = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
                back = s_new;
            }
        }
        if ((f & FAILED) != 0u) { p_new = max(p_new, 0.0); }
        var t = t0;
        if (P.u3.x == 1u && (f & FIX_T) == 0u) {
            let cp = prop(P.pc, t0);
            if (P.f16.w > 0.0) {
                t = heat_to_temperature(t0, cp * dt * xsph[i].w + P.f4.z * d_wp, cp);
            } else {
                t = t0 + dt * xsph[i].w + P.f4.z * d_wp / cp;
            }
        }
        acc[i].w = rho;
        s_a[i] = vec4<f32>(s_new[0].x, s_new[1].y, s_new[2].z, s_new[1].x);
        s_b[i] = vec4<f32>(s_new[2].x, s_new[2].y, p_new, eps_p);
        back_a[i] = vec4<f32>(back[0].x, back[1].y, back[2].z, back[1].x);
        back_b[i] = vec4<f32>(back[2].x, back[2].y, d_eps / dt, rate);
        aux[i] = vec4<f32>(t, e, dmg, bitcast<f32>(f));
        contrib = vec2<f32>(pos[i].w * e, pos[i].w * d_wp);
        // Peaks as f32 bits (non-negative values order like their bit patterns).
        atomicMax(&red[1], bitcast<u32>(von_mises(s_new)));
        atomicMax(&red[2], bitcast<u32>(max(t, 0.0)));
        atomicMax(&red[3], bitcast<u32>(max(p_new, 0.0)));
    }
    sums[lid.x] = contrib;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (lid.x < s) { sums[lid.x] = sums[lid.x] + sums[lid.x + s]; }
        workgroupBarrier();
    }
    if (lid.x == 0u) {
        partials[2u * wid.x].y = sums[0].x;
        partials[2u * wid.x].z = sums[0].y;
    }
}
