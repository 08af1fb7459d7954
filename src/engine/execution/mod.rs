//! The execution measures inside the engines: per rollout, where it is rolled out, the
//! per-joint peaks of |q̇|, |q̈| and jerk, the smallest self-distance and the smallest
//! link-to-box clearance, in f32 ([`ExecScore`]), judged against the arm's
//! [`crate::arm::Execution`] ([`ExecTables::judge`]).
//!
//! From the integrator's own state at sample `k` (acceleration form, `e = y - g`, `f` the
//! forcing including the start term), per joint `d`, in this order of f32 operations
//! (`nbz = -beta_z`, `tt = tau * tau` rounded once):
//!
//! ```text
//! v_k  = z_k / tau
//! a_k  = (alpha_z * (nbz * e_k - z_k) + f_k) / tt
//! j_k  = (a_k - a_{k-1}) / dt                    k >= 1
//! peak_v = max(peak_v, |v_k|), peak_a = max(peak_a, |a_k|), peak_j = max(peak_j, |j_k|)
//! ```
//!
//! the f32 transcription of [`crate::rollout::rollout`]'s analytic velocity and
//! acceleration, and of [`crate::measure::limits`]'s jerk (the finite difference of q̈ over
//! one step). The paper form's q̈ needs the analytic `df/dt`, which the f32 tables do not
//! carry: an execution on a paper-form problem is an error (the acceleration form is the
//! default of every set).
//!
//! Distances, on the body frames `Z_j = Z_{j-1} F_j Rz(q_j)` of [`geometry`] and the
//! shapes of the [`crate::arm::collision::CollisionModel`] (f32 copies, body frames), with
//! the closed forms of [`crate::arm::collision::distance_f32`]:
//!
//! ```text
//! self_distance = min_k min_{(a, b) in pairs} min_{s in a, u in b} d(s, u)   (pair index, k)
//! clearance     = min_k min_{links on moving bodies} min_{s} d(s, box)      (link index, k)
//! ```
//!
//! the first strict minimum kept (pairs, shapes and samples in order). `box = [x_lo, y_lo,
//! floor] .. [x_hi, y_hi, top]` of an obstacle target; other targets have no clearance.
//! Values never set are `BIG` (reported `+inf`, index `u32::MAX`).
//!
//! Torques stay in f64 ([`crate::measure::limits`] on the written trajectory): an f32
//! RNEA in the lanes and the shader is not built yet, so effort limits are **not** judged
//! here ([`Judgement::torque_unchecked`] says so); a caller must check its chosen
//! candidates' torques in f64.

pub mod geometry;

use crate::arm::{Arm, Execution};
use crate::dmp::DmpForm;
use crate::engine::problem::{BIG, MAX_DOFS};
use crate::engine::Score;
use crate::task::Target;
use crate::{Error, Result};

pub use geometry::{BodyFrames, ShapeF32};

/// Distances short of the margin by this much count as 100 % over, m (the scale of
/// [`crate::measure::limits`]' binding ratio).
pub const DISTANCE_SCALE: f64 = 0.01;

/// What an engine observes of one rollout's execution (f32; see the module docs). The
/// same 128-byte layout on the CPU and in WGSL (`shaders/execute.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ExecScore {
    /// Peak |q̇| per joint, rad/s (joints past D: 0).
    pub velocity: [f32; MAX_DOFS],
    /// Peak |q̈| per joint, rad/s².
    pub acceleration: [f32; MAX_DOFS],
    /// Peak |jerk| per joint, rad/s³.
    pub jerk: [f32; MAX_DOFS],
    /// Smallest self-distance, m (`+inf`: no pair checked).
    pub self_distance: f32,
    /// Its pair, an index into [`ExecTables::pairs`] (`u32::MAX`: none).
    pub self_pair: u32,
    /// Its sample.
    pub self_step: u32,
    /// Smallest clearance of a moving link to the obstacle box, m (`+inf`: none).
    pub clearance: f32,
    /// Its link ([`crate::arm::collision::CollisionModel::link_name`]; `u32::MAX`: none).
    pub clearance_link: u32,
    /// Its sample.
    pub clearance_step: u32,
    /// Padding (0).
    pub pad: [u32; 2],
}

impl Default for ExecScore {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

/// One rollout's task score and execution observation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Executed {
    /// The task score (bit for bit [`crate::engine::Engine::score`]'s).
    pub score: Score,
    /// The execution measures.
    pub exec: ExecScore,
}

/// The verdict on one rollout (see [`ExecTables::judge`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judgement {
    /// Every velocity, acceleration and jerk limit holds, no checked distance is under the
    /// margin, and the rollout did not diverge (position limits are in
    /// [`Score::limit_margin`]; torque is not judged).
    pub feasible: bool,
    /// The worst ratio: `peak / limit` for a rate, `1 + (margin - d) / 0.01 m` for a
    /// distance, `1 + (-margin_q) / 0.01 rad` for a position limit; `0` when nothing is
    /// limited, `+inf` when diverged. `> 1` is a violation.
    pub worst_ratio: f64,
    /// Whether the arm has effort limits that this verdict did not check.
    pub torque_unchecked: bool,
}

