//! Rolling a learned model out: the f64 reference, the f32 twin of the shader, and the
//! lane-parallel f32 batch.
//!
//! All three integrate eqs (6)-(8) with the **exact first-order-hold discretisation** of
//! [`crate::dmp::StepCoeffs`] (see `ARCHITECTURE.md`): with `e = y - g`,
//!
//! ```text
//! f_k     = k_d x_k sum_j s_j(t_k) B_dj(x_k) + o_d w(x_k),   x_k = exp(-alpha_x k dt / tau)
//! e_{k+1} = p00 e_k + p01 z_k + a0 f_k + a1 f_{k+1}
//! z_{k+1} = p10 e_k + p11 z_k + b0 f_k + b1 f_{k+1}
//! y_k     = g + e_k,    y_0 = y0,  z_0 = tau v0
//! ```
//!
//! The start velocity `v0` ([`RolloutSpec::v0`], zero from rest) sets `z_0 = tau v0` in
//! the acceleration form (`tau dy/dt = z`), so `dy/dt(0) = v0` exactly ([`start_z`]). The
//! paper's form starts with `dy/dt(0) = (z_0 + f_0)/tau` and `z_0 = 0`; it takes no start
//! velocity (a non-zero one is an error).
//!
//! The scheme is exact when f is linear between samples; its only error is the curvature
//! of f within a step (measured in `tests/rollout.rs`: at the default dt, the nominal
//! sample interval, positions stay within 1e-3 of the range of a 16x finer f64 solution).
//!
//! where `o_d = alpha_z beta_z (y0_d - g_d)` and the weight `w` ([`crate::dmp::StartTerm`])
//! make the start term of the acceleration form
//! (0 in the paper's form; see [`crate::dmp::DmpForm`]), and the coefficients are those of
//! the model's form.
//!
//! * [`rollout`] (f64): positions, velocities and accelerations. Paper form:
//!   `dy/dt = (z + f)/tau`, `d2y/dt2 = (dz/dt + df/dt)/tau` with the analytic `df/dt`
//!   (eq 9 differentiated, `dx/dt = -alpha_x x / tau`, plus `ds/dt` of a style schedule).
//!   Acceleration form: `dy/dt = z / tau`, `d2y/dt2 = (alpha_z (beta_z (g - y) - z) + f) / tau^2`. The forcing is
//!   evaluated exactly in f64 (no table). The style may follow a [`StyleSchedule`] of
//!   keyframes, blended linearly (held before the first and after the last keyframe).
//! * [`twin::rollout_f32`]: exactly the f32 arithmetic of the shader and the batch.
//! * [`batch`]: the SIMD-lane, rayon-parallel f32 batch generic over an observer.
//! * [`affine()`]: for a constant style the trajectory is affine in s,
//!   `y_k(s) = base_k + gain_k s`; [`AffineRollout`] holds both (f64).

mod affine;
pub mod batch;
mod reorder;
mod setup;
pub mod style_change;
mod table;
pub mod twin;

pub use affine::{affine, affine_from, final_affine, AffineRollout, FinalAffine};
pub use reorder::reordered;
pub use setup::RolloutSetup;
pub use style_change::{style_change, StyleChange};
pub use table::PhaseTable;
pub use twin::{rollout_f32, twin_positions};

use crate::dmp::DmpForm;
use crate::model::Model;
use crate::{Error, Result};

/// One keyframe of a style schedule.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Keyframe {
    /// Time from the start of the motion, s.
    pub time: f64,
    /// Style at that time (length J).
    pub style: Vec<f64>,
}

/// The style over the motion.
#[derive(Debug, Clone, PartialEq)]
pub enum StyleSchedule {
    /// One style for the whole motion.
    Constant(Vec<f64>),
    /// Keyframes in increasing time, blended linearly; held before the first and after the last.
    Keyframes(Vec<Keyframe>),
}

impl StyleSchedule {
    /// Style dimension.
    pub fn len(&self) -> usize {
        match self {
            StyleSchedule::Constant(s) => s.len(),
            StyleSchedule::Keyframes(k) => k.first().map_or(0, |f| f.style.len()),
        }
    }

