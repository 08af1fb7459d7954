//! The most natural hit: the ball's counterpart of the obstacle's most-natural-clearing
//! rule ([`super::natural`]). From a hit (the Gauss-Newton point of a mode,
//! [`super::polish::polish_ball`]) it looks for the style of smallest naturalness that
//! still meets the ball:
//!
//! ```text
//! min_u |u|^2     (u = L^-1 (s - mu), whitened style: naturalness = |u|)
//! s.t.  miss(u)      <= (1 - SAFETY_FRACTION) r          (r the ball's radius)
//!       q_kd(u)      in [lo_d, hi_d]   for every sample k and joint d  (limit margin >= 0)
//!       g_i(v(u))    <= 0               (the ball's velocity / speed constraint, if any,
//!                                        each bound tightened by HitVelocity::safety)
//! ```
//!
//! The radius is the user's tolerance: a 1.5 mm ball asks for a precise hit, a 1 cm ball
//! lets the style move towards the demonstrations' mean. `SAFETY_FRACTION` = 10 % of the
//! radius is kept in hand, so the miss re-measured on the samples of the written
//! trajectory (the same f64 rollout; the affine form below agrees with it to round-off)
//! is `<= radius` with room to spare.
//!
//! **Method (SQP with a trust region).** Positions are exactly affine in the style at
//! fixed goal and tau, `q_k(s) = base_k + gain_k s` ([`crate::rollout::affine`]), and so
//! are the rollout's joint velocities, `qdot_k(s) = vbase_k + vgain_k s` (taken from
//! `J + 1` f64 rollouts at `s = 0` and the unit styles, only when the ball constrains the
//! velocity). Every iteration, at the current `u`:
//!
//! 1. evaluates the closest sample `k*` in the ball's window, the miss, the limit margin
//!    of every sample and the tip velocity `v = J_pos(q_k*) qdot_k*`;
//! 2. linearises the miss as a **cone**. With `e = tip_k* - c` and `G = J_pos(q_k*)
//!    gain_k* L` (`3 x J`), the tip at fixed `k*` is `e + G d` to first order. The closest
//!    approach is free to slide along the path, so the direction of travel `t` at `k*`
//!    (from the neighbouring samples through the Jacobian) is projected out, `P = I -
//!    t t^T`, and the hit set is the cone `|P (e + G d)| <= r_aim`: a cylinder of radius
//!    `r` around the curve of styles whose path passes through the ball's centre. A single
//!    tangent row of the miss instead is a half-space that a step along it leaves the
//!    thin cylinder (a few hundredths of a whitened unit across for a 1 cm ball) after a
//!    short way, so the search crept along it, often for all 40 iterations; the cone
//!    lets it take the long steps. At the window's
//!    edge (no sliding) the cone is not projected; while restoring (the current point
//!    misses) the miss is the tangent row `(p - c)^T / miss J_pos gain_k* L d`, the
//!    steepest way in. The joint limits are exactly linear (`gain_kd L d`, the rows of
//!    samples within [`HitOptions::limit_band`] of a limit), and the velocity rows are
//!    central differences over [`HitOptions::velocity_step`] in `u`, re-evaluating `k*`
//!    (the velocity at the closest sample jumps when `k*` moves, and a finite step follows
//!    the trend);
//! 3. solves `min |u + d|^2` (while restoring `min |d|^2`) over the cone and the rows: the
//!    cone alone in closed form up to one scalar (`cone_step`: Newton on the
//!    multiplier in the eigenbasis of `G G^T`); when that step breaks a row, Hildreth's
//!    dual coordinate ascent ([`project_origin`]) on the rows and Kelley's tangent cuts of
//!    the cone ([`HitOptions::cuts`] at most). The trust region `Delta` then caps the
//!    step's largest component by scaling it (the scaled step stays in the convex
//!    linearised set and still lowers `|u|`). It aims at [`HitOptions::aim`] `r` so that a
//!    full step lands inside the accepted radius despite the curvature; once converged
//!    there, at [`HitOptions::final_aim`] `r`;
//! 4. backtracks `d, d/2, d/4, ...` on the exact (affine, f64) evaluation: a step is
//!    accepted when it is feasible (`miss <= 0.9 r`, margin `>= 0`, velocity met) and more
//!    natural, or, while the current point is infeasible, when it reduces the violation.
//!    An accepted full step doubles `Delta`; when no step is accepted, `Delta` drops
//!    below the shortest one tried (`|d|_inf / 2^(backtracks + 1)`), so that the next
//!    iteration tries new lengths instead of the ones that just failed.
//!
//! It is converged when a feasible point's model step would lower `|u|` by no more than
//! [`HitOptions::tolerance`]; a restoration whose accepted step lowers the violation by
//! less than 0.01 % has stalled (a local minimum of the miss away from the ball) and
//! stops. On the 1000 balls of `examples/ball_targets.rs` this takes 16.5 affine
//! evaluations per search instead of about 70 with the tangent row, and the answers are
//! as natural or more (BENCHMARKS.md).
//!
//! It stops after [`HitOptions::iterations`], when `Delta` falls below
//! [`HitOptions::min_trust`], or when the step is negligible; it returns the most natural
//! feasible point it visited, or the start when none was (never a worse style).

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::arm::{Arm, LANES};
use crate::measure;
use crate::rollout::AffineRollout;
use crate::task::{Ball, HitVelocity, Naturalness};
use crate::{Error, Result};

/// Fraction of the radius kept in hand: an accepted style misses by at most
/// `(1 - SAFETY_FRACTION) r`.
pub const SAFETY_FRACTION: f64 = 0.1;

/// Settings of the most-natural-hit search.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HitOptions {
    /// Most SQP iterations.
    pub iterations: usize,
    /// The QP's target miss, as a fraction of the radius (below the accepted
    /// `1 - SAFETY_FRACTION`).
    pub aim: f64,
    /// Once converged at `aim`, the search goes on aiming here (just inside the accepted
    /// `1 - SAFETY_FRACTION`), where the model is accurate enough to use the last of
    /// the radius.
    pub final_aim: f64,
    /// Initial trust region `Delta` (whitened units, per component).
    pub initial_trust: f64,
    /// Stop when `Delta` falls below this.
    pub min_trust: f64,
    /// Halvings of a rejected step before the trust region shrinks.
    pub backtracks: usize,
    /// Limit rows are linearised for samples within this many radians of a limit.
    pub limit_band: f64,
    /// Step of the central differences of the velocity rows (whitened units).
    pub velocity_step: f64,
    /// Most tangent cuts of the miss cone per iteration (0: the miss is one linear row).
    pub cuts: usize,
    /// Stop when a feasible point's model step would lower the naturalness by no more
    /// than this.
    pub tolerance: f64,
    /// Most iterations of the restoration phase: a start still infeasible after these is
    /// given up (most restorations that succeed take a few; the others can crawl along
    /// a local minimum of the miss just outside the ball). The default is `iterations`,
    /// no cap of its own; a map query, which has other starts to try, caps it at 15.
    #[serde(default = "default_restoration")]
    pub restoration: usize,
}

fn default_restoration() -> usize {
    40
}

impl Default for HitOptions {
    fn default() -> Self {
        HitOptions {
            iterations: 40,
            aim: 0.85,
            final_aim: 0.895,
            initial_trust: 1.0,
            min_trust: 1e-6,
            backtracks: 6,
            limit_band: 0.3,
            velocity_step: 0.02,
            cuts: 8,
            tolerance: 1e-4,
            restoration: default_restoration(),
        }
    }
}

/// What the most-natural-hit search reached.
#[derive(Debug, Clone, PartialEq)]
pub struct HitReport {
    /// The style (the start when no feasible point was found).
    pub style: Vec<f64>,
    /// Its naturalness.
    pub naturalness: f64,
    /// Whether `style` is feasible (see the module docs).
    pub feasible: bool,
    /// Affine evaluations made.
    pub evaluations: usize,
}

/// The problem of one ball: the affine positions (and velocities), the arm, the ball,
/// the sample window `[k0, k1]` and the style statistics.
pub struct HitProblem<'a> {
    /// Affine joint positions.
    pub positions: &'a AffineRollout,
    /// Affine joint velocities (needed when the ball constrains the velocity).
    pub velocities: Option<&'a AffineRollout>,
    /// The arm.
    pub arm: &'a Arm,
    /// The ball.
    pub ball: &'a Ball,
    /// Samples the miss counts (inclusive).
    pub window: (usize, usize),
    /// The demonstrations' style statistics.
    pub stats: &'a Naturalness,
}

/// One exact evaluation.
struct Eval {
    miss: f64,
    k: usize,
    tip: [f64; 3],
    /// The limit margin when it is negative; when it is not, a value `>= 0` (a lower
    /// bound of it): only its sign and its negative part are used.
    margin: f64,
    /// Velocity constraint values (with safety), empty without a constraint.
    g: Vec<f64>,
}

