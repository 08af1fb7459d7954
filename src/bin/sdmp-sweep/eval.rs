//! `sdmp-sweep eval`: every task measure of one style against a target file.
//!
//! Rolls the style out with the f64 reference path in a situation
//! ([`sdmp::sweep::situation`]): the sweep's default (the demonstrations' mean start and
//! goal, the nominal duration and tau) with `--style`, demonstration K's own with `--demo
//! K`; the target file's `start`/`goal`/`duration` keys replace parts of it per target,
//! and `--start`/`--goal`/`--duration`/`--tau` win over those. It runs the arm's FK
//! on every sample and prints, for each target in the file, the measure (ball: miss
//! distance; obstacle: clearance), its time and whether it is met, then the motion's
//! joint-limit margin and the style's naturalness (Mahalanobis distance to the
//! demonstrations' styles). Exit code 0 when every target is met, 2 when one is not.
//!
//! It also scores the style on the engine chosen by `--backend` (f32, the arithmetic of
//! `sweep`) and prints that engine's score per target next to the f64 measures, with the
//! backend and adapter. The exit code is decided by the f64 measures only.
//!
//! Every f64 measure comes from [`sdmp::measure`]; `--json` prints one object serialised
//! with serde, a non-finite number (no sample counted, never over the footprint) as `null`.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::arm::Arm;
use sdmp::engine::{self, BackendInfo, Batch, Objective, Problem, RolloutSetup, Score};
use sdmp::measure::{self, ser_finite, Measures};
use sdmp::model::Model;
use sdmp::task::{Naturalness, Target};
use sdmp::{Error, Result};

use crate::common::{parse_list, ArmArgs, BackendChoice, Fitted, SituationArgs};
use crate::demo_pick;
use sdmp::sweep::situation::Situation;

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
    /// Style s, J comma-separated numbers (dimensionless); rolled out in the sweep's default situation (the demos' mean start and goal, the nominal duration) unless the flags or the target file say otherwise.
    #[arg(
        long,
        value_name = "S1,S2,...",
        conflicts_with = "demo",
        required_unless_present = "demo",
        allow_hyphen_values = true
    )]
    pub style: Option<String>,
    /// Or demonstration K's own style, start, goal, tau and duration (K is a 1-based index, file-name order, never a file).
    #[arg(long, value_name = "K")]
    pub demo: Option<usize>,
    /// Integration step, s. Default: the demonstration's sample interval.
    #[arg(long, value_name = "DT")]
    pub dt: Option<f64>,
    /// The arm: --arm URDF [--base LINK] [--tip LINK].
    #[command(flatten)]
    pub arm: ArmArgs,
    /// The situation: flags win over the target file's keys, which win over the defaults.
    #[command(flatten)]
    pub situation: SituationArgs,
    /// Engine that also scores the style (f32, as `sweep` does); its score is printed
    /// next to the f64 reference measures, which alone decide the exit code.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Scores `style` on the engine of `choice`, one [`Score`] per target.
fn engine_scores(
    choice: BackendChoice,
    model: &Model,
    arm: &Arm,
    setup: &RolloutSetup,
    style: &[f64],
    targets: &[Target],
) -> Result<(BackendInfo, Vec<Score>)> {
    let (mut eng, note) = engine::select_backend(choice.into())?;
    if let Some(n) = note {
        eprintln!("{n}");
    }
    let styles: Vec<f32> = style.iter().map(|&v| v as f32).collect();
    let mut scores = Vec::with_capacity(targets.len());
    for t in targets {
        let problem = Problem::new(model, Some(arm), Objective::from(t), setup.clone())?;
        let s = eng.score(&problem, &Batch::new(&styles))?;
        scores.push(*s.first().ok_or_else(|| {
            Error::invalid("--backend", "the engine returned no score for the rollout")
        })?);
    }
    Ok((eng.info(), scores))
}

