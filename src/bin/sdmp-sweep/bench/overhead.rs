//! The GPU's small-batch overhead per call: the round trip (upload, dispatch, wait,
//! read-back) of a call of 1 and of 64 rollouts, at 1 step and at `--steps`, median and
//! fastest of [`OVERHEAD_CALLS`] calls.

use std::time::Instant;

use sdmp::arm::Arm;
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine};
use sdmp::model::Model;
use sdmp::Result;

use super::stream::style_amplitude;

/// Timed calls per small-batch size.
pub const OVERHEAD_CALLS: usize = 20;

/// The round trip of one small call (GPU).
#[derive(Debug, Clone, serde::Serialize)]
pub struct CallOverhead {
    /// Rollouts per call.
    pub rollouts: usize,
    /// Steps per rollout.
    pub steps: usize,
    /// Median round trip, ms.
    pub p50_ms: f64,
    /// Fastest round trip, ms.
    pub min_ms: f64,
}

/// Median and fastest round trip of [`OVERHEAD_CALLS`] calls of 1 and 64 rollouts, at 1
/// step and at `steps` (after one untimed call each).
pub fn call_overhead(
    engine: &mut dyn Engine,
    model: &Model,
    arm: &Arm,
    kind: WorkloadKind,
    steps: usize,
) -> Result<Vec<CallOverhead>> {
    let mut out = Vec::new();
    let mut step_counts = vec![1, steps];
    step_counts.dedup();
    for st in step_counts {
        let p = workload::problem(model, arm, kind, st)?;
        for n in [1usize, 64] {
            let styles = workload::styles_range(0, n, model.n_styles(), style_amplitude(model));
            let batch = Batch::new(&styles);
            engine.score(&p, &batch)?;
            let mut ms: Vec<f64> = (0..OVERHEAD_CALLS)
                .map(|_| {
                    let t = Instant::now();
                    engine
                        .score(&p, &batch)
                        .map(|_| t.elapsed().as_secs_f64() * 1e3)
                })
                .collect::<Result<_>>()?;
            ms.sort_by(f64::total_cmp);
            out.push(CallOverhead {
                rollouts: n,
                steps: st,
                p50_ms: ms[ms.len() / 2],
                min_ms: ms[0],
            });
        }
    }
    Ok(out)
}

/// Prints the `call overhead` line of `backend` on workload `kind`.
pub fn print_overhead(backend: &str, kind: WorkloadKind, overhead: &[CallOverhead]) {
    let parts: Vec<String> = overhead
        .iter()
        .map(|c| {
            format!(
                "{} x {} steps {:.3} ms (min {:.3})",
                c.rollouts, c.steps, c.p50_ms, c.min_ms
            )
        })
        .collect();
    println!(
        "{:>3} {:<8} call overhead, round trip p50 of {OVERHEAD_CALLS}: {}",
        backend,
        kind.name(),
        parts.join("; ")
    );
}
