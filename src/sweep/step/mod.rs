//! The step-over sweep (issue 24): the most natural gait of a rhythmic model whose swings
//! clear a [`StepOver`] target, the rhythmic twin of the reach over a box.
//!
//! A style `s` is rolled out on the cycle from phase 0 at the period `P` (the model's
//! nominal period, or the caller's) for `C` cycles (default [`DEFAULT_CYCLES`]) and
//! measured from `t = P` on ([`affine`]). It is **feasible** when
//!
//! ```text
//! clearance(s) >= margin + SAFETY            (step_over::clearance over the swing samples)
//! max_{k,d} |q''_kd(s)| <= 1.5 max_m max_{k,d} |q''_kd(s_m)|   (the demos' styles, same P)
//! rho_j(s) <= 0.10 - 1e-6                    (the jerk ripple of the whole motion)
//! ```
//!
//! (`SAFETY` = [`SAFETY`], 1 µm, so that the f64 re-measure of the answer, which differs
//! from the affine form by ~1e-13 m, and a reader's own FK cannot put it under the margin.)
//! The other two are issue 24's smoothness bars, held by every answer rather than checked
//! after it: peak `|q''|` within [`ACCELERATION_BAR`] times the demos' (their largest at the
//! same period: a rhythmic style's cycle has one shape at every period, its accelerations
//! scale as `1/P^2`), and the jerk ripple of [`crate::smoothness::jerk_figures`] at most
//! [`JERK_RIPPLE_BAR`]. The jerk bar binds: the default gait model (50 periodic kernels)
//! leaves a kernel-scale wiggle in the jerk, and its demos' own styles measure 0.04-0.20 at
//! 120 Hz, so the most natural clearing style alone can miss it. Among the feasible styles
//! the answer is the **most natural**: the smallest Mahalanobis distance to the
//! demonstrations' styles ([`Naturalness`], `d(s) = |u|`, `u = L^-1 (s - mu)`), the
//! discrete sweep's rule.
//!
//! Three stages, every style scored on the CPU by the f64 affine form ([`affine`]):
//!
//! 1. **cover**: the demos' mean style `mu` (the most natural of all), the demos' own
//!    styles, and `N` styles of the Owen-scrambled Sobol sequence over the demos' style box
//!    grown by [`super::region::DEFAULT_GROWTH`] spans per side (the discrete cover's
//!    region, [`super::region::Region`]);
//! 2. **refine**: from the `K` ([`StepConfig::rays`]) most natural feasible cover styles,
//!    bisection along the segment from `mu` to each, `s(t) = mu + t (s - mu)` (whose
//!    naturalness is `t d(s)`): with `mu` infeasible and `s` feasible, [`BISECTIONS`]
//!    halvings end on a feasible `t` within `2^-40` of the boundary;
//! 3. **polish**: the obstacle polish's most-natural-feasible search
//!    ([`super::natural::most_natural_feasible`], whitened coordinates) from the best.
//!
//! The answer is then rolled out once more by the f64 reference ([`crate::rhythmic::rollout()`])
//! and measured ([`step_over::measure`], the smoothness figures of [`crate::smoothness`]):
//! every reported measure is of that motion. When no style is feasible, the best is the
//! style of highest clearance among those within the acceleration bar (any style when
//! none is), and the result says why (`met: false`, `reason`).

pub mod affine;
pub mod clock;
pub mod motion;

use std::time::Instant;

use rayon::prelude::*;

pub use affine::{StepAffine, StepScore};
pub use clock::StepClock;
pub use motion::{step_motion, StepMotion};

use super::lowdisc::Sobol;
use super::natural::{most_natural_feasible, NaturalOptions};
use super::region::{Region, DEFAULT_GROWTH};
use super::report::StageReport;
use super::rng::Rng;
use crate::arm::Arm;
use crate::rhythmic::{self, RhythmicModel, RhythmicTrajectory};
use crate::smoothness;
use crate::task::step_over::{Leg, StepOver};
use crate::task::{DemoRange, Naturalness};
use crate::{Error, Result};

