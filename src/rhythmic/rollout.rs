//! The f64 reference rollout of a rhythmic model, with style and period schedules.
//!
//! With `e = y - g` (g the anchor), `tau = P / 2 pi` and the phase `phi` (`tau dphi/dt = 1`),
//! every step is the discrete engines' exact first-order-hold step of the acceleration
//! form ([`crate::dmp::StepCoeffs`]) with no start term:
//!
//! ```text
//! f_k     = sum_j s_j(t_k) B_dj(phi_k),   B_dj(phi) = sum_i n_i(phi) w_dji
//! e_{k+1} = p00 e_k + p01 z_k + a0 f_k + a1 f_{k+1}
//! z_{k+1} = p10 e_k + p11 z_k + b0 f_k + b1 f_{k+1}
//! yd = z / tau,  ydd = (alpha_z (-beta_z e - z) + f) / tau^2 - z taud / tau^2
//! ```
//!
//! * **Phase.** For a constant period `phi_k = phi_0 + k dt / tau` (the tables' formula,
//!   so the f32 twin and the engines see the same phases); with a period schedule
//!   `phi_{k+1} = phi_k + dt / tau(t_k + dt/2)`, and the step coefficients are those of
//!   `tau(t_k + dt/2)` (the FOH step is then exact up to the change of tau within a step).
//! * **Period schedule** ([`PeriodSchedule`]): keyframes `(t, P)` blended linearly, held
//!   outside; z = dy/dphi is continuous across a change, so the speed follows the period.
//! * **Style schedule**: keyframes as in the discrete rollout, optionally through a
//!   critically damped filter of time constant `T` (`--style-filter T`):
//!   `T^2 s_f'' + 2 T s_f' + s_f = s(t)` (a double pole at `-1/T`, unit gain), integrated
//!   with the same exact FOH step (alpha = 2, beta = 1/2, tau = T), from `s_f(0) = s(0)`
//!   at rest. A keyframe's corner then costs no jump in the forcing's slope.
//! * **Start.** On the cycle (default): `y_0, z_0` are the limit cycle's state at `phi_0`
//!   for the style at t = 0, on the rollout's own discretisation ([`on_discrete_cycle`]), so the motion starts without a transient. From
//!   a given posture `y_0` (at rest unless a velocity is given) the motion settles onto
//!   the cycle with the transformation system's time constant `2 tau / alpha_z`.
//!
//! In phase time the system is tau-free (`y'' = alpha_z (beta_z (g - y) - y') + f(phi)`),
//! so one style's cycle has the same shape at every period: only its speed scales.

use std::f64::consts::TAU;

use super::RhythmicModel;
use crate::dmp::{DmpForm, StepCoeffs};
use crate::rollout::{StyleSchedule, Trajectory};
use crate::{Error, Result};

/// A period keyframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodKeyframe {
    /// Time from the start, s.
    pub time: f64,
    /// Period at that time, s.
    pub period: f64,
}

/// The period over the motion.
#[derive(Debug, Clone, PartialEq)]
pub enum PeriodSchedule {
    /// One period, s.
    Constant(f64),
    /// Keyframes in increasing time, blended linearly, held outside.
    Keyframes(Vec<PeriodKeyframe>),
}

impl PeriodSchedule {
    /// The period and its time derivative at t.
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            PeriodSchedule::Constant(p) => (*p, 0.0),
            PeriodSchedule::Keyframes(k) => {
                let last = k.len() - 1;
                if t <= k[0].time {
                    return (k[0].period, 0.0);
                }
                if t >= k[last].time {
                    return (k[last].period, 0.0);
                }
                let i = k.partition_point(|f| f.time <= t) - 1;
                let span = k[i + 1].time - k[i].time;
                let rate = (k[i + 1].period - k[i].period) / span;
                (k[i].period + rate * (t - k[i].time), rate)
            }
        }
    }

    fn validate(&self) -> Result<()> {
        let frames = match self {
            PeriodSchedule::Constant(p) => vec![PeriodKeyframe {
                time: 0.0,
                period: *p,
            }],
            PeriodSchedule::Keyframes(k) => k.clone(),
        };
        if frames.is_empty() {
            return Err(Error::invalid("period schedule", "no keyframes"));
        }
        for (i, f) in frames.iter().enumerate() {
            if !(f.period.is_finite() && f.period > 0.0 && f.time.is_finite()) {
                return Err(Error::invalid("period", format!("keyframe {i}: expected a finite period > 0 s at a finite time, got {} s at {} s", f.period, f.time)));
            }
            if i > 0 && f.time <= frames[i - 1].time {
                return Err(Error::invalid(
                    "period schedule",
                    format!("keyframe times must increase (keyframe {i})"),
                ));
            }
        }
        Ok(())
    }
}

