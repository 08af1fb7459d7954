//! `sdmp-sweep eval`: every task measure of one style against a target file.
//!
//! Rolls the style out with the f64 reference path (from the nominal demonstration's
//! start, goal, tau and duration, or demonstration K's with `--demo K`), runs the arm's FK
//! on every sample and prints, for each target in the file, the measure (ball: miss
//! distance; obstacle: clearance), its time and whether it is met, then the motion's
//! joint-limit margin and the style's naturalness (Mahalanobis distance to the
//! demonstrations' styles). Exit code 0 when every target is met, 2 when one is not.
//!
//! It also scores the style on the engine chosen by `--backend` (f32, the arithmetic of
//! `sweep`) and prints that engine's score per target next to the f64 measures, with the
//! backend and adapter. The exit code is decided by the f64 measures only.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::arm::Arm;
use sdmp::engine::{self, BackendInfo, Batch, Problem, RolloutSetup, Score};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec, StyleSchedule};
use sdmp::task::{self, Naturalness, Target};
use sdmp::{Error, Result};

use crate::common::{parse_list, BackendChoice};

/// Flags of `sdmp-sweep eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Target file (JSON): one target or an array (ball / obstacle, metres in the arm's base frame).
    #[arg(long, value_name = "FILE")]
    pub target: PathBuf,
    /// A learned model (JSON from `sdmp-sweep learn`).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with = "demos",
        required_unless_present = "demos"
    )]
    pub model: Option<PathBuf>,
    /// Or a folder of demonstrations to learn from first (learner defaults).
    #[arg(long, value_name = "DIR")]
    pub demos: Option<PathBuf>,
    /// Style s, J comma-separated numbers (dimensionless); rolled out from the nominal demo's start, goal, tau and duration.
    #[arg(
        long,
        value_name = "S1,S2,...",
        conflicts_with = "demo",
        required_unless_present = "demo",
        allow_hyphen_values = true
    )]
    pub style: Option<String>,
    /// Or demonstration K's own style, start, goal, tau and duration (1-based, file-name order).
    #[arg(long, value_name = "K")]
    pub demo: Option<usize>,
    /// Integration step, s. Default: the demonstration's sample interval.
    #[arg(long, value_name = "DT")]
    pub dt: Option<f64>,
    /// URDF of the arm (default: the built-in 4-DoF arm, examples/arm4.urdf).
    #[arg(long, value_name = "URDF")]
    pub arm: Option<PathBuf>,
    /// Base link of the chain in the URDF (default: its root link).
    #[arg(long, value_name = "LINK", requires = "arm")]
    pub base: Option<String>,
    /// Tip link of the chain in the URDF (default: its only leaf link).
    #[arg(long, value_name = "LINK", requires = "arm")]
    pub tip: Option<String>,
    /// Engine that also scores the style (f32, as `sweep` does); its score is printed
    /// next to the f64 reference measures, which alone decide the exit code.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn engine_choice(choice: BackendChoice) -> engine::BackendChoice {
    match choice {
        BackendChoice::Auto => engine::BackendChoice::Auto,
        BackendChoice::Gpu => engine::BackendChoice::Gpu,
        BackendChoice::Cpu => engine::BackendChoice::Cpu,
    }
}

/// Scores `style` on the engine of `choice`, one [`Score`] per target.
fn engine_scores(
    choice: BackendChoice,
    model: &Model,
    arm: &Arm,
    sp: &RolloutSpec,
    style: &[f64],
    targets: &[Target],
) -> Result<(BackendInfo, Vec<Score>)> {
    let (mut eng, note) = engine::select_backend(engine_choice(choice))?;
    if let Some(n) = note {
        eprintln!("{n}");
    }
    let setup = RolloutSetup {
        y0: sp.y0.clone(),
        goal: sp.goal.clone(),
        tau: sp.tau,
        dt: sp.dt,
        steps: sp.steps(),
    };
    let styles: Vec<f32> = style.iter().map(|&v| v as f32).collect();
    let mut scores = Vec::with_capacity(targets.len());
    for t in targets {
        let problem = Problem::new(
            model,
            Some(arm),
            sdmp::sweep::engine_objective(t),
            setup.clone(),
        )?;
        let s = eng.score(&problem, &Batch::new(&styles))?;
        scores.push(*s.first().ok_or_else(|| {
            Error::invalid("--backend", "the engine returned no score for the rollout")
        })?);
    }
    Ok((eng.info(), scores))
}

/// The measures of one target.
struct TargetReport {
    target: Target,
    outcome: task::Outcome,
}

fn spec(a: &Args, model: &Model) -> Result<RolloutSpec> {
    let mut sp = match a.demo {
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
        Some(k) => RolloutSpec::for_demo(model, k - 1)?,
        None => RolloutSpec::for_demo(model, model.nominal)?,
    };
    if let Some(s) = &a.style {
        let s = parse_list("--style", s)?;
        if s.len() != model.n_styles() {
            return Err(Error::invalid(
                "--style",
                format!("expected {} values (J), got {}", model.n_styles(), s.len()),
            ));
        }
        sp.style = StyleSchedule::Constant(s);
    }
    if let Some(dt) = a.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "--dt",
                format!("must be finite and > 0 s, got {dt}"),
            ));
        }
        sp.dt = dt;
    }
    sp.validate(model)?;
    Ok(sp)
}

fn fmt_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else if v.is_nan() {
        "null".into()
    } else if v > 0.0 {
        "\"inf\"".into()
    } else {
        "\"-inf\"".into()
    }
}

