//! The affine form of a constant-style rhythmic rollout on the cycle, and a style's
//! step-over measures from it.
//!
//! With the anchor `g`, the period and the start phase fixed, a rhythmic rollout that
//! starts on the cycle ([`crate::rhythmic::on_discrete_cycle`]) is linear in the style:
//! the cycle state is integrated from `e = z = 0` under the forcing
//! `f_k = sum_j s_j B_dj(phi_k)`, and every FOH step is linear in `(e, z, f)`. So
//!
//! ```text
//! q_k(s)   = q_k(0) + sum_j s_j (q_k(e_j) - q_k(0)),   q_k(0) = g
//! q''_k(s) = q''_k(0) + sum_j s_j (q''_k(e_j) - q''_k(0))
//! ```
//!
//! from `J + 1` f64 reference rollouts ([`crate::rhythmic::rollout()`]) at the unit styles
//! `e_j`: a style then costs `O(T D J)` multiply-adds instead of a rollout with its
//! cycle start (two fine cycles of kernel sums). The form is exact up to rounding
//! (`~1e-13` rad, measured on the answer: [`super::StepSweep::affine_error`]).
//!
//! The clearance and the peak `|q''|` are measured on the samples from one period on
//! (`t >= P`): a motion that starts on the cycle has no transient, but the first cycle's
//! start is where the swing gate's one-sided difference sits; every later swing is whole.
//! The jerk ripple ([`smoothness::jerk_figures`]) is of the whole motion, as written.

use super::clock::StepClock;
use crate::arm::Arm;
use crate::rhythmic::{self, RhythmicModel};
use crate::smoothness;
use crate::task::step_over::{self, Leg, LegPoints, StepClearance, StepOver};
use crate::Result;

/// What one style scores against a step-over target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepScore {
    /// The clearance over the measured samples ([`step_over::clearance`]).
    pub clearance: StepClearance,
    /// `max_{k,d} |q''_kd|` over the measured samples, rad/s^2.
    pub peak_acceleration: f64,
    /// The jerk ripple of the whole motion (`+inf` when it cannot be measured).
    pub jerk_ripple: f64,
}

/// The affine form of the measured samples, in the arm's joint order.
#[derive(Debug, Clone)]
pub struct StepAffine {
    /// D.
    dofs: usize,
    /// J.
    styles: usize,
    /// The first measured sample (`t >= P`).
    pub first: usize,
    /// The step, s.
    dt: f64,
    /// Times of every sample, s.
    pub times: Vec<f64>,
    /// `q_k(0)`, `[k][a]`, every sample.
    base: Vec<f64>,
    /// `d q_ka / d s_j`, `[k][a][j]`.
    gain: Vec<f64>,
    /// `q''_k(0)`, `[k][a]`, the measured samples.
    acc_base: Vec<f64>,
    /// `d q''_ka / d s_j`, `[k][a][j]`.
    acc_gain: Vec<f64>,
}

impl StepAffine {
    /// Builds the form from `J + 1` reference rollouts; `order[a]` is the model DoF that
    /// drives arm joint `a` (`None`: the same order).
    pub fn new(model: &RhythmicModel, clock: &StepClock, order: Option<&[usize]>) -> Result<Self> {
        let (dn, jn) = (model.dofs(), model.n_styles());
        let mut unit = vec![0.0; jn];
        let zero = rhythmic::rollout(model, &clock.spec(model, &unit))?.trajectory;
        let n = zero.len();
        let first = super::clock::first_measured(&zero.t, clock)?;
        let m = n - first;
        let user = |a: usize| order.map_or(a, |o| o[a]);
        let mut out = StepAffine {
            dofs: dn,
            styles: jn,
            first,
            dt: clock.dt,
            times: zero.t.clone(),
            base: vec![0.0; n * dn],
            gain: vec![0.0; n * dn * jn],
            acc_base: vec![0.0; m * dn],
            acc_gain: vec![0.0; m * dn * jn],
        };
        for k in 0..n {
            for a in 0..dn {
                out.base[k * dn + a] = zero.positions[k * dn + user(a)];
            }
        }
        for k in 0..m {
            for a in 0..dn {
                out.acc_base[k * dn + a] = zero.accelerations[(first + k) * dn + user(a)];
            }
        }
        for j in 0..jn {
            unit.iter_mut().for_each(|v| *v = 0.0);
            unit[j] = 1.0;
            let r = rhythmic::rollout(model, &clock.spec(model, &unit))?.trajectory;
            for k in 0..n {
                for a in 0..dn {
                    let i = k * dn + a;
                    out.gain[i * jn + j] = r.positions[k * dn + user(a)] - out.base[i];
                }
            }
            for k in 0..m {
                for a in 0..dn {
                    let i = k * dn + a;
                    out.acc_gain[i * jn + j] =
                        r.accelerations[(first + k) * dn + user(a)] - out.acc_base[i];
                }
            }
        }
        Ok(out)
    }

    /// The postures of every sample of style `s`, `[k][a]` (arm order).
    pub fn positions(&self, s: &[f64]) -> Vec<Vec<f64>> {
        let (dn, jn) = (self.dofs, self.styles);
        (0..self.times.len())
            .map(|k| {
                (0..dn)
                    .map(|a| {
                        let i = k * dn + a;
                        let g = &self.gain[i * jn..(i + 1) * jn];
                        self.base[i] + g.iter().zip(s).map(|(g, s)| g * s).sum::<f64>()
                    })
                    .collect()
            })
            .collect()
    }

    /// `max_{k,a} |q''_ka(s)|` over the measured samples.
    pub fn peak_acceleration(&self, s: &[f64]) -> f64 {
        let jn = self.styles;
        self.acc_base
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let g = &self.acc_gain[i * jn..(i + 1) * jn];
                (b + g.iter().zip(s).map(|(g, s)| g * s).sum::<f64>()).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The step-over score of style `s` (the library's FK, [`Leg::points`]).
    pub fn score(&self, target: &StepOver, leg: &Leg, arm: &Arm, s: &[f64]) -> StepScore {
        let q = self.positions(s);
        let points: Vec<LegPoints> = q[self.first..].iter().map(|q| leg.points(arm, q)).collect();
        let flat: Vec<f64> = q.into_iter().flatten().collect();
        StepScore {
            clearance: step_over::clearance(target, &self.times[self.first..], &points),
            peak_acceleration: self.peak_acceleration(s),
            jerk_ripple: smoothness::jerk_figures(&flat, self.dofs, self.dt)
                .map_or(f64::INFINITY, |f| f.ripple),
        }
    }
}
