//! Learning an SDMP from M demonstrations: the paper's steps (i)-(iv), one file each, and
//! style inference.
//!
//! * **(i) Alignment** and **(ii) targets** ([`targets`](self) module): every demo is
//!   time-scaled onto the nominal grid `t_c = c dt`, `dt = T_n / (C_n - 1)`, and its
//!   forcing targets are `f_target(t_c) = tau dy/dt(t_c) - z_demo(t_c)`, `z_demo(0) = 0`.
//!   The nominal demonstration n is the one of median duration
//!   ([`Nominal::MedianDuration`], default) or [`Nominal::Index`]. Its tau is, by
//!   default, [`TauRule::PhaseAtEnd`]`(0.05)`: `tau = alpha_x T_n / ln(1 / 0.05)`, so
//!   that `x(T_n) = 0.05` (the paper's rule, Sec. II.D, "x less than 0.05 when the output
//!   was terminated"); [`TauRule::Fixed`] takes `constants.tau`. Demonstration m then has
//!   `tau_m = tau T_m / T_n`. The goal of each demo is its last sample, y0 its first. With
//!   [`ForcingScale::GoalOffset`] (option) targets are divided by `g_d - y0_d`.
//! * **(iii) SVD** (`svd` module): `F_target^all = U Sigma V^T`; the styles are
//!   `S = U[:, ..J]`, the basis targets `(Sigma V^T)[..J, :]`, J fixed or by energy
//!   ([`StyleCount`]).
//! * **(iv) Regression** of each basis target on the phases, see [`regress`]: LWR, LS or
//!   GPR (default GPR, the paper's choice), all ending in kernel weights.
//! * **Kernels**: see [`crate::dmp`]; default N = 50 spread over the nominal duration.
//! * The options and their defaults: [`LearnConfig`] (`config` module).
//! * **Style inference** ([`infer_style`], `infer` module): least-squares projection of
//!   a new demonstration's targets onto the model's basis forcings.
//!
//! [`learn`] also reports how well the model reproduces every demonstration
//! ([`reconstruct`]): each demo is rolled out from its own style, start, goal and tau.

mod config;
mod demos;
mod infer;
pub mod regress;
mod svd;
mod targets;

/// The regressor of step (iv); it lives with the [`Model`] that records it.
pub use crate::model::Regressor;
pub use config::{
    DofScaling, KernelConfig, LearnConfig, LearnOptions, Nominal, StyleCount, TauRule,
    MAX_GPR_SAMPLES,
};
pub use demos::{Demonstration, Demonstrations, MIN_SAMPLES};
pub use infer::infer_style;

use crate::dmp::{DmpConstants, ForcingScale, Kernels, StepCoeffs};
use crate::model::{DemoInfo, Model, FORMAT_VERSION};
use crate::{Error, Result};
use serde::Serialize;
use svd::StyleBasis;
use targets::{align, targets};

/// Reconstruction of one demonstration by the learned model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemoReport {
    /// The demo's name.
    pub name: String,
    /// Its style.
    pub style: Vec<f64>,
    /// RMSE of the rollout from its own style, start, goal and tau against the demo:
    /// `sqrt(mean_c sum_d (y_cd - y_demo,cd)^2)`, in position units.
    pub rmse: f64,
    /// The demo's largest per-DoF range, for scale.
    pub range: f64,
}

/// What learning found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnReport {
    /// Every singular value of `F_target^all`.
    pub singular_values: Vec<f64>,
    /// The chosen J.
    pub styles: usize,
    /// Fraction of `sum sigma^2` held by the first J.
    pub energy: f64,
    /// The nominal demo (0-based).
    pub nominal: usize,
    /// The nominal tau, s.
    pub tau: f64,
    /// Per-demo reconstruction.
    pub demos: Vec<DemoReport>,
}

