//! Answering a flying ball from the map ([`StyleMap::query_strike`]): the map was built
//! for balls at rest, at one situation (duration `T_m`, temporal scale `tau_m`); a
//! flying ball `b(t)` ([`crate::task::track`]) is met where and when its track crosses
//! the map's box.
//!
//! **Time scaling.** The DMP's motion depends on time only through `t / tau`, so the
//! style `s` at temporal scale `tau = lambda tau_m` passes the same points as at `tau_m`,
//! at `lambda` times the map's times (exactly in continuous time; on the fixed step `dt`
//! to the integration's round-off). A style that passes `c` at the map's time `t_m(s)`
//! passes it at `t` when
//!
//! ```text
//! lambda = t / t_m(s),   tau = lambda tau_m,   T = tau / rate     (rate = tau_b / T_b of the situation)
//! ```
//!
//! **Candidates.** The track is sampled on the motion's step over `[0, T_max]` (the
//! range's end, or the fixed duration; inside the ball's time window); the times where
//! the ball is inside the map's box, grown by [`BOX_MARGIN`] of its size on every side,
//! give up to [`CANDIDATE_TIMES`] evenly spread candidate times `t`. For each: `c =
//! b(t)`, `s = warm_start(c)`, `t_m(s)` the closest approach of the map motion to `c`
//! (the closest sample of the map's cached affine form, refined on its two segments by
//! projection), `d` that approach's distance, and `T` from `lambda` above, clamped into
//! the duration range (a fixed duration: `T` is that duration). The motion at `T` then
//! passes `c` at `t_hit = t_m tau / tau_m`, when the ball is at `b(t_hit)`; the
//! predicted miss is `d + |b(t_hit) - c|` (just `d` when `T` was not clamped).
//! Candidates are ranked by that predicted miss within [`NEAR_RADII`] radii first, then
//! by naturalness `|L^-1 (s - mu)|`; those farther by predicted miss.
//!
//! **Polish.** The best candidates (at most [`STRIKE_TRIES`], each at least
//! [`DISTINCT_DURATION`] from the durations already tried) are polished at their own
//! `tau`, on the affine form of that situation ([`crate::rollout::AffineRollout`]) and
//! over the samples within [`STRIKE_WINDOW`] of `t_hit`: first the most natural hit
//! from the warm start itself ([`crate::sweep::natural_hit::most_natural_hit`], which
//! measures a strike exactly as the reference does: the closest approach at the same
//! time, the racket's velocity and normal at the hit), then, when that is not met,
//! Gauss-Newton on the strike's miss ([`crate::sweep::strike::polish_strike`]) and the
//! most natural hit from there. Every feasible style is confirmed on the f64 reference
//! rollout of its situation ([`crate::measure::reference`]), and the first one met with
//! a plausible naturalness (at most `2 n_start + 2`, as the static query) answers:
//! stage [`STAGE_STRIKE`]. The time scaling places `tau` to within the polish's reach
//! (the style can move its hit by several samples), so no separate search over `tau`
//! is made; a candidate whose polish fails is followed by the next (another crossing
//! time, hence another `tau`), which is the search over `tau` this query makes.
//!
//! The hit times `t_m(s)` are measured on the map's own situation; a query whose start
//! or goal differ from the map's uses them only as a warm start's timing, as the static
//! query uses the map's styles, and the polish and the confirmation are on its own form.
//!
//! The answer is the best confirmed candidate by the sweep's ranking
//! ([`crate::sweep::rank`]), with its situation: the duration chosen (`source:
//! "search"`, [`Situation::at_duration`]) when the duration was free, else the given
//! one. When no candidate is met, the caller falls back to the timing sweep
//! ([`StyleMap::query_strike_or_sweep`]).

use std::time::Instant;

use super::query::QueryOptions;
use super::StyleMap;
use crate::engine::problem::ball_window;
use crate::engine::RolloutSetup;
use crate::measure;
use crate::rollout::AffineRollout;
use crate::sweep::natural_hit::{self, HitProblem};
use crate::sweep::rank::{self, Measured};
use crate::sweep::report::{Found, StageReport, StyleReport, SweepResult};
use crate::sweep::situation::Situation;
use crate::task::track::BallTrack;
use crate::task::{Ball, Target};
use crate::{Error, Result};

