//! `sdmp-sweep [sweep] --target T.json`: search style space for the motion that meets a
//! target (the default command).
//!
//! With no other files: the built-in arm (`examples/arm4.urdf`) and the built-in
//! demonstration set that fits the target's kind (`examples/demos/swing` for a ball,
//! `examples/demos/reach` for an obstacle), learned on the fly with the default settings.
//! `--model` or `--demos` replace the demonstrations for every target, `--arm` the arm.
//! Several targets (`--target` holding an array, or `--targets`) are swept one after
//! another with the same engine.
//!
//! Every target is swept in its situation ([`sdmp::sweep::situation`]): the
//! demonstrations' mean start and goal and the nominal duration by default, replaced per
//! field by the target's own `start`/`goal`/`duration` keys in the target file, and those
//! by `--start`/`--goal`/`--duration`/`--tau` (flags apply to every target). The
//! reachability check, the search and every measure use it; the summary and
//! `result.json` (`situation`) say where each part came from.
//!
//! Exit codes: 0 every target met, 2 some target not met (the best found is still
//! written; when it breaks an execution limit, the summary names the binding one, e.g.
//! `elbow torque 41.2 Nm > 38 Nm at t = 0.310 s`), 1 bad input or a target failed (the others are still written, see
//! [`crate::output::Results`]), 130 interrupted by Ctrl-C (what is done is written). A
//! target no motion can meet (the reach bound) is never `met`. Every output path is
//! checked before any work ([`crate::output::check_output`]).

mod sink;
mod step;
mod summary;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use sdmp::answer::{self, Answerer, Options, Question};
use sdmp::io;
use sdmp::io::target_file::TargetFile;
use sdmp::sweep::{self, SweepConfig};
use sdmp::task::Target;
use sdmp::{Error, Result};

use crate::common::{ArmArgs, BackendChoice, SituationArgs};

