//! Learning step (i) of the rhythmic primitive, in time: a demonstration's period and the
//! start of its steady cycles.
//!
//! The demonstration is resampled (linear interpolation) onto a uniform grid at about its
//! median sample interval, ending at its last sample ([`Uniform`]); each DoF is taken
//! about its mean and divided by its range, `x_d = (y_d - mean_d) / range_d`, so that
//! every joint counts alike.
//!
//! * **Period.** The normalised autocorrelation over the overlap,
//!   `r(L) = sum_k x_k . x_{k+L} / sqrt(sum_k |x_k|^2 sum_k |x_{k+L}|^2)`, for lags up to
//!   3/4 of the demonstration (on a grid decimated to at most [`COARSE_SAMPLES`] points).
//!   After its main lobe (the first lag with `r < 0.5`), the period is the first local maximum
//!   within 0.1 of the highest one (and at least 0.5; none: "no detectable period"),
//!   refined by a parabola through its neighbours, then to sub-sample precision by
//!   minimising the cycle-to-cycle mismatch `E(P) = mean_t sum_q |x(t + q P) - x(t)|^2`
//!   over the steady cycles (golden section on +-5 %).
//! * **Steady start** (the start transient: a standing start, a first step). With
//!   `--skip-cycles K` it is `K P`. By default it is detected in whole cycles from the
//!   first sample: cycle k is compared with the last whole cycle, `e_k` the RMS of
//!   `x(t + lag) - x(t)` over its samples and joints; the leading cycles with
//!   `e_k > max(0.02, 2 min e)` are left out (2 % of each joint's range, or twice the
//!   demo's steadiest cycle-to-cycle difference). Inside the first kept cycle the start is
//!   then refined at sub-cycle resolution by the phase-aligned deviation from the last
//!   cycle (a fade-in ending mid-cycle): `m(t)`, the RMS over `[t, t + P/10]` every `P/40`,
//!   and the start is the first t after which `m <= max(0.01, 2 m_25)` in that cycle
//!   (`m_25` its lower quartile), leaving at least 1.5 periods. It is found only in demos
//!   of at least three whole cycles; a shorter demo has none.
//! * The cycles used are the whole periods that fit after the steady start (at least 1).
//!
//! A demonstration of fewer than 1.5 periods, or with no period, or without a whole
//! steady cycle, is an error naming it.

use crate::demo::Demonstration;
use crate::{Error, Result};

/// The largest number of points of the autocorrelation's grid (decimated above it).
pub const COARSE_SAMPLES: usize = 800;

/// RMS cycle-to-cycle difference (fraction of each joint's range) below which cycles are steady.
pub const STEADY_MISMATCH: f64 = 0.02;

/// A demonstration on a uniform grid `t_k = k dt` from its first sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Uniform {
    /// Sample interval, s (the demonstration's median, adjusted to end at its last sample).
    pub dt: f64,
    /// DoFs D.
    pub dofs: usize,
    /// Positions `[k][d]`.
    pub y: Vec<f64>,
}

impl Uniform {
    /// Resamples `demo` at its median sample interval.
    pub fn of(demo: &Demonstration) -> Uniform {
        let t = demo.times();
        let mut gaps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        // the median interval, adjusted so that the grid ends at the last sample
        let n = (demo.duration() / gaps[gaps.len() / 2]).round().max(1.0) as usize + 1;
        let dt = demo.duration() / (n - 1) as f64;
        let dn = demo.dofs();
        let mut y = vec![0.0; n * dn];
        for k in 0..n {
            demo.interpolate(t[0] + k as f64 * dt, &mut y[k * dn..(k + 1) * dn]);
        }
        Uniform { dt, dofs: dn, y }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.y.len() / self.dofs
    }