/// What to roll out.
#[derive(Debug, Clone, PartialEq)]
pub struct RhythmicSpec {
    /// The style (constant or keyframes).
    pub style: StyleSchedule,
    /// Time constant of the critically damped style filter, s (`None`: unfiltered).
    pub style_filter: Option<f64>,
    /// The period.
    pub period: PeriodSchedule,
    /// Phase at t = 0, rad.
    pub phase: f64,
    /// Start posture (`None`: on the cycle).
    pub start: Option<Vec<f64>>,
    /// Start velocity with a start posture, units/s (empty: at rest).
    pub start_velocity: Vec<f64>,
    /// The anchor g per DoF.
    pub anchor: Vec<f64>,
    /// Step, s.
    pub dt: f64,
    /// Cycles to roll out (the phase advances `2 pi cycles`).
    pub cycles: f64,
}

impl RhythmicSpec {
    /// Demo k's own style, period and phase at its steady start, on the cycle, at its
    /// sample interval, for its steady cycles.
    pub fn for_demo(model: &RhythmicModel, k: usize) -> Result<RhythmicSpec> {
        let demo = model.demos.get(k).ok_or_else(|| {
            Error::invalid(
                "demo",
                format!(
                    "demonstration {} does not exist (the model has {})",
                    k + 1,
                    model.demos.len()
                ),
            )
        })?;
        Ok(RhythmicSpec {
            style: StyleSchedule::Constant(model.styles[k].clone()),
            style_filter: None,
            period: PeriodSchedule::Constant(demo.period),
            phase: (demo.phase + TAU * demo.skipped / demo.period).rem_euclid(TAU),
            start: None,
            start_velocity: Vec::new(),
            anchor: model.anchor.clone(),
            dt: demo.dt,
            cycles: demo.cycles as f64,
        })
    }

    /// The defaults of a rollout (what `sdmp-sweep rollout` and Python's
    /// `RhythmicModel.rollout` start from): the nominal style and period, phase 0, on the
    /// cycle, about the model's anchor, at the nominal demonstration's sample interval,
    /// for 3 cycles.
    pub fn nominal(model: &RhythmicModel) -> RhythmicSpec {
        RhythmicSpec {
            style: StyleSchedule::Constant(model.nominal_style().to_vec()),
            style_filter: None,
            period: PeriodSchedule::Constant(model.period),
            phase: 0.0,
            start: None,
            start_velocity: Vec::new(),
            anchor: model.anchor.clone(),
            dt: model.demos[model.nominal].dt,
            cycles: 3.0,
        }
    }

    /// Checks the spec against a model.
    pub fn validate(&self, model: &RhythmicModel) -> Result<()> {
        let d = model.dofs();
        let check = |what: &str, v: &[f64], allow_empty: bool| -> Result<()> {
            if (v.len() != d && !(allow_empty && v.is_empty())) || v.iter().any(|x| !x.is_finite())
            {
                return Err(Error::invalid(
                    what,
                    format!("expected {d} finite values (one per DoF), got {}", v.len()),
                ));
            }
            Ok(())
        };
        check("anchor", &self.anchor, false)?;
        if let Some(s) = &self.start {
            check("start", s, false)?;
            check("start velocity", &self.start_velocity, true)?;
        }
        self.style.validate(model.n_styles())?;
        self.period.validate()?;
        for (name, v) in [("dt", self.dt), ("cycles", self.cycles)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if !self.phase.is_finite() {
            return Err(Error::invalid("phase", "must be finite (rad)"));
        }
        if let Some(t) = self.style_filter {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::invalid(
                    "style filter",
                    format!("time constant must be finite and > 0 s, got {t}"),
                ));
            }
        }
        Ok(())
    }
}

/// A rhythmic rollout: the trajectory, and the phase (unwrapped) and period at each sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RhythmicTrajectory {
    /// Positions, velocities, accelerations.
    pub trajectory: Trajectory,
    /// Phase at each sample, rad (unwrapped: `phi_0 + 2 pi cycles` at the end).
    pub phase: Vec<f64>,
    /// Period at each sample, s.
    pub period: Vec<f64>,
}

