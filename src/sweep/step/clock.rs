//! The clock of a step sweep: the period, the cycles and the step a style's gait is rolled
//! out on (on the cycle from phase 0, the model's anchor), and its first measured sample,
//! the first at `t >= P` (the first cycle is rolled out but not measured: see
//! [`super::affine`]).

use crate::rhythmic::{PeriodSchedule, RhythmicModel, RhythmicSpec};
use crate::rollout::StyleSchedule;
use crate::{Error, Result};

/// The rollout settings of a step sweep: the period, cycles and step, on the cycle from
/// phase 0 with the model's anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepClock {
    /// Period, s.
    pub period: f64,
    /// Cycles rolled out (> 1: the first is not measured).
    pub cycles: f64,
    /// Step, s.
    pub dt: f64,
}

impl StepClock {
    /// The rollout spec of a constant `style`.
    pub fn spec(&self, model: &RhythmicModel, style: &[f64]) -> RhythmicSpec {
        RhythmicSpec {
            style: StyleSchedule::Constant(style.to_vec()),
            style_filter: None,
            period: PeriodSchedule::Constant(self.period),
            phase: 0.0,
            start: None,
            start_velocity: Vec::new(),
            anchor: model.anchor.clone(),
            dt: self.dt,
            cycles: self.cycles,
        }
    }
}

/// The first sample at `t >= period` (the affine form's rule, [`super::StepAffine`]),
/// with at least 3 samples from it.
pub fn first_measured(times: &[f64], clock: &StepClock) -> Result<usize> {
    let n = times.len();
    match times
        .iter()
        .position(|&t| t >= clock.period - 1e-9 * clock.dt)
    {
        Some(k) if n - k >= 3 => Ok(k),
        _ => Err(Error::invalid(
            "cycles",
            format!(
                "{} cycles leave nothing to measure after the first (give more than 1)",
                clock.cycles
            ),
        )),
    }
}