/// The engines' f32 view of an arm's execution (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ExecTables {
    /// `alpha_z` in f32.
    pub alpha_z: f32,
    /// `-beta_z` in f32.
    pub neg_beta_z: f32,
    /// Limits per joint `[velocity, acceleration, jerk]` (`None`: none), f64.
    pub limits: Vec<[Option<f64>; 3]>,
    /// Whether some joint has an effort limit (not judged here).
    pub has_effort: bool,
    /// Smallest allowed distance, m.
    pub margin: f64,
    /// Every shape in its body frame, f32, grouped by link.
    pub shapes: Vec<ShapeF32>,
    /// Link `i`'s shapes: `shapes[ranges[i].0..ranges[i].1]`, and its body.
    pub ranges: Vec<(u32, u32, u32)>,
    /// Checked link pairs `(a, b)`.
    pub pairs: Vec<(u32, u32)>,
    /// The obstacle box `(lo, hi)` (f32), for an obstacle target with geometry.
    pub obstacle: Option<([f32; 3], [f32; 3])>,
}

impl ExecTables {
    /// The tables of `arm`'s execution for `target`, with the model's gains `alpha_z`,
    /// `beta_z` and `form`. Errors: no execution on the arm; the paper form (see the
    /// module docs); a distance model that is not a
    /// [`crate::arm::collision::CollisionModel`].
    pub fn new(arm: &Arm, target: Option<&Target>, gains: (f64, f64, DmpForm)) -> Result<Self> {
        let exec = arm.execution().ok_or_else(|| {
            Error::invalid("execution", "the arm has no execution limits to observe")
        })?;
        ExecTables::of(arm, exec, target, gains)
    }

    /// [`ExecTables::new`] for an explicit `exec` (one per joint of `arm`).
    pub fn of(
        arm: &Arm,
        exec: &Execution,
        target: Option<&Target>,
        (alpha_z, beta_z, form): (f64, f64, DmpForm),
    ) -> Result<Self> {
        if form != DmpForm::Acceleration {
            return Err(Error::invalid(
                "execution",
                "the engines observe q̈ in the acceleration form only (the paper form's \
                 needs df/dt, which the f32 tables do not carry); use --form acceleration",
            ));
        }
        if exec.joints.len() != arm.dof() {
            return Err(Error::Dimension {
                what: "joint limits (execution)".into(),
                expected: arm.dof(),
                got: exec.joints.len(),
            });
        }
        let mut t = ExecTables {
            alpha_z: alpha_z as f32,
            neg_beta_z: -(beta_z as f32),
            limits: exec
                .joints
                .iter()
                .map(|l| [l.velocity, l.acceleration, l.jerk])
                .collect(),
            has_effort: exec.torques.is_some() && exec.joints.iter().any(|l| l.effort.is_some()),
            margin: exec.margin,
            shapes: Vec::new(),
            ranges: Vec::new(),
            pairs: Vec::new(),
            obstacle: None,
        };
        let Some(dm) = exec.distances.as_ref() else {
            return Ok(t);
        };
        let cm = dm.collision_model().ok_or_else(|| {
            Error::invalid(
                "execution distances",
                "the engines observe distances of a CollisionModel only",
            )
        })?;
        for i in 0..cm.link_count() {
            let start = t.shapes.len() as u32;
            t.shapes
                .extend(cm.link_shapes(i).iter().map(ShapeF32::from_shape));
            let body = cm.link_body(i) as u32;
            t.ranges.push((start, t.shapes.len() as u32, body));
        }
        t.pairs = cm
            .pairs()
            .iter()
            .map(|&(a, b)| (a as u32, b as u32))
            .collect();
        if let Some(Target::Obstacle(o)) = target {
            let lo = [o.footprint_min[0], o.footprint_min[1], o.floor];
            let hi = [o.footprint_max[0], o.footprint_max[1], o.height];
            t.obstacle = Some((lo.map(|v| v as f32), hi.map(|v| v as f32)));
        }
        Ok(t)
    }

    /// Whether any distance is observed.
    pub fn has_distances(&self) -> bool {
        !self.pairs.is_empty() || self.obstacle.is_some()
    }

    /// The verdict on a rollout's score and observation (see [`Judgement`]).
    pub fn judge(&self, score: &Score, exec: &ExecScore) -> Judgement {
        let mut worst = 0.0f64;
        let mut feasible = !score.diverged();
        for (d, lim) in self.limits.iter().enumerate().take(MAX_DOFS) {
            let peaks = [exec.velocity[d], exec.acceleration[d], exec.jerk[d]];
            for (p, l) in peaks.iter().zip(lim) {
                if let Some(l) = l {
                    let r = f64::from(*p) / l;
                    feasible &= *p as f64 <= *l;
                    worst = worst.max(if r.is_nan() { f64::INFINITY } else { r });
                }
            }
        }
        let short = |d: f32| 1.0 + (self.margin - f64::from(d)) / DISTANCE_SCALE;
        for d in [exec.self_distance, exec.clearance] {
            if d.is_finite() {
                feasible &= f64::from(d) >= self.margin;
                worst = worst.max(short(d));
            }
        }
        if score.limit_margin.is_finite() && score.limit_margin < 0.0 {
            worst = worst.max(1.0 + f64::from(-score.limit_margin) / DISTANCE_SCALE);
        }
        if score.diverged() {
            worst = f64::INFINITY;
        }
        Judgement {
            feasible,
            worst_ratio: worst,
            torque_unchecked: self.has_effort,
        }
    }
}

/// `v >= 1e38` as `+inf` (the engines' "never set").
pub(crate) fn reported(v: f32) -> f32 {
    if v >= 1.0e38 {
        f32::INFINITY
    } else {
        v
    }
}

/// Sentinel for an index that was never set.
pub const NO_INDEX: u32 = u32::MAX;

/// `BIG` re-exported for the observers.
pub(crate) const UNSET: f32 = BIG;