    /// Whether it has no samples.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        (self.len() - 1) as f64 * self.dt
    }

    /// Column d.
    pub fn dof(&self, d: usize) -> Vec<f64> {
        self.y.iter().skip(d).step_by(self.dofs).copied().collect()
    }

    /// Linear interpolation of `values[k][d]` (this grid) at time t (clamped to the ends).
    pub fn at(&self, values: &[f64], t: f64, d: usize) -> f64 {
        let n = self.len();
        let u = (t / self.dt).clamp(0.0, (n - 1) as f64);
        let k = (u.floor() as usize).min(n.saturating_sub(2));
        let b = u - k as f64;
        let dn = self.dofs;
        values[k * dn + d] * (1.0 - b) + values[((k + 1).min(n - 1)) * dn + d] * b
    }

    /// Each DoF about its mean over all samples, divided by its range (0 for a still DoF).
    fn normalised(&self) -> Vec<f64> {
        let (n, dn) = (self.len(), self.dofs);
        let mut x = self.y.clone();
        for d in 0..dn {
            let col = self.dof(d);
            let mean = col.iter().sum::<f64>() / n as f64;
            let (lo, hi) = col
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let r = hi - lo;
            for k in 0..n {
                x[k * dn + d] = if r > 1e-12 {
                    (x[k * dn + d] - mean) / r
                } else {
                    0.0
                };
            }
        }
        x
    }
}

/// A demonstration's period and steady cycles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycles {
    /// Period, s.
    pub period: f64,
    /// Steady start, s from the first sample.
    pub start: f64,
    /// Whole steady cycles used (>= 1).
    pub cycles: usize,
}

fn refuse(name: &str, message: String) -> Error {
    Error::invalid(format!("demonstration \"{name}\""), message)
}

/// The period and steady cycles of `demo` (see the module docs); `skip` is `--skip-cycles`.
pub fn cycles(demo: &Demonstration, u: &Uniform, skip: Option<usize>) -> Result<Cycles> {
    let name = demo.name();
    let x = u.normalised();
    let p0 = coarse_period(u, &x).ok_or_else(|| {
        refuse(name, "has no detectable period (its autocorrelation has no clear repeat within its first 3/4; is it periodic, with at least 1.5 cycles?)".into())
    })?;
    let total = u.duration();
    if total < 1.5 * p0 {
        return Err(refuse(
            name,
            format!("has {:.2} cycles of period {p0:.3} s (its duration {total:.3} s); at least 1.5 are needed", total / p0),
        ));
    }
    let start = match skip {
        Some(k) => k as f64 * p0,
        None => steady_start(u, &x, p0),
    };
    let period = refine(u, &x, p0, start);
    let cycles = ((total - start) / period + 1e-6).floor() as usize;
    if cycles < 1 {
        return Err(refuse(
            name,
            format!("has no whole steady cycle after its start transient of {start:.3} s (period {period:.3} s, duration {total:.3} s); lower --skip-cycles"),
        ));
    }
    Ok(Cycles {
        period,
        start,
        cycles,
    })
}

/// The coarse period from the autocorrelation (see the module docs), or none.
fn coarse_period(u: &Uniform, x: &[f64]) -> Option<f64> {
    let (n, dn) = (u.len(), u.dofs);
    let step = n.div_ceil(COARSE_SAMPLES).max(1);
    let xs: Vec<&[f64]> = (0..n)
        .step_by(step)
        .map(|k| &x[k * dn..(k + 1) * dn])
        .collect();
    let m = xs.len();
    let sq: Vec<f64> = xs.iter().map(|v| v.iter().map(|a| a * a).sum()).collect();
    let mut prefix = vec![0.0; m + 1];
    for k in 0..m {
        prefix[k + 1] = prefix[k] + sq[k];
    }
    let lmax = m * 3 / 4;
    let mut r = vec![0.0; lmax + 1];
    for (l, rl) in r.iter_mut().enumerate().skip(1) {
        let dot: f64 = (0..m - l)
            .map(|k| xs[k].iter().zip(xs[k + l]).map(|(a, b)| a * b).sum::<f64>())
            .sum();
        let den = (prefix[m - l] * (prefix[m] - prefix[l])).sqrt();
        *rl = if den > 0.0 { dot / den } else { 0.0 };
    }
    let lobe = (1..=lmax).find(|&l| r[l] < 0.5)?;
    let peaks: Vec<usize> = (lobe.max(1)..lmax)
        .filter(|&l| r[l] >= r[l - 1] && r[l] >= r[l + 1] && r[l] >= 0.5)
        .collect();
    let best = peaks
        .iter()
        .map(|&l| r[l])
        .fold(f64::NEG_INFINITY, f64::max);
    let l = *peaks.iter().find(|&&l| r[l] >= best - 0.1)?;
    let (a, b, c) = (r[l - 1], r[l], r[l + 1]);
    let den = a - 2.0 * b + c;
    let off = if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Some((l as f64 + off) * step as f64 * u.dt)
}

