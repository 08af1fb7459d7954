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
//! A style is **feasible** when its rollout stays finite and the limit margin is `>= 0`;
//! it **meets** the target when it is feasible and hits (`miss <= radius`, and the hit
//! velocity meets the ball's [`crate::task::HitVelocity`] when it has one) or clears
//! (`clearance >= margin`). A rollout that fails (non-finite state) gives a diverged
//! [`Measures`] with limit margin `-inf` and NaN task measures; in JSON every non-finite
//! number is written as `null`.

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::rollout::{self, Trajectory};
use crate::task::{Naturalness, Target};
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
    /// `limit_margin >= 0` and not diverged.
    pub feasible: bool,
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
        self.hit.or(self.cleared).unwrap_or(false) && self.velocity_met != Some(false)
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
        let feasible = !diverged && limit_margin >= 0.0;
        let (measure, time, task_met) = match outcome {
            Some(o) => (o.measure, o.time, o.met),
            None => (f64::NAN, f64::NAN, false),
        };
        let (mut hit_velocity, mut velocity_met) = (None, None);
        if let (Target::Ball(b), Some(m), Some(k)) = (target, motion, outcome.and_then(|o| o.index))
        {
            let tr = &m.trajectory;
            let dn = tr.dofs();
            let v = tip_velocity(arm, tr.position(k), &tr.velocities[k * dn..(k + 1) * dn]);
            hit_velocity = Some(v);
            velocity_met = b.hit_velocity.map(|c| c.met(v));
        }
        if let Target::Ball(b) = target {
            if b.hit_velocity.is_some() && velocity_met.is_none() {
                velocity_met = Some(false);
            }
        }
        let met = feasible && task_met && velocity_met != Some(false);
        let ball = matches!(target, Target::Ball(_));
        Measures {
            met,
            hit: ball.then_some(task_met),
            miss_distance: ball.then_some(measure),
            miss_time: ball.then_some(time),
            hit_velocity,
            hit_speed: hit_velocity.map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()),
            velocity_met,
            cleared: (!ball).then_some(task_met),
            clearance: (!ball).then_some(measure),
            clearance_time: (!ball).then_some(time),
            limit_margin,
            feasible,
            naturalness,
            diverged,
        }
    }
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
