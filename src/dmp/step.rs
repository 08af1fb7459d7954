//! The exact integrator coefficients of the output system: [`StepCoeffs`] (f64),
//! [`StepCoeffsF32`] and the 4x4 matrix exponential they come from.
//!
//! With `e = y - g` the output system per DoF is linear time-invariant for fixed tau:
//! `d/dt [e, z] = A [e, z] + b f(t)`, `A = (1/tau) [[0, 1], [-alpha_z beta_z, -alpha_z]]`,
//! `b = (1/tau) [1, 0]` (paper form) or `b = (1/tau) [0, 1]` (acceleration form; f there
//! includes the start term `o_d x`). [`StepCoeffs`] is its **exact discretisation with a
//! first-order hold** on f (f linear between samples), computed by Van Loan's block
//! matrix exponential of
//!
//! ```text
//! M = [[A, b, 0], [0, 0, 1/h], [0, 0, 0]],  expm(M h) = [[Phi, G0, G1], [0, 1, 1], [0, 0, 1]]
//! [e, z]_{k+1} = Phi [e, z]_k + (G0 - G1) f_k + G1 f_{k+1}
//! ```
//!
//! (no inverse of A is needed). The only error of the scheme is the deviation of f from
//! a straight line within one step.

use serde::{Deserialize, Serialize};

use super::DmpForm;
use crate::{Error, Result};

/// The exact FOH step coefficients of the output system (see module docs), f64.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepCoeffs {
    /// `Phi[0][0]`.
    pub p00: f64,
    /// `Phi[0][1]`.
    pub p01: f64,
    /// `Phi[1][0]`.
    pub p10: f64,
    /// `Phi[1][1]`.
    pub p11: f64,
    /// `G0[0] - G1[0]`: weight of `f_k` in `e_{k+1}`.
    pub a0: f64,
    /// `G1[0]`: weight of `f_{k+1}` in `e_{k+1}`.
    pub a1: f64,
    /// `G0[1] - G1[1]`: weight of `f_k` in `z_{k+1}`.
    pub b0: f64,
    /// `G1[1]`: weight of `f_{k+1}` in `z_{k+1}`.
    pub b1: f64,
}

/// [`StepCoeffs`] rounded to f32, the form the shader, the f32 twin and the batch use.
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct StepCoeffsF32 {
    /// `Phi[0][0]`.
    pub p00: f32,
    /// `Phi[0][1]`.
    pub p01: f32,
    /// `Phi[1][0]`.
    pub p10: f32,
    /// `Phi[1][1]`.
    pub p11: f32,
    /// `G0[0] - G1[0]`.
    pub a0: f32,
    /// `G1[0]`.
    pub a1: f32,
    /// `G0[1] - G1[1]`.
    pub b0: f32,
    /// `G1[1]`.
    pub b1: f32,
}

impl StepCoeffs {
    /// The coefficients for one step `dt` of the output system with these constants and `tau`.
    ///
    /// Van Loan: `expm` of the 4x4 block matrix `M dt` by scaling and squaring with a
    /// degree-24 Taylor polynomial (norm scaled below 1/2, so the truncation is far below
    /// f64 round-off).
    pub fn new(alpha_z: f64, beta_z: f64, tau: f64, dt: f64) -> StepCoeffs {
        StepCoeffs::with_form(DmpForm::Paper, alpha_z, beta_z, tau, dt)
    }

    /// [`StepCoeffs::new`] for either form: the input vector `b` is `(1/tau) [1, 0]`
    /// (paper) or `(1/tau) [0, 1]` (acceleration).
    pub fn with_form(form: DmpForm, alpha_z: f64, beta_z: f64, tau: f64, dt: f64) -> StepCoeffs {
        let mut m = [[0.0f64; 4]; 4];
        m[0][1] = dt / tau;
        m[1][0] = -alpha_z * beta_z * dt / tau;
        m[1][1] = -alpha_z * dt / tau;
        match form {
            DmpForm::Paper => m[0][2] = dt / tau,
            DmpForm::Acceleration => m[1][2] = dt / tau,
        }
        m[2][3] = 1.0; // (1/h) * h
        let e = expm4(&m);
        StepCoeffs {
            p00: e[0][0],
            p01: e[0][1],
            p10: e[1][0],
            p11: e[1][1],
            a0: e[0][2] - e[0][3],
            a1: e[0][3],
            b0: e[1][2] - e[1][3],
            b1: e[1][3],
        }
    }

    /// Validating constructor: errors on non-finite or non-positive inputs.
    pub fn checked(alpha_z: f64, beta_z: f64, tau: f64, dt: f64) -> Result<StepCoeffs> {
        StepCoeffs::checked_form(DmpForm::Paper, alpha_z, beta_z, tau, dt)
    }

    /// [`StepCoeffs::checked`] for either form.
    pub fn checked_form(
        form: DmpForm,
        alpha_z: f64,
        beta_z: f64,
        tau: f64,
        dt: f64,
    ) -> Result<StepCoeffs> {
        for (name, v) in [
            ("alpha_z", alpha_z),
            ("beta_z", beta_z),
            ("tau", tau),
            ("dt", dt),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        let c = StepCoeffs::with_form(form, alpha_z, beta_z, tau, dt);
        if [c.p00, c.p01, c.p10, c.p11, c.a0, c.a1, c.b0, c.b1]
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err(Error::Numerical {
                what: "step coefficients".into(),
                message: format!("non-finite for tau={tau}, dt={dt}"),
            });
        }
        Ok(c)
    }

