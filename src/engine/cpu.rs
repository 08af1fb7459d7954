//! The CPU backend: the lane-parallel f32 batch integrator of [`crate::rollout::batch`]
//! (rayon over blocks of [`LANES`] rollouts) plus a scoring observer.
//!
//! There is no integration loop here: [`crate::rollout::batch::run`] integrates (the f32
//! step of ARCHITECTURE.md, bit-identical to the f32 twin) and calls
//! [`ScoreObserver::observe`] with the block's positions `y[d][lane]` at every sample.
//! The observer does, per sample and lane, what the shader does:
//!
//! * divergence: `sum_d |y_d|` (in d order) non-finite -> [`FLAG_DIVERGED`];
//! * limits: `margin = min(margin, min(y_d - lo_d, hi_d - y_d))` over the arm's joints;
//! * ball (samples in the window): tip by the arm's f32 lane FK
//!   ([`crate::arm::fk_lanes`]), `r = tip - c`, `d2 = r.x r.x + r.y r.y + r.z r.z`, keep
//!   the first minimum; measure `sqrt(d2_min)`;
//! * obstacle: elbow and tip by the same FK; Liang-Barsky clip of the segment
//!   elbow->tip to the footprint in xy (`p s <= q` for the four edges), heights above
//!   the top at both clip ends, keep the first minimum;
//! * joint: `max_d |y_d(T) - g_d|` at the last sample.
//!
//! Values that never got a sample (`BIG`) and limit margins `>= 1e38` are reported as
//! `+inf` (with time NaN, like `task`). A diverged rollout's measure and time are unspecified (only its flag counts).
//! The `joint` objective without an arm observes only the first and last samples
//! (the integrator's `EVERY_STEP = false` path, workload W1); a non-finite state never
//! becomes finite again, so the final check flags the same rollouts.
//!
//! Per-rollout tau: grouped by tau like the GPU engine ([`Problem::tau_groups`]).

#![allow(clippy::needless_range_loop)] // lane loops index several arrays in lockstep

use rayon::prelude::*;

use super::problem::{ChainF32, BIG};
use super::score::FLAG_DIVERGED;
use super::{BackendInfo, Batch, Engine, Objective, PhaseTiming, Problem, Score, TauTables};
use crate::arm::{fk_lanes, ZChainF32};
use crate::dmp::{ForcingScale, StepCoeffsF32};
use crate::rollout::batch::{self, BatchObserver, GoalSpec, LANES};
use crate::rollout::twin::forcing_factors_f32;
use crate::rollout::{twin_positions, PhaseTable};
use crate::{Error, Result};

const MAXD: usize = super::problem::MAX_DOFS;

/// Per-rollout output of the observer: the score and the final positions.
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
    best: W,
    best_k: W,
    margin: W,
    diverged: W,
    y_final: [[f32; LANES]; MAXD],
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
}

