//! `sdmp-sweep rollout`: one style (or one demonstration's setup) -> trajectory CSV.
//!
//! The motion is made in a situation ([`sdmp::sweep::situation`]): with `--style` or
//! `--keyframe`, the sweep's default (the demonstrations' mean start and goal, the nominal
//! duration and tau, the model's step), so that a sweep's best style rolls out to the
//! sweep's motion; with `--demo K`, demonstration K's own. `--start`, `--goal`,
//! `--duration`/`--tau` replace parts of it (a duration alone time-scales the motion:
//! `tau = tau_base * duration / duration_base`), `--dt` the step.
//!
//! By default (`--backend cpu`) the trajectory is the f64 reference rollout. With
//! `--backend gpu` (or `auto` finding an adapter) the positions are the GPU engine's f32
//! trajectory (the shader's arithmetic); velocities are then central finite differences
//! of those positions (one-sided at the ends). Style keyframes are f64-only.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::engine::{self, BackendInfo, Batch, Engine, Objective, Problem, RolloutSetup};
use sdmp::model::{Model, ModelKind};
use sdmp::report::trajectory::write_csv;
use sdmp::rollout::{rollout, Keyframe, RolloutSpec, StyleSchedule, Trajectory};
use sdmp::{Error, Result};

use crate::common::{parse_list, ArmArgs, BackendChoice, Fitted, SituationArgs};
use crate::demo_pick;
use sdmp::sweep::situation::{Situation, FLAGS};

/// Flags of `sdmp-sweep rollout`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The learned model (JSON from `sdmp-sweep learn`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Style s, J comma-separated numbers (dimensionless), e.g. 0.3,-0.1,0.05.
    #[arg(long, value_name = "S1,S2,...", conflicts_with_all = ["demo", "keyframe"], allow_hyphen_values = true)]
    pub style: Option<String>,
    /// Reproduce demonstration K (1-based, file-name order): its style, start, goal, tau and duration.
    #[arg(long, value_name = "K", conflicts_with = "keyframe")]
    pub demo: Option<usize>,
    /// Style keyframe `TIME:S1,S2,...` (TIME in s from the start); repeat for a schedule,
    /// styles are blended linearly between keyframes and held outside them.
    #[arg(long, value_name = "T:S1,...", allow_hyphen_values = true)]
    pub keyframe: Vec<String>,
    /// The situation: --start, --goal, --duration / --tau.
    #[command(flatten)]
    pub situation: SituationArgs,
    /// Integration step, s. Default: the model's sample interval (with --demo K: demo K's).
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// The arm whose joints the DoFs drive (--arm URDF [--base LINK] [--tip LINK]): adds
    /// tip_x..elbow_z columns (m) from its FK.
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Where to write the trajectory CSV (t, positions, `_dot` velocities, `_ddot`
    /// accelerations[, tip and elbow]; `-`: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Who integrates: `cpu` (default) is the f64 reference path. `gpu` takes the
    /// positions from the GPU engine's f32 trajectory (the shader's arithmetic), with
    /// velocities as central finite differences of those f32 positions (one-sided at the
    /// ends); `auto` does that when a GPU adapter exists, else falls back to f64. The
    /// backend and adapter are printed on stderr. `--keyframe` needs `cpu`.
    #[arg(long, value_enum, default_value_t = BackendChoice::Cpu)]
    pub backend: BackendChoice,
    /// A rhythmic model's period, s (default: the nominal demonstration's).
    #[arg(long, value_name = "SECONDS")]
    pub period: Option<f64>,
    /// A period change while moving, `TIME:PERIOD` (s); repeat for a schedule, blended
    /// linearly between keyframes and held outside them (rhythmic models).
    #[arg(long, value_name = "T:P")]
    pub period_keyframe: Vec<String>,
    /// Cycles to roll out (rhythmic models; default 3).
    #[arg(long, value_name = "N")]
    pub cycles: Option<f64>,
    /// Phase at the start, rad (rhythmic models; default 0). Without --start the motion
    /// starts on the cycle at this phase.
    #[arg(long, value_name = "PHI0", allow_hyphen_values = true)]
    pub phase: Option<f64>,
    /// The cycle's anchor g, one value per DoF (rhythmic models; default the model's, the
    /// mean of the demonstrations' cycle centres).
    #[arg(long, value_name = "G1,...,GD", allow_hyphen_values = true)]
    pub anchor: Option<String>,
    /// Pass the style keyframes through a critically damped filter of this time constant,
    /// s (rhythmic models): a style change without an acceleration spike.
    #[arg(long, value_name = "SECONDS")]
    pub style_filter: Option<f64>,
}

