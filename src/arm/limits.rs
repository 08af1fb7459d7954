//! What makes a motion executable on an arm: per-joint velocity, acceleration, jerk and
//! effort (torque) limits, and the hooks for the torques (inverse dynamics) and the
//! distances (self-collision, obstacle) measured against them.
//!
//! Limits come from three places, later ones winning per field:
//!
//! ```text
//! URDF   <limit velocity="v" effort="e">       velocity v rad/s, effort e Nm (> 0 and finite; else none)
//! yaml   joint_limits.yaml (MoveIt's format)   max_velocity, max_acceleration, max_jerk, max_effort;
//!                                              has_<x>_limits: false clears the field
//! scale  velocity_scale s_v, acceleration_scale s_a in (0, 1]:
//!        v_lim = s_v v,  a_lim = s_a a          (jerk and effort are not scaled, as in MoveIt)
//! ```
//!
//! A [`JointLimit`] field of `None` means "no limit" (nothing is checked). The limits ride
//! on the [`Arm`] ([`Arm::set_execution`]), so every place that measures a motion on an
//! arm ([`crate::measure`]) measures them too; an arm without an [`Execution`] is measured
//! exactly as before (position limits only).
//!
//! The torques and the distances are computed by other modules (the rigid-body dynamics
//! and the collision model); an [`Execution`] holds them behind two small traits,
//! [`TorqueModel`] (`tau = ID(q, qd, qdd)`, one value per joint in arm order) and
//! [`DistanceModel`] (the smallest self-distance and the smallest link-to-box distance of
//! a posture), so the measures do not depend on how they are computed.

use super::Arm;
use crate::{Error, Result};
use std::fmt::Debug;
use std::sync::Arc;

/// The executable limits of one joint (`None`: no limit of that kind).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointLimit {
    /// Largest |q̇|, rad/s.
    pub velocity: Option<f64>,
    /// Largest |q̈|, rad/s².
    pub acceleration: Option<f64>,
    /// Largest |jerk|, rad/s³.
    pub jerk: Option<f64>,
    /// Largest |τ|, Nm.
    pub effort: Option<f64>,
}

impl JointLimit {
    /// Whether no limit is given.
    pub fn is_empty(&self) -> bool {
        self.velocity.is_none()
            && self.acceleration.is_none()
            && self.jerk.is_none()
            && self.effort.is_none()
    }
}

/// Joint torques by inverse dynamics: `tau = M(q) qdd + C(q, qd) qd + g(q)` (plus loads).
pub trait TorqueModel: Send + Sync + Debug {
    /// The torque of every joint (arm order, Nm) at posture `q`, velocity `qd` and
    /// acceleration `qdd`.
    fn torques(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64>;
}

/// The closest pair of links in a posture: its distance (m, negative: penetration) and
/// the two link names.
#[derive(Debug, Clone, PartialEq)]
pub struct PairGap {
    /// Signed distance, m.
    pub distance: f64,
    /// First link.
    pub a: String,
    /// Second link.
    pub b: String,
}

/// The link closest to an obstacle in a posture: its distance (m) and its name.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGap {
    /// Signed distance, m.
    pub distance: f64,
    /// The link.
    pub link: String,
}

/// Distances of a posture's links to each other and to an axis-aligned box.
pub trait DistanceModel: Send + Sync + Debug {
    /// The smallest distance between two links that may collide (`None`: no such pair).
    fn self_distance(&self, arm: &Arm, q: &[f64]) -> Option<PairGap>;
    /// The smallest distance of any link to the box `[lo, hi]` (`None`: no geometry).
    fn box_distance(&self, arm: &Arm, q: &[f64], lo: [f64; 3], hi: [f64; 3]) -> Option<LinkGap>;
    /// The collision model behind these distances, when it is one (the engines tabulate
    /// its shapes in f32; `None`: the engines cannot observe these distances).
    fn collision_model(&self) -> Option<&super::collision::CollisionModel> {
        None
    }
}

/// What makes a motion executable on an arm (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct Execution {
    /// Per joint, arm order.
    pub joints: Vec<JointLimit>,
    /// The torques, when the arm has inertials (`None`: torques are not measured and
    /// effort limits are not checked).
    pub torques: Option<Arc<dyn TorqueModel>>,
    /// The collision model (`None`: no self-distance, no link clearance).
    pub distances: Option<Arc<dyn DistanceModel>>,
    /// Smallest allowed distance, m (self-distance and every link to the obstacle).
    pub margin: f64,
}

impl PartialEq for Execution {
    /// Equal limits and margin, and the same torque and distance models (by pointer).
    fn eq(&self, other: &Self) -> bool {
        let same = |a: Option<*const ()>, b: Option<*const ()>| a == b;
        self.joints == other.joints
            && self.margin == other.margin
            && same(
                self.torques.as_ref().map(|t| Arc::as_ptr(t) as *const ()),
                other.torques.as_ref().map(|t| Arc::as_ptr(t) as *const ()),
            )
            && same(
                self.distances.as_ref().map(|t| Arc::as_ptr(t) as *const ()),
                other
                    .distances
                    .as_ref()
                    .map(|t| Arc::as_ptr(t) as *const ()),
            )
    }
}

/// A positive finite value, else `None` (a URDF's `velocity="0"` means "not given").
fn positive(v: f64) -> Option<f64> {
    (v.is_finite() && v > 0.0).then_some(v)
}

