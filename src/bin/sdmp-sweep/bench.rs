//! `sdmp-sweep bench`: headless batch benchmark of the CPU and GPU engines.
//!
//! For each backend and workload (`joint` = integration only, W1; `ball` = W1 + the
//! built-in arm's FK + ball miss distance every step; `obstacle` = W1 + FK + forearm
//! clearance) it scores `--rollouts` styles over `--steps` steps, once to warm up (that
//! call carries the setup: device creation, pipeline compilation) and `--repeat` more
//! times, and prints the fastest: rollouts/s, rollout-steps/s (`rollouts * steps / s`),
//! the time split (setup, upload, dispatch, readback) and the adapter.
//!
//! For the GPU backend it also prints the small-batch overhead per call: the round trip
//! (upload, dispatch, wait, read-back) of a call of 1 and of 64 rollouts, at 1 step and
//! at `--steps`, median and fastest of [`OVERHEAD_CALLS`] calls ([`call_overhead`]), and
//! the adapter, the shader's runtime checks and the state of the pipeline cache.
//!
//! `--validate` also scores the batch with the CPU f32 backend and the first 64 rollouts
//! with the f64 reference ([`sdmp::measure`], against the workload's target) and prints
//! the largest differences; it exits with status 1 when GPU vs CPU f32 exceeds 1e-5
//! relative (+1e-6 absolute) or any backend vs f64 exceeds 1e-4 (m or rad).
//!
//! The model: `--model FILE`, else one learned from `examples/demos/swing` when that
//! folder exists, else the synthetic 4-DoF model of `sdmp::engine::workload`. A model
//! whose DoFs are not the built-in arm's joints benches `joint` only (no arm); asking for
//! `ball` or `obstacle` with it is an error.
//!
//! Memory is bounded for any `--rollouts`: the styles are generated and scored in blocks
//! of [`BLOCK`] rollouts ([`block_styles`], the same sequence as
//! `sdmp::engine::workload::styles`), keeping only running reductions (best rollout,
//! diverged count, the validation maxima), never every score.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use sdmp::arm::Arm;
use sdmp::engine::cpu::{CpuEngine, FinalPath};
use sdmp::engine::gpu::chunk::ChunkConfig;
use sdmp::engine::gpu::pipeline::ShaderChecks;
use sdmp::engine::gpu::{GpuConfig, GpuEngine};
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine, PhaseTiming, Problem, Score};
use sdmp::model::Model;
use sdmp::task::Naturalness;
use sdmp::{Error, Result};

use crate::bench_validate::{self, Validation};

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
    /// All three.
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

/// One line of results.
#[derive(Debug, Clone, serde::Serialize)]
struct Record {
    backend: String,
    adapter: String,
    device_type: String,
    workload: String,
    model: String,
    rollouts: usize,
    steps: usize,
    seconds: f64,
    rollouts_per_s: f64,
    rollout_steps_per_s: f64,
    timing: PhaseTiming,
    warmup_timing: PhaseTiming,
    /// Index of the best (smallest-measure, non-diverged) rollout.
    best_rollout: Option<usize>,
    /// Rollouts that diverged.
    diverged: usize,
    validation: Option<Validation>,
    /// GPU: round-trip time of tiny calls (empty for the CPU backend).
    call_overhead: Vec<CallOverhead>,
}

/// The round trip of one small call (GPU).
#[derive(Debug, Clone, serde::Serialize)]
struct CallOverhead {
    rollouts: usize,
    steps: usize,
    p50_ms: f64,
    min_ms: f64,
}

/// Timed calls per small-batch size.
pub const OVERHEAD_CALLS: usize = 20;

