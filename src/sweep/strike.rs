//! Striking a flying ball ([`crate::task::Ball::is_strike`]): the Gauss-Newton polish of
//! a strike's style at a fixed duration ([`polish_strike`]), and the search over the
//! duration when the target leaves it free ([`sweep_timed`]).
//!
//! **Polish.** At fixed goal and tau the postures are affine in the style, `q_k(s) =
//! base_k + gain_k s`. The hit is the closest approach at the same time
//! ([`crate::task::track::closest_approach_at`]): on segment `[k, k + 1]` at weight `w`,
//! time `t* = (k + w) dt`. The residual and its Jacobian in the whitened style `u`
//! (`s = mu + L u`) are
//!
//! ```text
//! r(u) = (1 - w) tip(q_k) + w tip(q_k+1) - b(t*)
//! J    = ((1 - w) J_pos(q_k) gain_k + w J_pos(q_k+1) gain_k+1) L
//! ```
//!
//! with `k`, `w` and `t*` held at their values (at the minimum over `t`, `d|r|/dt = 0`,
//! so moving them changes `|r|` only to second order). Levenberg-Marquardt
//! ([`super::gauss_newton`]) drives `|r|` to zero where a hit exists; the most
//! natural strike then comes from [`super::natural_hit`], whose evaluation of a strike
//! is this same closest approach.
//!
//! **Timing.** The rollout is affine in `s` only for a fixed `tau`, so the duration `T`
//! (and with it `tau = tau_b T / T_b` and `steps = round(T / dt)`) is searched outside
//! the style search: a grid of [`TIMING_GRID`] durations evenly over `[T_min, T_max]`,
//! each a full style search (cover, refine, polish) with `1 / TIMING_GRID` of the cover
//! samples, then [`TIMING_REFINE`] rounds that halve the grid step around the best
//! duration so far and search the two new durations on either side, each warm-started
//! from the best style. A duration's result is ranked as the sweep ranks styles (met
//! first, then the most natural, [`super::rank`]); the best one is the answer, with its
//! duration and tau in the result's situation (`source: "search"`). The grid makes the
//! search robust to the several timings at which a swing can meet a ball (early with one
//! style, late with another); the halving rounds place the timing to
//! `(T_max - T_min) / ((TIMING_GRID - 1) 2^TIMING_REFINE)`. The reachability bound is
//! checked first at `T_max` (the longest motion sees the most of the ball's track): a
//! ball out of reach there is out of reach at every duration and gets the sweep's one
//! reduced search at `T_max`.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use super::gauss_newton::{gauss_newton, GaussNewtonOptions, GaussNewtonReport};
use crate::arm::Arm;
use crate::rollout::AffineRollout;
use crate::task::track::closest_approach_at;
use crate::task::{Ball, Naturalness};
use crate::{Error, Result};

/// Durations of the timing search's first grid.
pub const TIMING_GRID: usize = 5;
/// Halving rounds of the timing search around the best duration.
pub const TIMING_REFINE: usize = 2;

/// Gauss-Newton on the whitened style for a strike (see the module docs), from `start`,
/// over the samples `window` of `aff`. The report's `x` is the style `s`.
pub fn polish_strike(
    aff: &AffineRollout,
    arm: &Arm,
    ball: &Ball,
    window: (usize, usize),
    start: &[f64],
    stats: &Naturalness,
    opts: &GaussNewtonOptions,
) -> Result<GaussNewtonReport> {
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
    let track = ball.flight();
    let times: Vec<f64> = (0..=k1).map(|k| k as f64 * aff.dt).collect();
    let mut tips = vec![[0.0; 3]; k1 + 1];
    let mut q = vec![0.0; dn];
    let mut s = vec![0.0; jn];
    let mut js = vec![0.0; 3 * jn];
    let mut u0 = vec![0.0; jn];
    stats.whiten_into(start, &mut u0);
    let mut rep = gauss_newton(&u0, opts, |u, r, jac| {
        stats.unwhiten_into(u, &mut s);
        for k in k0..=k1 {
            aff.q_at(k, &s, &mut q);
            tips[k] = arm.fk(&q).tip;
        }
        let ap = closest_approach_at(&track, &times, &tips, (k0, k1));
        r.clear();
        jac.clear();
        jac.resize(3 * jn, 0.0);
        let (Some(tip), Some(c)) = (ap.lerp(&tips), track.position(ap.time)) else {
            // nothing counted (a non-finite style): a residual that no step lowers
            r.extend_from_slice(&[f64::MAX.sqrt(); 3]);
            return Ok(());
        };
        r.extend_from_slice(&[tip[0] - c[0], tip[1] - c[1], tip[2] - c[2]]);
        let (k, w) = (ap.segment, ap.weight);
        let ends: &[(usize, f64)] = if w > 0.0 {
            &[(k, 1.0 - w), (k + 1, w)]
        } else {
            &[(k, 1.0)]
        };
        for &(kk, wt) in ends {
            aff.q_at(kk, &s, &mut q);
            let jp = arm.position_jacobian(&q);
            // d tip / d s = J_pos gain_k, then d / d u = (d tip / d s) L
            for i in 0..3 {
                for m in 0..jn {
                    js[i * jn + m] = (0..dn)
                        .map(|d| jp[(i, d)] * aff.gain[(kk * dn + d) * jn + m])
                        .sum();
                }
            }
            for i in 0..3 {
                for jj in 0..jn {
                    let du: f64 = (0..jn).map(|m| js[i * jn + m] * lcol[m * jn + jj]).sum();
                    jac[i * jn + jj] += wt * du;
                }
            }
        }
        Ok(())
    })?;
    let mut out = vec![0.0; jn];
    stats.unwhiten_into(&rep.x, &mut out);
    rep.x = out;
    Ok(rep)
}

