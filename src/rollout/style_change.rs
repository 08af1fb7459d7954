//! How a style schedule's changes show in the motion's acceleration.
//!
//! A style change moves the forcing term `f(x; s)` from one style's to another's. In the
//! acceleration form `tau^2 ydd = alpha_z (beta_z (g - y) - tau yd) + f - o`, a change by
//! `Delta f` over a time short against the primitive's own response (`2 tau / alpha_z`, the
//! time constant of the critically damped transformation system) moves `ydd` by about
//! `Delta f / tau^2` before `y` can follow; spread over several time constants, the motion
//! follows the blended styles smoothly. [`style_change`] measures it: the peak `|ydd|` of
//! the scheduled rollout against the peak of the constant-style rollouts at the keyframes.

use super::{rollout, RolloutSpec, StyleSchedule, Trajectory};
use crate::model::Model;
use crate::Result;

/// The acceleration cost of a style schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StyleChange {
    /// Peak `|d2y/dt2|` of the scheduled rollout, over all DoFs and samples.
    pub peak: f64,
    /// The largest of the same peak over the constant-style rollouts at each keyframe.
    pub constant_peak: f64,
    /// The shortest interval between two keyframes whose styles differ, s.
    pub shortest_change: f64,
    /// The primitive's response time `2 tau / alpha_z`, s.
    pub response_time: f64,
}

impl StyleChange {
    /// `peak / constant_peak` (1: the changes add nothing).
    pub fn ratio(&self) -> f64 {
        self.peak / self.constant_peak
    }
}

/// Peak `|ydd|` of a trajectory's accelerations.
fn peak(acc: &[f64]) -> f64 {
    acc.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The acceleration cost of `spec`'s schedule, given its rollout `scheduled` (`None` for
/// a constant style or a single keyframe): one f64 rollout per keyframe.
pub fn style_change(
    model: &Model,
    spec: &RolloutSpec,
    scheduled: &Trajectory,
) -> Result<Option<StyleChange>> {
    let StyleSchedule::Keyframes(frames) = &spec.style else {
        return Ok(None);
    };
    if frames.len() < 2 {
        return Ok(None);
    }
    let scheduled = peak(&scheduled.accelerations);
    let mut constant_peak = 0.0f64;
    for f in frames {
        let sp = RolloutSpec {
            style: StyleSchedule::Constant(f.style.clone()),
            ..spec.clone()
        };
        constant_peak = constant_peak.max(peak(&rollout(model, &sp)?.accelerations));
    }
    let shortest_change = frames
        .windows(2)
        .filter(|w| w[0].style != w[1].style)
        .map(|w| w[1].time - w[0].time)
        .fold(f64::INFINITY, f64::min);
    Ok(Some(StyleChange {
        peak: scheduled,
        constant_peak,
        shortest_change,
        response_time: 2.0 * spec.tau / model.constants.alpha_z,
    }))
}
