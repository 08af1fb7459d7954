// sdmp batch rollouts: integrate + FK + score, one invocation per rollout.
//
// The arithmetic is the contract of ARCHITECTURE.md ("The f32 step", "Kinematics: the
// canonical z-form", "Scores"); src/engine/gpu/mod.rs documents the bindings and the
// operation count per step. The whole time loop runs inside one invocation; only the
// 32-byte Score per rollout is written (plus, when `record` is set, the joint trajectory).
//
// Non-finite values: WGSL lets implementations assume finite math, so the shader never
// tests `x != x` or compares against an infinity literal. Divergence is detected from the
// bit pattern (exponent all ones) and "no value yet" uses the finite sentinel BIG.
//
// Strike (OBJECTIVE 3, a ball on a track): per sample k that counts (k_lo <= k <= k_hi
// and ball[k].w != 0), r_k = tip_k - ball[k].xyz and the racket normal
// n_k = R a' (R: fk's rotation rows right after the last joint, a' = P.t1.yzw); when
// sample k-1 counted too, the segment's closed form
//   dr = r_k - r_{k-1}, dd = dr.dr, num = r_{k-1}.dr,
//   w = dd > 0 ? clamp(-num / dd, 0, 1) : 0, m = r_{k-1} + w dr, d2 = m.m,
//   candidate (d2, k-1, w, n_{k-1} + w (n_k - n_{k-1}));
// else the candidate (r_k.r_k, k, 0, n_k). The first strict minimum is kept; measure
// sqrt(best), time (k + w) dt, axis the candidate's. Every dot product is written
// (x x + y y) + z z, in the order of src/engine/cpu/strike.rs.

const MAX_D: u32 = 8u;    // largest number of DoFs (= arm joints) a pipeline supports
const MAX_J: u32 = 16u;   // largest style dimension
const BIG: f32 = 3.0e38;  // "nothing yet" sentinel, replaced by +inf on output
const INF_BITS: u32 = 0x7f800000u;

override D: u32 = 1u;          // DoFs of the model
override J: u32 = 1u;          // style dimension
override NJ: u32 = 0u;         // joints of the arm (0: no arm; else == D)
override ELBOW: u32 = 0u;      // index e of the elbow joint (elbow point = origin after F_e)
override OBJECTIVE: u32 = 0u;  // 0 joint, 1 ball, 2 obstacle, 3 strike
// Structure of the fixed transforms (host: engine::cpu::chain_codes), so that the driver
// folds exact zeros and ones away once the joint loop is unrolled:
// rotation code of frame i (6 bits; ROT_A: frames 0..4, ROT_B: frames 5..8):
//   0 dense, else 1 + 8 * perm + signs: column c of F.R is sign_c * e_{PERMS[perm][c]};
// translation code of frame i (3 bits in TRANS): 0 dense, 1 zero, 2 + a: only axis a.
override ROT_A: u32 = 0u;
override ROT_B: u32 = 0u;
override TRANS: u32 = 0u;
// Execution measures (shaders/execute.wgsl, appended by the host): off in the plain kernel,
// whose calls then fold away.
override EXEC: bool = false;

struct Params {
    n: u32,          // rollouts in this dispatch
    steps: u32,      // samples k = 0..=steps
    k_lo: u32,       // ball: first sample in the time window
    k_hi: u32,       // ball: last sample in the time window
    goal_mode: u32,  // 0: shared goal (P.goal), 1: per-rollout goals (buffer `goals`)
    scale_mode: u32, // 0: k_d = 1, 1: k_d = g_d - y0_d
    record: u32,     // 1: write y_k into `traj`
    _pad0: u32,
    dt: f32,
    offset_gain: f32, // start term o_d = offset_gain * (y0_d - g_d) (0: paper form)
    tau: f32,         // execution measures: tau (f32) and tau * tau rounded once
    tt: f32,
    c0: vec4<f32>,   // p00 p01 p10 p11
    c1: vec4<f32>,   // a0 a1 b0 b1
    t0: vec4<f32>,   // ball: cx cy cz -;    obstacle: x_lo x_hi y_lo y_hi
    t1: vec4<f32>,   // obstacle: top - - -;  strike: - a'x a'y a'z (racket axis, see above)
    y0: array<vec4<f32>, 2>,
    z0: array<vec4<f32>, 2>,   // initial z = tau v0 (start velocity; 0 from rest)
    goal: array<vec4<f32>, 2>,
    lo: array<vec4<f32>, 2>,   // joint limits (-BIG/+BIG: unlimited)
    hi: array<vec4<f32>, 2>,
    // z-form chain: frame i (i < NJ: F_i, i == NJ: F_tip) is rows 3i..3i+2,
    // each (R[r][0], R[r][1], R[r][2], p[r]).
    chain: array<vec4<f32>, 27>,
}

