//! The benchmark's style stream: `n` rollouts generated and scored in blocks of
//! [`BLOCK`], keeping only running reductions (best rollout, diverged count), never every
//! score, and the timed passes over it.
//!
//! The styles are the R_J cover of `sdmp::engine::workload::styles` over
//! `[-amp, amp]^J`, block by block ([`workload::styles_range`]), with `amp` = 1.5 x the
//! largest |s| of the demonstrations ([`style_amplitude`]).

use std::time::Instant;

use sdmp::engine::workload;
use sdmp::engine::{Batch, Engine, PhaseTiming, Problem, Score};
use sdmp::model::Model;
use sdmp::{Error, Result};

/// Rollouts per block of the stream: styles and scores of one block at a time.
pub const BLOCK: usize = 1 << 20;

/// `amp` for the style cover: 1.5 x the largest |s| of the demonstrations (2 when none).
pub fn style_amplitude(model: &Model) -> f32 {
    let m = model
        .styles
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if m > 0.0 {
        (1.5 * m) as f32
    } else {
        2.0
    }
}

/// Running reductions over the scores of a stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reduction {
    /// (measure, index) of the best non-diverged rollout.
    pub best: Option<(f32, usize)>,
    /// Rollouts that diverged.
    pub diverged: usize,
}

impl Reduction {
    /// Folds the scores of the block that starts at rollout `i0` into the reductions; a
    /// tie keeps the earlier rollout.
    pub fn add(&mut self, i0: usize, scores: &[Score]) {
        for (k, s) in scores.iter().enumerate() {
            if s.diverged() {
                self.diverged += 1;
            } else if self
                .best
                .is_none_or(|(m, _)| s.measure.total_cmp(&m).is_lt())
            {
                self.best = Some((s.measure, i0 + k));
            }
        }
    }
}

/// Called per block of a stream with its first index, styles and scores.
pub type BlockFn<'a> = dyn FnMut(usize, &[f32], &[Score]) -> Result<()> + 'a;

/// The stream's shape: `n` rollouts of `j` styles with amplitude `amp`, in blocks.
#[derive(Clone, Copy)]
pub struct Stream {
    /// Rollouts in the whole stream.
    pub n: usize,
    /// Styles per rollout (J).
    pub j: usize,
    /// Amplitude of the style cover ([`style_amplitude`]).
    pub amp: f32,
    /// Rollouts per block ([`BLOCK`] outside tests).
    pub block: usize,
}

impl Stream {
    /// Scores the whole stream on `engine`, calling `each(i0, styles, scores)` per block.
    pub fn run(
        &self,
        engine: &mut dyn Engine,
        p: &Problem,
        each: &mut BlockFn<'_>,
    ) -> Result<PhaseTiming> {
        let mut total = PhaseTiming::default();
        let mut i0 = 0;
        while i0 < self.n {
            let i1 = (i0 + self.block).min(self.n);
            let styles = workload::styles_range(i0, i1, self.j, self.amp);
            let scores = engine.score(p, &Batch::new(&styles))?;
            if scores.len() != i1 - i0 {
                return Err(Error::Dimension {
                    what: "bench scores".into(),
                    expected: i1 - i0,
                    got: scores.len(),
                });
            }
            let t = engine.timing();
            total.setup += t.setup;
            total.upload += t.upload;
            total.dispatch += t.dispatch;
            total.readback += t.readback;
            each(i0, &styles, &scores)?;
            i0 = i1;
        }
        Ok(total)
    }
}

/// What [`timed`] measured: the reductions of the first timed pass, the fastest pass's
/// seconds and phase times, and the warm-up's phase times.
pub struct Timed {
    /// Reductions over the first timed pass.
    pub reduction: Reduction,
    /// Wall-clock seconds of the fastest pass.
    pub seconds: f64,
    /// Phase times of the fastest pass.
    pub timing: PhaseTiming,
    /// Phase times of the warm-up (it carries the setup).
    pub warmup: PhaseTiming,
}

/// One backend on one workload: a warm-up on the first block (it carries the setup), then
/// `repeat` timed passes over the stream; the reductions come from the first timed pass,
/// which alone calls `each`.
pub fn timed(
    engine: &mut dyn Engine,
    p: &Problem,
    stream: Stream,
    repeat: usize,
    mut each: impl FnMut(usize, &[f32], &[Score]) -> Result<()>,
) -> Result<Timed> {
    let first = Stream {
        n: stream.n.min(stream.block),
        ..stream
    };
    let warm = first.run(engine, p, &mut |_, _, _| Ok(()))?;
    let mut red = Reduction::default();
    let mut best = (f64::INFINITY, PhaseTiming::default());
    for r in 0..repeat.max(1) {
        let t = Instant::now();
        let timing = stream.run(engine, p, &mut |i0, styles, scores| {
            if r == 0 {
                red.add(i0, scores);
                each(i0, styles, scores)?;
            }
            Ok(())
        })?;
        let secs = t.elapsed().as_secs_f64();
        if secs < best.0 {
            best = (secs, timing);
        }
    }
    Ok(Timed {
        reduction: red,
        seconds: best.0,
        timing: best.1,
        warmup: warm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::test_score as score;

    #[test]
    fn reduction_keeps_the_first_best() {
        let mut r = Reduction::default();
        let mut s = vec![score(0.3), score(0.2), score(0.2)];
        s[0].flags = sdmp::engine::score::FLAG_DIVERGED;
        r.add(10, &s);
        assert_eq!(r.best, Some((0.2, 11)));
        assert_eq!(r.diverged, 1);
    }
}
