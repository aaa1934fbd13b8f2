// Shared declarations of every SPH pass: parameters, particle buffers, grid, kernel, helpers.
// Concatenated in front of each pass file by src/sim/gpu/mod.rs.

struct Params {
    u0: vec4<u32>,  // n, dim, kernel (0 cubic spline, 1 Wendland), law (0 elastic, 1 bilinear, 2 Johnson-Cook)
    u1: vec4<u32>,  // correction, eos (0 linear, 1 Mie-Gruneisen), damage (0 none, 1 strain, 2 JC, 3 tensile, 4 brittle), has_cs
    u2: vec4<u32>,  // grid dims x, y, z, cell count
    u3: vec4<u32>,  // thermal on, workgroups of the particle passes, conduction (0 none, 1 Brookshaw, 2 PSE), mechanics on
    f0: vec4<f32>,  // h, support, kernel norm, W(dx)
    f1: vec4<f32>,  // grid origin xyz, cell size
    f2: vec4<f32>,  // dt, rho0, G, K
    f3: vec4<f32>,  // av alpha, av beta, artificial stress eps, exponent
    f4: vec4<f32>,  // xsph, rate divisor, Taylor-Quinney, c_p
    f5: vec4<f32>,  // bilinear sigma0, E_p, beta, reference temperature of the thermal strain
    f6: vec4<f32>,  // CS p, CS D, EOS c0, EOS s
    f7: vec4<f32>,  // JC A, B, n, C
    f8: vec4<f32>,  // JC m, eps0, T_ref, T_melt
    f9: vec4<f32>,  // EOS gamma0, d1, d2, d3
    f10: vec4<f32>, // d4, d5, failure strain or tensile strength, 0
    u4: vec4<u32>,  // tool on, triangle count, triangle grid present, 0
    f11: vec4<f32>, // tool offset from the local origin xyz, contact offset (m)
    f12: vec4<f32>, // tool velocity xyz, penalty factor
    f13: vec4<f32>, // tool mesh lower corner (tool frame) xyz, friction coefficient
    f14: vec4<f32>, // tool mesh upper corner (tool frame) xyz, friction heat fraction
    pe: vec4<f32>,  // E(T): form (0 constant, 1 exp-decay, 2 power, 3 logarithmic), a, b, c or offset
    pc: vec4<f32>,  // c_p(T), same encoding
    pk: vec4<f32>,  // conductivity(T), same encoding
    pa: vec4<f32>,  // secant thermal expansion alpha(T), same encoding (constant 0: none)
    f15: vec4<f32>, // Poisson ratio, PSE factor 2/(m2 h^2), latent heat (J/kg), melting temperature
    f16: vec4<f32>, // domain extent xyz (the local frame's domain is [0, extent]), melting range (0: no melting)
    f17: vec4<f32>, // friction speed drop, its decay speed (m/s), 0, 0
    tab: array<vec4<f32>, 16>, // tables: 8 (T, value) points per property, 2 per vec4; property k at 4k
}

// A temperature-dependent property (T clamped to [1, 1700] K as on the CPU).
fn prop(p: vec4<f32>, t_in: f32) -> f32 {
    let t = clamp(t_in, 1.0, 1700.0);
    let form = u32(p.x + 0.5);
    if (form == 4u) {
        // Piecewise linear through up to 8 points, constant outside (p.y: table, p.z: count).
        let base = 4u * u32(p.y + 0.5);
        let count = u32(p.z + 0.5);
        var prev = vec2<f32>(P.tab[base].x, P.tab[base].y);
        if (t <= prev.x) { return prev.y; }
        for (var k = 1u; k < count; k = k + 1u) {
            let q = P.tab[base + k / 2u];
            var pt = q.xy;
            if (k % 2u == 1u) { pt = q.zw; }
            if (t <= pt.x) { return prev.y + (t - prev.x) / (pt.x - prev.x) * (pt.y - prev.y); }
            prev = pt;
        }
        return prev.y;
    }
    if (form == 1u) { return p.y - p.z * t * exp(-p.w / t); }
    // The fits' argument (T plus the offset, e.g. the temperature in deg C) is kept >= 1.
    if (form == 2u) { return p.y * pow(max(t + p.w, 1.0), p.z); }
    if (form == 3u) { return p.y * log(max(t + p.w, 1.0)) + p.z; }
    return p.y;
}

// Shear and bulk modulus at temperature t.
fn moduli(t: f32) -> vec2<f32> {
    let e = prop(P.pe, t);
    let nu = P.f15.x;
    return vec2<f32>(e / (2.0 * (1.0 + nu)), e / (3.0 * (1.0 - 2.0 * nu)));
}

