//! The search for one ball from the table ([`SharedCover::sweep`]) and for many balls of
//! one situation ([`sweep_balls`]).
//!
//! ```text
//! starts      = SharedCover::starts(ball)                          stage shared-cover
//! pool        = { best, GN(best), MNH(GN(best)) }  (best: Gauss-Newton, then the most natural hit)
//!             + { MNH(s) : s in near }             (feasible hits only)          stage polish
//! answer      = distinct_top(rank(pool))           (f64 reference measures, rank::rank_key)
//! ```
//!
//! On an arm with an [`crate::arm::Execution`] the most natural hits keep its limits as
//! constraint rows ([`natural_hit::ExecutionRows`], as the sweep's polish), and the
//! ranking puts every executable candidate (re-measured in f64) before every other one,
//! so the answer is the most natural executable hit found, or, when none is, the one
//! whose binding limit is broken least (the caller exits 2 naming it).
//!
//! `GN` is `polish::polish_ball_seeded`, `MNH`
//! `natural_hit::most_natural_hit_seeded` (from `best`, seeded by
//! Gauss-Newton's closest-sample scans) or `most_natural_hit_in` (from a near start).

use std::time::Instant;

use rayon::prelude::*;

use super::{SharedCover, Starts, STAGE_SHARED};
use crate::arm::Arm;
use crate::engine::{BackendInfo, RolloutSetup};
use crate::model::Model;
use crate::rollout;
use crate::sweep::natural_hit::{self, HitOptions, HitProblem};
use crate::sweep::polish::polish_ball_seeded;
use crate::sweep::rank;
use crate::sweep::report::{Found, StageReport, SweepResult};
use crate::sweep::{unreachable_reason, SweepConfig};
use crate::task::{Ball, Target};
use crate::{Error, Result};

