//! Smoothness of a sampled motion, measured the way a controller would judge it.
//!
//! Three figures, each per joint, the worst joint counting:
//!
//! * **start speed** `|q̇(0)|`, from the motion's own velocity samples;
//! * **acceleration ripple** `rho_d = RMS(a_d - SG(a_d)) / RMS(a_d)`, where
//!   `a_k = (q̇_{k+1} - q̇_k) / dt_k` differences the velocity samples and `SG` is a
//!   Savitzky-Golay smoother (cubic, window [`sg_window`]); high-frequency content of the
//!   acceleration (ringing, ripple at the kernel spacing) shows up here, a smooth
//!   acceleration profile gives `rho ~ 0`;
//! * **peak acceleration** `max_k |a_dk|`, compared with a demonstration's peak, where the
//!   demonstration's acceleration is the Savitzky-Golay second derivative of its positions
//!   (same window), ignoring the first and last [`EDGE_FRACTION`] of its samples.
//!
//! **Start and jerk** ([`jerk_figures`], of positions, so that a demonstration and a
//! rollout are measured by the same estimator): the Savitzky-Golay second and third
//! derivatives (cubic, window [`jerk_window`]: odd, at least [`SG_MIN_WINDOW`] samples and
//! [`JERK_SPAN`] of time) give the start acceleration `|q̈(0)|`, the first jerk `|q⃛(0)|`
//! and the peak jerk; the **jerk ripple** is
//!
//! ```text
//! rho_j = RMS_k(j_k - S(j)_k) / RMS_k(j_k)
//! ```
//!
//! with `S` the cubic Savitzky-Golay smoother of window [`sg_window`] (spanning
//! [`SG_SPAN`] = 50 ms, three kernel spacings of the built-in sets): a jerk that swings
//! from one kernel to the next (ripple at about the kernel spacing, 10-20 ms) leaves a
//! residual (a 15 ms wiggle as large as the jerk shows as `rho_j ~ 0.16` at 2.5 ms, the
//! jerk window passing part of it; the built-in swings' reproductions measure 0.37 on
//! 50 kernels, 0.019 on the 100 that the learner's smoothness rule gives smooth demos,
//! [`crate::learn::KernelConfig`]), a jerk that follows the motion's own time scale
//! almost none (the built-in demos: 0.026 median). The rule measures the demos with this
//! figure: on encoder-quantised recordings (the built-in strikes) the jerk is noise and
//! `rho_j ~ 1`. The estimator's floor is ~0.003 on positions of order 1.
//!
//! **Savitzky-Golay.** On a window of `w = 2m + 1` uniform samples the least-squares
//! polynomial of degree `p` has, at offset `i` from the centre, the value
//! `sum_k c_ik y_k` with `C = V (V^T V)^{-1} V^T`, `V_kl = (k - m)^l`; its r-th derivative
//! at the centre is `r! / dt^r` times row `r` of `(V^T V)^{-1} V^T`. At the edges the
//! first and last window's polynomial is evaluated at the edge samples (scipy's
//! `mode = "interp"`).

use crate::{Error, Result};

/// Polynomial order of the Savitzky-Golay filters.
pub const SG_ORDER: usize = 3;

/// Span of the Savitzky-Golay window, s.
pub const SG_SPAN: f64 = 0.05;

/// Fewest samples in a Savitzky-Golay window.
pub const SG_MIN_WINDOW: usize = 7;

/// Fraction of samples ignored at each end of a demonstration's acceleration peak.
pub const EDGE_FRACTION: f64 = 0.02;

/// The odd window length (samples) spanning at least [`SG_SPAN`] at sample interval `dt`,
/// and at least [`SG_MIN_WINDOW`].
pub fn sg_window(dt: f64) -> usize {
    let n = (SG_SPAN / dt).ceil().max(SG_MIN_WINDOW as f64) as usize;
    if n.is_multiple_of(2) {
        n + 1
    } else {
        n
    }
}

