//! Step (iv): fitting kernel weights to the basis targets, three ways, one result form.
//!
//! Every basis target `f_basis^{dj}` (C values on the nominal grid, phases `x_c`) is fitted
//! by weights `w_dj` of the runtime form `f(x) = x sum_i psi_i w_i / sum_i psi_i` (eq 12).
//! All (d, j) share the phases, so the matrices are factored once and solved for D*J
//! right-hand sides.
//!
//! * **LWR** (locally weighted regression, the DMP standard): per kernel,
//!   `w_i = sum_c psi_i(x_c) x_c f_c / (sum_c psi_i(x_c) x_c^2 + eps)`.
//! * **LS** (regularised least squares on the normalised features
//!   `phi_ci = x_c psi_i(x_c) / sum_l psi_l(x_c)`):
//!   `(Phi^T Phi + lambda I) w = Phi^T f`, `lambda = ridge * trace(Phi^T Phi) / N`
//!   (default `ridge = 1e-9`), solved with faer's Cholesky.
//! * **GPR** (the paper's choice): a Gaussian process with squared-exponential kernel on
//!   the time-like input `u_c = ln(1/x_c) tau / alpha_x` (uniform samples),
//!   `k(u, u') = exp(-(u - u')^2 / (2 l^2))`, length scale `l = length_factor * T / (N-1)`
//!   (default factor 0.5) and noise ratio `sigma_n^2` (default 1e-4, the regulariser);
//!   posterior mean at the training inputs `m = K (K + sigma_n^2 I)^{-1} f
//!   = f - sigma_n^2 (K + sigma_n^2 I)^{-1} f` (faer Cholesky of the C x C matrix). The
//!   GP mean is then projected onto the runtime form by the LS fit above, so rollouts
//!   never know which regressor was used.

use faer::prelude::*;
use faer::{Mat, Side};

use crate::dmp::Kernels;
use crate::{Error, Result};

/// The feature matrix `Phi` (C x N) and the raw kernel values `Psi` (C x N) at phases `x`.
pub(crate) fn features(kernels: &Kernels, x: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = kernels.len();
    let mut phi = Mat::<f64>::zeros(x.len(), n);
    let mut psi = Mat::<f64>::zeros(x.len(), n);
    let mut buf = vec![0.0; n];
    for (c, &xc) in x.iter().enumerate() {
        kernels.features(xc, &mut buf);
        for i in 0..n {
            phi[(c, i)] = buf[i];
        }
        kernels.eval(xc, &mut buf);
        for i in 0..n {
            psi[(c, i)] = buf[i];
        }
    }
    (phi, psi)
}

/// LWR weights for every column of `targets` (C x R); returns N x R.
pub(crate) fn lwr(kernels: &Kernels, x: &[f64], targets: &Mat<f64>) -> Mat<f64> {
    let (_, psi) = features(kernels, x);
    lwr_on(&psi, x, targets)
}

/// LWR from the raw kernel values `psi` (C x N) and the gate `x_c` of each sample (the
/// phase in the discrete form, 1 where the forcing is not gated):
/// `w_i = sum_c psi_ci x_c f_c / (sum_c psi_ci x_c^2 + eps)`; returns N x R.
pub(crate) fn lwr_on(psi: &Mat<f64>, x: &[f64], targets: &Mat<f64>) -> Mat<f64> {
    let n = psi.ncols();
    let mut w = Mat::<f64>::zeros(n, targets.ncols());
    for i in 0..n {
        let den: f64 = x
            .iter()
            .enumerate()
            .map(|(c, xc)| psi[(c, i)] * xc * xc)
            .sum::<f64>()
            + 1e-300;
        for r in 0..targets.ncols() {
            let num: f64 = x
                .iter()
                .enumerate()
                .map(|(c, xc)| psi[(c, i)] * xc * targets[(c, r)])
                .sum();
            w[(i, r)] = num / den;
        }
    }
    w
}

/// Regularised least squares for every column of `targets` (C x R); returns N x R.
pub(crate) fn least_squares(
    kernels: &Kernels,
    x: &[f64],
    targets: &Mat<f64>,
    ridge: f64,
) -> Result<Mat<f64>> {
    let (phi, _) = features(kernels, x);
    least_squares_on(&phi, targets, ridge)
}

/// [`least_squares`] on a feature matrix `phi` (C x N) of any kernels.
pub(crate) fn least_squares_on(phi: &Mat<f64>, targets: &Mat<f64>, ridge: f64) -> Result<Mat<f64>> {
    let n = phi.ncols();
    let mut a: Mat<f64> = phi.transpose() * phi;
    let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
    let lambda = ridge * trace / n as f64;
    for i in 0..n {
        a[(i, i)] += lambda;
    }
    let rhs: Mat<f64> = phi.transpose() * targets;
    let llt = a.llt(Side::Lower).map_err(|e| Error::Numerical {
        what: "least-squares kernel fit".into(),
        message: format!(
            "Cholesky of Phi^T Phi + lambda I failed ({e:?}); raise the ridge or use fewer kernels"
        ),
    })?;
    Ok(llt.solve(&rhs))
}

/// GPR smoothing of every column of `targets` at uniform inputs `u` (C), then the LS projection.
pub(crate) fn gpr(
    kernels: &Kernels,
    x: &[f64],
    u: &[f64],
    targets: &Mat<f64>,
    length: f64,
    noise: f64,
    ridge: f64,
) -> Result<Mat<f64>> {
    let inv = 1.0 / (2.0 * length * length);
    let mean = gp_mean(
        u.len(),
        |a, b| {
            let d = u[a] - u[b];
            (-d * d * inv).exp()
        },
        targets,
        noise,
    )?;
    least_squares(kernels, x, &mean, ridge)
}

/// The GP posterior mean at the C training inputs, `m = f - sigma_n^2 (K + sigma_n^2 I)^{-1} f`,
/// for the covariance `cov(a, b)` of inputs a and b (symmetric; evaluated for `b <= a`).
pub(crate) fn gp_mean(
    c: usize,
    cov: impl Fn(usize, usize) -> f64,
    targets: &Mat<f64>,
    noise: f64,
) -> Result<Mat<f64>> {
    let mut k = Mat::<f64>::zeros(c, c);
    for a in 0..c {
        for b in 0..=a {
            let v = cov(a, b);
            k[(a, b)] = v;
            k[(b, a)] = v;
        }
        k[(a, a)] += noise;
    }
    let llt = k.llt(Side::Lower).map_err(|e| Error::Numerical {
        what: "GPR".into(),
        message: format!("Cholesky of K + sigma_n^2 I failed ({e:?}); raise the noise ratio"),
    })?;
    let alpha = llt.solve(targets);
    let mut mean = targets.clone();
    for r in 0..targets.ncols() {
        for i in 0..c {
            mean[(i, r)] -= noise * alpha[(i, r)];
        }
    }
    Ok(mean)
}
