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
//!   `S = U[:, ..J]`, the basis targets `(Sigma V^T)[..J, :]`; J by the leave-one-out
//!   rule of [`rank`] (default), fixed, or by energy ([`StyleCount`]).
//! * **(iv) Regression** of each basis target on the phases, see [`regress`]: LWR, LS or
//!   GPR (default GPR, the paper's choice), all ending in kernel weights.
//! * **Kernels**: see [`crate::dmp`]; default N = 50 spread over the nominal duration.
//! * The options and their defaults: [`LearnConfig`] (`config` module); the options as a
//!   user gives them (the CLI's flags, Python's keyword arguments), checked once with the
//!   messages both front ends print: [`LearnSettings`] (`settings` module).
//! * **Style inference** ([`infer_style`], `infer` module): least-squares projection of
//!   a new demonstration's targets onto the model's basis forcings.
//!
//! [`learn`] also reports how well the model reproduces every demonstration
//! ([`reconstruct`]): each demo is rolled out from its own style, start, goal and tau.

mod config;
mod infer;
pub mod rank;
pub mod regress;
mod settings;
mod spline;
pub(crate) mod svd;
mod targets;

/// The demonstrations learning reads; they live below `io`, in [`crate::demo`].
pub use crate::demo::{Demonstration, Demonstrations, MIN_SAMPLES};
/// The regressor of step (iv); it lives with the [`Model`] that records it.
pub use crate::model::Regressor;
pub use config::{
    DofScaling, FormRule, KernelConfig, LearnConfig, LearnOptions, Nominal, StyleCount, TauRule,
    DEFAULT_GATE, DEFAULT_SMOOTH_COUNT, MAX_GPR_SAMPLES, REST_FRACTION, SMOOTH_JERK_RIPPLE,
};
pub use infer::infer_style;
pub(crate) use infer::project_style;
pub use settings::{form_from_name, regressor_from_name, style_count, LearnSettings, MAX_KERNELS};

