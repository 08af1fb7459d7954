//! The style map: online hitting. A map is built offline ([`build`](mod@build)) by sweeping a
//! low-discrepancy set of balls through a box and storing, per ball, its most natural
//! hitting style (the full sweep's rule, [`crate::sweep`]) or "no hit"; a query
//! ([`StyleMap::query`]) then answers a new ball in about a millisecond:
//!
//! ```text
//! s_0 = interp(c)                                 warm start (interp, plus the nearest balls' own styles)
//! s_1 = argmin_s |tip(q_k*(s)) - c|^2             Gauss-Newton on q_k(s) = base_k + gain_k s  (the query's y0, g, tau)
//! s*  = argmin |L^-1 (s - mu)| s.t. miss <= 0.9 r, limits, velocity     most natural hit (SQP)
//! confirm s* on the f64 reference rollout          (crate::measure)
//! ```
//!
//! The map is keyed by ball position for the start, goal and duration it was built in;
//! a query in another situation uses the map only as its warm start and polishes on the
//! affine form of its own situation. When the polish does not meet the target, a small
//! local search follows (the warm start's neighbourhood: the nearest map balls' styles,
//! the demonstrations' styles and a scrambled Sobol box around the warm start, each
//! polished the same way), then, in [`StyleMap::query_or_sweep`], the full search (a ball: [`crate::sweep::shared`]). The
//! result says which stage answered (`best.stage`: `map`, `map-local`, or the sweep's).
//!
//! A flying ball ([`StyleMap::query_strike`], [`strike`]) is answered from the same map
//! by time scaling: a style at `tau = lambda tau_m` passes the map's points at `lambda`
//! times the map's times, so the warm start at a point `b(t)` of the ball's track inside
//! the box meets the ball at `t` with `lambda = t / t_m(s)`; the best such crossings are
//! polished at their own `tau` (the duration chosen when it is free), and an unmet one
//! falls back to the timing sweep ([`StyleMap::query_strike_or_sweep`]).
//!
//! With `build.grow` the map goes on past its box where it hits ([`grow`]: rings of
//! lattice cells outside the box, next to hit balls near its faces, each solved with the
//! same per-ball rule and kept only when it hits), so a ball just outside the box gets a
//! near warm start.
//!
//! Modules: [`file`](mod@file) (the versioned JSON format and its validation),
//! [`build`](mod@build) (sweeping the balls, all cores; the one per-ball rule,
//! [`build::BallSolver`]), [`lattice`] (the box and its growth lattice), [`grow`] (past
//! the box), [`interp`] (kNN or RBF), [`query`], [`fallback`] (the full search after a
//! query that does not meet its target), [`shard`] (`--shard K/N` parts and merging
//! them), [`strike`] (flying balls).

pub mod build;
pub mod fallback;
pub mod file;
pub mod grow;
pub mod interp;
pub mod lattice;
pub mod query;
pub mod shard;
pub mod strike;

use std::path::Path;

pub use build::{build, BuildInput};
pub use fallback::LazyEngine;
pub use file::{
    ArmSource, BallBox, BuildSpec, GrowSpec, GrownBall, InterpolantKind, MapBall, MapFile,
    MapSituation, Shard, MAP_FORMAT_VERSION,
};
pub use query::QueryOptions;

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::rollout::{self, AffineRollout};
use crate::sweep::region::{Region, DEFAULT_GROWTH};
use crate::sweep::shared::SharedTables;
use crate::sweep::situation::{Situation, SituationSources};
use crate::sweep::{natural_hit, permute_setup, Fitted};
use crate::task::Naturalness;
use crate::{Error, Result};
use interp::Interpolant;

/// Label of a situation field taken from the map.
pub const FROM_MAP: &str = "map";

/// A loaded, validated map, ready to answer queries.
#[derive(Debug, Clone)]
pub struct StyleMap {
    file: MapFile,
    arm: Arm,
    /// The model with its DoFs in the arm's joint order.
    fitted: Model,
    /// `fitted` DoF `a` is the user's DoF `order[a]` (`None`: the identity).
    order: Option<Vec<usize>>,
    /// The map's setup, in the fitted order.
    setup: RolloutSetup,
    stats: Naturalness,
    region: Region,
    /// The affine form of the map's own situation.
    affine: AffineRollout,
    /// The limit and closest-sample bounds of `affine`.
    bounds: natural_hit::LimitBounds,
    /// The f64 reference rollout's basis forcing at the map's `tau` and `dt` (for the
    /// confirmations; a query at another `tau` computes its own).
    basis: rollout::ReferenceBasis,
    interp: Interpolant,
    /// Cover tables of the shared search, for the fallbacks.
    shared: SharedTables,
}

impl StyleMap {
    /// Reads, validates and prepares a map file.
    pub fn load(path: impl AsRef<Path>) -> Result<StyleMap> {
        let path = path.as_ref();
        StyleMap::from_file(MapFile::load(path)?, path)
    }

