//! The ball (via-point) target: miss distance `min_k |tip_k - c|` over the samples whose
//! time lies in the window `[t0, t1]` (all samples without a window), its time, and
//! hit when `miss <= radius`. Ties go to the first sample; no counted sample gives
//! `+inf` with time NaN.
//!
//! Optionally the racket (tip) velocity at the moment of closest approach is constrained
//! ([`HitVelocity`]): with `v = J_pos(q_k*) qdot_k*` the tip velocity at the closest
//! sample `k*` (from the f64 rollout's joint velocities),
//!
//! ```text
//! velocity v* with tolerance e : |v - v*| <= e          (m/s)
//! speed [a, b]                 : a <= |v| <= b          (m/s)
//! ```
//!
//! [`HitVelocity::violations`] writes both as constraints `g_i(v) <= 0`, the form the
//! polish linearises ([`crate::sweep::polish`]).
//!
//! A **strike** ([`Ball::is_strike`]: a flying ball, or one that asks for the racket's
//! face, [`RacketNormal`]) is measured by [`strike`] instead: the closest approach at the
//! same time between samples ([`crate::task::track`]).

use super::track::{Approach, BallTrack, Ballistic};

/// A ball of radius `radius` (m): at rest at `position` (m, base frame), or flying along
/// `track` (a **strike**, see [`Ball::is_strike`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Ball {
    /// Centre of a ball at rest, metres. For a flying ball (`track` set) the ball's
    /// position at the start of its track (ballistic: at `t0`; predicted: the first
    /// sample), kept for labels only: every measure follows the track.
    pub position: [f64; 3],
    /// Radius, metres (> 0): the hit tolerance.
    pub radius: f64,
    /// Optional time window `(t0, t1)`, seconds, `t0 <= t1`, inclusive.
    pub window: Option<(f64, f64)>,
    /// Optional constraint on the tip velocity at the closest sample.
    pub hit_velocity: Option<HitVelocity>,
    /// The ball's flight on the motion's clock; `None`: at rest at `position`.
    pub track: Option<BallTrack>,
    /// Optional constraint on the racket's face at the hit.
    pub racket: Option<RacketNormal>,
}

/// The racket's face at the hit: the tip frame's axis `axis` (a unit vector of the tip
/// link's own frame, default `z`) turned into the base frame, `n = R_tip axis`, must be
/// within `tolerance_deg` of the wanted `normal`: `acos(n . normal) <= tolerance_deg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RacketNormal {
    /// The wanted normal, a unit vector in the base frame.
    pub normal: [f64; 3],
    /// The axis of the tip frame that is the racket's normal, a unit vector.
    pub axis: [f64; 3],
    /// The allowed angle, degrees (> 0).
    pub tolerance_deg: f64,
}

/// The racket axis when a target does not give one: the tip frame's `z`.
pub const DEFAULT_RACKET_AXIS: [f64; 3] = [0.0, 0.0, 1.0];

impl RacketNormal {
    /// The angle between the racket's normal `n` (base frame, any length > 0) and the
    /// wanted one, degrees (`NaN` for a zero or non-finite `n`).
    pub fn error_deg(&self, n: [f64; 3]) -> f64 {
        let len = norm(n);
        if !(len > 0.0 && len.is_finite()) {
            return f64::NAN;
        }
        let c = (n[0] * self.normal[0] + n[1] * self.normal[1] + n[2] * self.normal[2]) / len;
        c.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// The constraint value `g(n) = error - (tolerance - safety)` (degrees), met when
    /// `<= 0`; a NaN error counts as 180 degrees.
    pub fn violation(&self, n: [f64; 3], safety: f64) -> f64 {
        let e = self.error_deg(n);
        let e = if e.is_nan() { 180.0 } else { e };
        e - (self.tolerance_deg - safety)
    }

    /// The margin the polish keeps in hand, degrees (10 % of the tolerance).
    pub fn safety(&self) -> f64 {
        0.1 * self.tolerance_deg
    }
}

impl Ball {
    /// A ball at rest at `position` with `radius` and nothing else asked.
    pub fn at(position: [f64; 3], radius: f64) -> Ball {
        Ball {
            position,
            radius,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        }
    }

    /// A ball flying along `track` with `radius` and nothing else asked; its label
    /// `position` is where the track starts (ballistic: at `t0`; predicted: the first
    /// sample).
    pub fn flying(track: BallTrack, radius: f64) -> Ball {
        let position = match &track {
            BallTrack::Ballistic(b) => b.position,
            BallTrack::Spline(s) => {
                let first = s.samples()[0];
                [first[1], first[2], first[3]]
            }
        };
        Ball {
            track: Some(track),
            ..Ball::at(position, radius)
        }
    }

    /// Whether this ball is a **strike**: it flies (`track`) or asks for the racket's
    /// face (`racket`). A strike's miss is measured between samples at the same time
    /// ([`crate::task::track::closest_approach`]); a plain ball at rest keeps the
    /// sample miss of [`miss`].
    pub fn is_strike(&self) -> bool {
        self.track.is_some() || self.racket.is_some()
    }

    /// The ball's track: its own (borrowed), or the resting track at `position` for a
    /// ball at rest.
    pub fn flight(&self) -> std::borrow::Cow<'_, BallTrack> {
        match &self.track {
            Some(t) => std::borrow::Cow::Borrowed(t),
            None => std::borrow::Cow::Owned(BallTrack::Ballistic(Ballistic {
                t0: 0.0,
                position: self.position,
                velocity: [0.0; 3],
                gravity: [0.0; 3],
            })),
        }
    }

    /// The ball's centre at time `t` (`None`: outside a predicted track's span).
    pub fn centre_at(&self, t: f64) -> Option<[f64; 3]> {
        match &self.track {
            Some(tr) => tr.position(t),
            None => Some(self.position),
        }
    }
}

