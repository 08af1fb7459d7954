//! The paper's equations (6)-(10): canonical system, kernels, forcing term, and the
//! exact integrator coefficients.
//!
//! Per DoF d (all DoFs share one canonical system and one style vector s in R^J):
//!
//! ```text
//! tau dz/dt = alpha_z (beta_z (g - y) - z)                                  (6)
//! tau dy/dt = z + f~(x; s)                                                  (7)  (f enters dy/dt, footnote 1)
//! tau dx/dt = -alpha_x x,   x(0) = 1                                        (8)
//! f~_d(x; s) = k_d x sum_j s_j (sum_i psi_i(x) w_dji) / (sum_i psi_i(x))    (9)
//! psi_i(x) = exp(-h_i (x - c_i)^2)                                          (10)
//! ```
//!
//! **Two forms** ([`DmpForm`]). The paper's (eq 7, [`DmpForm::Paper`]) lets the forcing
//! enter `dy/dt`, so any ripple of f passes straight into the velocity and twice
//! amplified into the acceleration, and the start velocity is `f(1)/tau`. The default,
//! [`DmpForm::Acceleration`], is the acceleration form of Ijspeert et al. (2013) with the
//! start term of Hoffmann et al. (2009):
//!
//! ```text
//! tau dz/dt = alpha_z (beta_z (g - y) - z) - alpha_z beta_z (g - y0) w(x) + f~(x; s)
//! tau dy/dt = z
//! w(x) = x                   (StartTerm::Linear, the default; StartTerm::Smooth: x (1 - ln x))
//! ```
//!
//! The forcing now enters `dz/dt`: the velocity is its integral, and the motion starts with
//! the velocity it is given, `z(0) = tau dy/dt(0)` (a robot replanning from a moving
//! state; zero from rest, [`crate::rollout::start_z`]), and the start term cancels the spring's pull
//! `alpha_z beta_z (g - y0)` at `x = 1` (`w(1) = 1`), so no motion starts with an
//! acceleration kick that depends on where it starts. Hoffmann's weight `w = x` still
//! leaves a jerk step at t = 0: from rest
//! `tau^3 d3y/dt3(0) = alpha_z beta_z alpha_x (g - y0) + tau df/dt(0)`, the start term's own slope (about 1270 rad/s^3 on the swing set). The
//! smooth weight has `dw/dx = -ln x = 0` at `x = 1`, so that step is gone; it still
//! decays to 0 (`x (1 - ln x) = x (1 + alpha_x t / tau)`), and the learned forcing takes up
//! the difference (the targets use the same `w`). [`StartTerm`] picks the weight (default
//! the linear one).
//!
//! Both forms are linear in `(e, z)` and in f, so the engines run them with the same step arithmetic: only the input vector `b` of the FOH
//! discretisation differs, and the start term is an extra input `o_d w(x_k)`,
//! `o_d = alpha_z beta_z (y0_d - g_d)` (zero in the paper form), added to the forcing.
//! Styles, kernels, eqs (8)-(10) and the learning steps (i)-(iv) are the paper's in both.
//!
//! `k_d = 1` is the paper's form ([`ForcingScale::Unit`], the default);
//! [`ForcingScale::GoalOffset`] uses `k_d = g_d - y0_d` (the classic DMP scaling), an option.
//!
//! # Choices the paper leaves open (defaults and options)
//!
//! * **Kernels**: one set of N kernels shared by every (d, j) (the paper allows per-j
//!   kernels). Centres are spaced evenly in *time* over the nominal duration T:
//!   `c_i = exp(-alpha_x t_i / tau)`, `t_i = i T / (N - 1)`; widths
//!   `h_i = 4 ln 2 / (c_{i+1} - c_i)^2` (neighbouring kernels cross at half height; the
//!   last kernel reuses the previous gap). Option: [`Kernels::new`] takes any `N >= 2`
//!   and a width factor; [`Kernels::from_parts`] takes explicit centres and widths.
//! * **Onset gate** ([`Kernels::gate`], an option of eq 9, set by the learner's
//!   smoothness rule for demos that start at rest, see [`crate::learn::KernelConfig`]):
//!   `f~_d(x; s) = gamma(x) k_d x sum_j s_j (...)` with
//!   `gamma(x) = 1 - exp(-(ln(1/x) / sigma)^2)`, so `gamma(1) = 0` with zero slope: from
//!   rest the forcing starts at 0 and flat and, the start term cancelling the spring,
//!   `q̈(0) = 0` exactly. The gate folds into the features (eq 12), so the table, the lanes
//!   and the shader need no new arithmetic; files without it are ungated.
//! * **Normalisation** is evaluated in the numerically stable form
//!   `psi_i / sum psi = exp(-h_i (x-c_i)^2 + m) / sum_l exp(-h_l (x-c_l)^2 + m)` with
//!   `m = min_l h_l (x-c_l)^2`, identical to eq (9) but never 0/0 far from every centre.
//!
//! # The integrator
//!
//! The exact first-order-hold step of the output system, [`StepCoeffs`], is in
//! [`step`] (its docs derive it).

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

