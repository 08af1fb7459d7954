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

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::file::{
    ArmSource, BuildSpec, InterpolantKind, MapBall, MapFile, MapSituation, Shard,
    MAP_FORMAT_VERSION, MAP_KIND,
};
use crate::arm::Arm;
use crate::engine::cpu::CpuEngine;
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

/// Sweeps every ball of the build (or of its shard) and returns the map file.
/// `progress(done, total)` is called after every ball, from any thread.
pub fn build(input: &BuildInput<'_>, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<MapFile> {
    let spec = &input.spec;
    spec.ball_box.validate("--box")?;
    if spec.points == 0 {
        return Err(Error::invalid("--points", "must be at least 1"));
    }
    if !(spec.radius.is_finite() && spec.radius > 0.0) {
        return Err(Error::invalid(
            "--radius",
            format!("must be a finite number > 0 (m), got {}", spec.radius),
        ));
    }
    let crate::sweep::Fitted { fitted, order } = crate::sweep::Fitted::new(input.model, input.arm)?;
    let setup = crate::sweep::permute_setup(input.situation.setup(), order.as_deref());
    let cfg = SweepConfig {
        samples: spec.samples,
        rounds: spec.rounds,
        seed: spec.seed,
        ..SweepConfig::default()
    };
    cfg.validate()?;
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
            let target = Target::Ball(Ball {
                position,
                radius: spec.radius,
                window: None,
                hit_velocity: None,
            });
            let mut engine = CpuEngine::new();
            let r = sweep::sweep(
                &mut engine,
                &fitted,
                input.arm,
                &target,
                &setup,
                &cfg,
                &mut |_| {},
            )?;
            let hit = r.met && r.reachable;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(MapBall {
                index,
                position,
                style: hit.then(|| r.best.style.clone()),
                naturalness: hit.then_some(r.best.measures.naturalness),
            })
        })
        .collect::<Result<Vec<MapBall>>>()?;
    let s = &input.situation;
    Ok(MapFile {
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
        balls,
    })
}