/// Median and fastest round trip of [`OVERHEAD_CALLS`] calls of 1 and 64 rollouts, at 1
/// step and at `steps` (after one untimed call each).
fn call_overhead(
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
            let styles = block_styles(0, n, model.n_styles(), style_amplitude(model));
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

fn load_model(args: &Args) -> Result<(Model, String)> {
    if let Some(p) = &args.model {
        return Ok((Model::load(p)?, p.display().to_string()));
    }
    let swing = PathBuf::from("examples/demos/swing");
    if swing.is_dir() {
        let demos = sdmp::io::demos::load(&swing)?;
        let (m, _) = sdmp::learn::learn(&demos, &sdmp::learn::LearnConfig::default())?;
        return Ok((m, format!("learned from {}", swing.display())));
    }
    Ok((
        workload::synthetic_model(),
        "synthetic 4-DoF (sdmp::engine::workload)".into(),
    ))
}

/// `amp` for the style cover: 1.5 x the largest |s| of the demonstrations (2 when none).
fn style_amplitude(model: &Model) -> f32 {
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

/// Rollouts per block of the stream: styles and scores of one block at a time.
pub const BLOCK: usize = 1 << 20;

/// Largest `--rollouts`.
pub const MAX_ROLLOUTS: usize = 1 << 40;
/// Largest `--steps`.
pub const MAX_STEPS: usize = 1_000_000;
/// Largest `--repeat`.
pub const MAX_REPEAT: usize = 1000;

/// Styles `i0..i1` of the benchmark sequence (`sdmp::engine::workload::styles(i1, j,
/// amp)[i0 * j..]`, generated without the first `i0`).
pub fn block_styles(i0: usize, i1: usize, j: usize, amp: f32) -> Vec<f32> {
    let mut phi = 2.0f64;
    for _ in 0..64 {
        phi = (1.0 + phi).powf(1.0 / (j as f64 + 1.0));
    }
    let alpha: Vec<f64> = (1..=j)
        .map(|k| (1.0 / phi.powi(k as i32)).fract())
        .collect();
    let mut out = Vec::with_capacity((i1 - i0) * j);
    for i in i0..i1 {
        for a in &alpha {
            let u = (0.5 + a * (i + 1) as f64).fract();
            out.push(((2.0 * u - 1.0) * amp as f64) as f32);
        }
    }
    out
}

/// Running reductions over the scores of a stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Reduction {
    /// (measure, index) of the best non-diverged rollout.
    best: Option<(f32, usize)>,
    diverged: usize,
}

impl Reduction {
    fn add(&mut self, i0: usize, scores: &[Score]) {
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
type BlockFn<'a> = dyn FnMut(usize, &[f32], &[Score]) -> Result<()> + 'a;

/// The stream's shape: `n` rollouts of `j` styles with amplitude `amp`, in blocks.
#[derive(Clone, Copy)]
struct Stream {
    n: usize,
    j: usize,
    amp: f32,
    block: usize,
}

impl Stream {
    /// Scores the whole stream on `engine`, calling `each(i0, styles, scores)` per block.
    fn run(
        &self,
        engine: &mut dyn Engine,
        p: &Problem,
        each: &mut BlockFn<'_>,
    ) -> Result<PhaseTiming> {
        let mut total = PhaseTiming::default();
        let mut i0 = 0;
        while i0 < self.n {
            let i1 = (i0 + self.block).min(self.n);
            let styles = block_styles(i0, i1, self.j, self.amp);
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

/// One backend on one workload: a warm-up on the first block (it carries the setup), then
/// `repeat` timed passes over the stream; the reductions come from the first timed pass.
fn timed(
    engine: &mut dyn Engine,
    p: &Problem,
    stream: Stream,
    repeat: usize,
    mut each: impl FnMut(usize, &[f32], &[Score]) -> Result<()>,
) -> Result<(Reduction, f64, PhaseTiming, PhaseTiming)> {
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
    Ok((red, best.0, best.1, warm))
}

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
        return crate::bench_query::run(
            args.map.as_deref(),
            args.query_outside,
            args.json.as_deref(),
        );
    }
    check_args(&args)?;
    if let Some(j) = &args.json {
        crate::output::check_output("--json", j, &[args.model.as_deref()])?;
    }
    let (model, model_name) = load_model(&args)?;
    let arm = Arm::builtin();
    let mut kinds: Vec<WorkloadKind> = match args.workload {
        BenchWorkload::Joint => vec![WorkloadKind::Joint],
        BenchWorkload::Ball => vec![WorkloadKind::Ball],
        BenchWorkload::Obstacle => vec![WorkloadKind::Obstacle],
        BenchWorkload::Query => Vec::new(),
        BenchWorkload::All => vec![
            WorkloadKind::Joint,
            WorkloadKind::Ball,
            WorkloadKind::Obstacle,
        ],
    };
    if model.dofs() != arm.dof() {
        let why = format!(
            "the model has {} DoFs but the built-in arm `{}` has {} joints",
            model.dofs(),
            arm.name(),
            arm.dof()
        );
        if args.workload != BenchWorkload::All {
            if kinds != [WorkloadKind::Joint] {
                return Err(Error::invalid(
                    "--model",
                    format!(
                        "{why}: the ball and obstacle workloads need the arm; use --workload joint"
                    ),
                ));
            }
        } else {
            eprintln!("notice: {why}: benching the joint workload only (no arm)");
            kinds = vec![WorkloadKind::Joint];
        }
    }
    let mut engines: Vec<Box<dyn Engine>> = Vec::new();
    if matches!(args.backend, BenchBackend::Cpu | BenchBackend::All) {
        engines.push(Box::new(CpuEngine::new()));
    }
    if matches!(args.backend, BenchBackend::Gpu | BenchBackend::All) {
        let cfg = GpuConfig {
            chunk: ChunkConfig {
                max_chunk_rollouts: args.chunk,
                ..Default::default()
            },
            in_flight: args.in_flight,
            checks: if args.shader_checks {
                ShaderChecks::Checked
            } else {
                ShaderChecks::Trusted
            },
        };
        match GpuEngine::with_config(cfg) {
            Ok(g) => {
                let c = g.context();
                println!(
                    "gpu: {} ({:?}, {:?}, driver {} {}); shader runtime checks {:?}; {} chunks in flight; pipeline cache: {}",
                    c.info.name,
                    c.info.device_type,
                    c.info.backend,
                    c.info.driver,
                    c.info.driver_info,
                    g.config().checks,
                    g.config().in_flight,
                    c.pipeline_cache_status
                );
                engines.push(Box::new(g))
            }
            Err(e) if args.backend == BenchBackend::All => {
                eprintln!("notice: GPU backend skipped: {e}")
            }
            Err(e) => return Err(e),
        }
    }
    println!(
        "model: {model_name}; arm: {} ({} joints); {} rollouts x {} steps",
        arm.name(),
        arm.dof(),
        args.rollouts,
        args.steps
    );
    let stream = Stream {
        n: args.rollouts,
        j: model.n_styles(),
        amp: style_amplitude(&model),
        block: BLOCK,
    };
    let mut records = Vec::new();
    let mut failed = false;
    for kind in kinds {
        let p = workload::problem(&model, &arm, kind, args.steps)?;
        let target = workload::target(&model, &arm, kind);
        let stats = Naturalness::from_styles(&model.styles)?;
        let cpu_best = if args.validate {
            let mut red = Reduction::default();
            stream.run(&mut CpuEngine::new(), &p, &mut |i0, _, s| {
                red.add(i0, s);
                Ok(())
            })?;
            Some(red.best.map(|b| b.1))
        } else {
            None
        };
        // W1 also on the affine final-state form (CPU): O(J D) per rollout, not O(T D J)
        let mut affine = CpuEngine::with_final_path(FinalPath::Affine);
        let with_affine = kind == WorkloadKind::Joint
            && matches!(args.backend, BenchBackend::Cpu | BenchBackend::All);
        let extra = with_affine.then_some(&mut affine as &mut dyn Engine);
        for e in engines.iter_mut().map(|e| e.as_mut()).chain(extra) {
            let info = e.info();
            let mut val: Option<Validation> = None;
            let mut cpu = CpuEngine::new();
            let (red, secs, timing, warm) =
                timed(&mut *e, &p, stream, args.repeat, |i0, styles, scores| {
                    if !args.validate {
                        return Ok(());
                    }
                    let v = bench_validate::block(
                        &mut cpu,
                        &model,
                        &arm,
                        &p,
                        target.as_ref(),
                        &stats,
                        i0,
                        styles,
                        scores,
                    )?;
                    match &mut val {
                        Some(acc) => acc.merge(&v),
                        None => val = Some(v),
                    }
                    Ok(())
                })?;
            let rs = args.rollouts as f64 * args.steps as f64 / secs;
            println!(
                "{:>3} {:<8} {:>10.3e} rollouts/s {:>10.3e} rollout-steps/s  ({:.3} ms: setup {:.3} upload {:.3} dispatch {:.3} readback {:.3}; warm-up setup {:.1} ms)  [{} / {}]",
                info.backend,
                kind.name(),
                args.rollouts as f64 / secs,
                rs,
                secs * 1e3,
                timing.setup * 1e3,
                timing.upload * 1e3,
                timing.dispatch * 1e3,
                timing.readback * 1e3,
                warm.setup * 1e3,
                info.adapter,
                info.device_type
            );
            let call_overhead = if info.backend == "gpu" {
                let o = call_overhead(&mut *e, &model, &arm, kind, args.steps)?;
                let parts: Vec<String> = o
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
                    info.backend,
                    kind.name(),
                    parts.join("; ")
                );
                o
            } else {
                Vec::new()
            };
            let validation = val.map(|mut v| {
                if let Some(cb) = cpu_best {
                    v.same_best_style = red.best.map(|b| b.1) == cb;
                }
                if !v.report() {
                    failed = true;
                }
                v
            });
            records.push(Record {
                backend: info.backend,
                adapter: info.adapter,
                device_type: info.device_type,
                workload: kind.name().into(),
                model: model_name.clone(),
                rollouts: args.rollouts,
                steps: args.steps,
                seconds: secs,
                rollouts_per_s: args.rollouts as f64 / secs,
                rollout_steps_per_s: rs,
                timing,
                warmup_timing: warm,
                best_rollout: red.best.map(|b| b.1),
                diverged: red.diverged,
                validation,
                call_overhead,
            });
        }
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&records).map_err(|e| Error::Numerical {
            what: "bench JSON".into(),
            message: e.to_string(),
        })?;
        crate::output::write_text(path, &(text + "\n"))?;
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(m: f32) -> Score {
        Score {
            measure: m,
            time: 0.1,
            limit_margin: 0.5,
            flags: 0,
        }
    }

    #[test]
    fn blocks_are_the_workload_sequence() {
        let all = workload::styles(1000, 3, 1.7);
        let mut joined = block_styles(0, 333, 3, 1.7);
        joined.extend(block_styles(333, 1000, 3, 1.7));
        assert_eq!(all, joined);
    }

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
