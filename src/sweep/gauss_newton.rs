//! Levenberg-Marquardt damped Gauss-Newton, generic over a residual closure (so it is
//! tested on analytic problems), the solver of every style polish
//! ([`super::polish::polish_ball`], [`super::strike::polish_strike`]). For a residual
//! `r(x) in R^m` with Jacobian `J(x)` the step solves
//!
//! ```text
//! (J^T J + lambda I) dx = -J^T r
//! ```
//!
//! (Cholesky, `nalgebra`). A step is accepted when `|r(x + dx)|^2 < |r(x)|^2`; then
//! `lambda <- lambda / 3`, else `lambda <- 4 lambda` and the step is retried. With
//! `lambda -> 0` this is plain Gauss-Newton; for `m < n` (more unknowns than residuals)
//! the damped step tends to the minimum-norm step, so the point moves as little as
//! possible.

use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Settings of the Gauss-Newton polish.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussNewtonOptions {
    /// Most outer iterations (accepted or rejected steps).
    pub max_iterations: usize,
    /// Stop when `|r| <= residual_tolerance`.
    pub residual_tolerance: f64,
    /// Stop when the accepted step is shorter than this.
    pub step_tolerance: f64,
    /// Initial damping `lambda` (relative to the largest diagonal entry of `J^T J`).
    pub initial_damping: f64,
}

impl Default for GaussNewtonOptions {
    fn default() -> Self {
        GaussNewtonOptions {
            max_iterations: 60,
            residual_tolerance: 1e-5,
            step_tolerance: 1e-12,
            initial_damping: 1e-6,
        }
    }
}

/// What the Gauss-Newton polish reached.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussNewtonReport {
    /// The final point.
    pub x: Vec<f64>,
    /// `|r(x)|` there.
    pub residual_norm: f64,
    /// Residual evaluations made.
    pub evaluations: usize,
    /// Whether `|r| <= residual_tolerance` was reached.
    pub converged: bool,
}

/// Minimises `|r(x)|^2` from `x0`. `f(x, r, jac)` fills the residual `r` (length m) and
/// the Jacobian `jac` (row-major `m x n`), both resized by the callee.
pub fn gauss_newton<F>(x0: &[f64], opts: &GaussNewtonOptions, mut f: F) -> Result<GaussNewtonReport>
where
    F: FnMut(&[f64], &mut Vec<f64>, &mut Vec<f64>) -> Result<()>,
{
    let n = x0.len();
    let mut x = x0.to_vec();
    let (mut r, mut jac) = (Vec::new(), Vec::new());
    f(&x, &mut r, &mut jac)?;
    let mut evaluations = 1;
    check(&r, &jac, n)?;
    let mut cost = sq(&r);
    let mut lambda = f64::NAN;
    let (mut r_try, mut jac_try) = (Vec::new(), Vec::new());
    for _ in 0..opts.max_iterations {
        if cost.sqrt() <= opts.residual_tolerance {
            break;
        }
        let m = r.len();
        let jm = DMatrix::from_row_slice(m, n, &jac);
        let jtj = jm.transpose() * &jm;
        let g = jm.transpose() * DVector::from_column_slice(&r);
        if lambda.is_nan() {
            let dmax = (0..n).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
            lambda = opts.initial_damping * dmax.max(1e-300);
        }
        let mut a = jtj.clone();
        for i in 0..n {
            a[(i, i)] += lambda;
        }
        let Some(ch) = a.cholesky() else {
            lambda = lambda * 4.0 + 1e-12;
            continue;
        };
        let dx = ch.solve(&(-g));
        let x_try: Vec<f64> = x.iter().zip(dx.iter()).map(|(a, b)| a + b).collect();
        f(&x_try, &mut r_try, &mut jac_try)?;
        evaluations += 1;
        check(&r_try, &jac_try, n)?;
        let c_try = sq(&r_try);
        if c_try.is_finite() && c_try < cost {
            let step = dx.norm();
            x = x_try;
            std::mem::swap(&mut r, &mut r_try);
            std::mem::swap(&mut jac, &mut jac_try);
            cost = c_try;
            lambda /= 3.0;
            if step < opts.step_tolerance {
                break;
            }
        } else {
            lambda *= 4.0;
            if !lambda.is_finite() || lambda > 1e300 {
                break;
            }
        }
    }
    let residual_norm = cost.sqrt();
    Ok(GaussNewtonReport {
        x,
        residual_norm,
        evaluations,
        converged: residual_norm <= opts.residual_tolerance,
    })
}

