//! Answering a ball from the map ([`StyleMap::query`]), and the fallbacks.
//!
//! 1. **Warm starts**: the interpolant at the ball's centre ([`super::interp`]) and the
//!    styles of the [`QueryOptions::nearest`] nearest hit balls, unblended.
//! 2. **Polish** each (first the most natural hit from the start itself, whose
//!    restoration phase moves the least to a hit; only when that is not confirmed, the
//!    sweep's Gauss-Newton hit and the most natural hit from there) on the exact affine form of the query's own situation (its `y0`,
//!    `g`, `tau`: the map's cached form when the situation is the map's, else built for
//!    the query, [`crate::rollout::affine`]): Gauss-Newton on the miss
//!    ([`crate::sweep::polish::polish_ball`]), then the most natural hit
//!    ([`crate::sweep::natural_hit::most_natural_hit`]: `min |u|` s.t. `miss <= 0.9 r`,
//!    limits, velocity), exactly the sweep's polish, on the samples within
//!    [`QueryOptions::polish_window`] of the start's closest sample. The start's
//!    closest-sample scan seeds the searches from it, and Gauss-Newton's last scan the
//!    most natural hit after it (the same answers with fewer postures computed:
//!    `LimitBounds::closest` in [`crate::sweep::natural_hit`]).
//! 3. **Confirm** on the f64 reference path ([`crate::measure::reference`]), start by start
//!    (the interpolant first), each start's candidates in the order
//!    of the polish's naturalness, feasible first, until one meets the target with a
//!    plausible naturalness, at most `2 n_start + 2` for a start of naturalness
//!    `n_start`: stage `map`. (Gauss-Newton from a start whose restoration stalls beside
//!    the ball can jump to a hit hundreds of sigma out; such a hit is kept, but the next
//!    starts are tried first.) The restorations are capped at [`RESTORATION`] iterations.
//! 4. Else (no hit, or only implausible ones) a **local search** (stage `map-local`): the same polish from the
//!    [`QueryOptions::local_nearest`] nearest hit balls, the demonstrations' own styles
//!    and [`QueryOptions::local_samples`] scrambled-Sobol styles in a box of
//!    [`QueryOptions::local_width`] region widths around the warm start; every candidate
//!    confirmed, ranked like the sweep ([`crate::sweep::rank`]).
//! 5. Else, in [`StyleMap::query_or_sweep`] (or [`StyleMap::query_or_sweep_lazy`], whose
//!    engine is made on the first fallback), the **full search** of style space: for a
//!    ball the shared search ([`crate::sweep::shared`]: the sweep's cover region as one
//!    table, built once per situation and kept in the map, then Gauss-Newton and the most
//!    natural hit from the natural styles nearest the ball), for an obstacle the sweep;
//!    its stages follow the map's in the result, and the better answer (the sweep's
//!    ranking) is reported.
//!
//! Only ball targets have a map; an obstacle goes straight to the sweep.

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use super::StyleMap;
use crate::engine::{BackendInfo, Engine, RolloutSetup, Score};
use crate::measure::{self, Measures, Motion};
use crate::rollout;
use crate::sweep::lowdisc::Sobol;
use crate::sweep::natural_hit::{self, HitOptions, HitProblem};
use crate::sweep::polish::{polish_ball_seeded, GaussNewtonOptions};
use crate::sweep::report::{Found, StageReport, StyleReport, SweepResult};
use crate::sweep::shared::SharedCover;
use crate::sweep::{self, objective, rank, Progress, SweepConfig};
use crate::task::{Ball, Target};
use crate::{Error, Result};

/// Stage name of an answer from the map's warm starts.
pub const STAGE_MAP: &str = "map";
/// Stage name of an answer from the local search.
pub const STAGE_LOCAL: &str = "map-local";

/// Default [`QueryOptions::polish_window`], samples either side of the start's closest
/// sample (0.1 s at the swing set's 2.5 ms step): the polish moves the hit in time by
/// far less, and a miss measured on fewer samples is never smaller than on all of them,
/// so a hit found there is a hit (the f64 confirmation measures the whole window).
pub const POLISH_WINDOW: usize = 40;

/// Default restoration cap of a query's most-natural-hit searches
/// ([`HitOptions::restoration`]): a warm start still infeasible after 15 iterations is
/// given up for the next (on the swing set's held-out balls every restoration that
/// succeeded took at most 11; those past 15 crawled to the 40-iteration cap and failed).
pub const RESTORATION: usize = 15;