/// A constraint on the tip (racket) velocity at the moment of closest approach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HitVelocity {
    /// `|v - velocity| <= tolerance` (m/s, base frame; tolerance > 0).
    Velocity {
        /// The wanted tip velocity, m/s.
        velocity: [f64; 3],
        /// Allowed distance from it, m/s (> 0).
        tolerance: f64,
    },
    /// `min <= |v| <= max` (m/s, `0 <= min <= max`).
    Speed {
        /// Lowest speed, m/s.
        min: f64,
        /// Highest speed, m/s.
        max: f64,
    },
}

impl HitVelocity {
    /// The constraint values `g_i(v)` (m/s), each met when `<= 0`; `safety` (m/s) is
    /// kept in hand (each bound tightened by it). One value for a velocity, two (lower,
    /// upper) for a speed.
    pub fn violations(&self, v: [f64; 3], safety: f64) -> Vec<f64> {
        match *self {
            HitVelocity::Velocity {
                velocity,
                tolerance,
            } => vec![norm(sub(v, velocity)) - (tolerance - safety)],
            HitVelocity::Speed { min, max } => {
                let sp = norm(v);
                vec![(min + safety) - sp, sp - (max - safety)]
            }
        }
    }

    /// Whether `v` meets the constraint (no safety).
    pub fn met(&self, v: [f64; 3]) -> bool {
        self.violations(v, 0.0).iter().all(|g| *g <= 0.0)
    }

    /// The safety margin the polish keeps in hand (m/s): 10 % of the tolerance for a
    /// velocity, 10 % of the half-width of the interval for a speed.
    pub fn safety(&self) -> f64 {
        match *self {
            HitVelocity::Velocity { tolerance, .. } => 0.1 * tolerance,
            HitVelocity::Speed { min, max } => 0.05 * (max - min),
        }
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The result of [`miss`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Miss {
    /// Smallest tip-to-centre distance, metres.
    pub distance: f64,
    /// Time of that sample (NaN when none counted).
    pub time: f64,
    /// Its index.
    pub index: Option<usize>,
}

/// Miss distance of the tip trajectory `tip` sampled at `times` (same length).
pub fn miss(ball: &Ball, times: &[f64], tip: &[[f64; 3]]) -> Miss {
    let c = ball.position;
    let mut best = Miss {
        distance: f64::INFINITY,
        time: f64::NAN,
        index: None,
    };
    let mut best_sq = f64::INFINITY;
    for (k, (&t, p)) in times.iter().zip(tip).enumerate() {
        if let Some((t0, t1)) = ball.window {
            if t < t0 || t > t1 {
                continue;
            }
        }
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if sq < best_sq || (best.index.is_none() && sq.is_nan()) {
            best_sq = sq;
            best = Miss {
                distance: sq.sqrt(),
                time: t,
                index: Some(k),
            };
        }
    }
    best
}

/// The closest approach of a strike ([`Ball::is_strike`]) at the same time
/// ([`super::track::closest_approach_at`]) over the samples whose time lies in the
/// window (all without one).
pub fn strike(ball: &Ball, times: &[f64], tip: &[[f64; 3]]) -> Approach {
    let n = times.len().min(tip.len());
    let (k0, k1) = match ball.window {
        None => (0, n.saturating_sub(1)),
        Some((t0, t1)) => {
            let k0 = times[..n].partition_point(|&t| t < t0);
            let k1 = times[..n].partition_point(|&t| t <= t1);
            if k1 == 0 || k0 >= k1 {
                return Approach::NONE;
            }
            (k0, k1 - 1)
        }
    };
    if n == 0 {
        return Approach::NONE;
    }
    super::track::closest_approach_at(&ball.flight(), &times[..n], &tip[..n], (k0, k1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_past_a_ball() {
        // Tip moves along x at y = 0.1 through x = -1..1; ball at the origin.
        let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
        let tip: Vec<[f64; 3]> = times.iter().map(|t| [t - 1.0, 0.1, 0.0]).collect();
        let b = Ball {
            position: [0.0; 3],
            radius: 0.05,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        };
        let m = miss(&b, &times, &tip);
        assert!((m.distance - 0.1).abs() < 1e-12);
        assert_eq!(m.index, Some(100));
        assert!((m.time - 1.0).abs() < 1e-12);
        let w = Ball {
            window: Some((1.5, 2.0)),
            ..b.clone()
        };
        let m = miss(&w, &times, &tip);
        assert!(
            (m.distance - (0.5f64 * 0.5 + 0.01).sqrt()).abs() < 1e-12,
            "{m:?}"
        );
        let none = Ball {
            window: Some((5.0, 6.0)),
            ..b
        };
        assert_eq!(miss(&none, &times, &tip).distance, f64::INFINITY);
    }

    #[test]
    fn velocity_and_speed_constraints() {
        let v = HitVelocity::Velocity {
            velocity: [1.0, 0.0, 0.0],
            tolerance: 0.5,
        };
        assert!(v.met([1.3, 0.3, 0.0]));
        assert!(!v.met([1.0, 0.6, 0.0]));
        assert!((v.violations([1.0, 0.6, 0.0], 0.05)[0] - 0.15).abs() < 1e-12);
        let s = HitVelocity::Speed { min: 1.0, max: 2.0 };
        assert!(s.met([0.0, 1.5, 0.0]) && !s.met([0.0, 0.5, 0.0]) && !s.met([3.0, 0.0, 0.0]));
        let g = s.violations([0.0, 0.0, 1.5], 0.1);
        assert!((g[0] + 0.4).abs() < 1e-12 && (g[1] + 0.4).abs() < 1e-12);
    }
}