/// The limit cycle's state `(y, z = dy/dphi)` at phase `phi` for a constant style and
/// anchor: two cycles integrated in phase time at 4096 steps per cycle from the anchor at
/// rest (the transient decays by `exp(-alpha_z 2 pi)` per cycle).
pub fn on_cycle(
    model: &RhythmicModel,
    style: &[f64],
    anchor: &[f64],
    phi: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    const PER_CYCLE: usize = 4096;
    let dn = model.dofs();
    let h = TAU / PER_CYCLE as f64;
    let c = StepCoeffs::checked_form(DmpForm::Acceleration, model.alpha_z, model.beta_z, 1.0, h)?;
    let (mut feat, mut basis) = (
        vec![0.0; model.n_kernels()],
        vec![0.0; dn * model.n_styles()],
    );
    let (mut f, mut fnext) = (vec![0.0; dn], vec![0.0; dn]);
    let (mut e, mut z) = (vec![0.0; dn], vec![0.0; dn]);
    let start = phi - 2.0 * TAU;
    model.forcing(start, style, &mut feat, &mut basis, &mut f);
    for k in 0..2 * PER_CYCLE {
        model.forcing(
            start + (k + 1) as f64 * h,
            style,
            &mut feat,
            &mut basis,
            &mut fnext,
        );
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            e[d] = c.p00 * e0 + c.p01 * z0 + c.a0 * f[d] + c.a1 * fnext[d];
            z[d] = c.p10 * e0 + c.p11 * z0 + c.b0 * f[d] + c.b1 * fnext[d];
        }
        std::mem::swap(&mut f, &mut fnext);
    }
    Ok((e.iter().zip(anchor).map(|(e, g)| g + e).collect(), z))
}

/// [`on_cycle`] for a rollout at `tau` and `dt`: the fine limit cycle's state one whole
/// step count `n = ceil(2 pi tau / dt)` before `phi`, then `n` of the rollout's own FOH
/// steps, so that the state is on the limit cycle of the rollout's discretisation (whose
/// cycle differs from the exact one by the FOH's error, ~1e-5 of the range at 200 steps
/// per cycle): the rollout then starts with no transient at all.
pub fn on_discrete_cycle(
    model: &RhythmicModel,
    style: &[f64],
    anchor: &[f64],
    phi: f64,
    tau: f64,
    dt: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = (TAU * tau / dt).ceil() as usize;
    let start = phi - n as f64 * dt / tau;
    let (y, mut z) = on_cycle(model, style, anchor, start)?;
    let dn = model.dofs();
    let c = StepCoeffs::checked_form(DmpForm::Acceleration, model.alpha_z, model.beta_z, tau, dt)?;
    let (mut feat, mut basis) = (
        vec![0.0; model.n_kernels()],
        vec![0.0; dn * model.n_styles()],
    );
    let (mut f, mut fnext) = (vec![0.0; dn], vec![0.0; dn]);
    let mut e: Vec<f64> = y.iter().zip(anchor).map(|(y, g)| y - g).collect();
    model.forcing(start, style, &mut feat, &mut basis, &mut f);
    for k in 0..n {
        // the last phase is phi itself, as the rollout's first
        let next = if k + 1 == n {
            phi
        } else {
            start + (k + 1) as f64 * dt / tau
        };
        model.forcing(next, style, &mut feat, &mut basis, &mut fnext);
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            e[d] = c.p00 * e0 + c.p01 * z0 + c.a0 * f[d] + c.a1 * fnext[d];
            z[d] = c.p10 * e0 + c.p11 * z0 + c.b0 * f[d] + c.b1 * fnext[d];
        }
        std::mem::swap(&mut f, &mut fnext);
    }
    Ok((e.iter().zip(anchor).map(|(e, g)| g + e).collect(), z))
}

/// The number of steps, the phase and the period at every sample of `spec`.
fn clock(spec: &RhythmicSpec) -> Result<(Vec<f64>, Vec<f64>)> {
    let end = spec.phase + TAU * spec.cycles;
    let cap = 3e7;
    if let PeriodSchedule::Constant(p) = spec.period {
        let tau = p / TAU;
        let steps = (spec.cycles * p / spec.dt).round().max(1.0);
        if steps > cap {
            return Err(Error::invalid(
                "cycles / dt",
                format!("{steps:.0} steps is too many for one trajectory"),
            ));
        }
        let phase = (0..=steps as usize)
            .map(|k| spec.phase + k as f64 * spec.dt / tau)
            .collect();
        return Ok((phase, vec![p; steps as usize + 1]));
    }
    let (mut phase, mut period) = (vec![spec.phase], vec![spec.period.at(0.0).0]);
    while *phase.last().unwrap_or(&end) < end - 1e-9 {
        let k = phase.len() - 1;
        if k as f64 > cap {
            return Err(Error::invalid(
                "cycles / dt",
                "too many steps for one trajectory",
            ));
        }
        let mid = spec.period.at((k as f64 + 0.5) * spec.dt).0 / TAU;
        phase.push(phase[k] + spec.dt / mid);
        period.push(spec.period.at((k + 1) as f64 * spec.dt).0);
    }
    Ok((phase, period))
}

