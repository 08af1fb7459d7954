//! The scoring observers of the CPU engine: what the shader does after each step, per
//! sample and lane, on the block's positions `y[d][lane]` that
//! [`crate::rollout::batch::run`] hands to [`ScoreObserver::observe`]:
//!
//! * divergence: `sum_d |y_d|` (in d order) non-finite -> [`FLAG_DIVERGED`];
//! * limits: `margin = min(margin, min(y_d - lo_d, hi_d - y_d))` over the arm's joints;
//! * ball (samples in the window): tip by the arm's f32 lane FK
//!   ([`crate::arm::fk_lanes`](mod@crate::arm::fk_lanes)), `r = tip - c`, `d2 = r.x r.x + r.y r.y + r.z r.z`, keep
//!   the first minimum; measure `sqrt(d2_min)`;
//! * strike (a ball on a track, [`crate::engine::StrikeSpec`]): the tip's closest
//!   approach to the ball at the same time, per segment between counted samples in closed
//!   form, and the racket's normal `R_{n-1} a'` interpolated at it ([`super::strike`]
//!   has the equations and the order of operations);
//! * obstacle: elbow and tip by the same FK; Liang-Barsky clip of the segment
//!   elbow->tip to the footprint in xy (`p s <= q` for the four edges), heights above
//!   the top at both clip ends, keep the first minimum;
//! * joint: `y_d(T)` is kept; the engine takes `max_d |y_d(T) - g_d|`.
//!
//! Values that never got a sample (`BIG`) and limit margins `>= 1e38` are reported as
//! `+inf` (with time NaN, like `task`). A diverged rollout's measure and time are
//! unspecified (only its flag counts). [`FinalObserver`] serves the `joint` objective
//! without an arm: it observes only the first and last samples (the integrator's
//! `EVERY_STEP = false` path, workload W1); a non-finite state never becomes finite
//! again, so the final check flags the same rollouts.

#![allow(clippy::needless_range_loop)] // lane loops index several arrays in lockstep

use super::strike::{self, StrikeState};
use crate::arm::fk_lanes::{fk_lanes_rot_simd, fk_lanes_simd};
use crate::arm::FkPlan;
use crate::engine::problem::{ChainF32, BIG, MAX_DOFS as MAXD};
use crate::engine::score::FLAG_DIVERGED;
use crate::engine::{Objective, Problem, Score};
use crate::rollout::batch::{BatchObserver, LANES};

type W = wide::f32x16;

// the batch integrator's blocks are the lane FK's blocks
const _: () = assert!(LANES == crate::arm::LANES);

/// Per-rollout output of the final-state observers ([`FinalObserver`], [`WithFinal`]):
/// the score and the final positions (64 bytes; the task observers output the 32-byte
/// [`Score`] alone).
#[derive(Debug, Clone, Copy, Default)]
pub struct Observed {
    /// The score (measure filled in for task objectives).
    pub score: Score,
    /// `y_d(T)`.
    pub y_final: [f32; MAXD],
}

/// Per-block running values (one SIMD vector per quantity, lane = rollout).
#[derive(Debug, Clone)]
pub struct ScoreState {
    pub(super) best: W,
    pub(super) best_k: W,
    margin: W,
    diverged: W,
    pub(super) strike: StrikeState,
}

/// The scoring observer (see the module docs).
#[derive(Debug, Clone)]
pub struct ScoreObserver<'a> {
    chain: Option<&'a ChainF32>,
    plan: Option<FkPlan>,
    objective: Objective,
    k_window: (u32, u32),
    steps: usize,
    dt: f32,
    /// Strike: the ball per sample and the racket axis `a'` (else empty, zero).
    ball: &'a [[f32; 4]],
    axis: [f32; 3],
}

