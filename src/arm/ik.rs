//! Position inverse kinematics: damped least squares with a null-space pull to a rest
//! posture, clamped to the joint limits.
//!
//! Iterates `dq = J^T (J J^T + lambda^2 I)^-1 e + (I - J^+ J) k (q_rest - q)` where
//! `e = x* - x(q)` is the tip position error, `J` the 3 x n position Jacobian and `J^+`
//! its damped pseudo-inverse (the null-space term only while `|e| > 1e-5` m); `q` is clamped to the limits after every step, and the step
//! is shortened to at most `max_step` rad. Converged when `|e| <= tol`.

use super::Arm;
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Settings of [`position_ik`].
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    /// Position tolerance, metres.
    pub tol: f64,
    /// Iteration limit.
    pub max_iter: usize,
    /// Damping `lambda`, metres.
    pub damping: f64,
    /// Null-space gain `k` toward the rest posture (0 = none).
    pub null_gain: f64,
    /// Largest joint step per iteration, radians.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tol: 1e-9,
            max_iter: 500,
            damping: 1e-3,
            null_gain: 0.2,
            max_step: 0.2,
        }
    }
}

/// Solves `tip(q) = target` from `seed`, pulled toward `rest` in the null space.
/// Errors ([`Error::Numerical`]) when the tolerance is not met (unreachable target).
pub fn position_ik(
    arm: &Arm,
    target: [f64; 3],
    seed: &[f64],
    rest: &[f64],
    opts: &IkOptions,
) -> Result<Vec<f64>> {
    let n = arm.dof();
    if seed.len() != n || rest.len() != n {
        return Err(Error::Dimension {
            what: "IK seed/rest posture".into(),
            expected: n,
            got: seed.len().min(rest.len()),
        });
    }
    let mut q = seed.to_vec();
    clamp(arm, &mut q);
    let mut err_norm = f64::INFINITY;
    for _ in 0..opts.max_iter {
        let tip = arm.fk(&q).tip;
        let e = Vector3::new(target[0] - tip[0], target[1] - tip[1], target[2] - tip[2]);
        err_norm = e.norm();
        if err_norm <= opts.tol {
            return Ok(q);
        }
        let j = arm.position_jacobian(&q);
        let jjt = &j * j.transpose() + Matrix3::identity() * (opts.damping * opts.damping);
        let Some(inv) = jjt.try_inverse() else {
            return Err(Error::Numerical {
                what: "IK".into(),
                message: "singular J J^T".into(),
            });
        };
        let jpinv = j.transpose() * inv; // n x 3
        let mut dq: DVector<f64> = &jpinv * e;
        // The damped projector leaks a little into task space; near convergence the null-space
        // pull is switched off so the task error can reach `tol`.
        if opts.null_gain > 0.0 && err_norm > 1e-5 {
            let proj = DMatrix::<f64>::identity(n, n) - &jpinv * &j;
            let pull = DVector::from_iterator(n, (0..n).map(|i| opts.null_gain * (rest[i] - q[i])));
            dq += proj * pull;
        }
        let m = dq.amax();
        let scale = if m > opts.max_step {
            opts.max_step / m
        } else {
            1.0
        };
        for i in 0..n {
            q[i] += scale * dq[i];
        }
        clamp(arm, &mut q);
    }
    Err(Error::Numerical {
        what: "IK".into(),
        message: format!(
            "target {target:?} not reached: {err_norm:.3e} m left after {} iterations",
            opts.max_iter
        ),
    })
}

fn clamp(arm: &Arm, q: &mut [f64]) {
    for (v, &(lo, hi)) in q.iter_mut().zip(arm.limits()) {
        *v = v.clamp(lo, hi);
    }
}
