//! Learning an SDMP from M demonstrations: the paper's steps (i)-(iv), and style inference.
//!
//! * **(i) Alignment.** A nominal demonstration n is chosen (default: the one of median
//!   duration, [`Nominal::MedianDuration`]; option [`Nominal::Index`]). Every demonstration
//!   m is time-scaled by `T_n / T_m` and resampled (linear interpolation) onto the nominal
//!   uniform grid `t_c = c dt`, `dt = T_n / (C_n - 1)`, `c = 0..C_n-1`.
//! * **tau** of the nominal demo: default [`TauRule::PhaseAtEnd`]`(0.05)`,
//!   `tau = alpha_x T_n / ln(1 / 0.05)`, so that `x(T_n) = 0.05` (the rule of the paper,
//!   Sec. II.D, "x less than 0.05 when the output was terminated"); option
//!   [`TauRule::Fixed`] takes `constants.tau`. Demonstration m then has `tau_m = tau T_m / T_n`.
//! * **(ii) Targets.** `f_target(t_c) = tau dy/dt(t_c) - z_demo(t_c)` per DoF, where the
//!   derivative is estimated by central differences (second-order one-sided at both
//!   ends) and `z_demo` integrates eq (6) with `y = y_demo` from **`z_demo(0) = 0`**
//!   (matching the rollout's initial state), exactly for piecewise-linear `y_demo`
//!   (first-order hold). The goal of each demo is its last sample, y0 its first.
//!   With [`ForcingScale::GoalOffset`] (option) targets are divided by `g_d - y0_d`.
//! * **(iii) SVD.** Row m of `F_target^all` (M x D*C) concatenates the targets of all DoFs
//!   of demo m; optionally each DoF is divided by the RMS of its targets first
//!   ([`DofScaling::Rms`]; default [`DofScaling::None`], the paper's form), the scale is
//!   multiplied back into the basis. `F = U Sigma V^T` (faer thin SVD); `S = U[:, ..J]`
//!   (the styles), `F_basis = (Sigma V^T)[..J, :]`, each basis row split back into per-DoF
//!   basis targets. **Sign convention:** each pair (u_j, v_j) is flipped so that the sum of
//!   u_j (the demos' j-th style values) is >= 0. J is [`StyleCount::Fixed`] or the smallest J
//!   whose singular values hold a fraction E of `sum sigma^2` ([`StyleCount::Energy`],
//!   default E = 0.99).
//! * **(iv) Regression** of each basis target on the phases, see [`regress`]: LWR, LS or
//!   GPR (default GPR, the paper's choice), all ending in kernel weights.
//! * **Kernels**: see [`crate::dmp`]; default N = 50 spread over the nominal duration.
//! * **Style inference** ([`infer_style`]): the new demonstration is aligned to the
//!   nominal grid and its targets computed the same way; the style is the least-squares
//!   projection `s = argmin || f - sum_j s_j B_j ||` onto the model's basis forcings
//!   `B_dj(x_c)` (the learned runtime form), with the same DoF weighting as the SVD.

mod demos;
pub mod regress;

pub use demos::{Demonstration, Demonstrations, MIN_SAMPLES};

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::dmp::{DmpConstants, ForcingScale, Kernels, StepCoeffs};
use crate::model::{DemoInfo, Model, FORMAT_VERSION};
use crate::{Error, Result};

/// Largest nominal sample count GPR accepts (it factors a C x C matrix).
pub const MAX_GPR_SAMPLES: usize = 5000;

/// The regressor of step (iv).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regressor {
    /// Locally weighted regression.
    Lwr,
    /// Regularised least squares on the normalised kernel features.
    Ls,
    /// Gaussian-process regression projected on the kernel form (default; the paper's choice).
    #[default]
    Gpr,
}

impl std::fmt::Display for Regressor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Regressor::Lwr => "lwr",
            Regressor::Ls => "ls",
            Regressor::Gpr => "gpr",
        })
    }
}

/// How many styles J to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StyleCount {
    /// Exactly J (1 <= J <= M).
    Fixed(usize),
    /// The smallest J whose singular values hold this fraction (0, 1] of the energy `sum sigma^2`.
    Energy(f64),
}