/// One duration's search in the timing search.
struct Timed {
    duration: f64,
    result: crate::sweep::SweepResult,
    key: (u8, f64),
}

/// The search over style and duration for a target whose situation leaves the duration
/// to the search (`situation.duration_range`; see the module docs). `setup_of` turns a
/// situation into the rollout setup of the model (its DoF order). Returns the best
/// duration's result and its situation (duration, tau, `source: "search"`); the result's
/// `rollouts` and `seconds` count every duration's search, and its stages are the best
/// duration's, after one stage `timing` per duration searched (its `best_cost` is that
/// duration's rank value).
#[allow(clippy::too_many_arguments)]
pub fn sweep_timed(
    engine: &mut dyn crate::engine::Engine,
    model: &crate::model::Model,
    arm: &Arm,
    target: &crate::task::Target,
    situation: &crate::sweep::Situation,
    setup_of: &dyn Fn(&crate::sweep::Situation) -> crate::engine::RolloutSetup,
    cfg: &crate::sweep::SweepConfig,
    progress: &mut dyn FnMut(crate::sweep::Progress<'_>),
) -> Result<(crate::sweep::SweepResult, crate::sweep::Situation)> {
    let t_all = std::time::Instant::now();
    let Some((lo, hi)) = situation.duration_range else {
        let r = super::sweep(
            engine,
            model,
            arm,
            target,
            &setup_of(situation),
            cfg,
            progress,
        )?;
        return Ok((r, situation.clone()));
    };
    if !matches!(target, crate::task::Target::Ball(_)) {
        return Err(Error::invalid(
            "duration",
            "a duration range is for ball targets (the search times the hit); give an obstacle one duration",
        ));
    }
    // The ball is checked over the longest motion of the range, which sees the most of
    // its track: out of reach there, out of reach at every duration (one reduced search).
    let longest = situation.at_duration(hi);
    if super::unreachable_reason(arm, target, &setup_of(&longest)).is_some() {
        let r = super::sweep(
            engine,
            model,
            arm,
            target,
            &setup_of(&longest),
            cfg,
            progress,
        )?;
        return Ok((r, longest));
    }
    let mut sub = cfg.clone();
    sub.samples = (cfg.samples / TIMING_GRID).max(cfg.min_samples.min(cfg.samples));
    let mut done: Vec<Timed> = Vec::new();
    let mut stages = Vec::new();
    let mut search = |t: f64,
                      done: &mut Vec<Timed>,
                      progress: &mut dyn FnMut(crate::sweep::Progress<'_>)|
     -> Result<()> {
        if done.iter().any(|d| d.duration.to_bits() == t.to_bits()) {
            return Ok(());
        }
        let t0 = std::time::Instant::now();
        let sit = situation.at_duration(t);
        let r = super::sweep(engine, model, arm, target, &setup_of(&sit), &sub, progress)?;
        let key = super::rank::rank_key(target, &r.best.measures);
        stages.push(crate::sweep::StageReport {
            name: format!("timing {t:.4} s"),
            rollouts: r.rollouts,
            seconds: t0.elapsed().as_secs_f64(),
            best_cost: key.0 as f64 * 1e3 + key.1,
        });
        done.push(Timed {
            duration: t,
            result: r,
            key,
        });
        Ok(())
    };
    let n = if hi > lo { TIMING_GRID } else { 1 };
    let mut step = if n > 1 {
        (hi - lo) / (n - 1) as f64
    } else {
        0.0
    };
    for i in 0..n {
        let t = if i + 1 == n { hi } else { lo + step * i as f64 };
        search(t, &mut done, progress)?;
    }
    let best_of = |done: &[Timed]| -> usize {
        (0..done.len())
            .min_by(|&a, &b| {
                let (ka, kb) = (done[a].key, done[b].key);
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            })
            .unwrap_or(0)
    };
    for _ in 0..if n > 1 { TIMING_REFINE } else { 0 } {
        step *= 0.5;
        let centre = done[best_of(&done)].duration;
        for t in [centre - step, centre + step] {
            if t >= lo && t <= hi {
                search(t, &mut done, progress)?;
            }
        }
    }
    let rollouts: usize = done.iter().map(|d| d.result.rollouts).sum();
    let best = done.swap_remove(best_of(&done));
    let mut result = best.result;
    let mut all = stages;
    all.append(&mut result.stages);
    result.stages = all;
    result.rollouts = rollouts;
    result.seconds = t_all.elapsed().as_secs_f64();
    Ok((result, situation.at_duration(best.duration)))
}