impl<'a> ScoreObserver<'a> {
    /// The observer for a problem.
    pub fn new(problem: &'a Problem) -> ScoreObserver<'a> {
        ScoreObserver {
            chain: problem.chain(),
            plan: problem.chain().map(|c| FkPlan::new(&c.zchain)),
            objective: *problem.objective(),
            k_window: problem.k_window(),
            steps: problem.steps(),
            dt: problem.dt() as f32,
        }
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

// ---- lane FK specialised for the scoring loop ---------------------------------------
//
// The same arithmetic as `arm::fk_batch::fk_lanes` (and its `sincos_f32` polynomial),
// restructured for speed: the joint count is a const generic (the chain unrolls and R, p
// stay in registers), joint 0 starts from R = I without multiplying by it, and the sincos
// quadrant is computed in f32 (`k mod 4`) instead of through a saturating `as i32` per
// lane, so the whole step vectorises. `fast_fk_is_bitwise_fk_lanes` (tests below) checks
// that the results are bit-identical to `fk_lanes`.

const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;

type V = [f32; LANES];
type W = wide::f32x16;

#[inline(always)]
fn sincos_w(x: W) -> (W, W) {
    let k = (x * W::splat(FRAC_2_PI)).round_ties_even();
    let r = ((x - k * W::splat(PIO2_1)) - k * W::splat(PIO2_2)) - k * W::splat(PIO2_3);
    let z = r * r;
    let s = r + r
        * z
        * (W::splat(-1.666_665_5e-1)
            + z * (W::splat(8.332_161e-3) + z * W::splat(-1.951_529_6e-4)));
    let c = W::splat(1.0) - W::splat(0.5) * z
        + z * z
            * (W::splat(4.166_664_6e-2)
                + z * (W::splat(-1.388_731_6e-3) + z * W::splat(2.443_315_7e-5)));
    let kq = k - W::splat(4.0) * (k * W::splat(0.25)).floor(); // k mod 4 in {0, 1, 2, 3}
    let is1 = kq.simd_eq(W::splat(1.0));
    let is2 = kq.simd_eq(W::splat(2.0));
    let is3 = kq.simd_eq(W::splat(3.0));
    let odd = is1 | is3;
    let ss = odd.bitselect(c, s);
    let cc = odd.bitselect(s, c);
    let sin = (is2 | is3).bitselect(-ss, ss);
    let cos = (is1 | is2).bitselect(-cc, cc);
    (sin, cos)
}

/// How one fixed rotation `F.R` multiplies: URDF chains with axis-aligned joints give
/// signed permutations, for which `R F.R` is a column shuffle with sign flips; skipping
/// the exact zeros and ones changes no bit of the result (finite values; only the sign
/// of an exact zero may differ).
#[derive(Debug, Clone, Copy, PartialEq)]
enum RotKind {
    /// `F.R = I`.
    Identity,
    /// Column `c` of `F.R` is `sign[c] * e_{perm[c]}`.
    Perm { perm: [usize; 3], sign: [f32; 3] },
    /// General rotation.
    Dense,
}

/// How one fixed translation `F.p` enters `p += R F.p`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TransKind {
    /// `F.p = 0`.
    Zero,
    /// Only component `a` is non-zero.
    Axis(usize),
    /// General.
    Dense,
}

const PERMS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The structure codes of `chain` for the shader's override constants
/// `(ROT_A, ROT_B, TRANS)` (see `shaders/rollout.wgsl`): the same classification as
/// [`FkPlan`], 6 bits of rotation code and 3 bits of translation code per frame.
pub fn chain_codes(chain: &ZChainF32) -> (u32, u32, u32) {
    let plan = FkPlan::new(chain);
    let (mut rot_a, mut rot_b, mut trans) = (0u32, 0u32, 0u32);
    for (i, (r, t)) in plan.rot.iter().zip(&plan.trans).enumerate().take(9) {
        let rc = match r {
            RotKind::Dense => 0,
            RotKind::Identity => 1,
            RotKind::Perm { perm, sign } => {
                let pi = PERMS
                    .iter()
                    .position(|p| p == perm)
                    .expect("a permutation of 0..3") as u32;
                let sg = (0..3)
                    .filter(|&c| sign[c] < 0.0)
                    .map(|c| 1u32 << c)
                    .sum::<u32>();
                1 + 8 * pi + sg
            }
        };
        if i < 5 {
            rot_a |= rc << (6 * i);
        } else {
            rot_b |= rc << (6 * (i - 5));
        }
        let tc = match t {
            TransKind::Dense => 0,
            TransKind::Zero => 1,
            TransKind::Axis(a) => 2 + *a as u32,
        };
        trans |= tc << (3 * i);
    }
    (rot_a, rot_b, trans)
}

/// The chain with the structure of each fixed transform, found once per problem.
#[derive(Debug, Clone)]
pub struct FkPlan {
    chain: ZChainF32,
    rot: Vec<RotKind>,
    trans: Vec<TransKind>,
}

impl FkPlan {
    /// Classifies every `F_i` of `chain`.
    pub fn new(chain: &ZChainF32) -> FkPlan {
        let rot = chain
            .fixed
            .iter()
            .map(|f| {
                let mut perm = [0usize; 3];
                let mut sign = [0.0f32; 3];
                for c in 0..3 {
                    let nz: Vec<usize> = (0..3).filter(|&k| f.rot[k][c] != 0.0).collect();
                    if nz.len() != 1 || f.rot[nz[0]][c].abs() != 1.0 {
                        return RotKind::Dense;
                    }
                    perm[c] = nz[0];
                    sign[c] = f.rot[nz[0]][c];
                }
                if perm[0] == perm[1] || perm[1] == perm[2] || perm[0] == perm[2] {
                    RotKind::Dense
                } else if perm == [0, 1, 2] && sign == [1.0; 3] {
                    RotKind::Identity
                } else {
                    RotKind::Perm { perm, sign }
                }
            })
            .collect();
        let trans = chain
            .fixed
            .iter()
            .map(|f| {
                let nz: Vec<usize> = (0..3).filter(|&k| f.trans[k] != 0.0).collect();
                match nz.len() {
                    0 => TransKind::Zero,
                    1 => TransKind::Axis(nz[0]),
                    _ => TransKind::Dense,
                }
            })
            .collect();
        FkPlan {
            chain: chain.clone(),
            rot,
            trans,
        }
    }
}

#[inline(always)]
fn pick(r: &[W; 3], k: usize) -> W {
    match k {
        0 => r[0],
        1 => r[1],
        _ => r[2],
    }
}

/// `p + R t` with `t`'s structure (same sums as the dense form, zero terms skipped).
/// `fk_lanes` sums `p + (R t)` for joint offsets and `((p + r0 t0) + r1 t1) + r2 t2`
/// for the tip (`tip_order`); both agree whenever at most one term is non-zero.
#[inline(always)]
fn add_rt(p: &mut [W; 3], r: &[[W; 3]; 3], t: [f32; 3], kind: TransKind, tip_order: bool) {
    match kind {
        TransKind::Zero => {}
        TransKind::Axis(a) => {
            let ta = W::splat(t[a]);
            for row in 0..3 {
                p[row] += pick(&r[row], a) * ta;
            }
        }
        TransKind::Dense => {
            let t = t.map(W::splat);
            for row in 0..3 {
                if tip_order {
                    p[row] = p[row] + r[row][0] * t[0] + r[row][1] * t[1] + r[row][2] * t[2];
                } else {
                    p[row] += r[row][0] * t[0] + r[row][1] * t[1] + r[row][2] * t[2];
                }
            }
        }
    }
}

#[inline(always)]
fn fk_fixed<const N: usize>(plan: &FkPlan, q: &[V], elbow: &mut [V; 3], tip: &mut [V; 3]) {
    let f = &plan.chain.fixed;
    let zero = W::splat(0.0);
    let mut r = [[zero; 3]; 3];
    let mut p = [zero; 3];
    let mut el = [zero; 3];
    for i in 0..N {
        let fi = &f[i];
        if i == 0 {
            // R = I: p = F.p (what 1 * t0 + 0 * t1 + 0 * t2 gives for finite t)
            p = fi.trans.map(W::splat);
        } else {
            add_rt(&mut p, &r, fi.trans, plan.trans[i], false);
        }
        if i == plan.chain.elbow {
            el = p;
        }
        let (s, c) = sincos_w(W::from(q[i]));
        let mut m = [[zero; 3]; 3];
        if i == 0 {
            for row in 0..3 {
                m[row] = fi.rot[row].map(W::splat);
            }
        } else {
            match plan.rot[i] {
                RotKind::Identity => m = r,
                RotKind::Perm { perm, sign } => {
                    for row in 0..3 {
                        for col in 0..3 {
                            let v = pick(&r[row], perm[col]);
                            m[row][col] = if sign[col] < 0.0 { -v } else { v };
                        }
                    }
                }
                RotKind::Dense => {
                    for row in 0..3 {
                        for col in 0..3 {
                            m[row][col] = r[row][0] * W::splat(fi.rot[0][col])
                                + r[row][1] * W::splat(fi.rot[1][col])
                                + r[row][2] * W::splat(fi.rot[2][col]);
                        }
                    }
                }
            }
        }
        for row in 0..3 {
            let (a, b) = (m[row][0], m[row][1]);
            r[row] = [c * a + s * b, c * b - s * a, m[row][2]];
        }
    }
    add_rt(&mut p, &r, f[N].trans, plan.trans[N], true);
    for row in 0..3 {
        tip[row] = p[row].to_array();
        elbow[row] = el[row].to_array();
    }
}

/// Elbow and tip of a block of postures `q[d][lane]` (`q.len() == chain.dof()`).
#[inline]
pub fn fk_block(plan: &FkPlan, q: &[V], elbow: &mut [V; 3], tip: &mut [V; 3]) {
    match plan.chain.dof() {
        1 => fk_fixed::<1>(plan, q, elbow, tip),
        2 => fk_fixed::<2>(plan, q, elbow, tip),
        3 => fk_fixed::<3>(plan, q, elbow, tip),
        4 => fk_fixed::<4>(plan, q, elbow, tip),
        5 => fk_fixed::<5>(plan, q, elbow, tip),
        6 => fk_fixed::<6>(plan, q, elbow, tip),
        7 => fk_fixed::<7>(plan, q, elbow, tip),
        8 => fk_fixed::<8>(plan, q, elbow, tip),
        _ => fk_lanes(&plan.chain, q, elbow, tip),
    }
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
    type Output = Observed;

    fn init(&self, _lanes: usize) -> ScoreState {
        let big = W::splat(BIG);
        ScoreState {
            best: big,
            best_k: W::splat(0.0),
            margin: big,
            diverged: W::splat(0.0),
            y_final: [[0.0; LANES]; MAXD],
        }
    }

    #[inline]
    fn observe(&self, st: &mut ScoreState, k: usize, y: &[[f32; LANES]]) {
        let dn = y.len();
        // divergence: sum_d |y_d| (d order) non-finite
        let mut chk = W::from(y[0]).abs();
        for row in &y[1..] {
            chk += W::from(*row).abs();
        }
        st.diverged |= chk.is_nan() | chk.is_inf();
        if k == self.steps {
            st.y_final[..dn].copy_from_slice(y);
        }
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
        match self.objective {
            Objective::Joint => {}
            Objective::Ball(b) => {
                let kk = k as u32;
                if kk < self.k_window.0 || kk > self.k_window.1 {
                    return;
                }
                let mut elbow = [[0.0f32; LANES]; 3];
                let mut tip = [[0.0f32; LANES]; 3];
                fk_block(plan, y, &mut elbow, &mut tip);
                let rx = W::from(tip[0]) - W::splat(b.position[0] as f32);
                let ry = W::from(tip[1]) - W::splat(b.position[1] as f32);
                let rz = W::from(tip[2]) - W::splat(b.position[2] as f32);
                let d2 = rx * rx + ry * ry + rz * rz;
                let better = d2.simd_lt(st.best);
                st.best = better.bitselect(d2, st.best);
                st.best_k = better.bitselect(kf, st.best_k);
            }
            Objective::Obstacle(o) => {
                let mut elbow = [[0.0f32; LANES]; 3];
                let mut tip = [[0.0f32; LANES]; 3];
                fk_block(plan, y, &mut elbow, &mut tip);
                let e = elbow.map(W::from);
                let t = tip.map(W::from);
                let fp = [o.x.0 as f32, o.x.1 as f32, o.y.0 as f32, o.y.1 as f32];
                let h = clearance_w(e, t, fp, o.top as f32);
                let better = h.simd_lt(st.best);
                st.best = better.bitselect(h, st.best);
                st.best_k = better.bitselect(kf, st.best_k);
            }
        }
    }

    fn finish(&self, st: ScoreState, out: &mut [Observed]) {
        let best = st.best.to_array();
        let best_k = st.best_k.to_array();
        let margin = st.margin.to_array();
        let diverged = st.diverged.to_array();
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
            o.score = Score {
                measure,
                time,
                limit_margin: m,
                flags,
            };
            for d in 0..MAXD {
                o.y_final[d] = st.y_final[d][l];
            }
        }
    }
}

/// Positions only at the first and last sample (the `joint` objective without an arm).
struct FinalObserver {
    steps: usize,
    dt: f32,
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
            };
            for d in 0..MAXD {
                o.y_final[d] = st.1[d][l];
            }
        }
    }
}

