//! Building a map: sweep every ball of a low-discrepancy set in a box.
//!
//! Ball `i` (`0 <= i < points`) sits at `c_i = min + u_i (max - min)`, `u_i` point `i` of
//! the Owen-scrambled 3-D Sobol sequence with the build seed
//! ([`crate::sweep::lowdisc::Sobol`]); a shard `K/N` builds the balls with `i % N == K`
//! ([`super::Shard::owns`]). Every ball gets the full sweep ([`crate::sweep::sweep`], the
//! CPU engine, the build's `samples` and `rounds`, seed `seed`), a ball of the build's
//! radius with no window and no velocity constraint, in the map's situation: its best
//! style is the most natural style that meets the ball (the sweep's ranking), stored when
//! it is met and the ball is in reach, else "no hit". A ball's answer depends on its
//! index only (not on the thread or the shard that swept it), so the balls are swept in
//! parallel on all cores (rayon) and shards merge to the map one process builds.
//!
//! The per-ball rule is one function, [`BallSolver::solve`] (position -> most natural
//! hit or "no hit"), used for the box's balls and for the balls grown past the box
//! ([`super::grow`], when `build.grow` is set): a whole build grows after its box balls
//! are solved; a shard part does not grow, [`super::shard::merge`] grows the merged map
//! ([`grow_file`]) so that the parts still merge to the one-process map.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::file::{
    ArmSource, BuildSpec, InterpolantKind, MapBall, MapFile, MapSituation, Shard,
    MAP_FORMAT_VERSION, MAP_KIND,
};
use super::grow::{self, BallHit};
use crate::arm::Arm;
use crate::engine::cpu::CpuEngine;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::sweep::lowdisc::Sobol;
use crate::sweep::situation::Situation;
use crate::sweep::{self, SweepConfig};
use crate::task::{Ball, Target};
use crate::{Error, Result};

/// Default cover samples per map ball (the measurement: 4096 samples and one
/// refine round found the same best style as the default sweep on its ball).
pub const DEFAULT_MAP_SAMPLES: usize = 4096;
/// Default refine rounds per map ball.
pub const DEFAULT_MAP_ROUNDS: usize = 1;
/// Default ball radius of a map, m (the example ball's).
pub const DEFAULT_MAP_RADIUS: f64 = 0.01;

/// Everything a build needs.
#[derive(Debug, Clone)]
pub struct BuildInput<'a> {
    /// The model (the user's DoF order).
    pub model: &'a Model,
    /// The arm.
    pub arm: &'a Arm,
    /// The arm as stored in the file.
    pub arm_source: ArmSource,
    /// The situation every ball is swept in (model DoF order).
    pub situation: Situation,
    /// Box, points, seed, radius, sweep size.
    pub spec: BuildSpec,
    /// The interpolant recorded in the file.
    pub interpolant: InterpolantKind,
    /// Build only this part (`None`: every ball).
    pub shard: Option<Shard>,
}

/// The position of ball `index` of a build.
pub fn ball_position(spec: &BuildSpec, sobol: &Sobol, index: u32) -> [f64; 3] {
    let mut u = [0.0; 3];
    sobol.point(index, &mut u);
    spec.ball_box.at(&u)
}

/// The map's per-ball rule, prepared once per build: a ball of the build's radius at a
/// position (no window, no velocity constraint, the map's situation) gets the full sweep
/// ([`crate::sweep::sweep`], CPU engine, the build's `samples`, `rounds` and `seed`); its
/// best style is stored when it is met and the ball is in reach.
#[derive(Debug, Clone)]
pub struct BallSolver<'a> {
    fitted: Model,
    arm: &'a Arm,
    setup: RolloutSetup,
    cfg: SweepConfig,
    radius: f64,
}