pub mod step;

pub use step::{StepCoeffs, StepCoeffsF32};

/// Where the forcing term enters the transformation system (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DmpForm {
    /// Eq (7) of the paper: `tau dy/dt = z + f`, `tau dz/dt = alpha_z (beta_z (g - y) - z)`.
    /// Models written before the form existed are of this form.
    Paper,
    /// `tau dz/dt = alpha_z (beta_z (g - y) - z) - alpha_z beta_z (g - y0) x + f`,
    /// `tau dy/dt = z`: starts with a given velocity `z(0) = tau v0` (or from rest), no
    /// start kick (the default).
    #[default]
    Acceleration,
}

impl DmpForm {
    /// Its name in files and flags: `paper` or `acceleration`.
    pub fn name(&self) -> &'static str {
        match self {
            DmpForm::Paper => "paper",
            DmpForm::Acceleration => "acceleration",
        }
    }

    /// The gain `c` of the start term `o_d = c (y0_d - g_d)`: `alpha_z beta_z` in the
    /// acceleration form, 0 in the paper's.
    pub fn offset_gain(&self, alpha_z: f64, beta_z: f64) -> f64 {
        match self {
            DmpForm::Paper => 0.0,
            DmpForm::Acceleration => alpha_z * beta_z,
        }
    }
}

impl std::fmt::Display for DmpForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The DMP time constants of eqs (6)-(8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DmpConstants {
    /// `alpha_z` of eq (6), 1/s-free gain (dimensionless).
    pub alpha_z: f64,
    /// `beta_z` of eq (6) (dimensionless).
    pub beta_z: f64,
    /// `alpha_x` of eq (8) (dimensionless).
    pub alpha_x: f64,
    /// Temporal scaling `tau` of the nominal demonstration, s.
    pub tau: f64,
    /// Where the forcing enters (absent in files written before it existed: the paper's).
    #[serde(default = "paper_form")]
    pub form: DmpForm,
    /// How the acceleration form's start term fades (absent in files written before it
    /// existed: [`StartTerm::Linear`]).
    #[serde(default = "linear_start")]
    pub start: StartTerm,
}

fn paper_form() -> DmpForm {
    DmpForm::Paper
}

fn linear_start() -> StartTerm {
    StartTerm::Linear
}

/// The weight `w(x)` of the acceleration form's start term `-alpha_z beta_z (g - y0) w(x)`
/// (see the module docs). Both have `w(1) = 1`, so the term cancels the spring at the start,
/// and `w(0) = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartTerm {
    /// `w(x) = x` (Hoffmann et al. 2009): `dw/dt = -alpha_x / tau` at the start, a jerk
    /// step `alpha_z beta_z alpha_x (g - y0) / tau^3` at t = 0 (the default).
    #[default]
    Linear,
    /// `w(x) = x (1 - ln x)`: `dw/dx = -ln x` vanishes at `x = 1`, so the start term is flat
    /// at t = 0 and the motion starts without that jerk step. Not the default (the demos
    /// from rest start with a jerk step of their own, a minimum-jerk profile's
    /// `60 (g - y0) / T^3`, and with the onset gate and 100 kernels the linear term gives
    /// the swing set's jerk ripple 0.020, the smooth one 0.025); on the
    /// strikes set the leave-one-out then keeps J = 6 (not 4) and the reproductions'
    /// acceleration ripple rises to 0.27 (`tests/smoothness.rs` bounds it by 0.10).
    Smooth,
}

