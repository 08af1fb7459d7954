//! The rhythmic model on the discrete engines: its periodic phase table, the f32 twin and
//! an engine [`Problem`].
//!
//! The engines step `e, z` with the FOH coefficients and a forcing read from a table
//! `B[k][d][j]` plus a start term `o_d x_k`. A rhythmic rollout of one constant style and
//! period is exactly that step, with these differences (and no new arithmetic):
//!
//! * **the table** is periodic: `B[k][d][j] = sum_i n_i(phi_k) w_dji` at
//!   `phi_k = phi_0 + k dt / tau` (von Mises kernels, no gating by phase), computed in f64
//!   and stored in f32, like [`crate::rollout::PhaseTable`]; the phase is never wrapped
//!   (the kernels are periodic in it, and `cos` of an unwrapped phase loses no bits that
//!   matter: `k dt / tau` is exact to ~1e-16 relative);
//! * **no start term**: `offset_gain = 0` and `x_k = 0`, so `o_d x_k = 0` (adding `+0` leaves
//!   every f32 bit as it is);
//! * **the goal is the anchor** `g`, `k_d = 1`;
//! * **the start** is the limit cycle's state ([`super::rollout::on_discrete_cycle`]): `y_0` and
//!   `z_0 = dy/dphi`, given to the engines as the start velocity `v_0 = z_0 / tau`.
//!
//! Style and period schedules are the f64 reference's only ([`super::rollout`]).

use std::sync::Arc;

use super::rollout::PeriodSchedule;
use super::{RhythmicModel, RhythmicSpec};
use crate::dmp::DmpForm;
use crate::engine::problem::Tabulator;
use crate::engine::{Objective, Problem, RolloutSetup, TauTables};
use crate::rollout::{twin_positions, PhaseTable, StyleSchedule};
use crate::{Error, Result};

/// The periodic phase table of `model` for `tau`, `dt`, `steps` from phase `phi0`.
pub fn phase_table(
    model: &RhythmicModel,
    tau: f64,
    dt: f64,
    steps: usize,
    phi0: f64,
) -> PhaseTable {
    let (dn, jn) = (model.dofs(), model.n_styles());
    let mut data = Vec::with_capacity((steps + 1) * dn * jn);
    let mut row = vec![0.0; dn * jn];
    let mut feat = vec![0.0; model.n_kernels()];
    for k in 0..=steps {
        model.basis_with(phi0 + k as f64 * dt / tau, &mut feat, &mut row);
        data.extend(row.iter().map(|v| *v as f32));
    }
    PhaseTable {
        steps,
        dofs: dn,
        styles: jn,
        tau,
        dt,
        data,
        x: vec![0.0; steps + 1],
        offset_gain: 0.0,
        z0: vec![0.0; dn],
    }
}

/// The [`Tabulator`] of `model` (periodic table, acceleration-form coefficients, no start term).
pub fn tabulator(model: &RhythmicModel, dt: f64, steps: usize, phi0: f64) -> Tabulator {
    let m = Arc::new(model.clone());
    Arc::new(move |tau: f64| {
        let c = crate::dmp::StepCoeffs::checked_form(
            DmpForm::Acceleration,
            m.alpha_z,
            m.beta_z,
            tau,
            dt,
        )?
        .to_f32();
        let t = phase_table(&m, tau, dt, steps, phi0);
        Ok(TauTables {
            tau,
            phase: t.data,
            coeffs: [c.p00, c.p01, c.p10, c.p11, c.a0, c.a1, c.b0, c.b1],
            x: t.x,
            offset_gain: 0.0,
            z0: t.z0,
        })
    })
}

/// A constant-style, constant-period spec's pieces: style, period, steps, start and `z_0`.
struct Constant {
    style: Vec<f64>,
    period: f64,
    steps: usize,
    y0: Vec<f64>,
    z0: Vec<f64>,
}

fn constant(model: &RhythmicModel, spec: &RhythmicSpec) -> Result<Constant> {
    spec.validate(model)?;
    let (StyleSchedule::Constant(style), PeriodSchedule::Constant(period), None) =
        (&spec.style, &spec.period, spec.style_filter)
    else {
        return Err(Error::invalid("rhythmic rollout", "the f32 twin and the engines take one constant style and period (schedules are the f64 reference's)"));
    };
    let steps = (spec.cycles * period / spec.dt).round().max(1.0) as usize;
    let tau = period / std::f64::consts::TAU;
    let (y0, z0) = match &spec.start {
        None => {
            super::rollout::on_discrete_cycle(model, style, &spec.anchor, spec.phase, tau, spec.dt)?
        }
        Some(q) => (
            q.clone(),
            spec.start_velocity.iter().map(|v| tau * v).collect(),
        ),
    };
    Ok(Constant {
        style: style.clone(),
        period: *period,
        steps,
        y0,
        z0,
    })
}

/// The engine problem of `spec` (constant style and period), scored on joints, and the
/// style as f32 (for a one-rollout [`crate::engine::Batch`]).
pub fn problem(model: &RhythmicModel, spec: &RhythmicSpec) -> Result<(Problem, Vec<f32>)> {
    let c = constant(model, spec)?;
    let tau = c.period / std::f64::consts::TAU;
    let setup = RolloutSetup {
        y0: c.y0,
        v0: if c.z0.is_empty() {
            Vec::new()
        } else {
            c.z0.iter().map(|z| z / tau).collect()
        },
        goal: spec.anchor.clone(),
        tau,
        dt: spec.dt,
        steps: c.steps,
    };
    let tab = tabulator(model, spec.dt, c.steps, spec.phase);
    let p = Problem::from_parts(
        model.dofs(),
        model.n_styles(),
        setup,
        false,
        tab,
        None,
        Objective::Joint,
    )?;
    Ok((p, c.style.iter().map(|v| *v as f32).collect()))
}

/// The f32 twin of `spec` (constant style and period): positions `[k][d]`, the engines'
/// arithmetic ([`crate::rollout::twin`]) on the periodic table.
pub fn rollout_f32(model: &RhythmicModel, spec: &RhythmicSpec) -> Result<Vec<f32>> {
    let c = constant(model, spec)?;
    let tau = c.period / std::f64::consts::TAU;
    // the engines' z0 = (tau v0) as f32, v0 = z0 / tau
    let z0: Vec<f64> = c.z0.iter().map(|z| tau * (z / tau)).collect();
    let table = phase_table(model, tau, spec.dt, c.steps, spec.phase).with_start_z(&z0);
    let coeffs = crate::dmp::StepCoeffs::checked_form(
        DmpForm::Acceleration,
        model.alpha_z,
        model.beta_z,
        tau,
        spec.dt,
    )?
    .to_f32();
    let f32s = |v: &[f64]| v.iter().map(|x| *x as f32).collect::<Vec<f32>>();
    let (style, goal, y0) = (f32s(&c.style), f32s(&spec.anchor), f32s(&c.y0));
    let kd = vec![1.0f32; model.dofs()];
    let mut out = vec![0.0f32; (c.steps + 1) * model.dofs()];
    twin_positions(&table, &coeffs, &style, &goal, &y0, &kd, &mut out);
    Ok(out)
}
