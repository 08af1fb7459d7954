//! The options of rhythmic learning as a user gives them ([`RhythmicSettings`]: the flags
//! of `sdmp-sweep learn --rhythmic`, the keyword arguments of Python's
//! `sdmp.learn(..., rhythmic=True)`), checked once and turned into a [`RhythmicConfig`].
//!
//! The rules, with their defaults (both front ends print these messages):
//!
//! * J: `styles = J` or `energy = E`, not both, as in the discrete case
//!   ([`crate::learn::style_count`]); neither: the rhythmic leave-one-out rule
//!   ([`super::learn`]'s module docs).
//! * N periodic kernels: `None` is [`RhythmicConfig`]'s default (50, width factor 0.5); the bounds
//!   `2 <= N <= C` (the phase grid) are checked by [`super::learn()`].
//! * `alpha_z` (default 25), `beta_z` (default `alpha_z / 4`): checked by learning.
//! * `skip_cycles`: leading cycles to leave out (`None`: the transient is detected).
//! * `phase_origin`: `"JOINT:max"` or `"JOINT:min"` ([`phase_origin_from_text`]), or
//!   `None`: the nominal demonstration's cycle, the others by cross-correlation.

use super::{PhaseOrigin, RhythmicConfig};
use crate::learn::style_count;
use crate::model::Regressor;
use crate::{Error, Result};

/// The user-facing options of rhythmic learning (see the module docs); `Default` is
/// every default.
#[derive(Debug, Clone, PartialEq)]
pub struct RhythmicSettings {
    /// J, or `None`.
    pub styles: Option<usize>,
    /// E, or `None`.
    pub energy: Option<f64>,
    /// N periodic kernels; `None`: [`RhythmicConfig`]'s default.
    pub kernels: Option<usize>,
    /// The regressor of step (iv). Default GPR.
    pub regressor: Regressor,
    /// `alpha_z`. Default 25.
    pub alpha_z: f64,
    /// `beta_z`; `None`: `alpha_z / 4`.
    pub beta_z: Option<f64>,
    /// Cycles to skip at each demo's start; `None`: detect the start transient.
    pub skip_cycles: Option<usize>,
    /// `JOINT:max|min`, or `None` (the cross-correlation origin).
    pub phase_origin: Option<String>,
    /// The kernels' width factor; `None`: [`RhythmicConfig`]'s default.
    pub width_factor: Option<f64>,
}

impl Default for RhythmicSettings {
    fn default() -> Self {
        let cfg = RhythmicConfig::default();
        RhythmicSettings {
            styles: None,
            energy: None,
            kernels: None,
            regressor: cfg.regressor,
            alpha_z: cfg.alpha_z,
            beta_z: None,
            skip_cycles: None,
            phase_origin: None,
            width_factor: None,
        }
    }
}

impl RhythmicSettings {
    /// The learning configuration (J/E and the phase origin checked here; the sizes and
    /// constants by [`super::learn()`]).
    pub fn config(&self) -> Result<RhythmicConfig> {
        let defaults = RhythmicConfig::default();
        Ok(RhythmicConfig {
            kernels: self.kernels.unwrap_or(defaults.kernels),
            width_factor: self.width_factor.unwrap_or(defaults.width_factor),
            regressor: self.regressor,
            styles: style_count(self.styles, self.energy)?,
            alpha_z: self.alpha_z,
            beta_z: self.beta_z.unwrap_or(self.alpha_z / 4.0),
            skip_cycles: self.skip_cycles,
            phase_origin: phase_origin_from_text(self.phase_origin.as_deref())?,
            ..defaults
        })
    }
}

/// `JOINT:max` or `JOINT:min` as a [`PhaseOrigin::Landmark`]; `None` is
/// [`PhaseOrigin::Correlation`]. Anything else is an error naming `--phase-origin`.
pub fn phase_origin_from_text(text: Option<&str>) -> Result<PhaseOrigin> {
    let Some(text) = text else {
        return Ok(PhaseOrigin::Correlation);
    };
    let bad = || {
        Error::invalid(
            "--phase-origin",
            format!("`{text}` is not JOINT:max or JOINT:min"),
        )
    };
    let (dof, which) = text.rsplit_once(':').ok_or_else(bad)?;
    let max = match which {
        "max" => true,
        "min" => false,
        _ => return Err(bad()),
    };
    Ok(PhaseOrigin::Landmark {
        dof: dof.to_string(),
        max,
    })
}
