//! The stages' one way to the engine: score f32 styles in chunks, report progress, and
//! turn scores into objective costs ([`super::objective::cost`]).
//!
//! The sweep only talks to the [`Engine`] trait, so the same search runs on the CPU or the
//! GPU backend; chunks of [`super::SweepConfig::chunk`] styles give the progress
//! granularity (engines chunk further themselves).

use crate::engine::{Batch, Engine, Problem, Score};
use crate::task::{Naturalness, Target};
use crate::{Error, Result};

use super::objective;

/// A progress event: `done` of `total` rollouts of `stage`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress<'a> {
    /// `cover`, `refine` or `polish`.
    pub stage: &'a str,
    /// Rollouts done in this stage.
    pub done: usize,
    /// Rollouts planned in this stage (an estimate for refine and polish).
    pub total: usize,
}

/// One sweep's scoring state: the engine, the problem, the target and the style
/// statistics.
pub struct Scorer<'a> {
    /// The engine.
    pub engine: &'a mut dyn Engine,
    /// The problem every style is scored under.
    pub problem: Problem,
    /// The target (for the costs).
    pub target: &'a Target,
    /// The demonstrations' style statistics (naturalness, whitening).
    pub stats: Naturalness,
    /// Styles per engine call.
    pub chunk: usize,
}

impl Scorer<'_> {
    /// Style dimension J.
    pub fn n_styles(&self) -> usize {
        self.problem.n_styles()
    }

    /// Scores f32 styles (row-major, J per style), in chunks, reporting progress as
    /// `done0 + i` of `total` for `stage`.
    pub fn score(
        &mut self,
        styles: &[f32],
        stage: &str,
        done0: usize,
        total: usize,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<Vec<Score>> {
        let j = self.problem.n_styles();
        let n = styles.len() / j.max(1);
        let chunk = self.chunk.max(1);
        let mut out = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            let e = (i + chunk).min(n);
            let s = self
                .engine
                .score(&self.problem, &Batch::new(&styles[i * j..e * j]))?;
            if s.len() != e - i {
                return Err(Error::Dimension {
                    what: "engine scores".into(),
                    expected: e - i,
                    got: s.len(),
                });
            }
            out.extend_from_slice(&s);
            progress(Progress {
                stage,
                done: done0 + e,
                total,
            });
            i = e;
        }
        Ok(out)
    }

    /// The objective cost of every scored style.
    pub fn costs(&self, styles: &[f32], scores: &[Score]) -> Vec<f64> {
        let j = self.problem.n_styles();
        scores
            .iter()
            .zip(styles.chunks_exact(j))
            .map(|(sc, s)| objective::cost(self.target, sc, self.stats.distance_f32(s)))
            .collect()
    }
}
