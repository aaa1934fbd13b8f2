// Pass: Randles-Libersky correction matrix M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij, inverted;
// and the Gray-Monaghan artificial stress tensor from the particle's principal stresses.
fn jacobi_eigen(a_in: mat3x3<f32>) -> array<vec4<f32>, 4> {
    // Returns eigenvalues in [0].xyz and eigenvectors as columns [1..3].xyz.
    var m = array<array<f32, 3>, 3>(
        array<f32, 3>(a_in[0].x, a_in[1].x, a_in[2].x),
        array<f32, 3>(a_in[0].y, a_in[1].y, a_in[2].y),
        array<f32, 3>(a_in[0].z, a_in[1].z, a_in[2].z));
    var v = array<array<f32, 3>, 3>(
        array<f32, 3>(1.0, 0.0, 0.0), array<f32, 3>(0.0, 1.0, 0.0), array<f32, 3>(0.0, 0.0, 1.0));
    for (var sweep = 0; sweep < 8; sweep = sweep + 1) {
        for (var pair = 0; pair < 3; pair = pair + 1) {
            var p = 0;
            var q = 1;
            if (pair == 1) { q = 2; }
            if (pair == 2) { p = 1; q = 2; }
            let apq = m[p][q];
            if (abs(apq) < 1e-30) { continue; }
            let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
            var t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
            if (theta == 0.0) { t = 1.0; }
            let c = 1.0 / sqrt(t * t + 1.0);
            let s = t * c;
            for (var k = 0; k < 3; k = k + 1) {
                let mkp = m[k][p];
                let mkq = m[k][q];
                m[k][p] = c * mkp - s * mkq;
                m[k][q] = s * mkp + c * mkq;
            }
            for (var k = 0; k < 3; k = k + 1) {
                let mpk = m[p][k];
                let mqk = m[q][k];
                m[p][k] = c * mpk - s * mqk;
                m[q][k] = s * mpk + c * mqk;
            }
            for (var k = 0; k < 3; k = k + 1) {
                let vp = v[k][p];
                let vq = v[k][q];
                v[k][p] = c * vp - s * vq;
                v[k][q] = s * vp + c * vq;
            }
        }
    }
    return array<vec4<f32>, 4>(
        vec4<f32>(m[0][0], m[1][1], m[2][2], 0.0),
        vec4<f32>(v[0][0], v[1][0], v[2][0], 0.0),
        vec4<f32>(v[0][1], v[1][1], v[2][1], 0.0),
        vec4<f32>(v[0][2], v[1][2], v[2][2], 0.0));
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= n_particles()) { return; }
    let xi = pos[i].xyz;
    if (P.u1.x == 1u) {
        var m = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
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
                let d = pr.xij;
                let g = pr.grad;
                let vj = pos[j].w / vel[j].w;
                m = m + outer3(-d * vj, g);
            }
        }
        if (P.u0.y == 2u) { m[2][2] = 1.0; }
        let det = determinant(m);
        if (det > 1e-3) {
            // Inverse by the adjugate.
            let a = m;
            let inv = mat3x3<f32>(
                vec3<f32>(a[1].y * a[2].z - a[2].y * a[1].z, a[2].y * a[0].z - a[0].y * a[2].z, a[0].y * a[1].z - a[1].y * a[0].z),
                vec3<f32>(a[2].x * a[1].z - a[1].x * a[2].z, a[0].x * a[2].z - a[2].x * a[0].z, a[1].x * a[0].z - a[0].x * a[1].z),
                vec3<f32>(a[1].x * a[2].y - a[2].x * a[1].y, a[2].x * a[0].y - a[0].x * a[2].y, a[0].x * a[1].y - a[1].x * a[0].y));
            minv_set(i, inv * (1.0 / det));
        } else {
            minv_set(i, ident());
        }
    } else {
        minv_set(i, ident());
    }
    let eps = P.f3.z;
    var r_art = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    if (eps > 0.0) {
        let e = jacobi_eigen(stress_of(i));
        let rho2 = vel[i].w * vel[i].w;
        let lam = e[0].xyz;
        let rr = vec3<f32>(select(0.0, -eps * lam.x / rho2, lam.x > 0.0),
                           select(0.0, -eps * lam.y / rho2, lam.y > 0.0),
                           select(0.0, -eps * lam.z / rho2, lam.z > 0.0));
        let q = mat3x3<f32>(e[1].xyz, e[2].xyz, e[3].xyz);
        let dmat = mat3x3<f32>(vec3<f32>(rr.x, 0.0, 0.0), vec3<f32>(0.0, rr.y, 0.0), vec3<f32>(0.0, 0.0, rr.z));
        r_art = q * dmat * transpose(q);
    }
    art_set(i, r_art);
    // Per-particle sound speed for the forces pass (xsph.xyz is free until the update pass).
    xsph[i].x = wave_speed(aux[i].x);
}