/// `mean_t |x(t + lag) - x(t)|^2 / D` over the samples `t in [from, to]` (on the grid).
fn mismatch(u: &Uniform, x: &[f64], lag: f64, from: f64, to: f64) -> Option<f64> {
    let dn = u.dofs;
    let (k0, k1) = ((from / u.dt).ceil() as usize, (to / u.dt).floor() as usize);
    if k1 < k0 || to + lag > u.duration() + 1e-9 {
        return None;
    }
    let mut s = 0.0;
    for k in k0..=k1 {
        let t = k as f64 * u.dt;
        for d in 0..dn {
            s += (u.at(x, t + lag, d) - x[k * dn + d]).powi(2);
        }
    }
    Some(s / ((k1 - k0 + 1) * dn) as f64)
}

/// The detected steady start (see the module docs): whole cycles, then the first kept one
/// at sub-cycle resolution ([`refine_start`]).
fn steady_start(u: &Uniform, x: &[f64], p: f64) -> f64 {
    let whole = (u.duration() / p + 1e-9).floor() as usize;
    if whole < 3 {
        return 0.0;
    }
    // e_k: cycle k against the last whole cycle, RMS per joint and sample (of its range)
    let e: Vec<f64> = (0..whole - 1)
        .map(|k| {
            let lag = (whole - 1 - k) as f64 * p;
            mismatch(u, x, lag, k as f64 * p, (k + 1) as f64 * p).map_or(f64::INFINITY, f64::sqrt)
        })
        .collect();
    // the steadiest comparison's level: with few cycles a median would be the transient's
    let bar = STEADY_MISMATCH.max(2.0 * e.iter().copied().fold(f64::INFINITY, f64::min));
    let k = e.iter().position(|v| *v <= bar).unwrap_or(whole - 1);
    if k + 1 >= whole {
        return k as f64 * p;
    }
    refine_start(u, x, p, k, whole)
}

/// The steady start inside the first kept whole cycle k (compared with the last whole
/// cycle, `lag = (W - 1 - k) P`): the windowed mismatch `m(t)`, RMS over `[t, t + P/10]`
/// every `P/40`, and the first t after which `m <= max(STEADY_MISMATCH / 2, 2 m_25)`
/// within the cycle (`m_25` its lower quartile: the cycle's steady level even where a
/// fade-in covers half of it); never leaving fewer than 1.5 periods.
fn refine_start(u: &Uniform, x: &[f64], p: f64, k: usize, whole: usize) -> f64 {
    let lag = (whole - 1 - k) as f64 * p;
    let (t0, w, h) = (k as f64 * p, p / 10.0, p / 40.0);
    let m: Vec<f64> = (0..=36)
        .map(|i| {
            let t = t0 + i as f64 * h;
            mismatch(u, x, lag, t, t + w).map_or(f64::INFINITY, f64::sqrt)
        })
        .collect();
    let mut sorted = m.clone();
    sorted.sort_by(f64::total_cmp);
    let bar = (0.5 * STEADY_MISMATCH).max(2.0 * sorted[sorted.len() / 4]);
    let last_bad = m.iter().rposition(|v| *v > bar);
    let start = last_bad.map_or(t0, |i| t0 + (i + 1) as f64 * h);
    start.min(u.duration() - 1.5 * p).max(t0)
}

/// The period minimising the cycle-to-cycle mismatch of the steady part, within +-5 % of `p0`.
fn refine(u: &Uniform, x: &[f64], p0: f64, start: f64) -> f64 {
    let total = u.duration();
    // the same lags q = 1..=qmax for every candidate, each leaving a quarter period
    let qmax = ((total - start - 0.25 * p0) / (1.05 * p0)).floor();
    if qmax < 1.0 {
        return p0;
    }
    let energy = |p: f64| -> f64 {
        (1..=qmax as usize)
            .map(|q| {
                let lag = q as f64 * p;
                mismatch(u, x, lag, start, total - lag).unwrap_or(0.0)
            })
            .sum()
    };
    let (mut a, mut b) = (0.95 * p0, 1.05 * p0);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (energy(c), energy(d));
    for _ in 0..40 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = energy(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = energy(d);
        }
    }
    0.5 * (a + b)
}
