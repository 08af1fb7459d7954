//! The problem of one ball ([`HitProblem`]) and its exact evaluation at a whitened
//! style `u` (`s = mu + L u`): the closest sample `k*` of the ball's window and the miss
//! `|tip_k*(s) - c|`, the limit margin `min_kd min(q_kd(s) - lo_d, hi_d - q_kd(s))` of
//! the affine positions `q_k(s) = base_k + gain_k s`, and the ball's velocity constraint
//! `g_i(v) <= 0` at `k*` (`v = J_pos(q_k*) qdot_k*`). A point is feasible when
//! `miss <= (1 - SAFETY_FRACTION) r`, the margin is `>= 0` and every `g_i <= 0`; its
//! violation is `max(0, miss - r_ok) / r + max(0, -margin) + sum_i max(0, g_i)`.

use super::bounds::LimitBounds;
use super::closest::ClosestMemo;
use crate::arm::Arm;
use crate::measure;
use crate::rollout::AffineRollout;
use crate::task::{Ball, HitVelocity, Naturalness};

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
pub(super) struct Eval {
    /// The miss `|tip_k - c|` at the closest sample.
    pub(super) miss: f64,
    /// The closest sample `k*` of the window.
    pub(super) k: usize,
    /// Its tip.
    pub(super) tip: [f64; 3],
    /// The limit margin when it is negative; when it is not, a value `>= 0` (a lower
    /// bound of it): only its sign and its negative part are used.
    pub(super) margin: f64,
    /// Velocity constraint values (with safety), empty without a constraint.
    pub(super) g: Vec<f64>,
}

impl HitProblem<'_> {
    /// `q_k(s)` of the affine form `a` (positions or velocities) into `q`.
    pub(super) fn q_at(&self, a: &AffineRollout, k: usize, s: &[f64], q: &mut [f64]) {
        a.q_at(k, s, q);
    }

    /// The ball's velocity constraint, if any.
    pub(super) fn constraint(&self) -> Option<HitVelocity> {
        self.ball.hit_velocity
    }

    /// The velocity constraint's values (with safety) at sample `k` of style `s`;
    /// empty without a constraint.
    pub(super) fn velocity_g(&self, k: usize, s: &[f64]) -> Vec<f64> {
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
    pub(super) fn eval(&self, u: &[f64], bounds: &LimitBounds, memo: &mut ClosestMemo) -> Eval {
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

    /// Whether `e` meets the ball within `r_ok`, the limits and the velocity constraint.
    pub(super) fn feasible(&self, e: &Eval, r_ok: f64) -> bool {
        e.miss <= r_ok && e.margin >= 0.0 && e.g.iter().all(|g| *g <= 0.0)
    }

    /// Total violation (scaled to comparable units: radii, radians, m/s).
    pub(super) fn violation(&self, e: &Eval, r_ok: f64) -> f64 {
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