/// Stage name of a flying ball's answer from the map.
pub const STAGE_STRIKE: &str = "map-strike";
/// Most candidate crossing times of a flying ball.
pub const CANDIDATE_TIMES: usize = 24;
/// Most candidates polished.
pub const STRIKE_TRIES: usize = 3;
/// Samples either side of the predicted hit that the polish searches (60 ms at the
/// swing set's 2.5 ms step: the polish moves the hit by far less).
pub const STRIKE_WINDOW: usize = 24;
/// The map's box is grown by this fraction of its size on every side for the
/// candidate times.
pub const BOX_MARGIN: f64 = 0.1;
/// Candidates whose predicted miss is within this many radii rank by naturalness.
pub const NEAR_RADII: f64 = 3.0;
/// Candidates polished are at least this far apart in duration, s.
pub const DISTINCT_DURATION: f64 = 0.005;

/// One candidate crossing of the map's box.
#[derive(Debug, Clone)]
struct Candidate {
    /// The warm start (the interpolant at the ball's centre at the crossing time).
    style: Vec<f64>,
    /// The duration `T` at which it meets the ball.
    duration: f64,
    /// The predicted hit time at `duration`, s.
    hit: f64,
    /// The predicted miss, m.
    miss: f64,
    /// The warm start's naturalness.
    naturalness: f64,
}

/// A confirmed candidate with its situation.
struct Confirmed {
    measured: Measured,
    situation: Situation,
}

impl StyleMap {
    /// Answers a flying ball (`ball.track` given) in `situation` (model DoF order; its
    /// `duration_range`, when given, leaves the duration to the query): the time-scaled
    /// warm starts of the map, polished (module docs). Returns the result, labelled like
    /// [`StyleMap::query`]'s (stage [`STAGE_STRIKE`], the `model` and `arm` labels left
    /// empty), and the situation answered (the chosen duration and tau, `source:
    /// "search"`, when the duration was free). A ball at rest is an error here (use
    /// [`StyleMap::query`]).
    pub fn query_strike(
        &self,
        target: &Target,
        situation: &Situation,
        opts: &QueryOptions,
    ) -> Result<(SweepResult, Situation)> {
        let t_all = Instant::now();
        let Target::Ball(ball) = target else {
            return Err(Error::invalid(
                "--map",
                "a style map answers ball targets; an obstacle needs the sweep",
            ));
        };
        let Some(track) = &ball.track else {
            return Err(Error::invalid(
                "map strike",
                "the ball has no track: a ball at rest is answered by the map's query",
            ));
        };
        let mut cands = self.strike_candidates(ball, track, situation)?;
        rank_candidates(&mut cands, ball.radius);
        let t = Instant::now();
        let mut evals = 0;
        let mut confirmed: Vec<Confirmed> = Vec::new();
        let mut tried: Vec<f64> = Vec::new();
        for c in &cands {
            if tried.len() >= STRIKE_TRIES {
                break;
            }
            if tried
                .iter()
                .any(|d| (d - c.duration).abs() < DISTINCT_DURATION)
            {
                continue;
            }
            tried.push(c.duration);
            let sit = match situation.duration_range {
                Some(_) => situation.at_duration(c.duration),
                None => situation.clone(),
            };
            let done =
                self.polish_candidate(target, ball, &sit, c, opts, &mut evals, &mut confirmed)?;
            if done {
                break;
            }
        }
        confirmed.sort_by(|a, b| {
            rank::rank_key(target, &a.measured.0.measures)
                .partial_cmp(&rank::rank_key(target, &b.measured.0.measures))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let (best, best_motion, chosen) = match confirmed.into_iter().next() {
            Some(c) => (c.measured.0, c.measured.1, c.situation),
            None => {
                // No candidate (the track never crosses the box) or no feasible polish:
                // the demonstrations' mean style at the situation's duration, measured,
                // as the honest "not met".
                let sit = match situation.duration_range {
                    Some((lo, hi)) => situation.at_duration(situation.duration.clamp(lo, hi)),
                    None => situation.clone(),
                };
                let s = self.stats().mean().to_vec();
                let setup = self.setup_for(&sit);
                let (m, motion) = self.strike_confirm(target, &setup, &s);
                (report(s, m), motion, sit)
            }
        };
        let setup = self.setup_for(&chosen);
        let stages = vec![StageReport {
            name: STAGE_STRIKE.into(),
            rollouts: evals,
            seconds: t.elapsed().as_secs_f64(),
            best_cost: {
                let k = rank::rank_key(target, &best.measures);
                k.0 as f64 * 1e3 + k.1
            },
        }];
        let result = SweepResult::new(
            Found {
                target: target.clone(),
                top: vec![best.clone()],
                best,
                best_motion,
                stages,
                unreachable_reason: crate::sweep::unreachable_reason(self.arm(), target, &setup),
                seconds: t_all.elapsed().as_secs_f64(),
                backend: self.strike_backend(),
                seed: self.file().build.seed,
                samples: 0,
                rounds: 0,
                region: self.region.clone(),
            },
            self.stats(),
            &self.fitted_model().styles,
            &setup,
        );
        Ok((result, chosen))
    }

    fn strike_backend(&self) -> crate::engine::BackendInfo {
        crate::engine::BackendInfo {
            backend: "map".into(),
            adapter: format!(
                "style map ({} of {} balls hit, {:?}), time-scaled warm starts, f64 affine strike polish in process",
                self.hits(),
                self.file().balls.len(),
                self.file().interpolant
            ),
            device_type: "Cpu".into(),
        }
    }

    /// The candidate crossings of the map's box (module docs), unranked.
    fn strike_candidates(
        &self,
        ball: &Ball,
        track: &BallTrack,
        situation: &Situation,
    ) -> Result<Vec<Candidate>> {
        let dt = situation.dt;
        let t_max = match situation.duration_range {
            Some((_, hi)) => hi,
            None => situation.duration,
        };
        let (w0, w1) = ball.window.unwrap_or((0.0, t_max));
        let bx = self.file().build.ball_box;
        let grown: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let m = BOX_MARGIN * (bx.max[i] - bx.min[i]);
            [bx.min[i] - m, bx.max[i] + m]
        });
        let inside = |p: [f64; 3]| (0..3).all(|i| p[i] >= grown[i][0] && p[i] <= grown[i][1]);
        let n = (t_max / dt).floor() as usize;
        let times: Vec<f64> = (0..=n)
            .map(|k| k as f64 * dt)
            .filter(|t| *t >= w0 && *t <= w1)
            .filter(|t| track.position(*t).is_some_and(inside))
            .collect();
        let pick: Vec<f64> = if times.len() <= CANDIDATE_TIMES {
            times
        } else {
            (0..CANDIDATE_TIMES)
                .map(|i| times[i * (times.len() - 1) / (CANDIDATE_TIMES - 1)])
                .collect()
        };
        let tau_m = self.setup().tau;
        let rate = situation.tau_rate;
        let mut out = Vec::new();
        for t in pick {
            let Some(c) = track.position(t) else { continue };
            let Some(style) = self.warm_start(c) else {
                continue;
            };
            let Some((t_m, d)) = self.map_hit_time(&style, c) else {
                continue;
            };
            if t_m.is_nan() || t_m <= 0.0 {
                continue;
            }
            let free = tau_m * t / (t_m * rate);
            let duration = match situation.duration_range {
                Some((lo, hi)) => free.clamp(lo, hi),
                None => situation.duration,
            };
            let hit = t_m * rate * duration / tau_m;
            let miss = match track.position(hit) {
                Some(b) => d + dist(b, c),
                None => f64::INFINITY,
            };
            out.push(Candidate {
                naturalness: self.stats().distance(&style),
                style,
                duration,
                hit,
                miss,
            });
        }
        Ok(out)
    }