/// Default cycles rolled out (the first is not measured).
pub const DEFAULT_CYCLES: f64 = 3.0;
/// Default cover size.
pub const DEFAULT_STEP_SAMPLES: usize = 4096;
/// Default rays bisected in the refine stage.
pub const DEFAULT_RAYS: usize = 8;
/// Halvings of a refine ray.
pub const BISECTIONS: usize = 40;
/// Clearance asked beyond the margin while searching, m.
pub const SAFETY: f64 = 1e-6;
/// The smoothness bar on peak `|q''|`: this many times the demos' largest (same period).
pub const ACCELERATION_BAR: f64 = 1.5;
/// The smoothness bar on the jerk ripple ([`crate::smoothness::jerk_figures`]).
pub const JERK_RIPPLE_BAR: f64 = 0.10;
/// Largest cover.
pub const MAX_STEP_SAMPLES: usize = 1 << 20;

/// Settings of the step sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct StepConfig {
    /// The period, s (`None`: the model's nominal period).
    pub period: Option<f64>,
    /// Cycles rolled out, > 1 (the first is not measured).
    pub cycles: f64,
    /// Sobol cover styles.
    pub samples: usize,
    /// Seed of the cover's scrambling and the polish's draws.
    pub seed: u64,
    /// Rays bisected in the refine stage (>= 1).
    pub rays: usize,
    /// The polish's settings.
    pub polish: NaturalOptions,
}

impl Default for StepConfig {
    fn default() -> Self {
        StepConfig {
            period: None,
            cycles: DEFAULT_CYCLES,
            samples: DEFAULT_STEP_SAMPLES,
            seed: 1,
            rays: DEFAULT_RAYS,
            polish: NaturalOptions {
                iterations: 12,
                line_points: 16,
                random_points: 48,
                initial_radius: 0.5,
                tolerance: 1e-3,
            },
        }
    }
}

impl StepConfig {
    /// Checks the settings, naming the flag.
    pub fn validate(&self) -> Result<()> {
        if let Some(p) = self.period {
            if !(p.is_finite() && p > 0.0) {
                return Err(Error::invalid(
                    "--period",
                    format!("expected a period > 0 s, got {p}"),
                ));
            }
        }
        if !(self.cycles.is_finite() && self.cycles > 1.0 && self.cycles <= 1000.0) {
            return Err(Error::invalid(
                "--cycles",
                format!(
                    "expected more than 1 and at most 1000 cycles (the first is not measured), got {}",
                    self.cycles
                ),
            ));
        }
        if self.samples == 0 || self.samples > MAX_STEP_SAMPLES {
            return Err(Error::invalid(
                "--samples",
                format!(
                    "a step sweep covers 1..={MAX_STEP_SAMPLES} styles, got {}",
                    self.samples
                ),
            ));
        }
        if self.rays == 0 {
            return Err(Error::invalid("rays", "at least one ray is refined"));
        }
        Ok(())
    }
}

/// Every measure of the answer (f64 reference rollout).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepMeasures {
    /// Lowest height of the shank or the foot above the obstacle over the band in a
    /// measured swing, m (`null`: nothing passed over it).
    pub clearance: f64,
    /// Time of that sample, s.
    pub time: f64,
    /// `"shank"` or `"foot"`.
    pub body: Option<&'static str>,
    /// x of that lowest point, m.
    pub x: f64,
    /// Measured swing samples.
    pub swing_samples: usize,
    /// `clearance >= margin`.
    pub cleared: bool,
    /// Mahalanobis distance to the demos' styles.
    pub naturalness: f64,
    /// Peak `|q''|` over the measured samples, rad/s^2.
    pub peak_acceleration: f64,
    /// The bar on it: [`ACCELERATION_BAR`] times the demos' styles' largest, rad/s^2.
    pub acceleration_bar: f64,
    /// The jerk ripple of the whole motion ([`smoothness::jerk_figures`]).
    pub jerk_ripple: f64,
    /// The acceleration ripple of the whole motion ([`smoothness::measure`]).
    pub acceleration_ripple: f64,
}

/// The answer: a style and its measures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepBest {
    /// The style, length J.
    pub style: Vec<f64>,
    /// The stage that found it: `mean`, `cover`, `refine` or `polish`.
    pub stage: String,
    /// Its measures.
    pub measures: StepMeasures,
}

