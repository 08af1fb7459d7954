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
//! written), 1 bad input or a target failed (the others are still written, see
//! [`crate::output::Results`]), 130 interrupted by Ctrl-C (what is done is written). A
//! target no motion can meet (the reach bound) is never `met`. Every output path is
//! checked before any work ([`crate::output::check_output`]).

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use sdmp::arm::Arm;
use sdmp::engine::{self, Engine};
use sdmp::io;
use sdmp::learn::{self, LearnConfig};
use sdmp::measure::{self, Motion};
use sdmp::model::Model;
use sdmp::report;
use sdmp::sweep::{self, SweepConfig, SweepResult};
use sdmp::task::Target;
use sdmp::{Error, Result};

use crate::common::{ArmArgs, BackendChoice, Fitted, SituationArgs};
use sdmp::sweep::situation::Situation;
use sdmp::sweep::SetupReport;

/// Flags of `sdmp-sweep sweep`.
#[derive(clap::Args, Debug, Default)]
pub struct Args {
    /// Target file: one target object or a JSON array of targets (ball or obstacle).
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
    /// Cover samples (low-discrepancy styles).
    #[arg(long, value_name = "N", default_value_t = sweep::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Smallest adaptive cover: grow from N0 by doubling up to --samples until the best
    /// cost stops improving (N0 >= --samples: a fixed cover of --samples).
    #[arg(long, value_name = "N0", default_value_t = sweep::DEFAULT_MIN_SAMPLES)]
    pub min_samples: usize,
    /// Cross-entropy refine rounds.
    #[arg(long, value_name = "K", default_value_t = 4)]
    pub rounds: usize,
    /// Distinct candidates refined and reported.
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
    /// is smaller).
    #[arg(long, value_name = "N")]
    pub shared_samples: Option<usize>,
    /// Result JSON (`-`: stdout); a name ending in `.jsonl` gets one line per finished target.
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
    /// Resample the `--export` at this rate, Hz (quintic Hermite through the rollout's
    /// samples; default: one point per rollout step).
    #[arg(long, value_name = "HZ", requires = "export")]
    pub rate: Option<f64>,
    /// A joint velocity over its URDF limit in the `--export` is an error (exit 1, the
    /// export not written), not a warning.
    #[arg(long, requires = "export")]
    pub strict_limits: bool,
    /// Draw the best motion (.png or .svg); with several targets, file K is `<stem>-K.<ext>`.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write a self-contained 3-D page of the result (`sdmp-sweep view`): the arm
    /// animated along the best motion, every target in one file.
    #[arg(long, value_name = "FILE")]
    pub view: Option<PathBuf>,
    /// No progress bar and no summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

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

/// Ball targets answered together from one shared cover table per situation.
const SHARED_BLOCK: usize = 256;

/// A model ready to sweep with, and how it was obtained.
struct Source {
    /// The model as given (the user's DoF order): situations are read in it.
    user: Model,
    /// The model fitted to the arm's joints.
    fit: Fitted,
    label: String,
    /// Where the model came from (`model_file` or `demos`), for the result's `inputs`.
    inputs: sweep::Inputs,
    /// The demonstrations' own motions, for the plot (rolled out lazily).
    demo_motions: Option<Vec<Motion>>,
}

/// The folder of a built-in demonstration set: `examples/demos/<kind>` under the current
/// directory, else under the source tree this binary was built from.
pub(crate) fn builtin_demos(kind: &str) -> Result<PathBuf> {
    let rel = Path::new("examples").join("demos").join(kind);
    if rel.is_dir() {
        return Ok(rel);
    }
    let abs = Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel);
    if abs.is_dir() {
        return Ok(abs);
    }
    Err(Error::invalid(
        "demonstrations",
        format!("the built-in set `{}` was not found (looked in ./{} and {}); pass --demos DIR or --model FILE", kind, rel.display(), abs.display()),
    ))
}

impl Source {
    fn new(user: Model, arm: &Arm, label: String, inputs: sweep::Inputs) -> Result<Source> {
        let fit = Fitted::new(&user, arm)?;
        Ok(Source {
            user,
            fit,
            label,
            inputs,
            demo_motions: None,
        })
    }
}

/// The next [`SHARED_BLOCK`] ball targets from `from` on that are neither done (`--resume`)
/// nor answered yet (`pre`), in target order.
fn next_block(
    targets: &[Target],
    done: &[bool],
    pre: &[Option<Result<SweepResult>>],
    from: usize,
) -> Vec<usize> {
    (from..targets.len())
        .filter(|&ti| !done[ti] && pre[ti].is_none() && matches!(targets[ti], Target::Ball(_)))
        .take(SHARED_BLOCK)
        .collect()
}

