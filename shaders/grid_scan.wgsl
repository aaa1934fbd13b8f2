// Pass: exclusive prefix sum of cell_count into cell_start (one workgroup of 256, chunked),
// then cell_count reset to zero for the scatter pass to use as a fill counter.
var<workgroup> part: array<u32, 256>;

@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid: vec3<u32>) {
    let ncells = P.u2.w;
    let t = lid.x;
    let chunk = (ncells + 255u) / 256u;
    let lo = min(t * chunk, ncells);
    let hi = min(lo + chunk, ncells);
    var sum = 0u;
    for (var c = lo; c < hi; c = c + 1u) {
        sum = sum + atomicLoad(&cell_count[c]);
    }
    part[t] = sum;
    workgroupBarrier();
    if (t == 0u) {
        var run = 0u;
        for (var k = 0u; k < 256u; k = k + 1u) {
            let v = part[k];
            part[k] = run;
            run = run + v;
        }
        cell_start[ncells] = run;
    }
    workgroupBarrier();
    var run = part[t];
    for (var c = lo; c < hi; c = c + 1u) {
        cell_start[c] = run;
        run = run + atomicLoad(&cell_count[c]);
        atomicStore(&cell_count[c], 0u);
    }
}