impl HitProblem<'_> {
    fn q_at(&self, a: &AffineRollout, k: usize, s: &[f64], q: &mut [f64]) {
        a.q_at(k, s, q);
    }

    fn constraint(&self) -> Option<HitVelocity> {
        self.ball.hit_velocity
    }

    fn velocity_g(&self, k: usize, s: &[f64]) -> Vec<f64> {
        let (Some(c), Some(va)) = (self.constraint(), self.velocities) else {
            return Vec::new();
        };
        let dn = self.positions.dofs;
        let (mut q, mut qd) = (vec![0.0; dn], vec![0.0; dn]);
        self.q_at(self.positions, k, s, &mut q);
        self.q_at(va, k, s, &mut qd);
        c.violations(measure::tip_velocity(self.arm, &q, &qd), c.safety())
    }

    /// The exact evaluation at whitened style `u`. `bounds` ([`LimitBounds`]) decides the
    /// limit margin's sign in `O(D J)`; only when it cannot, the blocks whose own bound
    /// cannot either are computed sample by sample. `memo` carries the closest sample's
    /// bounds from the search's last evaluation ([`LimitBounds::closest`]).
    fn eval(&self, u: &[f64], bounds: &LimitBounds, memo: &mut ClosestMemo) -> Eval {
        let s = self.stats.unwhiten(u);
        let a = self.positions;
        let (dn, jn) = (a.dofs, a.styles);
        // q = base + gain s, row by row over the flat `[k][d]` layout (as `q_at` does).
        let rows = |k0: usize, k1: usize| -> Vec<f64> {
            a.base[k0 * dn..(k1 + 1) * dn]
                .iter()
                .zip(a.gain[k0 * dn * jn..(k1 + 1) * dn * jn].chunks_exact(jn))
                .map(|(b, g)| b + g.iter().zip(&s).map(|(x, y)| x * y).sum::<f64>())
                .collect()
        };
        let limits = self.arm.limits();
        let mut margin = bounds.all.margin_lower_bound(&s, limits);
        // Far above round-off, so a bound that says "inside" is never wrong about the sign.
        let clear = |m: f64| m > 1e-9;
        if !clear(margin) {
            // Block by block: a block whose bound clears contributes its (positive) bound,
            // the others their exact margin, so a negative minimum is the exact one.
            margin = f64::INFINITY;
            for (b, ext) in bounds.blocks.iter().enumerate() {
                let lb = ext.margin_lower_bound(&s, limits);
                let m = if clear(lb) {
                    lb
                } else {
                    let r = bounds.block(b);
                    rows(*r.start(), *r.end())
                        .chunks_exact(dn)
                        .map(|q| crate::arm::limit_margin(limits, q))
                        .fold(f64::INFINITY, f64::min)
                };
                margin = margin.min(m);
            }
        }
        if margin.is_nan() {
            margin = f64::NEG_INFINITY;
        }
        let (k, d2, tip) = bounds.closest(self.arm, a, &s, self.ball.position, self.window, memo);
        let g = self.velocity_g(k, &s);
        Eval {
            miss: d2.sqrt(),
            k,
            tip,
            margin,
            g,
        }
    }

    fn feasible(&self, e: &Eval, r_ok: f64) -> bool {
        e.miss <= r_ok && e.margin >= 0.0 && e.g.iter().all(|g| *g <= 0.0)
    }

    /// Total violation (scaled to comparable units: radii, radians, m/s).
    fn violation(&self, e: &Eval, r_ok: f64) -> f64 {
        let v = (e.miss - r_ok).max(0.0) / self.ball.radius
            + (-e.margin).max(0.0)
            + e.g.iter().map(|g| g.max(0.0)).sum::<f64>();
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    }
}

/// The most natural hit from the style `start` (see the module docs).
pub fn most_natural_hit(p: &HitProblem<'_>, start: &[f64], opts: &HitOptions) -> Result<HitReport> {
    most_natural_hit_in(p, &LimitBounds::new(p.positions, p.arm), start, opts)
}

/// [`most_natural_hit`] with the bounds of `p.positions` built once by the caller (the
/// same answer, bit for bit; several searches on one form share them).
pub fn most_natural_hit_in(
    p: &HitProblem<'_>,
    bounds: &LimitBounds,
    start: &[f64],
    opts: &HitOptions,
) -> Result<HitReport> {
    most_natural_hit_seeded(p, bounds, start, opts, &mut ClosestMemo::default())
}