impl Execution {
    /// The URDF's `<limit velocity effort>` of every joint of `arm` (none for an arm built
    /// with [`Arm::from_zchain`]); no acceleration or jerk limits, no torque or distance
    /// model, margin 0.
    pub fn from_urdf(arm: &Arm) -> Execution {
        let joints = arm
            .joint_names()
            .iter()
            .enumerate()
            .map(|(a, name)| {
                let effort = arm.urdf().and_then(|r| {
                    r.joints
                        .iter()
                        .find(|j| &j.name == name)
                        .and_then(|j| positive(j.limit.effort))
                });
                JointLimit {
                    velocity: arm.velocity_limits()[a],
                    effort,
                    ..JointLimit::default()
                }
            })
            .collect();
        Execution {
            joints,
            ..Execution::default()
        }
    }

    /// Multiplies every velocity limit by `velocity` and every acceleration limit by
    /// `acceleration` (each in `(0, 1]`, MoveIt's scaling factors; jerk and effort are not
    /// scaled). `what` names the flags in errors.
    pub fn scale(&mut self, velocity: f64, acceleration: f64) -> Result<()> {
        for (flag, s) in [
            ("--velocity-scale", velocity),
            ("--acceleration-scale", acceleration),
        ] {
            if !(s > 0.0 && s <= 1.0) {
                return Err(Error::invalid(
                    flag,
                    format!("expected a factor in (0, 1], got {s}"),
                ));
            }
        }
        for j in &mut self.joints {
            j.velocity = j.velocity.map(|v| v * velocity);
            j.acceleration = j.acceleration.map(|v| v * acceleration);
        }
        Ok(())
    }

    /// Whether nothing is checked beyond the position limits (no limit, no torque or
    /// distance model).
    pub fn is_empty(&self) -> bool {
        self.joints.iter().all(JointLimit::is_empty)
            && self.torques.is_none()
            && self.distances.is_none()
    }
}

/// The rigid-body torques of [`super::dynamics`] under `loads` as a [`TorqueModel`].
#[derive(Debug, Clone)]
pub struct Rnea {
    /// The chain's bodies.
    pub dynamics: super::dynamics::Dynamics,
    /// Gravity and payload.
    pub loads: super::dynamics::Loads,
}

impl TorqueModel for Rnea {
    fn torques(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.dynamics.torques(q, qd, qdd, &self.loads)
    }
}

impl DistanceModel for super::collision::CollisionModel {
    fn self_distance(&self, arm: &Arm, q: &[f64]) -> Option<PairGap> {
        let p = super::collision::CollisionModel::self_distance(self, arm, q)?;
        Some(PairGap {
            distance: p.distance,
            a: self.link_name(p.a).to_string(),
            b: self.link_name(p.b).to_string(),
        })
    }

    fn box_distance(&self, arm: &Arm, q: &[f64], lo: [f64; 3], hi: [f64; 3]) -> Option<LinkGap> {
        let bx = super::collision::Aabb::new(lo, hi).ok()?;
        let l = super::collision::CollisionModel::box_distance(self, arm, q, &bx)?;
        Some(LinkGap {
            distance: l.distance,
            link: self.link_name(l.link).to_string(),
        })
    }

    fn collision_model(&self) -> Option<&super::collision::CollisionModel> {
        Some(self)
    }
}

impl Arm {
    /// Attaches what makes a motion executable (limits, torques, distances); the
    /// measures of every motion on this arm then check them ([`crate::measure`]).
    /// `execution.joints` must have one entry per joint.
    pub fn set_execution(&mut self, execution: Execution) -> Result<()> {
        if execution.joints.len() != self.dof() {
            return Err(Error::Dimension {
                what: "joint limits (execution)".into(),
                expected: self.dof(),
                got: execution.joints.len(),
            });
        }
        if !(execution.margin.is_finite() && execution.margin >= 0.0) {
            return Err(Error::invalid(
                "--collision-margin",
                format!("expected a distance >= 0 (m), got {}", execution.margin),
            ));
        }
        self.execution = Some(Arc::new(execution));
        Ok(())
    }

    /// What makes a motion executable on this arm (`None`: position limits only).
    pub fn execution(&self) -> Option<&Execution> {
        self.execution.as_deref()
    }

    /// Removes the execution limits (position limits only, as an arm loaded from a URDF).
    pub fn clear_execution(&mut self) {
        self.execution = None;
    }

    /// Replaces joint `joint`'s position limits (`lo < hi`), e.g. from a
    /// `joint_limits.yaml`'s `min_position`/`max_position`.
    pub fn set_position_limit(&mut self, joint: usize, lo: f64, hi: f64) -> Result<()> {
        if joint >= self.dof() || lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(Error::invalid(
                "position limit",
                format!("joint {joint}: expected lower < upper, got [{lo}, {hi}]"),
            ));
        }
        self.limits[joint] = (lo, hi);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urdf_limits_and_scaling() {
        let mut arm = Arm::builtin();
        let mut e = Execution::from_urdf(&arm);
        assert_eq!(e.joints.len(), 4);
        assert_eq!(e.joints[0].velocity, Some(10.0));
        assert_eq!(e.joints[0].effort, Some(70.0));
        assert_eq!(e.joints[3].velocity, Some(12.0));
        assert_eq!(e.joints[3].effort, Some(40.0));
        e.joints[1].acceleration = Some(20.0);
        e.scale(0.5, 0.25).unwrap();
        assert_eq!(e.joints[0].velocity, Some(5.0));
        assert_eq!(e.joints[1].acceleration, Some(5.0));
        assert_eq!(e.joints[0].effort, Some(70.0));
        assert!(e.scale(0.0, 1.0).is_err() && e.scale(1.0, 1.5).is_err());
        assert!(arm.execution().is_none());
        arm.set_execution(e.clone()).unwrap();
        assert_eq!(arm.execution(), Some(&e));
        e.joints.pop();
        assert!(arm.set_execution(e).is_err());
    }
}