/// Savitzky-Golay filter of polynomial order `order` on an odd window `w`: the `deriv`-th
/// derivative (0: smoothed values) of `y` sampled uniformly at `dt`.
pub fn savitzky_golay(
    y: &[f64],
    w: usize,
    order: usize,
    deriv: usize,
    dt: f64,
) -> Result<Vec<f64>> {
    if w.is_multiple_of(2) || w <= order || deriv > order {
        return Err(Error::invalid(
            "Savitzky-Golay filter",
            format!(
                "window {w} must be odd and longer than the order {order} >= derivative {deriv}"
            ),
        ));
    }
    if y.len() < w {
        return Err(Error::invalid(
            "Savitzky-Golay filter",
            format!("{} samples are fewer than the window {w}", y.len()),
        ));
    }
    let m = (w / 2) as f64;
    let p = order + 1;
    // (V^T V)^{-1} V^T, p x w, with V_kl = (k - m)^l
    let v = nalgebra::DMatrix::from_fn(w, p, |k, l| (k as f64 - m).powi(l as i32));
    let vtv = v.transpose() * &v;
    let inv = vtv
        .try_inverse()
        .ok_or_else(|| Error::invalid("Savitzky-Golay filter", "singular normal equations"))?;
    let proj = inv * v.transpose(); // p x w: polynomial coefficients from a window
    let fact: f64 = (1..=deriv).map(|k| k as f64).product();
    let scale = fact / dt.powi(deriv as i32);
    // derivative of sum_l a_l u^l at u (sample units)
    let eval = |coef: &[f64], u: f64| -> f64 {
        (deriv..p)
            .map(|l| {
                let falling: f64 = (0..deriv).map(|r| (l - r) as f64).product();
                coef[l] * falling * u.powi((l - deriv) as i32)
            })
            .sum::<f64>()
            / fact
    };
    let coeffs = |start: usize| -> Vec<f64> {
        (0..p)
            .map(|l| (0..w).map(|k| proj[(l, k)] * y[start + k]).sum())
            .collect()
    };
    let n = y.len();
    let half = w / 2;
    let mut out = vec![0.0; n];
    let first = coeffs(0);
    for (i, o) in out.iter_mut().enumerate().take(half) {
        *o = scale * eval(&first, i as f64 - m);
    }
    let last = coeffs(n - w);
    for (i, o) in out.iter_mut().enumerate().skip(n - half) {
        *o = scale * eval(&last, (i - (n - w)) as f64 - m);
    }
    for i in half..n - half {
        // centre of the window: only the deriv-th coefficient survives
        let c: f64 = (0..w).map(|k| proj[(deriv, k)] * y[i - half + k]).sum();
        out[i] = scale * c;
    }
    Ok(out)
}

/// The smoothness figures of one motion (see the module docs), the worst joint counting.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Smoothness {
    /// `max_d |q̇_d(0)|`.
    pub start_speed: f64,
    /// `max_d rho_d`, the acceleration ripple.
    pub ripple: f64,
    /// `max_{k,d} |a_kd|`, the peak of the differenced velocities.
    pub peak_acceleration: f64,
}

/// Measures a motion sampled at uniform `dt` with `dofs` joints: `velocities[k][d]`.
pub fn measure(velocities: &[f64], dofs: usize, dt: f64) -> Result<Smoothness> {
    let n = velocities.len() / dofs.max(1);
    if dofs == 0 || n < 3 || !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "smoothness",
            "needs at least 3 samples, 1 DoF and dt > 0",
        ));
    }
    let w = sg_window(dt).min(if (n - 1) % 2 == 1 { n - 1 } else { n - 2 });
    let mut out = Smoothness {
        start_speed: 0.0,
        ripple: 0.0,
        peak_acceleration: 0.0,
    };
    for d in 0..dofs {
        let v: Vec<f64> = (0..n).map(|k| velocities[k * dofs + d]).collect();
        out.start_speed = out.start_speed.max(v[0].abs());
        let a: Vec<f64> = v.windows(2).map(|p| (p[1] - p[0]) / dt).collect();
        out.peak_acceleration = a.iter().fold(out.peak_acceleration, |m, x| m.max(x.abs()));
        if w > SG_ORDER && a.len() >= w {
            let s = savitzky_golay(&a, w, SG_ORDER, 0, dt)?;
            let rms = |it: &mut dyn Iterator<Item = f64>| -> f64 {
                let (ss, c) = it.fold((0.0, 0usize), |(ss, c), x| (ss + x * x, c + 1));
                (ss / c.max(1) as f64).sqrt()
            };
            let num = rms(&mut a.iter().zip(&s).map(|(x, y)| x - y));
            let den = rms(&mut a.iter().copied());
            if den > 0.0 {
                out.ripple = out.ripple.max(num / den);
            }
        }
    }
    Ok(out)
}