struct Score {
    measure: f32,
    time: f32,
    limit_margin: f32,
    flags: u32,
    axis: vec3<f32>,   // strike: racket normal at the hit (lerp of R_tip axis); else 0
    pad: u32,
}

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> phase: array<f32>;       // [k][d][j], k = 0..=steps
@group(0) @binding(2) var<storage, read> styles: array<f32>;      // [i][j]
@group(0) @binding(3) var<storage, read> goals: array<f32>;       // [i][d] (goal_mode 1)
@group(0) @binding(4) var<storage, read_write> scores: array<Score>;
@group(0) @binding(5) var<storage, read_write> traj: array<f32>;  // [i][k][d] (record 1)
@group(0) @binding(6) var<storage, read> ball: array<vec4<f32>>;  // strike: [k] = (x, y, z, valid)

fn v4(a: array<vec4<f32>, 2>, d: u32) -> f32 {
    return a[d / 4u][d % 4u];
}

fn non_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & INF_BITS) == INF_BITS;
}

// sin and cos of x exactly as the CPU lanes compute them (src/arm/fk_lanes.rs `sincos`):
// Cody-Waite reduction by pi/2 in three parts, then minimax polynomials on [-pi/4, pi/4],
// the same f32 operations in the same order. WGSL's own sin/cos are implementation-defined,
// so with them the GPU and the CPU f32 twin could differ in the last bits of every FK.
const FRAC_2_PI: f32 = 0.636619747f;
const PIO2_1: f32 = 1.5703125f;
const PIO2_2: f32 = 0.000483751297f;
const PIO2_3: f32 = 7.54979013e-08f;
const S1: f32 = -0.166666552f;
const S2: f32 = 0.00833216123f;
const S3: f32 = -0.000195152956f;
const C1: f32 = 0.0416666456f;
const C2: f32 = -0.00138873165f;
const C3: f32 = 2.44331568e-05f;

fn sincos(x: f32) -> vec2<f32> {
    let k = round(x * FRAC_2_PI);
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * S3));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * C3));
    let kq = k - 4.0 * floor(k * 0.25);
    let odd = kq == 1.0 || kq == 3.0;
    let ss = select(s, c, odd);
    let cc = select(c, s, odd);
    let sn = select(ss, -ss, kq == 2.0 || kq == 3.0);
    let cn = select(cc, -cc, kq == 1.0 || kq == 2.0);
    return vec2<f32>(sn, cn);
}

struct Points {
    elbow: vec3<f32>,
    tip: vec3<f32>,
    // rows of the rotation right after the last joint (before F_tip's rotation)
    r0: vec3<f32>,
    r1: vec3<f32>,
    r2: vec3<f32>,
}

fn dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

const PERMS = array<vec3<u32>, 6>(
    vec3<u32>(0u, 1u, 2u), vec3<u32>(0u, 2u, 1u), vec3<u32>(1u, 0u, 2u),
    vec3<u32>(1u, 2u, 0u), vec3<u32>(2u, 0u, 1u), vec3<u32>(2u, 1u, 0u));

