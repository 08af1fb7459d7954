//! `sdmp-sweep bench`: headless batch benchmark of the CPU and GPU engines.
//!
//! For each backend and workload (`joint` = integration only, W1; `ball` = W1 + the
//! built-in arm's FK + ball miss distance every step; `obstacle` = W1 + FK + forearm
//! clearance) it scores `--rollouts` styles over `--steps` steps, once to warm up (that
//! call carries the setup: device creation, pipeline compilation) and `--repeat` more
//! times, and prints the fastest: rollouts/s, rollout-steps/s (`rollouts * steps / s`),
//! the time split (setup, upload, dispatch, readback) and the adapter.
//!
//! `--validate` also scores the batch with the CPU f32 backend and the first 64 rollouts
//! with the f64 reference ([`sdmp::measure`], against the workload's target) and prints
//! the largest differences; it exits with status 1 when GPU vs CPU f32 exceeds 1e-5
//! relative (+1e-6 absolute) or any backend vs f64 exceeds 1e-4 (m or rad).
//!
//! The model: `--model FILE`, else one learned from `examples/demos/swing` when that
//! folder exists, else the synthetic 4-DoF model of `sdmp::engine::workload`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rayon::prelude::*;
use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::chunk::ChunkConfig;
use sdmp::engine::gpu::{GpuConfig, GpuEngine};
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine, PhaseTiming, Problem, Score};
use sdmp::measure;
use sdmp::model::Model;
use sdmp::task::{Naturalness, Target};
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
    /// All three.
    All,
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
    /// Rollouts per batch.
    #[arg(long, default_value_t = 65_536)]
    pub rollouts: usize,
    /// Steps per rollout.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Timed repetitions after the warm-up (the fastest is reported).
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
    /// GPU: at most this many rollouts per dispatch (default: from the adapter's limits).
    #[arg(long)]
    pub chunk: Option<usize>,
}

/// Differences found by `--validate`.
#[derive(Debug, Clone, Default, serde::Serialize)]
struct Validation {
    /// Largest |a - b| / max(|b|, 1e-6) of the measure vs the CPU f32 backend.
    vs_cpu_f32_max_rel: f64,
    /// Largest |a - b| of the measure vs the CPU f32 backend.
    vs_cpu_f32_max_abs: f64,
    /// Rollouts outside the tolerance |a - b| <= 1e-5 |b| + 1e-6.
    vs_cpu_f32_outside_tolerance: usize,
    /// Largest |a - b| of the limit margin vs the CPU f32 backend.
    vs_cpu_f32_margin_max_abs: f64,
    /// Rollouts whose divergence flag differs from the CPU f32 backend.
    vs_cpu_f32_flag_mismatches: usize,
    /// Whether the best (smallest-measure, non-diverged) style is the same.
    same_best_style: bool,
    /// Largest |a - b| of the measure vs the f64 reference (m for ball/obstacle, rad for joint).
    vs_f64_max_abs: f64,
    /// Rollouts compared against the f64 reference.
    f64_rollouts: usize,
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
    validation: Option<Validation>,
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

/// f64 reference measure of one style ([`sdmp::measure`]): the task measure against the
/// workload's target, or the final goal error for `joint`.
fn reference(
    model: &Model,
    arm: &Arm,
    p: &Problem,
    target: Option<&Target>,
    stats: &Naturalness,
    style: &[f32],
) -> Result<f64> {
    let style: Vec<f64> = style.iter().map(|&v| v as f64).collect();
    Ok(match target {
        None => measure::goal_error(
            &measure::trajectory(model, p.setup(), &style)?,
            &p.setup().goal,
        ),
        Some(t) => measure::reference_measures(model, arm, t, p.setup(), stats, &style).measure(),
    })
}

fn best_index(scores: &[Score]) -> Option<usize> {
    scores
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.diverged())
        .min_by(|a, b| a.1.measure.total_cmp(&b.1.measure))
        .map(|(i, _)| i)
}

fn compare(scores: &[Score], cpu: &[Score], refs: &[f64]) -> Validation {
    let mut v = Validation {
        same_best_style: best_index(scores) == best_index(cpu),
        f64_rollouts: refs.len(),
        ..Default::default()
    };
    for (a, b) in scores.iter().zip(cpu) {
        if a.flags != b.flags {
            v.vs_cpu_f32_flag_mismatches += 1;
            continue;
        }
        if a.diverged() {
            continue;
        }
        if a.measure != b.measure {
            let rel = ((a.measure - b.measure).abs() as f64 - 1e-6).max(0.0)
                / (b.measure.abs() as f64).max(1e-6);
            v.vs_cpu_f32_max_rel = v.vs_cpu_f32_max_rel.max(rel);
        }
        if a.limit_margin != b.limit_margin {
            v.vs_cpu_f32_margin_max_abs = v
                .vs_cpu_f32_margin_max_abs
                .max((a.limit_margin - b.limit_margin).abs() as f64);
        }
    }
    for (a, r) in scores.iter().zip(refs) {
        if a.diverged() || (a.measure.is_infinite() && r.is_infinite()) {
            continue;
        }
        v.vs_f64_max_abs = v.vs_f64_max_abs.max((a.measure as f64 - r).abs());
    }
    v
}