impl Args {
    /// The flags only a rhythmic model takes, that are given.
    fn rhythmic_flags(&self) -> Vec<&'static str> {
        [
            (self.period.is_some(), "--period"),
            (!self.period_keyframe.is_empty(), "--period-keyframe"),
            (self.cycles.is_some(), "--cycles"),
            (self.phase.is_some(), "--phase"),
            (self.anchor.is_some(), "--anchor"),
            (self.style_filter.is_some(), "--style-filter"),
        ]
        .into_iter()
        .filter_map(|(given, flag)| given.then_some(flag))
        .collect()
    }
}

/// The f32 trajectory of the GPU engine for `sp` (constant style only), with finite
/// difference velocities and accelerations.
fn engine_trajectory(eng: &mut dyn Engine, model: &Model, sp: &RolloutSpec) -> Result<Trajectory> {
    let style = match &sp.style {
        StyleSchedule::Constant(s) => s,
        StyleSchedule::Keyframes(_) => {
            return Err(Error::invalid(
                "--keyframe",
                "style keyframes are rolled out by the f64 path only; use --backend cpu",
            ))
        }
    };
    let steps = sp.steps();
    let problem = Problem::new(
        model,
        None,
        Objective::Joint,
        RolloutSetup {
            y0: sp.y0.clone(),
            v0: sp.v0.clone(),
            goal: sp.goal.clone(),
            tau: sp.tau,
            dt: sp.dt,
            steps,
        },
    )?;
    let styles: Vec<f32> = style.iter().map(|&v| v as f32).collect();
    let y = eng
        .trajectories(&problem, &Batch::new(&styles), &[0])?
        .into_iter()
        .next()
        .ok_or_else(|| Error::invalid("--backend", "the engine returned no trajectory"))?;
    let d = model.dofs();
    let n = steps + 1;
    if y.len() != n * d {
        return Err(Error::Dimension {
            what: "engine trajectory".into(),
            expected: n * d,
            got: y.len(),
        });
    }
    let positions: Vec<f64> = y.iter().map(|&v| v as f64).collect();
    let velocities = finite_diff(&positions, n, d, sp.dt);
    let accelerations = finite_diff(&velocities, n, d, sp.dt);
    Ok(Trajectory {
        dof_names: model.dof_names.clone(),
        t: (0..n).map(|k| k as f64 * sp.dt).collect(),
        positions,
        velocities,
        accelerations,
    })
}

/// Central differences of `x[k][d]` (n samples, step dt), one-sided at the ends.
fn finite_diff(x: &[f64], n: usize, d: usize, dt: f64) -> Vec<f64> {
    let mut v = vec![0.0; n * d];
    if n < 2 {
        return v;
    }
    for k in 0..n {
        let (a, b, h) = if k == 0 {
            (0, 1, dt)
        } else if k == n - 1 {
            (n - 2, n - 1, dt)
        } else {
            (k - 1, k + 1, 2.0 * dt)
        };
        for j in 0..d {
            v[k * d + j] = (x[b * d + j] - x[a * d + j]) / h;
        }
    }
    v
}

pub(crate) fn parse_keyframe(text: &str) -> Result<Keyframe> {
    let (t, s) = text.split_once(':').ok_or_else(|| {
        Error::invalid(
            "--keyframe",
            format!("`{text}` is not TIME:S1,S2,... (e.g. 0.5:0.1,0.2)"),
        )
    })?;
    let time: f64 = t
        .trim()
        .parse()
        .map_err(|_| Error::invalid("--keyframe", format!("time `{t}` is not a number (s)")))?;
    Ok(Keyframe {
        time,
        style: parse_list("--keyframe", s)?,
    })
}