use crate::dmp::{DmpConstants, DmpForm, ForcingScale, Kernels, StartTerm};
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
    /// RMS over the demo's samples of the joint-velocity error norm, position units / s
    /// (against the demo's Savitzky-Golay velocity).
    pub velocity_rmse: f64,
    /// RMS over the demo's samples of the joint-acceleration error norm, units / s^2.
    pub acceleration_rmse: f64,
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
    /// Why this J (the rule and its numbers, one line).
    pub styles_reason: String,
    /// The DMP form learned.
    pub form: crate::dmp::DmpForm,
    /// Why this form (one line).
    pub form_reason: String,
    /// Why this many kernels and whether the onset is gated (one line; the smoothness
    /// rule, see [`KernelConfig`]).
    pub kernels_reason: String,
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
    let nominal = nominal_index(demos, opts.nominal);
    let nd = &demos.demos()[nominal];
    let tn = nd.duration();
    // the learning grid: the nominal demo's samples, at most [`targets::MAX_GRID`]
    let cn = nd.samples().min(targets::MAX_GRID);
    let tau = match opts.tau_rule {
        TauRule::Fixed => cfg.constants.tau,
        TauRule::PhaseAtEnd(xe) => cfg.constants.alpha_x * tn / (1.0 / xe).ln(),
    };
    // refused before any heavy pass
    if cfg.regressor == Regressor::Gpr && cn > MAX_GPR_SAMPLES {
        return Err(Error::invalid(
            "--regressor gpr",
            format!("the nominal demonstration has {cn} samples; GPR factors a C x C matrix and handles at most {MAX_GPR_SAMPLES} (use --regressor ls)"),
        ));
    }
    let dt = tn / (cn - 1) as f64;
    let aligned: Vec<Vec<f64>> = demos.demos().iter().map(|d| align(d, cn)).collect();
    let start_fraction = start_fraction(&aligned, dn, dt);
    let (form, form_reason) = choose_form(opts.form, start_fraction);
    // The smooth start weight serves demos that start at rest (their start jerk is ~0);
    // demos that start moving keep Hoffmann's `w = x` (their fit is closer with it: the
    // strikes cut to start moving, worst RMSE 0.037 rad against 0.044 with the smooth one).
    let start = if start_fraction <= REST_FRACTION {
        cfg.constants.start
    } else {
        StartTerm::Linear
    };
    let constants = DmpConstants {
        tau,
        form,
        start,
        ..cfg.constants
    };
    constants.validate()?;
    let (count, mut kernels_reason) = cfg
        .kernels
        .count_for(median_jerk_ripple(&aligned, dn, dt), cn);
    let kernels = Kernels::new(count, constants.alpha_x, tau, tn, cfg.kernels.width_factor)?;
    let kernels = if cfg.kernels.gate > 0.0
        && form == DmpForm::Acceleration
        && start_fraction <= REST_FRACTION
    {
        kernels_reason += &format!(
            "; the demos start at rest: onset gated over {} of the duration",
            cfg.kernels.gate
        );
        kernels.with_gate(constants.alpha_x * cfg.kernels.gate * tn / tau)?
    } else {
        kernels
    };
    let x: Vec<f64> = (0..cn)
        .map(|c| constants.phase(c as f64 * dt, tau))
        .collect();

    refuse_degenerate(demos)?;

    // (i) + (ii)
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(m);
    for (demo, y) in demos.demos().iter().zip(&aligned) {
        let mut f = targets(y, dn, dt, &constants, tau);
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
    refuse_identical(&rows)?;

    // (iii)
    let StyleBasis {
        sigma,
        styles: jn,
        energy,
        reason,
        style_rows: styles,
        basis,
        dof_scale,
    } = svd::decompose(&rows, dn, cn, opts.dof_scaling, cfg.styles)?;

    // (iv)
    let w = match cfg.regressor {
        Regressor::Lwr => regress::lwr(&kernels, &x, &basis),
        Regressor::Ls => regress::least_squares(&kernels, &x, &basis, opts.ridge)?,
        Regressor::Gpr => {
            let u: Vec<f64> = (0..cn).map(|c| c as f64 * dt).collect();
            // in spacings of the configured N: the smoothness rule keeps the length in time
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

    let moving = form == DmpForm::Acceleration && start_fraction > REST_FRACTION;
    let (v0, start_velocity) = start_velocities(demos, &aligned, moving, dn, dt, tn);
    let demo_info: Vec<DemoInfo> = demos
        .demos()
        .iter()
        .zip(v0)
        .map(|(d, v0)| DemoInfo {
            name: d.name().to_string(),
            y0: d.y0().to_vec(),
            goal: d.goal().to_vec(),
            duration: d.duration(),
            tau: tau * d.duration() / tn,
            samples: d.samples(),
            v0,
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
        start_velocity,
    };

    let reports = reconstruct(&model, demos)?;
    let report = LearnReport {
        singular_values: sigma,
        styles: jn,
        energy,
        styles_reason: reason,
        form: model.constants.form,
        form_reason,
        kernels_reason,
        nominal,
        tau,
        demos: reports,
    };
    Ok((model, report))
}

/// The nominal demonstration's index: the given one, or the median duration's.
fn nominal_index(demos: &Demonstrations, nominal: Nominal) -> usize {
    match nominal {
        Nominal::Index(k) => k,
        Nominal::MedianDuration => {
            let m = demos.len();
            let mut idx: Vec<usize> = (0..m).collect();
            idx.sort_by(|a, b| {
                demos.demos()[*a]
                    .duration()
                    .total_cmp(&demos.demos()[*b].duration())
            });
            idx[(m - 1) / 2]
        }
    }
}

/// The start velocities the targets assume (`z(0) = tau dy/dt(0)`), per demo in its own
/// time, and their mean; none (at rest) unless `moving` (the acceleration form, and demos
/// that do not all start at rest).
fn start_velocities(
    demos: &Demonstrations,
    aligned: &[Vec<f64>],
    moving: bool,
    dn: usize,
    dt: f64,
    tn: f64,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let m = demos.len();
    if !moving {
        return (vec![Vec::new(); m], Vec::new());
    }
    let v0: Vec<Vec<f64>> = demos
        .demos()
        .iter()
        .zip(aligned)
        .map(|(d, y)| {
            targets::start_velocity(y, dn, dt)
                .iter()
                .map(|v| v * tn / d.duration())
                .collect()
        })
        .collect();
    let mean = (0..dn)
        .map(|i| v0.iter().map(|v| v[i]).sum::<f64>() / m as f64)
        .collect();
    (v0, mean)
}

/// Rolls every demo out from its own style, start, goal and tau (the f64 reference,
/// [`crate::rollout::rollout`]) and compares it with the demo at the demo's own sample
/// times (linear interpolation of the rollout). The demo's velocities and accelerations
/// are Savitzky-Golay estimates ([`crate::smoothness`]) at its mean sample interval; a
/// demo of more than [`targets::MAX_GRID`] samples is first resampled onto a
/// uniform grid of that many.
pub fn reconstruct(model: &Model, demos: &Demonstrations) -> Result<Vec<DemoReport>> {
    let dn = model.dofs();
    let mut out = Vec::with_capacity(demos.len());
    for (mm, demo) in demos.demos().iter().enumerate() {
        let demo = &*targets::bounded(demo, targets::MAX_GRID)?;
        let spec = crate::rollout::RolloutSpec::for_demo(model, mm)?;
        let traj = crate::rollout::rollout(model, &spec)?;
        let n = demo.samples();
        let dt_demo = demo.duration() / (n - 1) as f64;
        let w = crate::smoothness::sg_window(dt_demo);
        let w = w.min(if n % 2 == 1 { n } else { n - 1 });
        let (mut vel, mut acc) = (vec![0.0; n * dn], vec![0.0; n * dn]);
        for d in 0..dn {
            let q: Vec<f64> = (0..n).map(|c| demo.position(c)[d]).collect();
            let v = crate::smoothness::savitzky_golay(&q, w, 3, 1, dt_demo)?;
            let a = crate::smoothness::savitzky_golay(&q, w, 3, 2, dt_demo)?;
            for c in 0..n {
                vel[c * dn + d] = v[c];
                acc[c * dn + d] = a[c];
            }
        }
        let last = traj.t.len() - 1;
        let t0 = demo.times()[0];
        let (mut sp, mut sv, mut sa) = (0.0, 0.0, 0.0);
        for c in 0..n {
            let u = ((demo.times()[c] - t0) / spec.dt).clamp(0.0, last as f64);
            let k = (u.floor() as usize).min(last.saturating_sub(1));
            let b = u - k as f64;
            let at =
                |v: &[f64], d: usize| v[k * dn + d] * (1.0 - b) + v[(k + 1).min(last) * dn + d] * b;
            for d in 0..dn {
                sp += (at(&traj.positions, d) - demo.position(c)[d]).powi(2);
                sv += (at(&traj.velocities, d) - vel[c * dn + d]).powi(2);
                sa += (at(&traj.accelerations, d) - acc[c * dn + d]).powi(2);
            }
        }
        let nf = n as f64;
        out.push(DemoReport {
            name: demo.name().to_string(),
            style: model.styles[mm].clone(),
            rmse: (sp / nf).sqrt(),
            velocity_rmse: (sv / nf).sqrt(),
            acceleration_rmse: (sa / nf).sqrt(),
            range: demo.range(),
        });
    }
    Ok(out)
}

/// The largest start speed of the aligned demos as a fraction of their peak speed
/// (Savitzky-Golay estimates of the joint-speed norm).
fn start_fraction(aligned: &[Vec<f64>], dn: usize, dt: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for y in aligned {
        let cn = y.len() / dn;
        let w = targets::derivative_window(dt, cn);
        let mut v = vec![0.0; cn];
        for d in 0..dn {
            let q: Vec<f64> = (0..cn).map(|c| y[c * dn + d]).collect();
            let vd = crate::smoothness::savitzky_golay(&q, w, 3, 1, dt)
                .unwrap_or_else(|_| vec![0.0; cn]);
            for (a, b) in v.iter_mut().zip(&vd) {
                *a += b * b;
            }
        }
        let peak = v.iter().fold(0.0f64, |m, x| m.max(*x)).sqrt();
        if peak > 0.0 {
            worst = worst.max(v[0].sqrt() / peak);
        }
    }
    worst
}

/// The median jerk ripple ([`crate::smoothness::jerk_figures`]) of the aligned demos
/// (uniform at `dt`), `None` when they are too short to measure.
fn median_jerk_ripple(aligned: &[Vec<f64>], dn: usize, dt: f64) -> Option<f64> {
    let mut r = aligned
        .iter()
        .map(|y| crate::smoothness::jerk_figures(y, dn, dt).map(|f| f.ripple))
        .collect::<Result<Vec<f64>>>()
        .ok()?;
    r.sort_by(f64::total_cmp);
    r.get(r.len().checked_sub(1)? / 2).copied()
}

/// The form to learn under `rule`, with the reason (see [`FormRule::Auto`]); `worst` is
/// the demos' [`start_fraction`].
fn choose_form(rule: FormRule, worst: f64) -> (DmpForm, String) {
    if let FormRule::Fixed(f) = rule {
        return (f, format!("{f} form, as asked"));
    }
    if worst <= REST_FRACTION {
        (
            DmpForm::Acceleration,
            format!(
                "acceleration form: every demonstration starts at rest (start speed <= {:.1} % of its peak)",
                100.0 * worst
            ),
        )
    } else {
        (
            DmpForm::Acceleration,
            format!(
                "acceleration form: a demonstration starts moving ({:.1} % of its peak speed); \
                 rollouts start from the demonstrations' mean start velocity, z(0) = tau dy/dt(0)",
                100.0 * worst
            ),
        )
    }
}

/// Relative floor below which a demonstration counts as motionless: its largest joint
/// range over `1 + ` its largest absolute position.
pub const MOTION_FLOOR: f64 = 1e-9;

/// Relative floor on the variation between demonstrations: the forcing energy about the
/// demos' mean over the total forcing energy.
pub const VARIATION_FLOOR: f64 = 1e-12;

/// Refuses motionless demonstrations: styles learned from them would be noise.
fn refuse_degenerate(demos: &Demonstrations) -> Result<()> {
    for d in demos.demos() {
        let scale = 1.0 + d.positions().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if d.range() <= MOTION_FLOOR * scale {
            return Err(Error::invalid(
                format!("demonstration \"{}\"", d.name()),
                format!(
                    "does not move (largest joint range {:.1e}, below {MOTION_FLOOR:.0e} of its scale); \
                     every demonstration must show the motion",
                    d.range()
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses demonstrations that are all the same motion: there is no style to learn, and
/// the search box would collapse to a point.
fn refuse_identical(rows: &[Vec<f64>]) -> Result<()> {
    let m = rows.len() as f64;
    let len = rows[0].len();
    let mean: Vec<f64> = (0..len)
        .map(|i| rows.iter().map(|r| r[i]).sum::<f64>() / m)
        .collect();
    let total: f64 = rows.iter().flatten().map(|v| v * v).sum();
    let about: f64 = rows
        .iter()
        .map(|r| {
            r.iter()
                .zip(&mean)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        })
        .sum();
    if total > 0.0 && about <= VARIATION_FLOOR * total {
        return Err(Error::invalid(
            "demonstrations",
            format!(
                "are the same motion (their forcing differs by {:.1e} of its energy, below {VARIATION_FLOOR:.0e}); \
                 styles need demonstrations that differ",
                about / total
            ),
        ));
    }
    Ok(())
}