/// What a step sweep reports (`result.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepSweep {
    /// Always `"step_over"`.
    pub task: &'static str,
    /// The target.
    pub target: StepOver,
    /// Whether the answer clears the target with its margin within the acceleration bar.
    pub met: bool,
    /// Why not, when not met.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The answer.
    pub best: StepBest,
    /// The naturalness of the demos' own styles.
    pub demo_range: DemoRange,
    /// The highest clearance any scored style reached, m.
    pub highest_clearance: f64,
    /// The period, s.
    pub period: f64,
    /// Cycles rolled out.
    pub cycles: f64,
    /// Step, s.
    pub dt: f64,
    /// The first measured time, s (one period).
    pub measured_from: f64,
    /// The anchor g per DoF.
    pub anchor: Vec<f64>,
    /// The DoF names (the trajectory's columns).
    pub dof_names: Vec<String>,
    /// The stages' work (`best_cost`: the best feasible naturalness, `null` when none).
    pub stages: Vec<StageReport>,
    /// Largest `|q|` difference between the affine form and the f64 rollout of the
    /// answer over the measured samples, rad.
    pub affine_error: f64,
    /// The answer's f64 rollout (not serialised).
    #[serde(skip)]
    pub motion: RhythmicTrajectory,
}

/// The search's view of one problem: the affine form, the target, the leg.
struct Search<'a> {
    affine: StepAffine,
    target: &'a StepOver,
    leg: Leg,
    arm: &'a Arm,
    bar: f64,
}

impl Search<'_> {
    fn score(&self, s: &[f64]) -> StepScore {
        self.affine.score(self.target, &self.leg, self.arm, s)
    }

    /// Within the smoothness bars.
    fn smooth(&self, sc: &StepScore) -> bool {
        sc.peak_acceleration <= self.bar && sc.jerk_ripple <= JERK_RIPPLE_BAR - 1e-6
    }

    fn feasible(&self, sc: &StepScore) -> bool {
        sc.clearance.clearance >= self.target.margin + SAFETY && self.smooth(sc)
    }

    /// Scores a row-major batch of styles on every core.
    fn scores(&self, styles: &[f64], j: usize) -> Vec<StepScore> {
        styles.par_chunks(j).map(|s| self.score(s)).collect()
    }
}

/// Bisection along `mu + t (s - mu)`, `t` in `(0, 1]`, `s` feasible and `mu` not: the
/// smallest feasible `t` found, its style, and the scores spent.
fn bisect(search: &Search<'_>, mu: &[f64], s: &[f64]) -> (Vec<f64>, usize) {
    let at = |t: f64| -> Vec<f64> { mu.iter().zip(s).map(|(m, v)| m + t * (v - m)).collect() };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if search.feasible(&search.score(&at(mid))) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (at(hi), BISECTIONS)
}

/// One stage's report.
fn stage(name: &str, rollouts: usize, t: Instant, best: f64) -> StageReport {
    StageReport {
        name: name.into(),
        rollouts,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: best,
    }
}

/// Styles scored between two looks at the stop flag of [`sweep_step_until`] (about 30 ms
/// of the cover on one core).
pub const STOP_BLOCK: usize = 4096;

/// Sweeps `model`'s style space for the most natural gait of the leg `arm` that clears
/// `target` (see the module docs). The model's DoFs drive the arm's joints by name.
pub fn sweep_step(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    cfg: &StepConfig,
) -> Result<StepSweep> {
    sweep_step_until(model, arm, target, cfg, &|| false)?
        .ok_or_else(|| Error::invalid("search", "stopped"))
}