/// A JSON string literal.
fn json_str(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

/// Runs `sdmp-sweep eval`.
pub fn run(a: Args) -> Result<ExitCode> {
    let targets = sdmp::io::target::load(&a.target)?;
    let arm = match &a.arm {
        Some(p) => Arm::from_urdf_file(p, a.base.as_deref(), a.tip.as_deref())?,
        None => Arm::builtin(),
    };
    let model = match (&a.model, &a.demos) {
        (Some(m), _) => Model::load(m)?,
        (None, Some(d)) => {
            let demos = sdmp::io::demos::load(d)?;
            sdmp::learn::learn(&demos, &Default::default())?.0
        }
        (None, None) => {
            return Err(Error::invalid(
                "--model",
                "give --model FILE or --demos DIR",
            ))
        }
    };
    if model.dofs() != arm.dof() {
        return Err(Error::Dimension {
            what: format!("DoFs of the model vs joints of arm `{}`", arm.name()),
            expected: arm.dof(),
            got: model.dofs(),
        });
    }
    let sp = spec(&a, &model)?;
    let style = match &sp.style {
        StyleSchedule::Constant(s) => s.clone(),
        StyleSchedule::Keyframes(k) => k[0].style.clone(),
    };
    let traj = rollout(&model, &sp)?;
    let (info, scores) = engine_scores(a.backend, &model, &arm, &sp, &style, &targets)?;
    let n = traj.len();
    let mut elbow = Vec::with_capacity(n);
    let mut tip = Vec::with_capacity(n);
    let mut postures = Vec::with_capacity(n);
    for k in 0..n {
        let q = traj.position(k);
        let p = arm.fk(q);
        elbow.push(p.elbow);
        tip.push(p.tip);
        postures.push(q.to_vec());
    }
    let reports: Vec<TargetReport> = targets
        .into_iter()
        .map(|t| TargetReport {
            outcome: t.evaluate(&traj.t, &elbow, &tip),
            target: t,
        })
        .collect();
    let margin = task::limit_margin(arm.limits(), &postures);
    let naturalness = Naturalness::from_styles(&model.styles)?.distance(&style);
    let all_met = reports.iter().all(|r| r.outcome.met);

    if a.json {
        let items: Vec<String> = reports
            .iter()
            .map(|r| {
                let (name, threshold) = match &r.target {
                    Target::Ball(b) => ("miss", format!("\"radius\": {}", b.radius)),
                    Target::Obstacle(o) => ("clearance", format!("\"margin\": {}", o.margin)),
                };
                format!(
                    "{{\"kind\": \"{}\", \"measure\": \"{name}\", \"value\": {}, \"time\": {}, {threshold}, \"met\": {}}}",
                    r.target.kind(),
                    fmt_num(r.outcome.measure),
                    fmt_num(r.outcome.time),
                    r.outcome.met
                )
            })
            .collect();
        let engine_items: Vec<String> = reports
            .iter()
            .zip(&scores)
            .map(|(r, s)| {
                format!(
                    "{{\"kind\": \"{}\", \"measure\": {}, \"time\": {}, \"limit_margin\": {}, \"diverged\": {}}}",
                    r.target.kind(),
                    fmt_num(s.measure as f64),
                    fmt_num(s.time as f64),
                    fmt_num(s.limit_margin as f64),
                    s.diverged()
                )
            })
            .collect();
        println!(
            "{{\"style\": [{}], \"duration\": {}, \"samples\": {n}, \"targets\": [{}], \"limit_margin\": {}, \"naturalness\": {}, \"all_met\": {all_met}, \"backend\": {}, \"adapter\": {}, \"device_type\": {}, \"engine_score\": [{}]}}",
            style.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", "),
            sp.duration,
            items.join(", "),
            fmt_num(margin),
            fmt_num(naturalness),
            json_str(&info.backend),
            json_str(&info.adapter),
            json_str(&info.device_type),
            engine_items.join(", ")
        );
    } else {
        println!(
            "style [{}], {} samples over {:.3} s, arm `{}`",
            style
                .iter()
                .map(|v| format!("{v:.5}"))
                .collect::<Vec<_>>()
                .join(", "),
            n,
            sp.duration,
            arm.name()
        );
        for r in &reports {
            match &r.target {
                Target::Ball(b) => println!(
                    "ball {:?} r = {} m: miss {:.4} m at t = {:.3} s -> {}",
                    b.position,
                    b.radius,
                    r.outcome.measure,
                    r.outcome.time,
                    if r.outcome.met { "hit" } else { "missed" }
                ),
                Target::Obstacle(o) => println!(
                    "obstacle top z = {} m over [{}, {}] x [{}, {}], margin {} m: clearance {:.4} m at t = {:.3} s -> {}",
                    o.height,
                    o.footprint_min[0],
                    o.footprint_max[0],
                    o.footprint_min[1],
                    o.footprint_max[1],
                    o.margin,
                    r.outcome.measure,
                    r.outcome.time,
                    if r.outcome.met { "cleared" } else { "not cleared" }
                ),
            }
        }
        println!("joint-limit margin {margin:.4} rad");
        println!(
            "naturalness (Mahalanobis distance to the demonstrations' styles) {naturalness:.3}"
        );
        println!(
            "engine {} ({}, {}), f32:",
            info.backend, info.adapter, info.device_type
        );
        for (r, s) in reports.iter().zip(&scores) {
            let name = match &r.target {
                Target::Ball(_) => "miss",
                Target::Obstacle(_) => "clearance",
            };
            println!(
                "  {} {name} {:.4} m at t = {:.3} s, limit margin {:.4} rad{}",
                r.target.kind(),
                s.measure,
                s.time,
                s.limit_margin,
                if s.diverged() { ", DIVERGED" } else { "" }
            );
        }
    }
    Ok(if all_met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