fn phase_table(problem: &Problem, t: &TauTables) -> PhaseTable {
    PhaseTable {
        steps: problem.steps(),
        dofs: problem.dofs(),
        styles: problem.n_styles(),
        tau: t.tau,
        dt: problem.dt(),
        data: t.phase.clone(),
    }
}

fn coeffs(t: &TauTables) -> StepCoeffsF32 {
    let c = t.coeffs;
    StepCoeffsF32 {
        p00: c[0],
        p01: c[1],
        p10: c[2],
        p11: c[3],
        a0: c[4],
        a1: c[5],
        b0: c[6],
        b1: c[7],
    }
}

/// The multi-threaded CPU backend (rayon's global pool).
#[derive(Debug, Default)]
pub struct CpuEngine {
    timing: PhaseTiming,
}

impl CpuEngine {
    /// A CPU engine on the global rayon pool.
    pub fn new() -> CpuEngine {
        CpuEngine::default()
    }

    /// Scores rollouts sharing one tau (styles/goals already gathered).
    fn score_group(
        problem: &Problem,
        tables: &TauTables,
        styles: &[f32],
        goals: Option<&[f32]>,
    ) -> Result<Vec<Score>> {
        let table = phase_table(problem, tables);
        let c = coeffs(tables);
        let goal_spec = match goals {
            Some(g) => GoalSpec::PerRollout(g),
            None => GoalSpec::Shared(problem.goal()),
        };
        let scale = if problem.goal_offset_scale() {
            ForcingScale::GoalOffset
        } else {
            ForcingScale::Unit
        };
        let observed =
            if problem.chain().is_none() && matches!(problem.objective(), Objective::Joint) {
                let obs = FinalObserver {
                    steps: problem.steps(),
                    dt: problem.dt() as f32,
                };
                batch::run(&table, &c, styles, goal_spec, problem.y0(), scale, &obs)?
            } else {
                let obs = ScoreObserver::new(problem);
                batch::run(&table, &c, styles, goal_spec, problem.y0(), scale, &obs)?
            };
        let dn = problem.dofs();
        let joint = matches!(problem.objective(), Objective::Joint);
        Ok(observed
            .par_iter()
            .enumerate()
            .map(|(i, o)| {
                let mut s = o.score;
                if joint {
                    let g = goals.map_or(problem.goal(), |g| &g[i * dn..(i + 1) * dn]);
                    let mut m = (o.y_final[0] - g[0]).abs();
                    for d in 1..dn {
                        m = m.max((o.y_final[d] - g[d]).abs());
                    }
                    s.measure = m;
                }
                s
            })
            .collect())
    }
}