impl Default for StyleCount {
    /// `Energy(0.99)`.
    fn default() -> Self {
        StyleCount::Energy(0.99)
    }
}

/// The kernels to learn on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelConfig {
    /// N (>= 2). Default 50.
    pub count: usize,
    /// Width factor (1: neighbours cross at half height). Default 1.
    pub width_factor: f64,
}

impl Default for KernelConfig {
    fn default() -> Self {
        KernelConfig {
            count: 50,
            width_factor: 1.0,
        }
    }
}

/// How the nominal tau is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TauRule {
    /// Use `constants.tau`.
    Fixed,
    /// Choose tau so that the phase at the end of the nominal demo is this value (0 < x < 1).
    PhaseAtEnd(f64),
}

/// Which demonstration is the nominal one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Nominal {
    /// The demonstration of median duration (lower median for even M). Default.
    MedianDuration,
    /// This demonstration (0-based).
    Index(usize),
}

/// Per-DoF scaling of the targets before the SVD.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DofScaling {
    /// None (the paper). Default.
    #[default]
    None,
    /// Divide each DoF's targets by their RMS over all demos.
    Rms,
}

/// Knobs the paper leaves open (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnOptions {
    /// How tau is chosen. Default `PhaseAtEnd(0.05)`.
    pub tau_rule: TauRule,
    /// The nominal demonstration. Default median duration.
    pub nominal: Nominal,
    /// DoF scaling before the SVD. Default none.
    pub dof_scaling: DofScaling,
    /// `k_d` of eq (9). Default unit (the paper).
    pub forcing_scale: ForcingScale,
    /// Relative ridge of the LS fit (also used by GPR's projection). Default 1e-9.
    pub ridge: f64,
    /// GPR length scale in units of the kernel spacing in time. Default 0.5.
    pub gpr_length: f64,
    /// GPR noise variance relative to the unit signal variance. Default 1e-4.
    pub gpr_noise: f64,
}

impl Default for LearnOptions {
    fn default() -> Self {
        LearnOptions {
            tau_rule: TauRule::PhaseAtEnd(0.05),
            nominal: Nominal::MedianDuration,
            dof_scaling: DofScaling::None,
            forcing_scale: ForcingScale::Unit,
            ridge: 1e-9,
            gpr_length: 0.5,
            gpr_noise: 1e-4,
        }
    }
}

/// Everything `learn` needs besides the demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LearnConfig {
    /// How many styles.
    pub styles: StyleCount,
    /// The kernels.
    pub kernels: KernelConfig,
    /// The regressor.
    pub regressor: Regressor,
    /// DMP constants (`tau` used only with [`TauRule::Fixed`]).
    pub constants: DmpConstants,
    /// The open choices.
    pub options: LearnOptions,
}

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