impl StartTerm {
    /// Its name in files and flags: `linear` or `smooth`.
    pub fn name(&self) -> &'static str {
        match self {
            StartTerm::Linear => "linear",
            StartTerm::Smooth => "smooth",
        }
    }

    /// `w(x)` for a phase `x` in `(0, 1]` (`w(0) = 0`; `x <= 0` gives 0).
    pub fn weight(&self, x: f64) -> f64 {
        match self {
            StartTerm::Linear => x,
            StartTerm::Smooth if x > 0.0 => x * (1.0 - x.ln()),
            StartTerm::Smooth => 0.0,
        }
    }

    /// `dw/dx` at `x`: 1, or `-ln x` for the smooth weight (0 at `x <= 0`, where
    /// `dw/dt = dw/dx dx/dt` with `dx/dt = -alpha_x x / tau` tends to 0).
    pub fn slope(&self, x: f64) -> f64 {
        match self {
            StartTerm::Linear => 1.0,
            StartTerm::Smooth if x > 0.0 => -x.ln(),
            StartTerm::Smooth => 0.0,
        }
    }
}

impl Default for DmpConstants {
    /// `alpha_z = 25`, `beta_z = alpha_z / 4` (critically damped), `alpha_x = 3`, `tau = 1`, the
    /// acceleration form with Hoffmann's start term ([`StartTerm::Linear`]; the smooth one
    /// is an option, see [`StartTerm`]).
    fn default() -> Self {
        DmpConstants {
            alpha_z: 25.0,
            beta_z: 6.25,
            alpha_x: 3.0,
            tau: 1.0,
            form: DmpForm::Acceleration,
            start: StartTerm::Linear,
        }
    }
}

impl DmpConstants {
    /// Checks that every constant is finite and positive.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("alpha_z", self.alpha_z),
            ("beta_z", self.beta_z),
            ("alpha_x", self.alpha_x),
            ("tau", self.tau),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The phase `x(t) = exp(-alpha_x t / tau)` for this `tau` (eq 8, solved exactly).
    pub fn phase(&self, t: f64, tau: f64) -> f64 {
        (-self.alpha_x * t / tau).exp()
    }

    /// The validated step coefficients of this form for `tau` and `dt`.
    pub fn step(&self, tau: f64, dt: f64) -> Result<StepCoeffs> {
        StepCoeffs::checked_form(self.form, self.alpha_z, self.beta_z, tau, dt)
    }

    /// The gain of the start term (see [`DmpForm::offset_gain`]).
    pub fn offset_gain(&self) -> f64 {
        self.form.offset_gain(self.alpha_z, self.beta_z)
    }

    /// The start term's weight `w(x(t))` at `t` for this `tau` ([`StartTerm::weight`]).
    pub fn start_weight(&self, t: f64, tau: f64) -> f64 {
        self.start.weight(self.phase(t, tau))
    }

    /// `d/dt w(x(t)) = w'(x) (-alpha_x x / tau)`.
    pub fn start_weight_rate(&self, t: f64, tau: f64) -> f64 {
        let x = self.phase(t, tau);
        self.start.slope(x) * (-self.alpha_x * x / tau)
    }
}

/// How the forcing term is scaled per DoF (`k_d` of eq 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForcingScale {
    /// `k_d = 1`: the paper's form (default).
    #[default]
    Unit,
    /// `k_d = g_d - y0_d`: targets were divided by each demo's `g - y0` before the SVD.
    GoalOffset,
}

