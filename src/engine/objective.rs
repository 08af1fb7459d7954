//! What a rollout is scored against, in the engines' flat form: [`Objective`] (`joint`,
//! a ball via-point [`BallSpec`], or a box [`ObstacleSpec`]), made from the user-facing
//! [`crate::task::Target`] by `From<&Target>`. The measures themselves are defined in
//! ARCHITECTURE.md, "Scores":
//!
//! ```text
//! joint:    measure = max_d |y_d(T) - g_d|
//! ball:     measure = min_k |tip_k - position|            (over the time window, if any)
//! strike:   measure = min over segments of |lerp(tip) - lerp(ball)|   (same time; see
//!           crate::task::track), plus the racket axis R_tip axis at the hit
//! obstacle: measure = min_k lowest height above `top` of the forearm over the footprint
//! ```

use crate::task::Target;

/// A ball via-point in task space (the tip must pass within `radius` of `position`).
#[derive(Debug, Clone, PartialEq)]
pub struct BallSpec {
    /// Centre, m, in the arm's base frame (a ball at rest).
    pub position: [f64; 3],
    /// Hit radius, m.
    pub radius: f64,
    /// Optional time window `[t0, t1]`, s: only samples with `t0 <= t_k <= t1` count.
    pub window: Option<(f64, f64)>,
    /// A strike ([`crate::task::Ball::is_strike`]): the ball's track (a ball at rest
    /// with a racket condition gets its resting track) and the tip frame's racket axis.
    /// The engines then score the segment miss at the same time and keep the racket's
    /// normal at the hit (ARCHITECTURE.md, "Scores").
    pub strike: Option<StrikeSpec>,
}

/// The moving part of a strike: where the ball is, and which tip-frame axis is the
/// racket's normal.
#[derive(Debug, Clone, PartialEq)]
pub struct StrikeSpec {
    /// The ball's track on the motion's clock.
    pub track: std::sync::Arc<crate::task::track::BallTrack>,
    /// The racket's normal in the tip link's frame (unit; `z` when not asked).
    pub axis: [f64; 3],
}

/// A box obstacle: footprint `[x_lo, x_hi] x [y_lo, y_hi]`, top at height `top`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleSpec {
    /// Footprint extent in x, m (`x.0 < x.1`).
    pub x: (f64, f64),
    /// Footprint extent in y, m (`y.0 < y.1`).
    pub y: (f64, f64),
    /// Height of the top face, m.
    pub top: f64,
    /// Required clearance, m.
    pub margin: f64,
}

/// What a rollout is scored against (ARCHITECTURE.md, "Scores").
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Final goal error in joint space, `max_d |y_d(T) - g_d|` (no arm needed).
    Joint,
    /// Miss distance of the tip to a ball.
    Ball(BallSpec),
    /// Clearance of the forearm and tip over a box.
    Obstacle(ObstacleSpec),
}

impl Objective {
    /// Shader code of the objective: 0 joint, 1 ball at rest, 2 obstacle, 3 strike.
    pub fn code(&self) -> u32 {
        match self {
            Objective::Joint => 0,
            Objective::Ball(b) if b.strike.is_some() => 3,
            Objective::Ball(_) => 1,
            Objective::Obstacle(_) => 2,
        }
    }

    /// Short name: `joint`, `ball` or `obstacle`.
    pub fn name(&self) -> &'static str {
        match self {
            Objective::Joint => "joint",
            Objective::Ball(_) => "ball",
            Objective::Obstacle(_) => "obstacle",
        }
    }
}

impl From<&Target> for Objective {
    /// The engine's flat form of a user-facing target (the obstacle's floor is not
    /// scored, so it is dropped).
    fn from(target: &Target) -> Objective {
        match target {
            Target::Ball(b) => Objective::Ball(BallSpec {
                position: b.position,
                radius: b.radius,
                window: b.window,
                strike: b.is_strike().then(|| StrikeSpec {
                    track: std::sync::Arc::new(b.flight().into_owned()),
                    axis: b
                        .racket
                        .map_or(crate::task::ball::DEFAULT_RACKET_AXIS, |r| r.axis),
                }),
            }),
            Target::Obstacle(o) => Objective::Obstacle(ObstacleSpec {
                x: (o.footprint_min[0], o.footprint_max[0]),
                y: (o.footprint_min[1], o.footprint_max[1]),
                top: o.height,
                margin: o.margin,
            }),
        }
    }
}