    /// The map motion of `style` (the map's own situation): its closest approach to `c`,
    /// as `(time, distance)`: the closest sample of the cached affine form, refined on
    /// the segments either side by projecting `c` onto them.
    fn map_hit_time(&self, style: &[f64], c: [f64; 3]) -> Option<(f64, f64)> {
        let aff = &self.affine;
        let mut memo = natural_hit::ClosestMemo::default();
        let (k, d2, tip) =
            self.bounds
                .closest(self.arm(), aff, style, c, (0, aff.steps), &mut memo);
        if !d2.is_finite() {
            return None;
        }
        let mut q = vec![0.0; aff.dofs];
        let mut tip_at = |k: usize| {
            aff.q_at(k, style, &mut q);
            self.arm().fk(&q).tip
        };
        let mut best = (k as f64, d2.sqrt());
        let segment = |a: usize, pa: [f64; 3], pb: [f64; 3], best: &mut (f64, f64)| {
            let ab: [f64; 3] = std::array::from_fn(|i| pb[i] - pa[i]);
            let n2 = ab.iter().map(|v| v * v).sum::<f64>();
            if n2 <= 0.0 {
                return;
            }
            let w = ((0..3).map(|i| (c[i] - pa[i]) * ab[i]).sum::<f64>() / n2).clamp(0.0, 1.0);
            let p: [f64; 3] = std::array::from_fn(|i| pa[i] + w * ab[i]);
            let d = dist(p, c);
            if d < best.1 {
                *best = (a as f64 + w, d);
            }
        };
        if k > 0 {
            let pa = tip_at(k - 1);
            segment(k - 1, pa, tip, &mut best);
        }
        if k < aff.steps {
            let pb = tip_at(k + 1);
            segment(k, tip, pb, &mut best);
        }
        Some((best.0 * aff.dt, best.1))
    }