fn wave_speed(t: f32) -> f32 {
    let gk = moduli(t);
    return sqrt((gk.y + 4.0 / 3.0 * gk.x) / P.f2.y);
}

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> pos: array<vec4<f32>>;    // xyz (local frame), mass
@group(0) @binding(2) var<storage, read_write> vel: array<vec4<f32>>;    // xyz, density
@group(0) @binding(3) var<storage, read_write> s_a: array<vec4<f32>>;    // S xx, yy, zz, xy
@group(0) @binding(4) var<storage, read_write> s_b: array<vec4<f32>>;    // S xz, yz, pressure, eps_p
@group(0) @binding(5) var<storage, read_write> back_a: array<vec4<f32>>; // back stress xx, yy, zz, xy
@group(0) @binding(6) var<storage, read_write> back_b: array<vec4<f32>>; // back stress xz, yz, eps_p rate, strain rate
@group(0) @binding(7) var<storage, read_write> aux: array<vec4<f32>>;    // temperature, e, damage, flags (bits)
@group(0) @binding(8) var<storage, read_write> vfix: array<vec4<f32>>;   // prescribed velocity
@group(0) @binding(9) var<storage, read_write> acc: array<vec4<f32>>;    // acceleration, viscous heating (then the new density)
@group(0) @binding(10) var<storage, read_write> minv: array<vec4<f32>>;   // symmetric M^-1: 2 per particle (xx yy zz xy, xz yz)
@group(0) @binding(11) var<storage, read_write> art: array<vec4<f32>>;    // artificial stress, symmetric, 2 per particle
@group(0) @binding(12) var<storage, read_write> xsph: array<vec4<f32>>;   // XSPH velocity, heating rate (K/s)
@group(0) @binding(13) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(14) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(15) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(16) var<storage, read_write> red: array<atomic<u32>>;  // max signal speed, von Mises, temperature, pressure, diffusivity (f32 bits); particles ejected, of them intact, 1 + index of an intact one
@group(0) @binding(17) var<storage, read_write> partials: array<vec4<f32>>; // per workgroup: [KE, IE, plastic work, constraint power], [moving reaction xyz, 0]
@group(0) @binding(18) var<storage, read_write> tri: array<vec4<f32>>;      // per triangle: a, b, c, n_face, n_e0..2, n_v0..2
@group(0) @binding(19) var<storage, read_write> cpart: array<vec4<f32>>;    // per workgroup: force on tool xyz + friction work, stored energy + count

const FIX_X: u32 = 1u;
const FIX_Y: u32 = 2u;
const FIX_Z: u32 = 4u;
const FIX_T: u32 = 8u;
const FAILED: u32 = 16u;
const CONTACT: u32 = 32u;

fn n_particles() -> u32 { return P.u0.x; }
fn flags_of(i: u32) -> u32 { return bitcast<u32>(aux[i].w); }

// Kernel value and dW/dr (support 2h).
fn kernel(r: f32) -> vec2<f32> {
    let h = P.f0.x;
    let q = r / h;
    if (q >= 2.0) { return vec2<f32>(0.0, 0.0); }
    let nrm = P.f0.z;
    if (P.u0.z == 0u) {
        if (q < 1.0) {
            return vec2<f32>(nrm * (1.0 - 1.5 * q * q + 0.75 * q * q * q), nrm / h * (-3.0 * q + 2.25 * q * q));
        }
        let t = 2.0 - q;
        return vec2<f32>(nrm * 0.25 * t * t * t, -nrm / h * 0.75 * t * t);
    }
    let t = 1.0 - 0.5 * q;
    let t3 = t * t * t;
    return vec2<f32>(nrm * t3 * t * (2.0 * q + 1.0), -nrm / h * 5.0 * q * t3);
}

fn cell_coord(x: vec3<f32>) -> vec3<i32> {
    let c = vec3<i32>(floor((x - P.f1.xyz) / P.f1.w));
    let d = vec3<i32>(P.u2.xyz);
    return clamp(c, vec3<i32>(0), d - vec3<i32>(1));
}

fn cell_index(c: vec3<i32>) -> u32 {
    let d = vec3<i32>(P.u2.xyz);
    return u32(c.x + d.x * (c.y + d.y * c.z));
}

fn sym_a(a: vec4<f32>, b: vec4<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(vec3<f32>(a.x, a.w, b.x), vec3<f32>(a.w, a.y, b.y), vec3<f32>(b.x, b.y, a.z));
}

fn stress_of(i: u32) -> mat3x3<f32> {
    let s = sym_a(s_a[i], s_b[i]);
    let p = s_b[i].z;
    return s - mat3x3<f32>(vec3<f32>(p, 0.0, 0.0), vec3<f32>(0.0, p, 0.0), vec3<f32>(0.0, 0.0, p));
}

