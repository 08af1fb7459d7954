//! Ball targets answered a block at a time, in parallel over the block's targets on all
//! cores: from the shared search's cover table of each one's situation
//! ([`crate::sweep::shared`], one table per situation, kept in one [`SharedTables`]), or
//! from a style map ([`StyleMap::query`], then for an unmet ball the map's own shared
//! fallback, as [`StyleMap::query_or_sweep_lazy`] answers each: the same answers).
//!
//! A block is the next [`BLOCK`] ball targets from a given one on that are neither done
//! (already recorded) nor answered yet, in target order. One ball never depends on
//! another, so answering it in a block gives what answering it alone gives.

use rayon::prelude::*;

use super::source::Source;
use super::BlockProgress;
use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::io::target::Entry;
use crate::map::{QueryOptions, StyleMap};
use crate::sweep::shared::SharedCover;
use crate::sweep::shared::SharedTables;
use crate::sweep::situation::{Situation, SituationSpec};
use crate::sweep::{SweepConfig, SweepResult};
use crate::task::Target;
use crate::{Error, Result};

/// Ball targets answered together in one block.
pub const BLOCK: usize = 256;

/// Answers computed ahead of their turn, one slot per target (`None`: not yet); boxed,
/// so an empty slot costs a pointer-sized word or two, not a whole `SweepResult`, and
/// the slots of a run of many targets stay small next to the answers of one block.
pub type Pre = [Option<Result<Box<SweepResult>>>];

/// What every block of a run shares: the targets with their situation keys' labels,
/// which are done, the situation flags and the search settings.
pub struct Run<'a> {
    /// Every target, with the label of its entry (for situation errors).
    pub entries: &'a [(Entry, String)],
    /// Targets already answered before this run (skipped).
    pub done: &'a [bool],
    /// The situation flags (win over the entries' keys).
    pub flags: &'a SituationSpec,
    /// The search settings.
    pub cfg: &'a SweepConfig,
}

impl Run<'_> {
    /// The next [`BLOCK`] ball targets from `from` on that are neither done nor answered
    /// yet (`pre`), in target order.
    pub fn next_block(&self, pre: &Pre, from: usize) -> Vec<usize> {
        (from..self.entries.len())
            .filter(|&ti| {
                !self.done[ti]
                    && pre[ti].is_none()
                    && !self.timed(ti)
                    && matches!(self.target(ti), Target::Ball(b) if !b.is_strike())
            })
            .take(BLOCK)
            .collect()
    }

    /// Whether target `ti` leaves its duration to the search (its entry or the flags
    /// give a duration range): the timing search answers it ([`crate::sweep::strike`]).
    pub fn timed(&self, ti: usize) -> bool {
        self.flags.duration_range.is_some() || self.entries[ti].0.situation.duration_range.is_some()
    }

    fn target(&self, ti: usize) -> &Target {
        &self.entries[ti].0.target
    }

    /// Target `ti`'s situation over `base` (its entry's keys, then the flags).
    fn situation(&self, base: Situation, ti: usize) -> Result<Situation> {
        let (entry, field) = &self.entries[ti];
        base.resolve(Some((&entry.situation, field)), self.flags)
    }
}

/// One block of ball targets for the shared search.
pub struct SharedBlock<'a> {
    /// The run.
    pub run: &'a Run<'a>,
    /// The model (every ball of a block has the same: the swing set or the one given).
    pub src: &'a Source,
    /// The arm.
    pub arm: &'a Arm,
    /// Styles in each cover table.
    pub samples: usize,
}

