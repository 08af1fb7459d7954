//! Steps (i) and (ii): alignment of a demonstration to the nominal grid, and its
//! forcing targets.
//!
//! * **(i) Alignment.** Demonstration m is time-scaled by `T_n / T_m` and resampled
//!   (linear interpolation) onto the nominal uniform grid `t_c = c dt`,
//!   `dt = T_n / (C_n - 1)`, `c = 0..C_n-1`.
//! * **(ii) Targets.** `f_target(t_c) = tau dy/dt(t_c) - z_demo(t_c)` per DoF. The
//!   derivative is estimated by central differences, second-order one-sided at both ends:
//!   `dy/dt(t_0) = (-3 y_0 + 4 y_1 - y_2) / (2 dt)`, `dy/dt(t_c) = (y_{c+1} - y_{c-1}) / (2 dt)`.
//!   `z_demo` integrates eq (6), `tau dz/dt = alpha_z (beta_z (g - y_demo) - z)`, from
//!   **`z_demo(0) = 0`** (matching the rollout's initial state), exactly for
//!   piecewise-linear `y_demo` (first-order hold): with `a = alpha_z / tau`,
//!   `z_{c+1} = e^{-a dt} z_c + (g0 - g1) u_c + g1 u_{c+1}`, `u_c = a beta_z (g - y_c)`,
//!   `g0 = (1 - e^{-a dt}) / a`, `g1 = (1/dt) int_0^dt e^{-a (dt - v)} v dv`
//!   (series for small `a dt`). The goal of each demo is its last sample.

use super::Demonstration;
use crate::dmp::DmpConstants;

/// Resamples `demo`, time-scaled onto `[0, T_m]` mapped to `c = 0..cn-1`, into `[c][d]`.
pub(super) fn align(demo: &Demonstration, cn: usize) -> Vec<f64> {
    let d = demo.dofs();
    let t0 = demo.times()[0];
    let tm = demo.duration();
    let mut out = vec![0.0; cn * d];
    for c in 0..cn {
        let t = if c + 1 == cn {
            demo.times()[demo.samples() - 1]
        } else {
            t0 + tm * c as f64 / (cn - 1) as f64
        };
        demo.interpolate(t, &mut out[c * d..(c + 1) * d]);
    }
    out
}

/// Forcing targets `[d][c]` of an aligned demo `y[c][d]` on the grid `dt` with `tau`.
pub(super) fn targets(y: &[f64], dn: usize, dt: f64, k: &DmpConstants, tau: f64) -> Vec<f64> {
    let cn = y.len() / dn;
    let (az, bz) = (k.alpha_z, k.beta_z);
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
    let mut out = vec![0.0; dn * cn];
    for d in 0..dn {
        let yd = |c: usize| y[c * dn + d];
        let g = yd(cn - 1);
        let u = |c: usize| a * bz * (g - yd(c));
        let mut z = 0.0;
        for c in 0..cn {
            let ydot = if c == 0 {
                (-3.0 * yd(0) + 4.0 * yd(1) - yd(2)) / (2.0 * dt)
            } else if c + 1 == cn {
                (3.0 * yd(c) - 4.0 * yd(c - 1) + yd(c - 2)) / (2.0 * dt)
            } else {
                (yd(c + 1) - yd(c - 1)) / (2.0 * dt)
            };
            out[d * cn + c] = tau * ydot - z;
            if c + 1 < cn {
                z = phi * z + (g0 - g1) * u(c) + g1 * u(c + 1);
            }
        }
    }
    out
}
