//! `sdmp-sweep --target step.json --model gait.json --arm leg.urdf`: the step-over sweep of
//! a rhythmic model ([`sdmp::sweep::step`]): flags -> [`StepConfig`] -> one library call
//! per target -> `result.json`, `--trajectory` (the rhythmic rollout's CSV) and
//! `--export`.
//!
//! Exit codes as the discrete sweep: 0 every target cleared, 2 searched but some target
//! not cleared (the result says why: the highest clearance found), 1 bad input (a
//! discrete model, no leg, a flag of the discrete sweep only).

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use sdmp::arm::Arm;
use sdmp::model::ModelKind;
use sdmp::report::result::numbered;
use sdmp::rhythmic::RhythmicModel;
use sdmp::sweep::step::{self, StepConfig, StepSweep};
use sdmp::task::step_over::StepOver;
use sdmp::{Error, Result};

use super::{Args, Search};
use crate::common::BackendChoice;

/// The rhythmic model of `--model` (refusing a discrete one) or learned from `--demos`.
fn model(args: &Args) -> Result<RhythmicModel> {
    if let Some(p) = &args.model {
        if ModelKind::of_file(p)? == ModelKind::Discrete {
            return Err(Error::invalid(
                "--model",
                format!(
                    "a step_over target needs a rhythmic model: {}",
                    ModelKind::Discrete.refusal(p)
                ),
            ));
        }
        return crate::rhythmic::load_or_learn(true, p);
    }
    if let Some(d) = &args.demos {
        return crate::rhythmic::load_or_learn(false, d);
    }
    Err(Error::invalid(
        "--model",
        "a step_over target needs a rhythmic model, and the built-in demonstrations are \
         discrete: give --model FILE (`sdmp-sweep learn --rhythmic --demos \
         examples/demos/gait --out gait.json`) or --demos DIR of periodic demonstrations",
    ))
}

/// Refuses the flags that only the discrete sweep takes.
fn refuse_discrete_flags(args: &Args) -> Result<()> {
    let s = &args.situation;
    for (given, flag) in [
        (args.map.is_some(), "--map"),
        (args.resume, "--resume"),
        (args.shared_samples.is_some(), "--shared-samples"),
        (args.search != Search::Auto, "--search"),
        (s.start.is_some(), "--start"),
        (s.start_velocity.is_some(), "--start-velocity"),
        (s.goal.is_some(), "--goal"),
        (s.duration.is_some(), "--duration"),
        (s.tau.is_some(), "--tau"),
    ] {
        if given {
            return Err(Error::invalid(
                flag,
                "is for ball and obstacle targets (a discrete model); a step_over target \
                 takes --model, --arm, --period, --cycles, --samples/--min-samples, --seed, \
                 --out, --trajectory, --export, --plot and --view",
            ));
        }
    }
    if args.backend == BackendChoice::Gpu {
        return Err(Error::invalid(
            "--backend",
            "a step_over sweep runs on the CPU (f64 rollouts in their affine form, all \
             cores); give --backend cpu or auto",
        ));
    }
    if crate::output::is_jsonl(&args.out) {
        return Err(Error::invalid(
            "--out",
            "a step_over sweep writes one JSON file (.json or -), not .jsonl",
        ));
    }
    Ok(())
}