impl ForcingScale {
    /// `k_d` for one DoF.
    pub fn factor(&self, y0: f64, goal: f64) -> f64 {
        match self {
            ForcingScale::Unit => 1.0,
            ForcingScale::GoalOffset => goal - y0,
        }
    }
}

/// The Gaussian kernels `psi_i(x) = exp(-h_i (x - c_i)^2)` of eq (10), shared by every (d, j).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kernels {
    /// Centres `c_i` in phase space.
    pub centers: Vec<f64>,
    /// Widths (bandwidths) `h_i`, > 0.
    pub widths: Vec<f64>,
    /// The onset gate's width `sigma` (> 0) in the phase's log `u = ln(1/x)`
    /// ([`Kernels::gate`]); absent: no gate (the paper's eq 9, and files without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate: Option<f64>,
}

impl Kernels {
    /// `count` kernels spaced evenly in time over `[0, duration]` for phase constant
    /// `alpha_x` and temporal scale `tau`; widths `h_i = width_factor * 4 ln 2 / gap_i^2`
    /// (`width_factor = 1` makes neighbours cross at half height).
    pub fn new(
        count: usize,
        alpha_x: f64,
        tau: f64,
        duration: f64,
        width_factor: f64,
    ) -> Result<Kernels> {
        if count < 2 {
            return Err(Error::invalid(
                "kernels",
                format!("need at least 2 kernels, got {count}"),
            ));
        }
        if !(duration.is_finite()
            && duration > 0.0
            && tau.is_finite()
            && tau > 0.0
            && alpha_x > 0.0)
        {
            return Err(Error::invalid(
                "kernels",
                "duration, tau and alpha_x must be finite and > 0",
            ));
        }
        if !(width_factor.is_finite() && width_factor > 0.0) {
            return Err(Error::invalid(
                "kernel width factor",
                format!("must be > 0, got {width_factor}"),
            ));
        }
        let centers: Vec<f64> = (0..count)
            .map(|i| (-alpha_x * (i as f64 * duration / (count - 1) as f64) / tau).exp())
            .collect();
        let widths = (0..count)
            .map(|i| {
                let gap = if i + 1 < count {
                    centers[i] - centers[i + 1]
                } else {
                    centers[i - 1] - centers[i]
                };
                width_factor * 4.0 * std::f64::consts::LN_2 / (gap * gap)
            })
            .collect();
        Ok(Kernels {
            centers,
            widths,
            gate: None,
        })
    }

    /// Kernels from explicit centres and widths (validated: same length >= 1, finite, widths > 0).
    pub fn from_parts(centers: Vec<f64>, widths: Vec<f64>) -> Result<Kernels> {
        let k = Kernels {
            centers,
            widths,
            gate: None,
        };
        k.validate()?;
        Ok(k)
    }

    /// The same kernels with the onset gate of width `sigma` (see [`Kernels::gate`]);
    /// `sigma` must be finite and > 0.
    pub fn with_gate(mut self, sigma: f64) -> Result<Kernels> {
        self.gate = Some(sigma);
        self.validate()?;
        Ok(self)
    }

    /// The onset gate `gamma(x) = 1 - exp(-(u / sigma)^2)`, `u = ln(1/x)` (`= alpha_x t / tau`),
    /// and its derivative `d gamma / dx = -(2 u / sigma^2) exp(-(u / sigma)^2) / x`:
    /// `gamma = 0` with zero slope at the start, so a gated forcing starts at 0 and flat
    /// (`q̈(0) = 0` and no forcing jerk at t = 0 from rest); `(1, 0)` without a gate or
    /// at `x <= 0`.
    pub fn gate_at(&self, x: f64) -> (f64, f64) {
        match self.gate {
            Some(sigma) if x > 0.0 => {
                let u = -x.ln();
                let e = (-(u / sigma) * (u / sigma)).exp();
                (1.0 - e, -2.0 * u / (sigma * sigma) * e / x)
            }
            _ => (1.0, 0.0),
        }
    }

