//! The reference measures of one style: the f64 motion and everything measured on it.
//!
//! This is the one place where a style's measures are computed; the sweep (its reported
//! candidates), `sdmp-sweep eval`, `sdmp-sweep bench --validate` and the plot all come
//! here. For a style `s` and a [`RolloutSetup`] (start `y0`, goal `g`, `tau`, `dt`,
//! `steps`):
//!
//! ```text
//! q_k          = rollout::rollout(model, s)       k = 0..=steps, t_k = k dt     (f64 reference)
//! elbow_k, tip_k = Arm::fk(q_k)
//! measure      = Target::evaluate(t, elbow, tip)   ball: min_k |tip_k - c|; obstacle: clearance
//! limit margin = min_{k,d} min(q_kd - lo_d, hi_d - q_kd)                        (rad, < 0: violated)
//! naturalness  = |L^-1 (s - mu)|                   (crate::task::Naturalness)
//! goal error   = max_d |q_{steps,d} - g_d|          (the engines' `joint` objective)
//! hit velocity = J_pos(q_k*) qdot_k*                 ball: tip velocity at the closest sample k*
//! ```
//!
//! A style is **feasible** when its rollout stays finite and the limit margin is `>= 0`,
//! and — on an arm with an [`crate::arm::Execution`] — every given velocity,
//! acceleration, jerk and torque limit holds and no link comes closer than the margin to
//! another or to the obstacle ([`limits`]: `limits`, `self_distance`, `link_clearance`,
//! `binding`; an arm without one is measured as before, without those fields);
//! it **meets** the target when it is feasible and hits (`miss <= radius`, and the hit
//! velocity meets the ball's [`crate::task::HitVelocity`] when it has one) or clears
//! (`clearance >= margin`). A rollout that fails (non-finite state) gives a diverged
//! [`Measures`] with limit margin `-inf` and NaN task measures; in JSON every non-finite
//! number is written as `null`.

pub mod limits;

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::rollout::{self, Trajectory};
use crate::task::{Ball, HitVelocity, Naturalness, Target};
use crate::Result;

/// The f64 reference motion of one style: joint angles, elbow and tip.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The trajectory (positions, velocities, accelerations).
    pub trajectory: Trajectory,
    /// Elbow point per sample, m (base frame).
    pub elbow: Vec<[f64; 3]>,
    /// Tip point per sample, m (base frame).
    pub tip: Vec<[f64; 3]>,
}

impl Motion {
    /// The elbow and tip paths of `trajectory` on `arm` (one FK per sample; the arm has
    /// as many joints as the trajectory DoFs, else [`Arm::fk`] panics).
    pub fn of_trajectory(arm: &Arm, trajectory: Trajectory) -> Motion {
        let n = trajectory.len();
        let (mut elbow, mut tip) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            let p = arm.fk(trajectory.position(k));
            elbow.push(p.elbow);
            tip.push(p.tip);
        }
        Motion {
            trajectory,
            elbow,
            tip,
        }
    }

    /// The motion's joint-limit margin on `arm` ([`limit_margin`]).
    pub fn limit_margin(&self, arm: &Arm) -> f64 {
        let postures: Vec<&[f64]> = (0..self.trajectory.len())
            .map(|k| self.trajectory.position(k))
            .collect();
        limit_margin(arm.limits(), &postures)
    }
}

/// The f64 reference rollout of a constant `style` under `setup` (no arm).
pub fn trajectory(model: &Model, setup: &RolloutSetup, style: &[f64]) -> Result<Trajectory> {
    trajectory_with(model, setup, style, None)
}

/// [`trajectory`] with the situation's basis table (the same trajectory; see
/// [`rollout::rollout_with`]).
pub fn trajectory_with(
    model: &Model,
    setup: &RolloutSetup,
    style: &[f64],
    table: Option<&rollout::ReferenceBasis>,
) -> Result<Trajectory> {
    let spec = setup.spec(style);
    rollout::rollout_with(model, &spec, table)
}

/// Rolls `style` out on the f64 reference path and computes the elbow and tip.
pub fn motion(model: &Model, arm: &Arm, setup: &RolloutSetup, style: &[f64]) -> Result<Motion> {
    Ok(Motion::of_trajectory(arm, trajectory(model, setup, style)?))
}

/// Joint-limit margin of a motion: `min_{k,d} min(q_kd - lo_d, hi_d - q_kd)`
/// (`+inf` when no joint has a finite limit or the motion is empty).
pub fn limit_margin<Q: AsRef<[f64]>>(limits: &[(f64, f64)], postures: &[Q]) -> f64 {
    postures
        .iter()
        .map(|q| crate::arm::limit_margin(limits, q.as_ref()))
        .fold(f64::INFINITY, f64::min)
}

