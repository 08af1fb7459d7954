//! Stage 3, polish: every mode is driven to the target on the f64 side, then all
//! candidates are measured on the reference path and ranked ([`super::rank`]).
//!
//! * **Ball: Gauss-Newton (Levenberg-Marquardt damped)** on the style, [`polish_ball`].
//!   For a residual `r(x) in R^m` with Jacobian `J(x)` the step solves
//!
//!   ```text
//!   (J^T J + lambda I) dx = -J^T r
//!   ```
//!
//!   (Cholesky, `nalgebra`; [`gauss_newton`], generic over a closure, so it is tested on
//!   analytic problems). A step is accepted when `|r(x + dx)|^2 < |r(x)|^2`; then
//!   `lambda <- lambda / 3`, else `lambda <- 4 lambda` and the step is retried. With
//!   `lambda -> 0` this is plain Gauss-Newton; for `m < n` (more style dimensions than
//!   residuals) the damped step tends to the minimum-norm step, so the style moves as
//!   little as possible. For the ball, `r = tip(q_k*(s)) - c` at the sample `k*` of
//!   closest approach: `q_k(s) = base_k + gain_k s` is exactly affine in `s` at fixed goal
//!   and tau ([`crate::rollout::affine`]), so `J = J_pos(q_k*) gain_k*` is exact. It drives
//!   the miss to <= 1 mm wherever a hit exists. From every such hit the **most natural
//!   hit** ([`super::natural_hit`]) then minimises the naturalness subject to
//!   `miss <= 0.9 radius`, the joint limits and the ball's velocity/speed constraint (an
//!   SQP on the same affine form). Both the Gauss-Newton point and the most natural hit
//!   join the pool, so the ranking ([`super::rank`]: the most natural style that meets
//!   the target) never does worse than the plain Gauss-Newton hit. The f32 engines' cover
//!   and refine score only the miss; a velocity constraint enters here and in the f64
//!   verdict ([`crate::measure`]).
//! * **Obstacle: the most natural clearing style** from every clearing mode
//!   ([`super::natural`], in whitened style space), scored on the engine; a style counts
//!   as clearing when it meets the target with `clearance >= margin + SAFETY`; on an arm
//!   with an execution, also when it meets the target in f64 (every limit, every link's
//!   clearance: [`super::executable`]), after a restoration of a mode that does not.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::cem::Candidate;
pub use super::gauss_newton::{gauss_newton, GaussNewtonOptions, GaussNewtonReport};
use super::natural::{self, NaturalOptions};
use super::natural_hit::{self, HitOptions, HitProblem};
use super::objective;
use super::rank;
use super::region::Region;
use super::report::{StageReport, StyleReport};
use super::rng::Rng;
use super::scorer::{Progress, Scorer};
use crate::arm::Arm;
use crate::engine::{RolloutSetup, Score};
use crate::measure::Motion;
use crate::model::Model;
use crate::rollout;
use crate::task::{Naturalness, Target};
use crate::{Error, Result};

/// The polish stage's outcome: the ranked distinct candidates and the best's motion.
pub struct Polished {
    /// Up to K distinct styles with their reference measures, best first.
    pub top: Vec<StyleReport>,
    /// The best style's reference motion (`None`: its rollout failed).
    pub best_motion: Option<Motion>,
    /// The stage's report.
    pub report: StageReport,
}

/// Everything the polish stage reads besides the scorer.
pub struct PolishInput<'a> {
    /// The learned model.
    pub model: &'a Model,
    /// The arm.
    pub arm: &'a Arm,
    /// The target.
    pub target: &'a Target,
    /// The rollout setup.
    pub setup: &'a RolloutSetup,
    /// The search region (for the distinct top-K).
    pub region: &'a Region,
    /// Ball polish settings.
    pub gauss_newton: &'a GaussNewtonOptions,
    /// Obstacle polish settings.
    pub natural: &'a NaturalOptions,
    /// Distinct candidates reported (`K`).
    pub top: usize,
    /// Their smallest pairwise distance in normalised region coordinates.
    pub min_distance: f64,
}