    /// Whether the schedule has no style values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks sizes, finiteness and keyframe order.
    pub fn validate(&self, j: usize) -> Result<()> {
        match self {
            StyleSchedule::Constant(s) => {
                if s.len() != j {
                    return Err(Error::Dimension {
                        what: "style".into(),
                        expected: j,
                        got: s.len(),
                    });
                }
                if s.iter().any(|v| !v.is_finite()) {
                    return Err(Error::invalid("style", "values must be finite"));
                }
            }
            StyleSchedule::Keyframes(frames) => {
                if frames.is_empty() {
                    return Err(Error::invalid("style schedule", "no keyframes"));
                }
                for (i, f) in frames.iter().enumerate() {
                    if f.style.len() != j {
                        return Err(Error::Dimension {
                            what: format!("style of keyframe {i}"),
                            expected: j,
                            got: f.style.len(),
                        });
                    }
                    if !f.time.is_finite() || f.style.iter().any(|v| !v.is_finite()) {
                        return Err(Error::invalid(
                            "style schedule",
                            format!("keyframe {i} has non-finite values"),
                        ));
                    }
                    if i > 0 && f.time <= frames[i - 1].time {
                        return Err(Error::invalid(
                            "style schedule",
                            format!("keyframe times must increase (keyframe {i})"),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The style at time t into `out`, and its time derivative into `dout`.
    pub fn at(&self, t: f64, out: &mut [f64], dout: &mut [f64]) {
        match self {
            StyleSchedule::Constant(s) => {
                out.copy_from_slice(s);
                dout.iter_mut().for_each(|v| *v = 0.0);
            }
            StyleSchedule::Keyframes(frames) => {
                let last = frames.len() - 1;
                if t <= frames[0].time || last == 0 {
                    out.copy_from_slice(if t <= frames[0].time {
                        &frames[0].style
                    } else {
                        &frames[last].style
                    });
                    dout.iter_mut().for_each(|v| *v = 0.0);
                    return;
                }
                if t >= frames[last].time {
                    out.copy_from_slice(&frames[last].style);
                    dout.iter_mut().for_each(|v| *v = 0.0);
                    return;
                }
                let i = frames.partition_point(|f| f.time <= t) - 1;
                let (a, b) = (&frames[i], &frames[i + 1]);
                let span = b.time - a.time;
                let u = (t - a.time) / span;
                for j in 0..out.len() {
                    out[j] = a.style[j] + u * (b.style[j] - a.style[j]);
                    dout[j] = (b.style[j] - a.style[j]) / span;
                }
            }
        }
    }
}

/// What to roll out.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutSpec {
    /// The style (constant or scheduled).
    pub style: StyleSchedule,
    /// Start, one value per DoF.
    pub y0: Vec<f64>,
    /// Start velocity, units/s, one value per DoF (empty: at rest; see [`start_z`]).
    pub v0: Vec<f64>,
    /// Goal, one value per DoF.
    pub goal: Vec<f64>,
    /// Temporal scale, s.
    pub tau: f64,
    /// Step, s.
    pub dt: f64,
    /// Duration, s; `steps = round(duration / dt)`.
    pub duration: f64,
}

impl RolloutSpec {
    /// Reproduces demonstration `k` (0-based): its style, start, goal, tau, duration and sample interval.
    pub fn for_demo(model: &Model, k: usize) -> Result<RolloutSpec> {
        let s = model.demo_setup(k)?;
        Ok(RolloutSpec {
            style: StyleSchedule::Constant(s.style),
            y0: s.y0,
            v0: s.v0,
            goal: s.goal,
            tau: s.tau,
            dt: s.dt,
            duration: s.duration,
        })
    }

    /// `round(duration / dt)`.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }

    /// Checks the spec against a model.
    pub fn validate(&self, model: &Model) -> Result<()> {
        let d = model.dofs();
        if self.y0.len() != d {
            return Err(Error::Dimension {
                what: "start y0".into(),
                expected: d,
                got: self.y0.len(),
            });
        }
        if self.goal.len() != d {
            return Err(Error::Dimension {
                what: "goal".into(),
                expected: d,
                got: self.goal.len(),
            });
        }
        if self.y0.iter().chain(&self.goal).any(|v| !v.is_finite()) {
            return Err(Error::invalid("goal/start", "values must be finite"));
        }
        self.style.validate(model.n_styles())?;
        start_z(model, &self.v0, self.tau)?;
        for (name, v) in [
            ("tau", self.tau),
            ("dt", self.dt),
            ("duration", self.duration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and > 0 s, got {v}"),
                ));
            }
        }
        let steps = self.duration / self.dt;
        // f64 trajectories keep positions, velocities and accelerations: cap the memory
        if steps * d as f64 > 3e7 {
            return Err(Error::invalid(
                "duration / dt",
                format!(
                    "{steps:.0} steps x {d} DoFs is too many for one trajectory (max 3e7 values)"
                ),
            ));
        }
        if self.steps() == 0 {
            return Err(Error::invalid("duration", "shorter than half a step"));
        }
        Ok(())
    }
}

/// The initial state `z_0 = tau v0` of a rollout starting with velocity `v0` (units/s,
/// one per DoF; empty: at rest, and the result is empty too).
///
/// Errors when `v0` has the wrong length or a non-finite value (field `start_velocity`),
/// and when a non-zero `v0` is asked of a paper-form model, whose start velocity is
/// `f(1)/tau` (its `z_0` stays 0).
pub fn start_z(model: &Model, v0: &[f64], tau: f64) -> Result<Vec<f64>> {
    if v0.is_empty() {
        return Ok(Vec::new());
    }
    let d = model.dofs();
    if v0.len() != d {
        return Err(Error::Dimension {
            what: "start_velocity".into(),
            expected: d,
            got: v0.len(),
        });
    }
    if let Some(i) = v0.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "start_velocity",
            format!("entry {} is {} (expected a finite number)", i + 1, v0[i]),
        ));
    }
    if model.constants.form == DmpForm::Paper {
        if v0.iter().any(|v| *v != 0.0) {
            return Err(Error::invalid(
                "start_velocity",
                "the model is in the paper form, whose start velocity is f(1)/tau; \
                 learn it with --form acceleration to start from a given velocity",
            ));
        }
        return Ok(Vec::new());
    }
    Ok(v0.iter().map(|v| tau * v).collect())
}

/// A rolled-out trajectory (f64), row-major `[k][d]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// DoF names.
    pub dof_names: Vec<String>,
    /// Sample times `t_k = k dt`, s.
    pub t: Vec<f64>,
    /// Positions `[k][d]`.
    pub positions: Vec<f64>,
    /// Velocities `[k][d]`, units/s.
    pub velocities: Vec<f64>,
    /// Accelerations `[k][d]`, units/s^2.
    pub accelerations: Vec<f64>,
}