/// [`sweep_step`] that looks at `stop` between blocks of [`STOP_BLOCK`] cover styles, between
/// refine rays and between polish batches, and returns `None` soon after it says stop
/// (Ctrl-C): nothing of the unfinished search is kept.
pub fn sweep_step_until(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    cfg: &StepConfig,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Option<StepSweep>> {
    cfg.validate()?;
    target.validate()?;
    let leg = Leg::from_arm(arm)?;
    let order = arm.joint_order(&model.dof_names)?;
    let j = model.n_styles();
    let clock = StepClock {
        period: cfg.period.unwrap_or(model.period),
        cycles: cfg.cycles,
        dt: model.demos[model.nominal].dt,
    };
    let stats = Naturalness::from_styles(&model.styles)?;
    let demo_range = stats.demo_range(&model.styles);
    let affine = StepAffine::new(model, &clock, order.as_deref())?;
    let demo_peak = model
        .styles
        .iter()
        .map(|s| affine.peak_acceleration(s))
        .fold(0.0, f64::max);
    let search = Search {
        affine,
        target,
        leg,
        arm,
        bar: ACCELERATION_BAR * demo_peak,
    };
    let mu = stats.mean().to_vec();

    // Stage 1: the mean, the demos, the Sobol cover.
    let t = Instant::now();
    let flat: Vec<f64> = model.styles.iter().flatten().copied().collect();
    let region = Region::from_styles(&flat, j, DEFAULT_GROWTH)?;
    let sobol = Sobol::new(j, cfg.seed)?;
    let mut styles = mu.clone();
    styles.extend_from_slice(&flat);
    let mut u = vec![0.0; j];
    let mut s = vec![0.0; j];
    for i in 0..cfg.samples {
        sobol.point(i as u32, &mut u);
        region.map_unit(&u, &mut s);
        styles.extend_from_slice(&s);
    }
    let mut scores = Vec::with_capacity(styles.len() / j);
    for block in styles.chunks(STOP_BLOCK * j) {
        if stop() {
            return Ok(None);
        }
        scores.extend(search.scores(block, j));
    }
    let n = scores.len();
    let natural: Vec<f64> = styles.chunks(j).map(|s| stats.distance(s)).collect();
    let mut feasible: Vec<usize> = (0..n).filter(|&i| search.feasible(&scores[i])).collect();
    feasible.sort_by(|&a, &b| natural[a].total_cmp(&natural[b]).then(a.cmp(&b)));
    let highest = scores
        .iter()
        .map(|x| x.clearance.clearance)
        .fold(f64::NEG_INFINITY, f64::max);
    let row = |i: usize| styles[i * j..(i + 1) * j].to_vec();
    let best_nat = feasible.first().map_or(f64::INFINITY, |&i| natural[i]);
    let mut stages = vec![stage("cover", n, t, best_nat)];

    let Some(&first) = feasible.first() else {
        // Nothing clears: the highest clearance within the bars (any style when none is).
        let within: Vec<usize> = (0..n).filter(|&i| search.smooth(&scores[i])).collect();
        let pool: Vec<usize> = if within.is_empty() {
            (0..n).collect()
        } else {
            within
        };
        let pick = pool
            .iter()
            .copied()
            .max_by(|&a, &b| {
                let (ca, cb) = (scores[a].clearance.clearance, scores[b].clearance.clearance);
                ca.total_cmp(&cb).then(b.cmp(&a))
            })
            .unwrap_or(0);
        let clearing = (0..n)
            .filter(|&i| scores[i].clearance.clearance >= target.margin + SAFETY)
            .count();
        let reason = format!(
            "no style of {n} scored clears height {} m with margin {} m: the highest clearance found is {:.4} m{}",
            target.height,
            target.margin,
            highest,
            if clearing > 0 {
                format!(
                    " ({clearing} styles clear it but break a smoothness bar: peak |q''| <= {:.1} rad/s^2, jerk ripple <= {JERK_RIPPLE_BAR})",
                    search.bar
                )
            } else {
                String::new()
            }
        );
        return finish(
            model,
            &search,
            &clock,
            &stats,
            demo_range,
            (row(pick), if pick == 0 { "mean" } else { "cover" }),
            highest,
            stages,
            Some(reason),
        )
        .map(Some);
    };
    if first == 0 {
        // The mean itself clears: nothing is more natural.
        return finish(
            model,
            &search,
            &clock,
            &stats,
            demo_range,
            (mu, "mean"),
            highest,
            stages,
            None,
        )
        .map(Some);
    }

    // Stage 2: bisection from the mean towards the most natural feasible cover styles.
    let t = Instant::now();
    let rays: Vec<(Vec<f64>, usize)> = feasible
        .iter()
        .take(cfg.rays)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&&i| bisect(&search, &mu, &row(i)))
        .collect();
    if stop() {
        return Ok(None);
    }
    let mut best = (row(first), "cover");
    let mut best_n = natural[first];
    let mut spent = 0;
    for (s, e) in rays {
        spent += e;
        let d = stats.distance(&s);
        if d < best_n {
            best = (s, "refine");
            best_n = d;
        }
    }
    stages.push(stage("refine", spent, t, best_n));

    // Stage 3: the most natural feasible point near the best, in whitened coordinates.
    let t = Instant::now();
    let mut rng = Rng::new(cfg.seed);
    let u0 = stats.whiten(&best.0);
    let polished = most_natural_feasible(&u0, &cfg.polish, &mut rng, |us| {
        if stop() {
            return Err(Error::invalid("search", "stopped"));
        }
        let ss: Vec<f64> = us.chunks(j).flat_map(|u| stats.unwhiten(u)).collect();
        Ok(search
            .scores(&ss, j)
            .iter()
            .map(|sc| search.feasible(sc))
            .collect())
    });
    if stop() {
        return Ok(None);
    }
    let rep = polished?;
    if rep.norm < best_n {
        best = (stats.unwhiten(&rep.u), "polish");
        best_n = rep.norm;
    }
    stages.push(stage("polish", rep.evaluations, t, best_n));
    finish(
        model, &search, &clock, &stats, demo_range, best, highest, stages, None,
    )
    .map(Some)
}