/// The progress bar of a block of `len` targets, `first..=last` of `total` (hidden
/// unless `show`).
fn block_bar(
    show: bool,
    what: &str,
    first: usize,
    last: usize,
    total: usize,
    len: usize,
) -> ProgressBar {
    let bar = if show {
        ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    let template = format!("{{prefix}} {what} [{{bar:30}}] {{pos}}/{{len}} targets");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(format!("targets {}-{}/{total}", first + 1, last + 1));
    bar
}

/// One block of ball targets for the shared search (`--search shared`).
struct SharedBlock<'a> {
    src: &'a Source,
    arm: &'a Arm,
    targets: &'a [Target],
    situated: &'a [(io::target::Entry, String)],
    flags: &'a sweep::SituationSpec,
    done: &'a [bool],
    cfg: &'a SweepConfig,
    samples: usize,
    show: bool,
}

impl SharedBlock<'_> {
    /// Answers the next [`SHARED_BLOCK`] ball targets from `from` on that are not done
    /// yet, in parallel, from the cover table of each one's situation (built once, kept
    /// in `tables`), into `pre`. A target whose situation or table fails gets the error.
    fn fill(
        &self,
        from: usize,
        tables: &mut Vec<sweep::shared::SharedCover>,
        pre: &mut [Option<Result<SweepResult>>],
    ) {
        let mut jobs: Vec<(usize, Result<usize>)> = Vec::new();
        for ti in next_block(self.targets, self.done, pre, from) {
            let (entry, field) = &self.situated[ti];
            let table = (|| -> Result<usize> {
                let situation = Situation::default_for(&self.src.user)?
                    .resolve(Some((&entry.situation, field)), self.flags)?;
                let setup = self.src.fit.setup(&situation);
                if let Some(i) = tables.iter().position(|t| *t.setup() == setup) {
                    return Ok(i);
                }
                let vel = self
                    .targets
                    .iter()
                    .any(|t| matches!(t, Target::Ball(b) if b.hit_velocity.is_some()));
                tables.push(sweep::shared::SharedCover::new(
                    &self.src.fit.fitted,
                    self.arm,
                    &setup,
                    self.cfg,
                    self.samples,
                    vel,
                )?);
                Ok(tables.len() - 1)
            })();
            jobs.push((ti, table));
        }
        let last = jobs.last().map_or(from, |j| j.0);
        let bar = block_bar(
            self.show,
            "shared",
            from,
            last,
            self.targets.len(),
            jobs.len(),
        );
        let tables: &[sweep::shared::SharedCover] = tables;
        let model = &self.src.fit.fitted;
        let answers: Vec<(usize, Result<SweepResult>)> = jobs
            .into_par_iter()
            .map(|(ti, table)| {
                let r = table
                    .and_then(|i| tables[i].sweep(model, self.arm, &self.targets[ti], self.cfg));
                bar.inc(1);
                (ti, r)
            })
            .collect();
        bar.finish_and_clear();
        for (ti, r) in answers {
            pre[ti] = Some(r);
        }
    }
}

/// One block of ball targets answered from a style map (`--map`) in parallel.
struct MapBlock<'a> {
    map: &'a sdmp::map::StyleMap,
    src: &'a Source,
    targets: &'a [Target],
    situated: &'a [(io::target::Entry, String)],
    flags: &'a sweep::SituationSpec,
    done: &'a [bool],
    cfg: &'a SweepConfig,
    show: bool,
}

