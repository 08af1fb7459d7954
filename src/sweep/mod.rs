//! Style-space search: find the style whose rollout meets a target, in three stages.
//!
//! 1. **Cover** ([`cover`]): the demonstrations' own styles (warm start) and up to `N` styles from an Owen-scrambled Sobol sequence
//!    ([`lowdisc`]) over the demonstrations' style box grown by [`region::DEFAULT_GROWTH`]
//!    spans per side ([`region`]), every one rolled out and scored by the [`Engine`] (CPU
//!    or GPU: the sweep only talks to the trait, through [`scorer`]).
//! 2. **Refine** ([`refine`], [`cem`]): cross-entropy rounds around the `K` best
//!    *distinct* candidates (pairwise at least [`cem::CemOptions::min_distance`] apart in
//!    normalised region coordinates), all modes' draws scored in one batch per round.
//! 3. **Polish** ([`polish`]): for a ball, Gauss-Newton on `s` from every mode, using the
//!    exact affine form `q_k(s) = base_k + gain_k s` (fixed goal and tau) and the arm's
//!    position Jacobian, so the residual `tip(q_k*(s)) - c` at the closest sample `k*` and
//!    its derivative are exact; it drives the miss to <= 1 mm wherever a hit exists. Then,
//!    from every hit, the most natural style that still hits with `miss <= 0.9 radius`
//!    within the joint limits (and the ball's velocity/speed constraint) ([`natural_hit`],
//!    SQP in whitened style space). For an obstacle, from every clearing mode, the most
//!    natural style that still clears with the margin ([`natural`], in whitened style
//!    space).
//!
//! The cost that orders candidates is [`objective::cost`]. Every reported measure is
//! recomputed on the f64 reference path ([`crate::measure`]), not taken from the f32
//! engine. Among the polished candidates the best ([`rank`]) is the most natural style that
//! meets the target (for a ball: feasible, hit, velocity met), else the smallest
//! violation. The radius is the user's tolerance: a small ball asks for a precise hit, a
//! larger one lets the style move towards the demonstrations' mean. Before searching, the workspace bound of [`reach`] is checked; an
//! unreachable target gets a reduced search. Settings are in [`config`], the result types
//! in [`report`].
//!
//! The same seed and backend give the same result.
//!
//! A rhythmic model's step-over target ([`crate::task::step_over`]) has its own sweep in
//! [`step`]: the same three stages and the same most-natural rule, on the CPU.

pub mod cem;
pub mod config;
pub mod cover;
pub mod executable;
pub mod fitted;
pub mod gauss_newton;
pub mod lowdisc;
pub mod natural;
pub mod natural_hit;
pub mod objective;
pub mod polish;
pub mod rank;
pub mod reach;
pub mod refine;
pub mod region;
pub mod report;
pub mod rng;
pub mod scorer;
pub mod shared;
pub mod situation;
pub mod step;
pub mod strike;

use std::time::Instant;

pub use config::{
    default_setup, SweepConfig, DEFAULT_COVER_TOL, DEFAULT_MIN_SAMPLES, DEFAULT_SAMPLES,
    UNREACHABLE_SAMPLES,
};
pub use fitted::{permute_setup, Fitted};
pub use reach::{reach_bound, unreachable_reason};
pub use report::{
    Found, Inputs, SetupReport, StageReport, StyleReport, SweepResult, FORMAT_VERSION,
};
pub use scorer::Progress;
pub use situation::{Situation, SituationSpec};

use crate::arm::Arm;
use crate::engine::{Engine, Objective, Problem, RolloutSetup};
use crate::model::Model;
use crate::task::{Naturalness, Target};
use crate::{Error, Result};
use polish::PolishInput;
use region::Region;
use rng::Rng;
use scorer::Scorer;

/// Searches style space for a motion of `arm` under `model` that meets `target`, on
/// `engine`. `progress` is called after every engine call. The result's `model` and
/// `arm` labels are left empty for the caller.
pub fn sweep(
    engine: &mut dyn Engine,
    model: &Model,
    arm: &Arm,
    target: &Target,
    setup: &RolloutSetup,
    cfg: &SweepConfig,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<SweepResult> {
    cfg.validate()?;
    let t_all = Instant::now();
    if arm.dof() != model.dofs() {
        return Err(Error::Dimension {
            what: "arm joints (must equal the model's DoFs)".into(),
            expected: model.dofs(),
            got: arm.dof(),
        });
    }
    let problem = Problem::new(model, Some(arm), Objective::from(target), setup.clone())?;
    let demo_styles: Vec<f64> = model.styles.iter().flatten().copied().collect();
    let region = Region::from_styles(&demo_styles, model.n_styles(), cfg.growth)?;
    let reason = unreachable_reason(arm, target, setup);
    let reachable = reason.is_none();
    let (samples, rounds) = if reachable {
        (cfg.samples, cfg.rounds)
    } else {
        (cfg.samples.min(UNREACHABLE_SAMPLES), 0)
    };
    // the engine's preferred call size when larger (GPU: its ring of chunks full)
    let chunk = engine
        .call_size(&problem)
        .map_or(cfg.chunk, |c| c.max(cfg.chunk));
    let mut run = Scorer {
        engine,
        problem,
        target,
        stats: Naturalness::from_styles(&model.styles)?,
        chunk,
    };
    let mut rng = Rng::new(cfg.seed ^ 0xC0FF_EE00_D15C_0DE5);

    // An unreachable target gets the reduced cover only.
    let warm: &[f64] = if cfg.warm_start && reachable {
        &demo_styles
    } else {
        &[]
    };
    let (modes, covered) = cover::cover_from(&mut run, &region, cfg, samples, warm, progress)?;
    let refined = refine::refine(&mut run, modes, &region, cfg, rounds, &mut rng, progress)?;
    let input = PolishInput {
        model,
        arm,
        target,
        setup,
        region: &region,
        gauss_newton: &cfg.gauss_newton,
        natural: &cfg.natural,
        top: cfg.top,
        min_distance: cfg.cem.min_distance,
    };
    let polished = polish::polish(
        &mut run,
        &input,
        &refined.modes,
        &refined.from_refine,
        &mut rng,
        progress,
    )?;

    let stages = vec![covered, refined.report, polished.report];
    let best = polished.top[0].clone();
    Ok(SweepResult::new(
        Found {
            target: target.clone(),
            best,
            best_motion: polished.best_motion,
            top: polished.top,
            stages,
            unreachable_reason: reason,
            seconds: t_all.elapsed().as_secs_f64(),
            backend: run.engine.info(),
            seed: cfg.seed,
            samples: cfg.samples,
            rounds: cfg.rounds,
            region,
        },
        &run.stats,
        &model.styles,
        setup,
    ))
}
