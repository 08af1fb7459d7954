//! The sweep's objective: one scalar cost per scored style, lower is better.
//!
//! Inputs per style: the engine's [`Score`] (task measure, joint-limit margin `m_q`,
//! divergence flag) and the naturalness `n(s)` (Mahalanobis distance to the
//! demonstrations' styles, [`Whitener`]).
//!
//! ```text
//! diverged or non-finite measure           : cost = +inf
//! ball     (miss distance d, metres)       : cost = d + W_LIMIT max(0, -m_q) + W_NAT n(s)
//! obstacle (clearance c, margin m, metres) : cost = n(s)                                          if c >= m + SAFETY and m_q >= 0
//!                                            cost = FAIL + W_CLEAR max(0, m + SAFETY - c) + W_LIMIT max(0, -m_q)   otherwise
//! ```
//!
//! with `W_LIMIT = 10 m/rad` (a joint 0.1 rad past its limit costs as much as missing the
//! ball by 1 m), `W_NAT = 1e-4 m` per unit of naturalness (a tie-breaker: among equally
//! good misses the more natural style wins; the polish then drives the miss to zero),
//! `FAIL = 1e3` (every clearing, feasible style beats every failing one), `W_CLEAR = 1e3`
//! per metre of missing clearance and `SAFETY = 1e-4 m` (0.1 mm kept in hand so that a
//! style found on the f32 engines at the boundary still clears on the f64 reference).
//! A style **meets** the target when it is feasible (`m_q >= 0`, not diverged) and hits
//! (`d <= radius`) or clears (`c >= m`).

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::engine::Score;
use crate::task::{Naturalness, Target};
use crate::Result;

/// Weight of a joint-limit violation, cost units (metres) per radian.
pub const W_LIMIT: f64 = 10.0;
/// Weight of naturalness in the ball cost, metres per Mahalanobis unit.
pub const W_NAT: f64 = 1e-4;
/// Offset of every failing obstacle cost.
pub const FAIL: f64 = 1e3;
/// Weight of missing clearance, per metre.
pub const W_CLEAR: f64 = 1e3;
/// Clearance kept in hand above the margin while searching, metres.
pub const SAFETY: f64 = 1e-4;

/// The task part of the objective, from a [`Target`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Hit a ball of this radius (metres).
    Ball {
        /// Hit tolerance.
        radius: f64,
    },
    /// Clear an obstacle by this margin (metres).
    Obstacle {
        /// Required clearance.
        margin: f64,
    },
}

impl Goal {
    /// The goal of a target.
    pub fn of(target: &Target) -> Goal {
        match target {
            Target::Ball(b) => Goal::Ball { radius: b.radius },
            Target::Obstacle(o) => Goal::Obstacle { margin: o.margin },
        }
    }

    /// The cost of one scored style with naturalness `nat` (see the module docs).
    pub fn cost(&self, score: &Score, nat: f64) -> f64 {
        let m = score.measure as f64;
        if score.diverged() || m.is_nan() {
            return f64::INFINITY;
        }
        let lim = (-(score.limit_margin as f64)).max(0.0);
        match *self {
            Goal::Ball { .. } => {
                if !m.is_finite() {
                    return f64::INFINITY;
                }
                m + W_LIMIT * lim + W_NAT * nat
            }
            Goal::Obstacle { margin } => {
                if m >= margin + SAFETY && lim == 0.0 {
                    nat
                } else {
                    FAIL + W_CLEAR * (margin + SAFETY - m).max(0.0) + W_LIMIT * lim
                }
            }
        }
    }

    /// Whether a measure (miss distance or clearance) meets the task part.
    pub fn task_met(&self, measure: f64) -> bool {
        match *self {
            Goal::Ball { radius } => measure <= radius,
            Goal::Obstacle { margin } => measure >= margin,
        }
    }

    /// Whether a scored style meets the target: feasible and task met.
    pub fn met(&self, score: &Score) -> bool {
        !score.diverged() && score.limit_margin >= 0.0 && self.task_met(score.measure as f64)
    }
}

/// Whitening of style space by the demonstrations' style distribution: a thin wrapper
/// around [`crate::task::Naturalness`], which holds the statistics (mean `mu`, covariance
/// `Sigma + lambda I` with denominator `M - 1` and `lambda = 1e-6 trace(Sigma)/J + 1e-12`,
/// factored `L L^T`). Then `u = L^-1 (s - mu)`, the naturalness is `|u|`, and
/// `s = mu + L u` maps back. Adds the in-place, engine-facing (f32) forms the sweep uses.
#[derive(Debug, Clone)]
pub struct Whitener {
    nat: Naturalness,
}

impl From<Naturalness> for Whitener {
    fn from(nat: Naturalness) -> Whitener {
        Whitener { nat }
    }
}

impl Whitener {
    /// From the demonstrations' styles (rows of S); the errors of
    /// [`Naturalness::from_styles`].
    pub fn from_styles<S: AsRef<[f64]>>(styles: &[S]) -> Result<Whitener> {
        Naturalness::from_styles(styles).map(Whitener::from)
    }

    /// The wrapped statistics.
    pub fn as_naturalness(&self) -> &Naturalness {
        &self.nat
    }

    /// Style dimension J.
    pub fn dim(&self) -> usize {
        self.nat.dim()
    }

    /// The demonstrations' mean style (the most natural style, `u = 0`).
    pub fn mean(&self) -> &[f64] {
        self.nat.mean()
    }