/// Where a hit at `time` sits on the segment `[k, k + 1]` of `tr`: its weight `w` in
/// `[0, 1]` (0 at the last sample, on an empty segment or at a non-finite time) and the
/// far sample `k1` (`k` itself when `w = 0`). Values at the hit are `a_k + w (a_k1 - a_k)`.
pub fn hit_segment(tr: &Trajectory, k: usize, time: f64) -> (f64, usize) {
    let w = if k + 1 < tr.len() && tr.t[k + 1] > tr.t[k] && time.is_finite() {
        ((time - tr.t[k]) / (tr.t[k + 1] - tr.t[k])).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (w, if w > 0.0 { k + 1 } else { k })
}

/// The tip velocity `J_pos(q) qdot` (m/s, base frame) of posture `q` moving at `qdot`.
pub fn tip_velocity(arm: &Arm, q: &[f64], qdot: &[f64]) -> [f64; 3] {
    let jp = arm.position_jacobian(q);
    let mut v = [0.0; 3];
    for (i, vi) in v.iter_mut().enumerate() {
        *vi = qdot.iter().enumerate().map(|(d, w)| jp[(i, d)] * w).sum();
    }
    v
}

/// Final goal error `max_d |q_{steps,d} - g_d|` of a trajectory (0 when it is empty).
pub fn goal_error(trajectory: &Trajectory, goal: &[f64]) -> f64 {
    if trajectory.is_empty() {
        return 0.0;
    }
    trajectory
        .position(trajectory.len() - 1)
        .iter()
        .zip(goal)
        .map(|(y, g)| (y - g).abs())
        .fold(0.0, f64::max)
}

/// Every measure of one style, from the f64 reference path. Non-finite values (a
/// clearance when nothing passes over the footprint, a limit margin of an arm with only
/// continuous joints) are written as `null` in JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Measures {
    /// Feasible and the task met.
    pub met: bool,
    /// Ball: miss distance <= radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hit: Option<bool>,
    /// Ball: smallest tip-to-centre distance, m.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub miss_distance: Option<f64>,
    /// Ball: time of the closest approach, s.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub miss_time: Option<f64>,
    /// Ball: the tip velocity at the closest sample, m/s (`J_pos(q) qdot` there).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hit_velocity: Option<[f64; 3]>,
    /// Ball: its norm, the tip speed at the closest sample, m/s.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub hit_speed: Option<f64>,
    /// Ball with a velocity or speed constraint: whether the hit velocity meets it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_met: Option<bool>,
    /// Ball: the hit time, s (`miss_time`; a strike's between samples).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hit_time: Option<Option<f64>>,
    /// Ball: the ball's centre at the hit time, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ball_at_hit: Option<Option<[f64; 3]>>,
    /// Ball: the racket (tip) velocity at the hit, m/s, base frame (a strike's the
    /// linear interpolation of the segment's two samples).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub racket_velocity: Option<Option<[f64; 3]>>,
    /// Ball: its norm, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub racket_speed: Option<Option<f64>>,
    /// Ball with a wanted velocity: `|v - v*|`, m/s (`null` otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_error: Option<Option<f64>>,
    /// Ball with a racket normal: the angle between the racket's normal at the hit and
    /// the wanted one, degrees (`null` otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_error_deg: Option<Option<f64>>,
    /// Ball with a racket normal: whether it is within the tolerance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_met: Option<bool>,
    /// Obstacle: clearance >= margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cleared: Option<bool>,
    /// Obstacle: lowest height above the box top while over the footprint, m (`null`:
    /// never over it).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub clearance: Option<f64>,
    /// Obstacle: time of that lowest point, s.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub clearance_time: Option<f64>,
    /// Smallest distance to a joint limit over the motion, rad (negative: violated).
    #[serde(serialize_with = "ser_finite")]
    pub limit_margin: f64,
    /// `limit_margin >= 0`, not diverged, and (on an arm with an execution) every limit
    /// of `limits` held, `self_distance` and `link_clearance` at least the margin.
    pub feasible: bool,
    /// Arm with an execution: per joint, the peaks of |q̇|, |q̈|, jerk and |τ| against
    /// the limits, with their times.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limits: Option<limits::LimitsTable>,
    /// Arm with a collision model: the smallest distance between two links, its time and
    /// the pair.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub self_distance: Option<limits::SelfDistance>,
    /// Obstacle on an arm with a collision model: the smallest distance of any link to
    /// the box, its time and the link.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_clearance: Option<limits::LinkClearance>,
    /// Arm with an execution, infeasible: the worst violated limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<limits::Violation>,
    /// Mahalanobis distance of the style to the demonstrations' styles.
    #[serde(serialize_with = "ser_finite")]
    pub naturalness: f64,
    /// The rollout produced a non-finite state.
    pub diverged: bool,
}