/// The f64 reference rollout of the answer and its report.
#[allow(clippy::too_many_arguments)]
fn finish(
    model: &RhythmicModel,
    search: &Search<'_>,
    clock: &StepClock,
    stats: &Naturalness,
    demo_range: DemoRange,
    best: (Vec<f64>, &str),
    highest: f64,
    stages: Vec<StageReport>,
    reason: Option<String>,
) -> Result<StepSweep> {
    let (style, stage) = best;
    let motion = rhythmic::rollout(model, &clock.spec(model, &style))?;
    let sm = motion::measure_rolled(model, search.arm, search.target, clock, &motion.trajectory)?;
    let tr = &sm.motion.trajectory;
    let (dn, first) = (model.dofs(), sm.first);
    let affine_error = search.affine.positions(&style)[first..]
        .iter()
        .flatten()
        .zip(&tr.positions[first * dn..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let c = sm.clearance;
    let peak = tr.accelerations[first * dn..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let jerk = smoothness::jerk_figures(&tr.positions, dn, clock.dt)?;
    let acc = smoothness::measure(&tr.velocities, dn, clock.dt)?;
    let cleared = c.met;
    let met = reason.is_none() && cleared && peak <= search.bar && jerk.ripple <= JERK_RIPPLE_BAR;
    let reason = match (met, reason) {
        (true, _) => None,
        (false, Some(r)) => Some(r),
        (false, None) => Some(format!(
            "the f64 rollout of the answer does not verify: clearance {:.6} m (margin {} m), peak |q''| {:.2} rad/s^2 (bar {:.2}), jerk ripple {:.4} (bar {JERK_RIPPLE_BAR})",
            c.clearance, search.target.margin, peak, search.bar, jerk.ripple
        )),
    };
    Ok(StepSweep {
        task: "step_over",
        target: search.target.clone(),
        met,
        reason,
        best: StepBest {
            measures: StepMeasures {
                clearance: c.clearance,
                time: c.time,
                body: c.body.map(|b| b.name()),
                x: c.x,
                swing_samples: c.swing_samples,
                cleared,
                naturalness: stats.distance(&style),
                peak_acceleration: peak,
                acceleration_bar: search.bar,
                jerk_ripple: jerk.ripple,
                acceleration_ripple: acc.ripple,
            },
            style,
            stage: stage.into(),
        },
        demo_range,
        highest_clearance: highest.max(c.clearance),
        period: clock.period,
        cycles: clock.cycles,
        dt: clock.dt,
        measured_from: tr.t[first],
        anchor: model.anchor.clone(),
        dof_names: model.dof_names.clone(),
        stages,
        affine_error,
        motion,
    })
}
