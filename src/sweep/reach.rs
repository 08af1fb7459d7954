//! The up-front reachability bound: targets no motion of the arm can meet.
//!
//! With `p_0` the first joint's origin and `R = sum_{i>=1} |p_i| + |p_tip|` (the lengths
//! of the fixed translations after it), no tip is farther than `R` from `p_0` and no point
//! of the arm is higher than `p_0,z + R`. Unreachable are:
//!
//! * a ball with `|c - p_0| - R > radius`, or whose time window holds no sample; a
//!   flying ball whose track, at the motion's samples in its window, never comes within
//!   `R + radius` of `p_0` (a duration range is checked at its longest duration);
//! * an obstacle with `height + margin > p_0,z + R`, or one whose footprint the forearm is
//!   already over, too low, at the start or the goal posture (every motion starts at `y0`
//!   and ends at `g`).
//!
//! The sweep then runs a reduced search ([`super::UNREACHABLE_SAMPLES`] cover samples, no
//! refine; the ball still gets the Gauss-Newton polish, which finds the true closest
//! approach), so that the best style and its honest distance are still written.

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::task::{obstacle, Target};

/// The workspace bound `(p_0, R)` of an arm (see the module docs).
pub fn reach_bound(arm: &Arm) -> ([f64; 3], f64) {
    let fixed = &arm.zchain().fixed;
    let p0 = fixed[0].trans;
    let norm = |t: [f64; 3]| (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    let r = fixed[1..].iter().map(|f| norm(f.trans)).sum();
    (p0, r)
}

/// Why a target cannot be met by any motion of the arm, or `None`.
pub fn unreachable_reason(arm: &Arm, target: &Target, setup: &RolloutSetup) -> Option<String> {
    let (p0, r) = reach_bound(arm);
    match target {
        Target::Ball(b) if b.track.is_some() => {
            // the ball's nearest point to the first joint over the motion's samples
            let (k0, k1) = crate::engine::problem::ball_window(setup, b.window).ok()?;
            let d = (k0..=k1)
                .filter_map(|k| b.centre_at(k as f64 * setup.dt))
                .map(|c| {
                    ((c[0] - p0[0]).powi(2) + (c[1] - p0[1]).powi(2) + (c[2] - p0[2]).powi(2))
                        .sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            if d == f64::INFINITY {
                let end = setup.steps as f64 * setup.dt;
                return Some(format!(
                    "the ball's track has no position during the {end:.3} s motion (in its time window)"
                ));
            }
            if d - r > b.radius {
                return Some(format!(
                    "the flying ball comes no nearer than {d:.3} m to the first joint during the motion but the arm reaches at most {r:.3} m: every style misses by at least {:.3} m",
                    d - r
                ));
            }
            None
        }
        Target::Ball(b) => {
            let c = b.position;
            let d =
                ((c[0] - p0[0]).powi(2) + (c[1] - p0[1]).powi(2) + (c[2] - p0[2]).powi(2)).sqrt();
            if d - r > b.radius {
                return Some(format!(
                    "the ball is {d:.3} m from the first joint but the arm reaches at most {r:.3} m: every style misses by at least {:.3} m",
                    d - r
                ));
            }
            if let Some((t0, t1)) = b.window {
                let end = setup.steps as f64 * setup.dt;
                if t1 < 0.0
                    || t0 > end
                    || (t1 - t0 < setup.dt && ((t0 / setup.dt).ceil() > (t1 / setup.dt).floor()))
                {
                    return Some(format!(
                        "the time window [{t0}, {t1}] s holds no sample of the {end:.3} s motion"
                    ));
                }
            }
            None
        }
        Target::Obstacle(o) => {
            // Every motion starts at y0 and ends at the goal: a forearm already over the
            // footprint and too low there can never clear.
            for (name, q) in [("start", &setup.y0), ("goal", &setup.goal)] {
                let p = arm.fk(q);
                if let Some(c) = obstacle::sample_clearance(o, p.elbow, p.tip) {
                    if c < o.margin {
                        return Some(format!(
                            "the forearm is over the footprint at the {name} posture with clearance {c:.3} m < margin {:.3} m: no motion clears",
                            o.margin
                        ));
                    }
                }
            }
            let top = p0[2] + r;
            if o.height + o.margin > top {
                return Some(format!(
                    "the obstacle top plus margin ({:.3} m) is above the highest point the arm can reach ({top:.3} m): no path over it clears (only motions that never pass over the footprint can)",
                    o.height + o.margin
                ));
            }
            None
        }
    }
}
