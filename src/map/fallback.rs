//! The fallback chain of a map query: when [`StyleMap::query`] does not meet a target
//! (or the target is an obstacle, which has no map), the full search of style space.
//!
//! ```text
//! query_or_sweep(t)  = query(t)                                  when it meets t
//!                    = with_first(query(t), shared(t))           a ball: the shared search
//!                    = with_first(none, sweep(t))                an obstacle: the sweep on an engine
//! with_first(q, f)   = f's answer, or q's when rank_key(q) < rank_key(f); q's stages first
//! ```
//!
//! The shared search ([`crate::sweep::shared`]) answers from the cover table of the
//! query's situation, built once per `(situation, settings)` and kept in the map's
//! [`crate::sweep::shared::SharedTables`]. [`StyleMap::query_or_sweep_lazy`] makes the
//! sweep's engine only when an obstacle needs it ([`LazyEngine`]);
//! [`StyleMap::prepare_fallback`] and [`StyleMap::fall_back_ball`] let callers answer
//! balls in parallel.
//!
//! A flying ball ([`StyleMap::query_strike_or_sweep`]) falls back to the timing sweep
//! ([`crate::sweep::strike::sweep_timed`], on the lazy engine), as without a map:
//!
//! ```text
//! query_strike_or_sweep(t) = query_strike(t)                          when it meets t
//!                          = with_first(query_strike(t), sweep_timed(t))
//! ```

use std::sync::Arc;
use std::time::Instant;

use super::query::QueryOptions;
use super::StyleMap;
use crate::engine::{Engine, RolloutSetup};
use crate::sweep::report::SweepResult;
use crate::sweep::shared::SharedCover;
use crate::sweep::situation::Situation;
use crate::sweep::{self, rank, Progress, SweepConfig};
use crate::task::Target;
use crate::{Error, Result};

/// An engine for the fallback sweep, made by `make` on first use and kept for the next
/// ([`StyleMap::query_or_sweep_lazy`]): a query the map answers never opens a backend.
pub struct LazyEngine<'a> {
    engine: Option<Box<dyn Engine>>,
    make: Box<dyn FnMut() -> Result<Box<dyn Engine>> + 'a>,
}