impl Trajectory {
    /// Number of samples (`steps + 1`).
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// D.
    pub fn dofs(&self) -> usize {
        self.dof_names.len()
    }

    /// Positions at sample k.
    pub fn position(&self, k: usize) -> &[f64] {
        let d = self.dofs();
        &self.positions[k * d..(k + 1) * d]
    }

    /// Position of DoF d at every sample.
    pub fn dof(&self, d: usize) -> Vec<f64> {
        self.positions
            .iter()
            .skip(d)
            .step_by(self.dofs())
            .copied()
            .collect()
    }
}

/// The style-independent part of the f64 reference rollout at one `(tau, dt, steps)`: the
/// basis forcing `B_dj(x_k)` and its phase derivative at every sample, exactly as
/// [`rollout`] evaluates them (the same f64 values), so that many rollouts of one
/// situation skip the kernel passes ([`rollout_with`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceBasis {
    tau: f64,
    dt: f64,
    /// `[k][d][j]`, `k = 0..=steps`.
    basis: Vec<f64>,
    /// `[k][d][j]`; empty in the acceleration form (which does not use it).
    dbasis: Vec<f64>,
    /// Samples held, `steps + 1`.
    samples: usize,
}

impl ReferenceBasis {
    /// The table of `model` for `tau`, `dt` and `steps` steps.
    pub fn new(model: &Model, tau: f64, dt: f64, steps: usize) -> ReferenceBasis {
        let (dn, jn) = (model.dofs(), model.n_styles());
        let acceleration_form = model.constants.form == DmpForm::Acceleration;
        let n = steps + 1;
        let mut basis = vec![0.0; n * dn * jn];
        let mut dbasis = if acceleration_form {
            Vec::new()
        } else {
            vec![0.0; n * dn * jn]
        };
        let mut feat = vec![0.0; model.n_kernels()];
        for k in 0..n {
            let x = model.constants.phase(k as f64 * dt, tau);
            let r = k * dn * jn..(k + 1) * dn * jn;
            model.basis_forcing_with(x, &mut feat, &mut basis[r.clone()]);
            if !acceleration_form {
                model.basis_forcing_dx_with(x, &mut feat, &mut dbasis[r]);
            }
        }
        ReferenceBasis {
            tau,
            dt,
            basis,
            dbasis,
            samples: n,
        }
    }

    /// Whether the table serves `spec` (the same `tau` and `dt`, enough samples).
    pub fn serves(&self, spec: &RolloutSpec) -> bool {
        self.tau == spec.tau && self.dt == spec.dt && spec.steps() < self.samples
    }
}

/// The f64 reference rollout (see module docs).
pub fn rollout(model: &Model, spec: &RolloutSpec) -> Result<Trajectory> {
    rollout_with(model, spec, None)
}