/// Validates the flags into a rollout spec for `model`, with its situation.
pub fn spec(a: &Args, model: &Model) -> Result<(RolloutSpec, Situation)> {
    let base = demo_pick::base_situation(a.demo, model)?;
    let mut sit = base.with(&a.situation.spec_one()?, FLAGS, "--")?;
    demo_pick::apply_dt(a.dt, &mut sit)?;
    let style = if let Some(s) = &a.style {
        StyleSchedule::Constant(parse_list("--style", s)?)
    } else if !a.keyframe.is_empty() {
        StyleSchedule::Keyframes(
            a.keyframe
                .iter()
                .map(|k| parse_keyframe(k))
                .collect::<Result<_>>()?,
        )
    } else if let Some(k) = a.demo {
        StyleSchedule::Constant(demo_pick::demo_style(model, k))
    } else {
        return Err(Error::invalid(
            "--style",
            "give --style S1,..., --keyframe T:S1,... or --demo K",
        ));
    };
    let sp = RolloutSpec {
        style,
        y0: sit.start.clone(),
        v0: sit.start_velocity.clone(),
        goal: sit.goal.clone(),
        tau: sit.tau,
        dt: sit.dt,
        duration: sit.duration,
    };
    sp.validate(model).map_err(|e| match e {
        Error::Dimension { expected, got, .. } => {
            Error::invalid("--style", format!("expected {expected} values, got {got}"))
        }
        other => other,
    })?;
    Ok((sp, sit))
}

fn produced_by(info: &BackendInfo) -> String {
    format!(
        "trajectory from the {} engine, f32 ({}, {}); velocities by finite differences",
        info.backend, info.adapter, info.device_type
    )
}

/// A keyframed rollout whose peak acceleration exceeds its keyframes' styles' by this
/// factor gets a warning.
const SPIKE_RATIO: f64 = 1.5;

/// Runs `sdmp-sweep rollout`.
pub fn run(a: Args) -> Result<ExitCode> {
    crate::output::check_output(
        "--out",
        &a.out,
        &[Some(a.model.as_path()), a.arm.arm.as_deref()],
    )?;
    if ModelKind::of_file(&a.model)? == ModelKind::Rhythmic {
        return crate::rhythmic::rollout(&a);
    }
    if let Some(flag) = a.rhythmic_flags().first() {
        return Err(Error::invalid(
            *flag,
            format!(
                "is for a rhythmic model, and {} is a discrete one",
                a.model.display()
            ),
        ));
    }
    let model = Model::load(&a.model)?;
    let (sp, sit) = spec(&a, &model)?;
    let traj = match a.backend {
        BackendChoice::Cpu => rollout(&model, &sp)?,
        choice => {
            if !a.keyframe.is_empty() {
                return Err(Error::invalid(
                    "--keyframe",
                    "style keyframes are rolled out by the f64 path only; use --backend cpu (the default)",
                ));
            }
            let (mut eng, note) = engine::select_backend(choice.into())?;
            if let Some(n) = note {
                eprintln!("{n}");
            }
            let info = eng.info();
            if info.backend == "gpu" {
                eprintln!("{}", produced_by(&info));
                engine_trajectory(eng.as_mut(), &model, &sp)?
            } else {
                eprintln!("trajectory from the f64 reference path (no GPU adapter)");
                rollout(&model, &sp)?
            }
        }
    };
    if let Some(c) = sdmp::rollout::style_change(&model, &sp, &traj)? {
        // A style change faster than the primitive can follow: say what it costs.
        if c.ratio() > SPIKE_RATIO {
            eprintln!(
                "warning: the style schedule peaks at {:.0} rad/s^2, {:.1}x the {:.0} rad/s^2 of its keyframes' styles held constant: a change over {:.3} s is fast against the primitive's response time 2 tau / alpha_z = {:.3} s; spread the change over several response times for a smooth motion",
                c.peak,
                c.ratio(),
                c.constant_peak,
                c.shortest_change,
                c.response_time
            );
        }
    }
    let extra = match a.arm.load()? {
        None => None,
        Some((arm, _)) => {
            // FK in the arm's joint order (by name, or by order for q1..qD models)
            let fit = Fitted::new(&model, &arm)?;
            let joints = match &fit.order {
                Some(_) => sdmp::rollout::reordered(&traj, &fit.fitted.dof_names)?,
                None => traj.clone(),
            };
            let motion = sdmp::measure::Motion::of_trajectory(&arm, joints);
            let cols = sdmp::report::result::arm_columns(&motion);
            match sdmp::report::result::torque_columns(
                &arm,
                &motion,
                &model.dof_names,
                fit.order.as_deref(),
            ) {
                Some(tau) => Some(cols.join(tau)?),
                None => Some(cols),
            }
        }
    };
    write_csv(&a.out, &traj, extra.as_ref())?;
    if sdmp::io::atomic::is_stdout(&a.out) {
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "wrote {} samples ({} s, dt {} s, tau {} s) to {}",
        traj.len(),
        sp.steps() as f64 * sp.dt,
        sp.dt,
        sp.tau,
        a.out.display()
    );
    println!("situation: {}", sit.summary());
    Ok(ExitCode::SUCCESS)
}