impl<'a> LazyEngine<'a> {
    /// An engine that `make` will create when first needed.
    pub fn new(make: impl FnMut() -> Result<Box<dyn Engine>> + 'a) -> LazyEngine<'a> {
        LazyEngine {
            engine: None,
            make: Box::new(make),
        }
    }

    /// The engine, made now if it was not yet (a failed `make` is retried next time).
    pub fn get(&mut self) -> Result<&mut dyn Engine> {
        if self.engine.is_none() {
            self.engine = Some((self.make)()?);
        }
        match self.engine.as_deref_mut() {
            Some(e) => Ok(e),
            None => Err(Error::invalid("fallback engine", "was not made")),
        }
    }

    /// Whether the engine has been made.
    pub fn is_made(&self) -> bool {
        self.engine.is_some()
    }
}

impl StyleMap {
    /// [`StyleMap::query`], then, when it does not meet the target (or the target is an
    /// obstacle), [`StyleMap::fall_back`] to the full search (`engine` for an obstacle).
    pub fn query_or_sweep(
        &self,
        target: &Target,
        setup: &RolloutSetup,
        opts: &QueryOptions,
        engine: &mut dyn Engine,
        cfg: &SweepConfig,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<SweepResult> {
        match self.query_first(target, setup, opts)? {
            Ok(met) => Ok(met),
            Err(first) => self.fall_back(first, target, setup, engine, cfg, progress),
        }
    }

    /// [`StyleMap::query_or_sweep`] with an engine made only when a target needs the
    /// sweep ([`LazyEngine`]: made on the first fallback, kept for the next), as the
    /// CLI's `--map` loop and the Python binding answer target after target.
    pub fn query_or_sweep_lazy(
        &self,
        target: &Target,
        setup: &RolloutSetup,
        opts: &QueryOptions,
        engine: &mut LazyEngine<'_>,
        cfg: &SweepConfig,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<SweepResult> {
        match self.query_first(target, setup, opts)? {
            Ok(met) => Ok(met),
            // A ball falls back to the shared search, which needs no engine.
            Err(first) if matches!(target, Target::Ball(_)) => {
                self.fall_back_shared(first, target, setup, cfg)
            }
            Err(first) => self.fall_back(first, target, setup, engine.get()?, cfg, progress),
        }
    }

    /// A flying ball (`ball.track` given) in `situation` (model DoF order, its duration
    /// free when it has a `duration_range`): [`StyleMap::query_strike`], then, when that
    /// does not meet it, the timing sweep ([`crate::sweep::strike::sweep_timed`]) on
    /// `engine` (made on first need), as a strike is answered without a map; the better
    /// answer by the sweep's ranking is reported, with the query's stages first. Returns
    /// the result and the situation answered (the chosen duration and tau).
    pub fn query_strike_or_sweep(
        &self,
        target: &Target,
        situation: &Situation,
        opts: &QueryOptions,
        engine: &mut LazyEngine<'_>,
        cfg: &SweepConfig,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<(SweepResult, Situation)> {
        let (first, at) = self.query_strike(target, situation, opts)?;
        if first.met {
            return Ok((first, at));
        }
        let t = Instant::now();
        let (full, chosen) = sweep::strike::sweep_timed(
            engine.get()?,
            self.fitted_model(),
            self.arm(),
            target,
            situation,
            &|s| self.setup_for(s),
            cfg,
            progress,
        )?;
        let better = rank::rank_key(target, &first.best.measures)
            < rank::rank_key(target, &full.best.measures);
        let answered = if better { at } else { chosen };
        Ok((with_first(Some(first), full, target, t), answered))
    }

    /// Builds the shared search's cover table for `setup` under `cfg` now, if the map has
    /// none yet. Callers that answer many balls in parallel call it before a parallel
    /// [`StyleMap::fall_back_ball`], so that the table (built with all cores) is never
    /// made while other tasks wait on it.
    pub fn prepare_fallback(&self, setup: &RolloutSetup, cfg: &SweepConfig) -> Result<()> {
        self.shared_table(setup, cfg, false).map(|_| ())
    }

    /// The fallback of a ball whose query `first` ([`StyleMap::query`]) did not meet it:
    /// the shared search, as [`StyleMap::query_or_sweep_lazy`] does (so `query` then this
    /// gives the same answer). Answering balls in parallel, call
    /// [`StyleMap::prepare_fallback`] first.
    pub fn fall_back_ball(
        &self,
        first: SweepResult,
        target: &Target,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
    ) -> Result<SweepResult> {
        if !matches!(target, Target::Ball(_)) {
            return Err(Error::invalid(
                "map fallback",
                "the shared search answers ball targets; an obstacle needs the sweep",
            ));
        }
        self.fall_back_shared(Some(first), target, setup, cfg)
    }

    fn shared_table(
        &self,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
        vel: bool,
    ) -> Result<Arc<SharedCover>> {
        self.shared.get(setup, cfg, || {
            SharedCover::new(
                self.fitted_model(),
                self.arm(),
                setup,
                cfg,
                cfg.shared_samples(),
                vel,
            )
        })
    }

    /// The query's answer when it meets the target (`Ok`), else what the fallback starts
    /// from (`Err`: the unmet query, `None` for an obstacle, which has no map).
    fn query_first(
        &self,
        target: &Target,
        setup: &RolloutSetup,
        opts: &QueryOptions,
    ) -> Result<std::result::Result<SweepResult, Option<SweepResult>>> {
        Ok(match target {
            Target::Ball(_) => {
                let r = self.query(target, setup, opts)?;
                if r.met {
                    Ok(r)
                } else {
                    Err(Some(r))
                }
            }
            Target::Obstacle(_) => Err(None),
        })
    }

    /// The full search of style space after a query `first` that did not meet the target
    /// (`None`: no query, e.g. an obstacle): for a ball the shared search
    /// ([`crate::sweep::shared`], its cover table built once per situation and kept in the
    /// map), for an obstacle the sweep on `engine`. Its stages follow the query's; the
    /// better of the two answers (the sweep's ranking) is reported.
    pub fn fall_back(
        &self,
        first: Option<SweepResult>,
        target: &Target,
        setup: &RolloutSetup,
        engine: &mut dyn Engine,
        cfg: &SweepConfig,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<SweepResult> {
        if matches!(target, Target::Ball(_)) {
            return self.fall_back_shared(first, target, setup, cfg);
        }
        let t = Instant::now();
        let full = sweep::sweep(
            engine,
            self.fitted_model(),
            self.arm(),
            target,
            setup,
            cfg,
            progress,
        )?;
        Ok(with_first(first, full, target, t))
    }

    /// [`StyleMap::fall_back`] for a ball: the shared search from the cover table of
    /// `setup` under `cfg` (`cfg.min_samples` styles, or `cfg.samples` when smaller).
    fn fall_back_shared(
        &self,
        first: Option<SweepResult>,
        target: &Target,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
    ) -> Result<SweepResult> {
        let t = Instant::now();
        let vel = matches!(target, Target::Ball(b) if b.hit_velocity.is_some());
        let table = self.shared_table(setup, cfg, vel)?;
        let full = table.sweep(self.fitted_model(), self.arm(), target, cfg)?;
        Ok(with_first(first, full, target, t))
    }
}

/// The fallback's answer `full` (started at `t`) after the query `first`: the stages
/// follow the query's, and the better of the two answers (the sweep's ranking) is
/// reported.
fn with_first(
    first: Option<SweepResult>,
    mut full: SweepResult,
    target: &Target,
    t: Instant,
) -> SweepResult {
    {
        if let Some(q) = first {
            let better = rank::rank_key(target, &q.best.measures)
                < rank::rank_key(target, &full.best.measures);
            let mut stages = q.stages.clone();
            stages.append(&mut full.stages);
            full.stages = stages;
            full.rollouts += q.rollouts;
            full.seconds = t.elapsed().as_secs_f64() + q.seconds;
            if better {
                full.best = q.best;
                full.best_motion = q.best_motion;
                full.top.insert(0, full.best.clone());
                full.met = q.met;
                full.naturalness_outside_demos = q.naturalness_outside_demos;
            }
        }
        full
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The engine is made on the first `get` only, kept after it, and a failed make is
    /// an error (and retried), not a panic.
    #[test]
    fn lazy_engine_is_made_once_on_first_use() {
        let mut made = 0;
        let mut fail = true;
        let mut lazy = LazyEngine::new(|| {
            if std::mem::replace(&mut fail, false) {
                return Err(Error::invalid("backend", "not yet"));
            }
            made += 1;
            Ok(Box::new(crate::engine::cpu::CpuEngine::new()) as Box<dyn Engine>)
        });
        assert!(!lazy.is_made());
        assert!(lazy.get().is_err());
        assert!(!lazy.is_made());
        lazy.get().unwrap();
        lazy.get().unwrap();
        assert!(lazy.is_made());
        drop(lazy);
        assert_eq!(made, 1);
    }
}
