//! The style, period and phase of a new periodic motion under a rhythmic model.
//!
//! The motion's period and steady cycles are estimated as in learning
//! ([`super::period`], transient detected); its phase is aligned to the model's origin
//! (the cross-correlation with the model's nominal cycle, the limit cycle of the nominal
//! style about the anchor; or the model's landmark); its forcing targets, folded onto the
//! model's phase grid with the model's anchor, are projected by least squares onto the
//! model's basis forcings `B_dj(phi_c)`:
//!
//! `s = argmin_s sum_{c,d} w_d (f_dc - sum_j s_j B_dj(phi_c))^2`, `w_d = 1 / scale_d^2`,
//!
//! the normal equations with a relative ridge `1e-12 trace / J`, solved by Cholesky.

use std::f64::consts::TAU;

use serde::Serialize;

use super::fold::{correlation_shift, fold, landmark_shift, targets};
use super::period::{cycles, Uniform};
use super::{PhaseOrigin, RhythmicModel};
use crate::demo::Demonstration;
use crate::{Error, Result};

/// What [`infer`] finds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RhythmicStyle {
    /// The style (length J).
    pub style: Vec<f64>,
    /// The motion's period, s.
    pub period: f64,
    /// Its phase at its first sample, rad in [0, 2 pi).
    pub phase: f64,
    /// Whole steady cycles used.
    pub cycles: usize,
    /// Start transient skipped, s.
    pub skipped: f64,
}

/// The model's cycle of its nominal style about its anchor, `[d][c]` on its phase grid
/// (the f64 rollout of one cycle at 8 steps per grid point, from the cycle's state).
pub fn nominal_cycle(model: &RhythmicModel) -> Result<Vec<f64>> {
    const SUB: usize = 8;
    let (dn, cn) = (model.dofs(), model.samples);
    let spec = super::RhythmicSpec {
        style: crate::rollout::StyleSchedule::Constant(model.nominal_style().to_vec()),
        style_filter: None,
        period: super::PeriodSchedule::Constant(TAU),
        phase: 0.0,
        start: None,
        start_velocity: Vec::new(),
        anchor: model.anchor.clone(),
        dt: TAU / (cn * SUB) as f64,
        cycles: 1.0,
    };
    let r = super::rollout(model, &spec)?;
    let mut out = vec![0.0; dn * cn];
    for c in 0..cn {
        for d in 0..dn {
            out[d * cn + c] = r.trajectory.positions[c * SUB * dn + d];
        }
    }
    Ok(out)
}

/// Infers the style, period and phase of `motion` (see the module docs).
pub fn infer(model: &RhythmicModel, motion: &Demonstration) -> Result<RhythmicStyle> {
    let (dn, jn, cn) = (model.dofs(), model.n_styles(), model.samples);
    if motion.dofs() != dn {
        return Err(Error::Dimension {
            what: format!("DoFs of motion \"{}\"", motion.name()),
            expected: dn,
            got: motion.dofs(),
        });
    }
    let u = Uniform::of(motion);
    let cyc = cycles(motion, &u, None)?;
    let local = fold(&u, &u.y, &cyc, 0.0, cn);
    let delta = match &model.phase_origin {
        PhaseOrigin::Correlation => correlation_shift(&nominal_cycle(model)?, &local, dn),
        PhaseOrigin::Landmark { dof, max } => {
            let d = model.dof_names.iter().position(|n| n == dof).unwrap_or(0);
            landmark_shift(&local, dn, d, *max)
        }
    };
    let f = fold(
        &u,
        &targets(&u, cyc.period, &model.anchor, model.alpha_z, model.beta_z)?,
        &cyc,
        delta,
        cn,
    );
    let mut feat = vec![0.0; model.n_kernels()];
    let style = crate::learn::project_style(
        &model.dof_scale,
        jn,
        cn,
        &f,
        "rhythmic style inference",
        |c, row| model.basis_with(TAU * c as f64 / cn as f64, &mut feat, row),
    )?;
    Ok(RhythmicStyle {
        style,
        period: cyc.period,
        phase: (delta - TAU * cyc.start / cyc.period).rem_euclid(TAU),
        cycles: cyc.cycles,
        skipped: cyc.start,
    })
}
