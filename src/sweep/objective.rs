//! The sweep's objective: one scalar cost per scored style, lower is better.
//!
//! Inputs per style: the engine's [`Score`] (task measure, joint-limit margin `m_q`,
//! divergence flag) and the naturalness `n(s)` (Mahalanobis distance to the
//! demonstrations' styles, [`crate::task::Naturalness`]).
//!
//! ```text
//! diverged or non-finite measure           : cost = +inf
//! ball     (miss distance d, metres)       : cost = d + W_LIMIT max(0, -m_q) + W_NAT n(s)
//!                                            + W_NORMAL max(0, angle(n, n*) - tol)     (a strike with a racket normal)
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
//! (`d <= radius`) or clears (`c >= m`). A strike's engine score keeps the racket normal
//! `n` at the hit, so its angle to the wanted `n*` beyond the tolerance `tol` (degrees) is
//! part of the cost (`W_NORMAL = 5e-3 m` per degree). The engines do not score a ball's
//! velocity or speed constraint ([`crate::task::HitVelocity`]): it is not part of this cost;
//! it enters in the polish ([`super::natural_hit`]) and the f64 verdict
//! ([`crate::measure`]).

use crate::engine::Score;
use crate::task::Target;

/// Weight of a joint-limit violation, cost units (metres) per radian.
pub const W_LIMIT: f64 = 10.0;
/// Weight of naturalness in the ball cost, metres per Mahalanobis unit.
pub const W_NAT: f64 = 1e-4;
/// Offset of every failing obstacle cost.
pub const FAIL: f64 = 1e3;
/// Weight of missing clearance, per metre.
pub const W_CLEAR: f64 = 1e3;
/// Weight of a violated hit-velocity constraint in the ranking of failing ball styles,
/// metres per m/s (the f32 engines' cost scores the miss only; see [`super::rank`]).
pub const W_VELOCITY: f64 = 0.1;
/// Weight of a strike's racket normal beyond its tolerance, metres per degree (10
/// degrees too far cost as much as missing the ball by 5 cm).
pub const W_NORMAL: f64 = 5e-3;
/// Clearance kept in hand above the margin while searching, metres.
pub const SAFETY: f64 = 1e-4;

/// The cost of one scored style with naturalness `nat` against `target` (see the module
/// docs).
pub fn cost(target: &Target, score: &Score, nat: f64) -> f64 {
    let m = score.measure as f64;
    if score.diverged() || m.is_nan() {
        return f64::INFINITY;
    }
    let lim = (-(score.limit_margin as f64)).max(0.0);
    match target {
        Target::Ball(b) => {
            if !m.is_finite() {
                return f64::INFINITY;
            }
            m + W_LIMIT * lim + W_NAT * nat + W_NORMAL * normal_excess(b, score)
        }
        Target::Obstacle(o) => {
            let margin = o.margin;
            if m >= margin + SAFETY && lim == 0.0 {
                nat
            } else {
                FAIL + W_CLEAR * (margin + SAFETY - m).max(0.0) + W_LIMIT * lim
            }
        }
    }
}

/// Whether a measure (miss distance or clearance) meets the task part of `target`.
pub fn task_met(target: &Target, measure: f64) -> bool {
    match target {
        Target::Ball(b) => measure <= b.radius,
        Target::Obstacle(o) => measure >= o.margin,
    }
}

/// Whether a scored style meets `target`: feasible and task met (a strike's racket
/// normal within its tolerance, when the engine kept one).
pub fn met(target: &Target, score: &Score) -> bool {
    let normal_ok = match target {
        Target::Ball(b) => normal_excess(b, score) == 0.0,
        Target::Obstacle(_) => true,
    };
    !score.diverged()
        && score.limit_margin >= 0.0
        && task_met(target, score.measure as f64)
        && normal_ok
}

/// Degrees by which the engine's racket normal at the hit ([`Score::axis`]) lies beyond
/// the ball's tolerance; 0 without a racket condition or without an axis (all zero).
pub fn normal_excess(ball: &crate::task::Ball, score: &Score) -> f64 {
    let Some(r) = ball.racket else {
        return 0.0;
    };
    let n = score.axis.map(f64::from);
    if n == [0.0; 3] {
        return 0.0;
    }
    let e = r.error_deg(n);
    if e.is_nan() {
        return 180.0;
    }
    (e - r.tolerance_deg).max(0.0)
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
            axis: [0.0; 3],
            pad: 0,
        }
    }

    fn ball(radius: f64) -> Target {
        Target::Ball(crate::task::Ball {
            position: [0.0; 3],
            radius,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        })
    }

    fn obstacle(margin: f64) -> Target {
        Target::Obstacle(crate::task::Obstacle {
            height: 0.0,
            floor: -1.0,
            footprint_min: [0.0; 2],
            footprint_max: [1.0; 2],
            margin,
        })
    }

    #[test]
    fn ball_cost_orders_misses_limits_and_naturalness() {
        let g = &ball(0.02);
        let near = cost(g, &score(0.01, 0.1, 0), 1.0);
        let far = cost(g, &score(0.05, 0.1, 0), 1.0);
        assert!(near < far);
        // Naturalness only breaks ties: 1 unit = 0.1 mm.
        assert!((cost(g, &score(0.01, 0.1, 0), 2.0) - near - 1e-4).abs() < 1e-9);
        // A limit violation of 0.01 rad costs 0.1 m.
        let viol = cost(g, &score(0.01, -0.01, 0), 1.0);
        assert!((viol - near - 0.1).abs() < 1e-6);
        assert_eq!(cost(g, &score(0.0, 0.1, 1), 0.0), f64::INFINITY);
        assert_eq!(cost(g, &score(f32::NAN, 0.1, 0), 0.0), f64::INFINITY);
        assert!(met(g, &score(0.015, 0.0, 0)));
        assert!(!met(g, &score(0.015, -1e-3, 0)));
        assert!(!met(g, &score(0.025, 0.1, 0)));
    }

    #[test]
    fn obstacle_cost_puts_every_clearing_style_first() {
        let g = &obstacle(0.05);
        let clear_unnatural = cost(g, &score(0.2, 0.1, 0), 50.0);
        let clear_natural = cost(g, &score(0.06, 0.1, 0), 1.0);
        let almost = cost(g, &score(0.049, 0.1, 0), 0.0);
        let deep = cost(g, &score(-0.1, 0.1, 0), 0.0);
        assert!(clear_natural < clear_unnatural && clear_unnatural < almost && almost < deep);
        // Never over the footprint counts as cleared.
        assert_eq!(cost(g, &score(f32::INFINITY, 0.1, 0), 3.0), 3.0);
        // Clearing but violating a limit fails.
        assert!(cost(g, &score(0.2, -0.01, 0), 1.0) >= FAIL);
        assert!(met(g, &score(0.05, 0.0, 0)) && !met(g, &score(0.0499, 0.0, 0)));
    }
}
