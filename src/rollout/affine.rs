//! The affine form of a constant-style rollout, `y_k(s) = base_k + gain_k s`:
//! [`AffineRollout`] and [`affine`] that builds it (f64).

use crate::model::Model;
use crate::{Error, Result};

/// A constant-style rollout written as `y_k(s) = base[k][d] + sum_j gain[k][d][j] s_j`.
///
/// Exact (to f64 round-off) because the FOH recursion is linear in (e, z, f) and f is
/// linear in s. With [`crate::dmp::ForcingScale::GoalOffset`], `k_d` is folded into `gain`.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineRollout {
    /// D.
    pub dofs: usize,
    /// J.
    pub styles: usize,
    /// Number of steps; `steps + 1` samples.
    pub steps: usize,
    /// Step, s.
    pub dt: f64,
    /// The rollout with s = 0, `[k][d]`.
    pub base: Vec<f64>,
    /// d y_k,d / d s_j, `[k][d][j]`.
    pub gain: Vec<f64>,
}

impl AffineRollout {
    /// `base[k][d]`.
    pub fn base(&self, k: usize, d: usize) -> f64 {
        self.base[k * self.dofs + d]
    }

    /// `gain[k][d][j]`.
    pub fn gain(&self, k: usize, d: usize, j: usize) -> f64 {
        self.gain[(k * self.dofs + d) * self.styles + j]
    }

    /// Positions `[k][d]` for style s.
    pub fn eval(&self, s: &[f64]) -> Vec<f64> {
        let mut out = self.base.clone();
        for (i, o) in out.iter_mut().enumerate() {
            let g = &self.gain[i * self.styles..(i + 1) * self.styles];
            *o += g.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
        }
        out
    }
}

/// The affine form of the rollout from `y0` to `goal` with `tau`, `dt`, `steps` (f64).
pub fn affine(
    model: &Model,
    y0: &[f64],
    goal: &[f64],
    tau: f64,
    dt: f64,
    steps: usize,
) -> Result<AffineRollout> {
    let (dn, jn) = (model.dofs(), model.n_styles());
    if y0.len() != dn || goal.len() != dn {
        return Err(Error::Dimension {
            what: "start/goal".into(),
            expected: dn,
            got: y0.len().min(goal.len()),
        });
    }
    let c = model.constants.step(tau, dt)?;
    let kd = model.forcing_factors(y0, goal);
    let offsets: Vec<f64> = y0
        .iter()
        .zip(goal)
        .map(|(y, g)| model.constants.offset_gain() * (y - g))
        .collect();
    let mut xprev = 1.0;
    let n = steps + 1;
    let mut base = vec![0.0; n * dn];
    let mut gain = vec![0.0; n * dn * jn];
    let mut bprev = vec![0.0; dn * jn];
    let mut bnext = vec![0.0; dn * jn];
    model.basis_forcing(1.0, &mut bprev);
    // state: e (base part) and the per-j responses (ge, gz)
    let mut e: Vec<f64> = y0.iter().zip(goal).map(|(y, g)| y - g).collect();
    let mut z = vec![0.0; dn];
    let mut ge = vec![0.0; dn * jn];
    let mut gz = vec![0.0; dn * jn];
    for k in 0..n {
        for d in 0..dn {
            base[k * dn + d] = if k == 0 { y0[d] } else { goal[d] + e[d] };
            for j in 0..jn {
                gain[(k * dn + d) * jn + j] = ge[d * jn + j];
            }
        }
        if k == steps {
            break;
        }
        let x = model.constants.phase((k + 1) as f64 * dt, tau);
        model.basis_forcing(x, &mut bnext);
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            // the style-free part: the start term o_d x_k is part of the base
            let (o0, o1) = (offsets[d] * xprev, offsets[d] * x);
            e[d] = c.p00 * e0 + c.p01 * z0 + c.a0 * o0 + c.a1 * o1;
            z[d] = c.p10 * e0 + c.p11 * z0 + c.b0 * o0 + c.b1 * o1;
            for j in 0..jn {
                let i = d * jn + j;
                let (f0, f1) = (kd[d] * bprev[i], kd[d] * bnext[i]);
                let (e0, z0) = (ge[i], gz[i]);
                ge[i] = c.p00 * e0 + c.p01 * z0 + c.a0 * f0 + c.a1 * f1;
                gz[i] = c.p10 * e0 + c.p11 * z0 + c.b0 * f0 + c.b1 * f1;
            }
        }
        std::mem::swap(&mut bprev, &mut bnext);
        xprev = x;
    }
    Ok(AffineRollout {
        dofs: dn,
        styles: jn,
        steps,
        dt,
        base,
        gain,
    })
}
