//! Learning a rhythmic SDMP from M periodic demonstrations (see [`super`] for the
//! choices): per demo its period, steady cycles and phase ([`super::period`],
//! [`super::fold`]), the forcing targets folded onto the common phase grid, then the
//! discrete path's step (iii) (the SVD styles, [`crate::learn`]'s `svd` and
//! [`crate::learn::rank`]) and step (iv) (its regressors, [`crate::learn::regress`]) on
//! the periodic kernels.
//!
//! **J.** The discrete rule (keep each style that explains at least 1 % of an unseen
//! demonstration's forcing energy, [`crate::learn::rank`]) sees the rows of
//! `F_target^all` whole; on periodic demonstrations the mean cycle holds ~99 % of that
//! energy, and the rule keeps only it (J = 1, measured on the synthetic walks of
//! `tests/rhythmic.rs`: reproductions 3-15 % of a joint's range off). The rhythmic rule
//! applies the same leave-one-out test to the rows' **deviations from their mean**: J is 1
//! (the mean cycle) plus the number of leading variation styles that each explain at least
//! [`MIN_VARIATION_GAIN`] (0.1 %) of an unseen demonstration's deviation. `--styles J`
//! and `--energy E` work as in the discrete case.
//!
//! GPR uses the periodic covariance
//! `k(phi, phi') = exp(-2 sin^2((phi - phi') / 2) / l^2)`, `l = length_factor 2 pi / N`.

use std::f64::consts::TAU;

use faer::Mat;
use serde::Serialize;

use super::fold::{correlation_shift, fold, fundamental_shift, landmark_shift, targets};
use super::period::{cycles, Cycles, Uniform};
use super::{PeriodicKernels, PhaseOrigin, RhythmicDemo, RhythmicModel, RhythmicSpec};
use crate::demo::Demonstrations;
use crate::learn::{regress, DofScaling, StyleCount};
use crate::model::{ModelKind, Regressor, FORMAT_VERSION};
use crate::{Error, Result};

/// The choices of rhythmic learning, with their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct RhythmicConfig {
    /// Kernels N (default 50).
    pub kernels: usize,
    /// Width factor of the kernels (1: neighbours cross at half height; default 0.5, twice
    /// as wide in `h`: on `examples/demos/gait` the reproductions are as close as with
    /// 40 kernels at 1 (0.51 % against 0.52 % of a joint's range), their peak |q̈| 1.01x
    /// the demos' against 1.49x, and the jerk ripple of the demos' own styles 0.01-0.32
    /// against 0.16-1.19: narrow kernels fitted to every sample ripple between them).
    pub width_factor: f64,
    /// Regressor (default GPR).
    pub regressor: Regressor,
    /// J (default: the leave-one-out rule).
    pub styles: StyleCount,
    /// `alpha_z` (default 25).
    pub alpha_z: f64,
    /// `beta_z` (default `alpha_z / 4`).
    pub beta_z: f64,
    /// Phase grid points C (default 200).
    pub phase_points: usize,
    /// Cycles to skip at each demo's start (`None`: detect the transient).
    pub skip_cycles: Option<usize>,
    /// Where phase 0 is.
    pub phase_origin: PhaseOrigin,
    /// LS ridge (relative, default 1e-9).
    pub ridge: f64,
    /// GPR length factor (default 0.5 of the kernel spacing).
    pub gpr_length: f64,
    /// GPR noise ratio (default 1e-4).
    pub gpr_noise: f64,
}

impl Default for RhythmicConfig {
    fn default() -> Self {
        RhythmicConfig {
            kernels: 50,
            width_factor: 0.5,
            regressor: Regressor::Gpr,
            styles: StyleCount::CrossValidated,
            alpha_z: 25.0,
            beta_z: 6.25,
            phase_points: 200,
            skip_cycles: None,
            phase_origin: PhaseOrigin::Correlation,
            ridge: 1e-9,
            gpr_length: 0.5,
            gpr_noise: 1e-4,
        }
    }
}

/// One demonstration's cycles and reconstruction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RhythmicDemoReport {
    /// Name.
    pub name: String,
    /// Period, s.
    pub period: f64,
    /// Phase shift: its phase at its first sample, rad.
    pub phase: f64,
    /// Start transient skipped, s.
    pub skipped: f64,
    /// Whole steady cycles used.
    pub cycles: usize,
    /// RMS position error per DoF over the steady cycles, as a fraction of that DoF's
    /// range (the rollout from its own style, period and phase, on the cycle).
    pub error: Vec<f64>,
    /// Peak |ydd| of the reproduction over the peak of the demo's (Savitzky-Golay) over its steady cycles.
    pub acceleration_ratio: f64,
}