impl<'a> ScoreObserver<'a> {
    /// The observer for a problem.
    pub fn new(problem: &'a Problem) -> ScoreObserver<'a> {
        ScoreObserver {
            chain: problem.chain(),
            plan: problem.chain().map(|c| FkPlan::new(&c.zchain)),
            objective: problem.objective().clone(),
            k_window: problem.k_window(),
            steps: problem.steps(),
            dt: problem.dt() as f32,
            ball: problem.ball_table(),
            axis: problem.racket_axis(),
        }
    }

    /// Strike: whether sample `k` counts (in the window, the ball has a position).
    #[inline(always)]
    fn counts(&self, k: usize) -> bool {
        let kk = k as u32;
        kk >= self.k_window.0 && kk <= self.k_window.1 && self.ball[k][3] != 0.0
    }
}

#[inline(always)]
fn non_finite(x: f32) -> bool {
    (x.to_bits() & 0x7f80_0000) == 0x7f80_0000
}

/// Liang-Barsky: lowest height above `top` of the part of segment e->t over the
/// footprint `[x0, x1] x [y0, y1]`; `BIG` when none is (same arithmetic as the shader).
#[inline(always)]
pub fn clearance_f32(e: [f32; 3], t: [f32; 3], fp: [f32; 4], top: f32) -> f32 {
    let d = [t[0] - e[0], t[1] - e[1], t[2] - e[2]];
    let ps = [-d[0], d[0], -d[1], d[1]];
    let qs = [e[0] - fp[0], fp[1] - e[0], e[1] - fp[2], fp[3] - e[1]];
    let mut s0 = 0.0f32;
    let mut s1 = 1.0f32;
    let mut inside = true;
    for m in 0..4 {
        let (pm, qm) = (ps[m], qs[m]);
        if pm == 0.0 {
            if qm < 0.0 {
                inside = false;
            }
        } else {
            let r = qm / pm;
            if pm < 0.0 {
                s0 = s0.max(r);
            } else {
                s1 = s1.min(r);
            }
        }
    }
    if !inside || s0 > s1 {
        return BIG;
    }
    let h0 = e[2] + s0 * d[2] - top;
    let h1 = e[2] + s1 * d[2] - top;
    h0.min(h1)
}

/// [`clearance_f32`] on 16 lanes (same operations; lanes select instead of branching).
#[inline(always)]
fn clearance_w(e: [W; 3], t: [W; 3], fp: [f32; 4], top: f32) -> W {
    let zero = W::splat(0.0);
    let d = [t[0] - e[0], t[1] - e[1], t[2] - e[2]];
    let ps = [-d[0], d[0], -d[1], d[1]];
    let qs = [
        e[0] - W::splat(fp[0]),
        W::splat(fp[1]) - e[0],
        e[1] - W::splat(fp[2]),
        W::splat(fp[3]) - e[1],
    ];
    let mut s0 = zero;
    let mut s1 = W::splat(1.0);
    let mut reject = zero;
    for m in 0..4 {
        let (pm, qm) = (ps[m], qs[m]);
        let par = pm.simd_eq(zero);
        reject |= par & qm.simd_lt(zero);
        let r = qm / pm;
        s0 = pm.simd_lt(zero).bitselect(s0.max(r), s0);
        s1 = pm.simd_gt(zero).bitselect(s1.min(r), s1);
    }
    reject |= s0.simd_gt(s1);
    let tz = W::splat(top);
    let h0 = e[2] + s0 * d[2] - tz;
    let h1 = e[2] + s1 * d[2] - tz;
    reject.bitselect(W::splat(BIG), h0.min(h1))
}

impl BatchObserver for ScoreObserver<'_> {
    type State = ScoreState;
    type Output = Score;

    fn init(&self, _lanes: usize) -> ScoreState {
        let big = W::splat(BIG);
        ScoreState {
            best: big,
            best_k: W::splat(0.0),
            margin: big,
            diverged: W::splat(0.0),
            strike: StrikeState::default(),
        }
    }

    #[inline]
    fn observe(&self, st: &mut ScoreState, k: usize, y: &[[f32; LANES]]) {
        // divergence: sum_d |y_d| (d order) non-finite
        let mut chk = W::from(y[0]).abs();
        for row in &y[1..] {
            chk += W::from(*row).abs();
        }
        st.diverged |= chk.is_nan() | chk.is_inf();
        let (Some(chain), Some(plan)) = (self.chain, self.plan.as_ref()) else {
            return;
        };
        for (d, row) in y.iter().enumerate() {
            let q = W::from(*row);
            st.margin = st
                .margin
                .min((q - W::splat(chain.lo[d])).min(W::splat(chain.hi[d]) - q));
        }
        let kf = W::splat(k as f32);
        match &self.objective {
            Objective::Joint => {}
            Objective::Ball(b) if b.strike.is_some() => {
                if !self.counts(k) {
                    return;
                }
                let segment = k > 0 && self.counts(k - 1);
                let (_, tip, rot) = fk_lanes_rot_simd(plan, y);
                strike::observe(
                    &mut st.best,
                    &mut st.best_k,
                    &mut st.strike,
                    k,
                    tip,
                    rot,
                    self.ball[k],
                    self.axis,
                    segment,
                );
            }
            Objective::Ball(b) => {
                let kk = k as u32;
                if kk < self.k_window.0 || kk > self.k_window.1 {
                    return;
                }
                let (_, tip) = fk_lanes_simd(plan, y);
                let rx = tip[0] - W::splat(b.position[0] as f32);
                let ry = tip[1] - W::splat(b.position[1] as f32);
                let rz = tip[2] - W::splat(b.position[2] as f32);
                let d2 = rx * rx + ry * ry + rz * rz;
                let better = d2.simd_lt(st.best);
                st.best = better.bitselect(d2, st.best);
                st.best_k = better.bitselect(kf, st.best_k);
            }
            Objective::Obstacle(o) => {
                let (e, t) = fk_lanes_simd(plan, y);
                let fp = [o.x.0 as f32, o.x.1 as f32, o.y.0 as f32, o.y.1 as f32];
                let h = clearance_w(e, t, fp, o.top as f32);
                let better = h.simd_lt(st.best);
                st.best = better.bitselect(h, st.best);
                st.best_k = better.bitselect(kf, st.best_k);
            }
        }
    }

