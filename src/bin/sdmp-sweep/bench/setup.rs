//! What a throughput run benches: the model (`--model`, the built-in swing set, or the
//! synthetic workload model), the workloads the model allows, and the engines of
//! `--backend` (the GPU one announced with its adapter, checks and pipeline cache).

use std::path::PathBuf;

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::chunk::ChunkConfig;
use sdmp::engine::gpu::pipeline::ShaderChecks;
use sdmp::engine::gpu::{GpuConfig, GpuEngine};
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::Engine;
use sdmp::model::Model;
use sdmp::{Error, Result};

use super::{Args, BenchBackend, BenchWorkload};

/// The model to bench and its name: `--model FILE`, else one learned from
/// `examples/demos/swing` when that folder exists, else the synthetic 4-DoF model.
pub fn load_model(args: &Args) -> Result<(Model, String)> {
    if let Some(p) = &args.model {
        return Ok((Model::load(p)?, p.display().to_string()));
    }
    let swing = PathBuf::from("examples/demos/swing");
    if swing.is_dir() {
        let m = sdmp::answer::learn_default(&swing)?;
        return Ok((m, format!("learned from {}", swing.display())));
    }
    Ok((
        workload::synthetic_model(),
        "synthetic 4-DoF (sdmp::engine::workload)".into(),
    ))
}

/// The workloads of `--workload` that `model` can run on `arm`: a model whose DoFs are
/// not the arm's joints runs `joint` only (with a notice under `--workload all`; asking
/// for `ball` or `obstacle` with it is an error).
pub fn workload_kinds(
    workload: BenchWorkload,
    model: &Model,
    arm: &Arm,
) -> Result<Vec<WorkloadKind>> {
    let mut kinds: Vec<WorkloadKind> = match workload {
        BenchWorkload::Joint => vec![WorkloadKind::Joint],
        BenchWorkload::Ball => vec![WorkloadKind::Ball],
        BenchWorkload::Obstacle => vec![WorkloadKind::Obstacle],
        BenchWorkload::Strike => vec![WorkloadKind::Strike],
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
        if workload != BenchWorkload::All {
            if kinds != [WorkloadKind::Joint] {
                return Err(Error::invalid(
                    "--model",
                    format!(
                        "{why}: the ball, obstacle and strike workloads need the arm; use --workload joint"
                    ),
                ));
            }
        } else {
            eprintln!("notice: {why}: benching the joint workload only (no arm)");
            kinds = vec![WorkloadKind::Joint];
        }
    }
    Ok(kinds)
}

/// The GPU engine's configuration from `--chunk`, `--in-flight` and `--shader-checks`.
fn gpu_config(args: &Args) -> GpuConfig {
    GpuConfig {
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
    }
}

/// The engines of `--backend`, CPU first. The GPU engine's adapter, runtime checks,
/// chunks in flight and pipeline cache are printed; with `--backend all` a missing GPU
/// is skipped with a notice, with `--backend gpu` it is an error.
pub fn engines(args: &Args) -> Result<Vec<Box<dyn Engine>>> {
    let mut engines: Vec<Box<dyn Engine>> = Vec::new();
    if matches!(args.backend, BenchBackend::Cpu | BenchBackend::All) {
        engines.push(Box::new(CpuEngine::new()));
    }
    if matches!(args.backend, BenchBackend::Gpu | BenchBackend::All) {
        match GpuEngine::with_config(gpu_config(args)) {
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
    Ok(engines)
}
