//! `sdmp-sweep rollout`: one style (or one demonstration's setup) -> trajectory CSV.
//!
//! By default (`--backend cpu`) the trajectory is the f64 reference rollout. With
//! `--backend gpu` (or `auto` finding an adapter) the positions are the GPU engine's f32
//! trajectory (the shader's arithmetic); velocities are then central finite differences
//! of those positions (one-sided at the ends). Style keyframes are f64-only.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::engine::{self, BackendInfo, Batch, Engine, Objective, Problem, RolloutSetup};
use sdmp::io::trajectory::write_csv;
use sdmp::model::Model;
use sdmp::rollout::{rollout, Keyframe, RolloutSpec, StyleSchedule, Trajectory};
use sdmp::{Error, Result};

use crate::common::{parse_list, BackendChoice};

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
    /// Goal g, one value per DoF (DoF units). Default: the demonstration's (--demo) or the nominal demo's goal.
    #[arg(long, value_name = "G1,...", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Start y0, one value per DoF (DoF units). Default: the demonstration's or the nominal demo's start.
    #[arg(long, value_name = "Y1,...", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Temporal scale tau, s. Default: the demonstration's or the model's nominal tau.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub tau: Option<f64>,
    /// Integration step, s. Default: the demonstration's sample interval.
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Duration, s. Default: the demonstration's duration scaled by tau.
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// URDF of the arm whose joints the DoFs are: adds tip_x..elbow_z columns (m) from its FK.
    #[arg(long, value_name = "URDF")]
    pub arm: Option<PathBuf>,
    /// Where to write the trajectory CSV (t, positions, velocities[, tip and elbow]; `-`: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Who integrates: `cpu` (default) is the f64 reference path. `gpu` takes the
    /// positions from the GPU engine's f32 trajectory (the shader's arithmetic), with
    /// velocities as central finite differences of those f32 positions (one-sided at the
    /// ends); `auto` does that when a GPU adapter exists, else falls back to f64. The
    /// backend and adapter are printed on stderr. `--keyframe` needs `cpu`.
    #[arg(long, value_enum, default_value_t = BackendChoice::Cpu)]
    pub backend: BackendChoice,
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

fn parse_keyframe(text: &str) -> Result<Keyframe> {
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

/// Validates the flags into a rollout spec for `model`.
pub fn spec(a: &Args, model: &Model) -> Result<RolloutSpec> {
    let base_index = match a.demo {
        Some(0) => return Err(Error::invalid("--demo", "K is 1-based (1..=M)")),
        Some(k) if k > model.demos.len() => {
            return Err(Error::invalid(
                "--demo",
                format!(
                    "K = {k} but the model has {} demonstrations",
                    model.demos.len()
                ),
            ))
        }
        Some(k) => k - 1,
        None => model.nominal,
    };
    let mut sp = RolloutSpec::for_demo(model, base_index)?;
    if let Some(s) = &a.style {
        sp.style = StyleSchedule::Constant(parse_list("--style", s)?);
    } else if !a.keyframe.is_empty() {
        sp.style = StyleSchedule::Keyframes(
            a.keyframe
                .iter()
                .map(|k| parse_keyframe(k))
                .collect::<Result<_>>()?,
        );
    } else if a.demo.is_none() {
        return Err(Error::invalid(
            "--style",
            "give --style S1,..., --keyframe T:S1,... or --demo K",
        ));
    }
    if let Some(g) = &a.goal {
        sp.goal = parse_list("--goal", g)?;
    }
    if let Some(y) = &a.start {
        sp.y0 = parse_list("--start", y)?;
    }
    if let Some(t) = a.tau {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::invalid(
                "--tau",
                format!("must be finite and > 0 s, got {t}"),
            ));
        }
        // same motion, time-scaled: duration and dt follow tau unless given
        let r = t / sp.tau;
        sp.duration *= r;
        sp.dt *= r;
        sp.tau = t;
    }
    if let Some(dt) = a.dt {
        sp.dt = dt;
    }
    if let Some(d) = a.duration {
        sp.duration = d;
    }
    for (flag, v) in [("--dt", sp.dt), ("--duration", sp.duration)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                flag,
                format!("must be finite and > 0 s, got {v}"),
            ));
        }
    }
    sp.validate(model).map_err(|e| match e {
        Error::Dimension {
            what,
            expected,
            got,
        } => Error::invalid(
            if what.contains("goal") {
                "--goal"
            } else if what.contains("start") {
                "--start"
            } else {
                "--style"
            },
            format!("expected {expected} values, got {got}"),
        ),
        other => other,
    })?;
    Ok(sp)
}

fn produced_by(info: &BackendInfo) -> String {
    format!(
        "trajectory from the {} engine, f32 ({}, {}); velocities by finite differences",
        info.backend, info.adapter, info.device_type
    )
}

/// Runs `sdmp-sweep rollout`.
pub fn run(a: Args) -> Result<ExitCode> {
    crate::output::check_output(
        "--out",
        &a.out,
        &[Some(a.model.as_path()), a.arm.as_deref()],
    )?;
    let model = Model::load(&a.model)?;
    let sp = spec(&a, &model)?;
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
    let extra = match &a.arm {
        None => None,
        Some(urdf) => {
            let arm = sdmp::arm::Arm::from_urdf_file(urdf, None, None)?;
            if arm.dof() != model.dofs() {
                return Err(Error::invalid(
                    "--arm",
                    format!(
                        "the arm has {} joints but the model has {} DoFs",
                        arm.dof(),
                        model.dofs()
                    ),
                ));
            }
            let motion = sdmp::measure::Motion::of_trajectory(&arm, traj.clone());
            Some(sdmp::io::result::arm_columns(&motion))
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
    Ok(ExitCode::SUCCESS)
}