    /// Polishes candidate `c` at the situation `sit` (its duration), confirms every
    /// feasible style into `out`; returns whether one met the target with a plausible
    /// naturalness (the answer).
    #[allow(clippy::too_many_arguments)]
    fn polish_candidate(
        &self,
        target: &Target,
        ball: &Ball,
        sit: &Situation,
        c: &Candidate,
        opts: &QueryOptions,
        evals: &mut usize,
        out: &mut Vec<Confirmed>,
    ) -> Result<bool> {
        let model = self.fitted_model();
        let setup = self.setup_for(sit);
        let (k0, k1) = ball_window(&setup, ball.window)?;
        let k_hit = (c.hit / setup.dt).round() as usize;
        let window = (
            k_hit.saturating_sub(STRIKE_WINDOW).max(k0),
            (k_hit + STRIKE_WINDOW).min(k1).min(setup.steps),
        );
        if window.0 > window.1 {
            return Ok(false);
        }
        let aff = AffineRollout::positions(model, &setup)?;
        let vel = match ball.hit_velocity {
            Some(_) => Some(AffineRollout::velocities(model, &setup)?),
            None => None,
        };
        let bounds = natural_hit::LimitBounds::new(&aff, self.arm());
        let execution = natural_hit::ExecutionRows::of(model, &setup, self.arm());
        let hp = HitProblem {
            positions: &aff,
            velocities: vel.as_ref(),
            arm: self.arm(),
            ball,
            window,
            stats: self.stats(),
            execution: execution.as_ref(),
        };
        let plausible = 2.0 * c.naturalness + 2.0;
        let confirm = |style: Vec<f64>, out: &mut Vec<Confirmed>| -> bool {
            let (m, motion) = self.strike_confirm(target, &setup, &style);
            let done = m.met && m.naturalness <= plausible;
            out.push(Confirmed {
                measured: (report(style, m), motion),
                situation: sit.clone(),
            });
            done
        };
        // The most natural hit from the warm start itself.
        let nat = natural_hit::most_natural_hit_in(&hp, &bounds, &c.style, &opts.hit)?;
        *evals += nat.evaluations;
        if nat.feasible && confirm(nat.style, out) {
            return Ok(true);
        }
        // Gauss-Newton on the strike's miss, then the most natural hit from there.
        let gn = crate::sweep::strike::polish_strike(
            &aff,
            self.arm(),
            ball,
            window,
            &c.style,
            self.stats(),
            &opts.gauss_newton,
        )?;
        *evals += gn.evaluations;
        if !gn.x.iter().all(|v| v.is_finite()) {
            return Ok(false);
        }
        let nat = natural_hit::most_natural_hit_in(&hp, &bounds, &gn.x, &opts.hit)?;
        *evals += nat.evaluations;
        let style = if nat.feasible { nat.style } else { gn.x };
        Ok(confirm(style, out))
    }

    /// The f64 confirmation of a strike's candidate in `setup`.
    fn strike_confirm(
        &self,
        target: &Target,
        setup: &RolloutSetup,
        style: &[f64],
    ) -> (measure::Measures, Option<measure::Motion>) {
        let basis = (setup == self.setup()).then_some(&self.basis);
        measure::reference_with(
            self.fitted_model(),
            self.arm(),
            target,
            setup,
            self.stats(),
            style,
            basis,
        )
    }
}

/// Ranks candidates: predicted miss within [`NEAR_RADII`] radii first, by naturalness,
/// then the others by predicted miss.
fn rank_candidates(cands: &mut [Candidate], radius: f64) {
    let near = NEAR_RADII * radius;
    cands.sort_by(|a, b| {
        let (na, nb) = (a.miss <= near, b.miss <= near);
        nb.cmp(&na).then_with(|| {
            if na {
                a.naturalness.total_cmp(&b.naturalness)
            } else {
                a.miss.total_cmp(&b.miss)
            }
        })
    });
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn report(style: Vec<f64>, measures: measure::Measures) -> StyleReport {
    StyleReport {
        style,
        measures,
        stage: STAGE_STRIKE.into(),
    }
}
