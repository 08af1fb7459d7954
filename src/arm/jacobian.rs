//! The geometric Jacobian at the tip.
//!
//! For joint `i` with z-form frame `Z_i` (axis `z_i` = third column of its rotation,
//! origin `o_i`; `Rz(q_i)` does not move either):
//!
//! ```text
//! J[0..3, i] = z_i x (p_tip - o_i)      (linear velocity)
//! J[3..6, i] = z_i                       (angular velocity)
//! ```

use super::chain::{cross, sub, ZChain};
use super::fk::joint_frames;
use nalgebra::{Matrix3xX, Matrix6xX};

/// Geometric Jacobian (6 x n, linear rows first) of the tip in the base frame.
pub fn jacobian(chain: &ZChain, q: &[f64]) -> Matrix6xX<f64> {
    let n = chain.dof();
    let frames = joint_frames(chain, q);
    let tip = frames[n].trans;
    let mut j = Matrix6xX::zeros(n);
    for (i, f) in frames[..n].iter().enumerate() {
        let z = [f.rot[0][2], f.rot[1][2], f.rot[2][2]];
        let v = cross(z, sub(tip, f.trans));
        for r in 0..3 {
            j[(r, i)] = v[r];
            j[(r + 3, i)] = z[r];
        }
    }
    j
}

/// Position Jacobian (3 x n) of the tip: the linear rows of [`jacobian`].
pub fn position_jacobian(chain: &ZChain, q: &[f64]) -> Matrix3xX<f64> {
    let j = jacobian(chain, q);
    j.fixed_rows::<3>(0).into_owned()
}
