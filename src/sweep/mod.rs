//! Style-space search: find the style whose rollout meets a target, in three stages.
//!
//! 1. **Cover** ([`lowdisc`], [`region`]): `N` styles from an Owen-scrambled Sobol sequence
//!    over the demonstrations' style box grown by [`region::DEFAULT_GROWTH`] spans per
//!    side, every one rolled out and scored by the [`Engine`] (CPU or GPU: the sweep only
//!    talks to the trait).
//! 2. **Refine** ([`cem`]): cross-entropy rounds around the `K` best *distinct* candidates
//!    (pairwise at least [`cem::CemOptions::min_distance`] apart in normalised region
//!    coordinates), all modes' draws scored in one batch per round.
//! 3. **Polish** ([`polish`]): for a ball, Gauss-Newton on `s` from every mode, using the
//!    exact affine form `q_k(s) = base_k + gain_k s` (fixed goal and tau) and the arm's
//!    position Jacobian, so the residual `tip(q_k*(s)) - c` at the closest sample `k*` and
//!    its derivative are exact; it drives the miss to <= 1 mm wherever a hit exists. For an
//!    obstacle, from every clearing mode, the most natural style that still clears with
//!    the margin (search in whitened style space).
//!
//! The cost that orders candidates is [`objective::Goal::cost`]. Every reported measure is
//! recomputed on the f64 reference path ([`crate::rollout::rollout`], [`Arm::fk`],
//! [`Target::evaluate`]), not taken from the f32 engine. Among the polished candidates
//! the best is, for a ball: a feasible hit with miss <= 1 mm if any (the most natural of
//! those), else a feasible hit, else the smallest cost; for an obstacle: the most natural
//! feasible clearing style, else the smallest cost.
//!
//! **Reachability.** Before searching, a workspace bound is checked: with `p_0` the first
//! joint's origin and `R = sum_{i>=1} |p_i| + |p_tip|` (the lengths of the fixed
//! translations after it), no tip is farther than `R` from `p_0` and no point of the arm is
//! higher than `p_0,z + R`. A ball with `|c - p_0| - R > radius` (or a time window that
//! holds no sample), or an obstacle with `height + margin > p_0,z + R` is reported as
//! unreachable after a reduced search (at most [`UNREACHABLE_SAMPLES`] cover samples, no
//! refine; the ball still gets the Gauss-Newton polish, which finds the true closest
//! approach) so that the best style and its honest distance are still written.
//!
//! The same seed and backend give the same result.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod cem;
pub mod lowdisc;
pub mod objective;
pub mod polish;
pub mod region;
pub mod rng;

use std::time::Instant;

use crate::arm::Arm;
use crate::engine::{
    BackendInfo, BallSpec, Batch, Engine, Objective, ObstacleSpec, Problem, RolloutSetup, Score,
};
use crate::model::Model;
use crate::rollout::{self, RolloutSpec, StyleSchedule};
use crate::task::{self, Naturalness, Target};
use crate::{Error, Result};
use cem::{Candidate, CemOptions};
use objective::{Goal, Whitener};
use polish::{GaussNewtonOptions, NaturalOptions};
use region::Region;
use rng::Rng;

/// Result file format version.
pub const FORMAT_VERSION: u32 = 1;

/// Cover samples used when the target is known to be out of reach.
pub const UNREACHABLE_SAMPLES: usize = 4096;

/// Default number of cover samples.
pub const DEFAULT_SAMPLES: usize = 65_536;

/// A polished ball hit is "exact" when the miss is at most this (metres).
pub const EXACT_HIT: f64 = 1e-3;

