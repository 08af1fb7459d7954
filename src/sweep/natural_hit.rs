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
//! 2. linearises: the miss `miss + (p - c)^T / miss  J_pos gain_k* L d` (exact
//!    gradient at fixed `k*`), the joint limits (exactly linear: `gain_kd L d`, the rows
//!    of samples within [`HitOptions::limit_band`] of a limit) and the velocity rows
//!    (central differences over [`HitOptions::velocity_step`] in `u`, re-evaluating `k*`:
//!    the velocity at the closest sample jumps when `k*` moves, and a finite step follows
//!    the trend);
//! 3. solves the small QP `min |u + d|^2 s.t. A d <= b, |d_j| <= Delta` (Hildreth's dual
//!    coordinate ascent, [`project_origin`]), aiming at [`HitOptions::aim`] `r` so that a
//!    full step lands inside the accepted radius despite the curvature; while the current
//!    point is infeasible (a velocity constraint the Gauss-Newton hit misses), the
//!    restoration QP `min |d|^2` on the same rows instead;
//! 4. backtracks `d, d/2, d/4, ...` on the exact (affine, f64) evaluation: a step is
//!    accepted when it is feasible (`miss <= 0.9 r`, margin `>= 0`, velocity met) and more
//!    natural, or, while the current point is infeasible, when it reduces the violation.
//!    An accepted full step doubles `Delta`; when no step is accepted, `Delta` drops
//!    below the shortest one tried (`|d|_inf / 2^(backtracks + 1)`), so that the next
//!    iteration tries new lengths instead of the ones that just failed.
//!
//! It stops after [`HitOptions::iterations`], when `Delta` falls below
//! [`HitOptions::min_trust`], or when the step is negligible; it returns the most natural
//! feasible point it visited, or the start when none was (never a worse style).

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::measure;
use crate::model::Model;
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
}

