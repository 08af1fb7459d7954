//! One style's step-over motion on the leg, every sample: the f64 reference rollout
//! ([`crate::rhythmic::rollout()`] of [`StepClock::spec`]) in the arm's joint order, its
//! forward kinematics, the swing samples and the clearance over the measured samples
//! (`t >= P`, [`super::affine`]). The sweep's answer is measured by it, and a page
//! ([`crate::report::view`]) re-derives the motion it draws by it, so the two cannot
//! drift apart.
//!
//! ```text
//! q_k            = rollout(s)_k, columns in the arm's order
//! swing_k        = k >= first  and  (x_toe,k+1 - x_toe,k-1) / (t_k+1 - t_k-1) > swing_speed
//! clearance      = step_over::measure over samples first.. (index into every sample)
//! ```
//!
//! The swing flags are those [`step_over::clearance`] computes on the measured samples
//! (its one-sided differences at their first sample included), placed at their indices in
//! the whole motion; the unmeasured first cycle has none.

use super::clock::{first_measured, StepClock};
use crate::arm::Arm;
use crate::measure::Motion;
use crate::rhythmic::{self, RhythmicModel};
use crate::rollout::reordered;
use crate::rollout::Trajectory;
use crate::task::step_over::{self, Leg, StepClearance, StepOver};
use crate::Result;

/// A style's step-over motion (module docs).
#[derive(Debug, Clone)]
pub struct StepMotion {
    /// Every sample, joints in the arm's order, with the knee (`elbow`) and toe (`tip`)
    /// paths.
    pub motion: Motion,
    /// The heel per sample, m (base frame).
    pub heel: Vec<[f64; 3]>,
    /// The first measured sample (`t >= P`).
    pub first: usize,
    /// Whether each sample is measured as a swing.
    pub swing: Vec<bool>,
    /// The clearance over the measured samples; its `index` counts from sample 0.
    pub clearance: StepClearance,
    /// The period, s.
    pub period: f64,
    /// The cycles rolled out.
    pub cycles: f64,
}

/// Rolls `style` out on `clock` and measures it against `target` on the leg `arm`
/// (the model's DoFs drive the arm's joints by name).
pub fn step_motion(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    clock: &StepClock,
    style: &[f64],
) -> Result<StepMotion> {
    let rolled = rhythmic::rollout(model, &clock.spec(model, style))?;
    measure_rolled(model, arm, target, clock, &rolled.trajectory)
}

/// [`step_motion`] of a motion already rolled out on `clock` (the model's DoF order).
pub fn measure_rolled(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    clock: &StepClock,
    rolled: &Trajectory,
) -> Result<StepMotion> {
    let leg = Leg::from_arm(arm)?;
    let traj = match arm.joint_order(&model.dof_names)? {
        Some(_) => reordered(rolled, arm.joint_names())?,
        None => rolled.clone(),
    };
    let first = first_measured(&traj.t, clock)?;
    let n = traj.len();
    let q: Vec<Vec<f64>> = (first..n).map(|k| traj.position(k).to_vec()).collect();
    let mut clearance = step_over::measure(target, &leg, arm, &traj.t[first..], &q)?;
    clearance.index = clearance.index.map(|k| k + first);
    let points: Vec<_> = (0..n).map(|k| leg.points(arm, traj.position(k))).collect();
    let toe_x: Vec<f64> = points[first..].iter().map(|p| p.toe[0]).collect();
    let mut swing = vec![false; first];
    swing.extend(step_over::swing(
        &traj.t[first..],
        &toe_x,
        target.swing_speed,
    ));
    let heel = points.iter().map(|p| p.heel).collect();
    Ok(StepMotion {
        motion: Motion::of_trajectory(arm, traj),
        heel,
        first,
        swing,
        clearance,
        period: clock.period,
        cycles: clock.cycles,
    })
}