    /// `u = L^-1 (s - mu)` (forward substitution), written into `u`. Reads the first J
    /// entries of `s` and writes the first J of `u`; panics if either is shorter.
    pub fn whiten(&self, s: &[f64], u: &mut [f64]) {
        let j = self.dim();
        self.nat.whiten_into(&s[..j], &mut u[..j]);
    }

    /// `s = mu + L u`, written into `s`. Reads the first J entries of `u` and writes the
    /// first J of `s`; panics if either is shorter.
    pub fn color(&self, u: &[f64], s: &mut [f64]) {
        let j = self.dim();
        self.nat.unwhiten_into(&u[..j], &mut s[..j]);
    }

    /// Naturalness `|L^-1 (s - mu)|` of a style (f32 input, as the engines see it).
    /// No allocation for `J <= 16`.
    pub fn naturalness_f32(&self, s: &[f32]) -> f64 {
        let mut s64 = [0.0f64; 16];
        let j = self.dim();
        if j > 16 {
            let s: Vec<f64> = s.iter().map(|&x| x as f64).collect();
            return self.naturalness(&s);
        }
        for (a, b) in s64.iter_mut().zip(s) {
            *a = *b as f64;
        }
        self.naturalness(&s64[..j])
    }

    /// Naturalness of an f64 style (its first J entries), [`Naturalness::distance`].
    pub fn naturalness(&self, s: &[f64]) -> f64 {
        self.nat.distance(&s[..self.dim()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(measure: f32, limit_margin: f32, flags: u32) -> Score {
        Score {
            measure,
            time: 0.5,
            limit_margin,
            flags,
        }
    }

    #[test]
    fn whitener_matches_task_naturalness_and_round_trips() {
        let styles = vec![
            vec![0.3, -1.0, 2.0],
            vec![0.5, -0.2, 1.0],
            vec![-0.1, 0.4, 1.5],
            vec![0.2, 0.1, 0.2],
            vec![0.9, -0.7, 1.1],
        ];
        let w = Whitener::from_styles(&styles).unwrap();
        let n = Naturalness::from_styles(&styles).unwrap();
        for s in [[0.0, 0.0, 0.0], [1.0, -2.0, 3.0], [0.3, -1.0, 2.0]] {
            let a = w.naturalness(&s);
            let b = n.distance(&s);
            assert!((a - b).abs() < 1e-9 * (1.0 + b), "{a} vs {b}");
            let sf: Vec<f32> = s.iter().map(|&x| x as f32).collect();
            assert!((w.naturalness_f32(&sf) - b).abs() < 1e-5 * (1.0 + b));
            let mut u = [0.0; 3];
            let mut back = [0.0; 3];
            w.whiten(&s, &mut u);
            w.color(&u, &mut back);
            for i in 0..3 {
                assert!((back[i] - s[i]).abs() < 1e-12);
            }
        }
        assert!(w.naturalness(w.mean()) < 1e-12);
        assert_eq!(w.as_naturalness().mean(), n.mean());
        assert!(Whitener::from_styles::<Vec<f64>>(&[]).is_err());
        assert!(Whitener::from_styles(&[vec![1.0], vec![1.0, 2.0]]).is_err());
    }

    #[test]
    fn ball_cost_orders_misses_limits_and_naturalness() {
        let g = Goal::Ball { radius: 0.02 };
        let near = g.cost(&score(0.01, 0.1, 0), 1.0);
        let far = g.cost(&score(0.05, 0.1, 0), 1.0);
        assert!(near < far);
        // Naturalness only breaks ties: 1 unit = 0.1 mm.
        assert!((g.cost(&score(0.01, 0.1, 0), 2.0) - near - 1e-4).abs() < 1e-9);
        // A limit violation of 0.01 rad costs 0.1 m.
        let viol = g.cost(&score(0.01, -0.01, 0), 1.0);
        assert!((viol - near - 0.1).abs() < 1e-6);
        assert_eq!(g.cost(&score(0.0, 0.1, 1), 0.0), f64::INFINITY);
        assert_eq!(g.cost(&score(f32::NAN, 0.1, 0), 0.0), f64::INFINITY);
        assert!(g.met(&score(0.015, 0.0, 0)));
        assert!(!g.met(&score(0.015, -1e-3, 0)));
        assert!(!g.met(&score(0.025, 0.1, 0)));
    }

    #[test]
    fn obstacle_cost_puts_every_clearing_style_first() {
        let g = Goal::Obstacle { margin: 0.05 };
        let clear_unnatural = g.cost(&score(0.2, 0.1, 0), 50.0);
        let clear_natural = g.cost(&score(0.06, 0.1, 0), 1.0);
        let almost = g.cost(&score(0.049, 0.1, 0), 0.0);
        let deep = g.cost(&score(-0.1, 0.1, 0), 0.0);
        assert!(clear_natural < clear_unnatural && clear_unnatural < almost && almost < deep);
        // Never over the footprint counts as cleared.
        assert_eq!(g.cost(&score(f32::INFINITY, 0.1, 0), 3.0), 3.0);
        // Clearing but violating a limit fails.
        assert!(g.cost(&score(0.2, -0.01, 0), 1.0) >= FAIL);
        assert!(g.met(&score(0.05, 0.0, 0)) && !g.met(&score(0.0499, 0.0, 0)));
    }
}