/// Settings of a query.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryOptions {
    /// Nearest hit balls whose own styles are warm starts besides the interpolant.
    pub nearest: usize,
    /// Run the local search when the warm starts fail.
    pub local: bool,
    /// Nearest hit balls tried by the local search.
    pub local_nearest: usize,
    /// Sobol styles of the local search.
    pub local_samples: usize,
    /// Half-width of the local box, in region widths.
    pub local_width: f64,
    /// Half-width, in samples, of the time window the polish searches around each
    /// start's closest sample (`None`: the ball's whole window).
    pub polish_window: Option<usize>,
    /// Gauss-Newton settings.
    pub gauss_newton: GaussNewtonOptions,
    /// Most-natural-hit settings.
    pub hit: HitOptions,
}

impl Default for QueryOptions {
    fn default() -> Self {
        QueryOptions {
            nearest: 2,
            local: true,
            local_nearest: 8,
            local_samples: 16,
            local_width: 0.15,
            polish_window: Some(POLISH_WINDOW),
            gauss_newton: GaussNewtonOptions::default(),
            hit: HitOptions {
                restoration: RESTORATION,
                ..HitOptions::default()
            },
        }
    }
}

/// The sample window `[k0, k1]` of a ball (`k0 > k1`: empty), as the engine's problem
/// computes it.
fn window(b: &Ball, setup: &RolloutSetup) -> (usize, usize) {
    match b.window {
        None => (0, setup.steps),
        Some((t0, t1)) => {
            let eps = 1e-9 * setup.dt;
            let lo = ((t0 - eps) / setup.dt).ceil().max(0.0);
            let hi = ((t1 + eps) / setup.dt).floor().min(setup.steps as f64);
            if hi < lo {
                (1, 0)
            } else {
                (lo as usize, hi as usize)
            }
        }
    }
}

/// The affine positions (and velocities, for a velocity constraint) of a query's setup.
type Forms<'a> = (
    Cow<'a, rollout::AffineRollout>,
    Option<rollout::AffineRollout>,
);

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

/// Which polish a start gets.
#[derive(Clone, Copy, PartialEq, Eq)]
enum How {
    /// The most natural hit from the start.
    Start,
    /// Gauss-Newton, then the most natural hit from its hit.
    GaussNewton,
    /// Both.
    Both,
}

/// A warm start, with its closest-sample scan once made.
struct Start {
    style: Vec<f64>,
    /// The polish window around the start's closest sample on the ball's window, and
    /// that scan's memory, which seeds every search from the start (the same answers
    /// with fewer postures computed: [`natural_hit::LimitBounds::closest`]).
    scan: Option<((usize, usize), natural_hit::ClosestMemo)>,
}

impl Start {
    fn new(style: Vec<f64>) -> Start {
        Start { style, scan: None }
    }
}

/// A polished candidate: its style and the polish's naturalness (`INFINITY`: infeasible).
struct Polished {
    style: Vec<f64>,
    key: f64,
}

impl StyleMap {
    fn backend(&self) -> BackendInfo {
        BackendInfo {
            backend: "map".into(),
            adapter: format!(
                "style map ({} of {} balls hit, {:?}), f64 affine polish in process",
                self.hits(),
                self.file().balls.len(),
                self.file().interpolant
            ),
            device_type: "Cpu".into(),
        }
    }