/// Flags of `sdmp-sweep sweep`.
#[derive(clap::Args, Debug, Default)]
pub struct Args {
    /// Target file: one target object or a JSON array of targets (ball or obstacle, for a
    /// discrete model; or step_over, for a rhythmic model: `sdmp::sweep::step`).
    #[arg(long, value_name = "FILE")]
    pub target: Option<PathBuf>,
    /// More targets (a file holding one target or an array), swept after `--target`.
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// A learned model (JSON) instead of learning from demonstrations.
    #[arg(long, value_name = "FILE", conflicts_with = "demos")]
    pub model: Option<PathBuf>,
    /// Demonstrations (folder of CSV or a JSON file) to learn from, for every target.
    #[arg(long, value_name = "DIR")]
    pub demos: Option<PathBuf>,
    /// A style map (`sdmp-sweep map`): answers balls from it (stage `map`), falling back
    /// to a local search and then the sweep; it supplies the model, arm and situation.
    #[arg(long, value_name = "FILE", conflicts_with = "demos")]
    pub map: Option<PathBuf>,
    /// The arm: --arm URDF [--base LINK] [--tip LINK].
    #[command(flatten)]
    pub arm: ArmArgs,
    /// The situation: flags win over the target file's keys, which win over the defaults.
    #[command(flatten)]
    pub situation: SituationArgs,
    /// Cover samples (low-discrepancy styles): 1..=2^24 (16777216), streamed.
    #[arg(long, value_name = "N", default_value_t = sweep::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Smallest adaptive cover: grow from N0 by doubling up to --samples until the best
    /// cost stops improving (N0 >= --samples: a fixed cover of --samples).
    #[arg(long, value_name = "N0", default_value_t = sweep::DEFAULT_MIN_SAMPLES)]
    pub min_samples: usize,
    /// Cross-entropy refine rounds (at most 100).
    #[arg(long, value_name = "K", default_value_t = 4)]
    pub rounds: usize,
    /// Distinct candidates refined and reported (1..=256).
    #[arg(long, value_name = "K", default_value_t = 5)]
    pub top: usize,
    /// Seed of the cover scrambling and the refine draws.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Which engine rolls the styles out.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// How ball targets are searched: `sweep` (cover, refine and polish per target on the
    /// engine), `shared` (one cover table per situation shared by every ball, then the
    /// polish per ball on all cores: `sdmp::sweep::shared`), `auto` (`shared` for two or
    /// more balls unless `--backend gpu`, else `sweep`). Obstacles always use the sweep.
    #[arg(long, value_enum, default_value_t = Search::Auto)]
    pub search: Search,
    /// Styles in the shared cover table (default: --min-samples, or --samples when that
    /// is smaller): 1..=2^20 (1048576), and the table (12 bytes per style per rollout
    /// sample) at most 1 GiB.
    #[arg(long, value_name = "N")]
    pub shared_samples: Option<usize>,
    /// Result JSON (`-`: stdout); a name ending in `.jsonl` gets one line per finished
    /// target, written and dropped (memory stays flat in the number of targets); any
    /// other name is written at the end and keeps every record's compact text until then
    /// (a few KB per target).
    #[arg(long, value_name = "FILE", default_value = "result.json")]
    pub out: PathBuf,
    /// With a `.jsonl` `--out`: skip the targets already recorded there, append the rest.
    #[arg(long)]
    pub resume: bool,
    /// Write the best motion as CSV (t, joints, `_dot`, `_ddot`, tip and elbow); with
    /// several targets, file K is `<stem>-K.<ext>`.
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Write the best motion as JointTrajectory-shaped JSON (`joint_names`, `points` with
    /// positions, velocities, accelerations, time_from_start), checked against the URDF's
    /// joint velocity limits; with several targets, file K is `<stem>-K.<ext>`.
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,
    /// Resample the `--export` at this rate, Hz, at most 100000 (quintic Hermite through
    /// the rollout's samples; default: one point per rollout step).
    #[arg(long, value_name = "HZ", requires = "export")]
    pub rate: Option<f64>,
    /// A joint velocity over its URDF limit in the `--export` is an error (exit 1, the
    /// export not written), not a warning. With execution limits (`--limits`,
    /// `--velocity-scale`, ...) every limit is checked on the exported points: position,
    /// velocity, acceleration, jerk, torque.
    #[arg(long, requires = "export")]
    pub strict_limits: bool,
    /// Draw the best motion (.png or .svg); with several targets, file K is `<stem>-K.<ext>`.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write a self-contained 3-D page of the result (`sdmp-sweep view`): the arm
    /// animated along the best motion, the first 200 targets in one file (the rest left
    /// out, named on stderr; `sdmp-sweep view --max-targets` draws up to 500).
    #[arg(long, value_name = "FILE")]
    pub view: Option<PathBuf>,
    /// A step_over target: the gait's period, s (default: the rhythmic model's nominal
    /// period).
    #[arg(long, value_name = "SECONDS")]
    pub period: Option<f64>,
    /// A step_over target: cycles rolled out from phase 0 on the cycle (> 1; the first is
    /// not measured; default 3).
    #[arg(long, value_name = "N")]
    pub cycles: Option<f64>,
    /// No progress bar and no summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Largest `--shared-samples` (2^20): the table holds every style's tip path; the
/// library also refuses a table over 1 GiB ([`sdmp::sweep::shared::MAX_TABLE_BYTES`]).
pub const MAX_SHARED_SAMPLES: usize = 1 << 20;
/// Largest `--rate`, Hz (a 1 s motion: 100 000 exported points).
pub const MAX_RATE: f64 = 1e5;

/// How ball targets are searched (`--search`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Search {
    /// `shared` for two or more balls unless `--backend gpu`, else `sweep`.
    #[default]
    Auto,
    /// Cover, refine and polish per target on the engine.
    Sweep,
    /// One cover table per situation, shared by every ball.
    Shared,
}

impl From<Search> for answer::Search {
    fn from(s: Search) -> Self {
        match s {
            Search::Auto => answer::Search::Auto,
            Search::Sweep => answer::Search::Sweep,
            Search::Shared => answer::Search::Shared,
        }
    }
}

/// Checks the flags that need no file read: the search settings, every output path
/// against the inputs ([`crate::output::check_output`]) and against the other outputs
/// ([`crate::output::check_distinct`]), `--rate` and `--plot`'s format.
fn check_flags(args: &Args, cfg: &SweepConfig) -> Result<()> {
    cfg.validate()?;
    let inputs = [
        args.target.as_deref(),
        args.targets.as_deref(),
        args.model.as_deref(),
        args.demos.as_deref(),
        args.arm.arm.as_deref(),
        args.map.as_deref(),
    ];
    let mut outputs = vec![("--out", args.out.as_path())];
    for (flag, p) in [
        ("--trajectory", &args.trajectory),
        ("--plot", &args.plot),
        ("--export", &args.export),
        ("--view", &args.view),
    ] {
        if let Some(p) = p {
            outputs.push((flag, p.as_path()));
        }
    }
    for (flag, p) in &outputs {
        crate::output::check_output(flag, p, &inputs)?;
    }
    crate::output::check_distinct(&outputs)?;
    if let Some(r) = args.rate {
        if !(r.is_finite() && r > 0.0 && r <= MAX_RATE) {
            return Err(Error::invalid(
                "--rate",
                format!("{r} is not a number of Hz in (0, {MAX_RATE}]"),
            ));
        }
    }
    if let Some(n) = args.shared_samples {
        if n == 0 || n > MAX_SHARED_SAMPLES {
            return Err(Error::invalid(
                "--shared-samples",
                format!("must be in 1..={MAX_SHARED_SAMPLES} (2^20), got {n}"),
            ));
        }
    }
    if let Some(p) = &args.plot {
        let ext = p
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if ext != "png" && ext != "svg" {
            return Err(Error::invalid(
                "--plot",
                format!("{}: expected a .png or .svg file name", p.display()),
            ));
        }
    }
    Ok(())
}

/// Refuses the step sweep's flags and a rhythmic `--model` for ball and obstacle targets.
fn discrete_model_only(args: &Args) -> Result<()> {
    for (given, flag) in [
        (args.period.is_some(), "--period"),
        (args.cycles.is_some(), "--cycles"),
    ] {
        if given {
            return Err(Error::invalid(
                flag,
                "is for a step_over target (a rhythmic model); ball and obstacle targets \
                 take --duration or --tau",
            ));
        }
    }
    if let Some(p) = &args.model {
        // Unreadable or not JSON: the model loader says so, as before.
        if let Ok(sdmp::model::ModelKind::Rhythmic) = sdmp::model::ModelKind::of_file(p) {
            return Err(Error::invalid(
                "--model",
                format!(
                    "a ball or obstacle target needs a discrete model (a rhythmic one sweeps \
                     step_over targets): {}",
                    sdmp::model::ModelKind::Rhythmic.refusal(p)
                ),
            ));
        }
    }
    Ok(())
}

/// Runs `sdmp-sweep sweep`.
pub fn run(args: Args) -> Result<ExitCode> {
    let t_start = Instant::now();
    let mut entries: Vec<(io::target::Entry, String)> = Vec::new();
    let mut steps = Vec::new();
    for p in [&args.target, &args.targets].into_iter().flatten() {
        let source = p.display().to_string();
        match io::target_file::load_any(p)? {
            TargetFile::Discrete(e) => entries.extend(answer::situated(e, &source)),
            TargetFile::Step(s) => steps.extend(s),
        }
    }
    let cfg = SweepConfig {
        samples: args.samples,
        min_samples: args.min_samples,
        rounds: args.rounds,
        top: args.top,
        seed: args.seed,
        ..SweepConfig::default()
    };
    if !steps.is_empty() {
        if !entries.is_empty() {
            return Err(Error::invalid(
                "--targets",
                "step_over targets (a rhythmic model) and ball/obstacle targets (a discrete \
                 model) cannot be swept in one run",
            ));
        }
        check_flags(&args, &cfg)?;
        return step::run(&args, &steps, t_start);
    }
    let targets: Vec<Target> = entries.iter().map(|(e, _)| e.target.clone()).collect();
    let flags = args.situation.spec()?;
    if targets.is_empty() {
        return Err(Error::invalid(
            "--target",
            "no target given (pass --target FILE or --targets FILE)",
        ));
    }
    check_flags(&args, &cfg)?;
    discrete_model_only(&args)?;
    // Opened (and a `.jsonl` locked) before any work: a second run streaming into the
    // same file is refused at once.
    let view_cap = if args.view.is_some() {
        crate::view::DEFAULT_MAX_TARGETS
    } else {
        0
    };
    let mut results = crate::output::Results::open(&args.out, args.resume, None, view_cap)?;
    let arm_spec = args.arm.spec()?;
    let style_map = match &args.map {
        Some(p) => Some(answer::load_map(p, args.model.as_deref(), &arm_spec)?),
        None => None,
    };
    if let (Some(n), false) = (
        style_map.as_ref().and_then(|m| m.interpolant_note()),
        args.quiet,
    ) {
        eprintln!("--map: {n}");
    }
    let map = style_map.as_ref().zip(args.map.as_deref());
    let (arm, sources) =
        answer::sources(map, args.model.as_deref(), args.demos.as_deref(), &arm_spec)?;
    let question = Question {
        entries: &entries,
        flags: &flags,
        map: style_map.as_ref(),
        sources,
        arm,
        arm_inputs: arm_spec.inputs(),
    };
    let options = Options {
        cfg,
        search: args.search.into(),
        backend: args.backend.into(),
        shared_samples: args.shared_samples,
        no_fallback: false,
    };
    let (mut answerer, note) = Answerer::new(question, options)?;
    let show = !args.quiet && std::io::stderr().is_terminal();
    if let (Some(n), false) = (&note, args.quiet) {
        eprintln!("{n}");
    }
    results.set_backend_choice(note.clone());
    let interrupted = crate::output::interrupt_flag();
    let mut sink = sink::CliSink::new(&args, &targets, results, show, interrupted);
    // `--resume`: each record is used once, in target order.
    let done: Vec<bool> = targets
        .iter()
        .map(|t| sink.results.already_done(t))
        .collect();
    let stopped = sink::run_interruptible(&mut answerer, &done, &mut sink)?;
    let results = sink.results;
    let n_targets = targets.len();
    results.finish(n_targets)?;
    if let Some(p) = &args.view {
        let page = results
            .for_view()
            .and_then(|(values, total)| crate::view::page_of_run(p, &values, total, &args.out));
        if let Err(e) = page {
            eprintln!("--view: {e}");
            return Ok(ExitCode::from(1));
        }
        if !args.quiet {
            eprintln!("3-D view: {}", p.display());
        }
    }
    if !args.quiet {
        if n_targets > 1 {
            eprintln!(
                "{} of {n_targets} targets met{}{}",
                results.met,
                if results.failed > 0 {
                    format!(", {} failed", results.failed)
                } else {
                    String::new()
                },
                if stopped {
                    "; interrupted (Ctrl-C)"
                } else {
                    ""
                }
            );
        }
        eprintln!(
            "total {:.2} s (learning, search and output); result: {}",
            t_start.elapsed().as_secs_f64(),
            args.out.display()
        );
    }
    Ok(results.exit_code(stopped))
}