    /// Prepares a validated map: rebuilds the arm from its URDF, fits the model's DoFs to
    /// the arm's joints, tabulates the affine form and fits the interpolant. `path`
    /// labels errors.
    pub fn from_file(file: MapFile, path: &Path) -> Result<StyleMap> {
        file.validate(path)?;
        let a = &file.arm;
        let arm = Arm::from_urdf_str(&a.urdf, Some(&a.base), Some(&a.tip))?;
        if arm.dof() != file.model.dofs() {
            return Err(Error::Dimension {
                what: format!(
                    "{}: arm joints (must equal the model's DoFs)",
                    path.display()
                ),
                expected: file.model.dofs(),
                got: arm.dof(),
            });
        }
        let Fitted { fitted, order } = Fitted::new(&file.model, &arm)?;
        let setup = permute_setup(situation_of(&file).setup(), order.as_deref());
        let stats = Naturalness::from_styles(&fitted.styles)?;
        let flat: Vec<f64> = fitted.styles.iter().flatten().copied().collect();
        let region = Region::from_styles(&flat, fitted.n_styles(), DEFAULT_GROWTH)?;
        let affine = rollout::AffineRollout::positions(&fitted, &setup)?;
        let bounds = natural_hit::LimitBounds::new(&affine, &arm);
        let interp = Interpolant::fit(file.interpolant, file.hits(), fitted.n_styles())?;
        let basis = rollout::ReferenceBasis::new(&fitted, setup.tau, setup.dt, setup.steps);
        Ok(StyleMap {
            basis,
            file,
            arm,
            fitted,
            order,
            setup,
            stats,
            region,
            affine,
            bounds,
            interp,
            shared: SharedTables::default(),
        })
    }

    /// Why the file's RBF interpolant is not used (a singular or too large system): the
    /// map then answers with kNN ([`Interpolant::note`]).
    pub fn interpolant_note(&self) -> Option<&str> {
        self.interp.note()
    }

    /// The file content.
    pub fn file(&self) -> &MapFile {
        &self.file
    }

    /// The model as built with (the user's DoF order).
    pub fn model(&self) -> &Model {
        &self.file.model
    }

    /// The model with its DoFs in the arm's joint order (what rollouts use).
    pub fn fitted_model(&self) -> &Model {
        &self.fitted
    }

    /// The arm the map was built for.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The map's situation (model DoF order), sources labelled [`FROM_MAP`].
    pub fn situation(&self) -> Situation {
        situation_of(&self.file)
    }

    /// The map's rollout setup, in the arm's joint order.
    pub fn setup(&self) -> &RolloutSetup {
        &self.setup
    }

    /// A situation's setup (model DoF order) in the arm's joint order.
    pub fn setup_for(&self, situation: &Situation) -> RolloutSetup {
        permute_setup(situation.setup(), self.order.as_deref())
    }

    /// The style statistics of the demonstrations.
    pub fn stats(&self) -> &Naturalness {
        &self.stats
    }

    /// The hit balls (those with a style, grown ones included).
    pub fn hits(&self) -> usize {
        self.interp.len()
    }

    /// The interpolated warm start at ball position `c` (`None`: the map has no hit).
    pub fn warm_start(&self, c: [f64; 3]) -> Option<Vec<f64>> {
        self.interp.eval(c)
    }
}

/// The situation stored in a map file.
pub(crate) fn situation_of(file: &MapFile) -> Situation {
    let s = &file.situation;
    Situation {
        dof_names: file.model.dof_names.clone(),
        start: s.start.clone(),
        // maps are built from the model's default start velocity (the demos' mean)
        start_velocity: file.model.mean_start_velocity(),
        goal: s.goal.clone(),
        duration: s.duration,
        tau: s.tau,
        dt: s.dt,
        duration_range: None,
        tau_rate: s.tau / s.duration,
        source: SituationSources {
            start: FROM_MAP.into(),
            start_velocity: FROM_MAP.into(),
            goal: FROM_MAP.into(),
            duration: FROM_MAP.into(),
        },
    }
}

/// Whether two arms are the same chain: the same joint names and limits, and the same
/// tip at a few fixed postures (to 1e-12 m), so that a URDF re-indented or saved under
/// another name still matches.
pub fn same_arm(a: &Arm, b: &Arm) -> bool {
    if a.joint_names() != b.joint_names() || a.limits() != b.limits() {
        return false;
    }
    let n = a.dof();
    (0..4).all(|k| {
        let q: Vec<f64> = (0..n)
            .map(|i| 0.37 * (k as f64 + 1.0) * ((i as f64 + 1.0) * 1.3).sin())
            .collect();
        let (pa, pb) = (a.fk(&q), b.fk(&q));
        (0..3).all(|i| (pa.tip[i] - pb.tip[i]).abs() <= 1e-12)
            && (0..3).all(|i| (pa.elbow[i] - pb.elbow[i]).abs() <= 1e-12)
    })
}