/// The absolute form of `p` for `inputs` (as given when it cannot be resolved).
fn absolute(p: &Path) -> String {
    std::fs::canonicalize(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}

/// One line of summary per target on stderr.
fn summary(r: &StepSweep) {
    let m = &r.best.measures;
    let head = if r.met {
        format!(
            "step_over CLEARED — clearance {:.1} mm (margin {:.1} mm) by the {} at t = {:.3} s, x = {:.3} m",
            1e3 * m.clearance,
            1e3 * r.target.margin,
            m.body.unwrap_or("-"),
            m.time,
            m.x
        )
    } else {
        format!(
            "step_over NOT CLEARED — {}",
            r.reason.as_deref().unwrap_or("")
        )
    };
    eprintln!(
        "{head}; naturalness {:.2} ({}); peak q'' {:.1} rad/s^2 (bar {:.1}); jerk ripple {:.3}",
        m.naturalness,
        r.demo_range.label(),
        m.peak_acceleration,
        m.acceleration_bar,
        m.jerk_ripple
    );
    let style: Vec<String> = r.best.style.iter().map(|v| format!("{v:.4}")).collect();
    eprintln!(
        "  height {} m over x {:?} m; period {:.4} s, {} cycles, dt {} s, measured from {:.3} s",
        r.target.height, r.target.x, r.period, r.cycles, r.dt, r.measured_from
    );
    eprintln!("  best style [{}] from {}", style.join(", "), r.best.stage);
    let stages: Vec<String> = r
        .stages
        .iter()
        .map(|s| format!("{} {} rollouts {:.3} s", s.name, s.rollouts, s.seconds))
        .collect();
    eprintln!(
        "  {} on cpu (f64 affine rollouts, {} threads)",
        stages.join(" | "),
        rayon::current_num_threads()
    );
}

/// Runs the step sweep for `targets` (read from a step target file).
pub fn run(args: &Args, targets: &[StepOver], t_start: Instant) -> Result<ExitCode> {
    refuse_discrete_flags(args)?;
    let cfg = StepConfig {
        period: args.period,
        cycles: args.cycles.unwrap_or(step::DEFAULT_CYCLES),
        samples: args.min_samples.min(args.samples),
        seed: args.seed,
        ..StepConfig::default()
    };
    cfg.validate()?;
    let model = model(args)?;
    let Some((arm, _label)) = args.arm.load()? else {
        return Err(Error::invalid(
            "--arm",
            "a step_over target needs a leg URDF with `knee` and `ankle` joints (e.g. \
             --arm examples/leg3.urdf); the built-in arm is an arm",
        ));
    };
    let order = arm.joint_order(&model.dof_names)?;
    let n = targets.len();
    let mut values = Vec::with_capacity(n);
    let mut drawn = Vec::new();
    let mut unmet = 0;
    let flag = crate::output::interrupt_flag();
    let stop = || flag.load(std::sync::atomic::Ordering::Relaxed);
    let mut interrupted = false;
    for (ti, target) in targets.iter().enumerate() {
        let found = if stop() {
            None
        } else {
            step::sweep_step_until(&model, &arm, target, &cfg, &stop)?
        };
        let Some(r) = found else {
            interrupted = true;
            if !args.quiet {
                eprintln!("target {}: interrupted (Ctrl-C) in its search", ti + 1);
            }
            values.push(serde_json::json!({
                "task": "step_over",
                "target_index": ti,
                "target": target,
                "met": false,
                "interrupted": true,
                "error": "interrupted (Ctrl-C) during this target's search; nothing of it is kept",
            }));
            break;
        };
        if !r.met {
            unmet += 1;
        }
        write_motion(args, &r, (&model, &arm), order.as_deref(), ti, n)?;
        if !args.quiet {
            summary(&r);
        }
        let mut v = serde_json::to_value(&r)
            .map_err(|e| Error::invalid("result", format!("could not serialise: {e}")))?;
        if let serde_json::Value::Object(o) = &mut v {
            o.insert("format_version".into(), sdmp::sweep::FORMAT_VERSION.into());
            o.insert(
                "inputs".into(),
                serde_json::json!({
                    "model_file": args.model.as_deref().map(absolute),
                    "demos": args.demos.as_deref().map(absolute),
                    "arm_file": args.arm.arm.as_deref().map(absolute),
                }),
            );
        }
        values.push(v);
        if args.view.is_some() && drawn.len() < crate::view::DEFAULT_MAX_TARGETS {
            drawn.push(r);
        }
    }
    let whole = if n == 1 {
        values.pop().unwrap_or_default()
    } else {
        serde_json::Value::Array(values)
    };
    let text = serde_json::to_string_pretty(&whole)
        .map_err(|e| Error::invalid("result", format!("could not serialise: {e}")))?;
    crate::output::write_text(&args.out, &(text + "\n"))?;
    if let (Some(p), false) = (&args.view, drawn.is_empty()) {
        crate::view::step_page_of_run(p, &drawn, n, &model, &arm)?;
    }
    if !args.quiet {
        if interrupted {
            eprintln!(
                "interrupted: {} of {n} targets searched",
                values_done(n, &whole)
            );
        } else if n > 1 {
            eprintln!("{} of {n} targets cleared", n - unmet);
        }
        eprintln!(
            "total {:.2} s (model, search and output); result: {}",
            t_start.elapsed().as_secs_f64(),
            args.out.display()
        );
    }
    Ok(if interrupted {
        ExitCode::from(130)
    } else if unmet > 0 {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

/// `--trajectory`, `--export` and `--plot` of target `ti` of `n`.
fn write_motion(
    args: &Args,
    r: &StepSweep,
    (model, arm): (&RhythmicModel, &Arm),
    order: Option<&[usize]>,
    ti: usize,
    n: usize,
) -> Result<()> {
    if let Some(p) = &args.trajectory {
        crate::rhythmic::write_rhythmic_csv(&numbered(p, ti, n), &r.motion)?;
    }
    if let Some(p) = &args.export {
        crate::view::export(
            &numbered(p, ti, n),
            &r.motion.trajectory,
            &crate::view::velocity_limits(arm, &r.dof_names, order),
            args.rate,
            args.strict_limits,
            Some((arm, order)),
        )?;
    }
    if let Some(p) = &args.plot {
        crate::view::step_plot(&numbered(p, ti, n), r, model, arm)?;
    }
    Ok(())
}

/// The targets searched to the end in the written result `whole` of `n` targets.
fn values_done(n: usize, whole: &serde_json::Value) -> usize {
    let done = |v: &serde_json::Value| v.get("best").is_some();
    match whole {
        serde_json::Value::Array(a) => a.iter().filter(|v| done(v)).count(),
        v if n == 1 => usize::from(done(v)),
        _ => 0,
    }
}
