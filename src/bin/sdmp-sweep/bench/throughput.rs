//! The throughput benchmark: every engine on every workload, timed over the style
//! stream, one result line each (rollouts/s, rollout-steps/s = `rollouts * steps / s`,
//! the phase split, the adapter), the GPU's call overhead, the `--validate` line, and
//! the records `--json` writes.

use std::process::ExitCode;

use sdmp::arm::Arm;
use sdmp::engine::cpu::{CpuEngine, FinalPath};
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Engine, PhaseTiming, Problem};
use sdmp::model::Model;
use sdmp::task::{Naturalness, Target};
use sdmp::{Error, Result};

use super::overhead::{self, CallOverhead};
use super::setup;
use super::stream::{self, Reduction, Stream, Timed, BLOCK};
use super::validate::{self, Validation};
use super::{Args, BenchBackend};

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

/// What every engine of a run shares: the flags, the model, the arm and the stream.
struct Bench<'a> {
    args: &'a Args,
    model: &'a Model,
    model_name: &'a str,
    arm: &'a Arm,
    stream: Stream,
}

/// One workload as every engine sees it: the problem, its target and the naturalness
/// statistics (for `--validate`), and the CPU f32 best rollout (`Some` under `--validate`).
struct Workload<'a> {
    kind: WorkloadKind,
    problem: &'a Problem,
    target: Option<&'a Target>,
    stats: &'a Naturalness,
    cpu_best: Option<Option<usize>>,
}

impl Bench<'_> {
    /// Benches every engine (and, for `joint` on the CPU, the affine final-state form) on
    /// workload `kind`; each record comes with whether its validation passed.
    fn workload(
        &self,
        kind: WorkloadKind,
        engines: &mut [Box<dyn Engine>],
    ) -> Result<Vec<(Record, bool)>> {
        let args = self.args;
        let p = workload::problem(self.model, self.arm, kind, args.steps)?;
        let target = workload::target(self.model, self.arm, kind);
        let stats = Naturalness::from_styles(&self.model.styles)?;
        let cpu_best = if args.validate {
            let mut red = Reduction::default();
            self.stream
                .run(&mut CpuEngine::new(), &p, &mut |i0, _, s| {
                    red.add(i0, s);
                    Ok(())
                })?;
            Some(red.best.map(|b| b.1))
        } else {
            None
        };
        let w = Workload {
            kind,
            problem: &p,
            target: target.as_ref(),
            stats: &stats,
            cpu_best,
        };
        // W1 also on the affine final-state form (CPU): O(J D) per rollout, not O(T D J)
        let mut affine = CpuEngine::with_final_path(FinalPath::Affine);
        let with_affine = kind == WorkloadKind::Joint
            && matches!(args.backend, BenchBackend::Cpu | BenchBackend::All);
        let extra = with_affine.then_some(&mut affine as &mut dyn Engine);
        engines
            .iter_mut()
            .map(|e| e.as_mut())
            .chain(extra)
            .map(|e| self.engine(e, &w))
            .collect()
    }

    /// One engine on one workload: the timed stream (validated block by block under
    /// `--validate`), its result line, the GPU's call overhead and the validation line.
    fn engine(&self, e: &mut dyn Engine, w: &Workload<'_>) -> Result<(Record, bool)> {
        let args = self.args;
        let info = e.info();
        let mut val: Option<Validation> = None;
        let mut cpu = CpuEngine::new();
        let Timed {
            reduction: red,
            seconds: secs,
            timing,
            warmup: warm,
        } = stream::timed(
            &mut *e,
            w.problem,
            self.stream,
            args.repeat,
            |i0, styles, scores| {
                if !args.validate {
                    return Ok(());
                }
                let v = validate::block(
                    &mut cpu, self.model, self.arm, w.problem, w.target, w.stats, i0, styles,
                    scores,
                )?;
                match &mut val {
                    Some(acc) => acc.merge(&v),
                    None => val = Some(v),
                }
                Ok(())
            },
        )?;
        let rs = args.rollouts as f64 * args.steps as f64 / secs;
        println!(
            "{:>3} {:<8} {:>10.3e} rollouts/s {:>10.3e} rollout-steps/s  ({:.3} ms: setup {:.3} upload {:.3} dispatch {:.3} readback {:.3}; warm-up setup {:.1} ms)  [{} / {}]",
            info.backend,
            w.kind.name(),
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
            let o = overhead::call_overhead(&mut *e, self.model, self.arm, w.kind, args.steps)?;
            overhead::print_overhead(&info.backend, w.kind, &o);
            o
        } else {
            Vec::new()
        };
        let mut passed = true;
        let validation = val.map(|mut v| {
            if let Some(cb) = w.cpu_best {
                v.same_best_style = red.best.map(|b| b.1) == cb;
            }
            passed = v.report();
            v
        });
        let record = Record {
            backend: info.backend,
            adapter: info.adapter,
            device_type: info.device_type,
            workload: w.kind.name().into(),
            model: self.model_name.to_string(),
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
        };
        Ok((record, passed))
    }
}

/// Runs the throughput benchmark of checked flags: exit 1 when a validation failed.
pub fn run(args: &Args) -> Result<ExitCode> {
    let (model, model_name) = setup::load_model(args)?;
    let arm = Arm::builtin();
    let kinds = setup::workload_kinds(args.workload, &model, &arm)?;
    let mut engines = setup::engines(args)?;
    println!(
        "model: {model_name}; arm: {} ({} joints); {} rollouts x {} steps",
        arm.name(),
        arm.dof(),
        args.rollouts,
        args.steps
    );
    let bench = Bench {
        args,
        model: &model,
        model_name: &model_name,
        arm: &arm,
        stream: Stream {
            n: args.rollouts,
            j: model.n_styles(),
            amp: stream::style_amplitude(&model),
            block: BLOCK,
        },
    };
    let mut records = Vec::new();
    let mut failed = false;
    for kind in kinds {
        for (record, passed) in bench.workload(kind, &mut engines)? {
            failed |= !passed;
            records.push(record);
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