    /// Polishes every start; returns the candidates, feasible and most natural first,
    /// and the affine evaluations made.
    fn polish_all(
        &self,
        ball: &Ball,
        setup: &RolloutSetup,
        forms: &Forms<'_>,
        starts: &mut [Start],
        opts: &QueryOptions,
        how: How,
    ) -> Result<(Vec<Polished>, usize)> {
        let (aff, vel) = (forms.0.as_ref(), forms.1.as_ref());
        let win = window(ball, setup);
        let mut out = Vec::new();
        let mut evaluations = 0;
        if win.0 > win.1 {
            return Ok((out, 0));
        }
        // The map's own form has its bounds made at load.
        let own;
        let bounds = match forms.0 {
            Cow::Borrowed(_) => &self.bounds,
            Cow::Owned(_) => {
                own = natural_hit::LimitBounds::new(aff, self.arm());
                &own
            }
        };
        for st in starts {
            let s = &st.style;
            let (win, scan) = st.scan.get_or_insert_with(|| {
                let mut memo = natural_hit::ClosestMemo::default();
                match opts.polish_window {
                    Some(w) => {
                        let k = bounds
                            .closest(self.arm(), aff, s, ball.position, win, &mut memo)
                            .0;
                        ((k.saturating_sub(w).max(win.0), (k + w).min(win.1)), memo)
                    }
                    None => (win, memo),
                }
            });
            let hp = HitProblem {
                positions: aff,
                velocities: vel,
                arm: self.arm(),
                ball,
                window: *win,
                stats: self.stats(),
            };
            let mut natural = |from: &[f64],
                               memo: &mut natural_hit::ClosestMemo,
                               out: &mut Vec<Polished>|
             -> Result<()> {
                let nat = natural_hit::most_natural_hit_seeded(&hp, bounds, from, &opts.hit, memo)?;
                evaluations += nat.evaluations;
                if nat.feasible {
                    out.push(Polished {
                        style: nat.style,
                        key: nat.naturalness,
                    });
                }
                Ok(())
            };
            // The most natural hit from the start itself: its restoration phase moves
            // the least, in whitened units, to a hit.
            if how != How::GaussNewton {
                natural(s, &mut scan.clone(), &mut out)?;
            }
            if how == How::Start {
                continue;
            }
            // From the Gauss-Newton hit (the sweep's polish), its search seeded from
            // Gauss-Newton's last scan.
            let mut memo = scan.clone();
            let gn = polish_ball_seeded(
                aff,
                self.arm(),
                bounds,
                ball.position,
                *win,
                s,
                self.stats(),
                &opts.gauss_newton,
                &mut memo,
            )?;
            if gn.x.iter().all(|v| v.is_finite()) {
                natural(&gn.x, &mut memo, &mut out)?;
                out.push(Polished {
                    style: gn.x,
                    key: f64::INFINITY,
                });
            }
            evaluations += gn.evaluations;
        }
        out.sort_by(|a, b| a.key.total_cmp(&b.key));
        Ok((out, evaluations))
    }

    /// Answers a ball target in the setup `setup` (the arm's joint order; see
    /// [`StyleMap::setup_for`]): warm start, polish, f64 confirmation, then the local
    /// search (module docs). The result is the sweep's ([`SweepResult`]) with one stage
    /// per step taken (`map`, `map-local`); `best.stage` names the one that answered.
    /// The `model` and `arm` labels are left empty for the caller.
    pub fn query(
        &self,
        target: &Target,
        setup: &RolloutSetup,
        opts: &QueryOptions,
    ) -> Result<SweepResult> {
        let t_all = Instant::now();
        let Target::Ball(ball) = target else {
            return Err(Error::invalid(
                "--map",
                "a style map answers ball targets; an obstacle needs the sweep",
            ));
        };
        let (model, arm, stats) = (self.fitted_model(), self.arm(), self.stats());
        let reason = sweep::unreachable_reason(arm, target, setup);
        let aff: Cow<'_, rollout::AffineRollout> = if setup == self.setup() {
            Cow::Borrowed(&self.affine)
        } else {
            Cow::Owned(rollout::AffineRollout::positions(model, setup)?)
        };
        let vel = match ball.hit_velocity {
            Some(_) => Some(rollout::AffineRollout::velocities(model, setup)?),
            None => None,
        };
        let forms: Forms<'_> = (aff, vel);
        // The f64 confirmation of a candidate (the map's basis table when it serves).
        let confirm = |style: &[f64]| {
            measure::reference_with(model, arm, target, setup, stats, style, Some(&self.basis))
        };
        let mut stages = Vec::new();
        let mut starts: Vec<Start> = Vec::new();
        let warm = self.warm_start(ball.position);
        if let Some(w) = &warm {
            starts.push(Start::new(w.clone()));
        }
        let mut near = Vec::new();
        self.interp.nearest(ball.position, opts.nearest, &mut near);
        starts.extend(
            near.iter()
                .map(|&(_, i)| Start::new(self.interp.style(i).to_vec())),
        );
        // Stage "map": start by start (the interpolant first), polish and confirm,
        // stop at the first that meets the target.
        let t = Instant::now();
        let mut measured: Vec<(StyleReport, Option<Motion>)> = Vec::new();
        let mut evals = 0;
        let mut answered = false;
        'starts: for st in &mut starts {
            // A hit far less natural than its start (Gauss-Newton's jump from a start
            // stuck beside the ball can land hundreds of sigma out) is kept, but the
            // next starts are tried before it is answered.
            let plausible = 2.0 * stats.distance(&st.style) + 2.0;
            for how in [How::Start, How::GaussNewton] {
                let (cands, e) =
                    self.polish_all(ball, setup, &forms, std::slice::from_mut(st), opts, how)?;
                evals += e;
                for c in cands {
                    let (m, motion) = confirm(&c.style);
                    let done = m.met && m.naturalness <= plausible;
                    measured.push((report(c.style, m, STAGE_MAP), motion));
                    if done {
                        answered = true;
                        break 'starts;
                    }
                }
            }
        }
        sort_ranked(target, &mut measured);
        stages.push(stage(STAGE_MAP, evals, t, target, measured.first()));
        // Only implausible hits (or none): the local search may find a natural one.
        if !answered && opts.local {
            let t = Instant::now();
            let mut local: Vec<Start> = Vec::new();
            self.interp
                .nearest(ball.position, opts.local_nearest, &mut near);
            local.extend(
                near.iter()
                    .skip(opts.nearest)
                    .map(|&(_, i)| Start::new(self.interp.style(i).to_vec())),
            );
            local.extend(model.styles.iter().cloned().map(Start::new));
            let centre = warm.unwrap_or_else(|| stats.mean().to_vec());
            let widths = self.region.widths();
            let j = centre.len();
            let sobol = Sobol::new(j, 0x05EE_D0F1_0CA1)?;
            let mut u = vec![0.0; j];
            for i in 0..opts.local_samples {
                sobol.point(i as u32, &mut u);
                local.push(Start::new(
                    (0..j)
                        .map(|d| centre[d] + (2.0 * u[d] - 1.0) * opts.local_width * widths[d])
                        .collect(),
                ));
            }
            let (cands, evals) =
                self.polish_all(ball, setup, &forms, &mut local, opts, How::Both)?;
            for c in cands {
                let (m, motion) = confirm(&c.style);
                measured.push((report(c.style, m, STAGE_LOCAL), motion));
            }
            sort_ranked(target, &mut measured);
            stages.push(stage(STAGE_LOCAL, evals, t, target, measured.first()));
        }
        let (best, best_motion) = match measured.first() {
            Some((b, m)) => (b.clone(), m.clone()),
            None => {
                // No warm start at all (an empty map) and no local search: the
                // demonstrations' mean style, measured, as the honest "not met".
                let s = stats.mean().to_vec();
                let (m, motion) = confirm(&s);
                (report(s, m, STAGE_MAP), motion)
            }
        };
        Ok(SweepResult::new(
            Found {
                target: target.clone(),
                top: vec![best.clone()],
                best,
                best_motion,
                stages,
                unreachable_reason: reason,
                seconds: t_all.elapsed().as_secs_f64(),
                backend: self.backend(),
                seed: self.file().build.seed,
                samples: 0,
                rounds: 0,
                region: self.region.clone(),
            },
            stats,
            &model.styles,
            setup,
        ))
    }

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

