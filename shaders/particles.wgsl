// The workbench viewport: particles drawn as instanced camera-facing triangles or quads (round
// their disc) straight from the display buffer (one vec4 per particle: position in display space,
// field value), and the tool's triangles. Plane strain draws flat discs (splats) wider than
// the particle spacing, so that a workpiece reads as a solid however it is sheared; 3-D draws
// shaded sphere impostors.

struct View {
    view_proj: mat4x4<f32>,
    right: vec4<f32>,  // camera right (display space), w: half size of a particle (m)
    up: vec4<f32>,     // camera up, w: 0 flat squares, 1 spheres
    range: vec4<f32>,  // colour range lo, hi (SI), colour map index, 0
    tool: vec4<f32>,   // tool offset (display space), w: 1 when a tool is drawn
}

@group(0) @binding(0) var<uniform> V: View;
@group(0) @binding(1) var<storage, read> particles: array<vec4<f32>>;

struct ParticleOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) corner: vec2<f32>,
    // The particle's colour (linear), found once per vertex rather than per pixel.
    @location(1) @interpolate(flat) colour: vec3<f32>,
}

fn is_nan(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

@vertex
fn particle_vs(@builtin(vertex_index) v: u32) -> ParticleOut {
    // One plain (not instanced) draw of 3 or 6 vertices per particle: a software rasteriser
    // shades vertices in full SIMD batches only across a draw, not within an instance of 3.
    let per = select(6u, 3u, V.up.w > 0.5);
    let ii = v / per;
    let vi = v % per;
    // Spheres (3-D, a few pixels wide): one triangle round the unit circle, since a software
    // rasteriser's cost is per triangle there. Discs (plane strain, wide and overlapping): a
    // quad of two, which covers fewer pixels than the triangle (4 against 5.2 radius²).
    let p = particles[ii];
    // Corners by arithmetic, not from a local array (a software rasteriser indexes a local
    // array lane by lane). Triangle: at 90°, 210° and 330° on the circle of radius 2.
    var c: vec2<f32>;
    if (V.up.w > 0.5) {
        c = vec2<f32>(select(select(1.7320508, -1.7320508, vi == 1u), 0.0, vi == 0u),
                      select(-1.0, 2.0, vi == 0u));
    } else {
        // Quad: corners 0 1 2, 0 2 3 of (-1,-1) (1,-1) (1,1) (-1,1).
        let q = select(select(vi - 2u, 0u, vi == 3u), vi, vi < 3u);
        c = vec2<f32>(select(-1.0, 1.0, q == 1u || q == 2u), select(-1.0, 1.0, q >= 2u));
    }
    let w = p.xyz + (V.right.xyz * c.x + V.up.xyz * c.y) * V.right.w;
    var o: ParticleOut;
    o.clip = V.view_proj * vec4<f32>(w, 1.0);
    if (is_nan(p.w)) {
        // A failed particle: outside the depth range, so clipped.
        o.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0);
    }
    o.corner = c;
    o.colour = colour_map(clamp((p.w - V.range.x) / max(V.range.y - V.range.x, 1e-30), 0.0, 1.0));
    return o;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// Stop k (0 to 4) of five, by selects rather than from a local array (which a software
// rasteriser indexes lane by lane).
fn pick(k: u32, s0: vec3<f32>, s1: vec3<f32>, s2: vec3<f32>, s3: vec3<f32>,
        s4: vec3<f32>) -> vec3<f32> {
    return select(select(select(select(s4, s3, k == 3u), s2, k == 2u), s1, k == 1u), s0, k == 0u);
}

// The colour maps of src/workbench/fields.rs (COLOUR_MAPS: five sRGB stops each).
fn stop(m: u32, k: u32) -> vec3<f32> {
    if (m == 1u) {
        return pick(k, vec3<f32>(0.267, 0.005, 0.329), vec3<f32>(0.231, 0.322, 0.545),
                    vec3<f32>(0.129, 0.569, 0.549), vec3<f32>(0.369, 0.788, 0.384),
                    vec3<f32>(0.992, 0.906, 0.145));
    }
    if (m == 2u) {
        return pick(k, vec3<f32>(0.10), vec3<f32>(0.31), vec3<f32>(0.52), vec3<f32>(0.73),
                    vec3<f32>(0.95));
    }
    return pick(k, vec3<f32>(0.19, 0.07, 0.23), vec3<f32>(0.12, 0.57, 0.85),
                vec3<f32>(0.28, 0.82, 0.42), vec3<f32>(0.96, 0.78, 0.15),
                vec3<f32>(0.80, 0.10, 0.07));
}

fn colour_map(t: f32) -> vec3<f32> {
    let m = min(u32(V.range.z), 2u);
    let x = clamp(t, 0.0, 1.0) * 4.0;
    let k = min(u32(floor(x)), 3u);
    let f = x - f32(k);
    return srgb_to_linear(mix(stop(m, k), stop(m, k + 1u), f));
}

@fragment
fn particle_fs(i: ParticleOut) -> @location(0) vec4<f32> {
    let base = i.colour;
    let r2 = dot(i.corner, i.corner);
    if (r2 > 1.0) {
        discard;
    }
    if (V.up.w < 0.5) {
        return vec4<f32>(base, 1.0);
    }
    // Sphere impostor lit from the upper left of the view.
    let n = vec3<f32>(i.corner, sqrt(1.0 - r2));
    let light = normalize(vec3<f32>(-0.4, 0.5, 0.77));
    let shade = 0.35 + 0.65 * max(dot(n, light), 0.0);
    return vec4<f32>(base * shade, 1.0);
}

struct ToolOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn tool_vs(@location(0) pos: vec3<f32>) -> ToolOut {
    var o: ToolOut;
    let w = pos + V.tool.xyz;
    o.clip = V.view_proj * vec4<f32>(w, 1.0);
    o.world = w;
    return o;
}

@fragment
fn tool_fs(i: ToolOut) -> @location(0) vec4<f32> {
    // Flat shading from the screen-space derivatives of the position.
    let n = normalize(cross(dpdx(i.world), dpdy(i.world)));
    let toward = normalize(cross(V.right.xyz, V.up.xyz));
    let lit = 0.45 + 0.55 * abs(dot(n, normalize(toward + 0.4 * V.up.xyz - 0.3 * V.right.xyz)));
    return vec4<f32>(vec3<f32>(0.55, 0.58, 0.64) * lit, 1.0);
}