/// `eval --json`: one object, non-finite numbers as `null` (as in the result JSON).
#[derive(serde::Serialize)]
struct EvalJson<'a> {
    style: &'a [f64],
    duration: f64,
    samples: usize,
    /// The situation of the first target (each target carries its own too).
    situation: &'a Situation,
    targets: Vec<TargetJson<'a>>,
    #[serde(serialize_with = "ser_finite")]
    limit_margin: f64,
    #[serde(serialize_with = "ser_finite")]
    naturalness: f64,
    naturalness_demos: sdmp::task::DemoRange,
    naturalness_outside_demos: bool,
    all_met: bool,
    backend: &'a str,
    adapter: &'a str,
    device_type: &'a str,
    engine_score: Vec<EngineJson>,
}

/// The f64 measure of one target.
#[derive(serde::Serialize)]
struct TargetJson<'a> {
    /// The situation its motion was made in.
    situation: &'a Situation,
    kind: &'static str,
    /// `miss` or `clearance`.
    measure: &'static str,
    #[serde(serialize_with = "ser_finite")]
    value: f64,
    #[serde(serialize_with = "ser_finite")]
    time: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    margin: Option<f64>,
    /// Hit or cleared (the joint limits are reported separately).
    met: bool,
}

/// The engine's f32 score of one target.
#[derive(serde::Serialize)]
struct EngineJson {
    kind: &'static str,
    #[serde(serialize_with = "ser_finite")]
    measure: f64,
    #[serde(serialize_with = "ser_finite")]
    time: f64,
    #[serde(serialize_with = "ser_finite")]
    limit_margin: f64,
    diverged: bool,
}

fn measure_name(t: &Target) -> &'static str {
    match t {
        Target::Ball(_) => "miss",
        Target::Obstacle(_) => "clearance",
    }
}

/// The style to evaluate and the base situation (before the file and the flags).
fn style_and_base(a: &Args, model: &Model) -> Result<(Vec<f64>, Situation)> {
    let mut base = demo_pick::base_situation(a.demo, model)?;
    let style = match (&a.style, a.demo) {
        (Some(s), _) => {
            let s = parse_list("--style", s)?;
            if s.len() != model.n_styles() {
                return Err(Error::invalid(
                    "--style",
                    format!("expected {} values (J), got {}", model.n_styles(), s.len()),
                ));
            }
            s
        }
        (None, Some(k)) => demo_pick::demo_style(model, k),
        (None, None) => return Err(Error::invalid("--style", "give --style S1,... or --demo K")),
    };
    demo_pick::apply_dt(a.dt, &mut base)?;
    Ok((style, base))
}

/// One style measured against every target of a file: the f64 reference motion of each
/// distinct situation (`motions`), each target's measures and the index of its motion
/// (`reports`), and the engine's f32 score of each target (`scores`, by `info`).
struct Evaluated {
    style: Vec<f64>,
    naturalness: f64,
    demo_range: sdmp::task::DemoRange,
    motions: Vec<(Situation, measure::Motion)>,
    reports: Vec<(Target, Measures, usize)>,
    scores: Vec<Score>,
    info: BackendInfo,
}