/// Every setting of a sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepConfig {
    /// Cover samples `N`.
    pub samples: usize,
    /// Refine rounds.
    pub rounds: usize,
    /// Distinct candidates kept and reported (`K`).
    pub top: usize,
    /// Seed of the Sobol scrambling and the refine draws.
    pub seed: u64,
    /// Growth factor of the demos' style box.
    pub growth: f64,
    /// Styles per engine call (progress granularity; engines chunk further themselves).
    pub chunk: usize,
    /// Refine settings (`rounds` is taken from [`SweepConfig::rounds`]).
    pub cem: CemOptions,
    /// Ball polish settings.
    pub gauss_newton: GaussNewtonOptions,
    /// Obstacle polish settings.
    pub natural: NaturalOptions,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            samples: DEFAULT_SAMPLES,
            rounds: 4,
            top: 5,
            seed: 1,
            growth: region::DEFAULT_GROWTH,
            chunk: 16_384,
            cem: CemOptions::default(),
            gauss_newton: GaussNewtonOptions::default(),
            natural: NaturalOptions::default(),
        }
    }
}

impl SweepConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.samples == 0 || self.samples > u32::MAX as usize {
            return Err(Error::invalid(
                "--samples",
                format!("must be in 1..=2^32-1, got {}", self.samples),
            ));
        }
        if self.top == 0 {
            return Err(Error::invalid("--top", "must be at least 1"));
        }
        if self.chunk == 0 {
            return Err(Error::invalid("chunk", "must be at least 1"));
        }
        if !(self.growth.is_finite() && self.growth >= 0.0) {
            return Err(Error::invalid(
                "growth",
                format!("must be finite and >= 0, got {}", self.growth),
            ));
        }
        self.cem.validate()
    }
}

/// Where the rollouts start and end, and their timing: the same for every style.
///
/// [`default_setup`]: start and goal are the means of the demonstrations' starts and goals,
/// tau, dt and the number of steps those of the nominal demonstration.
pub fn default_setup(model: &Model) -> Result<RolloutSetup> {
    let m = model.demos.len();
    if m == 0 {
        return Err(Error::invalid("model", "has no demonstrations"));
    }
    let d = model.dofs();
    let mut y0 = vec![0.0; d];
    let mut goal = vec![0.0; d];
    for demo in &model.demos {
        for i in 0..d {
            y0[i] += demo.y0[i] / m as f64;
            goal[i] += demo.goal[i] / m as f64;
        }
    }
    let nominal = model.demo_setup(model.nominal)?;
    let dt = model.dt;
    let steps = (nominal.duration / dt).round().max(1.0) as usize;
    Ok(RolloutSetup {
        y0,
        goal,
        tau: model.constants.tau,
        dt,
        steps,
    })
}

/// The engine objective of a target.
pub fn engine_objective(target: &Target) -> Objective {
    match target {
        Target::Ball(b) => Objective::Ball(BallSpec {
            center: b.position,
            radius: b.radius,
            window: b.window,
        }),
        Target::Obstacle(o) => Objective::Obstacle(ObstacleSpec {
            x: (o.footprint_min[0], o.footprint_max[0]),
            y: (o.footprint_min[1], o.footprint_max[1]),
            top: o.height,
            margin: o.margin,
        }),
    }
}

/// Every measure of one style, from the f64 reference path. Non-finite values (a
/// clearance when nothing passes over the footprint, a limit margin of an arm with only
/// continuous joints) are written as `null` in JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Measures {
    /// Feasible and the task met.
    pub met: bool,
    /// Ball: miss distance <= radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hit: Option<bool>,
    /// Ball: smallest tip-to-centre distance, m.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub miss_distance: Option<f64>,
    /// Ball: time of the closest approach, s.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub miss_time: Option<f64>,
    /// Obstacle: clearance >= margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cleared: Option<bool>,
    /// Obstacle: lowest height above the box top while over the footprint, m (`null`:
    /// never over it).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub clearance: Option<f64>,
    /// Obstacle: time of that lowest point, s.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_opt_finite"
    )]
    pub clearance_time: Option<f64>,
    /// Smallest distance to a joint limit over the motion, rad (negative: violated).
    #[serde(serialize_with = "ser_finite")]
    pub limit_margin: f64,
    /// `limit_margin >= 0` and not diverged.
    pub feasible: bool,
    /// Mahalanobis distance of the style to the demonstrations' styles.
    pub naturalness: f64,
    /// The rollout produced a non-finite state.
    pub diverged: bool,
}

