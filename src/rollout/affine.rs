//! The affine form of a constant-style rollout, `y_k(s) = base_k + gain_k s`:
//! [`AffineRollout`] and [`affine`] that builds it (f64; [`AffineRollout::positions`] of a
//! [`RolloutSetup`], and [`AffineRollout::velocities`], the joint velocities'
//! form `qdot_k(s) = base_k + gain_k s` from `J + 1` reference rollouts, exact because
//! the reference rollout is linear in `s`); and its last sample alone,
//! [`FinalAffine`] ([`final_affine`]), built from the f32 phase table and step
//! coefficients the engines integrate with.
//!
//! The FOH step is linear in `(e, z, f)` and `f_k = k_d B[k][d] . s + o_d w(x_k)` is affine
//! in `s`, so for a fixed start, goal and tau the final state is
//!
//! ```text
//! q_T(s) = base + G s,   base_d = g_d + e_T(s = 0),   G[d][j] = d e_T,d / d s_j
//! ```
//!
//! `base` and `G` come from one O(T D J) recursion per problem; each rollout then costs
//! O(J D) instead of O(T D J) (workload W1, the final joint state). [`FinalAffine`] also
//! keeps `bound = max_k,d (|e_k,d(0)| + |z_k,d(0)| + |f_k,d(0)|)` and
//! `slope = max_k,d sum_j (|de_k,d/ds_j| + |dz/ds_j| + |df/ds_j|)`, so that
//! `bound + slope |s|_inf` bounds every intermediate of the step-by-step integration:
//! [`FinalAffine::may_overflow_f32`] says when the step-by-step f32 path could have left
//! the finite range (it is flagged as diverged there; the affine form itself never
//! overflows on finite styles of moderate size).

use super::{PhaseTable, RolloutSetup};
use crate::dmp::StepCoeffsF32;
use crate::model::Model;
use crate::{Error, Result};

/// The final sample of a constant-style rollout as an affine map of the style, f64:
/// `q_T(s) = base + gain s` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FinalAffine {
    /// D.
    pub dofs: usize,
    /// J.
    pub styles: usize,
    /// `q_T(0)`, `[d]`.
    pub base: Vec<f64>,
    /// `d q_T,d / d s_j`, `[d][j]`.
    pub gain: Vec<f64>,
    /// Largest `|e| + |z| + |f|` of the style-free part over all steps and DoFs.
    pub bound: f64,
    /// Largest `sum_j |d(e, z, f)/ds_j|` over all steps and DoFs.
    pub slope: f64,
}

impl FinalAffine {
    /// `q_T,d(s)` for every d, f64, written to `out` (length D).
    pub fn eval(&self, s: &[f64], out: &mut [f64]) {
        let jn = self.styles;
        for (d, o) in out.iter_mut().enumerate().take(self.dofs) {
            let g = &self.gain[d * jn..(d + 1) * jn];
            *o = self.base[d] + g.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
        }
    }

    /// Whether a step-by-step f32 integration of style `s` could overflow (or `s` is not
    /// finite): `bound + slope |s|_inf >= f32::MAX / 16` (a factor 16 kept in hand for the
    /// sums of the step).
    pub fn may_overflow_f32(&self, s: &[f32]) -> bool {
        let mut m = 0.0f64;
        for &v in s {
            if !v.is_finite() {
                return true;
            }
            m = m.max((v as f64).abs());
        }
        self.bound + self.slope * m >= f32::MAX as f64 / 16.0
    }
}

