//! Polish: Gauss-Newton on the style for the ball, and the most natural clearing style
//! for the obstacle. Both are generic (closures), so they are tested on analytic problems.
//!
//! **Gauss-Newton (Levenberg-Marquardt damped).** For a residual `r(x) in R^m` with
//! Jacobian `J(x)` the step solves
//!
//! ```text
//! (J^T J + lambda I) dx = -J^T r
//! ```
//!
//! (Cholesky, `nalgebra`). A step is accepted when `|r(x + dx)|^2 < |r(x)|^2`; then
//! `lambda <- lambda / 3`, else `lambda <- 4 lambda` and the step is retried. With
//! `lambda -> 0` this is plain Gauss-Newton; for `m < n` (more style dimensions than
//! residuals) the damped step tends to the minimum-norm step, so the style moves as little
//! as possible. For the ball, `x = s` and `r = tip(q_k*(s)) - c` at the sample `k*` of
//! closest approach: `q_k(s) = base_k + gain_k s` is exactly affine in `s` at fixed goal and
//! tau, so `J = J_pos(q_k*) gain_k*` is exact.
//!
//! **Most natural feasible point.** In whitened style coordinates `u = L^-1 (s - mu)`
//! the naturalness is `|u|`. Starting from a feasible `u`, each iteration scores one batch:
//! `L` points on the segment from `u` to the origin (the most natural style) and `P` random
//! points in a ball of radius `r` around `u`; the feasible point of smallest norm replaces
//! `u`; when none improves, `r <- r / 2`. It stops after `iterations` or when `r` is below
//! `tolerance`. On a convex feasible set this converges to the nearest feasible point.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::sweep::rng::Rng;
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

/// Settings of the most-natural-feasible search.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NaturalOptions {
    /// Most iterations (one batch each).
    pub iterations: usize,
    /// Points on the segment towards the origin per batch (`L`).
    pub line_points: usize,
    /// Random points around the current one per batch (`P`).
    pub random_points: usize,
    /// Initial radius `r` of the random points (whitened units).
    pub initial_radius: f64,
    /// Stop when `r` falls below this.
    pub tolerance: f64,
}

impl Default for NaturalOptions {
    fn default() -> Self {
        NaturalOptions {
            iterations: 30,
            line_points: 32,
            random_points: 96,
            initial_radius: 0.5,
            tolerance: 1e-3,
        }
    }
}

/// What the most-natural-feasible search reached.
#[derive(Debug, Clone, PartialEq)]
pub struct NaturalReport {
    /// The most natural feasible point found (whitened coordinates).
    pub u: Vec<f64>,
    /// Its norm (the naturalness).
    pub norm: f64,
    /// Points scored.
    pub evaluations: usize,
}

/// From a feasible `u0`, finds a feasible point of small norm. `feasible` scores a
/// row-major batch of points (each `u0.len()` long) and says which are feasible.
pub fn most_natural_feasible<F>(
    u0: &[f64],
    opts: &NaturalOptions,
    rng: &mut Rng,
    mut feasible: F,
) -> Result<NaturalReport>
where
    F: FnMut(&[f64]) -> Result<Vec<bool>>,
{
    let n = u0.len();
    let norm = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut u = u0.to_vec();
    let mut best = norm(&u);
    let mut radius = opts.initial_radius.max(opts.tolerance);
    let mut evaluations = 0;
    let total = opts.line_points + opts.random_points;
    let mut batch = vec![0.0; total * n];
    for _ in 0..opts.iterations {
        if radius < opts.tolerance || best == 0.0 {
            break;
        }
        for i in 0..opts.line_points {
            let t = i as f64 / opts.line_points as f64; // 0 (origin) .. just below 1
            for j in 0..n {
                batch[i * n + j] = t * u[j];
            }
        }
        for i in opts.line_points..total {
            // Uniform direction, radius uniform in the ball's volume.
            let mut z: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let zn = norm(&z).max(1e-300);
            let rr = radius * rng.uniform().powf(1.0 / n as f64);
            for v in z.iter_mut() {
                *v *= rr / zn;
            }
            for j in 0..n {
                batch[i * n + j] = u[j] + z[j];
            }
        }
        let ok = feasible(&batch)?;
        if ok.len() != total {
            return Err(Error::Dimension {
                what: "feasibility batch".into(),
                expected: total,
                got: ok.len(),
            });
        }
        evaluations += total;
        let mut improved = false;
        for (i, &f) in ok.iter().enumerate() {
            let p = &batch[i * n..(i + 1) * n];
            let pn = norm(p);
            if f && pn < best {
                best = pn;
                u = p.to_vec();
                improved = true;
            }
        }
        if !improved {
            radius *= 0.5;
        } else {
            radius = radius.min(best.max(opts.tolerance));
        }
    }
    Ok(NaturalReport {
        u,
        norm: best,
        evaluations,
    })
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

    #[test]
    fn most_natural_feasible_finds_the_nearest_point_of_a_half_plane() {
        // Feasible: u . n >= 1.5 with n = (0.6, 0.8): the nearest point is 1.5 n.
        let nrm = [0.6, 0.8];
        let mut rng = Rng::new(3);
        let rep = most_natural_feasible(
            &[3.0, 2.0],
            &NaturalOptions {
                iterations: 80,
                ..Default::default()
            },
            &mut rng,
            |b| {
                Ok(b.chunks_exact(2)
                    .map(|u| u[0] * nrm[0] + u[1] * nrm[1] >= 1.5)
                    .collect())
            },
        )
        .unwrap();
        assert!((rep.norm - 1.5).abs() < 5e-3, "{rep:?}");
        assert!(
            (rep.u[0] - 0.9).abs() < 0.05 && (rep.u[1] - 1.2).abs() < 0.05,
            "{rep:?}"
        );
        assert!(rep.u[0] * nrm[0] + rep.u[1] * nrm[1] >= 1.5);
    }

    #[test]
    fn most_natural_feasible_on_a_non_convex_set() {
        // Feasible: |u| >= 1 and u_y >= 0.5 (the outside of the unit disk, upper part):
        // every point of the unit circle with u_y >= 0.5 is a nearest one, norm 1.
        let mut rng = Rng::new(8);
        let rep = most_natural_feasible(
            &[4.0, 3.0],
            &NaturalOptions {
                iterations: 80,
                ..Default::default()
            },
            &mut rng,
            |b| {
                Ok(b.chunks_exact(2)
                    .map(|u| u[0] * u[0] + u[1] * u[1] >= 1.0 && u[1] >= 0.5)
                    .collect())
            },
        )
        .unwrap();
        assert!((rep.norm - 1.0).abs() < 0.01, "{rep:?}");
        assert!(rep.u[1] >= 0.5);
        assert!(rep.evaluations > 0);
    }
}