fn ser_finite<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

fn ser_opt_finite<S: serde::Serializer>(
    v: &Option<f64>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    match v {
        Some(x) if x.is_finite() => s.serialize_f64(*x),
        _ => s.serialize_none(),
    }
}

impl Measures {
    /// The task measure (miss distance or clearance).
    pub fn measure(&self) -> f64 {
        self.miss_distance.or(self.clearance).unwrap_or(f64::NAN)
    }
}

/// A style and its measures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StyleReport {
    /// The style, length J.
    pub style: Vec<f64>,
    /// Its measures (f64 reference).
    pub measures: Measures,
    /// Which stage produced it: `cover`, `refine` or `polish`.
    pub stage: String,
}

/// One stage's work.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StageReport {
    /// `cover`, `refine` or `polish`.
    pub name: String,
    /// Rollouts evaluated (engine rollouts, or f64 affine rollouts for the ball polish).
    pub rollouts: usize,
    /// Wall time, s.
    pub seconds: f64,
    /// The objective cost ([`objective::Goal::cost`]) of the best candidate after the
    /// stage (for polish: of the reported best, from its reference measures).
    pub best_cost: f64,
}

/// The target as searched (metres, base frame).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetReport {
    /// A ball.
    Ball {
        /// Centre.
        position: [f64; 3],
        /// Radius.
        radius: f64,
        /// Time window, s.
        #[serde(skip_serializing_if = "Option::is_none")]
        window: Option<(f64, f64)>,
    },
    /// A box obstacle.
    Obstacle {
        /// Top face z.
        height: f64,
        /// Bottom face z.
        floor: f64,
        /// Footprint corners.
        footprint: Footprint,
        /// Required clearance.
        margin: f64,
    },
}

impl TargetReport {
    /// The report of a target.
    pub fn of(target: &Target) -> TargetReport {
        match target {
            Target::Ball(b) => TargetReport::Ball {
                position: b.position,
                radius: b.radius,
                window: b.window,
            },
            Target::Obstacle(o) => TargetReport::Obstacle {
                height: o.height,
                floor: o.floor,
                footprint: Footprint {
                    min: o.footprint_min,
                    max: o.footprint_max,
                },
                margin: o.margin,
            },
        }
    }
}

/// An obstacle's footprint rectangle, as in the target file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// `[x, y]` of the lower corner.
    pub min: [f64; 2],
    /// `[x, y]` of the upper corner.
    pub max: [f64; 2],
}

/// The rollout setup as searched.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SetupReport {
    /// Start posture, rad.
    pub y0: Vec<f64>,
    /// Goal posture, rad.
    pub goal: Vec<f64>,
    /// Temporal scale, s.
    pub tau: f64,
    /// Step, s.
    pub dt: f64,
    /// Steps (`steps + 1` samples).
    pub steps: usize,
}

/// Everything a sweep found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepResult {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The target.
    pub target: TargetReport,
    /// Whether the best style meets the target.
    pub met: bool,
    /// Whether the workspace check allowed the target to be met.
    pub reachable: bool,
    /// Why the target was judged out of reach (or `null`).
    pub unreachable_reason: Option<String>,
    /// The best style.
    pub best: StyleReport,
    /// Up to K distinct styles, best first (the best included).
    pub top: Vec<StyleReport>,
    /// Cover, refine, polish.
    pub stages: Vec<StageReport>,
    /// All rollouts evaluated.
    pub rollouts: usize,
    /// Wall time of the search, s.
    pub seconds: f64,
    /// The engine.
    pub backend: BackendInfo,
    /// Seed.
    pub seed: u64,
    /// Cover samples requested.
    pub samples: usize,
    /// Refine rounds requested.
    pub rounds: usize,
    /// The search region.
    pub region: Region,
    /// Start, goal and timing of every rollout.
    pub setup: SetupReport,
    /// The model used (set by the caller: a path, or the built-in set it was learned from).
    pub model: String,
    /// The arm used (set by the caller).
    pub arm: String,
}

