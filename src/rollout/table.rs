//! The phase table `B[k][d][j] = x_k sum_i psi_i(x_k) w_dji / sum_i psi_i(x_k)`.
//!
//! For a fixed tau and dt the phase `x_k = exp(-alpha_x k dt / tau)` is the same for
//! every rollout, so the forcing of basis j of DoF d at sample k is one number. The table
//! is computed in f64 and stored in f32, row-major `[k][d][j]`, `k = 0..=steps`; a
//! rollout's forcing is then `f_d = k_d * (s_0 B[k][d][0] + s_1 B[k][d][1] + ...)`, plus,
//! in the acceleration form, the start term `o_d w_k` with `o_d = c (y0_d - g_d)`,
//! `c` = [`PhaseTable::offset_gain`] and `w_k = w(x_k)` the start weight
//! ([`crate::dmp::StartTerm`]), stored per sample in f32 ([`PhaseTable::x`]: the weight is
//! folded into that column, so the engines multiply `o_d` by it and need no other
//! arithmetic; with [`crate::dmp::StartTerm::Linear`] it is the phase itself).
//!
//! The table also carries the rollout's initial `z`, [`PhaseTable::z0`]: `z_0 = tau v0`
//! for a start velocity `v0` (acceleration form, `tau dy/dt = z`), zero from rest. It
//! depends on tau like the rest of the table, so every engine reads it from here.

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
    /// The start weights `w(x_k)` (the phases `x_k` for the linear start term), `steps + 1`
    /// values (f64 evaluated, f32 stored).
    pub x: Vec<f32>,
    /// Gain `c` of the start term `o_d = c (y0_d - g_d)` (0 in the paper form), f32.
    pub offset_gain: f32,
    /// The initial `z_d = tau v0_d` per DoF, f32 (evaluated in f64); zeros from rest.
    pub z0: Vec<f32>,
}

impl PhaseTable {
    /// Builds the table of `model` for `tau`, `dt`, `steps` (f64 evaluation, f32 storage).
    pub fn from_model(model: &Model, tau: f64, dt: f64, steps: usize) -> PhaseTable {
        let (d, j) = (model.dofs(), model.n_styles());
        let mut data = Vec::with_capacity((steps + 1) * d * j);
        let mut row = vec![0.0; d * j];
        let mut feat = vec![0.0; model.n_kernels()];
        let mut xs = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let x = model.constants.phase(k as f64 * dt, tau);
            xs.push(model.constants.start.weight(x) as f32);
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
            x: xs,
            offset_gain: model.constants.offset_gain() as f32,
            z0: vec![0.0; d],
        }
    }

    /// The same table with the initial state `z0` (f64, `tau v0` from [`super::start_z`];
    /// empty: at rest), rounded to f32.
    pub fn with_start_z(mut self, z0: &[f64]) -> PhaseTable {
        self.z0 = if z0.is_empty() {
            vec![0.0; self.dofs]
        } else {
            z0.iter().map(|v| *v as f32).collect()
        };
        self
    }

    /// The start-term coefficients `o_d = c (y0_d - g_d)` in f32 (the order every engine uses).
    pub fn offsets(&self, y0: &[f32], goal: &[f32], out: &mut [f32]) {
        for ((o, a), g) in out.iter_mut().zip(y0).zip(goal) {
            *o = self.offset_gain * (a - g);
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