/// The peak `|q̈|` of a demonstration sampled at uniform `dt`: the Savitzky-Golay second
/// derivative of its positions `[k][d]`, ignoring the first and last [`EDGE_FRACTION`].
pub fn demo_peak_acceleration(positions: &[f64], dofs: usize, dt: f64) -> Result<f64> {
    let n = positions.len() / dofs.max(1);
    let w = sg_window(dt);
    if dofs == 0 || n < w {
        return Err(Error::invalid(
            "smoothness",
            format!("a demonstration needs at least {w} samples"),
        ));
    }
    let skip = (EDGE_FRACTION * n as f64).ceil() as usize;
    let mut peak: f64 = 0.0;
    for d in 0..dofs {
        let q: Vec<f64> = (0..n).map(|k| positions[k * dofs + d]).collect();
        let a = savitzky_golay(&q, w, SG_ORDER, 2, dt)?;
        for v in &a[skip..n - skip] {
            peak = peak.max(v.abs());
        }
    }
    Ok(peak)
}

/// Time span of the jerk estimate's window, s (see the module docs).
pub const JERK_SPAN: f64 = 0.02;

/// The odd window (samples) of the jerk estimate at sample interval `dt`: at least
/// [`SG_MIN_WINDOW`] samples and [`JERK_SPAN`].
pub fn jerk_window(dt: f64) -> usize {
    let w = ((JERK_SPAN / dt).ceil() as usize).max(SG_MIN_WINDOW);
    if w.is_multiple_of(2) {
        w + 1
    } else {
        w
    }
}

/// The start and jerk figures of one motion (see the module docs), the worst joint
/// counting (each a maximum over the joints).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JerkFigures {
    /// `max_d |q̈_d(0)|`, units/s^2.
    pub start_acceleration: f64,
    /// `max_d |q⃛_d(0)|`, units/s^3.
    pub first_jerk: f64,
    /// `max_{k,d} |q⃛_dk|`, units/s^3.
    pub peak_jerk: f64,
    /// `max_d rho_j,d`, the jerk ripple.
    pub ripple: f64,
}