/// Runs `sdmp-sweep eval`.
pub fn run(a: Args) -> Result<ExitCode> {
    let entries = sdmp::io::target::load_entries(&a.target)?;
    let (arm, _) = a.arm.load_or_builtin()?;
    let model = match (&a.model, &a.demos) {
        (Some(m), _) => Model::load(m)?,
        (None, Some(d)) => sdmp::answer::learn_default(d)?,
        (None, None) => {
            return Err(Error::invalid(
                "--model",
                "give --model FILE or --demos DIR",
            ))
        }
    };
    let ev = evaluate(&a, &model, &arm, entries)?;
    let all_met = ev.reports.iter().all(|(_, m, _)| m.task_met());
    if a.json {
        print_json(&ev, &arm, all_met)?;
    } else {
        print_text(&ev, &arm);
    }
    Ok(if all_met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

/// Measures the flags' style on every entry (one f64 motion per distinct situation,
/// usually one for the whole file), then scores the targets of each situation on the
/// engine.
fn evaluate(
    a: &Args,
    model: &Model,
    arm: &Arm,
    entries: Vec<sdmp::io::target::Entry>,
) -> Result<Evaluated> {
    let fit = Fitted::new(model, arm)?;
    let (style, base) = style_and_base(a, model)?;
    let flags = a.situation.spec_one()?;
    let stats = Naturalness::from_styles(&model.styles)?;
    let naturalness = stats.distance(&style);
    let demo_range = stats.demo_range(&model.styles);
    let mut motions: Vec<(Situation, measure::Motion)> = Vec::new();
    let mut reports: Vec<(Target, Measures, usize)> = Vec::with_capacity(entries.len());
    let mut setups: Vec<RolloutSetup> = Vec::new();
    for e in entries {
        let field = format!("{}: {}", a.target.display(), e.field);
        let sit = base.clone().resolve(Some((&e.situation, &field)), &flags)?;
        if let Some((lo, hi)) = sit.duration_range {
            return Err(sdmp::Error::invalid(
                format!("{field}.duration"),
                format!("[{lo}, {hi}] is a range for the search: eval measures one motion, give --duration SECONDS"),
            ));
        }
        let k = match motions.iter().position(|(s, _)| *s == sit) {
            Some(k) => k,
            None => {
                let setup = fit.setup(&sit);
                let m = measure::motion(&fit.fitted, arm, &setup, &style)?;
                motions.push((sit, m));
                setups.push(setup);
                motions.len() - 1
            }
        };
        let m = Measures::of_motion(Some(&motions[k].1), arm, &e.target, naturalness);
        reports.push((e.target, m, k));
    }
    let targets: Vec<Target> = reports.iter().map(|(t, _, _)| t.clone()).collect();
    let mut scores = Vec::with_capacity(targets.len());
    let mut info = None;
    for (k, setup) in setups.iter().enumerate() {
        let idx: Vec<usize> = (0..reports.len()).filter(|&i| reports[i].2 == k).collect();
        let ts: Vec<Target> = idx.iter().map(|&i| targets[i].clone()).collect();
        let (inf, sc) = engine_scores(a.backend, &fit.fitted, arm, setup, &style, &ts)?;
        info = Some(inf);
        for (i, s) in idx.into_iter().zip(sc) {
            scores.push((i, s));
        }
    }
    scores.sort_by_key(|(i, _)| *i);
    let scores: Vec<Score> = scores.into_iter().map(|(_, s)| s).collect();
    let info = info.ok_or_else(|| Error::invalid("--target", "no target"))?;
    Ok(Evaluated {
        style,
        naturalness,
        demo_range,
        motions,
        reports,
        scores,
        info,
    })
}

/// What both printers show beyond the evaluation itself: the first target's situation
/// and its sample count, the smallest limit margin over every motion, each target's
/// situation.
struct Shown<'a> {
    sit0: &'a Situation,
    n: usize,
    margin: f64,
    situations: Vec<&'a Situation>,
}

impl Evaluated {
    /// [`Shown`] of this evaluation on `arm`.
    fn shown(&self, arm: &Arm) -> Shown<'_> {
        let (sit0, motion) = &self.motions[0];
        Shown {
            sit0,
            n: motion.trajectory.len(),
            margin: self
                .motions
                .iter()
                .map(|(_, m)| m.limit_margin(arm))
                .fold(f64::INFINITY, f64::min),
            situations: self
                .reports
                .iter()
                .map(|(_, _, k)| &self.motions[*k].0)
                .collect(),
        }
    }
}

