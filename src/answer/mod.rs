//! The answering layer: many targets in, one labelled [`SweepResult`] per target out, in
//! target order, to a [`Sink`]. The CLI (`sdmp-sweep sweep`) and the Python package
//! (`sdmp.sweep`, `StyleMap.query`) both call it; they keep only their flags, progress
//! display and writers.
//!
//! It decides the strategy ([`strategy`]):
//!
//! | strategy | when | how a target is answered |
//! |---|---|---|
//! | [`Strategy::Map`] | a style map is given | balls at rest: [`crate::map::StyleMap::query`], unmet ones the map's shared fallback, a block at a time ([`blocks::MapBlock`]); flying balls, one by one: [`crate::map::StyleMap::query_strike`], unmet ones the timing sweep ([`crate::map::StyleMap::query_strike_or_sweep`]); other strikes and free durations of balls at rest: the timing sweep; obstacles: the query's fallback sweep on an engine made on first need |
//! | [`Strategy::Shared`] | `Search::Shared`, or `Search::Auto` with two or more balls and no GPU asked for | balls: the shared search ([`crate::sweep::shared`]) from one cover table per situation ([`SharedTables`]), a block at a time ([`blocks::SharedBlock`]); obstacles: the sweep |
//! | [`Strategy::Sweep`] | otherwise | the sweep ([`crate::sweep::sweep`]) on the engine |
//!
//! and labels every result ([`SweepResult::new`] already made `met` honest: a target out
//! of the arm's reach is never met): the model's and the arm's labels, the situation and
//! its setup, and where the inputs came from.
//!
//! Where the models come from: [`source`].

pub mod blocks;
pub mod source;

use std::sync::{Arc, Mutex};

pub use source::{
    absolute, builtin_demos, builtin_kind, learn_default, load_map, ArmSpec, ExecutionSpec, Source,
    Sources,
};

use crate::arm::Arm;
use crate::engine::{self, BackendChoice, Engine, RolloutSetup};
use crate::io::target::Entry;
use crate::map::{LazyEngine, QueryOptions, StyleMap};
use crate::sweep::shared::SharedTables;
use crate::sweep::situation::{Situation, SituationSpec};
use crate::sweep::{self, Inputs, Progress, SetupReport, SweepConfig, SweepResult};
use crate::task::Target;
use crate::{Error, Result};
use blocks::{MapBlock, Run, SharedBlock};

/// How ball targets are searched, as asked for (`--search`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Search {
    /// `shared` for two or more balls unless the GPU is asked for, else `sweep`.
    #[default]
    Auto,
    /// Cover, refine and polish per target on the engine.
    Sweep,
    /// One cover table per situation, shared by every ball.
    Shared,
}

/// How the targets are answered (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// From a style map.
    Map,
    /// Balls by the shared search, obstacles by the sweep.
    Shared,
    /// Every target by the sweep.
    Sweep,
}

/// The strategy of a run: [`Strategy::Map`] with a map, else as `search` asks, `Auto`
/// being `Shared` for `n_balls >= 2` unless `backend` is the GPU.
pub fn strategy(has_map: bool, search: Search, n_balls: usize, backend: BackendChoice) -> Strategy {
    if has_map {
        return Strategy::Map;
    }
    let shared = match search {
        Search::Shared => true,
        Search::Sweep => false,
        Search::Auto => n_balls >= 2 && backend != BackendChoice::Gpu,
    };
    if shared {
        Strategy::Shared
    } else {
        Strategy::Sweep
    }
}

/// Progress of a block of targets answered in parallel: `inc` once per answered target
/// (from any thread), `finish` at the end.
pub trait BlockProgress: Sync {
    /// One more target of the block answered.
    fn inc(&self);
    /// The block is done.
    fn finish(&self);
}

/// A [`BlockProgress`] that shows nothing.
pub struct NoProgress;

impl BlockProgress for NoProgress {
    fn inc(&self) {}
    fn finish(&self) {}
}