fn sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

fn check(r: &[f64], jac: &[f64], n: usize) -> Result<()> {
    if jac.len() != r.len() * n {
        return Err(Error::Dimension {
            what: "Gauss-Newton Jacobian (m x n)".into(),
            expected: r.len() * n,
            got: jac.len(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_newton_solves_rosenbrock() {
        // r = [10 (y - x^2), 1 - x]: the unique zero is (1, 1).
        let rep = gauss_newton(
            &[-1.2, 1.0],
            &GaussNewtonOptions {
                residual_tolerance: 1e-12,
                ..Default::default()
            },
            |x, r, j| {
                *r = vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
                *j = vec![-20.0 * x[0], 10.0, -1.0, 0.0];
                Ok(())
            },
        )
        .unwrap();
        assert!(rep.converged);
        assert!(
            (rep.x[0] - 1.0).abs() < 1e-10 && (rep.x[1] - 1.0).abs() < 1e-10,
            "{rep:?}"
        );
    }

    #[test]
    fn gauss_newton_underdetermined_takes_minimum_norm_step() {
        // One linear residual in 3 unknowns: a . x = 1 from x0 = (0.2, 0, 0). The damped
        // steps converge to x0 + a (1 - a.x0) / |a|^2, the closest solution to x0.
        let a = [1.0, 2.0, -2.0];
        let x0 = [0.2, 0.0, 0.0];
        let rep = gauss_newton(
            &x0,
            &GaussNewtonOptions {
                residual_tolerance: 1e-12,
                ..Default::default()
            },
            |x, r, j| {
                *r = vec![a[0] * x[0] + a[1] * x[1] + a[2] * x[2] - 1.0];
                *j = a.to_vec();
                Ok(())
            },
        )
        .unwrap();
        let k = (1.0 - 0.2) / 9.0;
        let want = [0.2 + k, 2.0 * k, -2.0 * k];
        for i in 0..3 {
            assert!((rep.x[i] - want[i]).abs() < 1e-6, "{:?} vs {want:?}", rep.x);
        }
    }

    #[test]
    fn gauss_newton_reports_the_true_residual_when_no_zero_exists() {
        // The point on the unit circle (cos t, sin t) nearest to c = (3, 0): residual
        // (cos t - 3, sin t), minimum |r| = 2 at t = 0.
        let rep = gauss_newton(&[2.0], &GaussNewtonOptions::default(), |x, r, j| {
            *r = vec![x[0].cos() - 3.0, x[0].sin()];
            *j = vec![-x[0].sin(), x[0].cos()];
            Ok(())
        })
        .unwrap();
        assert!(!rep.converged);
        assert!((rep.residual_norm - 2.0).abs() < 1e-9, "{rep:?}");
        assert!(
            rep.x[0]
                .rem_euclid(std::f64::consts::TAU)
                .min(std::f64::consts::TAU - rep.x[0].rem_euclid(std::f64::consts::TAU))
                < 1e-4
        );
    }

    #[test]
    fn gauss_newton_rejects_bad_jacobian_shape() {
        let e = gauss_newton(&[0.0, 0.0], &GaussNewtonOptions::default(), |_, r, j| {
            *r = vec![1.0];
            *j = vec![1.0];
            Ok(())
        });
        assert!(e.is_err());
    }
}