/// Serialises a non-finite `f64` as `null` (JSON has no inf or NaN).
pub fn ser_finite<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// [`ser_finite`] for an optional value (`None` is `null` too).
pub fn ser_opt_finite<S: serde::Serializer>(
    v: &Option<f64>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    match v {
        Some(x) if x.is_finite() => s.serialize_f64(*x),
        _ => s.serialize_none(),
    }
}

impl Measures {
    /// The task measure (miss distance or clearance).
    pub fn measure(&self) -> f64 {
        self.miss_distance.or(self.clearance).unwrap_or(f64::NAN)
    }

    /// The time of the task measure (closest approach or lowest point), if any.
    pub fn measure_time(&self) -> Option<f64> {
        self.miss_time.or(self.clearance_time)
    }

    /// Whether the task part is met (hit, with its velocity constraint if any, or
    /// cleared), feasibility aside.
    pub fn task_met(&self) -> bool {
        self.hit.or(self.cleared).unwrap_or(false)
            && self.velocity_met != Some(false)
            && self.normal_met != Some(false)
    }

    /// The measures of `motion` (`None`: its rollout failed) against `target`, for a style
    /// of naturalness `naturalness`.
    pub fn of_motion(
        motion: Option<&Motion>,
        arm: &Arm,
        target: &Target,
        naturalness: f64,
    ) -> Measures {
        let (outcome, limit_margin, diverged) = match motion {
            Some(m) => (
                Some(target.evaluate(&m.trajectory.t, &m.elbow, &m.tip)),
                m.limit_margin(arm),
                false,
            ),
            None => (None, f64::NEG_INFINITY, true),
        };
        let mut feasible = !diverged && limit_margin >= 0.0;
        let exec = limits::Executable::of(motion, arm, target, limit_margin, diverged);
        feasible &= exec.feasible;
        let (measure, time, task_met) = match outcome {
            Some(o) => (o.measure, o.time, o.met),
            None => (f64::NAN, f64::NAN, false),
        };
        let hit = match (target, motion, outcome) {
            (Target::Ball(b), Some(m), Some(o)) => Some(AtHit::of(b, arm, m, &o)),
            _ => None,
        };
        let hit_velocity = hit.as_ref().and_then(|h| h.velocity);
        let mut velocity_met = None;
        let mut normal_met = None;
        if let Target::Ball(b) = target {
            if let Some(c) = b.hit_velocity {
                velocity_met = Some(hit_velocity.is_some_and(|v| c.met(v)));
            }
            if let Some(r) = b.racket {
                let e = hit.as_ref().and_then(|h| h.normal).map(|n| r.error_deg(n));
                normal_met = Some(e.is_some_and(|e| e <= r.tolerance_deg));
            }
        }
        let met = feasible && task_met && velocity_met != Some(false) && normal_met != Some(false);
        let ball = matches!(target, Target::Ball(_));
        Measures {
            met,
            hit: ball.then_some(task_met),
            miss_distance: ball.then_some(measure),
            miss_time: ball.then_some(time),
            hit_velocity,
            hit_speed: hit_velocity.map(norm3),
            velocity_met,
            hit_time: ball.then_some(hit.as_ref().map(|_| time).filter(|t| t.is_finite())),
            ball_at_hit: ball.then(|| hit.as_ref().and_then(|h| h.ball)),
            racket_velocity: ball.then_some(hit_velocity),
            racket_speed: ball.then(|| hit_velocity.map(norm3)),
            velocity_error: ball.then(|| match (target, hit_velocity) {
                (
                    Target::Ball(Ball {
                        hit_velocity: Some(HitVelocity::Velocity { velocity, .. }),
                        ..
                    }),
                    Some(v),
                ) => Some(norm3(std::array::from_fn(|i| v[i] - velocity[i]))),
                _ => None,
            }),
            normal_error_deg: ball.then(|| match (target, &hit) {
                (Target::Ball(b), Some(h)) => b.racket.zip(h.normal).map(|(r, n)| r.error_deg(n)),
                _ => None,
            }),
            normal_met,
            cleared: (!ball).then_some(task_met),
            clearance: (!ball).then_some(measure),
            clearance_time: (!ball).then_some(time),
            limit_margin,
            feasible,
            limits: exec.table,
            self_distance: exec.self_distance,
            link_clearance: exec.link_clearance,
            binding: exec.binding,
            naturalness,
            diverged,
        }
    }