/// The shared search's cover tables a map has built for its fallbacks, one per
/// (situation, settings), kept for the next fallback.
#[derive(Default)]
pub struct SharedTables(std::sync::Mutex<Vec<(RolloutSetup, SweepConfig, Arc<SharedCover>)>>);

impl SharedTables {
    /// The table for `setup` and `cfg`, made by `make` on first need.
    pub fn get(
        &self,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
        make: impl FnOnce() -> Result<SharedCover>,
    ) -> Result<Arc<SharedCover>> {
        let mut v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, _, t)) = v.iter().find(|(s, c, _)| s == setup && c == cfg) {
            return Ok(t.clone());
        }
        let t = Arc::new(make()?);
        v.push((setup.clone(), cfg.clone(), t.clone()));
        Ok(t)
    }
}

impl Clone for SharedTables {
    fn clone(&self) -> Self {
        let v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        SharedTables(std::sync::Mutex::new(v.clone()))
    }
}

impl std::fmt::Debug for SharedTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.0.lock().map_or(0, |v| v.len());
        write!(f, "SharedTables({n})")
    }
}

fn report(style: Vec<f64>, measures: Measures, stage: &str) -> StyleReport {
    StyleReport {
        style,
        measures,
        stage: stage.into(),
    }
}

fn sort_ranked(target: &Target, v: &mut [(StyleReport, Option<Motion>)]) {
    v.sort_by(|a, b| {
        rank::rank_key(target, &a.0.measures)
            .partial_cmp(&rank::rank_key(target, &b.0.measures))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
}

fn stage(
    name: &str,
    rollouts: usize,
    t: Instant,
    target: &Target,
    best: Option<&(StyleReport, Option<Motion>)>,
) -> StageReport {
    let best_cost = best.map_or(f64::INFINITY, |(b, _)| {
        let m = &b.measures;
        objective::cost(
            target,
            &Score {
                measure: m.measure() as f32,
                time: 0.0,
                limit_margin: m.limit_margin as f32,
                flags: if m.diverged {
                    crate::engine::score::FLAG_DIVERGED
                } else {
                    0
                },
            },
            m.naturalness,
        )
    });
    StageReport {
        name: name.into(),
        rollouts,
        seconds: t.elapsed().as_secs_f64(),
        best_cost,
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
