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
//!    engine is made on the first fallback), the **full search** of style space
//!    ([`super::fallback`]): for a ball the shared search ([`crate::sweep::shared`]: the
//!    sweep's cover region as one table, built once per situation and kept in the map,
//!    then Gauss-Newton and the most natural hit from the natural styles nearest the
//!    ball), for an obstacle the sweep; its stages follow the map's in the result, and
//!    the better answer (the sweep's ranking) is reported.
//!
//! The ball's sample window is the engine's ([`crate::engine::problem::ball_window`]),
//! validated: an invalid one is an error here as in the sweep.
//!
//! On an arm with an [`crate::arm::Execution`] ([`StyleMap::set_execution_of`]) the most
//! natural hits keep its limits as constraint rows
//! ([`crate::sweep::natural_hit::ExecutionRows`]), and the f64 confirmation measures
//! them: a stored style (built with or without limits) that breaks one is never met, so
//! never answered as executable; with none executable, the answer is the least violating
//! candidate, not met (the caller exits 2 naming the binding limit).
//!
//! Only ball targets have a map; an obstacle goes straight to the sweep.

use std::borrow::Cow;
use std::time::Instant;

use super::StyleMap;
use crate::engine::problem::ball_window;
use crate::engine::{BackendInfo, RolloutSetup, Score};
use crate::measure::{self, Measures, Motion};
use crate::rollout;
use crate::sweep::lowdisc::Sobol;
use crate::sweep::natural_hit::{self, HitOptions, HitProblem};
use crate::sweep::polish::{polish_ball_seeded, GaussNewtonOptions};
use crate::sweep::rank::{self, Measured};
use crate::sweep::report::{Found, StageReport, StyleReport, SweepResult};
use crate::sweep::{self, objective};
use crate::task::{Ball, Target};
use crate::{Error, Result};

pub use crate::sweep::shared::SharedTables;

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