fn rot_code(i: u32) -> u32 {
    return select((ROT_B >> (6u * (i - 5u))) & 63u, (ROT_A >> (6u * i)) & 63u, i < 5u);
}

// One row r of R times F.R (rows a, b, c of F.R in .xyz).
fn row_mul(r: vec3<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, code: u32) -> vec3<f32> {
    if (code == 0u) {
        return r.x * a.xyz + r.y * b.xyz + r.z * c.xyz;
    }
    let k = PERMS[(code - 1u) / 8u];
    let sg = (code - 1u) % 8u;
    return vec3<f32>(
        r[k.x] * select(1.0, -1.0, (sg & 1u) != 0u),
        r[k.y] * select(1.0, -1.0, (sg & 2u) != 0u),
        r[k.z] * select(1.0, -1.0, (sg & 4u) != 0u));
}

// R F.p for R's rows r0, r1, r2.
fn rot_trans(r0: vec3<f32>, r1: vec3<f32>, r2: vec3<f32>, t: vec3<f32>, code: u32) -> vec3<f32> {
    if (code == 0u) {
        return vec3<f32>(dot(r0, t), dot(r1, t), dot(r2, t));
    }
    if (code == 1u) {
        return vec3<f32>(0.0);
    }
    let ax = code - 2u;
    return vec3<f32>(r0[ax] * t[ax], r1[ax] * t[ax], r2[ax] * t[ax]);
}

// T_tip(q) = F_0 Rz(q_0) F_1 Rz(q_1) ... F_{n-1} Rz(q_{n-1}) F_tip, walked as
// p <- p + R_prev F.p, R <- (R F.R) Rz(q), the elbow point is p right after F_ELBOW.
fn fk(q: ptr<function, array<f32, MAX_D>>) -> Points {
    var out: Points;
    // frame 0 starts from the identity: R F_0.R = F_0.R, p = F_0.p
    var a = P.chain[0];
    var b = P.chain[1];
    var c = P.chain[2];
    var p = vec3<f32>(a.w, b.w, c.w);
    var m0 = a.xyz;
    var m1 = b.xyz;
    var m2 = c.xyz;
    if (ELBOW == 0u) {
        out.elbow = p;
    }
    var sc = sincos((*q)[0]);
    var cq = sc.y;
    var sq = sc.x;
    var r0 = vec3<f32>(cq * m0.x + sq * m0.y, cq * m0.y - sq * m0.x, m0.z);
    var r1 = vec3<f32>(cq * m1.x + sq * m1.y, cq * m1.y - sq * m1.x, m1.z);
    var r2 = vec3<f32>(cq * m2.x + sq * m2.y, cq * m2.y - sq * m2.x, m2.z);
    for (var i = 1u; i < NJ; i++) {
        a = P.chain[3u * i];
        b = P.chain[3u * i + 1u];
        c = P.chain[3u * i + 2u];
        let fp = vec3<f32>(a.w, b.w, c.w);
        p = p + rot_trans(r0, r1, r2, fp, (TRANS >> (3u * i)) & 7u);
        if (i == ELBOW) {
            out.elbow = p;
        }
        let rc = rot_code(i);
        m0 = row_mul(r0, a, b, c, rc);
        m1 = row_mul(r1, a, b, c, rc);
        m2 = row_mul(r2, a, b, c, rc);
        sc = sincos((*q)[i]);
        cq = sc.y;
        sq = sc.x;
        r0 = vec3<f32>(cq * m0.x + sq * m0.y, cq * m0.y - sq * m0.x, m0.z);
        r1 = vec3<f32>(cq * m1.x + sq * m1.y, cq * m1.y - sq * m1.x, m1.z);
        r2 = vec3<f32>(cq * m2.x + sq * m2.y, cq * m2.y - sq * m2.x, m2.z);
    }
    a = P.chain[3u * NJ];
    b = P.chain[3u * NJ + 1u];
    c = P.chain[3u * NJ + 2u];
    let tp = vec3<f32>(a.w, b.w, c.w);
    out.tip = p + rot_trans(r0, r1, r2, tp, (TRANS >> (3u * NJ)) & 7u);
    out.r0 = r0;
    out.r1 = r1;
    out.r2 = r2;
    return out;
}

