//! The learning configuration: every choice of steps (i)-(iv) the paper leaves open, with
//! its default, and one check of all of them ([`LearnConfig`]).
//!
//! * J: by default the leave-one-out rule of [`super::rank`] ([`StyleCount::CrossValidated`]:
//!   keep each leading style that explains at least 1 % of an unseen demonstration's
//!   forcing energy); or [`StyleCount::Fixed`]; or the smallest J with
//!   `sum_{j<J} sigma_j^2 >= E sum sigma^2` ([`StyleCount::Energy`], v0.1's default E = 0.99,
//!   fragile on smooth spectra).
//! * The form ([`crate::dmp::DmpForm`], [`FormRule`]): by default the acceleration form
//!   (starting from the demos' own velocity); or either one.
//! * Kernels: N (default 50) with width factor (default 1), spread over the nominal
//!   duration, and an onset gate. **The smoothness rule** (issue 23, section 5), from the
//!   demonstrations themselves:
//!   - *smooth demos* (median jerk ripple of the demos, resampled to the nominal interval,
//!     at most [`SMOOTH_JERK_RIPPLE`], [`crate::smoothness::jerk_figures`]) are learned on
//!     [`KernelConfig::smooth_count`] kernels (default [`DEFAULT_SMOOTH_COUNT`] = 100): with
//!     50 the fit's normalised-kernel wiggle shows in the jerk at the kernel spacing (jerk
//!     ripple 0.39 on swept swings against the demos' 0.026), with 100 it is 0.020, the
//!     kernels' overlap (and so the fits' locality) unchanged and the GPR length kept in
//!     time. Demos whose jerk is noise (the encoder-quantised strikes: ripple ~1) keep
//!     [`KernelConfig::count`]: there a finer basis follows the noise (the strikes'
//!     reproductions' acceleration ripple rises from 0.089 to 0.105, the bound of
//!     `tests/smoothness.rs` is 0.10).
//!   - *rest starts* (every demo at rest, [`REST_FRACTION`], acceleration form: the demos
//!     start with zero acceleration, as a motion from rest that is smooth must) gate the
//!     forcing's onset ([`KernelConfig::gate`], default [`DEFAULT_GATE`] of the duration):
//!     `q̈(0) = 0` exactly, where the ungated fit starts with 0.7-3.7 rad/s² (medians)
//!     (`cargo run --release --example start_figures`).
//! * tau: [`TauRule::PhaseAtEnd`]`(x_e)` gives `tau = alpha_x T_n / ln(1 / x_e)` (default
//!   `x_e = 0.05`, the paper's rule); [`TauRule::Fixed`] keeps `constants.tau`.
//! * The nominal demonstration: median duration (default) or an index.
//! * DoF scaling before the SVD, the forcing scale `k_d` of eq (9), the LS ridge and the
//!   GPR length and noise.

use crate::dmp::{DmpConstants, DmpForm, ForcingScale};
use crate::model::Regressor;
use crate::{Error, Result};

/// Largest nominal sample count GPR accepts (it factors a C x C matrix).
pub const MAX_GPR_SAMPLES: usize = 5000;

/// How many styles J to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StyleCount {
    /// Exactly J (1 <= J <= M).
    Fixed(usize),
    /// The smallest J whose singular values hold this fraction (0, 1] of the energy `sum sigma^2`.
    Energy(f64),
    /// The leave-one-out rule of [`super::rank`] (default).
    CrossValidated,
}

impl Default for StyleCount {
    /// `CrossValidated`.
    fn default() -> Self {
        StyleCount::CrossValidated
    }
}

/// The kernels to learn on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelConfig {
    /// N (>= 2). Default 50.
    pub count: usize,
    /// Width factor (1: neighbours cross at half height). Default 1.
    pub width_factor: f64,
    /// The forcing's onset gate ([`crate::dmp::Kernels::gate_at`]) as a fraction of the
    /// nominal duration: `sigma = alpha_x gate T_n / tau`, applied when every
    /// demonstration starts at rest (speed <= [`REST_FRACTION`] of its peak) in the
    /// acceleration form; 0: never. Default [`DEFAULT_GATE`].
    pub gate: f64,
    /// N for demonstrations whose jerk is smooth (the smoothness rule, see the module
    /// docs): used instead of `count` when the demos' median jerk ripple is at most
    /// [`SMOOTH_JERK_RIPPLE`] and every demo has at least this many samples; `None`:
    /// always `count`. Default `Some(`[`DEFAULT_SMOOTH_COUNT`]`)`.
    pub smooth_count: Option<usize>,
}