/// What rhythmic learning found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RhythmicReport {
    /// Every singular value.
    pub singular_values: Vec<f64>,
    /// J.
    pub styles: usize,
    /// Why this J.
    pub styles_reason: String,
    /// The nominal demo (0-based).
    pub nominal: usize,
    /// Per demo.
    pub demos: Vec<RhythmicDemoReport>,
}

/// A demo's cycles, folded positions and shift.
struct Folded {
    uniform: Uniform,
    cycles: Cycles,
    delta: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

/// Steps (i) for every demo: periods, steady cycles, the nominal, the phase shifts.
fn align_all(demos: &Demonstrations, cfg: &RhythmicConfig) -> Result<(Vec<Folded>, usize)> {
    let mut out = Vec::with_capacity(demos.len());
    for demo in demos.demos() {
        let uniform = Uniform::of(demo);
        let cycles = cycles(demo, &uniform, cfg.skip_cycles)?;
        out.push(Folded {
            uniform,
            cycles,
            delta: 0.0,
        });
    }
    let mut periods: Vec<f64> = out.iter().map(|f| f.cycles.period).collect();
    let med = median(&mut periods);
    for (f, demo) in out.iter().zip(demos.demos()) {
        let p = f.cycles.period;
        if p > 3.0 * med || p < med / 3.0 {
            return Err(Error::invalid(
                format!("demonstration \"{}\"", demo.name()),
                format!("has period {p:.3} s, more than 3x off the demonstrations' median {med:.3} s (a different motion, or a period found at a harmonic)"),
            ));
        }
    }
    let nominal = out.iter().position(|f| f.cycles.period == med).unwrap_or(0);
    let cn = cfg.phase_points;
    let dn = demos.dofs();
    let local: Vec<Vec<f64>> = out
        .iter()
        .map(|f| fold(&f.uniform, &f.uniform.y, &f.cycles, 0.0, cn))
        .collect();
    match &cfg.phase_origin {
        PhaseOrigin::Correlation => {
            let dn0 = fundamental_shift(&local[nominal], dn);
            out[nominal].delta = dn0;
            let reference = fold(
                &out[nominal].uniform,
                &out[nominal].uniform.y,
                &out[nominal].cycles,
                dn0,
                cn,
            );
            for (m, f) in out.iter_mut().enumerate() {
                if m != nominal {
                    f.delta = correlation_shift(&reference, &local[m], dn);
                }
            }
        }
        PhaseOrigin::Landmark { dof, max } => {
            let d = demos
                .dof_names()
                .iter()
                .position(|n| n == dof)
                .ok_or_else(|| {
                    Error::invalid(
                        "--phase-origin",
                        format!(
                            "DoF \"{dof}\" is not one of the demonstrations' ({})",
                            demos.dof_names().join(", ")
                        ),
                    )
                })?;
            for (f, l) in out.iter_mut().zip(&local) {
                f.delta = landmark_shift(l, dn, d, *max);
            }
        }
    }
    Ok((out, nominal))
}

/// Step (iv) on the periodic kernels: weights N x R for the basis targets (C x R).
fn regress_basis(
    kernels: &PeriodicKernels,
    cfg: &RhythmicConfig,
    cn: usize,
    basis: &Mat<f64>,
) -> Result<Mat<f64>> {
    let n = kernels.len();
    let phis: Vec<f64> = (0..cn).map(|c| TAU * c as f64 / cn as f64).collect();
    let mut phi = Mat::<f64>::zeros(cn, n);
    let mut psi = Mat::<f64>::zeros(cn, n);
    let mut buf = vec![0.0; n];
    for (c, &p) in phis.iter().enumerate() {
        kernels.normalized(p, &mut buf);
        (0..n).for_each(|i| phi[(c, i)] = buf[i]);
        kernels.eval(p, &mut buf);
        (0..n).for_each(|i| psi[(c, i)] = buf[i]);
    }
    match cfg.regressor {
        Regressor::Lwr => Ok(regress::lwr_on(&psi, &vec![1.0; cn], basis)),
        Regressor::Ls => regress::least_squares_on(&phi, basis, cfg.ridge),
        Regressor::Gpr => {
            let l = cfg.gpr_length * TAU / n as f64;
            let inv = 2.0 / (l * l);
            let mean = regress::gp_mean(
                cn,
                |a, b| (-inv * (0.5 * (phis[a] - phis[b])).sin().powi(2)).exp(),
                basis,
                cfg.gpr_noise,
            )?;
            regress::least_squares_on(&phi, &mean, cfg.ridge)
        }
    }
}

fn check(cfg: &RhythmicConfig, demos: &Demonstrations) -> Result<()> {
    if demos.len() < 2 {
        return Err(Error::invalid(
            "demonstrations",
            format!("rhythmic learning needs at least 2, got {}", demos.len()),
        ));
    }
    if cfg.kernels < 2 || cfg.kernels > cfg.phase_points {
        return Err(Error::invalid(
            "--kernels",
            format!(
                "expected 2..={} (the phase grid), got {}",
                cfg.phase_points, cfg.kernels
            ),
        ));
    }
    for (name, v) in [
        ("alpha_z", cfg.alpha_z),
        ("beta_z", cfg.beta_z),
        ("ridge", cfg.ridge),
        ("gpr length", cfg.gpr_length),
        ("gpr noise", cfg.gpr_noise),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be finite and > 0, got {v}"),
            ));
        }
    }
    if let StyleCount::Fixed(j) = cfg.styles {
        if j == 0 || j > demos.len() {
            return Err(Error::invalid(
                "--styles",
                format!("expected 1..={} (the demonstrations), got {j}", demos.len()),
            ));
        }
    }
    Ok(())
}