// Lowest height above the box top of the part of segment e->t over the footprint
// (Liang-Barsky clip in xy); BIG when no part is over the footprint.
fn clearance(e: vec3<f32>, t: vec3<f32>) -> f32 {
    let d = t - e;
    var s0 = 0.0;
    var s1 = 1.0;
    var inside = true;
    // edges: x >= x_lo, x <= x_hi, y >= y_lo, y <= y_hi as  p * s <= q
    var ps = array<f32, 4>(-d.x, d.x, -d.y, d.y);
    var qs = array<f32, 4>(e.x - P.t0.x, P.t0.y - e.x, e.y - P.t0.z, P.t0.w - e.y);
    for (var m = 0u; m < 4u; m++) {
        let pm = ps[m];
        let qm = qs[m];
        if (pm == 0.0) {
            if (qm < 0.0) {
                inside = false;
            }
        } else {
            let r = qm / pm;
            if (pm < 0.0) {
                s0 = max(s0, r);
            } else {
                s1 = min(s1, r);
            }
        }
    }
    if (!inside || s0 > s1) {
        return BIG;
    }
    let h0 = e.z + s0 * d.z - P.t1.x;
    let h1 = e.z + s1 * d.z - P.t1.x;
    return min(h0, h1);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) {
        return;
    }
    let p00 = P.c0.x;
    let p01 = P.c0.y;
    let p10 = P.c0.z;
    let p11 = P.c0.w;
    let a0 = P.c1.x;
    let a1 = P.c1.y;
    let b0 = P.c1.z;
    let b1 = P.c1.w;

    var s: array<f32, MAX_J>;
    for (var j = 0u; j < J; j++) {
        s[j] = styles[i * J + j];
    }
    var g: array<f32, MAX_D>;
    var kd: array<f32, MAX_D>;
    var e: array<f32, MAX_D>;
    var z: array<f32, MAX_D>;
    var f: array<f32, MAX_D>;
    var y: array<f32, MAX_D>;
    var od: array<f32, MAX_D>;
    let xb = (P.steps + 1u) * D * J;   // the start weight w(x_k) follows the table: phase[xb + k]
    for (var d = 0u; d < D; d++) {
        let y0 = v4(P.y0, d);
        var gd = v4(P.goal, d);
        if (P.goal_mode == 1u) {
            gd = goals[i * D + d];
        }
        g[d] = gd;
        kd[d] = select(1.0, gd - y0, P.scale_mode == 1u);
        e[d] = y0 - gd;
        z[d] = v4(P.z0, d);
        od[d] = P.offset_gain * e[d];
        var acc = s[0] * phase[d * J];
        for (var j = 1u; j < J; j++) {
            acc = acc + s[j] * phase[d * J + j];
        }
        f[d] = kd[d] * acc + od[d] * phase[xb];
        y[d] = gd + e[d];
    }

    var best = BIG;        // ball, strike: squared miss distance; obstacle: clearance
    var best_k = 0u;
    var best_w = 0.0;      // strike: weight in the kept segment
    var best_n = vec3<f32>(0.0);
    var prev_ok = false;   // strike: sample k-1 counted
    var prev_r = vec3<f32>(0.0);
    var prev_n = vec3<f32>(0.0);
    var margin = BIG;
    var flags = 0u;
    let rec_base = i * (P.steps + 1u) * D;
    if (EXEC) {
        exec_init();
    }

    for (var k = 0u; k <= P.steps; k++) {
        if (k > 0u) {
            let base = k * D * J;
            let xk = phase[xb + k];
            for (var d = 0u; d < D; d++) {
                var acc = s[0] * phase[base + d * J];
                for (var j = 1u; j < J; j++) {
                    acc = acc + s[j] * phase[base + d * J + j];
                }
                let fnew = kd[d] * acc + od[d] * xk;
                let en = p00 * e[d] + p01 * z[d] + a0 * f[d] + a1 * fnew;
                let zn = p10 * e[d] + p11 * z[d] + b0 * f[d] + b1 * fnew;
                e[d] = en;
                z[d] = zn;
                f[d] = fnew;
                y[d] = g[d] + en;
            }
        }
        if (EXEC) {
            exec_rates(k, e, z, f);
            exec_distances(k, y);
        }
        // divergence: sum of |y_d| in d order is non-finite
        var chk = abs(y[0]);
        for (var d = 1u; d < D; d++) {
            chk = chk + abs(y[d]);
        }
        if (non_finite(chk)) {
            flags = flags | 1u;
        }
        if (P.record == 1u) {
            for (var d = 0u; d < D; d++) {
                traj[rec_base + k * D + d] = y[d];
            }
        }
        for (var d = 0u; d < NJ; d++) {
            margin = min(margin, min(y[d] - v4(P.lo, d), v4(P.hi, d) - y[d]));
        }
        if (OBJECTIVE == 1u) {
            if (k >= P.k_lo && k <= P.k_hi) {
                let pts = fk(&y);
                let r = pts.tip - P.t0.xyz;
                let d2 = dot(r, r);
                if (d2 < best) {
                    best = d2;
                    best_k = k;
                }
            }
        } else if (OBJECTIVE == 3u) {
            let bk = ball[k];
            if (k >= P.k_lo && k <= P.k_hi && bk.w != 0.0) {
                let pts = fk(&y);
                let r = pts.tip - bk.xyz;
                let ax = P.t1.yzw;
                let n = vec3<f32>(dot3(pts.r0, ax), dot3(pts.r1, ax), dot3(pts.r2, ax));
                var d2: f32;
                var kc = k;
                var w = 0.0;
                var nc = n;
                if (prev_ok) {
                    let dr = r - prev_r;
                    let dd = dot3(dr, dr);
                    let num = dot3(prev_r, dr);
                    w = select(0.0, min(max(-num / dd, 0.0), 1.0), dd > 0.0);
                    let m = prev_r + w * dr;
                    d2 = dot3(m, m);
                    kc = k - 1u;
                    nc = prev_n + w * (n - prev_n);
                } else {
                    d2 = dot3(r, r);
                }
                if (d2 < best) {
                    best = d2;
                    best_k = kc;
                    best_w = w;
                    best_n = nc;
                }
                prev_r = r;
                prev_n = n;
                prev_ok = true;
            } else {
                prev_ok = false;
            }
        } else if (OBJECTIVE == 2u) {
            let pts = fk(&y);
            let h = clearance(pts.elbow, pts.tip);
            if (h < best) {
                best = h;
                best_k = k;
            }
        }
    }

    let inf = bitcast<f32>(INF_BITS);
    var out: Score;
    if (OBJECTIVE == 0u) {
        var m = abs(y[0] - g[0]);
        for (var d = 1u; d < D; d++) {
            m = max(m, abs(y[d] - g[d]));
        }
        out.measure = m;
        out.time = f32(P.steps) * P.dt;
    } else {
        out.time = f32(best_k) * P.dt;
        if (best >= BIG) {
            out.measure = inf;
            out.time = bitcast<f32>(0x7fc00000u); // NaN: no sample counted
        } else if (OBJECTIVE == 1u) {
            out.measure = sqrt(best);
        } else if (OBJECTIVE == 3u) {
            out.measure = sqrt(best);
            out.time = (f32(best_k) + best_w) * P.dt;
            out.axis = best_n;
        } else {
            out.measure = best;
        }
    }
    out.limit_margin = select(margin, inf, margin >= 1.0e38);
    out.flags = flags;
    if (OBJECTIVE != 3u || best >= BIG) {
        out.axis = vec3<f32>(0.0);
    }
    out.pad = 0u;
    scores[i] = out;
    if (EXEC) {
        exec_write(i, out);
    }
}
