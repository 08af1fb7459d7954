//! Validated demonstrations: the input of learning and of style inference.
//!
//! A plain type below `io` (which reads them from CSV and JSON) and `learn` (which
//! learns from them); re-exported as `sdmp::learn::{Demonstration, Demonstrations,
//! MIN_SAMPLES}`.

use crate::{Error, Result};

/// The fewest samples a demonstration may have.
pub const MIN_SAMPLES: usize = 10;

/// The shortest sample interval, s (a 1 GHz recorder). Below it the finite differences
/// `(y_{c+1} - y_c) / dt` and `/ dt^2` leave f64's range for any motion (times scaled by
/// `1e-300` gave `inf` forcing, and an SVD that "did not converge").
pub const MIN_INTERVAL: f64 = 1e-9;
/// The longest demonstration, s (about 30 years).
pub const MAX_DURATION: f64 = 1e9;
/// The largest position magnitude, in the demos' units (rad or m). Above it the
/// forcing's energy `sum f^2` overflows (a value of `1.1e300` read as the demos "being
/// the same motion").
pub const MAX_VALUE: f64 = 1e9;

/// One demonstration: sample times and positions `[c][d]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    name: String,
    dofs: usize,
    times: Vec<f64>,
    positions: Vec<f64>,
}

/// The scale checks of [`Demonstration::new`] (times and positions already finite).
fn check_scale(what: &str, times: &[f64], positions: &[f64], dofs: usize) -> Result<()> {
    let duration = times[times.len() - 1] - times[0];
    if let Some(c) = (1..times.len()).find(|&c| times[c] - times[c - 1] < MIN_INTERVAL) {
        return Err(Error::invalid(
            what,
            format!(
                "the scale of its times is too small: samples {} and {} are {:.3e} s apart \
                 (the whole demonstration {duration:.3e} s), below the shortest interval \
                 {MIN_INTERVAL:.0e} s; times are in seconds",
                c,
                c + 1,
                times[c] - times[c - 1]
            ),
        ));
    }
    if duration > MAX_DURATION {
        return Err(Error::invalid(
            what,
            format!(
                "the scale of its times is too large: it lasts {duration:.3e} s, more than \
                 {MAX_DURATION:.0e} s; times are in seconds"
            ),
        ));
    }
    if let Some(i) = positions.iter().position(|v| v.abs() > MAX_VALUE) {
        return Err(Error::invalid(
            what,
            format!(
                "the scale of its values is too large: DoF {} at sample {} is {:.3e}, \
                 beyond +-{MAX_VALUE:.0e} (positions are in rad or m)",
                i % dofs + 1,
                i / dofs + 1,
                positions[i]
            ),
        ));
    }
    Ok(())
}

impl Demonstration {
    /// Validates and builds a demonstration: at least [`MIN_SAMPLES`] samples, strictly
    /// increasing finite times, finite positions, `positions.len() = times.len() * dofs`,
    /// and a scale f64 can differentiate twice: sample intervals of at least
    /// [`MIN_INTERVAL`], a duration of at most [`MAX_DURATION`], `|positions|` at most
    /// [`MAX_VALUE`] (each refusal names the scale, before any learning).
    pub fn new(
        name: impl Into<String>,
        dofs: usize,
        times: Vec<f64>,
        positions: Vec<f64>,
    ) -> Result<Demonstration> {
        let name = name.into();
        let what = format!("demonstration \"{name}\"");
        if dofs == 0 {
            return Err(Error::invalid(&what, "no DoF columns"));
        }
        if times.len() < MIN_SAMPLES {
            return Err(Error::invalid(
                &what,
                format!(
                    "has {} samples; at least {MIN_SAMPLES} are needed",
                    times.len()
                ),
            ));
        }
        if positions.len() != times.len() * dofs {
            return Err(Error::Dimension {
                what: format!("{what} positions (samples x DoFs)"),
                expected: times.len() * dofs,
                got: positions.len(),
            });
        }
        for (c, t) in times.iter().enumerate() {
            if !t.is_finite() {
                return Err(Error::invalid(
                    &what,
                    format!("time of sample {} is not finite", c + 1),
                ));
            }
            if c > 0 && *t <= times[c - 1] {
                return Err(Error::invalid(
                    &what,
                    format!(
                        "times must increase strictly: sample {} has t = {t} after t = {}",
                        c + 1,
                        times[c - 1]
                    ),
                ));
            }
        }
        if let Some(i) = positions.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                &what,
                format!(
                    "value of DoF {} at sample {} is not finite",
                    i % dofs + 1,
                    i / dofs + 1
                ),
            ));
        }
        check_scale(&what, &times, &positions, dofs)?;
        Ok(Demonstration {
            name,
            dofs,
            times,
            positions,
        })
    }

    /// Name (file stem or JSON name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// D.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Number of samples C.
    pub fn samples(&self) -> usize {
        self.times.len()
    }

    /// Sample times, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Positions `[c][d]`.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// Positions at sample c.
    pub fn position(&self, c: usize) -> &[f64] {
        &self.positions[c * self.dofs..(c + 1) * self.dofs]
    }

    /// First sample (y0).
    pub fn y0(&self) -> &[f64] {
        self.position(0)
    }

    /// Last sample (the goal).
    pub fn goal(&self) -> &[f64] {
        self.position(self.samples() - 1)
    }

    /// Last time minus first time, s.
    pub fn duration(&self) -> f64 {
        self.times[self.samples() - 1] - self.times[0]
    }

    /// `max_d (max_c y_cd - min_c y_cd)`: the largest per-DoF range.
    pub fn range(&self) -> f64 {
        (0..self.dofs)
            .map(|d| {
                let v = self.positions.iter().skip(d).step_by(self.dofs);
                let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(*x), hi.max(*x))
                });
                hi - lo
            })
            .fold(0.0, f64::max)
    }

    /// Linear interpolation of the positions at time `t` (clamped to the sampled range) into `out`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let n = self.samples();
        let i = self.times.partition_point(|s| *s <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (a, b) = (self.position(i - 1), self.position(i));
        for d in 0..self.dofs {
            out[d] = a[d] + u * (b[d] - a[d]);
        }
    }
}

/// A validated set of demonstrations: at least 2, all with the same DoFs.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrations {
    dof_names: Vec<String>,
    demos: Vec<Demonstration>,
}

impl Demonstrations {
    /// Validates: at least 2 demonstrations, each with `dof_names.len()` DoFs, names unique.
    pub fn new(dof_names: Vec<String>, demos: Vec<Demonstration>) -> Result<Demonstrations> {
        if demos.len() < 2 {
            return Err(Error::invalid(
                "demonstrations",
                format!("got {}; at least 2 are needed", demos.len()),
            ));
        }
        if dof_names.is_empty() {
            return Err(Error::invalid("demonstrations", "no DoF names"));
        }
        for demo in &demos {
            if demo.dofs() != dof_names.len() {
                return Err(Error::Dimension {
                    what: format!("DoFs of demonstration \"{}\"", demo.name()),
                    expected: dof_names.len(),
                    got: demo.dofs(),
                });
            }
        }
        Ok(Demonstrations { dof_names, demos })
    }

    /// DoF names.
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// The demonstrations, in order.
    pub fn demos(&self) -> &[Demonstration] {
        &self.demos
    }

    /// M.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// Always false (at least 2 demos).
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// D.
    pub fn dofs(&self) -> usize {
        self.dof_names.len()
    }
}
