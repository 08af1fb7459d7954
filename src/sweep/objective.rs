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
use crate::task::Target;
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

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

/// Whitening of style space by the demonstrations' style distribution, the same
/// statistics as [`crate::task::Naturalness`]: mean `mu`, covariance
/// `Sigma + lambda I` (denominator `M - 1`, `lambda = 1e-6 trace(Sigma)/J + 1e-12`),
/// factored `L L^T`. Then `u = L^-1 (s - mu)`, the naturalness is `|u|`, and
/// `s = mu + L u` maps back.
#[derive(Debug, Clone)]
pub struct Whitener {
    mean: Vec<f64>,
    /// Lower Cholesky factor, row-major J x J.
    l: Vec<f64>,
}

impl Whitener {
    /// From the demonstrations' styles (rows of S).
    pub fn from_styles<S: AsRef<[f64]>>(styles: &[S]) -> Result<Whitener> {
        let m = styles.len();
        if m == 0 {
            return Err(Error::invalid(
                "styles",
                "need at least one demonstration style",
            ));
        }
        let j = styles[0].as_ref().len();
        let mut mean = DVector::zeros(j);
        for s in styles {
            let s = s.as_ref();
            if s.len() != j {
                return Err(Error::Dimension {
                    what: "demonstration style".into(),
                    expected: j,
                    got: s.len(),
                });
            }
            mean += DVector::from_column_slice(s);
        }
        mean /= m as f64;
        let mut cov = DMatrix::zeros(j, j);
        for s in styles {
            let d = DVector::from_column_slice(s.as_ref()) - &mean;
            cov += &d * d.transpose();
        }
        cov /= (m.max(2) - 1) as f64;
        let lambda = 1e-6 * cov.trace() / j as f64 + 1e-12;
        for i in 0..j {
            cov[(i, i)] += lambda;
        }
        let ch = cov.cholesky().ok_or_else(|| Error::Numerical {
            what: "style whitening".into(),
            message: "style covariance is not positive definite".into(),
        })?;
        let lm = ch.l();
        let mut l = vec![0.0; j * j];
        for r in 0..j {
            for c in 0..=r {
                l[r * j + c] = lm[(r, c)];
            }
        }
        Ok(Whitener {
            mean: mean.as_slice().to_vec(),
            l,
        })
    }

    /// Style dimension J.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The demonstrations' mean style (the most natural style, `u = 0`).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// `u = L^-1 (s - mu)` (forward substitution), written into `u`.
    pub fn whiten(&self, s: &[f64], u: &mut [f64]) {
        let j = self.dim();
        for r in 0..j {
            let mut acc = s[r] - self.mean[r];
            for c in 0..r {
                acc -= self.l[r * j + c] * u[c];
            }
            u[r] = acc / self.l[r * j + r];
        }
    }

    /// `s = mu + L u`, written into `s`.
    pub fn color(&self, u: &[f64], s: &mut [f64]) {
        let j = self.dim();
        for r in 0..j {
            let mut acc = self.mean[r];
            for c in 0..=r {
                acc += self.l[r * j + c] * u[c];
            }
            s[r] = acc;
        }
    }

    /// Naturalness `|L^-1 (s - mu)|` of a style (f32 input, as the engines see it).
    /// No allocation for `J <= 16`.
    pub fn naturalness_f32(&self, s: &[f32]) -> f64 {
        let mut s64 = [0.0f64; 16];
        let mut u = [0.0f64; 16];
        let j = self.dim();
        if j > 16 {
            let s: Vec<f64> = s.iter().map(|&x| x as f64).collect();
            return self.naturalness(&s);
        }
        for (a, b) in s64.iter_mut().zip(s) {
            *a = *b as f64;
        }
        self.whiten(&s64[..j], &mut u[..j]);
        u[..j].iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// Naturalness of an f64 style.
    pub fn naturalness(&self, s: &[f64]) -> f64 {
        let mut u = vec![0.0; self.dim()];
        self.whiten(s, &mut u);
        u.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::Naturalness;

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