impl<'a> BallSolver<'a> {
    /// Prepares the rule for `model` on `arm` in `situation` (model DoF order) with the
    /// sweep size and radius of `spec`.
    pub fn new(
        model: &Model,
        arm: &'a Arm,
        situation: &Situation,
        spec: &BuildSpec,
    ) -> Result<BallSolver<'a>> {
        if !(spec.radius.is_finite() && spec.radius > 0.0) {
            return Err(Error::invalid(
                "--radius",
                format!("must be a finite number > 0 (m), got {}", spec.radius),
            ));
        }
        let crate::sweep::Fitted { fitted, order } = crate::sweep::Fitted::new(model, arm)?;
        let setup = crate::sweep::permute_setup(situation.setup(), order.as_deref());
        let cfg = SweepConfig {
            samples: spec.samples,
            rounds: spec.rounds,
            seed: spec.seed,
            ..SweepConfig::default()
        };
        cfg.validate()?;
        Ok(BallSolver {
            fitted,
            arm,
            setup,
            cfg,
            radius: spec.radius,
        })
    }

    /// The most natural hit of the ball at `position` (`None`: no hit). A function of
    /// the position only (the same on every thread and in every process).
    pub fn solve(&self, position: [f64; 3]) -> Result<Option<BallHit>> {
        let target = Target::Ball(Ball {
            position,
            radius: self.radius,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        });
        let mut engine = CpuEngine::new();
        let r = sweep::sweep(
            &mut engine,
            &self.fitted,
            self.arm,
            &target,
            &self.setup,
            &self.cfg,
            &mut |_| {},
        )?;
        Ok((r.met && r.reachable).then(|| BallHit {
            style: r.best.style.clone(),
            naturalness: r.best.measures.naturalness,
        }))
    }
}

/// Grows a whole map past its box as `build.grow` asks ([`super::grow`]; nothing without
/// it), replacing `grown`: what [`build`] does after the box balls, for a map merged from
/// shard parts. The arm is rebuilt from the file's URDF, the rule is [`BallSolver`] in the
/// file's situation. `progress(done, total)` as in [`grow::grow`].
pub fn grow_file(file: &mut MapFile, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<()> {
    let Some(g) = file.build.grow else {
        return Ok(());
    };
    if file.shard.is_some() {
        return Err(Error::invalid(
            "--grow",
            "a shard part does not grow; merge the parts (map merge grows the merged map)",
        ));
    }
    let a = &file.arm;
    let arm = Arm::from_urdf_str(&a.urdf, Some(&a.base), Some(&a.tip))?;
    let solver = BallSolver::new(&file.model, &arm, &super::situation_of(file), &file.build)?;
    file.grown = grow::grow(
        &file.build.ball_box,
        &g,
        &file.balls,
        &|p| solver.solve(p),
        progress,
    )?;
    Ok(())
}

/// Sweeps every ball of the build (or of its shard) and returns the map file; a whole
/// build with `spec.grow` then grows past the box ([`super::grow`]).
/// `progress(done, total)` is called after every ball, from any thread (`total` grows
/// with every ring of growth).
pub fn build(input: &BuildInput<'_>, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<MapFile> {
    let spec = &input.spec;
    spec.ball_box.validate("--box")?;
    if spec.points == 0 {
        return Err(Error::invalid("--points", "must be at least 1"));
    }
    if let Some(g) = &spec.grow {
        grow::check_spec(&spec.ball_box, g, "--grow")?;
    }
    let solver = BallSolver::new(input.model, input.arm, &input.situation, spec)?;
    let sobol = Sobol::new(3, spec.seed)?;
    let indices: Vec<u32> = (0..spec.points)
        .filter(|&i| input.shard.is_none_or(|s| s.owns(i)))
        .collect();
    let total = indices.len();
    let done = AtomicUsize::new(0);
    let balls: Vec<MapBall> = indices
        .par_iter()
        .map(|&index| -> Result<MapBall> {
            let position = ball_position(spec, &sobol, index);
            let hit = solver.solve(position)?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(MapBall {
                index,
                position,
                naturalness: hit.as_ref().map(|h| h.naturalness),
                style: hit.map(|h| h.style),
            })
        })
        .collect::<Result<Vec<MapBall>>>()?;
    let s = &input.situation;
    let mut file = MapFile {
        format_version: MAP_FORMAT_VERSION,
        kind: MAP_KIND.into(),
        model: input.model.clone(),
        arm: input.arm_source.clone(),
        situation: MapSituation {
            start: s.start.clone(),
            goal: s.goal.clone(),
            duration: s.duration,
            tau: s.tau,
            dt: s.dt,
        },
        build: spec.clone(),
        interpolant: input.interpolant,
        shard: input.shard,
        grown: Vec::new(),
        balls,
    };
    if let (Some(g), None) = (&spec.grow, input.shard) {
        file.grown = grow::grow(
            &spec.ball_box,
            g,
            &file.balls,
            &|p| solver.solve(p),
            &|d, t| progress(total + d, total + t),
        )?;
    }
    Ok(file)
}