/// [`rollout`], reading the basis forcing from `table` when it serves `spec`
/// ([`ReferenceBasis::serves`]): the same trajectory, bit for bit, without the kernel
/// passes.
pub fn rollout_with(
    model: &Model,
    spec: &RolloutSpec,
    table: Option<&ReferenceBasis>,
) -> Result<Trajectory> {
    spec.validate(model)?;
    let table = table.filter(|t| t.serves(spec));
    let (dn, jn) = (model.dofs(), model.n_styles());
    let steps = spec.steps();
    let c = model.constants.step(spec.tau, spec.dt)?;
    let kd = model.forcing_factors(&spec.y0, &spec.goal);
    let acceleration_form = model.constants.form == DmpForm::Acceleration;
    let offsets: Vec<f64> = spec
        .y0
        .iter()
        .zip(&spec.goal)
        .map(|(y, g)| model.constants.offset_gain() * (y - g))
        .collect();
    let (az, bz, ax, tau) = (
        model.constants.alpha_z,
        model.constants.beta_z,
        model.constants.alpha_x,
        spec.tau,
    );

    let mut basis = vec![0.0; dn * jn];
    let mut dbasis = vec![0.0; dn * jn];
    let mut feat = vec![0.0; model.n_kernels()];
    let mut s = vec![0.0; jn];
    let mut ds = vec![0.0; jn];
    let (mut acc_a, mut acc_b) = (vec![0.0; dn], vec![0.0; dn]);
    // forcing and its time derivative at sample k
    let mut forcing = |k: usize, f: &mut [f64], df: &mut [f64]| {
        let t = k as f64 * spec.dt;
        let x = model.constants.phase(t, tau);
        if let Some(tb) = table {
            let r = k * dn * jn..(k + 1) * dn * jn;
            basis.copy_from_slice(&tb.basis[r.clone()]);
            if !acceleration_form {
                dbasis.copy_from_slice(&tb.dbasis[r]);
            }
        } else {
            model.basis_forcing_with(x, &mut feat, &mut basis);
            // df/dt enters only the paper form's acceleration (the acceleration form's
            // is f itself): skip its kernel pass there.
            if !acceleration_form {
                model.basis_forcing_dx_with(x, &mut feat, &mut dbasis);
            }
        }
        spec.style.at(t, &mut s, &mut ds);
        let xdot = -ax * x / tau;
        // `a_d = sum_j s_j B_dj`, `b_d = sum_j (s_j B'_dj xdot + s'_j B_dj)`, each summed
        // over `j` in order from 0; the joints' sums run side by side (independent
        // chains, the same bits as one joint after the other).
        acc_a.fill(0.0);
        acc_b.fill(0.0);
        for j in 0..jn {
            let (sj, dsj) = (s[j], ds[j]);
            for d in 0..dn {
                acc_a[d] += sj * basis[d * jn + j];
                acc_b[d] += sj * dbasis[d * jn + j] * xdot + dsj * basis[d * jn + j];
            }
        }
        let (w, wdot) = (
            model.constants.start_weight(t, tau),
            model.constants.start_weight_rate(t, tau),
        );
        for d in 0..dn {
            f[d] = kd[d] * acc_a[d] + offsets[d] * w;
            df[d] = kd[d] * acc_b[d] + offsets[d] * wdot;
        }
    };

    let n = steps + 1;
    let mut out = Trajectory {
        dof_names: model.dof_names.clone(),
        t: (0..n).map(|k| k as f64 * spec.dt).collect(),
        positions: vec![0.0; n * dn],
        velocities: vec![0.0; n * dn],
        accelerations: vec![0.0; n * dn],
    };
    let mut e: Vec<f64> = spec.y0.iter().zip(&spec.goal).map(|(y, g)| y - g).collect();
    let z0 = start_z(model, &spec.v0, tau)?;
    let mut z = if z0.is_empty() { vec![0.0; dn] } else { z0 };
    let (mut f, mut df) = (vec![0.0; dn], vec![0.0; dn]);
    let (mut fnext, mut dfnext) = (vec![0.0; dn], vec![0.0; dn]);
    forcing(0, &mut f, &mut df);
    for k in 0..n {
        for d in 0..dn {
            let i = k * dn + d;
            out.positions[i] = if k == 0 {
                spec.y0[d]
            } else {
                spec.goal[d] + e[d]
            };
            if acceleration_form {
                out.velocities[i] = z[d] / tau;
                out.accelerations[i] = (az * (-bz * e[d] - z[d]) + f[d]) / (tau * tau);
            } else {
                out.velocities[i] = (z[d] + f[d]) / tau;
                let zdot = az * (-bz * e[d] - z[d]) / tau;
                out.accelerations[i] = (zdot + df[d]) / tau;
            }
        }
        if k == steps {
            break;
        }
        forcing(k + 1, &mut fnext, &mut dfnext);
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            e[d] = c.p00 * e0 + c.p01 * z0 + c.a0 * f[d] + c.a1 * fnext[d];
            z[d] = c.p10 * e0 + c.p11 * z0 + c.b0 * f[d] + c.b1 * fnext[d];
        }
        std::mem::swap(&mut f, &mut fnext);
        std::mem::swap(&mut df, &mut dfnext);
    }
    if out.positions.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            what: "rollout".into(),
            message: "the state diverged (non-finite values)".into(),
        });
    }
    Ok(out)
}
