//! The phase table `B[k][d][j] = x_k sum_i psi_i(x_k) w_dji / sum_i psi_i(x_k)`.
//!
//! For a fixed tau and dt the phase `x_k = exp(-alpha_x k dt / tau)` is the same for
//! every rollout, so the forcing of basis j of DoF d at sample k is one number. The table
//! is computed in f64 and stored in f32, row-major `[k][d][j]`, `k = 0..=steps`; a
//! rollout's forcing is then `f_d = k_d * (s_0 B[k][d][0] + s_1 B[k][d][1] + ...)`.

use crate::model::Model;

/// Tabulated basis forcing for one (tau, dt, steps), f32, row-major `[k][d][j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseTable {
    /// Number of steps; the table has `steps + 1` rows.
    pub steps: usize,
    /// D.
    pub dofs: usize,
    /// J.
    pub styles: usize,
    /// Temporal scale it was built for, s.
    pub tau: f64,
    /// Step, s.
    pub dt: f64,
    /// `(steps + 1) * D * J` values.
    pub data: Vec<f32>,
}

impl PhaseTable {
    /// Builds the table of `model` for `tau`, `dt`, `steps` (f64 evaluation, f32 storage).
    pub fn from_model(model: &Model, tau: f64, dt: f64, steps: usize) -> PhaseTable {
        let (d, j) = (model.dofs(), model.n_styles());
        let mut data = Vec::with_capacity((steps + 1) * d * j);
        let mut row = vec![0.0; d * j];
        let mut feat = vec![0.0; model.n_kernels()];
        for k in 0..=steps {
            let x = model.constants.phase(k as f64 * dt, tau);
            model.kernels.features(x, &mut feat);
            model.basis_from_features(&feat, &mut row);
            data.extend(row.iter().map(|v| *v as f32));
        }
        PhaseTable {
            steps,
            dofs: d,
            styles: j,
            tau,
            dt,
            data,
        }
    }

    /// Row k: `D * J` values `[d][j]`.
    pub fn row(&self, k: usize) -> &[f32] {
        let w = self.dofs * self.styles;
        &self.data[k * w..(k + 1) * w]
    }

    /// `B[k][d][j]`.
    pub fn get(&self, k: usize, d: usize, j: usize) -> f32 {
        self.data[(k * self.dofs + d) * self.styles + j]
    }
}