impl Default for HitOptions {
    fn default() -> Self {
        HitOptions {
            iterations: 40,
            aim: 0.85,
            initial_trust: 1.0,
            min_trust: 1e-6,
            backtracks: 6,
            limit_band: 0.3,
            velocity_step: 0.02,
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

/// The joint velocities as an affine form `qdot_k(s) = base_k + gain_k s` (`[k][d]` and
/// `[k][d][j]`), from `J + 1` f64 reference rollouts.
pub fn affine_velocities(model: &Model, setup: &RolloutSetup) -> Result<AffineRollout> {
    let (dn, jn) = (model.dofs(), model.n_styles());
    let zero = measure::trajectory(model, setup, &vec![0.0; jn])?;
    let n = zero.len();
    let mut gain = vec![0.0; n * dn * jn];
    let mut e = vec![0.0; jn];
    for j in 0..jn {
        e.iter_mut().for_each(|v| *v = 0.0);
        e[j] = 1.0;
        let t = measure::trajectory(model, setup, &e)?;
        for i in 0..n * dn {
            gain[i * jn + j] = t.velocities[i] - zero.velocities[i];
        }
    }
    Ok(AffineRollout {
        dofs: dn,
        styles: jn,
        steps: n - 1,
        dt: setup.dt,
        base: zero.velocities,
        gain,
    })
}

/// `q_k(s) = base_k + gain_k s` of the affine form `a` at sample `k`, into `q` (`D` values).
pub(crate) fn affine_q(a: &AffineRollout, k: usize, s: &[f64], q: &mut [f64]) {
    let (dn, jn) = (a.dofs, a.styles);
    for d in 0..dn {
        let g = &a.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
        q[d] = a.base[k * dn + d] + g.iter().zip(s).map(|(x, y)| x * y).sum::<f64>();
    }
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
        affine_q(a, k, s, q);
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
    /// cannot either are computed sample by sample.
    fn eval(&self, u: &[f64], bounds: &LimitBounds) -> Eval {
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
        let mut qs = Vec::new();
        let (k, d2, tip) =
            bounds.closest(self.arm, a, &s, self.ball.position, self.window, &mut qs);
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
    let (r_ok, r_aim) = (
        r * (1.0 - SAFETY_FRACTION),
        r * opts.aim.min(1.0 - SAFETY_FRACTION),
    );
    // Columns of L: ds/du.
    let lm = p.stats.cholesky_l();
    let norm = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>().sqrt();

    let u0 = p.stats.whiten(start);
    let mut u = u0.clone();
    let bounds = LimitBounds::new(a, p.arm);
    let mut cur = p.eval(&u, &bounds);
    let mut evaluations = 1;
    let mut best: Option<Vec<f64>> = p.feasible(&cur, r_ok).then(|| u.clone());
    let mut trust = opts.initial_trust;
    let mut q = vec![0.0; dn];
    for _ in 0..opts.iterations {
        if trust < opts.min_trust {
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
        if cur.miss > 1e-12 && cur.miss.is_finite() {
            p.q_at(a, cur.k, &s, &mut q);
            let jp = p.arm.position_jacobian(&q);
            let c = p.ball.position;
            let w: Vec<f64> = (0..3).map(|i| (cur.tip[i] - c[i]) / cur.miss).collect();
            let mut row = vec![0.0; jn];
            for d in 0..dn {
                let wd: f64 = (0..3).map(|i| w[i] * jp[(i, d)]).sum();
                for (rv, g) in row.iter_mut().zip(dq_du(cur.k, d)) {
                    *rv += wd * g;
                }
            }
            rows.push(row);
            rhs.push(r_aim - cur.miss);
        }
        // The limit rows, in sample order: a block (and DoF) whose bounds keep every
        // posture more than the band (plus far above round-off) inside both limits has
        // none, the others are computed sample by sample.
        let limits = p.arm.limits();
        let band = opts.limit_band;
        let all_clear = bounds.all.margin_lower_bound(&s, limits) > band + 1e-9;
        if !all_clear {
            let mut near = vec![false; dn];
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
                    p.q_at(a, k, &s, &mut q);
                    for d in 0..dn {
                        if !near[d] {
                            continue;
                        }
                        let (lo, hi) = limits[d];
                        if q[d] - lo < band {
                            rows.push(dq_du(k, d).iter().map(|v| -v).collect());
                            rhs.push(q[d] - lo);
                        }
                        if hi - q[d] < band {
                            rows.push(dq_du(k, d));
                            rhs.push(hi - q[d]);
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
                let gp = p.eval(&up, &bounds).g;
                up[j] = u[j] - h;
                let gm = p.eval(&up, &bounds).g;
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
        for j in 0..jn {
            let mut e = vec![0.0; jn];
            e[j] = 1.0;
            rows.push(e.clone());
            rhs.push(trust);
            e[j] = -1.0;
            rows.push(e);
            rhs.push(trust);
        }
        let d: Vec<f64> = if cur_ok {
            // In w = u + d: rows . w <= rhs + rows . u; project the origin.
            let shifted: Vec<f64> = rows
                .iter()
                .zip(&rhs)
                .map(|(row, b)| b + row.iter().zip(&u).map(|(x, y)| x * y).sum::<f64>())
                .collect();
            let w = project_origin(&rows, &shifted, 400, 1e-12);
            w.iter().zip(&u).map(|(a, b)| a - b).collect()
        } else {
            // Restoration: the smallest step onto the linearised feasible set.
            project_origin(&rows, &rhs, 400, 1e-12)
        };
        let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dmax.is_nan() || dmax <= 1e-10 {
            break;
        }
        let mut accepted = None;
        let mut alpha = 1.0;
        for _ in 0..=opts.backtracks {
            let ut: Vec<f64> = u.iter().zip(&d).map(|(x, y)| x + alpha * y).collect();
            let e = p.eval(&ut, &bounds);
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
                u = ut;
                cur = e;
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

/// Per-DoF extremes of the affine positions over all samples, for a bound of the limit
/// margin: `min_k q_kd(s) >= min_k base_kd + sum_j s_j (s_j >= 0 ? min_k gain_kdj :
/// max_k gain_kdj)`, and likewise from above. The same extremes over each block of
/// [`LIMIT_BLOCK`] consecutive samples bound each block's postures more tightly, so that
/// only the blocks near a limit are computed sample by sample.
pub(crate) struct LimitBounds {
    /// Over all samples.
    all: Extremes,
    /// Block `b` holds the samples `b * LIMIT_BLOCK ..= min((b + 1) * LIMIT_BLOCK - 1,
    /// steps)`.
    blocks: Vec<Extremes>,
    steps: usize,
    /// The arm's [`lever_bounds`], for [`closest_sample`].
    lever: Vec<f64>,
}

/// Samples per block of [`LimitBounds`].
const LIMIT_BLOCK: usize = 16;

/// Per-DoF extremes of the affine positions over a range of samples.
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
    pub(crate) fn new(a: &AffineRollout, arm: &Arm) -> LimitBounds {
        let blocks = (0..=a.steps)
            .step_by(LIMIT_BLOCK)
            .map(|k0| Extremes::new(a, k0, (k0 + LIMIT_BLOCK - 1).min(a.steps)))
            .collect();
        LimitBounds {
            all: Extremes::new(a, 0, a.steps),
            blocks,
            steps: a.steps,
            lever: lever_bounds(arm),
        }
    }

    /// The samples of block `b`.
    fn block(&self, b: usize) -> std::ops::RangeInclusive<usize> {
        b * LIMIT_BLOCK..=((b + 1) * LIMIT_BLOCK - 1).min(self.steps)
    }

    /// [`closest_sample`] of the affine positions `a` (the form these bounds were made
    /// from) at style `s`: exactly what FK at every sample of `window` gives, computing
    /// postures only where they can matter. Each block's sample `j = r0 + ANCHOR_STRIDE` (one of its scan's anchors) is FK'd; the
    /// block's extremes bound every posture in it, so `|tip_k - c| >= |tip_j - c| -
    /// sum_i R_i max(qmax_i - q_ji, q_ji - qmin_i)` for all its samples `k`, and a block
    /// whose bound exceeds the best distance so far is skipped whole. The others (nearest
    /// bound first) are scanned as [`closest_sample`] does. `qs` is scratch.
    pub(crate) fn closest(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        window: (usize, usize),
        qs: &mut Vec<f64>,
    ) -> (usize, f64, [f64; 3]) {
        let dn = a.dofs;
        let (k0, k1) = (window.0, window.1.min(self.steps));
        let mut best = (f64::INFINITY, window.0, [f64::NAN; 3]);
        if k0 > k1 {
            return (best.1, best.0, best.2);
        }
        let (b0, b1) = (k0 / LIMIT_BLOCK, k1 / LIMIT_BLOCK);
        let span = |b: usize| {
            (
                (b * LIMIT_BLOCK).max(k0),
                ((b + 1) * LIMIT_BLOCK - 1).min(k1),
            )
        };
        qs.clear();
        qs.resize(dn, 0.0);
        let mut lbs: Vec<(f64, usize, usize, f64)> = Vec::with_capacity(b1 - b0 + 1);
        for b in b0..=b1 {
            let (r0, r1) = span(b);
            // one of the block scan's own anchors (`r0 + ANCHOR_STRIDE`, or its last)
            let j = (r0 + ANCHOR_STRIDE).min(r1);
            affine_q(a, j, s, qs);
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
        for (lb, b, j, dj) in lbs {
            // As in `closest_sample`: a margin far above round-off; NaN never skips.
            if lb > best.0.sqrt() * (1.0 + 1e-9) + 1e-12 {
                continue;
            }
            let (r0, r1) = span(b);
            qs.resize((r1 - r0 + 1) * dn, 0.0);
            for k in r0..=r1 {
                affine_q(a, k, s, &mut qs[(k - r0) * dn..(k - r0 + 1) * dn]);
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
            );
        }
        (best.1, best.0, best.2)
    }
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

/// Anchor spacing of [`closest_sample`]: FK at every `ANCHOR_STRIDE`-th sample first.
const ANCHOR_STRIDE: usize = 8;

/// The sample `k` in `window` (inclusive) whose tip is nearest `c`: `(k, |tip_k - c|^2,
/// tip_k)`, the first such `k` on ties, exactly as FK at every sample would give, with
/// FK at far fewer. FK runs at every [`ANCHOR_STRIDE`]-th sample (and the window's last);
/// a sample `k` between anchors `j` is skipped when its lower bound
/// `max_j (|tip_j - c| - sum_i R_i |q_ki - q_ji|)` (the tip moves at most `R_i` per radian
/// of joint `i`, `lever`) exceeds the best distance found so far, since then
/// `|tip_k - c| >` that best. `qs` holds `[k - first][d]` for the samples from `first`
/// (at most `window.0`) to at least `window.1`.
pub(crate) fn closest_sample(
    arm: &Arm,
    lever: &[f64],
    qs: &[f64],
    first: usize,
    c: [f64; 3],
    window: (usize, usize),
) -> (usize, f64, [f64; 3]) {
    let mut best = (f64::INFINITY, window.0, [f64::NAN; 3]);
    scan_samples(arm, lever, qs, first, c, window, None, &mut best);
    (best.1, best.0, best.2)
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

/// The anchored scan of [`closest_sample`] over `window`, lowering `best` `(d2, k, tip)`
/// (which may already hold a sample from elsewhere: the skips prune against it). The
/// anchors are FK'd first, then the gaps between them.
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
) {
    let dn = lever.len();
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
            // A relative margin far above round-off keeps the skip exact; NaN never skips.
            if lb > best.0.sqrt() * (1.0 + 1e-9) + 1e-12 {
                continue;
            }
            let (d2, p) = tip_dist2(arm, q(k), c);
            take_sample(best, k, d2, p);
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
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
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

    /// The block-pruned scan of the affine form returns exactly what FK at every sample
    /// gives (the same sample, the same bits), over random styles and windows, balls on
    /// the path and off it, and a non-finite style.
    #[test]
    fn affine_closest_equals_the_full_scan() {
        let arm = Arm::builtin();
        let (dn, jn, steps) = (arm.dof(), 3, 300);
        let mut seed = 987u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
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
        let bounds = LimitBounds::new(&a, &arm);
        let mut qs = Vec::new();
        let mut q = vec![0.0; dn];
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
            affine_q(&a, km.min(steps), &s, &mut q);
            let p = arm.fk(&q).tip;
            let off = if case % 2 == 0 { 0.01 } else { 0.5 };
            let c = [
                p[0] + off * (rnd() - 0.5),
                p[1] + off * (rnd() - 0.5),
                p[2] + off,
            ];
            let mut full = (f64::INFINITY, k0, [f64::NAN; 3]);
            for k in k0..=k1.min(steps) {
                affine_q(&a, k, &s, &mut q);
                let (d2, p) = tip_dist2(&arm, &q, c);
                take_sample(&mut full, k, d2, p);
            }
            let got = bounds.closest(&arm, &a, &s, c, (k0, k1), &mut qs);
            assert_eq!(
                (got.0, got.1.to_bits()),
                (full.1, full.0.to_bits()),
                "case {case}"
            );
            assert_eq!(
                got.2.map(f64::to_bits),
                full.2.map(f64::to_bits),
                "case {case}"
            );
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
        let mut seed = 987654321u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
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
}
