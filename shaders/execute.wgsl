// sdmp execution measures (override EXEC = true): appended to rollout.wgsl by the host
// (src/engine/gpu/pipeline.rs), called from its `main` only under `if (EXEC)`, so the
// plain kernel (EXEC = false) folds every call away.
//
// The f32 operations, in the order of the CPU lanes (the contract is "GPU = CPU f32 bit
// for bit", tests/gpu_execution.rs):
// * rates: src/engine/cpu/execute.rs (`rates`), the module docs of src/engine/execution:
//     v = z / tau, a = (alpha_z (nbz e - z) + f) / tt, j = (a - a_prev) / dt (k >= 1),
//     peaks of |v|, |a|, |j| per joint;
// * body frames and placed shapes: src/engine/execution/geometry.rs (`BodyFrames`,
//   `place_all`, `closest_pair`, `closest_link`), dense (no structure codes: the CPU
//   geometry multiplies every entry);
// * closed-form distances: src/arm/collision/distance_f32.rs, line by line (`f32::INFINITY`
//   there is BIG here: every depth it bounds is finite, so min() returns the same value).
// Every dot product is written (x x + y y) + z z (dot3; never the builtin dot, whose order
// is the implementation's) and every cross product by hand.
//
// Geometry table `geom` (host: engine::gpu::execute::geometry_table), vec4 rows, integers
// bitcast from u32:
//   [0] alpha_z, -beta_z, -, -
//   [1] box lo xyz, n_links       [2] box hi xyz, n_pairs
//   [3] has_box, links_base, pairs_base, shapes_base
//   links_base + l:  (start, end, body, -)         shapes of link l: start..end
//   pairs_base + p:  (a, b, -, -)                  links of checked pair p
//   shapes_base + 2s, +1: (a xyz, radius), (b xyz, kind)   0 sphere (b = a), 1 capsule

struct ExecScore {
    velocity: array<f32, 8>,
    acceleration: array<f32, 8>,
    jerk: array<f32, 8>,
    self_distance: f32,
    self_pair: u32,
    self_step: u32,
    clearance: f32,
    clearance_link: u32,
    clearance_step: u32,
    pad0: u32,
    pad1: u32,
}

// One rollout's record: the task score and the execution measures (160 bytes).
struct Executed {
    score: Score,
    exec: ExecScore,
}

@group(0) @binding(7) var<storage, read_write> executed: array<Executed>;
@group(0) @binding(8) var<storage, read> geom: array<vec4<f32>>;

const NO_INDEX: u32 = 0xffffffffu;

var<private> X: ExecScore;
var<private> PREV_A: array<f32, MAX_D>;
// body frames of the current sample: rows FR[3b..3b+2] and origin FP[b] of body b
var<private> FR: array<vec3<f32>, 27>;
var<private> FP: array<vec3<f32>, 9>;

fn gu(r: u32, c: u32) -> u32 {
    return bitcast<u32>(geom[r][c]);
}

fn exec_init() {
    X.self_distance = BIG;
    X.self_pair = NO_INDEX;
    X.self_step = 0u;
    X.clearance = BIG;
    X.clearance_link = NO_INDEX;
    X.clearance_step = 0u;
}

fn exec_rates(k: u32, e: array<f32, MAX_D>, z: array<f32, MAX_D>, f: array<f32, MAX_D>) {
    let az = geom[0].x;
    let nbz = geom[0].y;
    for (var d = 0u; d < D; d++) {
        let v = z[d] / P.tau;
        let a = (az * (nbz * e[d] - z[d]) + f[d]) / P.tt;
        X.velocity[d] = max(X.velocity[d], abs(v));
        X.acceleration[d] = max(X.acceleration[d], abs(a));
        if (k >= 1u) {
            let j = (a - PREV_A[d]) / P.dt;
            X.jerk[d] = max(X.jerk[d], abs(j));
        }
        PREV_A[d] = a;
    }
}