/// The polished candidates of one ball, `(style, stage)`, and the affine evaluations
/// they took.
type Pool = (Vec<(Vec<f64>, &'static str)>, usize);

impl SharedCover {
    /// Searches the most natural style that hits `target` (a ball) under the table's
    /// situation; `model` and `arm` must be the ones the table was built with. The
    /// result's `model` and `arm` labels are left empty for the caller.
    pub fn sweep(
        &self,
        model: &Model,
        arm: &Arm,
        target: &Target,
        cfg: &SweepConfig,
    ) -> Result<SweepResult> {
        let t_all = Instant::now();
        let Target::Ball(ball) = target else {
            return Err(Error::invalid(
                "target",
                "the shared search answers ball targets; an obstacle needs the sweep",
            ));
        };
        if model.n_styles() != self.styles_dim || arm.dof() != self.positions.dofs {
            return Err(Error::Dimension {
                what: "model/arm of the shared cover".into(),
                expected: self.styles_dim,
                got: model.n_styles(),
            });
        }
        let setup = &self.setup;
        let window = crate::engine::problem::ball_window(setup, ball.window)?;
        let reason = unreachable_reason(arm, target, setup);
        let t = Instant::now();
        let starts = self.starts(ball, window, cfg);
        let best_cost = starts.best.as_ref().map_or(f64::INFINITY, |c| c.cost);
        let cover = StageReport {
            name: STAGE_SHARED.into(),
            rollouts: self.len(),
            seconds: t.elapsed().as_secs_f64(),
            best_cost,
        };
        let t = Instant::now();
        let (pool, evaluations) = self.polish_starts(model, arm, ball, window, &starts, cfg)?;
        let ranked = rank::rank_with(
            model,
            arm,
            target,
            setup,
            &self.stats,
            pool,
            Some(&self.basis),
        );
        let (top, best_motion) =
            rank::distinct_top(ranked, &self.region, cfg.top, cfg.cem.min_distance);
        let best = top[0].clone();
        let polish = StageReport {
            name: "polish".into(),
            rollouts: evaluations,
            seconds: t.elapsed().as_secs_f64(),
            best_cost: rank::rank_key(target, &best.measures).1,
        };
        Ok(SweepResult::new(
            Found {
                target: target.clone(),
                best,
                best_motion,
                top,
                stages: vec![cover, polish],
                unreachable_reason: reason,
                seconds: t_all.elapsed().as_secs_f64(),
                backend: self.backend(),
                seed: cfg.seed,
                samples: self.len()
                    - if cfg.warm_start {
                        model.styles.len()
                    } else {
                        0
                    },
                rounds: 0,
                region: self.region.clone(),
            },
            &self.stats,
            &model.styles,
            setup,
        ))
    }

    /// The candidates polished from a ball's `starts` on the samples `window`: the
    /// cheapest start, its Gauss-Newton closest approach (reported when nothing hits)
    /// and that one's most natural hit, then the most natural hit from every near start
    /// (feasible ones only); the first table style when nothing else is there.
    fn polish_starts(
        &self,
        model: &Model,
        arm: &Arm,
        ball: &Ball,
        window: (usize, usize),
        starts: &Starts,
        cfg: &SweepConfig,
    ) -> Result<Pool> {
        let vel_owned;
        let velocities = match (&self.velocities, ball.hit_velocity) {
            (Some(v), _) => Some(v),
            (None, Some(_)) => {
                vel_owned = rollout::AffineRollout::velocities(model, &self.setup)?;
                Some(&vel_owned)
            }
            (None, None) => None,
        };
        let mut pool: Vec<(Vec<f64>, &'static str)> = Vec::new();
        let mut evaluations = 0;
        let hit_opts = HitOptions::default();
        // With an execution, the most natural hits also keep its limits (as the sweep's).
        let execution = natural_hit::ExecutionRows::of(model, &self.setup, arm);
        let hp = HitProblem {
            positions: &self.positions,
            velocities,
            arm,
            ball,
            window,
            stats: &self.stats,
            execution: execution.as_ref(),
        };
        let scored = window.0 <= window.1;
        if let Some(m) = &starts.best {
            pool.push((m.style.clone(), STAGE_SHARED));
            if scored && m.cost.is_finite() {
                // The closest approach (reported when nothing hits), and its most natural hit.
                // (the most natural hit's closest-sample scans seeded from Gauss-Newton's)
                let mut memo = natural_hit::ClosestMemo::default();
                let rep = polish_ball_seeded(
                    &self.positions,
                    arm,
                    &self.bounds,
                    ball.position,
                    window,
                    &m.style,
                    &self.stats,
                    &cfg.gauss_newton,
                    &mut memo,
                )?;
                evaluations += rep.evaluations;
                if rep.x.iter().all(|v| v.is_finite()) {
                    let nat = natural_hit::most_natural_hit_seeded(
                        &hp,
                        &self.bounds,
                        &rep.x,
                        &hit_opts,
                        &mut memo,
                    )?;
                    evaluations += nat.evaluations;
                    pool.push((rep.x, "polish"));
                    if nat.feasible {
                        pool.push((nat.style, "polish"));
                    }
                }
            }
        }
        for m in starts.near.iter().filter(|_| scored) {
            // A natural style that passes near the ball: the SQP's restoration phase moves
            // it onto the hit set by the smallest whitened step, then along it.
            let nat = natural_hit::most_natural_hit_in(&hp, &self.bounds, &m.style, &hit_opts)?;
            evaluations += nat.evaluations;
            if nat.feasible {
                pool.push((nat.style, "polish"));
            }
        }
        if pool.is_empty() {
            // Nothing finite anywhere: report the first style so that something is.
            pool.push((self.styles[..self.styles_dim].to_vec(), STAGE_SHARED));
        }
        Ok((pool, evaluations))
    }

    /// The backend a shared answer reports: the table, on the CPU.
    fn backend(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: format!(
                "shared cover table ({} styles x {} samples, f64 affine form)",
                self.len(),
                self.samples,
            ),
            device_type: "Cpu".into(),
        }
    }
}

/// Answers many ball targets that share `setup`, in parallel over the targets on all
/// cores, from one [`SharedCover`] of `samples` styles; results in target order.
pub fn sweep_balls(
    model: &Model,
    arm: &Arm,
    targets: &[Target],
    setup: &RolloutSetup,
    cfg: &SweepConfig,
    samples: usize,
) -> Result<Vec<Result<SweepResult>>> {
    let vel = targets
        .iter()
        .any(|t| matches!(t, Target::Ball(b) if b.hit_velocity.is_some()));
    let table = SharedCover::new(model, arm, setup, cfg, samples, vel)?;
    Ok(targets
        .par_iter()
        .map(|t| table.sweep(model, arm, t, cfg))
        .collect())
}