/// A progress event: `done` of `total` rollouts of `stage`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress<'a> {
    /// `cover`, `refine` or `polish`.
    pub stage: &'a str,
    /// Rollouts done in this stage.
    pub done: usize,
    /// Rollouts planned in this stage (an estimate for refine and polish).
    pub total: usize,
}

/// The f64 reference motion of one style: joint angles, elbow and tip.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The trajectory (positions, velocities, accelerations).
    pub trajectory: rollout::Trajectory,
    /// Elbow point per sample.
    pub elbow: Vec<[f64; 3]>,
    /// Tip point per sample.
    pub tip: Vec<[f64; 3]>,
}

/// Rolls `style` out on the f64 reference path and computes the elbow and tip.
pub fn motion(model: &Model, arm: &Arm, setup: &RolloutSetup, style: &[f64]) -> Result<Motion> {
    let spec = RolloutSpec {
        style: StyleSchedule::Constant(style.to_vec()),
        y0: setup.y0.clone(),
        goal: setup.goal.clone(),
        tau: setup.tau,
        dt: setup.dt,
        duration: setup.steps as f64 * setup.dt,
    };
    let trajectory = rollout::rollout(model, &spec)?;
    let (mut elbow, mut tip) = (
        Vec::with_capacity(trajectory.len()),
        Vec::with_capacity(trajectory.len()),
    );
    for k in 0..trajectory.len() {
        let p = arm.fk(trajectory.position(k));
        elbow.push(p.elbow);
        tip.push(p.tip);
    }
    Ok(Motion {
        trajectory,
        elbow,
        tip,
    })
}

/// Every measure of `style` on the f64 reference path.
pub fn reference_measures(
    model: &Model,
    arm: &Arm,
    target: &Target,
    setup: &RolloutSetup,
    nat: &Naturalness,
    style: &[f64],
) -> Measures {
    let naturalness = nat.distance(style);
    let (outcome, limit_margin, diverged) = match motion(model, arm, setup, style) {
        Ok(m) => {
            let postures: Vec<&[f64]> = (0..m.trajectory.len())
                .map(|k| m.trajectory.position(k))
                .collect();
            let lm = task::limit_margin(arm.limits(), &postures);
            (
                Some(target.evaluate(&m.trajectory.t, &m.elbow, &m.tip)),
                lm,
                false,
            )
        }
        Err(_) => (None, f64::NEG_INFINITY, true),
    };
    let feasible = !diverged && limit_margin >= 0.0;
    let (measure, time, task_met) = match outcome {
        Some(o) => (o.measure, o.time, o.met),
        None => (f64::NAN, f64::NAN, false),
    };
    let met = feasible && task_met;
    match target {
        Target::Ball(_) => Measures {
            met,
            hit: Some(task_met),
            miss_distance: Some(measure),
            miss_time: Some(time),
            cleared: None,
            clearance: None,
            clearance_time: None,
            limit_margin,
            feasible,
            naturalness,
            diverged,
        },
        Target::Obstacle(_) => Measures {
            met,
            hit: None,
            miss_distance: None,
            miss_time: None,
            cleared: Some(task_met),
            clearance: Some(measure),
            clearance_time: Some(time),
            limit_margin,
            feasible,
            naturalness,
            diverged,
        },
    }
}

