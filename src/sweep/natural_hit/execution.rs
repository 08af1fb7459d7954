//! The execution rows of the most natural hit: when the arm carries an [`Execution`]
//! (joint velocity / acceleration / jerk / effort limits, a distance model), the search
//! also keeps the style executable. Each is a constraint row `g <= 0` of the problem's
//! evaluation ([`super::problem::Eval::g`]), computed on the f64 reference rollout of the
//! style exactly as the measures compute the limits table ([`measure::limits::table`],
//! [`measure::limits::self_distance`]):
//!
//! ```text
//! velocity      g = max_{k,d} (|qd_kd| - vmax_d) / vmax_d        (joints with a velocity limit)
//! acceleration  g = max_{k,d} (|qdd_kd| - amax_d) / amax_d
//! jerk          g = max_{k,d} (|jerk_kd| - jmax_d) / jmax_d
//! torque        g = max_{k,d} (|tau_kd| - effort_d) / effort_d     (with a torque model)
//! self-distance g = (margin - min_k d_self(q_k)) / 0.05 m   (with a distance model)
//! ```
//!
//! one row per kind present (the kinds no joint limits have no row). A ball has no
//! obstacle, so no link clearance row. A row is met exactly when the measures find no
//! violation of its kind (`peak <= limit`, `distance >= margin`); a NaN value (a diverged
//! rollout) counts as `+inf`. The SQP linearises the rows by central differences in the
//! whitened style, as the ball's velocity rows, aiming [`EXECUTION_AIM`] inside.

use crate::arm::{Arm, Execution};
use crate::engine::RolloutSetup;
use crate::measure::{self, limits};
use crate::model::Model;
use crate::rollout::ReferenceBasis;

/// Distances short of the margin by this much count as a row value of 1 (m).
pub const DISTANCE_SCALE: f64 = 0.05;

/// The linearised execution rows aim half of this inside their limits (the row's
/// `safety`, as the velocity rows' [`crate::task::HitVelocity::safety`]): 1 % of a joint
/// limit, 0.5 mm of distance.
pub const EXECUTION_AIM: f64 = 0.01;

/// An execution row is linearised only when its value is above `-EXECUTION_BAND` (within
/// 25 % of a joint limit, 1.25 cm of the distance margin), as the position limits only
/// within [`super::HitOptions::limit_band`]: the exact evaluation still checks every row.
pub const EXECUTION_BAND: f64 = 0.25;

/// What the execution rows need: the model and rollout setup of the f64 reference
/// rollout, its basis table (the same rollout, bit for bit, without the kernel passes:
/// [`crate::rollout::rollout_with`]), and the arm's execution.
pub struct ExecutionRows<'a> {
    /// The learned model.
    pub model: &'a Model,
    /// The rollout setup (goal, tau, samples) of the affine forms.
    pub setup: &'a RolloutSetup,
    /// The limits and models.
    pub execution: &'a Execution,
    /// The basis table of `setup`.
    table: ReferenceBasis,
    /// The rows present, in order (fixed by the execution, so made once).
    kinds: Vec<Kind>,
}

/// Which rows are present, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Velocity,
    Acceleration,
    Jerk,
    Torque,
    SelfDistance,
}

impl<'a> ExecutionRows<'a> {
    /// The rows of `arm`'s execution (`None` when the arm has none, or no row would be
    /// present).
    pub fn of(
        model: &'a Model,
        setup: &'a RolloutSetup,
        arm: &'a Arm,
    ) -> Option<ExecutionRows<'a>> {
        let execution = arm.execution()?;
        let kinds = kinds_of(execution);
        if kinds.is_empty() {
            return None;
        }
        Some(ExecutionRows {
            model,
            setup,
            execution,
            table: ReferenceBasis::new(model, setup.tau, setup.dt, setup.steps),
            kinds,
        })
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The rows' values at style `s` (see the module docs): every row `+inf` when the
    /// reference rollout fails.
    pub fn values(&self, arm: &Arm, s: &[f64]) -> Vec<f64> {
        let kinds = &self.kinds;
        let Ok(traj) = measure::trajectory_with(self.model, self.setup, s, Some(&self.table))
        else {
            return vec![f64::INFINITY; kinds.len()];
        };
        let table = limits::table(arm, self.execution, &traj);
        let finite = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        let worst = |p: &dyn Fn(&limits::JointRow) -> Option<limits::Peak>| -> f64 {
            table
                .joints
                .iter()
                .filter_map(p)
                .filter_map(|pk| pk.limit.map(|l| finite((pk.peak - l) / l)))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        kinds
            .iter()
            .map(|k| match k {
                Kind::Velocity => worst(&|r| Some(r.velocity)),
                Kind::Acceleration => worst(&|r| Some(r.acceleration)),
                Kind::Jerk => worst(&|r| Some(r.jerk)),
                Kind::Torque => worst(&|r| r.torque),
                // No pair (no geometry): nothing to keep apart, the row is met.
                Kind::SelfDistance => limits::self_distance(arm, self.execution, &traj)
                    .map_or(-1.0, |sd| {
                        finite((self.execution.margin - sd.distance) / DISTANCE_SCALE)
                    }),
            })
            .collect()
    }
}

/// The kinds of rows `e` has, in row order.
fn kinds_of(e: &Execution) -> Vec<Kind> {
    let any = |f: &dyn Fn(&crate::arm::JointLimit) -> bool| e.joints.iter().any(f);
    let mut k = Vec::new();
    if any(&|l| l.velocity.is_some()) {
        k.push(Kind::Velocity);
    }
    if any(&|l| l.acceleration.is_some()) {
        k.push(Kind::Acceleration);
    }
    if any(&|l| l.jerk.is_some()) {
        k.push(Kind::Jerk);
    }
    if e.torques.is_some() && any(&|l| l.effort.is_some()) {
        k.push(Kind::Torque);
    }
    if e.distances.is_some() {
        k.push(Kind::SelfDistance);
    }
    k
}