// geometry.rs `BodyFrames::new`
fn body_frames(y: array<f32, MAX_D>) {
    FR[0] = vec3<f32>(1.0, 0.0, 0.0);
    FR[1] = vec3<f32>(0.0, 1.0, 0.0);
    FR[2] = vec3<f32>(0.0, 0.0, 1.0);
    FP[0] = vec3<f32>(0.0);
    var r0 = FR[0];
    var r1 = FR[1];
    var r2 = FR[2];
    var p = vec3<f32>(0.0);
    for (var j = 0u; j < NJ; j++) {
        let a = P.chain[3u * j];
        let b = P.chain[3u * j + 1u];
        let c = P.chain[3u * j + 2u];
        var m0 = a.xyz;
        var m1 = b.xyz;
        var m2 = c.xyz;
        if (j == 0u) {
            p = vec3<f32>(a.w, b.w, c.w);
        } else {
            let t = vec3<f32>(a.w, b.w, c.w);
            p = p + vec3<f32>(dot3(r0, t), dot3(r1, t), dot3(r2, t));
            m0 = r0.x * a.xyz + r0.y * b.xyz + r0.z * c.xyz;
            m1 = r1.x * a.xyz + r1.y * b.xyz + r1.z * c.xyz;
            m2 = r2.x * a.xyz + r2.y * b.xyz + r2.z * c.xyz;
        }
        let sc = sincos(y[j]);
        let sq = sc.x;
        let cq = sc.y;
        r0 = vec3<f32>(cq * m0.x + sq * m0.y, cq * m0.y - sq * m0.x, m0.z);
        r1 = vec3<f32>(cq * m1.x + sq * m1.y, cq * m1.y - sq * m1.x, m1.z);
        r2 = vec3<f32>(cq * m2.x + sq * m2.y, cq * m2.y - sq * m2.x, m2.z);
        FR[3u * (j + 1u)] = r0;
        FR[3u * (j + 1u) + 1u] = r1;
        FR[3u * (j + 1u) + 2u] = r2;
        FP[j + 1u] = p;
    }
}

// geometry.rs `BodyFrames::place`
fn place(b: u32, u: vec3<f32>) -> vec3<f32> {
    if (b == 0u) {
        return u;
    }
    let p = FP[b];
    return vec3<f32>(
        dot3(FR[3u * b], u) + p.x,
        dot3(FR[3u * b + 1u], u) + p.y,
        dot3(FR[3u * b + 2u], u) + p.z);
}

struct Placed {
    a: vec3<f32>,
    b: vec3<f32>,
    r: f32,
    kind: u32,
}

fn placed(s: u32, body: u32) -> Placed {
    let base = gu(3u, 3u) + 2u * s;
    let u = geom[base];
    let v = geom[base + 1u];
    var out: Placed;
    out.a = place(body, u.xyz);
    out.b = place(body, v.xyz);
    out.r = u.w;
    out.kind = bitcast<u32>(v.w);
    return out;
}

// ---- distance_f32.rs ----

fn clampf(x: f32, lo: f32, hi: f32) -> f32 {
    return min(max(x, lo), hi);
}

fn cross3(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

fn point_segment_sq(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>) -> f32 {
    let d = b - a;
    let dd = dot3(d, d);
    var t = 0.0;
    if (dd > 0.0) {
        t = clampf(dot3(p - a, d) / dd, 0.0, 1.0);
    }
    let e = (a + t * d) - p;
    return dot3(e, e);
}

fn segment_segment_sq(p1: vec3<f32>, q1: vec3<f32>, p2: vec3<f32>, q2: vec3<f32>) -> f32 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = dot3(d1, d1);
    let e = dot3(d2, d2);
    let ends = min(min(min(point_segment_sq(p1, p2, q2), point_segment_sq(q1, p2, q2)),
        point_segment_sq(p2, p1, q1)), point_segment_sq(q2, p1, q1));
    if (a == 0.0 || e == 0.0) {
        return ends;
    }
    let b = dot3(d1, d2);
    let c = dot3(d1, r);
    let f = dot3(d2, r);
    let n = cross3(d1, d2);
    let denom = dot3(n, n);
    var s = 0.0;
    if (denom > 0.0) {
        s = clampf(dot3(n, cross3(d2, r)) / denom, 0.0, 1.0);
    }
    var t = (b * s + f) / e;
    if (t < 0.0) {
        t = 0.0;
        s = clampf(-c / a, 0.0, 1.0);
    } else if (t > 1.0) {
        t = 1.0;
        s = clampf((b - c) / a, 0.0, 1.0);
    }
    let w = (p1 + s * d1) - (p2 + t * d2);
    return min(dot3(w, w), ends);
}

