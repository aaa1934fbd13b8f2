// Display pass: one vec4 per particle for the workbench's renderer, written from the live SPH
// state without leaving the GPU: position relative to the grid origin (m) and the chosen
// field's SI value. A failed particle gets NaN, which the renderer leaves out.

struct Display {
    u: vec4<u32>, // field (0 von Mises, 1 plastic strain, 2 plastic strain rate, 3 T, 4 p, 5 damage, 6 speed), n, 0, 0
}

@group(0) @binding(0) var<uniform> D: Display;
@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> s_a: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> s_b: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> back_b: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> aux: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> out: array<vec4<f32>>;

const FAILED: u32 = 16u;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= D.u.y) { return; }
    let a = s_a[i];
    let b = s_b[i];
    var value = 0.0;
    switch D.u.x {
        case 0u: {
            // Deviatoric stress (sxx, syy, szz, sxy | sxz, syz): sqrt(3/2 s:s).
            let ss = a.x * a.x + a.y * a.y + a.z * a.z + 2.0 * (a.w * a.w + b.x * b.x + b.y * b.y);
            value = sqrt(1.5 * ss);
        }
        case 1u: { value = b.w; }
        case 2u: { value = back_b[i].z; }
        case 3u: { value = aux[i].x; }
        case 4u: { value = b.z; }
        case 5u: { value = aux[i].z; }
        default: { value = length(vel[i].xyz); }
    }
    if ((bitcast<u32>(aux[i].w) & FAILED) != 0u) {
        value = bitcast<f32>(0x7fc00000u);
    }
    out[i] = vec4<f32>(pos[i].xyz, value);
}