/// A target's answer with what its writers need.
pub struct Answered<'a> {
    /// The labelled result.
    pub result: SweepResult,
    /// The model it was searched with.
    pub source: &'a Source,
    /// The rollout setup of its situation (the arm's joint order).
    pub setup: RolloutSetup,
    /// The arm.
    pub arm: &'a Arm,
}

/// Where the answers go, and the run's progress and interruption.
pub trait Sink {
    /// Whether to stop before the next target (e.g. Ctrl-C).
    fn interrupted(&self) -> bool {
        false
    }
    /// The progress of a block of `len` targets, `first..=last`, answered by `what`
    /// (`shared` or `map`).
    fn block(&self, what: &str, first: usize, last: usize, len: usize) -> Box<dyn BlockProgress> {
        let _ = (what, first, last, len);
        Box::new(NoProgress)
    }
    /// Target `index`'s own search starts (or its answer from a block is taken).
    fn search_started(&mut self, index: usize) {
        let _ = index;
    }
    /// Progress of target `index`'s own search.
    fn progress(&mut self, index: usize, p: Progress<'_>) {
        let _ = (index, p);
    }
    /// Target `index`'s own search has ended.
    fn search_ended(&mut self, index: usize) {
        let _ = index;
    }
    /// Target `index`'s answer, or why it failed. An error returned stops the run with it.
    fn answer(&mut self, index: usize, answer: Result<Answered<'_>>) -> Result<()>;
}

/// The settings of a run.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The search settings.
    pub cfg: SweepConfig,
    /// How balls are searched without a map.
    pub search: Search,
    /// Which engine rolls the styles out.
    pub backend: BackendChoice,
    /// Styles in each shared cover table (`None`: [`SweepConfig::shared_samples`]).
    pub shared_samples: Option<usize>,
    /// With a map: whether an unmet ball (and every obstacle) falls back to the full
    /// search; without, an obstacle is an error.
    pub no_fallback: bool,
}

/// What is asked: the targets in their situations, the map (if any), the models and the arm.
pub struct Question<'a> {
    /// Every target, with its entry's label for situation errors ([`situated`]).
    pub entries: &'a [(Entry, String)],
    /// The situation flags (win over the entries' keys, which win over the defaults).
    pub flags: &'a SituationSpec,
    /// The style map, which then supplies the model, the arm and the default situation.
    pub map: Option<&'a StyleMap>,
    /// The models.
    pub sources: Sources,
    /// The arm and its label.
    pub arm: (Arm, String),
    /// The arm's part of the results' `inputs` ([`ArmSpec::inputs`]).
    pub arm_inputs: Inputs,
}

/// The entries of one target file (or text) labelled `source` (`"<source>: <field>"`).
pub fn situated(entries: Vec<Entry>, source: &str) -> Vec<(Entry, String)> {
    entries
        .into_iter()
        .map(|e| {
            let field = format!("{source}: {}", e.field);
            (e, field)
        })
        .collect()
}

/// The arm and the models of a run from files: the map's arm and model with a map, else
/// `arm`'s (or the built-in arm) and the model file, the demonstrations, or the
/// built-in sets, in that order.
pub fn sources(
    map: Option<(&StyleMap, &std::path::Path)>,
    model: Option<&std::path::Path>,
    demos: Option<&std::path::Path>,
    arm: &ArmSpec,
) -> Result<((Arm, String), Sources)> {
    let (a, label) = match map {
        Some((m, _)) => {
            let mut a = m.arm().clone();
            arm.execution.apply(&mut a)?;
            (a, m.file().arm.label.clone())
        }
        None => arm.load_or_builtin()?,
    };
    let sources = match (map, model, demos) {
        (Some((m, p)), _, _) => Sources::one(Source::of_map(m, p, &a)?),
        (None, Some(p), _) => Sources::one(Source::model_file(p, &a)?),
        (None, None, Some(p)) => Sources::one(Source::demos(p, &a)?),
        (None, None, None) => Sources::builtin(),
    };
    Ok(((a, label), sources))
}