/// Polishes every mode (see the module docs), then measures the modes and the polished
/// styles on the f64 reference path and ranks them. `from_refine` tags each mode's stage;
/// `rng` continues from the refine stage.
pub fn polish(
    run: &mut Scorer<'_>,
    input: &PolishInput<'_>,
    modes: &[Candidate],
    from_refine: &[bool],
    rng: &mut Rng,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Polished> {
    let t = Instant::now();
    let (model, arm, target, setup) = (input.model, input.arm, input.target, input.setup);
    let mut pool: Vec<(Vec<f64>, &'static str)> = modes
        .iter()
        .zip(from_refine)
        .map(|(m, &r)| (m.style.clone(), if r { "refine" } else { "cover" }))
        .collect();
    let mut rollouts = 0;
    match target {
        Target::Ball(b) => {
            let aff = rollout::AffineRollout::positions(model, setup)?;
            let (k0, k1) = run.problem.k_window();
            let vel = match b.hit_velocity {
                Some(_) => Some(rollout::AffineRollout::velocities(model, setup)?),
                None => None,
            };
            let hit_opts = HitOptions::default();
            let bounds = natural_hit::LimitBounds::new(&aff, arm);
            // With an execution, the most natural hit also keeps its limits.
            let execution = natural_hit::ExecutionRows::of(model, setup, arm);
            for (idx, m) in modes.iter().enumerate() {
                progress(Progress {
                    stage: "polish",
                    done: idx,
                    total: modes.len(),
                });
                // An empty time window (k0 > k1) scores no sample: nothing to polish.
                if !m.cost.is_finite() || k0 > k1 {
                    continue;
                }
                let window = (k0 as usize, k1 as usize);
                let rep = if b.is_strike() {
                    super::strike::polish_strike(
                        &aff,
                        arm,
                        b,
                        window,
                        &m.style,
                        &run.stats,
                        input.gauss_newton,
                    )?
                } else {
                    polish_ball_in(
                        &aff,
                        arm,
                        &bounds,
                        b.position,
                        window,
                        &m.style,
                        &run.stats,
                        input.gauss_newton,
                    )?
                };
                rollouts += rep.evaluations;
                if rep.x.iter().all(|v| v.is_finite()) {
                    let hp = HitProblem {
                        positions: &aff,
                        velocities: vel.as_ref(),
                        arm,
                        ball: b,
                        window: (k0 as usize, k1 as usize),
                        stats: &run.stats,
                        execution: execution.as_ref(),
                    };
                    let nat = natural_hit::most_natural_hit_in(&hp, &bounds, &rep.x, &hit_opts)?;
                    rollouts += nat.evaluations;
                    pool.push((rep.x, "polish"));
                    if nat.feasible {
                        pool.push((nat.style, "polish"));
                    }
                }
            }
        }
        Target::Obstacle(o) => {
            // With an execution, every accepted point is checked in f64 (`executable`).
            let stats = run.stats.clone();
            let check = arm.execution().map(|_| super::executable::F64Check {
                model,
                arm,
                target,
                setup,
                stats: &stats,
            });
            let (styles, evaluations) = natural::polish_obstacle(
                run,
                o.margin,
                modes,
                input.natural,
                rng,
                check.as_ref(),
                progress,
            )?;
            rollouts += evaluations;
            pool.extend(styles.into_iter().map(|s| (s, "polish")));
        }
    }
    progress(Progress {
        stage: "polish",
        done: 1,
        total: 1,
    });
    let ranked = rank::rank(model, arm, target, setup, &run.stats, pool);
    let (top, best_motion) =
        rank::distinct_top(ranked, input.region, input.top, input.min_distance);
    let best = &top[0].measures;
    let best_cost = objective::cost(
        target,
        &Score {
            measure: best.measure() as f32,
            time: 0.0,
            limit_margin: best.limit_margin as f32,
            flags: if best.diverged {
                crate::engine::score::FLAG_DIVERGED
            } else {
                0
            },
            axis: [0.0; 3],
            pad: 0,
        },
        best.naturalness,
    );
    Ok(Polished {
        top,
        best_motion,
        report: StageReport {
            name: "polish".into(),
            rollouts,
            seconds: t.elapsed().as_secs_f64(),
            best_cost,
        },
    })
}

/// Gauss-Newton on the style for a ball at `c`: residual `tip(q_k*(s)) - c` at the
/// sample `k*` in the window `[k0, k1]` closest to `c`, Jacobian `J_pos(q_k*) gain_k*`.
///
/// The unknowns are the whitened coordinates `u` of `s = mu + L u` ([`Naturalness`]), so the
/// damped (minimum-norm) steps of an underdetermined problem (J > 3) move towards the
/// most natural styles first. The report's `x` is the style `s`.
pub fn polish_ball(
    aff: &rollout::AffineRollout,
    arm: &Arm,
    c: [f64; 3],
    window: (usize, usize),
    start: &[f64],
    stats: &Naturalness,
    opts: &GaussNewtonOptions,
) -> Result<GaussNewtonReport> {
    let bounds = natural_hit::LimitBounds::new(aff, arm);
    polish_ball_in(aff, arm, &bounds, c, window, start, stats, opts)
}

/// [`polish_ball`] with the bounds of `aff` built once by the caller
/// ([`natural_hit::LimitBounds`]; the same answer, bit for bit).
#[allow(clippy::too_many_arguments)]
pub fn polish_ball_in(
    aff: &rollout::AffineRollout,
    arm: &Arm,
    bounds: &natural_hit::LimitBounds,
    c: [f64; 3],
    window: (usize, usize),
    start: &[f64],
    stats: &Naturalness,
    opts: &GaussNewtonOptions,
) -> Result<GaussNewtonReport> {
    polish_ball_seeded(
        aff,
        arm,
        bounds,
        c,
        window,
        start,
        stats,
        opts,
        &mut natural_hit::ClosestMemo::default(),
    )
}

/// [`polish_ball_in`] whose closest-sample scans start from `memo` (a scan of this ball
/// on `aff` at a style near `start`, on a window holding `window`: the same answer, bit
/// for bit, with fewer postures computed); `memo` is left at the last evaluation.
#[allow(clippy::too_many_arguments)]
pub(crate) fn polish_ball_seeded(
    aff: &rollout::AffineRollout,
    arm: &Arm,
    bounds: &natural_hit::LimitBounds,
    c: [f64; 3],
    window: (usize, usize),
    start: &[f64],
    stats: &Naturalness,
    opts: &GaussNewtonOptions,
    memo: &mut natural_hit::ClosestMemo,
) -> Result<GaussNewtonReport> {
    bounds.check(aff)?;
    let (dn, jn) = (aff.dofs, aff.styles);
    let (k0, k1) = (window.0, window.1.min(aff.steps));
    if k0 > k1 {
        return Err(Error::invalid("ball window", "holds no sample"));
    }
    if start.len() != jn || stats.dim() != jn {
        return Err(Error::Dimension {
            what: "polish start style".into(),
            expected: jn,
            got: start.len(),
        });
    }
    // Columns of L: ds/du_i.
    let lcol = stats.unwhiten_columns();
    let mut u0 = vec![0.0; jn];
    stats.whiten_into(start, &mut u0);
    let mut q = vec![0.0; dn];
    let mut s = vec![0.0; jn];
    let mut js = vec![0.0; 3 * jn];
    // The lever-arm and per-block bounds that let the closest sample skip postures and FK
    // where a sample is provably farther (the same sample as FK everywhere).
    let mut rep = gauss_newton(&u0, opts, |u, r, jac| {
        stats.unwhiten_into(u, &mut s);
        let (k, d2, tip) = bounds.closest(arm, aff, &s, c, (k0, k1), memo);
        // No sample nearer than infinity (a non-finite style): the origin, as before.
        let p = if d2 < f64::INFINITY { tip } else { [0.0; 3] };
        for d in 0..dn {
            let g = &aff.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
            q[d] = aff.base[k * dn + d] + g.iter().zip(&s).map(|(a, b)| a * b).sum::<f64>();
        }
        let jp = arm.position_jacobian(&q);
        r.clear();
        r.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        // d tip / d s = J_pos gain_k, then d / d u = (d tip / d s) L.
        for i in 0..3 {
            for jj in 0..jn {
                let mut acc = 0.0;
                for d in 0..dn {
                    acc += jp[(i, d)] * aff.gain[(k * dn + d) * jn + jj];
                }
                js[i * jn + jj] = acc;
            }
        }
        jac.clear();
        jac.resize(3 * jn, 0.0);
        for i in 0..3 {
            for jj in 0..jn {
                jac[i * jn + jj] = (0..jn).map(|m| js[i * jn + m] * lcol[m * jn + jj]).sum();
            }
        }
        Ok(())
    })?;
    let mut out = vec![0.0; jn];
    stats.unwhiten_into(&rep.x, &mut out);
    rep.x = out;
    Ok(rep)
}
