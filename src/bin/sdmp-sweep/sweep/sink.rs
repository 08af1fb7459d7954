//! Where `sdmp-sweep sweep`'s answers go ([`sdmp::answer::Sink`]): the progress bars, the
//! per-target writers (`--trajectory`, `--export`, `--plot`), the summary on stderr and
//! the result records (`--out`, [`crate::output::Results`]); Ctrl-C stops the run
//! before the next target.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sdmp::answer::{self, Answered, BlockProgress, Source};
use sdmp::arm::Arm;
use sdmp::engine::RolloutSetup;
use sdmp::measure::{self, Motion};
use sdmp::report;
use sdmp::sweep::{Progress, SweepResult};
use sdmp::task::Target;
use sdmp::{Error, Result};

use super::Args;
use crate::output::Results;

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

/// A block's bar.
struct BlockBar(ProgressBar);

impl BlockProgress for BlockBar {
    fn inc(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// The payload of the unwind that leaves target `.0`'s search on Ctrl-C; caught by
/// [`run_interruptible`].
pub struct Interrupted(pub usize);

/// Runs `answerer` into `sink`; returns whether Ctrl-C stopped it. A Ctrl-C inside a
/// target's search leaves that search at its next progress event (a chunk of
/// rollouts) and records the target as interrupted (an error record, run again by
/// `--resume`), so the finished targets are written within a second of the signal.
pub fn run_interruptible(
    answerer: &mut sdmp::answer::Answerer<'_>,
    done: &[bool],
    sink: &mut CliSink<'_>,
) -> Result<bool> {
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        answerer.run(done, &mut *sink)
    }));
    match run {
        Ok(r) => r,
        Err(payload) => match payload.downcast::<Interrupted>() {
            Ok(i) => {
                if let Some(bar) = sink.bar.take() {
                    bar.finish_and_clear();
                }
                let ti = i.0;
                if !sink.args.quiet {
                    eprintln!("target {}: interrupted (Ctrl-C) in its search", ti + 1);
                }
                let e = Error::invalid(
                    "search",
                    "interrupted (Ctrl-C) during this target's search; nothing of it is kept",
                );
                sink.results.record_interrupted(ti, &sink.targets[ti], &e)?;
                Ok(true)
            }
            Err(other) => std::panic::resume_unwind(other),
        },
    }
}

/// The sink of `sdmp-sweep sweep`.
pub struct CliSink<'a> {
    /// The flags (writers' paths, `--quiet`).
    pub args: &'a Args,
    /// Every target.
    pub targets: &'a [Target],
    /// The records.
    pub results: Results,
    /// Whether progress bars are drawn.
    pub show: bool,
    /// Set by Ctrl-C.
    pub interrupted: Arc<AtomicBool>,
    /// The bar of the search running now.
    bar: Option<ProgressBar>,
    stage_now: String,
    /// The demonstrations' own motions per model (by label), for the plot (rolled out
    /// on first need).
    demo_motions: HashMap<String, Vec<Motion>>,
}