/// The start and jerk figures of positions `[k][d]` sampled uniformly at `dt`.
pub fn jerk_figures(positions: &[f64], dofs: usize, dt: f64) -> Result<JerkFigures> {
    let n = positions.len() / dofs.max(1);
    let wj = jerk_window(dt);
    let ws = sg_window(dt);
    if dofs == 0 || !(dt.is_finite() && dt > 0.0) || n < wj.max(ws) {
        return Err(Error::invalid(
            "jerk",
            format!("needs at least {} samples, 1 DoF and dt > 0", wj.max(ws)),
        ));
    }
    let mut out = JerkFigures {
        start_acceleration: 0.0,
        first_jerk: 0.0,
        peak_jerk: 0.0,
        ripple: 0.0,
    };
    for d in 0..dofs {
        let q: Vec<f64> = (0..n).map(|k| positions[k * dofs + d]).collect();
        let a = savitzky_golay(&q, wj, SG_ORDER, 2, dt)?;
        let j = savitzky_golay(&q, wj, SG_ORDER, 3, dt)?;
        out.start_acceleration = out.start_acceleration.max(a[0].abs());
        out.first_jerk = out.first_jerk.max(j[0].abs());
        out.peak_jerk = j.iter().fold(out.peak_jerk, |m, x| m.max(x.abs()));
        let s = savitzky_golay(&j, ws, SG_ORDER, 0, dt)?;
        let rms = |v: &mut dyn Iterator<Item = f64>| {
            let (ss, c) = v.fold((0.0, 0usize), |(ss, c), x| (ss + x * x, c + 1));
            (ss / c.max(1) as f64).sqrt()
        };
        let num = rms(&mut j.iter().zip(&s).map(|(x, y)| x - y));
        let den = rms(&mut j.iter().copied());
        if den > 0.0 {
            out.ripple = out.ripple.max(num / den);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sg_is_exact_on_cubics() {
        let dt = 0.01;
        let y: Vec<f64> = (0..50)
            .map(|k| {
                let t = k as f64 * dt;
                1.0 + 2.0 * t - 3.0 * t * t + 4.0 * t * t * t
            })
            .collect();
        let s0 = savitzky_golay(&y, 9, 3, 0, dt).unwrap();
        let s2 = savitzky_golay(&y, 9, 3, 2, dt).unwrap();
        for k in 0..50 {
            let t = k as f64 * dt;
            assert!((s0[k] - y[k]).abs() < 1e-10);
            assert!((s2[k] - (-6.0 + 24.0 * t)).abs() < 1e-7, "{k}: {}", s2[k]);
        }
    }

    /// A cubic has a constant jerk (no ripple) and known start values; a jerk ripple at a
    /// kernel spacing of 15 ms is seen. Tolerances: the projection rows of
    /// [`savitzky_golay`] sum to zero only to ~1e-10 (the inverse of `V^T V`), which on
    /// positions of order 1 at dt = 2.5 ms shows as 0.3 % of the third derivative and a
    /// ripple floor of 0.0033 (measured); demos and rollouts go through the same estimator.
    #[test]
    fn jerk_figures_of_a_cubic_and_of_a_rippled_motion() {
        let dt = 0.0025;
        let n = 300;
        let q: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                0.1 + 0.5 * t + 0.7 * t * t + 2.0 * t * t * t
            })
            .collect();
        let f = jerk_figures(&q, 1, dt).unwrap();
        assert!((f.start_acceleration - 1.4).abs() < 1e-3, "{f:?}");
        assert!((f.first_jerk - 12.0).abs() < 0.1, "{f:?}");
        assert!((f.peak_jerk - 12.0).abs() < 0.1, "{f:?}");
        assert!(f.ripple < 0.005, "{f:?}");
        let w = 2.0 * std::f64::consts::PI / 0.015;
        let wiggle = |amp: f64| -> f64 {
            let y: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(k, y)| y + amp * 12.0 / w.powi(3) * (w * k as f64 * dt).sin())
                .collect();
            jerk_figures(&y, 1, dt).unwrap().ripple
        };
        let (weak, strong) = (wiggle(0.2), wiggle(1.0));
        // measured 0.033 and 0.163: the 20 ms jerk window passes part of a 15 ms wiggle
        assert!(
            weak > 0.02 && strong > 0.1 && strong > 3.0 * weak,
            "{weak} {strong}"
        );
    }

    #[test]
    fn ripple_sees_a_superposed_oscillation() {
        let dt = 0.002;
        let n = 500;
        let smooth: Vec<f64> = (0..n).map(|k| (k as f64 * dt * 3.0).sin()).collect();
        let m = measure(&smooth, 1, dt).unwrap();
        assert!(m.ripple < 1e-3, "{}", m.ripple);
        let rough: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                (t * 3.0).sin() + 0.01 * (t * 2.0 * std::f64::consts::PI / 0.02).sin()
            })
            .collect();
        let m = measure(&rough, 1, dt).unwrap();
        assert!(m.ripple > 0.5, "{}", m.ripple);
    }
}