    /// Checks lengths and values.
    pub fn validate(&self) -> Result<()> {
        if let Some(g) = self.gate {
            if !(g.is_finite() && g > 0.0) {
                return Err(Error::invalid(
                    "kernel gate",
                    format!("must be finite and > 0, got {g}"),
                ));
            }
        }
        if self.centers.is_empty() {
            return Err(Error::invalid("kernels", "no kernels"));
        }
        if self.centers.len() != self.widths.len() {
            return Err(Error::Dimension {
                what: "kernel widths".into(),
                expected: self.centers.len(),
                got: self.widths.len(),
            });
        }
        if self.centers.iter().any(|c| !c.is_finite())
            || self.widths.iter().any(|h| !(h.is_finite() && *h > 0.0))
        {
            return Err(Error::invalid(
                "kernels",
                "centres must be finite and widths finite and > 0",
            ));
        }
        Ok(())
    }

    /// Number of kernels N.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Whether there are no kernels.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// `out[i] = psi_i(x)` (eq 10). `out.len()` must be N.
    pub fn eval(&self, x: f64, out: &mut [f64]) {
        for ((o, c), h) in out.iter_mut().zip(&self.centers).zip(&self.widths) {
            *o = (-h * (x - c) * (x - c)).exp();
        }
    }

    /// `out[i] = psi_i(x) / sum_l psi_l(x)`, in the stable shifted form (see module docs).
    pub fn normalized(&self, x: f64, out: &mut [f64]) {
        let mut m = f64::INFINITY;
        for (c, h) in self.centers.iter().zip(&self.widths) {
            m = m.min(h * (x - c) * (x - c));
        }
        let mut sum = 0.0;
        for ((o, c), h) in out.iter_mut().zip(&self.centers).zip(&self.widths) {
            *o = (-h * (x - c) * (x - c) + m).exp();
            sum += *o;
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }

    /// The regression features of eq (12): `out[i] = gamma(x) x psi_i(x) / sum_l psi_l(x)`
    /// (`gamma` the onset gate, [`Kernels::gate_at`]; 1 without one).
    pub fn features(&self, x: f64, out: &mut [f64]) {
        self.normalized(x, out);
        let gx = self.gate_at(x).0 * x;
        for o in out.iter_mut() {
            *o *= gx;
        }
    }

    /// `out[i] = d/dx (gamma x psi_i / sum psi)`, for the analytic df/dt of the f64 reference.
    pub fn features_dx(&self, x: f64, out: &mut [f64]) {
        if self.gate.is_none() {
            return self.ungated_features_dx(x, out);
        }
        let (g, dg) = self.gate_at(x);
        // (gamma F)' = gamma F' + gamma' F, F = x psi / sum psi
        let mut f = vec![0.0; out.len()];
        self.normalized(x, &mut f);
        self.ungated_features_dx(x, out);
        for (o, n) in out.iter_mut().zip(&f) {
            *o = g * *o + dg * x * n;
        }
    }

    fn ungated_features_dx(&self, x: f64, out: &mut [f64]) {
        // n_i = psi_i / S; dn_i/dx = n_i (a_i - sum_l n_l a_l), a_i = -2 h_i (x - c_i).
        self.normalized(x, out);
        let mut mean_a = 0.0;
        for ((o, c), h) in out.iter().zip(&self.centers).zip(&self.widths) {
            mean_a += o * (-2.0 * h * (x - c));
        }
        for ((o, c), h) in out.iter_mut().zip(&self.centers).zip(&self.widths) {
            let n = *o;
            let dn = n * (-2.0 * h * (x - c) - mean_a);
            *o = n + x * dn;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_kernels_sum_to_one_and_never_nan() {
        let k = Kernels::new(30, 3.0, 1.0, 1.0, 1.0).unwrap();
        let mut out = vec![0.0; 30];
        for x in [1.0, 0.5, 0.05, 1e-9, 0.0, -3.0, 40.0] {
            k.normalized(x, &mut out);
            let s: f64 = out.iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "x={x} sum={s}");
        }
    }

    #[test]
    fn smooth_start_weight_is_one_and_flat_at_the_start_and_its_rate_matches() {
        let k = DmpConstants {
            start: StartTerm::Smooth,
            ..DmpConstants::default()
        };
        assert_eq!(DmpConstants::default().start, StartTerm::Linear);
        assert_eq!(k.start_weight(0.0, 0.7), 1.0);
        assert_eq!(k.start_weight_rate(0.0, 0.7), 0.0);
        // Hoffmann's weight: dw/dt(0) = -alpha_x / tau
        let lin = DmpConstants {
            start: StartTerm::Linear,
            ..k
        };
        assert!((lin.start_weight_rate(0.0, 0.5) + 6.0).abs() < 1e-15);
        for t in [0.01, 0.2, 0.6, 1.5] {
            let h = 1e-6;
            let fd = (k.start_weight(t + h, 0.7) - k.start_weight(t - h, 0.7)) / (2.0 * h);
            let r = k.start_weight_rate(t, 0.7);
            assert!(
                (fd - r).abs() < 1e-7 * (1.0 + r.abs()),
                "t={t}: {fd} vs {r}"
            );
            // w = x (1 + alpha_x t / tau), in (0, 1)
            let x = k.phase(t, 0.7);
            let w = k.start_weight(t, 0.7);
            assert!((w - x * (1.0 + 3.0 * t / 0.7)).abs() < 1e-14 && w > 0.0 && w < 1.0);
        }
        assert_eq!(StartTerm::Smooth.weight(0.0), 0.0);
    }

    #[test]
    fn gated_features_start_at_zero_flat_and_match_their_derivative() {
        let k = Kernels::new(12, 3.0, 1.0, 1.0, 1.0)
            .unwrap()
            .with_gate(0.1)
            .unwrap();
        let mut out = vec![0.0; 12];
        k.features(1.0, &mut out);
        assert!(out.iter().all(|v| *v == 0.0));
        assert_eq!(k.gate_at(1.0), (0.0, 0.0));
        let (mut a, mut b, mut d) = (vec![0.0; 12], vec![0.0; 12], vec![0.0; 12]);
        for x in [0.99, 0.9, 0.6, 0.2] {
            let h = 1e-6;
            k.features(x + h, &mut a);
            k.features(x - h, &mut b);
            k.features_dx(x, &mut d);
            for i in 0..12 {
                let fd = (a[i] - b[i]) / (2.0 * h);
                assert!(
                    (fd - d[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "x={x} {i}: {fd} vs {}",
                    d[i]
                );
            }
        }
        assert!(k.clone().with_gate(0.0).is_err());
        assert!(k.with_gate(f64::NAN).is_err());
    }

    #[test]
    fn old_files_keep_the_linear_start_term() {
        let k: DmpConstants = serde_json::from_str(
            r#"{"alpha_z":25.0,"beta_z":6.25,"alpha_x":3.0,"tau":0.7,"form":"acceleration"}"#,
        )
        .unwrap();
        assert_eq!(k.start, StartTerm::Linear);
    }

    #[test]
    fn features_dx_matches_finite_difference() {
        let k = Kernels::new(12, 3.0, 1.0, 1.0, 1.0).unwrap();
        let (mut a, mut b, mut d) = (vec![0.0; 12], vec![0.0; 12], vec![0.0; 12]);
        let x = 0.37;
        let h = 1e-6;
        k.features(x + h, &mut a);
        k.features(x - h, &mut b);
        k.features_dx(x, &mut d);
        for i in 0..12 {
            let fd = (a[i] - b[i]) / (2.0 * h);
            assert!(
                (fd - d[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                "{i}: {fd} vs {}",
                d[i]
            );
        }
    }
}
