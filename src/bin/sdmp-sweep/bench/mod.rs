//! `sdmp-sweep bench`: headless batch benchmark of the CPU and GPU engines.
//!
//! For each backend and workload (`joint` = integration only, W1; `ball` = W1 + the
//! built-in arm's FK + ball miss distance every step; `obstacle` = W1 + FK + forearm
//! clearance; `strike` = W1 + FK with the rotation + the closest approach to a flying
//! ball per segment and the racket axis, `sdmp::engine::workload`'s ballistic ball
//! through the swing's hitting region; `all` is the first three) it scores `--rollouts` styles over `--steps` steps, once to warm up (that
//! call carries the setup: device creation, pipeline compilation) and `--repeat` more
//! times, and prints the fastest: rollouts/s, rollout-steps/s (`rollouts * steps / s`),
//! the time split (setup, upload, dispatch, readback) and the adapter.
//!
//! For the GPU backend it also prints the small-batch overhead per call: the round trip
//! (upload, dispatch, wait, read-back) of a call of 1 and of 64 rollouts, at 1 step and
//! at `--steps`, median and fastest of [`overhead::OVERHEAD_CALLS`] calls
//! ([`overhead::call_overhead`]), and the adapter, the shader's runtime checks and the
//! state of the pipeline cache.
//!
//! `--validate` also scores the batch with the CPU f32 backend and the first 64 rollouts
//! with the f64 reference ([`sdmp::measure`], against the workload's target) and prints
//! the largest differences; it exits with status 1 when GPU vs CPU f32 exceeds 1e-5
//! relative (+1e-6 absolute) or any backend vs f64 exceeds 1e-4 (m or rad).
//!
//! The model: `--model FILE`, else one learned from `examples/demos/swing` when that
//! folder exists, else the synthetic 4-DoF model of `sdmp::engine::workload`. A model
//! whose DoFs are not the built-in arm's joints benches `joint` only (no arm); asking for
//! `ball`, `obstacle` or `strike` with it is an error.
//!
//! Memory is bounded for any `--rollouts`: the styles are generated and scored in blocks
//! of [`stream::BLOCK`] rollouts (`sdmp::engine::workload::styles_range`, the sequence of
//! `sdmp::engine::workload::styles`), keeping only running reductions (best rollout,
//! diverged count, the validation maxima), never every score.
//!
//! `--workload query` times style-map queries instead ([`query`]).
//!
//! The rooms: this file holds the flags, their checks and the dispatch; [`setup`] the
//! model, workloads and engines; [`stream`] the style stream and its timed passes;
//! [`throughput`] the per-engine runs, lines and records; [`overhead`] the GPU call
//! overhead; [`validate`] the `--validate` differences; [`query`] the map queries.

mod overhead;
mod query;
mod setup;
mod stream;
mod throughput;
mod validate;

/// A score of miss `m` (the bench's unit tests' fixture).
#[cfg(test)]
fn test_score(m: f32) -> sdmp::engine::Score {
    sdmp::engine::Score {
        measure: m,
        time: 0.1,
        limit_margin: 0.5,
        flags: 0,
        axis: [0.0; 3],
        pad: 0,
    }
}

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::{Error, Result};

/// Which backends to benchmark.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchBackend {
    /// The multi-threaded CPU backend.
    Cpu,
    /// The GPU (WGSL) engine; an error when no adapter exists.
    Gpu,
    /// Both (the GPU is skipped with a notice when no adapter exists).
    All,
}

/// Which workloads to run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchWorkload {
    /// Integration only (W1).
    Joint,
    /// W1 + FK + ball miss distance per step.
    Ball,
    /// W1 + FK + obstacle clearance per step.
    Obstacle,
    /// W1 + FK + the closest approach to a flying ball and the racket axis per step.
    Strike,
    /// Joint, ball and obstacle (not strike).
    All,
    /// Style-map queries ([`sdmp::map::StyleMap::query`]): p50/p99 per query, one core.
    Query,
}

/// Flags of `sdmp-sweep bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Backends to benchmark.
    #[arg(long, value_enum, default_value = "all")]
    pub backend: BenchBackend,
    /// Workloads to run.
    #[arg(long, value_enum, default_value = "all")]
    pub workload: BenchWorkload,
    /// Rollouts per batch (`1e8` notation accepted; at most 2^40), streamed in blocks.
    #[arg(long, default_value = "65536", value_parser = crate::limits::parse_count)]
    pub rollouts: usize,
    /// Steps per rollout (at most 10^6).
    #[arg(long, default_value = "1000", value_parser = crate::limits::parse_count)]
    pub steps: usize,
    /// Timed repetitions after the warm-up (the fastest is reported; at most 1000).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Compare against the CPU f32 backend and the f64 reference; print the differences.
    #[arg(long)]
    pub validate: bool,
    /// Write the results as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// A learned model (JSON) instead of the default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// GPU: at most this many rollouts per dispatch (>= 1; default: from the adapter's limits).
    #[arg(long)]
    pub chunk: Option<usize>,
    /// GPU: chunks in flight at most (2..=8).
    #[arg(long, default_value_t = 3)]
    pub in_flight: usize,
    /// GPU: build the shader with wgpu's runtime checks (bounds clamps, loop bounding)
    /// instead of the trusted module.
    #[arg(long)]
    pub shader_checks: bool,
    /// `--workload query`: the style map to query (default: a small one built in-process).
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// `--workload query`: draw the held-out balls just outside the map's box instead, in
    /// the box grown by M metres on every side (those inside the box itself dropped).
    #[arg(long, value_name = "M")]
    pub query_outside: Option<f64>,
}

/// Largest `--rollouts`.
pub const MAX_ROLLOUTS: usize = 1 << 40;
/// Largest `--steps`.
pub const MAX_STEPS: usize = 1_000_000;
/// Largest `--repeat`.
pub const MAX_REPEAT: usize = 1000;

/// Checks the size flags before any work.
fn check_args(args: &Args) -> Result<()> {
    for (flag, v, max) in [
        ("--rollouts", args.rollouts, MAX_ROLLOUTS),
        ("--steps", args.steps, MAX_STEPS),
        ("--repeat", args.repeat, MAX_REPEAT),
    ] {
        crate::limits::check_range(flag, v, 1, max)?;
    }
    if args.chunk == Some(0) {
        return Err(Error::invalid("--chunk", "must be at least 1 rollout"));
    }
    crate::limits::check_range(
        "--in-flight",
        args.in_flight,
        2,
        sdmp::engine::gpu::MAX_IN_FLIGHT,
    )?;
    Ok(())
}

/// Runs `sdmp-sweep bench`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.workload == BenchWorkload::Query {
        return query::run(
            args.map.as_deref(),
            args.query_outside,
            args.json.as_deref(),
        );
    }
    check_args(&args)?;
    if let Some(j) = &args.json {
        crate::output::check_output("--json", j, &[args.model.as_deref()])?;
    }
    throughput::run(&args)
}
