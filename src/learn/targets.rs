//! Steps (i) and (ii): alignment of a demonstration to the nominal grid, and its
//! forcing targets.
//!
//! * **(i) Alignment.** Demonstration m is time-scaled by `T_n / T_m` and resampled
//!   (linear interpolation) onto the nominal uniform grid `t_c = c dt`,
//!   `dt = T_n / (C_n - 1)`, `c = 0..C_n-1`.
//! * **(ii) Targets.** The derivatives of the aligned demo are Savitzky-Golay estimates
//!   (cubic, window [`derivative_window`]: at least 7 samples spanning
//!   [`DERIVATIVE_SPAN`] of nominal time), which average out encoder noise and
//!   quantisation where raw differences would amplify it (see [`crate::smoothness`]).
//!   The goal of each demo is its last sample, y0 its first.
//!   - **Acceleration form** (default): `f_target = tau^2 d2y/dt2 - alpha_z (beta_z (g - y)
//!     - tau dy/dt) + alpha_z beta_z (g - y0) w(x)` (`w` the start weight,
//!     [`crate::dmp::StartTerm`]), so that
//!     `tau dz/dt = alpha_z (beta_z (g - y) - z) - alpha_z beta_z (g - y0) w(x) + f_target`
//!     with `z = tau dy/dt` reproduces the demo. At a start from rest `f_target(0) = 0`.
//!   - **Paper form**: `f_target(t_c) = tau dy/dt(t_c) - z_demo(t_c)`, where `z_demo`
//!     integrates eq (6), `tau dz/dt = alpha_z (beta_z (g - y_demo) - z)`, from
//!     **`z_demo(0) = 0`** (matching the rollout's initial state), exactly for
//!     piecewise-linear `y_demo` (first-order hold): with `a = alpha_z / tau`,
//!     `z_{c+1} = e^{-a dt} z_c + (g0 - g1) u_c + g1 u_{c+1}`, `u_c = a beta_z (g - y_c)`,
//!     `g0 = (1 - e^{-a dt}) / a`, `g1 = (1/dt) int_0^dt e^{-a (dt - v)} v dv`
//!     (series for small `a dt`).

use super::Demonstration;
use crate::dmp::{DmpConstants, DmpForm};
use crate::smoothness::savitzky_golay;
use crate::Result;

/// Resamples `demo`, time-scaled onto `[0, T_m]` mapped to `c = 0..cn-1`, into `[c][d]`:
/// linearly, or by its natural cubic spline ([`super::spline`]) when the demo is
/// [`coarse`] against the grid.
pub(super) fn align(demo: &Demonstration, cn: usize) -> Vec<f64> {
    let d = demo.dofs();
    let t0 = demo.times()[0];
    let tm = demo.duration();
    let spline = coarse(demo, cn).then(|| super::spline::NaturalSpline::new(demo));
    let mut out = vec![0.0; cn * d];
    for c in 0..cn {
        let t = if c + 1 == cn {
            demo.times()[demo.samples() - 1]
        } else {
            t0 + tm * c as f64 / (cn - 1) as f64
        };
        let o = &mut out[c * d..(c + 1) * d];
        match &spline {
            Some(s) => s.eval(t, o),
            None => demo.interpolate(t, o),
        }
    }
    out
}

/// Whether `demo` has fewer than half the `cn` samples of the grid (a 50 Hz recording
/// beside 400 Hz ones): its spacing is then more than two grid samples, and linear
/// interpolation's kinks reach the derivative estimate (see [`super::spline`]). Demos
/// within 2x of the grid (every built-in set: the strikes' shortest has 187 samples
/// against the nominal's 323) are interpolated linearly, as before.
pub(super) fn coarse(demo: &Demonstration, cn: usize) -> bool {
    demo.samples() >= 3 && 2 * demo.samples() < cn
}

/// The most samples of the learning grid (the nominal demo's samples, capped) and of a
/// demonstration's reconstruction figures ([`super::reconstruct`]): a denser demo (a
/// 1 MHz recorder) is resampled onto a uniform grid of this many samples first, so the derivative filter, whose window is a time span
/// counted in samples, costs O(rows) to resample plus a bounded filter, not O(rows x
/// window).
pub const MAX_GRID: usize = 20_001;