/// A run ready to answer its targets.
pub struct Answerer<'a> {
    q: Question<'a>,
    cfg: SweepConfig,
    strategy: Strategy,
    shared_samples: usize,
    no_fallback: bool,
    backend: BackendChoice,
    /// The engine of the sweeps (made up front where a target needs it for sure).
    engine: Option<Box<dyn Engine>>,
    /// The engine of a map's fallback sweeps, made on first need, and its note.
    lazy: LazyEngine<'static>,
    lazy_note: Arc<Mutex<Option<String>>>,
    /// The shared search's cover tables, one per situation.
    tables: SharedTables,
}

impl<'a> Answerer<'a> {
    /// Decides the strategy, checks the shared cover's size and opens the engine where
    /// one is needed for sure (not with a map, nor when the shared search answers every
    /// target). Returns the run and the engine's note (`auto`'s choice). `opts.cfg` is
    /// checked by the caller ([`SweepConfig::validate`]).
    pub fn new(q: Question<'a>, opts: Options) -> Result<(Answerer<'a>, Option<String>)> {
        let n_balls = q
            .entries
            .iter()
            .filter(|(e, _)| matches!(e.target, Target::Ball(_)))
            .count();
        let strategy = strategy(q.map.is_some(), opts.search, n_balls, opts.backend);
        let shared_samples = opts.shared_samples.unwrap_or(opts.cfg.shared_samples());
        if strategy == Strategy::Shared
            && (shared_samples == 0 || shared_samples > sweep::config::MAX_SAMPLES)
        {
            return Err(Error::invalid(
                "--shared-samples",
                format!("must be in 1..=2^24 (16777216), got {shared_samples}"),
            ));
        }
        let everything_shared = strategy == Strategy::Shared && n_balls == q.entries.len();
        let (engine, note) = if strategy == Strategy::Map || everything_shared {
            (None, None)
        } else {
            let (e, n) = engine::select_backend(opts.backend)?;
            (Some(e), n)
        };
        let lazy_note = Arc::new(Mutex::new(None));
        let cell = lazy_note.clone();
        let choice = opts.backend;
        let lazy = LazyEngine::new(move || {
            let (e, n) = engine::select_backend(choice)?;
            *cell.lock().unwrap_or_else(|p| p.into_inner()) = n;
            Ok(e)
        });
        let run = Answerer {
            q,
            cfg: opts.cfg,
            strategy,
            shared_samples,
            no_fallback: opts.no_fallback,
            backend: opts.backend,
            engine,
            lazy,
            lazy_note,
            tables: SharedTables::default(),
        };
        Ok((run, note))
    }