/// [`most_natural_hit_in`] whose closest-sample scans start from `memo` (a scan of this
/// ball on `p.positions` at a style near `start`, on a window holding `p.window`: the
/// same answer, bit for bit, with fewer postures computed); `memo` is left at the
/// search's last evaluation.
pub(crate) fn most_natural_hit_seeded(
    p: &HitProblem<'_>,
    bounds: &LimitBounds,
    start: &[f64],
    opts: &HitOptions,
    memo: &mut ClosestMemo,
) -> Result<HitReport> {
    bounds.check(p.positions)?;
    let a = p.positions;
    let (dn, jn) = (a.dofs, a.styles);
    if start.len() != jn || p.stats.dim() != jn {
        return Err(Error::Dimension {
            what: "most-natural-hit start style".into(),
            expected: jn,
            got: start.len(),
        });
    }
    if p.window.0 > p.window.1.min(a.steps) {
        return Err(Error::invalid("ball window", "holds no sample"));
    }
    if p.constraint().is_some() && p.velocities.is_none() {
        return Err(Error::invalid(
            "most natural hit",
            "a velocity constraint needs the affine velocities",
        ));
    }
    let window = (p.window.0, p.window.1.min(a.steps));
    let p = &HitProblem { window, ..*p };
    let r = p.ball.radius;
    let (r_ok, mut r_aim) = (
        r * (1.0 - SAFETY_FRACTION),
        r * opts.aim.min(1.0 - SAFETY_FRACTION),
    );
    let r_final = r * opts.final_aim.min(1.0 - SAFETY_FRACTION);
    // Columns of L: ds/du.
    let lm = p.stats.cholesky_l();
    let norm = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>().sqrt();

    let u0 = p.stats.whiten(start);
    let mut u = u0.clone();
    let mut cur = p.eval(&u, bounds, memo);
    let mut evaluations = 1;
    let mut best: Option<Vec<f64>> = p.feasible(&cur, r_ok).then(|| u.clone());
    let mut trust = opts.initial_trust;
    let mut q = vec![0.0; dn];
    for it in 0..opts.iterations {
        if trust < opts.min_trust || (best.is_none() && it >= opts.restoration) {
            break;
        }
        let cur_ok = p.feasible(&cur, r_ok);
        let s = p.stats.unwhiten(&u);
        // Rows a . d <= b.
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        // d q_kd / d u = gain_kd L.
        let dq_du = |k: usize, d: usize| -> Vec<f64> {
            let g = &a.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
            (0..jn)
                .map(|c| (c..jn).map(|m| g[m] * lm[(m, c)]).sum())
                .collect()
        };
        // The miss, linearised at k*: `e + G d` with `e = tip - c` and `G = J_pos
        // (d q_k* / d u)`. As a cone `|P (e + G d)| <= r_aim` (see the module docs); with
        // `cuts == 0`, as the one tangent row of `|e + G d|` at `d = 0`.
        let mut cone: Option<([f64; 3], Vec<[f64; 3]>)> = None;
        if cur.miss > 1e-12 && cur.miss.is_finite() {
            p.q_at(a, cur.k, &s, &mut q);
            let jp = p.arm.position_jacobian(&q);
            let c = p.ball.position;
            let mut e = [0.0; 3];
            for i in 0..3 {
                e[i] = cur.tip[i] - c[i];
            }
            let dq: Vec<Vec<f64>> = (0..dn).map(|d| dq_du(cur.k, d)).collect();
            let mut gcols: Vec<[f64; 3]> = (0..jn)
                .map(|j| {
                    let mut col = [0.0; 3];
                    for i in 0..3 {
                        col[i] = (0..dn).map(|d| jp[(i, d)] * dq[d][j]).sum();
                    }
                    col
                })
                .collect();
            if opts.cuts == 0 || !cur_ok {
                let row: Vec<f64> = gcols.iter().map(|g| dot3(&e, g) / cur.miss).collect();
                rows.push(row);
                rhs.push(r_aim - cur.miss);
            } else {
                // With k* inside the window, the closest approach slides along the
                // path: the tip's direction of travel there (the neighbouring samples
                // through the Jacobian) is projected out. At the window's edge the cone
                // stays at the fixed sample k*.
                let mut dir = None;
                if cur.k > window.0 && cur.k < window.1 {
                    let (mut qa, mut qb) = (vec![0.0; dn], vec![0.0; dn]);
                    p.q_at(a, cur.k - 1, &s, &mut qa);
                    p.q_at(a, cur.k + 1, &s, &mut qb);
                    let mut v = [0.0; 3];
                    for i in 0..3 {
                        v[i] = (0..dn).map(|d| jp[(i, d)] * (qb[d] - qa[d])).sum();
                    }
                    let vn = dot3(&v, &v).sqrt();
                    if vn.is_finite() && vn > 0.0 {
                        dir = Some([v[0] / vn, v[1] / vn, v[2] / vn]);
                    }
                }
                if let Some(t) = dir {
                    let project = |x: &mut [f64; 3]| {
                        let along = dot3(x, &t);
                        for i in 0..3 {
                            x[i] -= along * t[i];
                        }
                    };
                    project(&mut e);
                    gcols.iter_mut().for_each(project);
                }
                cone = Some((e, gcols));
            }
        }
        // The limit rows, in sample order: a block (and DoF) whose bounds keep every
        // posture more than the band (plus far above round-off) inside both limits has
        // none, the others are computed sample by sample. Of the samples within the band
        // only those where the margin to that limit is a local minimum along the path
        // get a row: their neighbours' rows are nearly parallel (the path is smooth),
        // add little to the linearised set, and slow Hildreth's projection down by
        // orders of magnitude; the exact evaluation still checks every sample.
        let limits = p.arm.limits();
        let band = opts.limit_band;
        let all_clear = bounds.all.margin_lower_bound(&s, limits) > band + 1e-9;
        if !all_clear {
            let mut near = vec![false; dn];
            // Postures of the samples looked at, computed once each.
            let mut posture: Vec<Option<Vec<f64>>> = vec![None; a.steps + 1];
            let at = |k: usize, posture: &mut Vec<Option<Vec<f64>>>| -> Vec<f64> {
                posture[k]
                    .get_or_insert_with(|| {
                        let mut q = vec![0.0; dn];
                        p.q_at(a, k, &s, &mut q);
                        q
                    })
                    .clone()
            };
            for (b, ext) in bounds.blocks.iter().enumerate() {
                for (d, nd) in near.iter_mut().enumerate() {
                    let (lo, hi) = limits[d];
                    let (qmin, qmax) = ext.range(d, &s);
                    *nd = !(qmin - lo > band + 1e-9 && hi - qmax > band + 1e-9);
                }
                if !near.contains(&true) {
                    continue;
                }
                for k in bounds.block(b) {
                    let qk = at(k, &mut posture);
                    let prev = (k > 0).then(|| at(k - 1, &mut posture));
                    let next = (k < a.steps).then(|| at(k + 1, &mut posture));
                    // Whether `m(q_k)` is no larger than at the neighbouring samples.
                    let local_min = |m: &dyn Fn(&[f64]) -> f64| {
                        let mk = m(&qk);
                        prev.as_ref().is_none_or(|q| mk <= m(q))
                            && next.as_ref().is_none_or(|q| mk <= m(q))
                    };
                    for d in 0..dn {
                        if !near[d] {
                            continue;
                        }
                        let (lo, hi) = limits[d];
                        if qk[d] - lo < band && local_min(&|q: &[f64]| q[d] - lo) {
                            rows.push(dq_du(k, d).iter().map(|v| -v).collect());
                            rhs.push(qk[d] - lo);
                        }
                        if hi - qk[d] < band && local_min(&|q: &[f64]| hi - q[d]) {
                            rows.push(dq_du(k, d));
                            rhs.push(hi - qk[d]);
                        }
                    }
                }
            }
        }
        if !cur.g.is_empty() {
            // The closest sample k* moves with u and the tip velocity jumps with it: a
            // central difference over a finite step (re-evaluating k*) follows the trend.
            let h = opts.velocity_step;
            let mut grads = vec![vec![0.0; jn]; cur.g.len()];
            let mut up = u.clone();
            for j in 0..jn {
                up[j] = u[j] + h;
                let gp = p.eval(&up, bounds, memo).g;
                up[j] = u[j] - h;
                let gm = p.eval(&up, bounds, memo).g;
                up[j] = u[j];
                evaluations += 2;
                for (i, gr) in grads.iter_mut().enumerate() {
                    gr[j] = (gp[i] - gm[i]) / (2.0 * h);
                }
            }
            // Aim half a safety deeper, as the miss row aims below the accepted radius.
            let aim = 0.5 * p.constraint().map_or(0.0, |c| c.safety());
            for (gr, g) in grads.into_iter().zip(&cur.g) {
                rows.push(gr);
                rhs.push(-g - aim);
            }
        }
        let solve = |rows: &[Vec<f64>], rhs: &[f64]| -> Vec<f64> {
            if cur_ok {
                // In w = u + d: rows . w <= rhs + rows . u; project the origin.
                let shifted: Vec<f64> = rows
                    .iter()
                    .zip(rhs)
                    .map(|(row, b)| b + row.iter().zip(&u).map(|(x, y)| x * y).sum::<f64>())
                    .collect();
                let w = project_origin(rows, &shifted, 400, 1e-12);
                w.iter().zip(&u).map(|(a, b)| a - b).collect()
            } else {
                // Restoration: the smallest step onto the linearised feasible set.
                project_origin(rows, rhs, 400, 1e-12)
            }
        };
        // The centre the step is drawn towards: the origin in `u` (`d = -u`) while
        // feasible, the current point (`d = 0`) while restoring.
        let centre: Vec<f64> = if cur_ok { u.clone() } else { vec![0.0; jn] };
        let violated = |d: &[f64]| {
            rows.iter()
                .zip(&rhs)
                .any(|(row, b)| row.iter().zip(d).map(|(x, y)| x * y).sum::<f64>() > b + 1e-12)
        };
        let mut d = match &cone {
            Some((pe, gcols)) => cone_step(&centre, *pe, gcols, r_aim),
            None => centre.iter().map(|v| -v).collect(),
        };
        if violated(&d) {
            // Linear rows bind: Hildreth's projection with Kelley's cuts of the cone,
            // the first at the cone's own optimum, the next wherever the predicted
            // projected miss `|pe + G d|` is still beyond the aim.
            let predicted = |d: &[f64], first: bool| -> Option<([f64; 3], f64)> {
                let (pe, gcols) = cone.as_ref()?;
                let mut m = *pe;
                for (g, dj) in gcols.iter().zip(d) {
                    for i in 0..3 {
                        m[i] += g[i] * dj;
                    }
                }
                let mn = dot3(&m, &m).sqrt();
                (mn.is_finite() && mn > 0.0 && (first || mn > r_aim * (1.0 + 1e-3)))
                    .then_some((m, mn))
            };
            for cut in 0..=opts.cuts {
                if let (Some((m, mn)), Some((pe, gcols))) = (predicted(&d, cut == 0), &cone) {
                    let n = [m[0] / mn, m[1] / mn, m[2] / mn];
                    rows.push(gcols.iter().map(|g| dot3(&n, g)).collect());
                    rhs.push(r_aim - dot3(&n, pe));
                } else if cut > 0 {
                    break;
                }
                d = solve(&rows, &rhs);
            }
        }
        // The trust region caps the step's largest component; the shortened step stays
        // inside the (convex) linearised feasible set wherever the current point is, and
        // lowers the model's naturalness.
        let dm = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dm > trust {
            d.iter_mut().for_each(|v| *v *= trust / dm);
        }
        let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dmax.is_nan() || dmax <= 1e-10 {
            break;
        }
        // Converged: the model's own optimum is no more natural than this by the
        // tolerance (the sampled miss wobbles by round-off-sized steps below it).
        if cur_ok {
            let ud: Vec<f64> = u.iter().zip(&d).map(|(x, y)| x + y).collect();
            if norm(&u) - norm(&ud) <= opts.tolerance {
                if r_aim < r_final {
                    r_aim = r_final;
                    continue;
                }
                break;
            }
        }
        let mut accepted = None;
        let mut alpha = 1.0;
        for _ in 0..=opts.backtracks {
            let ut: Vec<f64> = u.iter().zip(&d).map(|(x, y)| x + alpha * y).collect();
            let e = p.eval(&ut, bounds, memo);
            evaluations += 1;
            let ok = p.feasible(&e, r_ok);
            let better = if cur_ok {
                ok && norm(&ut) < norm(&u) - 1e-12
            } else {
                ok || p.violation(&e, r_ok) < p.violation(&cur, r_ok) - 1e-15
            };
            if better {
                accepted = Some((ut, e, alpha));
                break;
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((ut, e, alpha)) => {
                // Restoration that stalls (a local minimum of the miss away from the
                // ball: nothing near this start hits) stops rather than crawl.
                let stalled = !cur_ok
                    && !p.feasible(&e, r_ok)
                    && p.violation(&cur, r_ok) - p.violation(&e, r_ok)
                        < 1e-4 * p.violation(&cur, r_ok);
                u = ut;
                cur = e;
                if stalled {
                    break;
                }
                if alpha == 1.0 {
                    trust = (trust * 2.0).min(4.0 * opts.initial_trust);
                } else {
                    trust = trust.min(alpha * dmax * 2.0);
                }
                if p.feasible(&cur, r_ok) && best.as_ref().is_none_or(|b| norm(&u) < norm(b)) {
                    best = Some(u.clone());
                }
            }
            // Every step down to `dmax / 2^backtracks` failed: the next trust region lies
            // below the shortest of them (`alpha` is already halved past it), rather than
            // trying those lengths again.
            None => trust = alpha * dmax,
        }
    }
    let feasible = best.is_some();
    let ub = best.unwrap_or(u0);
    let style = if feasible {
        p.stats.unwhiten(&ub)
    } else {
        start.to_vec()
    };
    Ok(HitReport {
        naturalness: p.stats.distance(&style),
        style,
        feasible,
        evaluations,
    })
}

/// `a . b` of 3-vectors.
fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `min |c + d|^2  s.t.  |pe + G d| <= rho`, `G` given by its columns (`3 x J`): the
/// point nearest `-c` of the linearised miss cone. While the unconstrained `d = -c`
/// misses, the optimum is `d = -c - lambda G^T m` with `m = (I + lambda G G^T)^-1 b`,
/// `b = pe - G c`, and `lambda > 0` the root of `|m(lambda)| = rho`, found by Newton on
/// `1/|m| - 1/rho` (concave in `lambda`, so the iterates rise monotonically to it) in the
/// eigenbasis of `G G^T`. When no `lambda` reaches `rho` (a part of `b` that no style
/// moves), the step stops at `lambda <= 1e12`.
fn cone_step(c: &[f64], pe: [f64; 3], gcols: &[[f64; 3]], rho: f64) -> Vec<f64> {
    let mut b = nalgebra::Vector3::from(pe);
    let mut gm = nalgebra::Matrix3::zeros();
    for (g, cj) in gcols.iter().zip(c) {
        let g = nalgebra::Vector3::from(*g);
        b -= g * *cj;
        gm += g * g.transpose();
    }
    let free: Vec<f64> = c.iter().map(|v| -v).collect();
    if b.norm() <= rho || b.norm().is_nan() {
        return free;
    }
    let eig = nalgebra::SymmetricEigen::new(gm);
    let mu = eig.eigenvalues;
    let beta = eig.eigenvectors.transpose() * b;
    let mut lam = 0.0f64;
    for _ in 0..50 {
        let (mut n2, mut dn2) = (0.0, 0.0);
        for i in 0..3 {
            let den = 1.0 + lam * mu[i].max(0.0);
            n2 += beta[i] * beta[i] / (den * den);
            dn2 += -2.0 * beta[i] * beta[i] * mu[i].max(0.0) / (den * den * den);
        }
        let nm = n2.sqrt();
        if (nm - rho).abs() <= 1e-10 * rho {
            break;
        }
        // phi = 1/|m| - 1/rho, phi' = -(d|m|/dlambda) / |m|^2, d|m|/dlambda = dn2 / (2|m|).
        let phi = 1.0 / nm - 1.0 / rho;
        let dphi = -dn2 / (2.0 * nm * n2);
        if dphi.is_nan() || dphi <= 0.0 {
            break;
        }
        let next = (lam - phi / dphi).clamp(0.0, 1e12);
        if next == lam {
            break;
        }
        lam = next;
    }
    let mut m = nalgebra::Vector3::zeros();
    for i in 0..3 {
        m += eig.eigenvectors.column(i) * (beta[i] / (1.0 + lam * mu[i].max(0.0)));
    }
    if !m.iter().all(|v| v.is_finite()) {
        return free;
    }
    free.iter()
        .zip(gcols)
        .map(|(f, g)| f - lam * dot3(g, &[m[0], m[1], m[2]]))
        .collect()
}

/// Per-DoF extremes of the affine positions over all samples, for a bound of the limit
/// margin: `min_k q_kd(s) >= min_k base_kd + sum_j s_j (s_j >= 0 ? min_k gain_kdj :
/// max_k gain_kdj)`, and likewise from above. The same extremes over each block of
/// `LIMIT_BLOCK` (16) consecutive samples bound each block's postures more tightly, so that
/// only the blocks near a limit are computed sample by sample; with the arm's lever
/// bounds they also bound each block's tip distance (the closest-sample scan).
///
/// They depend on the affine form and the arm only: build them once per form
/// ([`LimitBounds::new`]) and pass them to every search on it
/// ([`most_natural_hit_in`], [`super::polish::polish_ball_in`]). A search given the bounds
/// of another form refuses them ([`LimitBounds::check`]).
#[derive(Debug, Clone)]
pub struct LimitBounds {
    /// Over all samples.
    all: Extremes,
    /// Block `b` holds the samples `b * LIMIT_BLOCK ..= min((b + 1) * LIMIT_BLOCK - 1,
    /// steps)`.
    blocks: Vec<Extremes>,
    steps: usize,
    /// The arm's [`lever_bounds`], for the closest-sample scans.
    lever: Vec<f64>,
    /// The arm's f32 kinematics, for the closest-sample scans' prefilter.
    plan: crate::arm::FkPlan,
    /// The form's gains style by style, `[j][k * dofs + d]`: a style step's joint moves
    /// over a run of samples are then contiguous (vectorised) sums.
    gain_by_style: Vec<f64>,
    /// The form's shape and corner values, to tell its bounds from another form's.
    fingerprint: (usize, usize, [f64; 4]),
}

/// The joint range (radians) where the f32 prefilter of the closest-sample scans is
/// used: the f32 sine's tested range ([`crate::arm::fk_lanes::sincos`]).
const F32_FK_RANGE: f64 = 100.0;

/// Samples per block of [`LimitBounds`].
const LIMIT_BLOCK: usize = 16;

/// Per-DoF extremes of the affine positions over a range of samples.
#[derive(Debug, Clone)]
struct Extremes {
    /// `[d]`: `(min_k base_kd, max_k base_kd)`.
    base: Vec<(f64, f64)>,
    /// `[d][j]`: `(min_k gain_kdj, max_k gain_kdj)`.
    gain: Vec<(f64, f64)>,
    styles: usize,
}

impl Extremes {
    /// The extremes over the samples `k0..=k1`.
    fn new(a: &AffineRollout, k0: usize, k1: usize) -> Extremes {
        let (dn, jn) = (a.dofs, a.styles);
        let mut base = vec![(f64::INFINITY, f64::NEG_INFINITY); dn];
        let mut gain = vec![(f64::INFINITY, f64::NEG_INFINITY); dn * jn];
        for k in k0..=k1 {
            for d in 0..dn {
                let v = a.base[k * dn + d];
                base[d] = (base[d].0.min(v), base[d].1.max(v));
                for j in 0..jn {
                    let g = a.gain[(k * dn + d) * jn + j];
                    let m = &mut gain[d * jn + j];
                    *m = (m.0.min(g), m.1.max(g));
                }
            }
        }
        Extremes {
            base,
            gain,
            styles: jn,
        }
    }

    /// Bounds `(lo, hi)` of `q_kd(s)` over the range's samples.
    fn range(&self, d: usize, s: &[f64]) -> (f64, f64) {
        let jn = self.styles;
        let (mut qmin, mut qmax) = self.base[d];
        for (j, &sj) in s.iter().enumerate() {
            let (gmin, gmax) = self.gain[d * jn + j];
            if sj >= 0.0 {
                qmin += sj * gmin;
                qmax += sj * gmax;
            } else {
                qmin += sj * gmax;
                qmax += sj * gmin;
            }
        }
        (qmin, qmax)
    }

    /// A lower bound of the limit margin of style `s` over the range (NaN components are
    /// passed over by `min`).
    fn margin_lower_bound(&self, s: &[f64], limits: &[(f64, f64)]) -> f64 {
        let mut m = f64::INFINITY;
        for (d, &(lo, hi)) in limits.iter().enumerate() {
            let (qmin, qmax) = self.range(d, s);
            m = m.min(qmin - lo).min(hi - qmax);
        }
        m
    }
}

impl LimitBounds {
    /// The bounds of the affine positions `a` on `arm`.
    pub fn new(a: &AffineRollout, arm: &Arm) -> LimitBounds {
        let blocks: Vec<Extremes> = (0..=a.steps)
            .step_by(LIMIT_BLOCK)
            .map(|k0| Extremes::new(a, k0, (k0 + LIMIT_BLOCK - 1).min(a.steps)))
            .collect();
        // The extremes over all samples are those of the blocks' (min and max are exact).
        let mut all = Extremes {
            base: vec![(f64::INFINITY, f64::NEG_INFINITY); a.dofs],
            gain: vec![(f64::INFINITY, f64::NEG_INFINITY); a.dofs * a.styles],
            styles: a.styles,
        };
        for b in &blocks {
            for (m, v) in all.base.iter_mut().zip(&b.base) {
                *m = (m.0.min(v.0), m.1.max(v.1));
            }
            for (m, v) in all.gain.iter_mut().zip(&b.gain) {
                *m = (m.0.min(v.0), m.1.max(v.1));
            }
        }
        let rows = (a.steps + 1) * a.dofs;
        let mut gain_by_style = vec![0.0; rows * a.styles];
        for (r, g) in a.gain.chunks_exact(a.styles).enumerate() {
            for (j, v) in g.iter().enumerate() {
                gain_by_style[j * rows + r] = *v;
            }
        }
        LimitBounds {
            all,
            blocks,
            steps: a.steps,
            lever: lever_bounds(arm),
            plan: crate::arm::FkPlan::new(&arm.zchain_f32()),
            gain_by_style,
            fingerprint: Self::fingerprint_of(a),
        }
    }

    fn fingerprint_of(a: &AffineRollout) -> (usize, usize, [f64; 4]) {
        let corner = |v: &[f64], last: bool| {
            let x = if last { v.last() } else { v.first() };
            x.copied().unwrap_or(0.0)
        };
        (
            a.steps,
            a.dofs * 1000 + a.styles,
            [
                corner(&a.base, false),
                corner(&a.base, true),
                corner(&a.gain, false),
                corner(&a.gain, true),
            ],
        )
    }

    /// Whether these bounds were built from `a`'s shape and values (compared by shape and
    /// corner values, bit for bit): an error naming the mismatch otherwise.
    pub fn check(&self, a: &AffineRollout) -> Result<()> {
        let f = Self::fingerprint_of(a);
        let same = f.0 == self.fingerprint.0
            && f.1 == self.fingerprint.1
            && f.2
                .iter()
                .zip(&self.fingerprint.2)
                .all(|(x, y)| x.to_bits() == y.to_bits());
        if same {
            Ok(())
        } else {
            Err(Error::invalid(
                "limit bounds",
                "were built for another affine form",
            ))
        }
    }

    /// A bound of `|tip_f32(q) - tip(q)|`, the f32 lane FK ([`crate::arm::fk_lanes`](mod@crate::arm::fk_lanes)) of
    /// `q` rounded to f32 against the f64 FK, for `|q_i| <= F32_FK_RANGE`: the rounding
    /// of `q` (`2^-24 |q_i|`, moving the tip by at most `R_i` per radian) plus, per
    /// joint, the f32 sine's and cosine's error (<= 2e-7, tested) and the rounding of
    /// the frame products and the f32 transforms, each bounded by `2e-6` of the chain's
    /// reach `R_0` (about 10 times what they can add up to: tested in
    /// `f32_fk_error_bounds_the_lanes`).
    fn f32_fk_error(&self, q: &[f64]) -> f64 {
        let reach = self.lever.first().copied().unwrap_or(0.0);
        let rounding: f64 = q
            .iter()
            .zip(&self.lever)
            .map(|(v, r)| r * v.abs() * 1.2e-7)
            .sum();
        reach * (q.len() + 1) as f64 * 2e-6 + rounding + 1e-9
    }

    /// The samples of block `b`.
    fn block(&self, b: usize) -> std::ops::RangeInclusive<usize> {
        b * LIMIT_BLOCK..=((b + 1) * LIMIT_BLOCK - 1).min(self.steps)
    }

    /// The sample of `window` nearest `c` (the first on ties) of the affine positions `a`
    /// (the form these bounds were made from) at style `s`, `(k, |tip_k - c|^2, tip_k)`:
    /// exactly what FK at every sample of `window` gives, computing postures only where
    /// they can matter.
    ///
    /// - **First call** (or a new ball or window): each block's sample `j = r0 +
    ///   ANCHOR_STRIDE` (one of its scan's anchors) is FK'd; the block's extremes bound
    ///   every posture in it, so `|tip_k - c| >= |tip_j - c| - sum_i R_i max(qmax_i -
    ///   q_ji, q_ji - qmin_i)` for all its samples `k`, and a block whose bound exceeds
    ///   the best distance so far is skipped whole. The others (nearest bound first) are
    ///   scanned as [`scan_samples`] does.
    /// - **Later calls** on the same ball and window, or a window inside the memo's (the
    ///   steps of one search, or a search seeded from a scan of a wider window):
    ///   `memo` holds a lower bound `l_k` of every sample's distance at the last style
    ///   `s'` (the exact distance where it was FK'd). The tip moves at most `sum_i R_i
    ///   |gain_ki . (s - s')|` between the two styles, so `l_k` minus that bounds the
    ///   distance at `s`. The last nearest sample is FK'd first; the samples whose bound
    ///   does not rule them out against it go through the f32 lane FK
    ///   ([`crate::arm::fk_lanes`](mod@crate::arm::fk_lanes), 16 postures at once), whose distance less
    ///   [`LimitBounds::f32_fk_error`] bounds theirs from below; then, nearest bound first,
    ///   f64 FK only where that bound is not above the best distance so far (typically 1
    ///   to 3 samples a call). Postures beyond the f32 sine's range go straight to f64.
    ///
    /// All skip a sample only when it is provably farther, so the answer is the same,
    /// bit for bit, whatever the memo holds. A memo serves one affine form, and the
    /// bounds the arm they were made with.
    pub(crate) fn closest(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        window: (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (usize, f64, [f64; 3]) {
        let (k0, k1) = (window.0, window.1.min(self.steps));
        if k0 > k1 {
            memo.valid = false;
            return (window.0, f64::INFINITY, [f64::NAN; 3]);
        }
        let same = memo.valid
            && memo.window.0 <= k0
            && k1 <= memo.window.1
            && memo
                .centre
                .iter()
                .zip(&c)
                .all(|(x, y)| x.to_bits() == y.to_bits())
            && memo.style.len() == s.len();
        if same && memo.window != (k0, k1) {
            // A sub-window of the memo's: its samples' bounds hold as they are.
            let w0 = memo.window.0;
            let (i0, i1) = (k0 - w0, k1 - w0 + 1);
            memo.lb.truncate(i1);
            memo.lb.drain(..i0);
        }
        let best = if same {
            self.closest_near(arm, a, s, c, (k0, k1), memo)
        } else {
            memo.lb.clear();
            memo.lb.resize(k1 - k0 + 1, f64::NEG_INFINITY);
            self.closest_full(arm, a, s, c, (k0, k1), memo)
        };
        memo.valid = true;
        memo.window = (k0, k1);
        memo.centre = c;
        memo.style.clear();
        memo.style.extend_from_slice(s);
        memo.nearest = best.1;
        (best.1, best.0, best.2)
    }

    /// The first call of [`LimitBounds::closest`]: block bounds, then anchored scans;
    /// leaves a lower bound of every sample's distance in `memo.lb`.
    fn closest_full(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        (k0, k1): (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (f64, usize, [f64; 3]) {
        let dn = a.dofs;
        let mut best = (f64::INFINITY, k0, [f64::NAN; 3]);
        let (b0, b1) = (k0 / LIMIT_BLOCK, k1 / LIMIT_BLOCK);
        let span = |b: usize| {
            (
                (b * LIMIT_BLOCK).max(k0),
                ((b + 1) * LIMIT_BLOCK - 1).min(k1),
            )
        };
        let qs = &mut memo.qs;
        qs.clear();
        qs.resize(dn, 0.0);
        let lbs = &mut memo.blocks;
        lbs.clear();
        for b in b0..=b1 {
            let (r0, r1) = span(b);
            // one of the block scan's own anchors (`r0 + ANCHOR_STRIDE`, or its last)
            let j = (r0 + ANCHOR_STRIDE).min(r1);
            a.q_at(j, s, qs);
            let (d2, p) = tip_dist2(arm, qs, c);
            take_sample(&mut best, j, d2, p);
            let ext = &self.blocks[b];
            let mut reach = 0.0;
            for d in 0..dn {
                let (lo, hi) = ext.range(d, s);
                reach += self.lever[d] * (hi - qs[d]).max(qs[d] - lo).max(0.0);
            }
            lbs.push((d2.sqrt() - reach, b, j, d2.sqrt()));
        }
        lbs.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(lb, b, j, dj) in lbs.iter() {
            let (r0, r1) = span(b);
            memo.lb[j - k0] = dj;
            if farther(lb, best.0) {
                for k in r0..=r1 {
                    if k != j {
                        memo.lb[k - k0] = lb;
                    }
                }
                continue;
            }
            qs.resize((r1 - r0 + 1) * dn, 0.0);
            for k in r0..=r1 {
                a.q_at(k, s, &mut qs[(k - r0) * dn..(k - r0 + 1) * dn]);
            }
            scan_samples(
                arm,
                &self.lever,
                qs,
                r0,
                c,
                (r0, r1),
                Some((j, dj)),
                &mut best,
                Some((&mut memo.lb, k0)),
            );
        }
        best
    }

    /// A later call of [`LimitBounds::closest`]: the memo's bounds moved to `s`, the
    /// last nearest sample first, then outward.
    fn closest_near(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        (k0, k1): (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (f64, usize, [f64; 3]) {
        let dn = a.dofs;
        // The joints' moves `gain_k (s - s')` over the window, style by style, then how
        // far each sample's tip can have moved (NaN when the step is not finite, and then
        // the bound never skips): the bounds at `s`.
        let rows = (self.steps + 1) * dn;
        let dq = &mut memo.step;
        dq.clear();
        dq.resize((k1 - k0 + 1) * dn, 0.0);
        for (j, (x, y)) in s.iter().zip(&memo.style).enumerate() {
            let sj = x - y;
            let g = &self.gain_by_style[j * rows + k0 * dn..j * rows + (k1 + 1) * dn];
            for (m, gv) in dq.iter_mut().zip(g) {
                *m += gv * sj;
            }
        }
        for (lb, dqk) in memo.lb.iter_mut().zip(dq.chunks_exact(dn)) {
            let moved: f64 = dqk.iter().zip(&self.lever).map(|(m, r)| r * m.abs()).sum();
            *lb -= moved;
        }
        let mut best = (f64::INFINITY, k0, [f64::NAN; 3]);
        let q = &mut memo.qs;
        q.clear();
        q.resize(dn, 0.0);
        let lbs = &mut memo.lb;
        let exact = |k: usize, best: &mut (f64, usize, [f64; 3]), q: &mut [f64]| {
            a.q_at(k, s, q);
            let (d2, p) = tip_dist2(arm, q, c);
            take_sample(best, k, d2, p);
            d2.sqrt()
        };
        // The last nearest sample, exactly; then the samples its distance cannot rule out.
        let kb = memo.nearest.clamp(k0, k1);
        lbs[kb - k0] = exact(kb, &mut best, q);
        let cand = &mut memo.cand;
        cand.clear();
        // `farther(lb, best)`, its threshold computed once (a NaN bound never skips).
        let far = skip_above(best.0);
        let ruled_out = |lb: f64| lb > far;
        cand.extend((k0..=k1).filter(|&k| k != kb && !ruled_out(lbs[k - k0])));
        // Their tips in f32, LANES at a time: `|tip_f32 - c| - eps` bounds the distance
        // from below (`f32_fk_error`); then FK in f64, nearest bound first, where that
        // bound does not rule a sample out.
        let approx = &mut memo.approx;
        approx.clear();
        let lanes = &mut memo.lanes;
        lanes.clear();
        lanes.resize(dn, [0.0f32; LANES]);
        for chunk in cand.chunks(LANES) {
            let mut eps = [f64::NEG_INFINITY; LANES];
            for (l, &k) in chunk.iter().enumerate() {
                a.q_at(k, s, q);
                if q.iter().all(|v| v.abs() <= F32_FK_RANGE) {
                    eps[l] = self.f32_fk_error(q);
                }
                for (row, v) in lanes.iter_mut().zip(q.iter()) {
                    row[l] = *v as f32;
                }
            }
            let (_, tip) = crate::arm::fk_lanes::fk_lanes_simd(&self.plan, lanes);
            let t = tip.map(|w| w.to_array());
            for (l, &k) in chunk.iter().enumerate() {
                let lb = if eps[l].is_finite() {
                    let d2: f64 = (0..3).map(|i| (t[i][l] as f64 - c[i]).powi(2)).sum();
                    d2.sqrt() - eps[l]
                } else {
                    // outside the f32 sine's tested range (or not finite): FK in f64
                    f64::NEG_INFINITY
                };
                approx.push((if lb.is_nan() { f64::NEG_INFINITY } else { lb }, k));
            }
        }
        approx.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(lb, k) in approx.iter() {
            lbs[k - k0] = if farther(lb, best.0) {
                lb
            } else {
                exact(k, &mut best, q)
            };
        }
        best
    }
}

/// The memory of [`LimitBounds::closest`] from one call to the next within one search
/// (one affine form, one ball): the last style, window, ball centre and nearest sample,
/// and a lower bound of every window sample's distance at that style; plus scratch.
#[derive(Debug, Clone, Default)]
pub(crate) struct ClosestMemo {
    valid: bool,
    window: (usize, usize),
    centre: [f64; 3],
    style: Vec<f64>,
    nearest: usize,
    /// `[k - window.0]`: a lower bound of `|tip_k - c|` at `style`.
    lb: Vec<f64>,
    /// Scratch: the samples a call must look at, their f32 lower bounds, their postures.
    cand: Vec<usize>,
    approx: Vec<(f64, usize)>,
    lanes: Vec<[f32; LANES]>,
    /// Scratch: the joints' moves of a step, `[k - window.0][d]`.
    step: Vec<f64>,
    qs: Vec<f64>,
    blocks: Vec<(f64, usize, usize, f64)>,
}

/// `R_i`, a bound of the tip's distance from joint `i`'s axis in any posture: the sum of
/// the link offsets `|F_m.trans|` from joint `i` to the tip (every joint of a z-form chain
/// is revolute), so `|d tip / d q_i| <= R_i` everywhere.
pub(crate) fn lever_bounds(arm: &Arm) -> Vec<f64> {
    let f = &arm.zchain().fixed;
    let mut r = vec![0.0; f.len() - 1];
    let mut acc = 0.0;
    for i in (0..r.len()).rev() {
        let t = f[i + 1].trans;
        acc += (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        r[i] = acc;
    }
    r
}

/// Anchor spacing of [`scan_samples`]: FK at every `ANCHOR_STRIDE`-th sample first.
const ANCHOR_STRIDE: usize = 8;

/// [`scan_samples`] alone: the sample `k` in `window` (inclusive) whose tip is nearest
/// `c`, `(k, |tip_k - c|^2, tip_k)`, the first such `k` on ties (the kernel's test).
#[cfg(test)]
pub(crate) fn closest_sample(
    arm: &Arm,
    lever: &[f64],
    qs: &[f64],
    first: usize,
    c: [f64; 3],
    window: (usize, usize),
) -> (usize, f64, [f64; 3]) {
    let mut best = (f64::INFINITY, window.0, [f64::NAN; 3]);
    scan_samples(arm, lever, qs, first, c, window, None, &mut best, None);
    (best.1, best.0, best.2)
}

/// Whether a sample whose distance is at least `lb` is provably farther than the best
/// squared distance `best_d2`: a relative margin far above round-off keeps every skip
/// exact, and a NaN bound never skips.
fn farther(lb: f64, best_d2: f64) -> bool {
    lb > skip_above(best_d2)
}

/// The distance above which [`farther`] skips, for the best squared distance `best_d2`.
fn skip_above(best_d2: f64) -> f64 {
    best_d2.sqrt() * (1.0 + 1e-9) + 1e-12
}

/// `best` (ordered by `(d2, k)`) lowered to the nearest sample of `window`, if nearer.
fn take_sample(best: &mut (f64, usize, [f64; 3]), k: usize, d2: f64, p: [f64; 3]) {
    if d2 < best.0 || (d2 == best.0 && k < best.1) {
        *best = (d2, k, p);
    }
}

/// `|tip(q) - c|^2` and the tip.
fn tip_dist2(arm: &Arm, q: &[f64], c: [f64; 3]) -> (f64, [f64; 3]) {
    let p = arm.fk(q).tip;
    (
        (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2),
        p,
    )
}

/// The anchored scan over `window`: lowers `best` `(d2, k, tip)` (ordered by `(d2, k)`;
/// it may already hold a sample from elsewhere, and the skips prune against it) to the
/// sample nearest `c`, exactly as FK at every sample would, with FK at far fewer. FK runs
/// at every [`ANCHOR_STRIDE`]-th sample (and the window's last) first; a sample `k`
/// between anchors `j` is then skipped when its lower bound `max_j (|tip_j - c| - sum_i
/// R_i |q_ki - q_ji|)` (the tip moves at most `R_i` per radian of joint `i`, `lever`)
/// exceeds the best distance found so far, since then `|tip_k - c| >` that best. `qs`
/// holds `[k - first][d]` for the samples from `first` (at most `window.0`) to at least
/// `window.1`. `lbs` `(l, first)`, when given, receives `l[k - first]`: each FK'd
/// sample's distance and each skipped one's bound.
// A private kernel of two callers; its arguments are the scan's state, not options.
#[allow(clippy::too_many_arguments)]
fn scan_samples(
    arm: &Arm,
    lever: &[f64],
    qs: &[f64],
    first: usize,
    c: [f64; 3],
    window: (usize, usize),
    known: Option<(usize, f64)>,
    best: &mut (f64, usize, [f64; 3]),
    mut lbs: Option<(&mut [f64], usize)>,
) {
    let dn = lever.len();
    // `lbs[k - first]`: the distance of each FK'd sample, the bound of each skipped one.
    let mut record = |k: usize, v: f64| {
        if let Some((l, first)) = lbs.as_mut() {
            l[k - *first] = v;
        }
    };
    let (k0, k1) = window;
    let q = |k: usize| &qs[(k - first) * dn..(k - first + 1) * dn];
    let next = |k: usize| {
        if k >= k1 {
            None
        } else {
            Some((k + ANCHOR_STRIDE).min(k1))
        }
    };
    // (anchor, its distance); a block of `LIMIT_BLOCK` samples has at most 3 anchors.
    let mut anchors: Vec<(usize, f64)> = Vec::with_capacity(4);
    let mut k = Some(k0);
    while let Some(j) = k {
        match known {
            // already FK'd and taken by the caller
            Some((kj, dj)) if kj == j => anchors.push((j, dj)),
            _ => {
                let (d2, p) = tip_dist2(arm, q(j), c);
                take_sample(best, j, d2, p);
                anchors.push((j, d2.sqrt()));
                record(j, d2.sqrt());
            }
        }
        k = next(j);
    }
    let bound = |k: usize, j: usize, dj: f64| {
        let (qk, qj) = (q(k), q(j));
        dj - (0..dn)
            .map(|i| lever[i] * (qk[i] - qj[i]).abs())
            .sum::<f64>()
    };
    for w in anchors.windows(2) {
        let ((ja, da), (jb, db)) = (w[0], w[1]);
        for k in ja + 1..jb {
            let lb = bound(k, ja, da).max(bound(k, jb, db));
            if farther(lb, best.0) {
                record(k, lb);
                continue;
            }
            let (d2, p) = tip_dist2(arm, q(k), c);
            take_sample(best, k, d2, p);
            record(k, d2.sqrt());
        }
    }
}

/// The point of `{w : rows_i . w <= b_i}` nearest to the origin, by Hildreth's dual
/// coordinate ascent: `w = -sum_i lambda_i rows_i`, `lambda >= 0`, each sweep updating
/// `lambda_i <- max(0, lambda_i + (rows_i . w - b_i) / |rows_i|^2)`. Stops after `sweeps`
/// or when no `lambda_i` moved by more than `tol`. On an infeasible set it returns the
/// last iterate (the caller checks the point).
///
/// A row that is a signed unit vector `+-e_j` (the trust region's) reads and moves only
/// `w_j`: the same bits as the full dot product and update while `w` is finite (the
/// other terms are exact zeros), so it takes the short path only then.
pub fn project_origin(rows: &[Vec<f64>], b: &[f64], sweeps: usize, tol: f64) -> Vec<f64> {
    let n = rows.first().map_or(0, |r| r.len());
    let mut w = vec![0.0; n];
    let mut lambda = vec![0.0; rows.len()];
    let sq: Vec<f64> = rows
        .iter()
        .map(|r| r.iter().map(|v| v * v).sum::<f64>())
        .collect();
    let unit: Vec<Option<(usize, bool)>> = rows.iter().map(|r| unit_axis(r)).collect();
    // `w` is finite while every applied step is (the rows of finite `|row|^2` are).
    let mut finite = true;
    for _ in 0..sweeps {
        let mut moved = 0.0f64;
        for (i, row) in rows.iter().enumerate() {
            if sq[i].is_nan() || sq[i] <= 0.0 {
                continue;
            }
            let axis = unit[i].filter(|_| finite);
            let dot = match axis {
                Some((j, true)) => w[j],
                Some((j, false)) => -w[j],
                None => row.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>(),
            };
            let viol = dot - b[i];
            let new = (lambda[i] + viol / sq[i]).max(0.0);
            let dl = new - lambda[i];
            if dl != 0.0 {
                match axis {
                    Some((j, true)) if dl.is_finite() => w[j] -= dl,
                    Some((j, false)) if dl.is_finite() => w[j] += dl,
                    _ => {
                        for (wj, rj) in w.iter_mut().zip(row) {
                            *wj -= dl * rj;
                        }
                        finite &= dl.is_finite() && sq[i].is_finite();
                    }
                }
                lambda[i] = new;
                moved = moved.max(dl.abs() * sq[i].sqrt());
            }
        }
        if moved <= tol {
            break;
        }
    }
    w
}

/// `Some((j, positive))` when `row` is `e_j` (`positive`) or `-e_j`: one entry `+-1`, the
/// others zeros.
fn unit_axis(row: &[f64]) -> Option<(usize, bool)> {
    let mut axis = None;
    for (j, &v) in row.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        if axis.is_some() || (v != 1.0 && v != -1.0) {
            return None;
        }
        axis = Some((j, v == 1.0));
    }
    axis
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pruned scan returns exactly what FK at every sample gives (the same sample,
    /// the same bits), on a smooth path that passes the ball and on random postures.
    #[test]
    fn closest_sample_equals_the_full_scan() {
        let arm = Arm::builtin();
        let dn = arm.dof();
        let lever = lever_bounds(&arm);
        let mut rnd = uniform(12345);
        for case in 0..200 {
            let steps = 300;
            let smooth = case % 2 == 0;
            let (a, b): (Vec<f64>, Vec<f64>) = (
                (0..dn).map(|_| rnd() * 2.0 - 1.0).collect(),
                (0..dn).map(|_| rnd() * 2.0 - 1.0).collect(),
            );
            let mut qs = vec![0.0; (steps + 1) * dn];
            for k in 0..=steps {
                for d in 0..dn {
                    qs[k * dn + d] = if smooth {
                        let t = k as f64 / steps as f64;
                        a[d] + (b[d] - a[d]) * t + 0.3 * (6.0 * t + d as f64).sin()
                    } else {
                        rnd() * 3.0 - 1.5
                    };
                }
            }
            let mid = arm.fk(&qs[150 * dn..151 * dn]).tip;
            let c = [mid[0] + 0.005, mid[1] - 0.003, mid[2] + 0.002];
            let k0 = (rnd() * 100.0) as usize;
            let k1 = (k0 + 1 + (rnd() * 199.0) as usize).min(steps);
            let mut full = (f64::INFINITY, k0, [f64::NAN; 3]);
            for k in k0..=k1 {
                let p = arm.fk(&qs[k * dn..(k + 1) * dn]).tip;
                let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
                if d2 < full.0 {
                    full = (d2, k, p);
                }
            }
            let got = closest_sample(&arm, &lever, &qs, 0, c, (k0, k1));
            assert_eq!(
                (got.0, got.1.to_bits()),
                (full.1, full.0.to_bits()),
                "case {case}"
            );
            assert_eq!(got.2, full.2, "case {case}");
        }
    }

    /// A uniform draw in `[0, 1)` from a 64-bit LCG seeded with `seed`.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The built-in 4-DoF arm and the 7-DoF example arm.
    fn test_arms() -> Vec<Arm> {
        let urdf = include_str!("../../examples/arm7.urdf");
        vec![
            Arm::builtin(),
            Arm::from_urdf_str(urdf, None, None).expect("examples/arm7.urdf"),
        ]
    }

    /// `LimitBounds::f32_fk_error` bounds the f32 lane FK's distance from the f64 FK with
    /// a margin of 4 (it is documented as about 10 times the error), over random
    /// postures up to `F32_FK_RANGE`, on both example arms.
    #[test]
    fn f32_fk_error_bounds_the_lanes() {
        let mut rnd = uniform(4242);
        for arm in test_arms() {
            let dn = arm.dof();
            let a = AffineRollout {
                dofs: dn,
                styles: 1,
                steps: 1,
                dt: 0.01,
                base: vec![0.0; 2 * dn],
                gain: vec![0.0; 2 * dn],
            };
            let bounds = LimitBounds::new(&a, &arm);
            let mut worst = 0.0f64;
            for range in [1.0, 3.5, 20.0, F32_FK_RANGE] {
                for _ in 0..64 {
                    let qs: Vec<Vec<f64>> = (0..LANES)
                        .map(|_| (0..dn).map(|_| (2.0 * rnd() - 1.0) * range).collect())
                        .collect();
                    let lanes: Vec<[f32; LANES]> = (0..dn)
                        .map(|d| std::array::from_fn(|l| qs[l][d] as f32))
                        .collect();
                    let (_, tip) = crate::arm::fk_lanes::fk_lanes_simd(&bounds.plan, &lanes);
                    let t = tip.map(|w| w.to_array());
                    for (l, q) in qs.iter().enumerate() {
                        let p = arm.fk(q).tip;
                        let err = (0..3)
                            .map(|i| (t[i][l] as f64 - p[i]).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        let eps = bounds.f32_fk_error(q);
                        worst = worst.max(err / eps);
                        assert!(
                            err <= eps / 4.0,
                            "{} DoF, range {range}: error {err:e} against the bound {eps:e}",
                            dn
                        );
                    }
                }
            }
            assert!(
                worst > 0.0,
                "the f32 FK equals the f64 FK exactly: suspicious"
            );
        }
    }

    /// The block-pruned scan of the affine form returns exactly what FK at every sample
    /// gives (the same sample, the same bits), over random styles and windows, balls on
    /// the path and off it, and a non-finite style, on both example arms.
    #[test]
    fn affine_closest_equals_the_full_scan() {
        for arm in test_arms() {
            closest_equals_the_full_scan_on(&arm);
        }
    }

    fn closest_equals_the_full_scan_on(arm: &Arm) {
        let (dn, jn, steps) = (arm.dof(), 3, 300);
        let mut rnd = uniform(987);
        let (mut base, mut gain) = (
            vec![0.0; (steps + 1) * dn],
            vec![0.0; (steps + 1) * dn * jn],
        );
        let phase: Vec<f64> = (0..dn * (jn + 1)).map(|_| rnd() * 6.0).collect();
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            for d in 0..dn {
                base[k * dn + d] = 1.2 * (3.0 * t + phase[d]).sin();
                for j in 0..jn {
                    gain[(k * dn + d) * jn + j] =
                        0.4 * t * (5.0 * t + phase[dn + d * jn + j]).cos();
                }
            }
        }
        let a = AffineRollout {
            dofs: dn,
            styles: jn,
            steps,
            dt: 0.0025,
            base,
            gain,
        };
        let bounds = LimitBounds::new(&a, arm);
        let mut q = vec![0.0; dn];
        let full_scan = |s: &[f64], c: [f64; 3], k0: usize, k1: usize, q: &mut [f64]| {
            let mut full = (f64::INFINITY, k0, [f64::NAN; 3]);
            for k in k0..=k1.min(steps) {
                a.q_at(k, s, q);
                let (d2, p) = tip_dist2(arm, q, c);
                take_sample(&mut full, k, d2, p);
            }
            full
        };
        for case in 0..300 {
            let mut s: Vec<f64> = (0..jn).map(|_| rnd() * 4.0 - 2.0).collect();
            if case == 299 {
                s[1] = f64::NAN;
            }
            let k0 = (rnd() * 150.0) as usize;
            let k1 = if case % 3 == 0 {
                k0
            } else {
                (k0 + (rnd() * 200.0) as usize).min(steps + 5)
            };
            // a ball near the path at a random sample, or anywhere
            let km = k0 + (rnd() * (k1.min(steps) - k0) as f64) as usize;
            a.q_at(km.min(steps), &s, &mut q);
            let p = arm.fk(&q).tip;
            let off = if case % 2 == 0 { 0.01 } else { 0.5 };
            let c = [
                p[0] + off * (rnd() - 0.5),
                p[1] + off * (rnd() - 0.5),
                p[2] + off,
            ];
            // A search's sequence of styles on one memo: shrinking steps (the memo's
            // moved bounds), a large jump, a repeat, a non-finite style and back; then
            // another window and another ball (the memo starts over).
            let mut memo = ClosestMemo::default();
            let mut seq = vec![s.clone()];
            for i in 0..6 {
                let h = 0.3 / (1 << i) as f64;
                let last = seq.last().unwrap().clone();
                seq.push(last.iter().map(|v| v + h * (rnd() - 0.5)).collect());
            }
            seq.push(s.iter().map(|v| v + 1.5).collect());
            seq.push(seq.last().unwrap().clone());
            seq.push(vec![f64::INFINITY; jn]);
            seq.push(s.clone());
            // postures beyond the f32 prefilter's range (FK in f64), and back
            seq.push(s.iter().map(|v| v * 400.0 + 1.0).collect());
            seq.push(s.clone());
            for (i, st) in seq.iter().enumerate() {
                let full = full_scan(st, c, k0, k1, &mut q);
                let got = bounds.closest(arm, &a, st, c, (k0, k1), &mut memo);
                assert_eq!(
                    (got.0, got.1.to_bits()),
                    (full.1, full.0.to_bits()),
                    "case {case} step {i}"
                );
                assert_eq!(
                    got.2.map(f64::to_bits),
                    full.2.map(f64::to_bits),
                    "case {case} step {i}"
                );
            }
            // A window inside the memo's (a search seeded from a wider scan).
            let inner = (
                k0 + (k1.min(steps) - k0) / 4,
                k1.min(steps) - (k1.min(steps) - k0) / 4,
            );
            let st: Vec<f64> = s.iter().map(|v| v + 0.01).collect();
            let full = full_scan(&st, c, inner.0, inner.1, &mut q);
            let got = bounds.closest(arm, &a, &st, c, inner, &mut memo);
            assert_eq!(
                (got.0, got.1.to_bits()),
                (full.1, full.0.to_bits()),
                "case {case}, inner window"
            );
            let (k0b, k1b) = (k0 / 2, (k1 + 7).min(steps));
            let cb = [c[0] + 0.02, c[1], c[2] - 0.01];
            for (w, cc) in [((k0b, k1b), c), ((k0b, k1b), cb)] {
                let full = full_scan(&s, cc, w.0, w.1, &mut q);
                let got = bounds.closest(arm, &a, &s, cc, w, &mut memo);
                assert_eq!(
                    (got.0, got.1.to_bits()),
                    (full.1, full.0.to_bits()),
                    "case {case}"
                );
            }
        }
    }

    /// Hildreth exactly as before the unit-row short path: every row's full dot product
    /// and update.
    fn project_origin_full(rows: &[Vec<f64>], b: &[f64], sweeps: usize, tol: f64) -> Vec<f64> {
        let n = rows.first().map_or(0, |r| r.len());
        let mut w = vec![0.0; n];
        let mut lambda = vec![0.0; rows.len()];
        let sq: Vec<f64> = rows
            .iter()
            .map(|r| r.iter().map(|v| v * v).sum::<f64>())
            .collect();
        for _ in 0..sweeps {
            let mut moved = 0.0f64;
            for (i, row) in rows.iter().enumerate() {
                if sq[i].is_nan() || sq[i] <= 0.0 {
                    continue;
                }
                let viol = row.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>() - b[i];
                let new = (lambda[i] + viol / sq[i]).max(0.0);
                let dl = new - lambda[i];
                if dl != 0.0 {
                    for (wj, rj) in w.iter_mut().zip(row) {
                        *wj -= dl * rj;
                    }
                    lambda[i] = new;
                    moved = moved.max(dl.abs() * sq[i].sqrt());
                }
            }
            if moved <= tol {
                break;
            }
        }
        w
    }

    /// The unit rows' short path gives the full path's bits: random dense rows (a miss
    /// row, limit rows) with the trust box's `+-e_j` rows, as the SQP builds them.
    #[test]
    fn project_origin_unit_rows_match_the_full_update_bit_for_bit() {
        let mut rnd = uniform(987654321);
        for case in 0..300 {
            let n = 1 + case % 5;
            let (mut rows, mut b) = (Vec::new(), Vec::new());
            for _ in 0..(case % 4) + 1 {
                rows.push((0..n).map(|_| rnd() * 2.0 - 1.0).collect::<Vec<f64>>());
                b.push(rnd() * 2.0 - 1.5);
            }
            let trust = 0.01 + rnd();
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                rows.push(e.clone());
                b.push(trust);
                e[j] = -1.0;
                rows.push(e);
                b.push(trust);
            }
            let got = project_origin(&rows, &b, 400, 1e-12);
            let want = project_origin_full(&rows, &b, 400, 1e-12);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "case {case}");
        }
    }

    #[test]
    fn projection_onto_a_half_plane_and_a_corner() {
        // u . (0.6, 0.8) >= 1.5  <=>  -(0.6, 0.8) . w <= -1.5: nearest point 1.5 (0.6, 0.8).
        let w = project_origin(&[vec![-0.6, -0.8]], &[-1.5], 100, 1e-14);
        assert!(
            (w[0] - 0.9).abs() < 1e-9 && (w[1] - 1.2).abs() < 1e-9,
            "{w:?}"
        );
        // x >= 1 and y >= 2: the corner (1, 2).
        let w = project_origin(
            &[vec![-1.0, 0.0], vec![0.0, -1.0]],
            &[-1.0, -2.0],
            100,
            1e-14,
        );
        assert!(
            (w[0] - 1.0).abs() < 1e-9 && (w[1] - 2.0).abs() < 1e-9,
            "{w:?}"
        );
        // The origin itself is feasible: it stays.
        let w = project_origin(&[vec![1.0, 1.0]], &[3.0], 100, 1e-14);
        assert_eq!(w, vec![0.0, 0.0]);
        // Two non-orthogonal rows: x + y >= 2 and x - y <= 0 -> (1, 1).
        let w = project_origin(
            &[vec![-1.0, -1.0], vec![1.0, -1.0]],
            &[-2.0, 0.0],
            2000,
            1e-15,
        );
        assert!(
            (w[0] - 1.0).abs() < 1e-6 && (w[1] - 1.0).abs() < 1e-6,
            "{w:?}"
        );
    }

    /// The cone step is the optimum of `min |c + d|^2 s.t. |pe + G d| <= rho`: it meets
    /// the KKT conditions (on the cone's surface, `c + d = -lambda G^T m` with
    /// `lambda >= 0`), is no worse than Hildreth's projection on 60 Kelley cuts, and
    /// returns `-c` when that already lies inside. Random full-rank, rank-2 (projected)
    /// and rank-1 (parallel columns) `G`.
    #[test]
    fn the_cone_step_is_the_cones_optimum() {
        let mut draw = uniform(24680);
        let mut rnd = || draw() * 2.0 - 1.0;
        let (mut active, mut inside) = (0, 0);
        for case in 0..300 {
            let jn = 2 + case % 5;
            let mut gcols: Vec<[f64; 3]> = (0..jn)
                .map(|_| [0.05 * rnd(), 0.05 * rnd(), 0.05 * rnd()])
                .collect();
            match case % 3 {
                // the plane normal to a direction of travel projected out
                1 => {
                    let t = [0.6, 0.0, 0.8];
                    for g in gcols.iter_mut() {
                        let along = g[0] * t[0] + g[2] * t[2];
                        g[0] -= along * t[0];
                        g[2] -= along * t[2];
                    }
                }
                // every column along one direction
                2 => {
                    let g0 = gcols[0];
                    for g in gcols.iter_mut() {
                        let f = rnd();
                        *g = [g0[0] * f, g0[1] * f, g0[2] * f];
                    }
                }
                _ => {}
            }
            let rho = 0.005 + 0.005 * rnd().abs();
            // Every seventh: the unconstrained point already inside.
            let (cs, ps) = if case % 7 == 0 {
                (0.01, 0.5 * rho)
            } else {
                (3.0, 0.02)
            };
            let c: Vec<f64> = (0..jn).map(|_| cs * rnd()).collect();
            let pe = [ps * rnd(), ps * rnd(), ps * rnd()];
            let d = cone_step(&c, pe, &gcols, rho);
            let image = |d: &[f64]| -> [f64; 3] {
                let mut m = pe;
                for (g, dj) in gcols.iter().zip(d) {
                    for i in 0..3 {
                        m[i] += g[i] * dj;
                    }
                }
                m
            };
            let len = |m: [f64; 3]| (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            let free: Vec<f64> = c.iter().map(|v| -v).collect();
            if len(image(&free)) <= rho {
                assert_eq!(d, free, "case {case}");
                inside += 1;
                continue;
            }
            let m = image(&d);
            let gtm: Vec<f64> = gcols
                .iter()
                .map(|g| g[0] * m[0] + g[1] * m[1] + g[2] * m[2])
                .collect();
            let cd: Vec<f64> = c.iter().zip(&d).map(|(a, b)| a + b).collect();
            let g2: f64 = gtm.iter().map(|v| v * v).sum();
            let lam = -cd.iter().zip(&gtm).map(|(a, b)| a * b).sum::<f64>() / g2;
            let resid = cd
                .iter()
                .zip(&gtm)
                .map(|(a, b)| (a + lam * b).powi(2))
                .sum::<f64>()
                .sqrt();
            let obj = |d: &[f64]| c.iter().zip(d).map(|(a, b)| (a + b).powi(2)).sum::<f64>();
            // Hildreth on Kelley's cuts: an outer approximation, so its optimum is no
            // worse than the cone's; once its point is (nearly) inside, not better.
            let (mut rows, mut rhs) = (Vec::new(), Vec::new());
            let mut dh = free.clone();
            for _ in 0..60 {
                let mh = image(&dh);
                let mn = len(mh);
                if mn <= rho * (1.0 + 1e-9) {
                    break;
                }
                let n = [mh[0] / mn, mh[1] / mn, mh[2] / mn];
                rows.push(
                    gcols
                        .iter()
                        .map(|g| n[0] * g[0] + n[1] * g[1] + n[2] * g[2])
                        .collect::<Vec<f64>>(),
                );
                rhs.push(rho - (n[0] * pe[0] + n[1] * pe[1] + n[2] * pe[2]));
                let shifted: Vec<f64> = rows
                    .iter()
                    .zip(&rhs)
                    .map(|(row, b): (&Vec<f64>, &f64)| {
                        b - row.iter().zip(&c).map(|(x, y)| x * y).sum::<f64>()
                    })
                    .collect();
                let w = project_origin(&rows, &shifted, 5_000, 1e-15);
                dh = w.iter().zip(&c).map(|(a, b)| a - b).collect();
            }
            if (len(m) - rho).abs() <= 1e-8 * rho {
                // Reached the surface: KKT.
                assert!(
                    lam >= -1e-9 * (1.0 + lam.abs()),
                    "case {case}: lambda {lam}"
                );
                assert!(
                    resid <= 1e-7 * (1.0 + cd.iter().map(|v| v.abs()).sum::<f64>()),
                    "case {case}: stationarity residual {resid}"
                );
                if len(image(&dh)) <= rho * (1.0 + 1e-6) {
                    assert!(
                        obj(&d) <= obj(&dh) * (1.0 + 1e-5) + 1e-12,
                        "case {case}: {} vs Hildreth {}",
                        obj(&d),
                        obj(&dh)
                    );
                }
                active += 1;
            } else {
                // The cone is out of reach (rank-deficient G): the step moves as far in
                // as the cap on lambda allows, and is finite.
                assert!(
                    case % 3 != 0 || jn < 3,
                    "case {case}: a G of rank 3 missed the surface"
                );
                assert!(d.iter().all(|v| v.is_finite()), "case {case}");
                assert!(len(m) <= len(image(&free)), "case {case}");
            }
        }
        assert!(
            active > 90 && inside > 20,
            "active {active}, inside {inside}"
        );
    }
}