/// Learns an SDMP from the demonstrations (steps (i)-(iv), see the module docs).
pub fn learn(demos: &Demonstrations, cfg: &LearnConfig) -> Result<(Model, LearnReport)> {
    let m = demos.len();
    let dn = demos.dofs();
    cfg.validate(m)?;
    let opts = &cfg.options;
    let nominal = match opts.nominal {
        Nominal::Index(k) => k,
        Nominal::MedianDuration => {
            let mut idx: Vec<usize> = (0..m).collect();
            idx.sort_by(|a, b| {
                demos.demos()[*a]
                    .duration()
                    .total_cmp(&demos.demos()[*b].duration())
            });
            idx[(m - 1) / 2]
        }
    };
    let nd = &demos.demos()[nominal];
    let tn = nd.duration();
    let cn = nd.samples();
    let tau = match opts.tau_rule {
        TauRule::Fixed => cfg.constants.tau,
        TauRule::PhaseAtEnd(xe) => cfg.constants.alpha_x * tn / (1.0 / xe).ln(),
    };
    let constants = DmpConstants {
        tau,
        ..cfg.constants
    };
    constants.validate()?;
    let dt = tn / (cn - 1) as f64;
    let kernels = Kernels::new(
        cfg.kernels.count,
        constants.alpha_x,
        tau,
        tn,
        cfg.kernels.width_factor,
    )?;
    let x: Vec<f64> = (0..cn)
        .map(|c| constants.phase(c as f64 * dt, tau))
        .collect();

    // (i) + (ii)
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(m);
    for demo in demos.demos() {
        let y = align(demo, cn);
        let mut f = targets(&y, dn, dt, &constants, tau);
        if opts.forcing_scale == ForcingScale::GoalOffset {
            for d in 0..dn {
                let k = demo.goal()[d] - demo.y0()[d];
                if k.abs() < 1e-12 * (1.0 + demo.range()) {
                    return Err(Error::invalid(
                        "forcing scale goal_offset",
                        format!("demonstration \"{}\" has g - y0 = 0 for DoF {}; use the unit forcing scale", demo.name(), d + 1),
                    ));
                }
                f[d * cn..(d + 1) * cn].iter_mut().for_each(|v| *v /= k);
            }
        }
        rows.push(f);
    }

    // (iii)
    let StyleBasis {
        sigma,
        styles: jn,
        energy,
        style_rows: styles,
        basis,
        dof_scale,
    } = svd::decompose(&rows, dn, cn, opts.dof_scaling, cfg.styles)?;

    // (iv)
    let w = match cfg.regressor {
        Regressor::Lwr => regress::lwr(&kernels, &x, &basis),
        Regressor::Ls => regress::least_squares(&kernels, &x, &basis, opts.ridge)?,
        Regressor::Gpr => {
            if cn > MAX_GPR_SAMPLES {
                return Err(Error::invalid(
                    "--regressor gpr",
                    format!("the nominal demonstration has {cn} samples; GPR factors a C x C matrix and handles at most {MAX_GPR_SAMPLES} (use --regressor ls)"),
                ));
            }
            let u: Vec<f64> = (0..cn).map(|c| c as f64 * dt).collect();
            let length = opts.gpr_length * tn / (cfg.kernels.count - 1) as f64;
            regress::gpr(&kernels, &x, &u, &basis, length, opts.gpr_noise, opts.ridge)?
        }
    };
    let nk = kernels.len();
    let mut weights = vec![0.0; dn * jn * nk];
    for r in 0..dn * jn {
        for i in 0..nk {
            weights[r * nk + i] = w[(i, r)];
        }
    }
    if weights.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            what: "kernel fit".into(),
            message: "non-finite weights".into(),
        });
    }

    let demo_info: Vec<DemoInfo> = demos
        .demos()
        .iter()
        .map(|d| DemoInfo {
            name: d.name().to_string(),
            y0: d.y0().to_vec(),
            goal: d.goal().to_vec(),
            duration: d.duration(),
            tau: tau * d.duration() / tn,
            samples: d.samples(),
        })
        .collect();
    let model = Model {
        format_version: FORMAT_VERSION,
        dof_names: demos.dof_names().to_vec(),
        constants,
        kernels,
        weights,
        singular_values: sigma.clone(),
        styles,
        demos: demo_info,
        regressor: cfg.regressor,
        forcing_scale: opts.forcing_scale,
        dof_scale,
        nominal,
        samples: cn,
        dt,
    };

    let reports = reconstruct(&model, demos)?;
    let report = LearnReport {
        singular_values: sigma,
        styles: jn,
        energy,
        nominal,
        tau,
        demos: reports,
    };
    Ok((model, report))
}

/// Rolls every demo out from its own style, start, goal and tau and compares it with the demo.
pub fn reconstruct(model: &Model, demos: &Demonstrations) -> Result<Vec<DemoReport>> {
    let (dn, jn, cn) = (model.dofs(), model.n_styles(), model.samples);
    // x_k is the same for every demo (dt_m / tau_m = dt / tau): tabulate the basis once.
    let mut table = vec![0.0; cn * dn * jn];
    for c in 0..cn {
        let x = model
            .constants
            .phase(c as f64 * model.dt, model.constants.tau);
        model.basis_forcing(x, &mut table[c * dn * jn..(c + 1) * dn * jn]);
    }
    let mut out = Vec::with_capacity(demos.len());
    for (mm, demo) in demos.demos().iter().enumerate() {
        let info = &model.demos[mm];
        let s = &model.styles[mm];
        let dtm = model.dt * info.duration / model.nominal_duration();
        let c = StepCoeffs::checked(
            model.constants.alpha_z,
            model.constants.beta_z,
            info.tau,
            dtm,
        )?;
        let kd = model.forcing_factors(&info.y0, &info.goal);
        let f_at = |k: usize, d: usize| -> f64 {
            kd[d]
                * (0..jn)
                    .map(|j| s[j] * table[(k * dn + d) * jn + j])
                    .sum::<f64>()
        };
        let mut y = vec![0.0; cn * dn];
        for d in 0..dn {
            let mut e = info.y0[d] - info.goal[d];
            let mut z = 0.0;
            y[d] = info.y0[d];
            for k in 0..cn - 1 {
                let (f0, f1) = (f_at(k, d), f_at(k + 1, d));
                let e1 = c.p00 * e + c.p01 * z + c.a0 * f0 + c.a1 * f1;
                z = c.p10 * e + c.p11 * z + c.b0 * f0 + c.b1 * f1;
                e = e1;
                y[(k + 1) * dn + d] = info.goal[d] + e;
            }
        }
        // compare at the demo's own samples (linear interpolation of the rollout)
        let t0 = demo.times()[0];
        let mut ss = 0.0;
        for ci in 0..demo.samples() {
            let u = ((demo.times()[ci] - t0) / dtm).clamp(0.0, (cn - 1) as f64);
            let k = (u.floor() as usize).min(cn - 2);
            let a = u - k as f64;
            let p = demo.position(ci);
            for d in 0..dn {
                let yr = y[k * dn + d] * (1.0 - a) + y[(k + 1) * dn + d] * a;
                ss += (yr - p[d]).powi(2);
            }
        }
        let rmse = (ss / demo.samples() as f64).sqrt();
        out.push(DemoReport {
            name: demo.name().to_string(),
            style: s.clone(),
            rmse,
            range: demo.range(),
        });
    }
    Ok(out)
}