fn gather(src: &[f32], width: usize, idx: &[u32]) -> Vec<f32> {
    idx.iter()
        .flat_map(|&i| {
            src[i as usize * width..(i as usize + 1) * width]
                .iter()
                .copied()
        })
        .collect()
}

impl Engine for CpuEngine {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: format!(
                "{} threads, {LANES} f32 lanes",
                rayon::current_num_threads()
            ),
            device_type: "Cpu".into(),
        }
    }

    fn score(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Score>> {
        let t0 = std::time::Instant::now();
        let n = problem.check_batch(batch)?;
        let out = match problem.tau_groups(batch) {
            None => CpuEngine::score_group(problem, problem.tables(), batch.styles, batch.goals)?,
            Some(groups) => {
                let mut out = vec![Score::default(); n];
                let (j, d) = (problem.n_styles(), problem.dofs());
                for (tau, idx) in groups {
                    let tables = problem.tables_for(tau)?;
                    let s = gather(batch.styles, j, &idx);
                    let g = batch.goals.map(|g| gather(g, d, &idx));
                    let res = CpuEngine::score_group(problem, &tables, &s, g.as_deref())?;
                    for (r, &i) in res.into_iter().zip(&idx) {
                        out[i as usize] = r;
                    }
                }
                out
            }
        };
        self.timing = PhaseTiming {
            dispatch: t0.elapsed().as_secs_f64(),
            ..Default::default()
        };
        Ok(out)
    }

    fn timing(&self) -> PhaseTiming {
        self.timing
    }

    fn trajectories(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        which: &[usize],
    ) -> Result<Vec<Vec<f32>>> {
        let n = problem.check_batch(batch)?;
        if let Some(&bad) = which.iter().find(|&&w| w >= n) {
            return Err(Error::invalid(
                "trajectory index",
                format!("rollout {bad} of a batch of {n}"),
            ));
        }
        let (j, d) = (problem.n_styles(), problem.dofs());
        let scale = if problem.goal_offset_scale() {
            ForcingScale::GoalOffset
        } else {
            ForcingScale::Unit
        };
        let mut out = Vec::with_capacity(which.len());
        for &w in which {
            let tau = batch.taus.map_or(problem.setup().tau as f32, |t| t[w]);
            let tables = problem.tables_for(tau)?;
            let table = phase_table(problem, &tables);
            let s = &batch.styles[w * j..(w + 1) * j];
            let g = batch
                .goals
                .map_or(problem.goal(), |g| &g[w * d..(w + 1) * d]);
            let kd = forcing_factors_f32(scale, problem.y0(), g);
            let mut y = vec![0.0f32; (problem.steps() + 1) * d];
            // the f32 twin: bit-identical to the batch integrator
            twin_positions(&table, &coeffs(&tables), s, g, problem.y0(), &kd, &mut y);
            out.push(y);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Arm;

    #[test]
    fn fast_fk_is_bitwise_fk_lanes() {
        // the built-in arm (signed-permutation frames, one-axis offsets) and a chain with
        // general rotations and offsets (the dense paths)
        let builtin = Arm::builtin().zchain_f32();
        let mut dense = builtin.clone();
        for (i, f) in dense.fixed.iter_mut().enumerate() {
            let (a, b) = (0.3 + 0.2 * i as f32, -0.7 + 0.1 * i as f32);
            let (sa, ca, sb, cb) = (a.sin(), a.cos(), b.sin(), b.cos());
            // Rz(a) Rx(b)
            f.rot = [
                [ca, -sa * cb, sa * sb],
                [sa, ca * cb, -ca * sb],
                [0.0, sb, cb],
            ];
            f.trans = [0.05 * i as f32, -0.02, 0.1 + 0.01 * i as f32];
        }
        assert_eq!(FkPlan::new(&dense).rot[1], RotKind::Dense);
        // the shader codes: every frame of the built-in arm has a non-dense rotation code
        let (ra, rb, tr) = chain_codes(&builtin);
        for i in 0..=builtin.dof() {
            let rc = if i < 5 {
                (ra >> (6 * i)) & 63
            } else {
                (rb >> (6 * (i - 5))) & 63
            };
            assert_ne!(rc, 0, "frame {i}");
            assert_ne!((tr >> (3 * i)) & 7, 0, "frame {i}");
        }
        assert_eq!(chain_codes(&dense), (0, 0, 0));
        assert!(matches!(
            FkPlan::new(&builtin).rot[1],
            RotKind::Perm { .. } | RotKind::Identity
        ));
        for chain in [builtin, dense] {
            let plan = FkPlan::new(&chain);
            let n = chain.dof();
            let mut worst = 0u32;
            for b in 0..200 {
                let q: Vec<V> = (0..n)
                    .map(|d| {
                        std::array::from_fn(|l| {
                            ((b * 16 + l) as f32 * 0.173 + d as f32 * 1.1).sin() * (3.0 + b as f32)
                        })
                    })
                    .collect();
                let (mut e1, mut t1, mut e2, mut t2) = (
                    [[0.0; LANES]; 3],
                    [[0.0; LANES]; 3],
                    [[0.0; LANES]; 3],
                    [[0.0; LANES]; 3],
                );
                fk_lanes(&chain, &q, &mut e1, &mut t1);
                fk_block(&plan, &q, &mut e2, &mut t2);
                for a in 0..3 {
                    for l in 0..LANES {
                        assert_eq!(
                            e1[a][l].to_bits(),
                            e2[a][l].to_bits(),
                            "elbow axis {a} lane {l} block {b}"
                        );
                        assert_eq!(
                            t1[a][l].to_bits(),
                            t2[a][l].to_bits(),
                            "tip axis {a} lane {l} block {b}"
                        );
                        worst = worst.max(t1[a][l].to_bits() ^ t2[a][l].to_bits());
                    }
                }
            }
            assert_eq!(worst, 0);
        }
    }
}