/// `demo` on a uniform grid of `cn` samples over its own duration (by [`align`]), or
/// `demo` itself when it has at most `cn` samples.
pub(super) fn bounded(
    demo: &Demonstration,
    cn: usize,
) -> Result<std::borrow::Cow<'_, Demonstration>> {
    if demo.samples() <= cn {
        return Ok(std::borrow::Cow::Borrowed(demo));
    }
    let t0 = demo.times()[0];
    let tm = demo.duration();
    let times = (0..cn)
        .map(|c| t0 + tm * c as f64 / (cn - 1) as f64)
        .collect();
    Demonstration::new(demo.name(), demo.dofs(), times, align(demo, cn))
        .map(std::borrow::Cow::Owned)
}

/// Time span of the Savitzky-Golay derivative window, s of nominal time.
pub const DERIVATIVE_SPAN: f64 = 0.03;

/// The odd window (samples) of the derivative estimate at grid spacing `dt`: at least 7
/// samples and [`DERIVATIVE_SPAN`], at most the samples available.
pub(crate) fn derivative_window(dt: f64, samples: usize) -> usize {
    let w = ((DERIVATIVE_SPAN / dt).ceil() as usize).max(7);
    let w = if w.is_multiple_of(2) { w + 1 } else { w };
    let cap = if samples % 2 == 1 {
        samples
    } else {
        samples - 1
    };
    w.min(cap)
}

/// The start velocity `dy/dt(0)` per DoF of an aligned demo `y[c][d]` on the grid `dt`
/// (nominal time): the Savitzky-Golay estimate the acceleration-form targets use, so a
/// rollout starting from `z(0) = tau dy/dt(0)` starts where the targets do.
pub(super) fn start_velocity(y: &[f64], dn: usize, dt: f64) -> Vec<f64> {
    let cn = y.len() / dn;
    let w = derivative_window(dt, cn);
    (0..dn)
        .map(|d| {
            let yd: Vec<f64> = (0..cn).map(|c| y[c * dn + d]).collect();
            savitzky_golay(&yd, w, 3, 1, dt).map_or(0.0, |v| v[0])
        })
        .collect()
}

/// Forcing targets `[d][c]` of an aligned demo `y[c][d]` on the grid `dt` with `tau`, in
/// the form of `k` (see the module docs).
pub(super) fn targets(y: &[f64], dn: usize, dt: f64, k: &DmpConstants, tau: f64) -> Vec<f64> {
    let cn = y.len() / dn;
    let (az, bz) = (k.alpha_z, k.beta_z);
    let w = derivative_window(dt, cn);
    let mut out = vec![0.0; dn * cn];
    for d in 0..dn {
        let yd: Vec<f64> = (0..cn).map(|c| y[c * dn + d]).collect();
        // cn >= MIN_SAMPLES >= 10 > w when w is capped: the filter cannot fail
        let v = savitzky_golay(&yd, w, 3, 1, dt).unwrap_or_else(|_| vec![0.0; cn]);
        let g = yd[cn - 1];
        match k.form {
            DmpForm::Acceleration => {
                let a = savitzky_golay(&yd, w, 3, 2, dt).unwrap_or_else(|_| vec![0.0; cn]);
                for c in 0..cn {
                    let w = k.start_weight(c as f64 * dt, tau);
                    out[d * cn + c] = tau * tau * a[c] - az * (bz * (g - yd[c]) - tau * v[c])
                        + az * bz * (g - yd[0]) * w;
                }
            }
            DmpForm::Paper => {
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
                let u = |c: usize| a * bz * (g - yd[c]);
                let mut z = 0.0;
                for c in 0..cn {
                    out[d * cn + c] = tau * v[c] - z;
                    if c + 1 < cn {
                        z = phi * z + (g0 - g1) * u(c) + g1 * u(c + 1);
                    }
                }
            }
        }
    }
    out
}