fn outer3(a: vec3<f32>, b: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(a * b.x, a * b.y, a * b.z);
}

fn ddot3(a: mat3x3<f32>, b: mat3x3<f32>) -> f32 {
    return dot(a[0], b[0]) + dot(a[1], b[1]) + dot(a[2], b[2]);
}

fn ident() -> mat3x3<f32> {
    return mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
}

// Neighbour cell range for the 3^dim block around particle cell c: returns z extent.
// The neighbour cells of a cell: slots 0..27 with dx fastest, then dy, then dz (each -1..1);
// plane strain uses the middle z layer only (slots 9..18).
fn neighbour_slots() -> vec2<u32> {
    if (P.u0.y == 3u) { return vec2<u32>(0u, 27u); }
    return vec2<u32>(9u, 18u);
}

const NO_CELL: u32 = 0xffffffffu;

// The cell in slot s around cell c, or NO_CELL outside the grid.
fn neighbour_cell(c: vec3<i32>, s: u32) -> u32 {
    let cc = c + vec3<i32>(i32(s % 3u) - 1, i32((s / 3u) % 3u) - 1, i32(s / 9u) - 1);
    if (any(cc < vec3<i32>(0)) || any(cc >= vec3<i32>(P.u2.xyz))) { return NO_CELL; }
    return cell_index(cc);
}

// Particle j seen from position xi: inside the kernel support or not, separation xi - xj,
// its square and length, kernel W and dW/dr, and the kernel gradient.
struct Pair {
    inside: bool,
    xij: vec3<f32>,
    r2: f32,
    r: f32,
    kw: vec2<f32>,
    grad: vec3<f32>,
}

fn pair(xi: vec3<f32>, j: u32) -> Pair {
    let xij = xi - pos[j].xyz;
    let r2 = dot(xij, xij);
    if (r2 >= P.f0.y * P.f0.y) {
        return Pair(false, xij, r2, 0.0, vec2<f32>(0.0), vec3<f32>(0.0));
    }
    let r = sqrt(r2);
    let kw = kernel(r);
    return Pair(true, xij, r2, r, kw, xij * (kw.y / max(r, 1e-30)));
}

fn sym_pack_a(m: mat3x3<f32>) -> vec4<f32> { return vec4<f32>(m[0].x, m[1].y, m[2].z, m[1].x); }
fn sym_pack_b(m: mat3x3<f32>) -> vec4<f32> { return vec4<f32>(m[2].x, m[2].y, 0.0, 0.0); }
fn minv_get(i: u32) -> mat3x3<f32> { return sym_a(minv[2u * i], minv[2u * i + 1u]); }
fn minv_set(i: u32, m: mat3x3<f32>) { minv[2u * i] = sym_pack_a(m); minv[2u * i + 1u] = sym_pack_b(m); }
fn art_get(i: u32) -> mat3x3<f32> { return sym_a(art[2u * i], art[2u * i + 1u]); }
fn art_set(i: u32, m: mat3x3<f32>) { art[2u * i] = sym_pack_a(m); art[2u * i + 1u] = sym_pack_b(m); }

// The stress-free density at temperature t: rho0 shrunk by the thermal strain alpha(T) (T - T0).
fn reference_density(t: f32) -> f32 {
    let e = 1.0 + prop(P.pa, t) * (t - P.f5.w);
    return P.f2.y / (e * e * e);
}

// Temperature after adding heat q (J/kg) at t0 with c_p held: the melting range takes its
// latent heat (an apparent capacity c_p + L / range), integrated exactly segment by segment.
fn heat_to_temperature(t0: f32, q_in: f32, cp: f32) -> f32 {
    if (P.f16.w <= 0.0) { return t0 + q_in / cp; }
    let ts = P.f15.w - 0.5 * P.f16.w;
    let tl = P.f15.w + 0.5 * P.f16.w;
    let c_mush = cp + P.f15.z / P.f16.w;
    var t = t0;
    var q = q_in;
    for (var k = 0; k < 3; k = k + 1) {
        var c = cp;
        var lo = -3.0e38;
        var hi = ts;
        if (t < ts || (t == ts && q < 0.0)) {
        } else if (t < tl || (t == tl && q < 0.0)) {
            c = c_mush; lo = ts; hi = tl;
        } else {
            lo = tl; hi = 3.0e38;
        }
        let reached = t + q / c;
        if (reached >= lo && reached <= hi) { return reached; }
        var edge = lo;
        if (q > 0.0) { edge = hi; }
        q = q - c * (edge - t);
        t = edge;
    }
    return t + q / cp;
}