fn point_box_sq(p: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    var d2 = 0.0;
    for (var i = 0u; i < 3u; i++) {
        let o = max(max(lo[i] - p[i], p[i] - hi[i]), 0.0);
        d2 = d2 + o * o;
    }
    return d2;
}

fn point_box(p: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let d2 = point_box_sq(p, lo, hi);
    var depth = BIG;
    for (var i = 0u; i < 3u; i++) {
        depth = min(min(depth, p[i] - lo[i]), hi[i] - p[i]);
    }
    if (d2 > 0.0) {
        return sqrt(d2);
    }
    return -depth;
}

fn segment_box_sq(a: vec3<f32>, b: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let d = b - a;
    var ts = array<f32, 8>(0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0);
    var n = 1u;
    for (var i = 0u; i < 3u; i++) {
        if (d[i] != 0.0) {
            let t_lo = (lo[i] - a[i]) / d[i];
            if (t_lo > 0.0 && t_lo < 1.0) {
                ts[n] = t_lo;
                n++;
            }
            let t_hi = (hi[i] - a[i]) / d[i];
            if (t_hi > 0.0 && t_hi < 1.0) {
                ts[n] = t_hi;
                n++;
            }
        }
    }
    n++; // ts[n - 1] = 1 (the array is filled with 1)
    // insertion sort of ts[1 .. n - 1]
    for (var k = 2u; k < n - 1u; k++) {
        let v = ts[k];
        var j = k;
        loop {
            if (!(j > 1u && ts[j - 1u] > v)) {
                break;
            }
            ts[j] = ts[j - 1u];
            j--;
        }
        ts[j] = v;
    }
    var best = min(point_box_sq(a, lo, hi), point_box_sq(b, lo, hi));
    for (var k = 0u; k < n - 1u; k++) {
        let t0 = ts[k];
        let t1 = ts[k + 1u];
        if (t1 <= t0) {
            continue;
        }
        let m = a + (0.5 * (t0 + t1)) * d;
        var qa = 0.0;
        var qb = 0.0;
        for (var i = 0u; i < 3u; i++) {
            let out_lo = m[i] < lo[i];
            let out_hi = m[i] > hi[i];
            if (out_lo || out_hi) {
                let bound = select(hi[i], lo[i], out_lo);
                qa = qa + d[i] * d[i];
                qb = qb + 2.0 * d[i] * (a[i] - bound);
            }
        }
        var p = m;
        if (qa > 0.0) {
            p = a + clampf(-qb / (2.0 * qa), t0, t1) * d;
        }
        best = min(best, point_box_sq(p, lo, hi));
    }
    return best;
}

fn depth_at(c: array<f32, 6>, kk: array<f32, 6>, t: f32) -> f32 {
    var m = BIG;
    for (var j = 0u; j < 6u; j++) {
        m = min(m, c[j] + kk[j] * t);
    }
    return m;
}