/// `--json`: the whole evaluation as one JSON document on stdout.
fn print_json(ev: &Evaluated, arm: &Arm, all_met: bool) -> Result<()> {
    let Shown {
        sit0,
        n,
        margin,
        situations,
    } = ev.shown(arm);
    let (style, naturalness, demo_range, info) =
        (&ev.style, ev.naturalness, ev.demo_range, &ev.info);
    let (reports, scores) = (&ev.reports, &ev.scores);
    let doc = EvalJson {
        style,
        duration: sit0.duration,
        samples: n,
        situation: sit0,
        targets: reports
            .iter()
            .zip(&situations)
            .map(|((t, m, _), sit)| TargetJson {
                situation: sit,
                kind: t.kind(),
                measure: measure_name(t),
                value: m.measure(),
                time: m.measure_time().unwrap_or(f64::NAN),
                radius: match t {
                    Target::Ball(b) => Some(b.radius),
                    Target::Obstacle(_) => None,
                },
                margin: match t {
                    Target::Obstacle(o) => Some(o.margin),
                    Target::Ball(_) => None,
                },
                met: m.task_met(),
            })
            .collect(),
        limit_margin: margin,
        naturalness,
        naturalness_demos: demo_range,
        naturalness_outside_demos: demo_range.outside(naturalness),
        all_met,
        backend: &info.backend,
        adapter: &info.adapter,
        device_type: &info.device_type,
        engine_score: reports
            .iter()
            .zip(scores)
            .map(|((t, _, _), s)| EngineJson {
                kind: t.kind(),
                measure: s.measure as f64,
                time: s.time as f64,
                limit_margin: s.limit_margin as f64,
                diverged: s.diverged(),
            })
            .collect(),
    };
    let text = serde_json::to_string_pretty(&doc)
        .map_err(|e| Error::invalid("eval", format!("could not serialise: {e}")))?;
    println!("{text}");
    Ok(())
}

/// The evaluation as text on stdout.
fn print_text(ev: &Evaluated, arm: &Arm) {
    let Shown {
        sit0,
        n,
        margin,
        situations,
    } = ev.shown(arm);
    let (style, naturalness, demo_range, info) =
        (&ev.style, ev.naturalness, ev.demo_range, &ev.info);
    let (reports, scores) = (&ev.reports, &ev.scores);
    println!(
        "style [{}], {} samples over {:.3} s, arm `{}`",
        style
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect::<Vec<_>>()
            .join(", "),
        n,
        sit0.duration,
        arm.name()
    );
    println!("situation: {}", sit0.summary());
    for ((t, m, _), sit) in reports.iter().zip(&situations) {
        if *sit != sit0 {
            println!("situation: {}", sit.summary());
        }
        let (value, time, met) = (
            m.measure(),
            m.measure_time().unwrap_or(f64::NAN),
            m.task_met(),
        );
        match t {
                Target::Ball(b) => println!(
                    "ball {:?} r = {} m: miss {:.4} m at t = {:.3} s -> {}",
                    b.position,
                    b.radius,
                    value,
                    time,
                    if met { "hit" } else { "missed" }
                ),
                Target::Obstacle(o) => println!(
                    "obstacle top z = {} m over [{}, {}] x [{}, {}], margin {} m: clearance {:.4} m at t = {:.3} s -> {}",
                    o.height,
                    o.footprint_min[0],
                    o.footprint_max[0],
                    o.footprint_min[1],
                    o.footprint_max[1],
                    o.margin,
                    value,
                    time,
                    if met { "cleared" } else { "not cleared" }
                ),
            }
    }
    println!("joint-limit margin {margin:.4} rad");
    println!(
        "naturalness (Mahalanobis distance to the demonstrations' styles) {naturalness:.3} ({}){}",
        demo_range.label(),
        if demo_range.outside(naturalness) {
            ", OUTSIDE the demos' range"
        } else {
            ""
        }
    );
    println!(
        "engine {} ({}, {}), f32:",
        info.backend, info.adapter, info.device_type
    );
    for ((t, _, _), s) in reports.iter().zip(scores) {
        println!(
            "  {} {} {:.4} m at t = {:.3} s, limit margin {:.4} rad{}",
            t.kind(),
            measure_name(t),
            s.measure,
            s.time,
            s.limit_margin,
            if s.diverged() { ", DIVERGED" } else { "" }
        );
    }
}