impl SharedBlock<'_> {
    /// Answers the next [`BLOCK`] ball targets from `from` on that are not done yet, in
    /// parallel, from the cover table of each one's situation (built once, kept in
    /// `tables`), into `pre`. A target whose situation or table fails gets the error.
    pub fn fill(
        &self,
        from: usize,
        tables: &SharedTables,
        pre: &mut Pre,
        bar: &dyn Fn(usize, usize) -> Box<dyn BlockProgress>,
    ) {
        let run = self.run;
        // Balls with a hit-velocity constraint anywhere in the run: the tables build the
        // affine velocities up front.
        let vel = run
            .entries
            .iter()
            .any(|(e, _)| matches!(&e.target, Target::Ball(b) if b.hit_velocity.is_some()));
        let mut jobs: Vec<(usize, Result<std::sync::Arc<SharedCover>>)> = Vec::new();
        for ti in run.next_block(pre, from) {
            let table = (|| {
                let situation = run.situation(Situation::default_for(&self.src.user)?, ti)?;
                let setup = self.src.fit.setup(&situation);
                tables.get(&setup, run.cfg, || {
                    SharedCover::new(
                        &self.src.fit.fitted,
                        self.arm,
                        &setup,
                        run.cfg,
                        self.samples,
                        vel,
                    )
                })
            })();
            jobs.push((ti, table));
        }
        let last = jobs.last().map_or(from, |j| j.0);
        let bar = bar(last, jobs.len());
        let model = &self.src.fit.fitted;
        let answers: Vec<(usize, Result<SweepResult>)> = jobs
            .into_par_iter()
            .map(|(ti, table)| {
                let r = table.and_then(|t| t.sweep(model, self.arm, run.target(ti), run.cfg));
                bar.inc();
                (ti, r)
            })
            .collect();
        bar.finish();
        for (ti, r) in answers {
            pre[ti] = Some(r.map(Box::new));
        }
    }
}

/// One block of ball targets answered from a style map in parallel.
pub struct MapBlock<'a> {
    /// The run.
    pub run: &'a Run<'a>,
    /// The map.
    pub map: &'a StyleMap,
    /// The map's model.
    pub src: &'a Source,
    /// Whether an unmet query falls back to the shared search (else it is the answer).
    pub fallback: bool,
}

impl MapBlock<'_> {
    /// Answers the next [`BLOCK`] ball targets from `from` on that are not done yet, into
    /// `pre`, as [`StyleMap::query_or_sweep_lazy`] answers each (the same answers):
    /// every query in parallel, then the shared search's table of each situation that a
    /// query left unmet (built once, with all cores), then those fallbacks in parallel.
    pub fn fill(
        &self,
        from: usize,
        pre: &mut Pre,
        bar: &dyn Fn(usize, usize) -> Box<dyn BlockProgress>,
    ) {
        let run = self.run;
        let mut jobs: Vec<(usize, Result<RolloutSetup>)> = Vec::new();
        for ti in run.next_block(pre, from) {
            let setup = run
                .situation(self.map.situation(), ti)
                .map(|situation| self.src.fit.setup(&situation));
            jobs.push((ti, setup));
        }
        let last = jobs.last().map_or(from, |j| j.0);
        let bar = bar(last, jobs.len());
        let opts = QueryOptions::default();
        let fallback = self.fallback;
        let first: Vec<(usize, Result<RolloutSetup>, Result<SweepResult>)> = jobs
            .into_par_iter()
            .map(|(ti, setup)| {
                let r = match &setup {
                    Ok(s) => self.map.query(run.target(ti), s, &opts),
                    Err(e) => Err(Error::invalid("situation", e.to_string())),
                };
                if !fallback || r.as_ref().is_ok_and(|r| r.met) {
                    bar.inc();
                }
                (ti, setup, r)
            })
            .collect();
        let mut fallbacks = Vec::new();
        for (ti, setup, r) in first {
            match (setup, r) {
                (Ok(setup), Ok(r)) if fallback && !r.met => {
                    match self.map.prepare_fallback(&setup, run.cfg) {
                        Ok(()) => fallbacks.push((ti, setup, r)),
                        Err(e) => pre[ti] = Some(Err(e)),
                    }
                }
                (Err(e), _) => pre[ti] = Some(Err(e)),
                (Ok(_), r) => pre[ti] = Some(r.map(Box::new)),
            }
        }
        let answers: Vec<(usize, Result<SweepResult>)> = fallbacks
            .into_par_iter()
            .map(|(ti, setup, r)| {
                let a = self.map.fall_back_ball(r, run.target(ti), &setup, run.cfg);
                bar.inc();
                (ti, a)
            })
            .collect();
        bar.finish();
        for (ti, r) in answers {
            pre[ti] = Some(r.map(Box::new));
        }
    }
}