/// Least fraction of an unseen demonstration's deviation from the mean cycle that a kept
/// style of variation must explain. (At the discrete rule's 1 % the gait set kept 3 and
/// its walks' own joint offsets were left out: reproductions up to 3 % of a joint's range.)
pub const MIN_VARIATION_GAIN: f64 = 0.001;

/// J by the leave-one-out rule on the variation (see the module docs), or as configured.
fn style_count(rows: &[Vec<f64>], count: StyleCount) -> Result<(StyleCount, Option<String>)> {
    if count != StyleCount::CrossValidated {
        return Ok((count, None));
    }
    let m = rows.len();
    let len = rows[0].len();
    let mean: Vec<f64> = (0..len)
        .map(|i| rows.iter().map(|r| r[i]).sum::<f64>() / m as f64)
        .collect();
    let centred: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().zip(&mean).map(|(a, b)| a - b).collect())
        .collect();
    if m < 3 {
        return Ok((
            StyleCount::Fixed(m),
            Some(format!(
                "J = M = {m}: two demonstrations leave no variation to cross-validate"
            )),
        ));
    }
    let e = crate::learn::rank::choose(&centred)?.left_out_error;
    let varying = (1..e.len())
        .take_while(|&j| e[j - 1] - e[j] >= MIN_VARIATION_GAIN)
        .count();
    let j = (1 + varying).min(m);
    let next = e.get(varying + 1).map_or(
        String::from("no further style can be cross-validated"),
        |v| {
            format!(
                "style {} would explain {:.3} %",
                varying + 2,
                100.0 * (e[varying] - v)
            )
        },
    );
    Ok((
        StyleCount::Fixed(j),
        Some(format!(
            "the mean cycle and {varying} styles of variation, each explaining >= {:.1} % of an unseen demonstration's deviation from the mean cycle (leave-one-out); {next}; left-out deviation {:.2} %",
            100.0 * MIN_VARIATION_GAIN,
            100.0 * e[varying]
        )),
    ))
}