    /// Rounds every coefficient to f32.
    pub fn to_f32(&self) -> StepCoeffsF32 {
        StepCoeffsF32 {
            p00: self.p00 as f32,
            p01: self.p01 as f32,
            p10: self.p10 as f32,
            p11: self.p11 as f32,
            a0: self.a0 as f32,
            a1: self.a1 as f32,
            b0: self.b0 as f32,
            b1: self.b1 as f32,
        }
    }
}

fn matmul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let mut s = 0.0;
            for (k, bk) in b.iter().enumerate() {
                s += a[i][k] * bk[j];
            }
            c[i][j] = s;
        }
    }
    c
}

/// Matrix exponential of a 4x4 matrix (scaling and squaring, Taylor degree 24).
fn expm4(m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let norm = m
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let mut a = *m;
    for r in a.iter_mut() {
        for v in r.iter_mut() {
            *v *= scale;
        }
    }
    // Horner: I + A (I + A/2 (I + A/3 (...)))
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for n in (1..=24).rev() {
        let mut t = matmul4(&a, &r);
        for (i, row) in t.iter_mut().enumerate() {
            for v in row.iter_mut() {
                *v /= n as f64;
            }
            row[i] += 1.0;
        }
        r = t;
    }
    for _ in 0..squarings {
        r = matmul4(&r, &r);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FOH step is exact for a linear forcing: compare with the closed-form solution
    /// of a critically damped system driven by f(t) = c0 + c1 t, obtained by fine RK4.
    #[test]
    fn step_coeffs_match_fine_rk4_with_linear_forcing() {
        let (az, bz, tau, h) = (25.0, 6.25, 0.7, 0.05);
        let c = StepCoeffs::new(az, bz, tau, h);
        let (e0, z0, f0, f1) = (0.3, -1.2, 2.0, -5.0);
        let e1 = c.p00 * e0 + c.p01 * z0 + c.a0 * f0 + c.a1 * f1;
        let z1 = c.p10 * e0 + c.p11 * z0 + c.b0 * f0 + c.b1 * f1;
        // RK4 reference, 20000 sub-steps.
        let n = 20000;
        let dtt = h / n as f64;
        let rhs = |t: f64, e: f64, z: f64| {
            let f = f0 + (f1 - f0) * t / h;
            ((z + f) / tau, (az * (-bz * e - z)) / tau)
        };
        let (mut e, mut z) = (e0, z0);
        for i in 0..n {
            let t = i as f64 * dtt;
            let k1 = rhs(t, e, z);
            let k2 = rhs(t + dtt / 2.0, e + dtt / 2.0 * k1.0, z + dtt / 2.0 * k1.1);
            let k3 = rhs(t + dtt / 2.0, e + dtt / 2.0 * k2.0, z + dtt / 2.0 * k2.1);
            let k4 = rhs(t + dtt, e + dtt * k3.0, z + dtt * k3.1);
            e += dtt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            z += dtt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        assert!((e1 - e).abs() < 1e-11, "e {e1} vs {e}");
        assert!((z1 - z).abs() < 1e-9, "z {z1} vs {z}");
    }

    /// Phi of the undriven, critically damped system has the closed form
    /// e(h) = (e0 + (w e0 + z0/tau) h) exp(-w h), w = alpha_z / (2 tau) when beta_z = alpha_z / 4.
    #[test]
    fn phi_matches_closed_form_critical_damping() {
        let (az, tau, h) = (20.0, 1.3, 0.01);
        let c = StepCoeffs::new(az, az / 4.0, tau, h);
        let w = az / (2.0 * tau);
        let (e0, z0) = (1.0, 0.0);
        let e = (e0 + (w * e0 + z0 / tau) * h) * (-w * h).exp();
        assert!((c.p00 * e0 + c.p01 * z0 - e).abs() < 1e-14);
    }

    /// `expm4` against nalgebra's `Matrix4::exp` (Pade with scaling and squaring): the
    /// Van Loan matrices of the integrator over a range of stiffness and step, and a
    /// general matrix with a larger norm (several squarings).
    #[test]
    fn expm4_matches_nalgebra() {
        let mut cases: Vec<[[f64; 4]; 4]> = Vec::new();
        for (az, tau, dt) in [(25.0, 1.0, 0.001), (25.0, 0.3, 0.01), (48.0, 2.0, 0.05)] {
            let mut m = [[0.0f64; 4]; 4];
            m[0][1] = dt / tau;
            m[1][0] = -az * (az / 4.0) * dt / tau;
            m[1][1] = -az * dt / tau;
            m[0][2] = dt / tau;
            m[2][3] = 1.0;
            cases.push(m);
        }
        cases.push(std::array::from_fn(|i| {
            std::array::from_fn(|j| ((i * 4 + j) as f64 * 0.7).sin() * 1.5)
        }));
        for m in cases {
            let ours = expm4(&m);
            let theirs = nalgebra::Matrix4::from_fn(|i, j| m[i][j]).exp();
            let scale = theirs.amax().max(1.0);
            for i in 0..4 {
                for j in 0..4 {
                    let d = (ours[i][j] - theirs[(i, j)]).abs();
                    assert!(
                        d <= 1e-13 * scale,
                        "({i},{j}): {} vs {}",
                        ours[i][j],
                        theirs[(i, j)]
                    );
                }
            }
        }
    }
}