/// The default onset gate, a fraction of the nominal duration (see [`KernelConfig::gate`]):
/// 5 % (on the strikes, 25 ms; the reproductions' acceleration ripple stays at 0.090,
/// against 0.089 ungated, where a 2 % gate already gives `q̈(0) = 0`).
pub const DEFAULT_GATE: f64 = 0.05;

/// The default N for smooth demonstrations ([`KernelConfig::smooth_count`]).
pub const DEFAULT_SMOOTH_COUNT: usize = 100;

/// The largest median jerk ripple of the demonstrations that counts as smooth (the
/// built-in swing and reach demos: 0.026 and 0.025; the encoder strikes: 0.98).
pub const SMOOTH_JERK_RIPPLE: f64 = 0.2;

impl Default for KernelConfig {
    fn default() -> Self {
        KernelConfig {
            count: 50,
            width_factor: 1.0,
            gate: DEFAULT_GATE,
            smooth_count: Some(DEFAULT_SMOOTH_COUNT),
        }
    }
}

impl KernelConfig {
    /// N by the smoothness rule (see the module docs) for demonstrations whose median jerk
    /// ripple is `ripple` (`None`: not measurable, too few samples), capped by the `grid`
    /// samples of the nominal demonstration (the phase resolution: every demo is resampled
    /// onto that grid, a coarse one by its spline), with the reason (one line).
    pub fn count_for(&self, ripple: Option<f64>, grid: usize) -> (usize, String) {
        let (n, why) = match (self.smooth_count, ripple) {
            (Some(n), Some(r)) if r <= SMOOTH_JERK_RIPPLE => (
                n,
                format!("{n} kernels: the demos' jerk is smooth (median ripple {r:.3} <= {SMOOTH_JERK_RIPPLE})"),
            ),
            (Some(_), Some(r)) if r > SMOOTH_JERK_RIPPLE => (
                self.count,
                format!(
                    "{} kernels: the demos' jerk is noisy (median ripple {r:.3} > {SMOOTH_JERK_RIPPLE})",
                    self.count
                ),
            ),
            (Some(_), None) => (
                self.count,
                format!(
                    "{} kernels: the demos' jerk is not measurable (too few samples)",
                    self.count
                ),
            ),
            _ => (self.count, format!("{} kernels", self.count)),
        };
        if n > grid && grid >= 2 {
            (
                grid,
                format!("{grid} kernels: {why}, capped by the {grid} samples of the nominal demonstration"),
            )
        } else {
            (n, why)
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
    /// Which DMP form to learn. Default [`FormRule::Auto`].
    pub form: FormRule,
}

/// Largest start speed, as a fraction of a demonstration's peak speed, that counts as
/// "starts at rest" for [`FormRule::Auto`].
pub const REST_FRACTION: f64 = 0.05;

/// Which DMP form ([`DmpForm`]) to learn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FormRule {
    /// The acceleration form for every set: demos that start moving are fit with their
    /// own start velocity (`z(0) = tau dy/dt(0)`, the model keeps their mean as the default
    /// start velocity); the reason says whether they start at rest (speed at the first
    /// sample at most [`REST_FRACTION`] of the peak, Savitzky-Golay estimates). The
    /// paper's form is [`FormRule::Fixed`]`(`[`DmpForm::Paper`]`)` (`--form paper`).
    #[default]
    Auto,
    /// This form.
    Fixed(DmpForm),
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
            form: FormRule::Auto,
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

impl LearnConfig {
    /// Checks the configuration for `m` demonstrations (every bound the module docs name).
    pub(super) fn validate(&self, m: usize) -> Result<()> {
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
        if let Some(n) = self.kernels.smooth_count.filter(|n| *n < 2) {
            return Err(Error::invalid(
                "kernels",
                format!("the smooth demos' N = {n} must be at least 2"),
            ));
        }
        let g = self.kernels.gate;
        if !(g.is_finite() && (0.0..1.0).contains(&g)) {
            return Err(Error::invalid(
                "kernel gate",
                format!("fraction of the duration must be in [0, 1), got {g}"),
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