    /// How far the executable limits are broken: `binding.ratio - 1` (0 when none is, or
    /// the arm has no execution; `inf` for a diverged motion on such an arm). The rank's
    /// penalty for an infeasible candidate ([`crate::sweep::rank`]).
    pub fn execution_excess(&self) -> f64 {
        match &self.binding {
            Some(v) if v.quantity != "position" => (v.ratio - 1.0).max(0.0),
            _ => 0.0,
        }
    }
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// What the racket and the ball do at the hit of a ball target.
struct AtHit {
    /// The tip velocity, m/s (base frame).
    velocity: Option<[f64; 3]>,
    /// The racket's normal, `R_tip axis` (a strike with a racket condition only).
    normal: Option<[f64; 3]>,
    /// The ball's centre.
    ball: Option<[f64; 3]>,
}

impl AtHit {
    /// At the sample of the closest approach (a ball at rest), or between the two samples
    /// of its segment, linearly interpolated (a strike: the tip velocities `J_pos qdot`
    /// and the racket normals `R_tip axis` of the two samples).
    fn of(b: &Ball, arm: &Arm, m: &Motion, o: &crate::task::Outcome) -> AtHit {
        let Some(k) = o.index else {
            return AtHit {
                velocity: None,
                normal: None,
                ball: None,
            };
        };
        let tr = &m.trajectory;
        let dn = tr.dofs();
        let at = |k: usize| tip_velocity(arm, tr.position(k), &tr.velocities[k * dn..(k + 1) * dn]);
        if !b.is_strike() {
            return AtHit {
                velocity: Some(at(k)),
                normal: None,
                ball: Some(b.position),
            };
        }
        let (w, k1) = hit_segment(tr, k, o.time);
        let lerp = |a: [f64; 3], c: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| a[i] + w * (c[i] - a[i]))
        };
        let normal = b.racket.map(|r| {
            let n = |k: usize| racket_normal(arm, tr.position(k), r.axis);
            lerp(n(k), n(k1))
        });
        AtHit {
            velocity: Some(lerp(at(k), at(k1))),
            normal,
            ball: b.centre_at(o.time),
        }
    }
}

/// The racket's normal `R_tip(q) axis` (base frame) of the tip frame's `axis`.
pub fn racket_normal(arm: &Arm, q: &[f64], axis: [f64; 3]) -> [f64; 3] {
    let frames = arm.joint_frames(q);
    let r = &frames[frames.len() - 1].rot;
    std::array::from_fn(|i| (0..3).map(|j| r[i][j] * axis[j]).sum())
}

/// The measures of `style` and its motion (`None` when the rollout failed), on the f64
/// reference path.
pub fn reference(
    model: &Model,
    arm: &Arm,
    target: &Target,
    setup: &RolloutSetup,
    stats: &Naturalness,
    style: &[f64],
) -> (Measures, Option<Motion>) {
    reference_with(model, arm, target, setup, stats, style, None)
}

/// [`reference()`] with the situation's basis table (the same measures and motion; see
/// [`rollout::rollout_with`]).
pub fn reference_with(
    model: &Model,
    arm: &Arm,
    target: &Target,
    setup: &RolloutSetup,
    stats: &Naturalness,
    style: &[f64],
    table: Option<&rollout::ReferenceBasis>,
) -> (Measures, Option<Motion>) {
    let motion = trajectory_with(model, setup, style, table)
        .ok()
        .map(|t| Motion::of_trajectory(arm, t));
    let m = Measures::of_motion(motion.as_ref(), arm, target, stats.distance(style));
    (m, motion)
}

/// Every measure of `style` on the f64 reference path ([`reference()`] without the motion).
pub fn reference_measures(
    model: &Model,
    arm: &Arm,
    target: &Target,
    setup: &RolloutSetup,
    stats: &Naturalness,
    style: &[f64],
) -> Measures {
    reference(model, arm, target, setup, stats, style).0
}

/// Phase-normalised joint RMSE of two sampled motions (times, positions `[k][d]`):
/// `sqrt(mean over 200 phases u in [0, 1] and the joints of (q_a(u) - q_b(u))^2)`, each
/// motion read (linear interpolation) at the same fraction `u` of its own duration.
pub fn phase_rmse(ta: &[f64], qa: &[f64], tb: &[f64], qb: &[f64], dofs: usize) -> f64 {
    let at = |t: &[f64], q: &[f64], u: f64, d: usize| -> f64 {
        let tt = t[0] + u * (t[t.len() - 1] - t[0]);
        let i = t.partition_point(|s| *s <= tt).clamp(1, t.len() - 1);
        let w = ((tt - t[i - 1]) / (t[i] - t[i - 1])).clamp(0.0, 1.0);
        q[(i - 1) * dofs + d] * (1.0 - w) + q[i * dofs + d] * w
    };
    let n = 200;
    let mut ss = 0.0;
    for k in 0..n {
        let u = k as f64 / (n - 1) as f64;
        for d in 0..dofs {
            ss += (at(ta, qa, u, d) - at(tb, qb, u, d)).powi(2);
        }
    }
    (ss / (n * dofs) as f64).sqrt()
}
