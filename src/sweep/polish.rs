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
//!   as clearing when it meets the target with `clearance >= margin + SAFETY`.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::cem::Candidate;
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
use nalgebra::{DMatrix, DVector};

/// Settings of the Gauss-Newton polish.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussNewtonOptions {
    /// Most outer iterations (accepted or rejected steps).
    pub max_iterations: usize,
    /// Stop when `|r| <= residual_tolerance`.
    pub residual_tolerance: f64,
    /// Stop when the accepted step is shorter than this.
    pub step_tolerance: f64,
    /// Initial damping `lambda` (relative to the largest diagonal entry of `J^T J`).
    pub initial_damping: f64,
}

impl Default for GaussNewtonOptions {
    fn default() -> Self {
        GaussNewtonOptions {
            max_iterations: 60,
            residual_tolerance: 1e-5,
            step_tolerance: 1e-12,
            initial_damping: 1e-6,
        }
    }
}

/// What the Gauss-Newton polish reached.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussNewtonReport {
    /// The final point.
    pub x: Vec<f64>,
    /// `|r(x)|` there.
    pub residual_norm: f64,
    /// Residual evaluations made.
    pub evaluations: usize,
    /// Whether `|r| <= residual_tolerance` was reached.
    pub converged: bool,
}

/// Minimises `|r(x)|^2` from `x0`. `f(x, r, jac)` fills the residual `r` (length m) and
/// the Jacobian `jac` (row-major `m x n`), both resized by the callee.
pub fn gauss_newton<F>(x0: &[f64], opts: &GaussNewtonOptions, mut f: F) -> Result<GaussNewtonReport>
where
    F: FnMut(&[f64], &mut Vec<f64>, &mut Vec<f64>) -> Result<()>,
{
    let n = x0.len();
    let mut x = x0.to_vec();
    let (mut r, mut jac) = (Vec::new(), Vec::new());
    f(&x, &mut r, &mut jac)?;
    let mut evaluations = 1;
    check(&r, &jac, n)?;
    let mut cost = sq(&r);
    let mut lambda = f64::NAN;
    let (mut r_try, mut jac_try) = (Vec::new(), Vec::new());
    for _ in 0..opts.max_iterations {
        if cost.sqrt() <= opts.residual_tolerance {
            break;
        }
        let m = r.len();
        let jm = DMatrix::from_row_slice(m, n, &jac);
        let jtj = jm.transpose() * &jm;
        let g = jm.transpose() * DVector::from_column_slice(&r);
        if lambda.is_nan() {
            let dmax = (0..n).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
            lambda = opts.initial_damping * dmax.max(1e-300);
        }
        let mut a = jtj.clone();
        for i in 0..n {
            a[(i, i)] += lambda;
        }
        let Some(ch) = a.cholesky() else {
            lambda = lambda * 4.0 + 1e-12;
            continue;
        };
        let dx = ch.solve(&(-g));
        let x_try: Vec<f64> = x.iter().zip(dx.iter()).map(|(a, b)| a + b).collect();
        f(&x_try, &mut r_try, &mut jac_try)?;
        evaluations += 1;
        check(&r_try, &jac_try, n)?;
        let c_try = sq(&r_try);
        if c_try.is_finite() && c_try < cost {
            let step = dx.norm();
            x = x_try;
            std::mem::swap(&mut r, &mut r_try);
            std::mem::swap(&mut jac, &mut jac_try);
            cost = c_try;
            lambda /= 3.0;
            if step < opts.step_tolerance {
                break;
            }
        } else {
            lambda *= 4.0;
            if !lambda.is_finite() || lambda > 1e300 {
                break;
            }
        }
    }
    let residual_norm = cost.sqrt();
    Ok(GaussNewtonReport {
        x,
        residual_norm,
        evaluations,
        converged: residual_norm <= opts.residual_tolerance,
    })
}

fn sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

fn check(r: &[f64], jac: &[f64], n: usize) -> Result<()> {
    if jac.len() != r.len() * n {
        return Err(Error::Dimension {
            what: "Gauss-Newton Jacobian (m x n)".into(),
            expected: r.len() * n,
            got: jac.len(),
        });
    }
    Ok(())
}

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
            let (styles, evaluations) =
                natural::polish_obstacle(run, o.margin, modes, input.natural, rng, progress)?;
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
    let mut lcol = vec![0.0; jn * jn];
    {
        let mut e = vec![0.0; jn];
        let mut col = vec![0.0; jn];
        for i in 0..jn {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[i] = 1.0;
            stats.unwhiten_into(&e, &mut col);
            for r in 0..jn {
                lcol[r * jn + i] = col[r] - stats.mean()[r];
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_newton_solves_rosenbrock() {
        // r = [10 (y - x^2), 1 - x]: the unique zero is (1, 1).
        let rep = gauss_newton(
            &[-1.2, 1.0],
            &GaussNewtonOptions {
                residual_tolerance: 1e-12,
                ..Default::default()
            },
            |x, r, j| {
                *r = vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
                *j = vec![-20.0 * x[0], 10.0, -1.0, 0.0];
                Ok(())
            },
        )
        .unwrap();
        assert!(rep.converged);
        assert!(
            (rep.x[0] - 1.0).abs() < 1e-10 && (rep.x[1] - 1.0).abs() < 1e-10,
            "{rep:?}"
        );
    }

    #[test]
    fn gauss_newton_underdetermined_takes_minimum_norm_step() {
        // One linear residual in 3 unknowns: a . x = 1 from x0 = (0.2, 0, 0). The damped
        // steps converge to x0 + a (1 - a.x0) / |a|^2, the closest solution to x0.
        let a = [1.0, 2.0, -2.0];
        let x0 = [0.2, 0.0, 0.0];
        let rep = gauss_newton(
            &x0,
            &GaussNewtonOptions {
                residual_tolerance: 1e-12,
                ..Default::default()
            },
            |x, r, j| {
                *r = vec![a[0] * x[0] + a[1] * x[1] + a[2] * x[2] - 1.0];
                *j = a.to_vec();
                Ok(())
            },
        )
        .unwrap();
        let k = (1.0 - 0.2) / 9.0;
        let want = [0.2 + k, 2.0 * k, -2.0 * k];
        for i in 0..3 {
            assert!((rep.x[i] - want[i]).abs() < 1e-6, "{:?} vs {want:?}", rep.x);
        }
    }

    #[test]
    fn gauss_newton_reports_the_true_residual_when_no_zero_exists() {
        // The point on the unit circle (cos t, sin t) nearest to c = (3, 0): residual
        // (cos t - 3, sin t), minimum |r| = 2 at t = 0.
        let rep = gauss_newton(&[2.0], &GaussNewtonOptions::default(), |x, r, j| {
            *r = vec![x[0].cos() - 3.0, x[0].sin()];
            *j = vec![-x[0].sin(), x[0].cos()];
            Ok(())
        })
        .unwrap();
        assert!(!rep.converged);
        assert!((rep.residual_norm - 2.0).abs() < 1e-9, "{rep:?}");
        assert!(
            rep.x[0]
                .rem_euclid(std::f64::consts::TAU)
                .min(std::f64::consts::TAU - rep.x[0].rem_euclid(std::f64::consts::TAU))
                < 1e-4
        );
    }

    #[test]
    fn gauss_newton_rejects_bad_jacobian_shape() {
        let e = gauss_newton(&[0.0, 0.0], &GaussNewtonOptions::default(), |_, r, j| {
            *r = vec![1.0];
            *j = vec![1.0];
            Ok(())
        });
        assert!(e.is_err());
    }
}
