//! The learning options as a user gives them ([`LearnSettings`]: the flags of
//! `sdmp-sweep learn`, the keyword arguments of Python's `sdmp.learn`), checked once and
//! turned into a [`LearnConfig`].
//!
//! The rules, with their defaults, bounds and messages (both front ends print these):
//!
//! * J: `styles = J` (`J >= 1`, and `J <= M` once the demonstrations are known), or
//!   `energy = E` (checked by `learn`: `0 < E <= 1`), not both; neither: the
//!   leave-one-out rule ([`StyleCount::CrossValidated`]).
//! * N kernels: `2 <= N <= MAX_KERNELS` before the demonstrations are read, then also
//!   `N <= C_n`, the samples of the nominal demonstration's grid (at most 20 001) that
//!   every demo is resampled onto. Default 50, and the smoothness rule's 100 on smooth
//!   demos, capped by `C_n` (never refused: it was not asked for).
//! * The regressor (default GPR) and the form (default [`FormRule::Auto`]), by name.
//! * `alpha_z` (default 25), `beta_z` (default `alpha_z / 4`, critical damping),
//!   `alpha_x` (default 3) and `tau`: finite and `> 0`. A given tau is kept
//!   ([`TauRule::Fixed`]); none: `tau = alpha_x T_n / ln(1 / 0.05)`
//!   ([`TauRule::PhaseAtEnd`]`(0.05)`).
//! * `goal_scaling`: `k_d = g_d - y0_d` ([`ForcingScale::GoalOffset`]) instead of 1.

use super::config::{FormRule, KernelConfig, LearnConfig, LearnOptions, StyleCount, TauRule};
use super::Demonstrations;
use crate::dmp::{DmpConstants, DmpForm, ForcingScale};
use crate::model::Regressor;
use crate::{Error, Result};

/// Largest number of kernels N a user may ask for.
pub const MAX_KERNELS: usize = 1000;

/// The user-facing learning options (see the module docs); `Default` is every default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnSettings {
    /// J, or `None`.
    pub styles: Option<usize>,
    /// E, or `None`.
    pub energy: Option<f64>,
    /// N. Default 50 (left at 50, smooth demos get
    /// [`crate::learn::DEFAULT_SMOOTH_COUNT`], see [`KernelConfig::smooth_count`]).
    pub kernels: usize,
    /// The regressor of step (iv). Default GPR.
    pub regressor: Regressor,
    /// Which DMP form. Default [`FormRule::Auto`].
    pub form: FormRule,
    /// `alpha_z` of eq (6). Default 25.
    pub alpha_z: f64,
    /// `beta_z` of eq (6); `None`: `alpha_z / 4`.
    pub beta_z: Option<f64>,
    /// `alpha_x` of eq (8). Default 3.
    pub alpha_x: f64,
    /// tau of the nominal demonstration, s; `None`: phase 0.05 at its end.
    pub tau: Option<f64>,
    /// Scale the forcing by `g - y0` per DoF instead of 1.
    pub goal_scaling: bool,
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings {
            styles: None,
            energy: None,
            kernels: KernelConfig::default().count,
            regressor: Regressor::Gpr,
            form: FormRule::Auto,
            alpha_z: 25.0,
            beta_z: None,
            alpha_x: 3.0,
            tau: None,
            goal_scaling: false,
        }
    }
}

/// The regressor named `name` (`lwr`, `ls`, `gpr`, any case).
pub fn regressor_from_name(name: &str) -> Result<Regressor> {
    match name.to_ascii_lowercase().as_str() {
        "gpr" => Ok(Regressor::Gpr),
        "lwr" => Ok(Regressor::Lwr),
        "ls" => Ok(Regressor::Ls),
        other => Err(Error::invalid(
            "--regressor",
            format!("`{other}` is not one of lwr, ls, gpr"),
        )),
    }
}

/// The form rule named `name` (`auto`, `acceleration`, `paper`, any case).
pub fn form_from_name(name: &str) -> Result<FormRule> {
    match name.to_ascii_lowercase().as_str() {
        "auto" => Ok(FormRule::Auto),
        "acceleration" => Ok(FormRule::Fixed(DmpForm::Acceleration)),
        "paper" => Ok(FormRule::Fixed(DmpForm::Paper)),
        other => Err(Error::invalid(
            "--form",
            format!("`{other}` is not one of auto, acceleration, paper"),
        )),
    }
}