    /// The strategy chosen.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The note of the map's fallback engine (`auto`'s choice), once it was made.
    pub fn fallback_note(&self) -> Option<String> {
        self.lazy_note
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Answers every target not `done`, in target order, into `sink`; balls a block at a
    /// time where the strategy answers them in parallel. Returns whether the sink
    /// interrupted the run.
    pub fn run(&mut self, done: &[bool], sink: &mut dyn Sink) -> Result<bool> {
        let n = self.q.entries.len();
        let mut pre: Vec<Option<Result<Box<SweepResult>>>> = (0..n).map(|_| None).collect();
        for ti in 0..n {
            if sink.interrupted() {
                return Ok(true);
            }
            if done[ti] {
                continue;
            }
            self.fill_block(ti, done, &mut pre, sink);
            let answer = self.answer_one(ti, &mut pre, sink);
            sink.answer(ti, answer)?;
        }
        Ok(false)
    }

    /// Answers the block of balls from `ti` on when `ti` is a ball the strategy answers
    /// in blocks and no block has answered yet. A model that fails to load is reported
    /// by the target's own answer.
    fn fill_block(&mut self, ti: usize, done: &[bool], pre: &mut blocks::Pre, sink: &dyn Sink) {
        let target = &self.q.entries[ti].0.target;
        if pre[ti].is_some() || !matches!(target, Target::Ball(_)) {
            return;
        }
        let run = Run {
            entries: self.q.entries,
            done,
            flags: self.q.flags,
            cfg: &self.cfg,
        };
        let Ok(src) = self.q.sources.for_target(&self.q.arm.0, target) else {
            return;
        };
        match (self.strategy, self.q.map) {
            (Strategy::Shared, _) => SharedBlock {
                run: &run,
                src,
                arm: &self.q.arm.0,
                samples: self.shared_samples,
            }
            .fill(ti, &self.tables, pre, &|last, len| {
                sink.block("shared", ti, last, len)
            }),
            (Strategy::Map, Some(map)) => MapBlock {
                run: &run,
                map,
                src,
                fallback: !self.no_fallback,
            }
            .fill(ti, pre, &|last, len| sink.block("map", ti, last, len)),
            _ => {}
        }
    }

    /// Target `ti`'s answer: from its block, else its own search; labelled.
    fn answer_one(
        &mut self,
        ti: usize,
        pre: &mut blocks::Pre,
        sink: &mut dyn Sink,
    ) -> Result<Answered<'_>> {
        let (entry, field) = &self.q.entries[ti];
        let target = &entry.target;
        let arm = &self.q.arm.0;
        let src = self.q.sources.for_target(arm, target)?;
        let base = match self.q.map {
            Some(m) => m.situation(),
            None => Situation::default_for(&src.user)?,
        };
        let situation = base.resolve(Some((&entry.situation, field)), self.q.flags)?;
        let setup = src.fit.setup(&situation);
        sink.search_started(ti);
        let mut on_progress = |p: Progress<'_>| sink.progress(ti, p);
        let opts = QueryOptions::default();
        // A strike or a free duration: the sweep, with the timing search when the
        // duration is free (the map and the shared search answer balls at rest).
        let timed = situation.duration_range.is_some()
            || matches!(target, Target::Ball(b) if b.is_strike());
        // A flying ball with a map: the map's strike query (time-scaled warm starts),
        // then the timing sweep as its fallback.
        let flying = matches!(target, Target::Ball(b) if b.track.is_some());
        let mut situation = situation;
        let swept = match (self.q.map, pre[ti].take()) {
            (_, Some(r)) => r.map(|b| *b),
            (Some(m), None) if flying => {
                let answered = if self.no_fallback {
                    m.query_strike(target, &situation, &opts)
                } else {
                    m.query_strike_or_sweep(
                        target,
                        &situation,
                        &opts,
                        &mut self.lazy,
                        &self.cfg,
                        &mut on_progress,
                    )
                };
                answered.map(|(r, chosen)| {
                    situation = chosen;
                    r
                })
            }
            (Some(m), None) if self.no_fallback && !timed => match target {
                Target::Ball(_) => m.query(target, &setup, &opts),
                Target::Obstacle(_) => Err(Error::invalid(
                    "target",
                    "a style map answers ball targets; an obstacle needs fallback=True (the sweep)",
                )),
            },
            (Some(m), None) if !timed => m.query_or_sweep_lazy(
                target,
                &setup,
                &opts,
                &mut self.lazy,
                &self.cfg,
                &mut on_progress,
            ),
            // no map (or a strike or free duration without one): the sweep, timed when
            // the duration is free (`sweep_timed` is the plain sweep otherwise)
            _ => {
                let e = match &mut self.engine {
                    Some(e) => e,
                    None => self.engine.insert(engine::select_backend(self.backend)?.0),
                };
                let fit = &src.fit;
                sweep::strike::sweep_timed(
                    e.as_mut(),
                    &fit.fitted,
                    arm,
                    target,
                    &situation,
                    &|s| fit.setup(s),
                    &self.cfg,
                    &mut on_progress,
                )
                .map(|(r, chosen)| {
                    situation = chosen;
                    r
                })
            }
        };
        sink.search_ended(ti);
        let mut result = swept?;
        let setup = src.fit.setup(&situation);
        result.model = src.label.clone();
        result.arm = self.q.arm.1.clone();
        result.setup = SetupReport::from(&situation.setup());
        result.situation = Some(situation);
        let a = &self.q.arm_inputs;
        result.inputs = src.inputs.as_ref().map(|i| Inputs {
            arm_file: a.arm_file.clone(),
            base: a.base.clone(),
            tip: a.tip.clone(),
            ..i.clone()
        });
        Ok(Answered {
            result,
            source: src,
            setup,
            arm,
        })
    }
}

#[cfg(test)]
mod tests;
