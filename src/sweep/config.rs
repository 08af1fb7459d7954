//! The sweep's settings: [`SweepConfig`] (sample counts, seed, the refine and polish
//! options) and [`default_setup`], the rollout setup every style shares by default (the
//! default [`Situation`]).
//!
//! Defaults: at most `N = 65536` cover samples, grown adaptively from `N0 = 4096`
//! ([`DEFAULT_MIN_SAMPLES`], [`DEFAULT_COVER_TOL`]) and warm-started from the demos' styles, 4 refine rounds, `K = 5` distinct candidates,
//! seed 1, the demos' style box grown by [`region::DEFAULT_GROWTH`] spans per side, and
//! engine calls of 16384 styles. Caps, refused by [`SweepConfig::validate`] before any
//! work: [`MAX_SAMPLES`] = 2^24, [`MAX_ROUNDS`], [`MAX_TOP`], [`MAX_CHUNK`]. When the target is out of reach
//! ([`super::reach`]) the cover is cut to [`UNREACHABLE_SAMPLES`] and refine is skipped.

// Index loops over small fixed dimensions (DoFs) read like the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::cem::CemOptions;
use super::natural::NaturalOptions;
use super::polish::GaussNewtonOptions;
use super::region;
use super::situation::Situation;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::{Error, Result};

/// Cover samples used when the target is known to be out of reach.
pub const UNREACHABLE_SAMPLES: usize = 4096;

/// Default number of cover samples.
pub const DEFAULT_SAMPLES: usize = 65_536;

/// Default smallest adaptive cover ([`SweepConfig::min_samples`]).
pub const DEFAULT_MIN_SAMPLES: usize = 4096;

/// Default tolerance of the adaptive cover ([`SweepConfig::cover_tol`]): 0.1 mm of miss
/// on a ball (costs are in metres there).
pub const DEFAULT_COVER_TOL: f64 = 1e-4;

/// Largest `samples` (2^24): the cover streams its styles, so memory stays bounded; the
/// cap bounds the time (and the Sobol index, which is 32-bit).
pub const MAX_SAMPLES: usize = 1 << 24;
/// Largest `rounds` of refine.
pub const MAX_ROUNDS: usize = 100;
/// Largest `top` (distinct candidates).
pub const MAX_TOP: usize = 256;
/// Largest `chunk` (styles per engine call).
pub const MAX_CHUNK: usize = 1 << 24;

/// Every setting of a sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepConfig {
    /// Cover samples `N` (the most, with an adaptive cover).
    pub samples: usize,
    /// Smallest adaptive cover `N0`: the cover grows by doubling from `N0` until its best
    /// cost stops improving ([`super::cover`]); `0` or `>= samples`: always `samples`.
    pub min_samples: usize,
    /// Improvement below which the adaptive cover stops, relative to `max(1, |cost|)`.
    pub cover_tol: f64,
    /// Score the demonstrations' own styles with the cover (warm start).
    pub warm_start: bool,
    /// Refine rounds.
    pub rounds: usize,
    /// Distinct candidates kept and reported (`K`).
    pub top: usize,
    /// Seed of the Sobol scrambling and the refine draws.
    pub seed: u64,
    /// Growth factor of the demos' style box.
    pub growth: f64,
    /// Styles per engine call (progress granularity; engines chunk further themselves).
    pub chunk: usize,
    /// Refine settings (`rounds` is taken from [`SweepConfig::rounds`]).
    pub cem: CemOptions,
    /// Ball polish settings.
    pub gauss_newton: GaussNewtonOptions,
    /// Obstacle polish settings.
    pub natural: NaturalOptions,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            samples: DEFAULT_SAMPLES,
            min_samples: DEFAULT_MIN_SAMPLES,
            cover_tol: DEFAULT_COVER_TOL,
            warm_start: true,
            rounds: 4,
            top: 5,
            seed: 1,
            growth: region::DEFAULT_GROWTH,
            chunk: 16_384,
            cem: CemOptions::default(),
            gauss_newton: GaussNewtonOptions::default(),
            natural: NaturalOptions::default(),
        }
    }
}

impl SweepConfig {
    /// The shared search's table size when none is given (`--shared-samples`):
    /// `min_samples` where it is set below `samples`, else `samples`.
    pub fn shared_samples(&self) -> usize {
        if self.min_samples > 0 && self.min_samples < self.samples {
            self.min_samples
        } else {
            self.samples
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(Error::invalid(
                "--samples",
                format!("must be in 1..=2^24 (16777216), got {}", self.samples),
            ));
        }
        if self.rounds > MAX_ROUNDS {
            return Err(Error::invalid(
                "--rounds",
                format!("must be in 0..={MAX_ROUNDS}, got {}", self.rounds),
            ));
        }
        if self.top == 0 || self.top > MAX_TOP {
            return Err(Error::invalid(
                "--top",
                format!("must be in 1..={MAX_TOP}, got {}", self.top),
            ));
        }
        if self.chunk == 0 || self.chunk > MAX_CHUNK {
            return Err(Error::invalid(
                "chunk",
                format!("must be in 1..=2^24, got {}", self.chunk),
            ));
        }
        if !(self.cover_tol.is_finite() && self.cover_tol >= 0.0) {
            return Err(Error::invalid(
                "cover_tol",
                format!("must be finite and >= 0, got {}", self.cover_tol),
            ));
        }
        if !(self.growth.is_finite() && self.growth >= 0.0) {
            return Err(Error::invalid(
                "growth",
                format!("must be finite and >= 0, got {}", self.growth),
            ));
        }
        self.cem.validate()
    }
}

/// Where the rollouts start and end, and their timing: the same for every style.
///
/// The setup of [`Situation::default_for`]: start and goal are the means of the
/// demonstrations' starts and goals, tau the model's, dt the model's sample interval and
/// the number of steps `round(duration / dt)` (at least 1) of the nominal demonstration.
/// A situated sweep builds its setup with [`Situation::setup`] instead.
pub fn default_setup(model: &Model) -> Result<RolloutSetup> {
    Ok(Situation::default_for(model)?.setup())
}