/// J as given: `styles = J` (`J >= 1`), or `energy = E`, not both; neither: the
/// leave-one-out rule ([`StyleCount::CrossValidated`]). Shared by the discrete and the
/// rhythmic settings (`crate::rhythmic::RhythmicSettings`).
pub fn style_count(styles: Option<usize>, energy: Option<f64>) -> Result<StyleCount> {
    match (styles, energy) {
        (Some(_), Some(_)) => Err(Error::invalid(
            "--styles",
            "give styles (J) or energy (E), not both",
        )),
        (Some(0), _) => Err(Error::invalid("--styles", "J must be at least 1")),
        (Some(j), _) => Ok(StyleCount::Fixed(j)),
        (None, Some(e)) => Ok(StyleCount::Energy(e)),
        (None, None) => Ok(StyleCount::CrossValidated),
    }
}

impl LearnSettings {
    /// Checks every rule that needs no demonstrations (J/E, J >= 1, the DMP constants,
    /// `2 <= N <= MAX_KERNELS`, in this order) and builds the configuration. Check it
    /// against the demonstrations with [`LearnConfig::check_sizes`].
    pub fn config(&self) -> Result<LearnConfig> {
        let styles = style_count(self.styles, self.energy)?;
        let constants = self.constants()?;
        if !(2..=MAX_KERNELS).contains(&self.kernels) {
            return Err(Error::invalid(
                "--kernels",
                format!("must be in 2..={MAX_KERNELS}, got {}", self.kernels),
            ));
        }
        Ok(LearnConfig {
            styles,
            kernels: KernelConfig {
                count: self.kernels,
                // a count asked for is kept; the default one follows the smoothness rule
                smooth_count: KernelConfig::default()
                    .smooth_count
                    .filter(|_| self.kernels == KernelConfig::default().count),
                ..Default::default()
            },
            regressor: self.regressor,
            constants,
            options: LearnOptions {
                tau_rule: if self.tau.is_some() {
                    TauRule::Fixed
                } else {
                    TauRule::PhaseAtEnd(0.05)
                },
                form: self.form,
                forcing_scale: if self.goal_scaling {
                    ForcingScale::GoalOffset
                } else {
                    ForcingScale::Unit
                },
                ..Default::default()
            },
        })
    }

    /// [`LearnSettings::config`], then [`LearnConfig::check_sizes`] against `demos`.
    pub fn config_for(&self, demos: &Demonstrations) -> Result<LearnConfig> {
        let cfg = self.config()?;
        cfg.check_sizes(demos)?;
        Ok(cfg)
    }