impl MapBlock<'_> {
    /// Answers the next [`SHARED_BLOCK`] ball targets from `from` on that are not done
    /// yet, into `pre`, as [`sdmp::map::StyleMap::query_or_sweep_lazy`] answers each (the
    /// same answers): every query in parallel, then the shared search's table of each
    /// situation that a query left unmet (built once, with all cores), then those
    /// fallbacks in parallel.
    fn fill(&self, from: usize, pre: &mut [Option<Result<SweepResult>>]) {
        let mut jobs: Vec<(usize, Result<sdmp::engine::RolloutSetup>)> = Vec::new();
        for ti in next_block(self.targets, self.done, pre, from) {
            let (entry, field) = &self.situated[ti];
            let setup = self
                .map
                .situation()
                .resolve(Some((&entry.situation, field)), self.flags)
                .map(|situation| self.src.fit.setup(&situation));
            jobs.push((ti, setup));
        }
        let last = jobs.last().map_or(from, |j| j.0);
        let bar = block_bar(self.show, "map", from, last, self.targets.len(), jobs.len());
        let opts = sdmp::map::QueryOptions::default();
        let first: Vec<(
            usize,
            Result<sdmp::engine::RolloutSetup>,
            Result<SweepResult>,
        )> = jobs
            .into_par_iter()
            .map(|(ti, setup)| {
                let r = match &setup {
                    Ok(s) => self.map.query(&self.targets[ti], s, &opts),
                    Err(e) => Err(Error::invalid("situation", e.to_string())),
                };
                if r.as_ref().is_ok_and(|r| r.met) {
                    bar.inc(1);
                }
                (ti, setup, r)
            })
            .collect();
        let mut fallbacks = Vec::new();
        for (ti, setup, r) in first {
            match (setup, r) {
                (Ok(setup), Ok(r)) if !r.met => match self.map.prepare_fallback(&setup, self.cfg) {
                    Ok(()) => fallbacks.push((ti, setup, r)),
                    Err(e) => pre[ti] = Some(Err(e)),
                },
                (Err(e), _) => pre[ti] = Some(Err(e)),
                (Ok(_), r) => pre[ti] = Some(r),
            }
        }
        let answers: Vec<(usize, Result<SweepResult>)> = fallbacks
            .into_par_iter()
            .map(|(ti, setup, r)| {
                let a = self
                    .map
                    .fall_back_ball(r, &self.targets[ti], &setup, self.cfg);
                bar.inc(1);
                (ti, a)
            })
            .collect();
        bar.finish_and_clear();
        for (ti, r) in answers {
            pre[ti] = Some(r);
        }
    }
}

/// The model source of `target`: the one given for every target, else the built-in set
/// of the target's kind (learned on first use).
fn source_for<'a>(
    fixed: &'a mut Option<Source>,
    builtin: &'a mut HashMap<&'static str, Source>,
    arm: &Arm,
    target: &Target,
) -> Result<&'a mut Source> {
    Ok(match fixed.as_mut() {
        Some(s) => s,
        None => {
            let kind = if matches!(target, Target::Ball(_)) {
                "swing"
            } else {
                "reach"
            };
            if !builtin.contains_key(kind) {
                let dir = builtin_demos(kind)?;
                let model = learn_from(&dir)?;
                builtin.insert(
                    kind,
                    Source::new(
                        model,
                        arm,
                        format!("learned from the built-in `{kind}` set ({})", dir.display()),
                        sweep::Inputs {
                            demos: Some(absolute(&dir)),
                            ..Default::default()
                        },
                    )?,
                );
            }
            builtin
                .get_mut(kind)
                .ok_or_else(|| Error::invalid("demonstrations", "built-in set missing"))?
        }
    })
}

fn learn_from(path: &Path) -> Result<Model> {
    let demos = io::demos::load(path)?;
    Ok(learn::learn(&demos, &LearnConfig::default())?.0)
}