/// The workspace bound `(p_0, R)` of an arm (see the module docs).
pub fn reach_bound(arm: &Arm) -> ([f64; 3], f64) {
    let fixed = &arm.zchain().fixed;
    let p0 = fixed[0].trans;
    let norm = |t: [f64; 3]| (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    let r = fixed[1..].iter().map(|f| norm(f.trans)).sum();
    (p0, r)
}

/// Why a target cannot be met by any motion of the arm, or `None`.
pub fn unreachable_reason(arm: &Arm, target: &Target, setup: &RolloutSetup) -> Option<String> {
    let (p0, r) = reach_bound(arm);
    match target {
        Target::Ball(b) => {
            let c = b.position;
            let d =
                ((c[0] - p0[0]).powi(2) + (c[1] - p0[1]).powi(2) + (c[2] - p0[2]).powi(2)).sqrt();
            if d - r > b.radius {
                return Some(format!(
                    "the ball is {d:.3} m from the first joint but the arm reaches at most {r:.3} m: every style misses by at least {:.3} m",
                    d - r
                ));
            }
            if let Some((t0, t1)) = b.window {
                let end = setup.steps as f64 * setup.dt;
                if t1 < 0.0
                    || t0 > end
                    || (t1 - t0 < setup.dt && ((t0 / setup.dt).ceil() > (t1 / setup.dt).floor()))
                {
                    return Some(format!(
                        "the time window [{t0}, {t1}] s holds no sample of the {end:.3} s motion"
                    ));
                }
            }
            None
        }
        Target::Obstacle(o) => {
            // Every motion starts at y0 and ends at the goal: a forearm already over the
            // footprint and too low there can never clear.
            for (name, q) in [("start", &setup.y0), ("goal", &setup.goal)] {
                let p = arm.fk(q);
                if let Some(c) = task::obstacle::sample_clearance(o, p.elbow, p.tip) {
                    if c < o.margin {
                        return Some(format!(
                            "the forearm is over the footprint at the {name} posture with clearance {c:.3} m < margin {:.3} m: no motion clears",
                            o.margin
                        ));
                    }
                }
            }
            let top = p0[2] + r;
            if o.height + o.margin > top {
                return Some(format!(
                    "the obstacle top plus margin ({:.3} m) is above the highest point the arm can reach ({top:.3} m): no path over it clears (only motions that never pass over the footprint can)",
                    o.height + o.margin
                ));
            }
            None
        }
    }
}

/// One sweep's working state.
struct Run<'a> {
    engine: &'a mut dyn Engine,
    problem: Problem,
    goal: Goal,
    whitener: Whitener,
    chunk: usize,
}