fn timed(
    engine: &mut dyn Engine,
    p: &Problem,
    batch: &Batch<'_>,
    repeat: usize,
) -> Result<(Vec<Score>, f64, PhaseTiming, PhaseTiming)> {
    let t0 = Instant::now();
    let scores = engine.score(p, batch)?;
    let _ = t0.elapsed();
    let warm = engine.timing();
    let mut best = (f64::INFINITY, PhaseTiming::default());
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let s = engine.score(p, batch)?;
        let secs = t.elapsed().as_secs_f64();
        if s.len() != scores.len() {
            return Err(Error::Numerical {
                what: "bench".into(),
                message: "repeated run returned a different count".into(),
            });
        }
        if secs < best.0 {
            best = (secs, engine.timing());
        }
    }
    Ok((scores, best.0, best.1, warm))
}

/// Runs `sdmp-sweep bench`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.rollouts == 0 {
        return Err(Error::invalid("--rollouts", "must be at least 1"));
    }
    if args.steps == 0 {
        return Err(Error::invalid("--steps", "must be at least 1"));
    }
    let (model, model_name) = load_model(&args)?;
    let arm = Arm::builtin();
    let kinds: Vec<WorkloadKind> = match args.workload {
        BenchWorkload::Joint => vec![WorkloadKind::Joint],
        BenchWorkload::Ball => vec![WorkloadKind::Ball],
        BenchWorkload::Obstacle => vec![WorkloadKind::Obstacle],
        BenchWorkload::All => vec![
            WorkloadKind::Joint,
            WorkloadKind::Ball,
            WorkloadKind::Obstacle,
        ],
    };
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
        };
        match GpuEngine::with_config(cfg) {
            Ok(g) => engines.push(Box::new(g)),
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
    let amp = style_amplitude(&model);
    let styles = workload::styles(args.rollouts, model.n_styles(), amp);
    let batch = Batch::new(&styles);
    let mut records = Vec::new();
    let mut failed = false;
    for kind in kinds {
        let p = workload::problem(&model, &arm, kind, args.steps)?;
        let (cpu_ref, refs) = if args.validate {
            let cpu = CpuEngine::new().score(&p, &batch)?;
            let m = args.rollouts.min(64);
            let target = workload::target(&model, &arm, kind);
            let stats = Naturalness::from_styles(&model.styles)?;
            let refs: Vec<f64> = (0..m)
                .into_par_iter()
                .map(|i| {
                    reference(
                        &model,
                        &arm,
                        &p,
                        target.as_ref(),
                        &stats,
                        &styles[i * p.n_styles()..(i + 1) * p.n_styles()],
                    )
                })
                .collect::<Result<_>>()?;
            (Some(cpu), refs)
        } else {
            (None, Vec::new())
        };
        for e in engines.iter_mut() {
            let info = e.info();
            let (scores, secs, timing, warm) = timed(e.as_mut(), &p, &batch, args.repeat)?;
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
            let validation = cpu_ref.as_ref().map(|cpu| {
                let v = compare(&scores, cpu, &refs);
                println!(
                    "    validate: vs CPU f32: measure max rel {:.3e} max abs {:.3e} ({} outside 1e-5 rel + 1e-6), margin max abs {:.3e}, flag mismatches {}, same best style {}; vs f64 ({} rollouts): max abs {:.3e}",
                    v.vs_cpu_f32_max_rel,
                    v.vs_cpu_f32_max_abs,
                    v.vs_cpu_f32_outside_tolerance,
                    v.vs_cpu_f32_margin_max_abs,
                    v.vs_cpu_f32_flag_mismatches,
                    v.same_best_style,
                    v.f64_rollouts,
                    v.vs_f64_max_abs
                );
                if v.vs_cpu_f32_outside_tolerance > 0 || v.vs_cpu_f32_flag_mismatches > 0 || !v.same_best_style || v.vs_f64_max_abs > 1e-4 {
                    println!("    validate: FAILED (tolerances: 1e-5 relative vs CPU f32, 1e-4 vs f64)");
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
                validation,
            });
        }
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&records).map_err(|e| Error::Numerical {
            what: "bench JSON".into(),
            message: e.to_string(),
        })?;
        std::fs::write(path, text).map_err(|e| Error::io(path, e))?;
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