impl LearnConfig {
    fn validate(&self, m: usize) -> Result<()> {
        self.constants
            .validate()
            .or_else(|e| match (self.options.tau_rule, &e) {
                (TauRule::PhaseAtEnd(_), Error::Invalid { what, .. }) if what == "tau" => Ok(()),
                _ => Err(e),
            })?;
        match self.styles {
            StyleCount::Fixed(j) if j == 0 || j > m => {
                return Err(Error::invalid(
                    "--styles",
                    format!("J = {j} must be between 1 and the number of demonstrations M = {m}"),
                ))
            }
            StyleCount::Energy(e) if !(e > 0.0 && e <= 1.0) => {
                return Err(Error::invalid(
                    "--energy",
                    format!("E = {e} must be in (0, 1]"),
                ))
            }
            _ => {}
        }
        if self.kernels.count < 2 {
            return Err(Error::invalid(
                "--kernels",
                format!("N = {} must be at least 2", self.kernels.count),
            ));
        }
        if let TauRule::PhaseAtEnd(x) = self.options.tau_rule {
            if !(x > 0.0 && x < 1.0) {
                return Err(Error::invalid(
                    "tau rule",
                    format!("phase at end {x} must be in (0, 1)"),
                ));
            }
        }
        let o = &self.options;
        for (name, v) in [
            ("ridge", o.ridge),
            ("gpr length", o.gpr_length),
            ("gpr noise", o.gpr_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        if o.gpr_length <= 0.0 || o.gpr_noise <= 0.0 {
            return Err(Error::invalid("gpr", "length and noise must be > 0"));
        }
        if let Nominal::Index(k) = o.nominal {
            if k >= m {
                return Err(Error::invalid(
                    "nominal",
                    format!("index {k} out of range (M = {m})"),
                ));
            }
        }
        Ok(())
    }
}

/// Resamples `demo`, time-scaled onto `[0, T_m]` mapped to `c = 0..cn-1`, into `[c][d]`.
fn align(demo: &Demonstration, cn: usize) -> Vec<f64> {
    let d = demo.dofs();
    let t0 = demo.times()[0];
    let tm = demo.duration();
    let mut out = vec![0.0; cn * d];
    for c in 0..cn {
        let t = if c + 1 == cn {
            demo.times()[demo.samples() - 1]
        } else {
            t0 + tm * c as f64 / (cn - 1) as f64
        };
        demo.interpolate(t, &mut out[c * d..(c + 1) * d]);
    }
    out
}

/// Forcing targets `[d][c]` of an aligned demo `y[c][d]` on the grid `dt` with `tau`.
fn targets(y: &[f64], dn: usize, dt: f64, k: &DmpConstants, tau: f64) -> Vec<f64> {
    let cn = y.len() / dn;
    let (az, bz) = (k.alpha_z, k.beta_z);
    // exact FOH integration of dz/dt = -a z + a bz (g - y)
    let a = az / tau;
    let ah = a * dt;
    let phi = (-ah).exp();
    let (g0, g1) = if ah < 1e-4 {
        (
            dt * (1.0 - ah / 2.0 + ah * ah / 6.0),
            dt * (0.5 - ah / 6.0 + ah * ah / 24.0),
        )
    } else {
        let g0 = (1.0 - phi) / a;
        let i1 = dt * (1.0 - phi) / a - (1.0 - phi * (1.0 + ah)) / (a * a);
        (g0, i1 / dt)
    };
    let mut out = vec![0.0; dn * cn];
    for d in 0..dn {
        let yd = |c: usize| y[c * dn + d];
        let g = yd(cn - 1);
        let u = |c: usize| a * bz * (g - yd(c));
        let mut z = 0.0;
        for c in 0..cn {
            let ydot = if c == 0 {
                (-3.0 * yd(0) + 4.0 * yd(1) - yd(2)) / (2.0 * dt)
            } else if c + 1 == cn {
                (3.0 * yd(c) - 4.0 * yd(c - 1) + yd(c - 2)) / (2.0 * dt)
            } else {
                (yd(c + 1) - yd(c - 1)) / (2.0 * dt)
            };
            out[d * cn + c] = tau * ydot - z;
            if c + 1 < cn {
                z = phi * z + (g0 - g1) * u(c) + g1 * u(c + 1);
            }
        }
    }
    out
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
    let dof_scale: Vec<f64> = match opts.dof_scaling {
        DofScaling::None => vec![1.0; dn],
        DofScaling::Rms => (0..dn)
            .map(|d| {
                let ss: f64 = rows
                    .iter()
                    .map(|r| r[d * cn..(d + 1) * cn].iter().map(|v| v * v).sum::<f64>())
                    .sum();
                let rms = (ss / (m * cn) as f64).sqrt();
                if rms > 0.0 && rms.is_finite() {
                    rms
                } else {
                    1.0
                }
            })
            .collect(),
    };

    // (iii) SVD of F^T (D*C x M, tall): F^T = A = Ua Sa Va^T, so U_F = Va, V_F = Ua.
    let cols = dn * cn;
    let ft = Mat::<f64>::from_fn(cols, m, |r, mm| rows[mm][r] / dof_scale[r / cn]);
    let svd = ft.thin_svd().map_err(|e| Error::Numerical {
        what: "SVD of F_target".into(),
        message: format!("{e:?}"),
    })?;
    let sigma: Vec<f64> = (0..m.min(cols)).map(|i| svd.S()[i]).collect();
    let total: f64 = sigma.iter().map(|s| s * s).sum();
    if !(total.is_finite()) {
        return Err(Error::Numerical {
            what: "SVD of F_target".into(),
            message: "non-finite singular values".into(),
        });
    }
    let jn = match cfg.styles {
        StyleCount::Fixed(j) => j.min(sigma.len()),
        StyleCount::Energy(e) => {
            let mut acc = 0.0;
            let mut j = sigma.len();
            for (i, s) in sigma.iter().enumerate() {
                acc += s * s;
                if acc >= e * total * (1.0 - 1e-12) {
                    j = i + 1;
                    break;
                }
            }
            j
        }
    };
    let energy = if total > 0.0 {
        sigma[..jn].iter().map(|s| s * s).sum::<f64>() / total
    } else {
        1.0
    };
    let (ua, va) = (svd.U(), svd.V());
    let mut styles = vec![vec![0.0; jn]; m];
    // basis targets, C x (D*J) column (d*J + j)
    let mut basis = Mat::<f64>::zeros(cn, dn * jn);
    for j in 0..jn {
        let sum: f64 = (0..m).map(|mm| va[(mm, j)]).sum();
        let sign = if sum < 0.0 { -1.0 } else { 1.0 };
        for (mm, row) in styles.iter_mut().enumerate() {
            row[j] = sign * va[(mm, j)];
        }
        for d in 0..dn {
            for c in 0..cn {
                basis[(c, d * jn + j)] = sign * sigma[j] * ua[(d * cn + c, j)] * dof_scale[d];
            }
        }
    }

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

/// Infers the style of a new demonstration under `model` (least-squares projection onto
/// the model's basis forcings; see the module docs).
pub fn infer_style(model: &Model, demo: &Demonstration) -> Result<Vec<f64>> {
    let (dn, jn, cn) = (model.dofs(), model.n_styles(), model.samples);
    if demo.dofs() != dn {
        return Err(Error::Dimension {
            what: format!("DoFs of demonstration \"{}\"", demo.name()),
            expected: dn,
            got: demo.dofs(),
        });
    }
    let y = align(demo, cn);
    let mut f = targets(&y, dn, model.dt, &model.constants, model.constants.tau);
    if model.forcing_scale == ForcingScale::GoalOffset {
        for d in 0..dn {
            let k = demo.goal()[d] - demo.y0()[d];
            if k == 0.0 {
                return Err(Error::invalid(
                    "demonstration",
                    format!(
                        "g - y0 = 0 for DoF {} under the goal_offset forcing scale",
                        d + 1
                    ),
                ));
            }
            f[d * cn..(d + 1) * cn].iter_mut().for_each(|v| *v /= k);
        }
    }
    let mut a = Mat::<f64>::zeros(jn, jn);
    let mut b = Mat::<f64>::zeros(jn, 1);
    let mut row = vec![0.0; dn * jn];
    for c in 0..cn {
        let x = model
            .constants
            .phase(c as f64 * model.dt, model.constants.tau);
        model.basis_forcing(x, &mut row);
        for d in 0..dn {
            let w = 1.0 / (model.dof_scale[d] * model.dof_scale[d]);
            for j in 0..jn {
                let bj = row[d * jn + j];
                b[(j, 0)] += w * bj * f[d * cn + c];
                for l in 0..jn {
                    a[(j, l)] += w * bj * row[d * jn + l];
                }
            }
        }
    }
    let trace: f64 = (0..jn).map(|j| a[(j, j)]).sum();
    for j in 0..jn {
        a[(j, j)] += 1e-12 * trace / jn as f64;
    }
    let llt = a.llt(faer::Side::Lower).map_err(|e| Error::Numerical {
        what: "style inference".into(),
        message: format!("normal equations are singular ({e:?})"),
    })?;
    let s = faer::linalg::solvers::Solve::solve(&llt, &b);
    let style: Vec<f64> = (0..jn).map(|j| s[(j, 0)]).collect();
    if style.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            what: "style inference".into(),
            message: "non-finite style".into(),
        });
    }
    Ok(style)
}