/// What every step of one query shares: the target (a ball), its situation, its sample
/// window and the affine forms of that situation.
struct Ask<'a> {
    target: &'a Target,
    ball: &'a Ball,
    setup: &'a RolloutSetup,
    /// The ball's sample window `[k0, k1]` ([`ball_window`]; `k0 > k1`: empty).
    window: (usize, usize),
    /// The affine positions (the map's own when the situation is the map's, else built
    /// for the query) and, for a velocity constraint, velocities.
    positions: Cow<'a, rollout::AffineRollout>,
    velocities: Option<rollout::AffineRollout>,
    /// The execution rows of the map's arm in this situation (`None`: no execution).
    execution: Option<natural_hit::ExecutionRows<'a>>,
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
    /// Gives the map's arm the execution of `from` (its limits, torques and distances;
    /// `from` is the map's arm with the execution flags applied, [`super::same_arm`]):
    /// every query then polishes under those limits and confirms them in f64, so a
    /// stored style that is not executable on it is never answered as met.
    pub fn set_execution_of(&mut self, from: &crate::arm::Arm) -> Result<()> {
        match from.execution() {
            Some(e) => self.arm.set_execution(e.clone()),
            None => {
                self.arm.clear_execution();
                Ok(())
            }
        }
    }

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
        ask: &Ask<'_>,
        starts: &mut [Start],
        opts: &QueryOptions,
        how: How,
    ) -> Result<(Vec<Polished>, usize)> {
        let (aff, vel, ball) = (ask.positions.as_ref(), ask.velocities.as_ref(), ask.ball);
        let win = ask.window;
        let mut out = Vec::new();
        let mut evaluations = 0;
        if win.0 > win.1 {
            return Ok((out, 0));
        }
        // The map's own form has its bounds made at load.
        let own;
        let bounds = match ask.positions {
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
                execution: ask.execution.as_ref(),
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
    /// The `model` and `arm` labels are left empty for the caller. An invalid ball
    /// window (non-finite, `t0 > t1`) is an error, as in the sweep and the shared search.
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
        let reason = sweep::unreachable_reason(self.arm(), target, setup);
        let ask = self.ask(target, ball, setup)?;
        let warm = self.warm_start(ball.position);
        let mut stages = Vec::new();
        let (mut measured, answered) =
            self.polish_warm_starts(&ask, warm.as_deref(), opts, &mut stages)?;
        // Only implausible hits (or none): the local search may find a natural one.
        if !answered && opts.local {
            self.local_search(&ask, warm, opts, &mut measured, &mut stages)?;
        }
        let (best, best_motion) = match measured.first() {
            Some((b, m)) => (b.clone(), m.clone()),
            None => {
                // No warm start at all (an empty map) and no local search: the
                // demonstrations' mean style, measured, as the honest "not met".
                let s = self.stats().mean().to_vec();
                let (m, motion) = self.confirm(&ask, &s);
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
            self.stats(),
            &self.fitted_model().styles,
            setup,
        ))
    }

    /// The shared part of a query for `ball` in `setup`: its validated sample window
    /// ([`ball_window`]) and the affine form of the situation (the map's cached one when
    /// the situation is the map's), with velocities for a velocity constraint.
    fn ask<'a>(
        &'a self,
        target: &'a Target,
        ball: &'a Ball,
        setup: &'a RolloutSetup,
    ) -> Result<Ask<'a>> {
        let model = self.fitted_model();
        let window = ball_window(setup, ball.window)?;
        let positions: Cow<'_, rollout::AffineRollout> = if setup == self.setup() {
            Cow::Borrowed(&self.affine)
        } else {
            Cow::Owned(rollout::AffineRollout::positions(model, setup)?)
        };
        let velocities = match ball.hit_velocity {
            Some(_) => Some(rollout::AffineRollout::velocities(model, setup)?),
            None => None,
        };
        Ok(Ask {
            target,
            ball,
            setup,
            window,
            positions,
            velocities,
            execution: natural_hit::ExecutionRows::of(model, setup, self.arm()),
        })
    }

    /// The f64 confirmation of a candidate (the map's basis table when it serves).
    fn confirm(&self, ask: &Ask<'_>, style: &[f64]) -> (Measures, Option<Motion>) {
        measure::reference_with(
            self.fitted_model(),
            self.arm(),
            ask.target,
            ask.setup,
            self.stats(),
            style,
            Some(&self.basis),
        )
    }

    /// Stage `map`: start by start (the interpolant `warm` first, then the
    /// [`QueryOptions::nearest`] hit balls' own styles), polish and confirm, and stop at
    /// the first candidate that meets the target with a plausible naturalness. Returns
    /// every confirmed candidate, ranked, and whether one answered.
    fn polish_warm_starts(
        &self,
        ask: &Ask<'_>,
        warm: Option<&[f64]>,
        opts: &QueryOptions,
        stages: &mut Vec<StageReport>,
    ) -> Result<(Vec<Measured>, bool)> {
        let mut starts: Vec<Start> = Vec::new();
        if let Some(w) = warm {
            starts.push(Start::new(w.to_vec()));
        }
        let mut near = Vec::new();
        self.interp
            .nearest(ask.ball.position, opts.nearest, &mut near);
        starts.extend(
            near.iter()
                .map(|&(_, i)| Start::new(self.interp.style(i).to_vec())),
        );
        let t = Instant::now();
        let mut measured: Vec<Measured> = Vec::new();
        let mut evals = 0;
        let mut answered = false;
        'starts: for st in &mut starts {
            // A hit far less natural than its start (Gauss-Newton's jump from a start
            // stuck beside the ball can land hundreds of sigma out) is kept, but the
            // next starts are tried before it is answered.
            let plausible = 2.0 * self.stats().distance(&st.style) + 2.0;
            for how in [How::Start, How::GaussNewton] {
                let (cands, e) = self.polish_all(ask, std::slice::from_mut(st), opts, how)?;
                evals += e;
                for c in cands {
                    let (m, motion) = self.confirm(ask, &c.style);
                    let done = m.met && m.naturalness <= plausible;
                    measured.push((report(c.style, m, STAGE_MAP), motion));
                    if done {
                        answered = true;
                        break 'starts;
                    }
                }
            }
        }
        rank::sort_ranked(ask.target, &mut measured);
        stages.push(stage(STAGE_MAP, evals, t, ask.target, measured.first()));
        Ok((measured, answered))
    }

    /// Stage `map-local`: the same polish (both ways) from the
    /// [`QueryOptions::local_nearest`] nearest hit balls past the warm starts' ones, the
    /// demonstrations' own styles and [`QueryOptions::local_samples`] scrambled-Sobol
    /// styles in a box of [`QueryOptions::local_width`] region widths around `warm` (the
    /// demonstrations' mean without one); every candidate confirmed into `measured`,
    /// which is ranked again.
    fn local_search(
        &self,
        ask: &Ask<'_>,
        warm: Option<Vec<f64>>,
        opts: &QueryOptions,
        measured: &mut Vec<Measured>,
        stages: &mut Vec<StageReport>,
    ) -> Result<()> {
        let t = Instant::now();
        let mut near = Vec::new();
        self.interp
            .nearest(ask.ball.position, opts.local_nearest, &mut near);
        let mut local: Vec<Start> = near
            .iter()
            .skip(opts.nearest)
            .map(|&(_, i)| Start::new(self.interp.style(i).to_vec()))
            .collect();
        local.extend(self.fitted_model().styles.iter().cloned().map(Start::new));
        let centre = warm.unwrap_or_else(|| self.stats().mean().to_vec());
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
        let (cands, evals) = self.polish_all(ask, &mut local, opts, How::Both)?;
        for c in cands {
            let (m, motion) = self.confirm(ask, &c.style);
            measured.push((report(c.style, m, STAGE_LOCAL), motion));
        }
        rank::sort_ranked(ask.target, measured);
        stages.push(stage(STAGE_LOCAL, evals, t, ask.target, measured.first()));
        Ok(())
    }
}

/// A confirmed candidate's report, labelled with the stage that found it.
fn report(style: Vec<f64>, measures: Measures, stage: &str) -> StyleReport {
    StyleReport {
        style,
        measures,
        stage: stage.into(),
    }
}

/// The report of stage `name` (started at `t`): its rollouts, and as its best cost the
/// sweep's objective (`objective::cost`) of the best candidate's reference measures.
fn stage(
    name: &str,
    rollouts: usize,
    t: Instant,
    target: &Target,
    best: Option<&Measured>,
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
                axis: [0.0; 3],
                pad: 0,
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
