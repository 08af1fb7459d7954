//! Learning steps (i)-(ii) on the circle: a demonstration's steady cycles folded onto the
//! common phase grid, its phase origin, and its forcing targets.
//!
//! With a demo's period `P`, steady start `t_s` and shift `delta` (its phase at `t_s`),
//! its phase is `phi(t) = delta + 2 pi (t - t_s) / P`. A quantity `v(t)` is folded onto
//! the grid `phi_c = 2 pi c / C` by averaging over the steady cycles q = 0..Q-1:
//!
//! ```text
//! v(phi_c) = (1/Q) sum_q v(t_s + P (((phi_c - delta) mod 2 pi) / 2 pi + q))
//! ```
//!
//! **Phase origin.** By default the nominal demonstration's `delta` puts phase 0 where the
//! fundamental of its DoF of largest fundamental amplitude peaks (`delta = arg a_1`,
//! `a_1 = sum_c y(theta_c) e^{-i theta_c}`); every other demo's `delta` maximises the
//! circular cross-correlation `sum_c sum_d (y_n,d(phi_c) - mean)(y_m,d(phi_c) - mean) /
//! range_n,d^2` with the nominal's cycle (on the grid, then a parabola through the
//! neighbours). With a landmark (`--phase-origin DOF:max|min`) every demo's `delta` puts
//! phase 0 at that DoF's maximum (or minimum), refined the same way.
//!
//! **Targets** (the acceleration form, tau = P / 2 pi): `f(t) = tau^2 ydd - alpha_z
//! (beta_z (g - y) - tau yd)`, with Savitzky-Golay derivatives on the demo's uniform grid
//! ([`crate::smoothness::sg_window`]), folded onto phase.

use std::f64::consts::TAU;

use super::period::{Cycles, Uniform};
use crate::smoothness::{savitzky_golay, sg_window, SG_ORDER};
use crate::Result;

/// Folds `values[k][d]` (on `u`'s grid) onto the C-point phase grid, `[d][c]`.
pub fn fold(u: &Uniform, values: &[f64], cyc: &Cycles, delta: f64, cn: usize) -> Vec<f64> {
    let dn = u.dofs;
    let mut out = vec![0.0; dn * cn];
    for c in 0..cn {
        let theta = (TAU * c as f64 / cn as f64 - delta).rem_euclid(TAU);
        for q in 0..cyc.cycles {
            let t = cyc.start + cyc.period * (theta / TAU + q as f64);
            for d in 0..dn {
                out[d * cn + c] += u.at(values, t, d);
            }
        }
    }
    let qn = cyc.cycles as f64;
    out.iter_mut().for_each(|v| *v /= qn);
    out
}

/// `values[d][c]` of one DoF shifted: `out[c] = values[(c - s) mod C]`.
fn shifted(values: &[f64], s: usize) -> impl Fn(usize) -> f64 + '_ {
    let cn = values.len();
    move |c| values[(c + cn - s) % cn]
}

/// The parabola's peak offset through `(a, b, c)` at -1, 0, 1 (0 when not a maximum).
fn vertex(a: f64, b: f64, c: f64) -> f64 {
    let den = a - 2.0 * b + c;
    if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// The nominal cycle's shift: phase 0 at the peak of the fundamental of its DoF of
/// largest fundamental amplitude. `cycle` is `[d][c]` in local phase (delta = 0).
pub fn fundamental_shift(cycle: &[f64], dn: usize) -> f64 {
    let cn = cycle.len() / dn;
    let mut best = (0.0, 0.0);
    for d in 0..dn {
        let (mut re, mut im) = (0.0, 0.0);
        for c in 0..cn {
            let th = TAU * c as f64 / cn as f64;
            re += cycle[d * cn + c] * th.cos();
            im -= cycle[d * cn + c] * th.sin();
        }
        let amp = re.hypot(im);
        if amp > best.0 {
            best = (amp, im.atan2(re));
        }
    }
    best.1.rem_euclid(TAU)
}

/// The shift `delta` of `cycle` (local phase) that best matches `reference` (phase), both
/// `[d][c]`, by circular cross-correlation (see the module docs).
pub fn correlation_shift(reference: &[f64], cycle: &[f64], dn: usize) -> f64 {
    let cn = reference.len() / dn;
    let centred = |v: &[f64], d: usize| -> Vec<f64> {
        let row = &v[d * cn..(d + 1) * cn];
        let mean = row.iter().sum::<f64>() / cn as f64;
        row.iter().map(|x| x - mean).collect()
    };
    let mut score = vec![0.0; cn];
    for d in 0..dn {
        let r = centred(reference, d);
        let y = centred(cycle, d);
        let range = r.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
        let w = 1.0 / (range * range);
        for (s, sc) in score.iter_mut().enumerate() {
            let ys = shifted(&y, s);
            *sc += w * (0..cn).map(|c| r[c] * ys(c)).sum::<f64>();
        }
    }
    let s = (0..cn)
        .max_by(|a, b| score[*a].total_cmp(&score[*b]))
        .unwrap_or(0);
    let off = vertex(score[(s + cn - 1) % cn], score[s], score[(s + 1) % cn]);
    (TAU * (s as f64 + off) / cn as f64).rem_euclid(TAU)
}

/// The shift that puts phase 0 at DoF `d`'s maximum (`max`) or minimum of `cycle`
/// (local phase, `[d][c]`).
pub fn landmark_shift(cycle: &[f64], dn: usize, d: usize, max: bool) -> f64 {
    let cn = cycle.len() / dn;
    let sign = if max { 1.0 } else { -1.0 };
    let row: Vec<f64> = cycle[d * cn..(d + 1) * cn]
        .iter()
        .map(|v| sign * v)
        .collect();
    let c = (0..cn)
        .max_by(|a, b| row[*a].total_cmp(&row[*b]))
        .unwrap_or(0);
    let off = vertex(row[(c + cn - 1) % cn], row[c], row[(c + 1) % cn]);
    (-TAU * (c as f64 + off) / cn as f64).rem_euclid(TAU)
}

/// The forcing targets `f(t_k)` `[k][d]` on `u`'s grid for period `period` and anchor `g`.
pub fn targets(u: &Uniform, period: f64, g: &[f64], alpha_z: f64, beta_z: f64) -> Result<Vec<f64>> {
    let (n, dn) = (u.len(), u.dofs);
    let tau = period / TAU;
    let w = sg_window(u.dt).min(if n % 2 == 1 { n } else { n - 1 });
    let mut f = vec![0.0; n * dn];
    for d in 0..dn {
        let y = u.dof(d);
        let v = savitzky_golay(&y, w, SG_ORDER, 1, u.dt)?;
        let a = savitzky_golay(&y, w, SG_ORDER, 2, u.dt)?;
        for k in 0..n {
            f[k * dn + d] = tau * tau * a[k] - alpha_z * (beta_z * (g[d] - y[k]) - tau * v[k]);
        }
    }
    Ok(f)
}