/// The style at every sample (filtered when asked), `[k][j]`.
fn styles(spec: &RhythmicSpec, jn: usize, n: usize) -> Result<Vec<f64>> {
    let (mut s, mut ds) = (vec![0.0; jn], vec![0.0; jn]);
    let mut out = vec![0.0; n * jn];
    for k in 0..n {
        spec.style.at(k as f64 * spec.dt, &mut s, &mut ds);
        out[k * jn..(k + 1) * jn].copy_from_slice(&s);
    }
    let Some(t) = spec.style_filter else {
        return Ok(out);
    };
    let c = StepCoeffs::checked_form(DmpForm::Acceleration, 2.0, 0.5, t, spec.dt)?;
    let raw = out.clone();
    for j in 0..jn {
        let (mut e, mut z) = (raw[j], 0.0);
        for k in 1..n {
            let (u0, u1) = (raw[(k - 1) * jn + j], raw[k * jn + j]);
            let e1 = c.p00 * e + c.p01 * z + c.a0 * u0 + c.a1 * u1;
            z = c.p10 * e + c.p11 * z + c.b0 * u0 + c.b1 * u1;
            e = e1;
            out[k * jn + j] = e;
        }
    }
    Ok(out)
}

/// The f64 reference rollout (see the module docs).
pub fn rollout(model: &RhythmicModel, spec: &RhythmicSpec) -> Result<RhythmicTrajectory> {
    spec.validate(model)?;
    let (dn, jn) = (model.dofs(), model.n_styles());
    let (phase, period) = clock(spec)?;
    let n = phase.len();
    let s = styles(spec, jn, n)?;
    let g = &spec.anchor;
    let (az, bz) = (model.alpha_z, model.beta_z);
    let tau0 = period[0] / TAU;
    let (y0, mut z) = match &spec.start {
        None => on_discrete_cycle(model, &s[..jn], g, spec.phase, tau0, spec.dt)?,
        Some(q) => {
            let z = if spec.start_velocity.is_empty() {
                vec![0.0; dn]
            } else {
                spec.start_velocity.iter().map(|v| tau0 * v).collect()
            };
            (q.clone(), z)
        }
    };
    let mut e: Vec<f64> = y0.iter().zip(g).map(|(y, g)| y - g).collect();
    let (mut feat, mut basis) = (vec![0.0; model.n_kernels()], vec![0.0; dn * jn]);
    let (mut f, mut fnext) = (vec![0.0; dn], vec![0.0; dn]);
    let mut out = Trajectory {
        dof_names: model.dof_names.clone(),
        t: (0..n).map(|k| k as f64 * spec.dt).collect(),
        positions: vec![0.0; n * dn],
        velocities: vec![0.0; n * dn],
        accelerations: vec![0.0; n * dn],
    };
    let mut coeffs: Option<(f64, StepCoeffs)> = None;
    model.forcing(phase[0], &s[..jn], &mut feat, &mut basis, &mut f);
    for k in 0..n {
        let (p, dp) = spec.period.at(k as f64 * spec.dt);
        let (tau, taud) = (p / TAU, dp / TAU);
        for d in 0..dn {
            let i = k * dn + d;
            out.positions[i] = if k == 0 { y0[d] } else { g[d] + e[d] };
            out.velocities[i] = z[d] / tau;
            out.accelerations[i] =
                (az * (-bz * e[d] - z[d]) + f[d]) / (tau * tau) - z[d] * taud / (tau * tau);
        }
        if k + 1 == n {
            break;
        }
        let tau_step = match spec.period {
            PeriodSchedule::Constant(p) => p / TAU,
            PeriodSchedule::Keyframes(_) => spec.period.at((k as f64 + 0.5) * spec.dt).0 / TAU,
        };
        let c = match coeffs {
            Some((t, c)) if t == tau_step => c,
            _ => {
                let c = StepCoeffs::checked_form(DmpForm::Acceleration, az, bz, tau_step, spec.dt)?;
                coeffs = Some((tau_step, c));
                c
            }
        };
        model.forcing(
            phase[k + 1],
            &s[(k + 1) * jn..(k + 2) * jn],
            &mut feat,
            &mut basis,
            &mut fnext,
        );
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            e[d] = c.p00 * e0 + c.p01 * z0 + c.a0 * f[d] + c.a1 * fnext[d];
            z[d] = c.p10 * e0 + c.p11 * z0 + c.b0 * f[d] + c.b1 * fnext[d];
        }
        std::mem::swap(&mut f, &mut fnext);
    }
    if out.positions.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            what: "rhythmic rollout".into(),
            message: "the state diverged (non-finite values)".into(),
        });
    }
    Ok(RhythmicTrajectory {
        trajectory: out,
        phase,
        period,
    })
}