/// Runs `sdmp-sweep sweep`.
pub fn run(args: Args) -> Result<ExitCode> {
    let t_start = Instant::now();
    let mut targets: Vec<Target> = Vec::new();
    let mut situated: Vec<(io::target::Entry, String)> = Vec::new();
    for p in [&args.target, &args.targets].into_iter().flatten() {
        for e in io::target::load_entries(p)? {
            targets.push(e.target.clone());
            let field = format!("{}: {}", p.display(), e.field);
            situated.push((e, field));
        }
    }
    let flags = args.situation.spec()?;
    if targets.is_empty() {
        return Err(Error::invalid(
            "--target",
            "no target given (pass --target FILE or --targets FILE)",
        ));
    }
    let cfg = SweepConfig {
        samples: args.samples,
        min_samples: args.min_samples,
        rounds: args.rounds,
        top: args.top,
        seed: args.seed,
        ..SweepConfig::default()
    };
    cfg.validate()?;
    let inputs = [
        args.target.as_deref(),
        args.targets.as_deref(),
        args.model.as_deref(),
        args.demos.as_deref(),
        args.arm.arm.as_deref(),
        args.map.as_deref(),
    ];
    crate::output::check_output("--out", &args.out, &inputs)?;
    for (flag, p) in [
        ("--trajectory", &args.trajectory),
        ("--plot", &args.plot),
        ("--export", &args.export),
        ("--view", &args.view),
    ] {
        if let Some(p) = p {
            crate::output::check_output(flag, p, &inputs)?;
        }
    }
    if let Some(r) = args.rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(
                "--rate",
                format!("{r} is not a positive number of Hz"),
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
    let style_map = match &args.map {
        Some(p) => Some(crate::map::load_for_sweep(
            p,
            args.model.as_deref(),
            &args.arm,
        )?),
        None => None,
    };
    let (arm, arm_label): (Arm, String) = match &style_map {
        Some(m) => (m.arm().clone(), m.file().arm.label.clone()),
        None => args.arm.load_or_builtin()?,
    };
    // Models: one for all targets (--map / --model / --demos), or one per built-in set, learned once.
    let mut fixed: Option<Source> = match (&args.model, &args.demos) {
        _ if style_map.is_some() => style_map
            .as_ref()
            .map(|m| {
                let map_path = args.map.as_deref().unwrap_or(Path::new("map"));
                let label = format!("the model of the map {}", map_path.display());
                Source::new(
                    m.model().clone(),
                    &arm,
                    label,
                    sweep::Inputs {
                        map_file: Some(absolute(map_path)),
                        ..Default::default()
                    },
                )
            })
            .transpose()?,
        (Some(p), _) => Some(Source::new(
            Model::load(p)?,
            &arm,
            p.display().to_string(),
            sweep::Inputs {
                model_file: Some(absolute(p)),
                ..Default::default()
            },
        )?),
        (None, Some(p)) => Some(Source::new(
            learn_from(p)?,
            &arm,
            format!("learned from {}", p.display()),
            sweep::Inputs {
                demos: Some(absolute(p)),
                ..Default::default()
            },
        )?),
        (None, None) => None,
    };
    let mut builtin: HashMap<&'static str, Source> = HashMap::new();
    // With a map the engine is only needed for a fallback sweep: made on first use.
    let n_balls = targets
        .iter()
        .filter(|t| matches!(t, Target::Ball(_)))
        .count();
    let shared = style_map.is_none()
        && match args.search {
            Search::Shared => true,
            Search::Sweep => false,
            Search::Auto => n_balls >= 2 && args.backend != BackendChoice::Gpu,
        };
    let shared_samples = args.shared_samples.unwrap_or(cfg.shared_samples());
    if shared && (shared_samples == 0 || shared_samples > sweep::config::MAX_SAMPLES) {
        return Err(Error::invalid(
            "--shared-samples",
            format!("must be in 1..=2^24 (16777216), got {shared_samples}"),
        ));
    }
    let (mut eng, note): (Option<Box<dyn Engine>>, Option<String>) =
        if style_map.is_some() || (shared && n_balls == targets.len()) {
            (None, None)
        } else {
            let (e, n) = engine::select_backend(args.backend.into())?;
            (Some(e), n)
        };
    let choice: engine::BackendChoice = args.backend.into();
    let mut lazy = sdmp::map::LazyEngine::new(move || Ok(engine::select_backend(choice)?.0));
    let show = !args.quiet && std::io::stderr().is_terminal();
    if let (Some(n), false) = (&note, args.quiet) {
        eprintln!("{n}");
    }
    let mut results = crate::output::Results::open(&args.out, args.resume, note.clone())?;
    let interrupted = crate::output::interrupt_flag();
    let mut stopped = false;
    let n_targets = targets.len();
    // `--resume`: each record is used once, in target order.
    let done: Vec<bool> = targets.iter().map(|t| results.already_done(t)).collect();
    // Results of the shared search, computed a block of balls at a time.
    let mut pre: Vec<Option<Result<SweepResult>>> = (0..n_targets).map(|_| None).collect();
    let mut tables: Vec<sweep::shared::SharedCover> = Vec::new();
    for (ti, target) in targets.iter().enumerate() {
        if interrupted.load(std::sync::atomic::Ordering::Relaxed) {
            stopped = true;
            break;
        }
        if done[ti] {
            continue;
        }
        if shared && pre[ti].is_none() && matches!(target, Target::Ball(_)) {
            // A source that fails is reported by the target's own search below.
            if let Ok(src) = source_for(&mut fixed, &mut builtin, &arm, target) {
                let block = SharedBlock {
                    src,
                    arm: &arm,
                    targets: &targets,
                    situated: &situated,
                    flags: &flags,
                    done: &done,
                    cfg: &cfg,
                    samples: shared_samples,
                    show,
                };
                block.fill(ti, &mut tables, &mut pre);
            }
        }
        if let (Some(m), None, Target::Ball(_)) = (&style_map, &pre[ti], target) {
            if let Ok(src) = source_for(&mut fixed, &mut builtin, &arm, target) {
                let block = MapBlock {
                    map: m,
                    src,
                    targets: &targets,
                    situated: &situated,
                    flags: &flags,
                    done: &done,
                    cfg: &cfg,
                    show,
                };
                block.fill(ti, &mut pre);
            }
        }
        let mut kept: Option<SweepResult> = None;
        let failure: Option<Error> = (|| -> Result<()> {
            let src: &mut Source = source_for(&mut fixed, &mut builtin, &arm, target)?;
            let (entry, field) = &situated[ti];
            let base = match &style_map {
                Some(m) => m.situation(),
                None => Situation::default_for(&src.user)?,
            };
            let situation = base.resolve(Some((&entry.situation, field)), &flags)?;
            let setup = src.fit.setup(&situation);
            let bar = if show {
                ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr())
            } else {
                ProgressBar::hidden()
            };
            if let Ok(style) =
                ProgressStyle::with_template("{prefix} {msg:7} [{bar:30}] {pos}/{len} rollouts")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(if n_targets > 1 {
                format!("target {}/{}", ti + 1, n_targets)
            } else {
                "sweep".to_string()
            });
            let mut stage_now = String::new();
            let mut on_progress = |p: sweep::Progress<'_>| {
                if p.stage != stage_now {
                    stage_now = p.stage.to_string();
                    bar.set_message(stage_now.clone());
                    bar.set_length(p.total as u64);
                }
                bar.set_position(p.done as u64);
            };
            let swept = match &style_map {
                Some(_) if pre[ti].is_some() => pre[ti]
                    .take()
                    .unwrap_or_else(|| Err(Error::invalid("--map", "no map result"))),
                Some(m) => m.query_or_sweep_lazy(
                    target,
                    &setup,
                    &sdmp::map::QueryOptions::default(),
                    &mut lazy,
                    &cfg,
                    &mut on_progress,
                ),
                None if pre[ti].is_some() => pre[ti]
                    .take()
                    .unwrap_or_else(|| Err(Error::invalid("--search", "no shared result"))),
                None => {
                    let e = match &mut eng {
                        Some(e) => e,
                        None => eng.insert(engine::select_backend(args.backend.into())?.0),
                    };
                    let fitted = &src.fit.fitted;
                    sweep::sweep(
                        e.as_mut(),
                        fitted,
                        &arm,
                        target,
                        &setup,
                        &cfg,
                        &mut on_progress,
                    )
                }
            };
            bar.finish_and_clear();
            let mut res = swept?;
            res.model = src.label.clone();
            res.arm = arm_label.clone();
            res.setup = SetupReport::from(&situation.setup());
            res.situation = Some(situation);
            res.inputs = Some(sweep::Inputs {
                arm_file: args.arm.arm.as_deref().map(absolute),
                base: args.arm.base.clone(),
                tip: args.arm.tip.clone(),
                ..src.inputs.clone()
            });
            report::result::record_relative_inputs(&mut res, &args.out);
            // Honest verdict: a target no motion of the arm can meet is not met.
            res.met &= res.reachable;
            res.unreachable_reason = res
                .unreachable_reason
                .as_deref()
                .map(crate::output::readable_numbers);
            let res = kept.insert(res);
            // The sweep measured the best style on the f64 path: reuse that motion.
            let best = res.best_motion.as_ref();
            if let (Some(p), Some(m)) = (&args.trajectory, best) {
                report::trajectory::write_csv(
                    report::result::numbered(p, ti, n_targets),
                    &sdmp::rollout::reordered(&m.trajectory, &src.user.dof_names)?,
                    Some(&report::result::arm_columns(m)),
                )?;
            }
            if let (Some(p), Some(m)) = (&args.export, best) {
                crate::view::export(
                    &report::result::numbered(p, ti, n_targets),
                    &sdmp::rollout::reordered(&m.trajectory, &src.user.dof_names)?,
                    &crate::view::velocity_limits(&arm, &src.user, src.fit.order.as_deref()),
                    args.rate,
                    args.strict_limits,
                )?;
            }
            if let (Some(p), Some(m)) = (&args.plot, best) {
                if src.demo_motions.is_none() {
                    let model = &src.fit.fitted;
                    let motions = (0..model.demos.len())
                        .filter_map(|k| {
                            let s = model.styles.get(k)?;
                            measure::motion(model, &arm, &setup, s).ok()
                        })
                        .collect();
                    src.demo_motions = Some(motions);
                }
                let measure_time = res.best.measures.measure_time();
                let input = report::plot::PlotInput {
                    target,
                    best: m,
                    demos: src.demo_motions.as_deref().unwrap_or(&[]),
                    joint_names: arm.joint_names(),
                    measure_time,
                    arm: Some(&arm),
                };
                report::plot::plot(report::result::numbered(p, ti, n_targets), &input)?;
            }
            Ok(())
        })()
        .err();
        if !args.quiet {
            if let Some(res) = &kept {
                summary(res, ti, n_targets);
            }
            if let Some(e) = &failure {
                eprintln!(
                    "{}FAILED: {e}",
                    if n_targets > 1 {
                        format!("target {}/{}: ", ti + 1, n_targets)
                    } else {
                        String::new()
                    }
                );
            }
        }
        results.record(ti, target, kept.as_ref(), failure.as_ref())?;
    }
    results.finish(n_targets)?;
    if let Some(p) = &args.view {
        if let Err(e) = crate::view::page_of_run(p, results.recorded(), &args.out) {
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

/// `p` as an absolute path (made so against the current folder when it is relative), as
/// text for the result's `inputs`.
fn absolute(p: &Path) -> String {
    std::path::absolute(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}

fn mm(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.2} mm", x * 1e3),
        Some(x) if x == f64::INFINITY => "inf (never over the footprint)".into(),
        _ => "n/a".into(),
    }
}

fn summary(r: &SweepResult, i: usize, n: usize) {
    let head = if n > 1 {
        format!("target {}/{}: ", i + 1, n)
    } else {
        String::new()
    };
    let m = &r.best.measures;
    let what = match (m.hit, m.cleared) {
        (Some(h), _) => format!(
            "ball {} — miss {} at t = {:.3} s",
            if m.met {
                "HIT"
            } else if h && m.feasible {
                "hit but velocity not met"
            } else if h {
                "hit but infeasible"
            } else {
                "MISSED"
            },
            mm(m.miss_distance),
            m.miss_time.unwrap_or(f64::NAN)
        ),
        (_, Some(c)) => format!(
            "obstacle {} — clearance {}",
            if !r.reachable {
                "NOT CLEARED (out of the arm's reach)"
            } else if m.met {
                "CLEARED"
            } else if c {
                "cleared but infeasible"
            } else {
                "NOT CLEARED"
            },
            mm(m.clearance)
        ),
        _ => String::new(),
    };
    let speed = match (m.hit_speed, m.velocity_met) {
        (Some(v), Some(ok)) => format!(
            "; tip speed {v:.2} m/s at the hit ({})",
            if ok {
                "velocity met"
            } else {
                "VELOCITY NOT MET"
            }
        ),
        (Some(v), None) => format!("; tip speed {v:.2} m/s at the hit"),
        _ => String::new(),
    };
    eprintln!(
        "{head}{what}{speed}; limit margin {:.3} rad; naturalness {:.2} ({}){}",
        m.limit_margin,
        m.naturalness,
        r.naturalness_demos.label(),
        if r.naturalness_outside_demos {
            ", OUTSIDE the demos' range"
        } else {
            ""
        }
    );
    if let Some(s) = &r.situation {
        eprintln!("  situation: {}", s.summary());
    }
    if let Some(reason) = &r.unreachable_reason {
        if r.met {
            eprintln!("  note: {reason}");
        } else {
            eprintln!("  out of reach: {reason}");
        }
    }
    let style: Vec<String> = r.best.style.iter().map(|v| format!("{v:.4}")).collect();
    eprintln!(
        "  best style [{}] from {}; {} distinct candidate{}",
        style.join(", "),
        r.best.stage,
        r.top.len(),
        if r.top.len() == 1 { "" } else { "s" }
    );
    let st: Vec<String> = r
        .stages
        .iter()
        .map(|s| format!("{} {} rollouts {:.3} s", s.name, s.rollouts, s.seconds))
        .collect();
    eprintln!(
        "  {} on {} ({}, {})",
        st.join(" | "),
        r.backend.backend,
        r.backend.adapter,
        r.backend.device_type
    );
}
