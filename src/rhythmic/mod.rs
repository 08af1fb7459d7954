//! Rhythmic SDMPs: one periodic primitive whose style is learned from many periodic
//! demonstrations (gaits, wiping, drumming), the paper's future work.
//!
//! # The model
//!
//! The rhythmic DMP of Ijspeert et al. (2013) in the acceleration form, per DoF d (all
//! DoFs share the phase and the style s in R^J):
//!
//! ```text
//! tau dz/dt   = alpha_z (beta_z (g - y) - z) + f_d(phi; s)
//! tau dy/dt   = z
//! tau dphi/dt = 1                      (period 2 pi tau; phi = phi_0 + t / tau)
//! f_d(phi; s) = sum_j s_j sum_i psi_i(phi) w_dji / sum_i psi_i(phi)
//! psi_i(phi)  = exp(h_i (cos(phi - c_i) - 1)),  c_i = 2 pi i / N
//! ```
//!
//! The choices, and why:
//!
//! * **The acceleration form** (the forcing in `dz/dt`): the velocity is the forcing's
//!   integral, so kernel ripple reaches the acceleration once, not twice, and the same
//!   FOH step as the discrete default runs it. In phase time the system is tau-free, so a
//!   style's cycle has one shape at every period ([`rollout`]).
//! * **No start term and no gating**: a cycle has no start and no end.
//! * **No amplitude parameter**: the amplitude is part of the style (a walk with a higher
//!   step is another style); a separate gain would duplicate a direction of style space.
//! * **The anchor g**: each demo's cycle centre is its mean over its steady whole cycles;
//!   the model's anchor is the **mean** of the demos' centres, and every demo's targets are
//!   taken about it, so a demo's own centre (a limp's bent knee) lives in its style (a
//!   constant forcing `alpha_z beta_z (centre - g)` is in the kernels' span). `--anchor G`
//!   moves the whole cycle.
//! * **tau = P / 2 pi**: each demo's own period; the model keeps the nominal's (the demo of
//!   median period).
//!
//! # Learning
//!
//! [`period`] (periods, start transients), [`fold`] (phase origin, targets on the phase
//! grid), then the SVD styles and the regressors of the discrete path ([`learn`]).
//! Bad data is an error naming the demo. The options as a user gives them:
//! [`settings`].
//!
//! # Rolling out
//!
//! [`rollout()`] (the f64 reference with style and period schedules), [`tables`] (the
//! periodic phase table on the f32 twin and the engines: CPU lanes and WGSL).
//!
//! # A new motion
//!
//! [`infer()`]: its period, phase and style.

pub mod fold;
pub mod infer;
mod kernels;
pub mod learn;
mod model;
pub mod period;
pub mod rollout;
pub mod settings;
pub mod tables;

pub use infer::{infer, RhythmicStyle};
pub use kernels::PeriodicKernels;
pub use learn::{learn, RhythmicConfig, RhythmicDemoReport, RhythmicReport};
pub use model::{PhaseOrigin, RhythmicDemo, RhythmicModel};
pub use rollout::{
    on_cycle, on_discrete_cycle, rollout, PeriodKeyframe, PeriodSchedule, RhythmicSpec,
    RhythmicTrajectory,
};
pub use settings::{phase_origin_from_text, RhythmicSettings};