impl<'a> CliSink<'a> {
    /// A sink recording into `results`.
    pub fn new(
        args: &'a Args,
        targets: &'a [Target],
        results: Results,
        show: bool,
        interrupted: Arc<AtomicBool>,
    ) -> CliSink<'a> {
        CliSink {
            args,
            targets,
            results,
            show,
            interrupted,
            bar: None,
            stage_now: String::new(),
            demo_motions: HashMap::new(),
        }
    }

    /// Writes the trajectory, export and plot of target `ti`'s answer `res`.
    fn write(
        &mut self,
        ti: usize,
        res: &SweepResult,
        src: &Source,
        setup: &RolloutSetup,
        arm: &Arm,
    ) -> Result<()> {
        let args = self.args;
        let n_targets = self.targets.len();
        // The search measured the best style on the f64 path: reuse that motion.
        let best = res.best_motion.as_ref();
        if let (Some(p), Some(m)) = (&args.trajectory, best) {
            let mut extra = report::result::arm_columns(m);
            if let Some(tau) = report::result::torque_columns(
                arm,
                m,
                &src.user.dof_names,
                src.fit.order.as_deref(),
            ) {
                extra = extra.join(tau)?;
            }
            report::trajectory::write_csv(
                report::result::numbered(p, ti, n_targets),
                &sdmp::rollout::reordered(&m.trajectory, &src.user.dof_names)?,
                Some(&extra),
            )?;
        }
        if let (Some(p), Some(m)) = (&args.export, best) {
            crate::view::export(
                &report::result::numbered(p, ti, n_targets),
                &sdmp::rollout::reordered(&m.trajectory, &src.user.dof_names)?,
                &crate::view::velocity_limits(arm, &src.user.dof_names, src.fit.order.as_deref()),
                args.rate,
                args.strict_limits,
                Some((arm, src.fit.order.as_deref())),
            )?;
        }
        if let (Some(p), Some(m)) = (&args.plot, best) {
            let demos = self
                .demo_motions
                .entry(src.label.clone())
                .or_insert_with(|| {
                    let model = &src.fit.fitted;
                    (0..model.demos.len())
                        .filter_map(|k| {
                            let s = model.styles.get(k)?;
                            measure::motion(model, arm, setup, s).ok()
                        })
                        .collect()
                });
            let input = report::plot::PlotInput {
                target: &self.targets[ti],
                best: m,
                demos,
                joint_names: arm.joint_names(),
                measure_time: res.best.measures.measure_time(),
                arm: Some(arm),
                limb: report::plot::Limb::Arm,
            };
            report::plot::plot(report::result::numbered(p, ti, n_targets), &input)?;
        }
        Ok(())
    }
}

impl answer::Sink for CliSink<'_> {
    fn interrupted(&self) -> bool {
        self.interrupted.load(Ordering::Relaxed)
    }

    fn block(&self, what: &str, first: usize, last: usize, len: usize) -> Box<dyn BlockProgress> {
        let total = self.targets.len();
        Box::new(BlockBar(block_bar(
            self.show, what, first, last, total, len,
        )))
    }

    fn search_started(&mut self, ti: usize) {
        let bar = if self.show {
            ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} {msg:7} [{bar:30}] {pos}/{len} rollouts")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        let n_targets = self.targets.len();
        bar.set_prefix(if n_targets > 1 {
            format!("target {}/{}", ti + 1, n_targets)
        } else {
            "sweep".to_string()
        });
        self.stage_now.clear();
        self.bar = Some(bar);
    }

    fn progress(&mut self, ti: usize, p: Progress<'_>) {
        // Ctrl-C inside one target's search: leave the search at once (an unwind the
        // caller of `Answerer::run` catches, not a panic: no hook runs).
        if self.interrupted.load(Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Interrupted(ti)));
        }
        let Some(bar) = &self.bar else { return };
        if p.stage != self.stage_now {
            self.stage_now = p.stage.to_string();
            bar.set_message(self.stage_now.clone());
            bar.set_length(p.total as u64);
        }
        bar.set_position(p.done as u64);
    }

    fn search_ended(&mut self, _ti: usize) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }

    fn answer(&mut self, ti: usize, answer: Result<Answered<'_>>) -> Result<()> {
        let n_targets = self.targets.len();
        let (kept, failure): (Option<SweepResult>, Option<Error>) = match answer {
            Err(e) => (None, Some(e)),
            Ok(a) => {
                let Answered {
                    result: mut res,
                    source,
                    setup,
                    arm,
                } = a;
                report::result::record_relative_inputs(&mut res, &self.args.out);
                res.unreachable_reason = res
                    .unreachable_reason
                    .as_deref()
                    .map(crate::output::readable_numbers);
                let failure = self.write(ti, &res, source, &setup, arm).err();
                (Some(res), failure)
            }
        };
        if let (Some(res), false) = (&kept, self.args.quiet) {
            super::summary::summary(res, ti, n_targets);
        }
        // `--quiet` hides progress and summaries, never an error.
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
        self.results
            .record(ti, &self.targets[ti], kept.as_ref(), failure.as_ref())?;
        Ok(())
    }
}