impl Run<'_> {
    /// Scores f32 styles, in chunks, reporting progress.
    fn score(
        &mut self,
        styles: &[f32],
        stage: &str,
        done0: usize,
        total: usize,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<Vec<Score>> {
        let j = self.problem.n_styles();
        let n = styles.len() / j;
        let mut out = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            let e = (i + self.chunk).min(n);
            let s = self
                .engine
                .score(&self.problem, &Batch::new(&styles[i * j..e * j]))?;
            if s.len() != e - i {
                return Err(Error::Dimension {
                    what: "engine scores".into(),
                    expected: e - i,
                    got: s.len(),
                });
            }
            out.extend_from_slice(&s);
            i = e;
            progress(Progress {
                stage,
                done: done0 + i,
                total,
            });
        }
        Ok(out)
    }

    fn costs(&self, styles: &[f32], scores: &[Score]) -> Vec<f64> {
        let j = self.problem.n_styles();
        scores
            .iter()
            .zip(styles.chunks_exact(j))
            .map(|(sc, s)| self.goal.cost(sc, self.whitener.naturalness_f32(s)))
            .collect()
    }
}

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
    let j = model.n_styles();
    if arm.dof() != model.dofs() {
        return Err(Error::Dimension {
            what: "arm joints (must equal the model's DoFs)".into(),
            expected: model.dofs(),
            got: arm.dof(),
        });
    }
    let problem = Problem::new(model, Some(arm), engine_objective(target), setup.clone())?;
    let demo_styles: Vec<f64> = model.styles.iter().flatten().copied().collect();
    let region = Region::from_styles(&demo_styles, j, cfg.growth)?;
    let whitener = Whitener::from_styles(&model.styles)?;
    let nat = Naturalness::from_styles(&model.styles)?;
    let goal = Goal::of(target);
    let reason = unreachable_reason(arm, target, setup);
    let reachable = reason.is_none();
    let samples = if reachable {
        cfg.samples
    } else {
        cfg.samples.min(UNREACHABLE_SAMPLES)
    };
    let rounds = if reachable { cfg.rounds } else { 0 };
    let mut run = Run {
        engine,
        problem,
        goal,
        whitener,
        chunk: cfg.chunk,
    };
    let mut stages = Vec::new();

    // 1. Cover.
    let t = Instant::now();
    let sobol = lowdisc::Sobol::new(j, cfg.seed)?;
    let mut styles = vec![0f32; samples * j];
    {
        let mut u = vec![0.0; j];
        let mut s = vec![0.0; j];
        for i in 0..samples {
            sobol.point(i as u32, &mut u);
            region.map_unit(&u, &mut s);
            for k in 0..j {
                styles[i * j + k] = s[k] as f32;
            }
        }
    }
    let scores = run.score(&styles, "cover", 0, samples, progress)?;
    let costs = run.costs(&styles, &scores);
    let styles64: Vec<f64> = styles.iter().map(|&x| x as f64).collect();
    let keep = cem::select_distinct(&styles64, &costs, &region, cfg.top, cfg.cem.min_distance);
    let mut modes: Vec<Candidate> = keep
        .iter()
        .map(|&i| Candidate {
            style: styles64[i * j..(i + 1) * j].to_vec(),
            cost: costs[i],
        })
        .collect();
    if modes.is_empty() {
        // Every cover style diverged: keep the first one so that something is reported.
        modes.push(Candidate {
            style: styles64[..j].to_vec(),
            cost: f64::INFINITY,
        });
    }
    stages.push(StageReport {
        name: "cover".into(),
        rollouts: samples,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: modes[0].cost,
    });
    drop((styles, styles64, scores, costs));

    // 2. Refine.
    let t = Instant::now();
    let mut rng = Rng::new(cfg.seed ^ 0xC0FF_EE00_D15C_0DE5);
    let mut refine_rollouts = 0;
    let mut from_refine = vec![false; modes.len()];
    if rounds > 0 {
        let opts = CemOptions {
            rounds,
            ..cfg.cem.clone()
        };
        let total = rounds * modes.len() * opts.per_mode;
        let mut done = 0;
        let refined = cem::refine(&modes, &region, &opts, &mut rng, |batch| {
            let sc = run.score(batch, "refine", done, total, progress)?;
            done += sc.len();
            Ok(run.costs(batch, &sc))
        })?;
        refine_rollouts = refined.evaluations;
        from_refine = refined
            .modes
            .iter()
            .map(|m| !modes.iter().any(|c| c.style == m.style))
            .collect();
        modes = refined.modes;
    }
    stages.push(StageReport {
        name: "refine".into(),
        rollouts: refine_rollouts,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: modes[0].cost,
    });

    // 3. Polish.
    let t = Instant::now();
    let mut pool: Vec<(Vec<f64>, &'static str)> = modes
        .iter()
        .zip(&from_refine)
        .map(|(m, &r)| (m.style.clone(), if r { "refine" } else { "cover" }))
        .collect();
    let mut polish_rollouts = 0;
    match target {
        Target::Ball(b) => {
            let aff = rollout::affine(
                model,
                &setup.y0,
                &setup.goal,
                setup.tau,
                setup.dt,
                setup.steps,
            )?;
            let (k0, k1) = run.problem.k_window();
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
                let rep = polish_ball(
                    &aff,
                    arm,
                    b.position,
                    (k0 as usize, k1 as usize),
                    &m.style,
                    &run.whitener,
                    &cfg.gauss_newton,
                )?;
                polish_rollouts += rep.evaluations;
                if rep.x.iter().all(|v| v.is_finite()) {
                    pool.push((rep.x, "polish"));
                }
            }
        }
        Target::Obstacle(_) => {
            for (idx, m) in modes.iter().enumerate() {
                if m.cost >= objective::FAIL {
                    continue;
                }
                let mut u0 = vec![0.0; j];
                run.whitener.whiten(&m.style, &mut u0);
                let total =
                    cfg.natural.iterations * (cfg.natural.line_points + cfg.natural.random_points);
                let mut done = 0;
                let whit = run.whitener.clone();
                let rep = polish::most_natural_feasible(&u0, &cfg.natural, &mut rng, |us| {
                    let mut batch = vec![0f32; us.len()];
                    let mut s = vec![0.0; j];
                    for (row, out) in us.chunks_exact(j).zip(batch.chunks_exact_mut(j)) {
                        whit.color(row, &mut s);
                        for k in 0..j {
                            out[k] = s[k] as f32;
                        }
                    }
                    let sc = run.score(
                        &batch,
                        "polish",
                        idx * total + done,
                        modes.len() * total,
                        progress,
                    )?;
                    done += sc.len();
                    Ok(sc
                        .iter()
                        .map(|x| {
                            run.goal.met(x)
                                && x.measure as f64 >= goal_margin(&run.goal) + objective::SAFETY
                        })
                        .collect())
                })?;
                polish_rollouts += rep.evaluations;
                let mut s = vec![0.0; j];
                whit.color(&rep.u, &mut s);
                // The engine saw f32 styles: keep exactly what was scored.
                pool.push((s.iter().map(|&v| v as f32 as f64).collect(), "polish"));
            }
        }
    }
    progress(Progress {
        stage: "polish",
        done: 1,
        total: 1,
    });

    // Reference measures of every candidate; rank; distinct top-K.
    let mut reports: Vec<StyleReport> = pool
        .into_iter()
        .map(|(style, stage)| {
            let measures = reference_measures(model, arm, target, setup, &nat, &style);
            StyleReport {
                style,
                measures,
                stage: stage.to_string(),
            }
        })
        .collect();
    reports.sort_by(|a, b| {
        rank_key(target, &a.measures)
            .partial_cmp(&rank_key(target, &b.measures))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let flat: Vec<f64> = reports
        .iter()
        .flat_map(|r| r.style.iter().copied())
        .collect();
    let order_costs: Vec<f64> = (0..reports.len()).map(|i| i as f64).collect();
    let keep = cem::select_distinct(&flat, &order_costs, &region, cfg.top, cfg.cem.min_distance);
    let top: Vec<StyleReport> = keep.into_iter().map(|i| reports[i].clone()).collect();
    let best = top[0].clone();
    stages.push(StageReport {
        name: "polish".into(),
        rollouts: polish_rollouts,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: goal.cost(
            &Score {
                measure: best.measures.measure() as f32,
                time: 0.0,
                limit_margin: best.measures.limit_margin as f32,
                flags: if best.measures.diverged {
                    crate::engine::score::FLAG_DIVERGED
                } else {
                    0
                },
            },
            best.measures.naturalness,
        ),
    });
    let rollouts = stages.iter().map(|s| s.rollouts).sum();
    Ok(SweepResult {
        format_version: FORMAT_VERSION,
        target: TargetReport::of(target),
        met: best.measures.met,
        reachable,
        unreachable_reason: reason,
        best,
        top,
        stages,
        rollouts,
        seconds: t_all.elapsed().as_secs_f64(),
        backend: run.engine.info(),
        seed: cfg.seed,
        samples: cfg.samples,
        rounds: cfg.rounds,
        region,
        setup: SetupReport {
            y0: setup.y0.clone(),
            goal: setup.goal.clone(),
            tau: setup.tau,
            dt: setup.dt,
            steps: setup.steps,
        },
        model: String::new(),
        arm: String::new(),
    })
}

fn goal_margin(goal: &Goal) -> f64 {
    match goal {
        Goal::Obstacle { margin } => *margin,
        Goal::Ball { .. } => 0.0,
    }
}

/// Ranking of reference-measured candidates: `(class, value)`, smaller first.
///
/// Ball: class 0 = feasible hit with miss <= [`EXACT_HIT`] (value: naturalness), 1 =
/// feasible hit (value: miss), 2 = the rest (value: miss + limit penalty).
/// Obstacle: class 0 = feasible and cleared (value: naturalness), 1 = the rest (value:
/// missing clearance + limit penalty).
fn rank_key(target: &Target, m: &Measures) -> (u8, f64) {
    let viol = if m.limit_margin.is_nan() {
        f64::INFINITY
    } else {
        (-m.limit_margin).max(0.0)
    };
    let fix = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    match target {
        Target::Ball(_) => {
            let miss = fix(m.miss_distance.unwrap_or(f64::INFINITY));
            if m.met && miss <= EXACT_HIT {
                (0, m.naturalness)
            } else if m.met {
                (1, miss)
            } else {
                (2, miss + objective::W_LIMIT * viol)
            }
        }
        Target::Obstacle(o) => {
            if m.met {
                (0, m.naturalness)
            } else {
                let c = fix(m.clearance.unwrap_or(f64::NEG_INFINITY));
                let short = if c == f64::INFINITY {
                    0.0
                } else {
                    (o.margin - c).max(0.0)
                };
                (1, short + objective::W_LIMIT * viol)
            }
        }
    }
}

/// Gauss-Newton on the style for a ball at `c`: residual `tip(q_k*(s)) - c` at the
/// sample `k*` in the window `[k0, k1]` closest to `c`, Jacobian `J_pos(q_k*) gain_k*`.
///
/// The unknowns are the whitened coordinates `u` of `s = mu + L u` ([`Whitener`]), so the
/// damped (minimum-norm) steps of an underdetermined problem (J > 3) move towards the
/// most natural styles first. The report's `x` is the style `s`.
pub fn polish_ball(
    aff: &rollout::AffineRollout,
    arm: &Arm,
    c: [f64; 3],
    window: (usize, usize),
    start: &[f64],
    whitener: &Whitener,
    opts: &GaussNewtonOptions,
) -> Result<polish::GaussNewtonReport> {
    let (dn, jn) = (aff.dofs, aff.styles);
    let (k0, k1) = (window.0, window.1.min(aff.steps));
    if k0 > k1 {
        return Err(Error::invalid("ball window", "holds no sample"));
    }
    if start.len() != jn || whitener.dim() != jn {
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
            whitener.color(&e, &mut col);
            for r in 0..jn {
                lcol[r * jn + i] = col[r] - whitener.mean()[r];
            }
        }
    }
    let mut u0 = vec![0.0; jn];
    whitener.whiten(start, &mut u0);
    let mut q = vec![0.0; dn];
    let mut s = vec![0.0; jn];
    let mut js = vec![0.0; 3 * jn];
    let mut rep = polish::gauss_newton(&u0, opts, |u, r, jac| {
        whitener.color(u, &mut s);
        let mut best = (f64::INFINITY, k0, [0.0; 3]);
        for k in k0..=k1 {
            for d in 0..dn {
                let g = &aff.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
                q[d] = aff.base[k * dn + d] + g.iter().zip(&s).map(|(a, b)| a * b).sum::<f64>();
            }
            let p = arm.fk(&q).tip;
            let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
            if d2 < best.0 {
                best = (d2, k, p);
            }
        }
        let (_, k, p) = best;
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
    whitener.color(&rep.x, &mut out);
    rep.x = out;
    Ok(rep)
}