    /// The DMP constants: `beta_z` defaults to `alpha_z / 4`, tau to 1 (unused unless
    /// given); each must be finite and > 0.
    fn constants(&self) -> Result<DmpConstants> {
        let beta_z = self.beta_z.unwrap_or(self.alpha_z / 4.0);
        let constants = DmpConstants {
            alpha_z: self.alpha_z,
            beta_z,
            alpha_x: self.alpha_x,
            tau: self.tau.unwrap_or(1.0),
            ..Default::default()
        };
        for (flag, v) in [
            ("--alpha-z", self.alpha_z),
            ("--beta-z", beta_z),
            ("--alpha-x", self.alpha_x),
            ("--tau", constants.tau),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    flag,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        Ok(constants)
    }
}

impl LearnConfig {
    /// Checks the sizes against what the demonstrations support: N at most
    /// [`MAX_KERNELS`] and the samples of the nominal demonstration (every demo is
    /// resampled onto its grid, so that is the phase resolution), a fixed J at most the
    /// number of demonstrations M. A default N (never asked for: the smoothness rule is
    /// on) is not refused: learning caps it by the grid.
    pub fn check_sizes(&self, demos: &Demonstrations) -> Result<()> {
        let kernels = self.kernels.count;
        let nominal = super::nominal_index(demos, self.options.nominal);
        let grid = demos
            .demos()
            .get(nominal)
            .map_or(0, |d| d.samples().min(super::targets::MAX_GRID));
        let max = MAX_KERNELS.min(grid);
        let asked = self.kernels.smooth_count.is_none();
        if !(2..=MAX_KERNELS).contains(&kernels) || (asked && kernels > max) || grid < 2 {
            return Err(Error::invalid(
                "--kernels",
                format!(
                    "must be in 2..={max} (at most {MAX_KERNELS}, and at most the {grid} samples of the nominal demonstration, the grid every demo is resampled onto), got {kernels}"
                ),
            ));
        }
        if let StyleCount::Fixed(j) = self.styles {
            if j > demos.len() {
                return Err(Error::invalid(
                    "--styles",
                    format!("J = {j} but there are only {} demonstrations", demos.len()),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::Demonstration;

    fn demos(m: usize, samples: usize) -> Demonstrations {
        let list = (0..m)
            .map(|k| {
                let t: Vec<f64> = (0..samples).map(|c| c as f64 * 0.01).collect();
                let y: Vec<f64> = t.iter().map(|v| v * (1.0 + k as f64)).collect();
                Demonstration::new(format!("d{k}"), 1, t, y).unwrap()
            })
            .collect();
        Demonstrations::new(vec!["q".into()], list).unwrap()
    }

    fn message(r: Result<LearnConfig>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn defaults_are_the_library_defaults() {
        let cfg = LearnSettings::default().config().unwrap();
        assert_eq!(cfg, LearnConfig::default());
    }

    #[test]
    fn given_values_land_in_the_config() {
        let s = LearnSettings {
            styles: Some(2),
            kernels: 30,
            regressor: Regressor::Lwr,
            form: FormRule::Fixed(DmpForm::Paper),
            alpha_z: 20.0,
            tau: Some(0.7),
            goal_scaling: true,
            ..Default::default()
        };
        let cfg = s.config().unwrap();
        assert_eq!(cfg.styles, StyleCount::Fixed(2));
        assert_eq!(cfg.kernels.count, 30);
        assert_eq!(cfg.regressor, Regressor::Lwr);
        assert_eq!(cfg.constants.beta_z, 5.0);
        assert_eq!(cfg.constants.tau, 0.7);
        assert_eq!(cfg.options.tau_rule, TauRule::Fixed);
        assert_eq!(cfg.options.form, FormRule::Fixed(DmpForm::Paper));
        assert_eq!(cfg.options.forcing_scale, ForcingScale::GoalOffset);
    }

    #[test]
    fn bad_values_give_the_cli_messages() {
        let with = |f: fn(&mut LearnSettings)| {
            let mut s = LearnSettings::default();
            f(&mut s);
            message(s.config_for(&demos(3, 60)))
        };
        assert_eq!(
            with(|s| s.styles = Some(0)),
            "invalid --styles: J must be at least 1"
        );
        assert_eq!(
            with(|s| s.styles = Some(4)),
            "invalid --styles: J = 4 but there are only 3 demonstrations"
        );
        assert_eq!(
            with(|s| s.kernels = 1),
            "invalid --kernels: must be in 2..=1000, got 1"
        );
        assert_eq!(
            with(|s| s.kernels = 61),
            "invalid --kernels: must be in 2..=60 (at most 1000, and at most the 60 samples of the nominal demonstration, the grid every demo is resampled onto), got 61"
        );
        assert_eq!(
            with(|s| s.alpha_z = -1.0),
            "invalid --alpha-z: must be finite and > 0, got -1"
        );
        assert_eq!(
            with(|s| s.tau = Some(f64::NAN)),
            "invalid --tau: must be finite and > 0, got NaN"
        );
        assert!(with(|s| {
            s.styles = Some(1);
            s.energy = Some(0.9)
        })
        .contains("not both"));
    }

    #[test]
    fn names_parse_in_any_case() {
        assert_eq!(regressor_from_name("LWR").unwrap(), Regressor::Lwr);
        assert_eq!(
            form_from_name("Acceleration").unwrap(),
            FormRule::Fixed(DmpForm::Acceleration)
        );
        assert_eq!(
            regressor_from_name("svm").unwrap_err().to_string(),
            "invalid --regressor: `svm` is not one of lwr, ls, gpr"
        );
        assert!(form_from_name("x")
            .unwrap_err()
            .to_string()
            .contains("not one of auto, acceleration, paper"));
    }
}