fn capsule_box(a: vec3<f32>, b: vec3<f32>, r: f32, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let d2 = segment_box_sq(a, b, lo, hi);
    if (d2 > 0.0) {
        return sqrt(d2) - r;
    }
    let d = b - a;
    var c: array<f32, 6>;
    var kk: array<f32, 6>;
    for (var i = 0u; i < 3u; i++) {
        c[2u * i] = a[i] - lo[i];
        kk[2u * i] = d[i];
        c[2u * i + 1u] = hi[i] - a[i];
        kk[2u * i + 1u] = -d[i];
    }
    var best = max(depth_at(c, kk, 0.0), depth_at(c, kk, 1.0));
    for (var j = 0u; j < 6u; j++) {
        for (var l = j + 1u; l < 6u; l++) {
            let dk = kk[j] - kk[l];
            if (dk != 0.0) {
                let t = (c[l] - c[j]) / dk;
                if (t > 0.0 && t < 1.0) {
                    best = max(best, depth_at(c, kk, t));
                }
            }
        }
    }
    return -best - r;
}

// geometry.rs `pair_distance`
fn pair_distance(u: Placed, v: Placed) -> f32 {
    if (u.kind == 0u && v.kind == 0u) {
        let d = u.a - v.a;
        return sqrt(dot3(d, d)) - u.r - v.r;
    }
    if (u.kind == 0u) {
        return sqrt(point_segment_sq(u.a, v.a, v.b)) - u.r - v.r;
    }
    if (v.kind == 0u) {
        return sqrt(point_segment_sq(v.a, u.a, u.b)) - v.r - u.r;
    }
    return sqrt(segment_segment_sq(u.a, u.b, v.a, v.b)) - u.r - v.r;
}

// geometry.rs `box_distance`
fn box_distance(u: Placed, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    if (u.kind == 0u) {
        return point_box(u.a, lo, hi) - u.r;
    }
    return capsule_box(u.a, u.b, u.r, lo, hi);
}

// geometry.rs `closest_pair` and `closest_link`, then execute.rs `distances`
fn exec_distances(k: u32, y: array<f32, MAX_D>) {
    let n_links = gu(1u, 3u);
    let n_pairs = gu(2u, 3u);
    let has_box = gu(3u, 0u);
    if (n_pairs == 0u && has_box == 0u) {
        return;
    }
    body_frames(y);
    let lb = gu(3u, 1u);
    if (n_pairs > 0u) {
        let pb = gu(3u, 2u);
        var best = BIG;
        var bp = NO_INDEX;
        for (var pi = 0u; pi < n_pairs; pi++) {
            let ra = bitcast<vec4<u32>>(geom[lb + gu(pb + pi, 0u)]);
            let rb = bitcast<vec4<u32>>(geom[lb + gu(pb + pi, 1u)]);
            for (var u = ra.x; u < ra.y; u++) {
                let su = placed(u, ra.z);
                for (var v = rb.x; v < rb.y; v++) {
                    let d = pair_distance(su, placed(v, rb.z));
                    if (d < best) {
                        best = d;
                        bp = pi;
                    }
                }
            }
        }
        if (best < X.self_distance) {
            X.self_distance = best;
            X.self_pair = bp;
            X.self_step = k;
        }
    }
    if (has_box != 0u) {
        let lo = geom[1].xyz;
        let hi = geom[2].xyz;
        var best = BIG;
        var bl = NO_INDEX;
        for (var li = 0u; li < n_links; li++) {
            let rl = bitcast<vec4<u32>>(geom[lb + li]);
            if (rl.z == 0u) {
                continue;
            }
            for (var s = rl.x; s < rl.y; s++) {
                let d = box_distance(placed(s, rl.z), lo, hi);
                if (d < best) {
                    best = d;
                    bl = li;
                }
            }
        }
        if (best < X.clearance) {
            X.clearance = best;
            X.clearance_link = bl;
            X.clearance_step = k;
        }
    }
}

fn reported(v: f32) -> f32 {
    return select(v, bitcast<f32>(INF_BITS), v >= 1.0e38);
}

fn exec_write(i: u32, score: Score) {
    var x = X;
    x.self_distance = reported(x.self_distance);
    x.clearance = reported(x.clearance);
    x.pad0 = 0u;
    x.pad1 = 0u;
    executed[i] = Executed(score, x);
}