/// Learns a rhythmic SDMP (see the module docs).
pub fn learn(
    demos: &Demonstrations,
    cfg: &RhythmicConfig,
) -> Result<(RhythmicModel, RhythmicReport)> {
    check(cfg, demos)?;
    let (dn, cn) = (demos.dofs(), cfg.phase_points);
    let (folded, nominal) = align_all(demos, cfg)?;
    let cycle_stats: Vec<(Vec<f64>, Vec<f64>)> = folded
        .iter()
        .map(|f| {
            let y = fold(&f.uniform, &f.uniform.y, &f.cycles, f.delta, cn);
            let rows = y.chunks_exact(cn);
            let centre = rows
                .clone()
                .map(|r| r.iter().sum::<f64>() / cn as f64)
                .collect();
            let range = rows
                .map(|r| {
                    r.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b))
                        - r.iter().fold(f64::INFINITY, |a, b| a.min(*b))
                })
                .collect();
            (centre, range)
        })
        .collect();
    let anchor: Vec<f64> = (0..dn)
        .map(|d| cycle_stats.iter().map(|s| s.0[d]).sum::<f64>() / demos.len() as f64)
        .collect();
    let mut rows = Vec::with_capacity(demos.len());
    for f in &folded {
        let t = targets(
            &f.uniform,
            f.cycles.period,
            &anchor,
            cfg.alpha_z,
            cfg.beta_z,
        )?;
        rows.push(fold(&f.uniform, &t, &f.cycles, f.delta, cn));
    }
    let (count, reason) = style_count(&rows, cfg.styles)?;
    let mut sb = crate::learn::svd::decompose(&rows, dn, cn, DofScaling::None, count)?;
    if let Some(r) = reason {
        sb.reason = r;
    }
    let kernels = PeriodicKernels::new(cfg.kernels, cfg.width_factor)?;
    let w = regress_basis(&kernels, cfg, cn, &sb.basis)?;
    let (nk, jn) = (kernels.len(), sb.styles);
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
    let info: Vec<RhythmicDemo> = folded
        .iter()
        .zip(demos.demos())
        .zip(cycle_stats)
        .map(|((f, d), (centre, range))| RhythmicDemo {
            name: d.name().to_string(),
            period: f.cycles.period,
            phase: (f.delta - TAU * f.cycles.start / f.cycles.period).rem_euclid(TAU),
            skipped: f.cycles.start,
            cycles: f.cycles.cycles,
            centre,
            range,
            dt: f.uniform.dt,
        })
        .collect();
    let model = RhythmicModel {
        format_version: FORMAT_VERSION,
        kind: ModelKind::Rhythmic,
        dof_names: demos.dof_names().to_vec(),
        alpha_z: cfg.alpha_z,
        beta_z: cfg.beta_z,
        period: folded[nominal].cycles.period,
        anchor,
        kernels,
        weights,
        singular_values: sb.sigma.clone(),
        styles: sb.style_rows,
        demos: info,
        regressor: cfg.regressor,
        dof_scale: sb.dof_scale,
        nominal,
        samples: cn,
        phase_origin: cfg.phase_origin.clone(),
    };
    let reports = reconstruct(&model, demos)?;
    let report = RhythmicReport {
        singular_values: sb.sigma,
        styles: jn,
        styles_reason: sb.reason,
        nominal,
        demos: reports,
    };
    Ok((model, report))
}

/// Each demo's reproduction from its own style, period and phase, on the cycle, against
/// the demo at its own samples over its steady cycles.
pub fn reconstruct(
    model: &RhythmicModel,
    demos: &Demonstrations,
) -> Result<Vec<RhythmicDemoReport>> {
    let dn = model.dofs();
    let mut out = Vec::with_capacity(demos.len());
    for (k, demo) in demos.demos().iter().enumerate() {
        let info = &model.demos[k];
        let spec = RhythmicSpec::for_demo(model, k)?;
        let r = super::rollout(model, &spec)?;
        let traj = &r.trajectory;
        let t0 = demo.times()[0] + info.skipped;
        let t1 = t0 + info.cycles as f64 * info.period;
        let mut ss = vec![0.0; dn];
        let mut count = 0usize;
        let last = traj.len() - 1;
        let mut peak_demo = 0.0f64;
        for (c, &t) in demo.times().iter().enumerate() {
            if t < t0 - 1e-9 || t > t1 + 1e-9 {
                continue;
            }
            let u = ((t - t0) / spec.dt).clamp(0.0, last as f64);
            let i = (u.floor() as usize).min(last.saturating_sub(1));
            let b = u - i as f64;
            for (d, s) in ss.iter_mut().enumerate() {
                let y = traj.positions[i * dn + d] * (1.0 - b)
                    + traj.positions[(i + 1).min(last) * dn + d] * b;
                *s += (y - demo.position(c)[d]).powi(2);
            }
            count += 1;
        }
        let uniform = Uniform::of(demo);
        let w = crate::smoothness::sg_window(uniform.dt).min(if uniform.len() % 2 == 1 {
            uniform.len()
        } else {
            uniform.len() - 1
        });
        for d in 0..dn {
            let a = crate::smoothness::savitzky_golay(
                &uniform.dof(d),
                w,
                crate::smoothness::SG_ORDER,
                2,
                uniform.dt,
            )?;
            for (i, v) in a.iter().enumerate() {
                let t = i as f64 * uniform.dt;
                if t >= info.skipped && t <= info.skipped + info.cycles as f64 * info.period {
                    peak_demo = peak_demo.max(v.abs());
                }
            }
        }
        let peak = traj
            .accelerations
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        out.push(RhythmicDemoReport {
            name: info.name.clone(),
            period: info.period,
            phase: info.phase,
            skipped: info.skipped,
            cycles: info.cycles,
            error: ss
                .iter()
                .zip(&info.range)
                .map(|(s, r)| (s / count.max(1) as f64).sqrt() / r.max(1e-12))
                .collect(),
            acceleration_ratio: peak / peak_demo.max(1e-12),
        });
    }
    Ok(out)
}