/// The final-sample affine form of the rollout the f32 engines integrate with `table`,
/// `c`, start `y0`, goal `goal` and forcing factors `kd` (all as f32, recursion in f64).
///
/// Errors when the lengths do not match the table.
pub fn final_affine(
    table: &PhaseTable,
    c: &StepCoeffsF32,
    y0: &[f32],
    goal: &[f32],
    kd: &[f32],
) -> Result<FinalAffine> {
    let (dn, jn) = (table.dofs, table.styles);
    for (what, v) in [("start", y0), ("goal", goal), ("forcing factors", kd)] {
        if v.len() != dn {
            return Err(Error::Dimension {
                what: what.into(),
                expected: dn,
                got: v.len(),
            });
        }
    }
    if table.data.len() != (table.steps + 1) * dn * jn || table.x.len() != table.steps + 1 {
        return Err(Error::Dimension {
            what: "phase table".into(),
            expected: (table.steps + 1) * dn * jn,
            got: table.data.len(),
        });
    }
    let f = |v: f32| v as f64;
    let (p00, p01, p10, p11) = (f(c.p00), f(c.p01), f(c.p10), f(c.p11));
    let (a0, a1, b0, b1) = (f(c.a0), f(c.a1), f(c.b0), f(c.b1));
    let mut o = vec![0.0f32; dn];
    table.offsets(y0, goal, &mut o);
    let mut base = vec![0.0; dn];
    let mut gain = vec![0.0; dn * jn];
    let (mut bound, mut slope) = (0.0f64, 0.0f64);
    let mut ge = vec![0.0; jn];
    let mut gz = vec![0.0; jn];
    let mut gf = vec![0.0; jn];
    for d in 0..dn {
        let row = |k: usize| &table.data[(k * dn + d) * jn..(k * dn + d + 1) * jn];
        let kdd = f(kd[d]);
        let start = |k: usize| f(o[d]) * f(table.x[k]);
        let mut e = f(y0[d]) - f(goal[d]);
        let mut z = f(table.z0[d]);
        let mut fs = start(0);
        for j in 0..jn {
            ge[j] = 0.0;
            gz[j] = 0.0;
            gf[j] = kdd * f(row(0)[j]);
        }
        let mut track = |e: f64, z: f64, fs: f64, ge: &[f64], gz: &[f64], gf: &[f64]| {
            bound = bound.max(e.abs() + z.abs() + fs.abs());
            let sl: f64 = (0..jn)
                .map(|j| ge[j].abs() + gz[j].abs() + gf[j].abs())
                .sum();
            slope = slope.max(sl);
        };
        track(e, z, fs, &ge, &gz, &gf);
        for k in 0..table.steps {
            let fn_s = start(k + 1);
            let e1 = p00 * e + p01 * z + a0 * fs + a1 * fn_s;
            let z1 = p10 * e + p11 * z + b0 * fs + b1 * fn_s;
            e = e1;
            z = z1;
            fs = fn_s;
            let rn = row(k + 1);
            for j in 0..jn {
                let fnj = kdd * f(rn[j]);
                let e1 = p00 * ge[j] + p01 * gz[j] + a0 * gf[j] + a1 * fnj;
                let z1 = p10 * ge[j] + p11 * gz[j] + b0 * gf[j] + b1 * fnj;
                ge[j] = e1;
                gz[j] = z1;
                gf[j] = fnj;
            }
            track(e, z, fs, &ge, &gz, &gf);
        }
        base[d] = f(goal[d]) + e;
        gain[d * jn..(d + 1) * jn].copy_from_slice(&ge);
    }
    Ok(FinalAffine {
        dofs: dn,
        styles: jn,
        base,
        gain,
        bound,
        slope,
    })
}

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
    /// The joint positions' affine form of `setup`: [`affine`] with its start, goal,
    /// tau and time grid. The one place the searches build it.
    pub fn positions(model: &Model, setup: &RolloutSetup) -> Result<AffineRollout> {
        affine_from(
            model,
            &setup.y0,
            &setup.v0,
            &setup.goal,
            setup.tau,
            setup.dt,
            setup.steps,
        )
    }

    /// The joint velocities as an affine form `qdot_k(s) = base_k + gain_k s` (`[k][d]`
    /// and `[k][d][j]`), from `J + 1` f64 reference rollouts of `setup` (the zero style
    /// and each unit style).
    pub fn velocities(model: &Model, setup: &RolloutSetup) -> Result<AffineRollout> {
        let (dn, jn) = (model.dofs(), model.n_styles());
        let zero = super::rollout(model, &setup.spec(&vec![0.0; jn]))?;
        let n = zero.len();
        let mut gain = vec![0.0; n * dn * jn];
        let mut e = vec![0.0; jn];
        for j in 0..jn {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[j] = 1.0;
            let t = super::rollout(model, &setup.spec(&e))?;
            for i in 0..n * dn {
                gain[i * jn + j] = t.velocities[i] - zero.velocities[i];
            }
        }
        Ok(AffineRollout {
            dofs: dn,
            styles: jn,
            steps: n - 1,
            dt: setup.dt,
            base: zero.velocities,
            gain,
        })
    }

    /// `q_k(s) = base_k + gain_k s` at sample `k`, into `q` (`D` values).
    pub fn q_at(&self, k: usize, s: &[f64], q: &mut [f64]) {
        let (dn, jn) = (self.dofs, self.styles);
        for (d, qd) in q.iter_mut().enumerate().take(dn) {
            let g = &self.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
            *qd = self.base[k * dn + d] + g.iter().zip(s).map(|(x, y)| x * y).sum::<f64>();
        }
    }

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

/// The affine form of the rollout from rest at `y0` to `goal` with `tau`, `dt`, `steps` (f64).
pub fn affine(
    model: &Model,
    y0: &[f64],
    goal: &[f64],
    tau: f64,
    dt: f64,
    steps: usize,
) -> Result<AffineRollout> {
    affine_from(model, y0, &[], goal, tau, dt, steps)
}

/// [`affine`] from `y0` moving with velocity `v0` (units/s; empty: at rest): the start
/// state `z_0 = tau v0` ([`super::start_z`]) is part of the style-free base.
pub fn affine_from(
    model: &Model,
    y0: &[f64],
    v0: &[f64],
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
    let z0 = super::start_z(model, v0, tau)?;
    let kd = model.forcing_factors(y0, goal);
    let offsets: Vec<f64> = y0
        .iter()
        .zip(goal)
        .map(|(y, g)| model.constants.offset_gain() * (y - g))
        .collect();
    let mut wprev = 1.0;
    let n = steps + 1;
    let mut base = vec![0.0; n * dn];
    let mut gain = vec![0.0; n * dn * jn];
    let mut bprev = vec![0.0; dn * jn];
    let mut bnext = vec![0.0; dn * jn];
    model.basis_forcing(1.0, &mut bprev);
    // state: e (base part) and the per-j responses (ge, gz)
    let mut e: Vec<f64> = y0.iter().zip(goal).map(|(y, g)| y - g).collect();
    let mut z = if z0.is_empty() { vec![0.0; dn] } else { z0 };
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
        let w = model.constants.start.weight(x);
        model.basis_forcing(x, &mut bnext);
        for d in 0..dn {
            let (e0, z0) = (e[d], z[d]);
            // the style-free part: the start term o_d w(x_k) is part of the base
            let (o0, o1) = (offsets[d] * wprev, offsets[d] * w);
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
        wprev = w;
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