    fn finish(&self, st: ScoreState, out: &mut [Score]) {
        let best = st.best.to_array();
        let best_k = st.best_k.to_array();
        let margin = st.margin.to_array();
        let diverged = st.diverged.to_array();
        let strike = self.objective.code() == 3;
        let best_w = st.strike.best_w.to_array();
        let ax = st.strike.axis.map(|v| v.to_array());
        for (l, o) in out.iter_mut().enumerate() {
            let (measure, time) = match self.objective {
                Objective::Joint => (0.0, self.steps as f32 * self.dt),
                _ => {
                    let m = if best[l] >= BIG {
                        f32::INFINITY
                    } else if matches!(self.objective, Objective::Ball(_)) {
                        best[l].sqrt()
                    } else {
                        best[l]
                    };
                    let t = if best[l] >= BIG {
                        f32::NAN
                    } else if strike {
                        (best_k[l] + best_w[l]) * self.dt
                    } else {
                        best_k[l] * self.dt
                    };
                    (m, t)
                }
            };
            let m = if margin[l] >= 1.0e38 {
                f32::INFINITY
            } else {
                margin[l]
            };
            let flags = if diverged[l].to_bits() != 0 {
                FLAG_DIVERGED
            } else {
                0
            };
            *o = Score {
                measure,
                time,
                limit_margin: m,
                flags,
                axis: if strike && best[l] < BIG {
                    [ax[0][l], ax[1][l], ax[2][l]]
                } else {
                    [0.0; 3]
                },
                pad: 0,
            };
        }
    }
}

/// A task observer that also keeps the final positions `y_d(T)` (the `joint` objective
/// with an arm: limits per step, the goal error from the final state).
#[derive(Debug, Clone)]
pub struct WithFinal<O> {
    /// The observer whose score is kept.
    pub inner: O,
    /// Steps of the rollout (the sample whose positions are kept).
    pub steps: usize,
}

impl<O: BatchObserver<Output = Score>> BatchObserver for WithFinal<O> {
    type State = (O::State, [[f32; LANES]; MAXD]);
    type Output = Observed;
    const EVERY_STEP: bool = O::EVERY_STEP;
    fn init(&self, lanes: usize) -> Self::State {
        (self.inner.init(lanes), [[0.0; LANES]; MAXD])
    }
    #[inline]
    fn observe(&self, st: &mut Self::State, k: usize, y: &[[f32; LANES]]) {
        self.inner.observe(&mut st.0, k, y);
        if k == self.steps {
            st.1[..y.len()].copy_from_slice(y);
        }
    }
    fn finish(&self, st: Self::State, out: &mut [Observed]) {
        let mut scores = [Score::default(); LANES];
        let n = out.len().min(LANES);
        self.inner.finish(st.0, &mut scores[..n]);
        for (l, o) in out.iter_mut().enumerate().take(n) {
            o.score = scores[l];
            for d in 0..MAXD {
                o.y_final[d] = st.1[d][l];
            }
        }
    }
}

/// Positions only at the first and last sample (the `joint` objective without an arm).
#[derive(Debug, Clone, Copy)]
pub struct FinalObserver {
    /// Steps of the rollout.
    pub steps: usize,
    /// Time step, s.
    pub dt: f32,
}

impl BatchObserver for FinalObserver {
    type State = ([u32; LANES], [[f32; LANES]; MAXD]);
    type Output = Observed;
    const EVERY_STEP: bool = false;
    fn init(&self, _lanes: usize) -> Self::State {
        ([0; LANES], [[0.0; LANES]; MAXD])
    }
    fn observe(&self, st: &mut Self::State, k: usize, y: &[[f32; LANES]]) {
        for l in 0..LANES {
            let mut chk = y[0][l].abs();
            for row in &y[1..] {
                chk += row[l].abs();
            }
            st.0[l] |= non_finite(chk) as u32 * FLAG_DIVERGED;
        }
        if k == self.steps {
            st.1[..y.len()].copy_from_slice(y);
        }
    }
    fn finish(&self, st: Self::State, out: &mut [Observed]) {
        for (l, o) in out.iter_mut().enumerate() {
            o.score = Score {
                measure: 0.0,
                time: self.steps as f32 * self.dt,
                limit_margin: f32::INFINITY,
                flags: st.0[l],
                axis: [0.0; 3],
                pad: 0,
            };
            for d in 0..MAXD {
                o.y_final[d] = st.1[d][l];
            }
        }
    }
}
