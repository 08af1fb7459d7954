//! The strike objective of the CPU engine: the tip's closest approach to a moving ball
//! at the same time, per segment in closed form, and the racket's normal at the hit
//! (the f32 step of [`crate::task::track::closest_approach`], which the f64 reference
//! then refines; ARCHITECTURE.md, "Scores").
//!
//! Per sample `k` that counts (in the window `k_lo..=k_hi` and `valid_k = 1` in
//! [`crate::engine::Problem::ball_table`]), with `b_k` the ball, `R` the FK's rotation
//! rows right after the last joint and `a'` [`crate::engine::Problem::racket_axis`],
//! **in this order of f32 operations** (the shader, `shaders/rollout.wgsl`, writes the
//! same expressions, `OBJECTIVE == 3`):
//!
//! ```text
//! r_k   = tip_k - b_k                                   (x, y, z)
//! n_k,i = (R_i0 a'_0 + R_i1 a'_1) + R_i2 a'_2           (i = x, y, z)
//! previous sample counted (segment k-1 -> k):
//!   dr  = r_k - r_{k-1}
//!   dd  = (dr.x dr.x + dr.y dr.y) + dr.z dr.z
//!   num = (r_{k-1}.x dr.x + r_{k-1}.y dr.y) + r_{k-1}.z dr.z
//!   w   = dd > 0 ? min(max((-num) / dd, 0), 1) : 0
//!   m   = r_{k-1} + w dr                                 (per axis: r + (w * dr))
//!   d2  = (m.x m.x + m.y m.y) + m.z m.z
//!   candidate: (d2, segment k-1, w, n_{k-1} + w (n_k - n_{k-1}))
//! else (first counted sample, or the one after a sample that did not count):
//!   d2  = (r.x r.x + r.y r.y) + r.z r.z
//!   candidate: (d2, k, 0, n_k)
//! keep the candidate when d2 < best (strictly: the first minimum wins)
//! ```
//!
//! Output: `measure = sqrt(best)`, `time = (segment + w) dt` (in f32, `segment` exact),
//! `axis` = the kept candidate's (not normalised); nothing counted: `+inf`, NaN, axis 0.

type W = wide::f32x16;

/// The strike's running values per block (lane = rollout).
#[derive(Debug, Clone)]
pub struct StrikeState {
    prev_r: [W; 3],
    prev_n: [W; 3],
    /// Weight in the kept segment.
    pub(super) best_w: W,
    /// Racket normal of the kept candidate.
    pub(super) axis: [W; 3],
}

impl Default for StrikeState {
    fn default() -> Self {
        let z = W::splat(0.0);
        StrikeState {
            prev_r: [z; 3],
            prev_n: [z; 3],
            best_w: z,
            axis: [z; 3],
        }
    }
}

/// `(v0 a0 + v1 a1) + v2 a2`.
#[inline(always)]
fn dot3(v: [W; 3], a: [W; 3]) -> W {
    v[0] * a[0] + v[1] * a[1] + v[2] * a[2]
}

/// One counted sample `k` (see the module docs) into the block's best squared miss
/// `best`, its segment `best_k` and the strike's values `ss`: `tip` and `rot` (rows) of the lane FK,
/// `ball` the table's entry, `axis` the problem's `a'`, `segment` whether sample `k - 1`
/// counted too.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn observe(
    best: &mut W,
    best_k: &mut W,
    ss: &mut StrikeState,
    k: usize,
    tip: [W; 3],
    rot: [[W; 3]; 3],
    ball: [f32; 4],
    axis: [f32; 3],
    segment: bool,
) {
    let r: [W; 3] = std::array::from_fn(|i| tip[i] - W::splat(ball[i]));
    let a = axis.map(W::splat);
    let n: [W; 3] = std::array::from_fn(|i| dot3(rot[i], a));
    let (d2, kc, w, nc) = if segment {
        let r0 = ss.prev_r;
        let n0 = ss.prev_n;
        let dr: [W; 3] = std::array::from_fn(|i| r[i] - r0[i]);
        let dd = dot3(dr, dr);
        let num = dot3(r0, dr);
        let zero = W::splat(0.0);
        let w = dd
            .simd_gt(zero)
            .bitselect(((-num) / dd).max(zero).min(W::splat(1.0)), zero);
        let m: [W; 3] = std::array::from_fn(|i| r0[i] + w * dr[i]);
        let nc: [W; 3] = std::array::from_fn(|i| n0[i] + w * (n[i] - n0[i]));
        (dot3(m, m), (k - 1) as f32, w, nc)
    } else {
        (dot3(r, r), k as f32, W::splat(0.0), n)
    };
    let better = d2.simd_lt(*best);
    *best = better.bitselect(d2, *best);
    *best_k = better.bitselect(W::splat(kc), *best_k);
    ss.best_w = better.bitselect(w, ss.best_w);
    for (a, c) in ss.axis.iter_mut().zip(nc) {
        *a = better.bitselect(c, *a);
    }
    ss.prev_r = r;
    ss.prev_n = n;
}
