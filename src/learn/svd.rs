//! Step (iii): the SVD of the stacked targets into styles and basis targets.
//!
//! Row m of `F_target^all` (M x D*C) concatenates the targets of all DoFs of demo m.
//! Optionally each DoF is divided by the RMS of its targets over all demos first
//! ([`DofScaling::Rms`]; default [`DofScaling::None`], the paper's form); the scale is
//! multiplied back into the basis. With `F = U Sigma V^T` (faer thin SVD, computed on the
//! tall `F^T = Ua Sa Va^T`, so `U = Va`, `V = Ua`):
//!
//! * `S = U[:, ..J]`, the styles of the demos (row m is demo m's style);
//! * `F_basis = (Sigma V^T)[..J, :]`, each basis row split back into per-DoF basis targets.
//!
//! **Sign convention:** each pair (u_j, v_j) is flipped so that `sum_m u_mj >= 0`.
//! J is chosen by the leave-one-out rule of [`super::rank`] ([`StyleCount::CrossValidated`],
//! default), or is [`StyleCount::Fixed`], or the smallest J whose singular values hold a
//! fraction E of `sum sigma^2` ([`StyleCount::Energy`]). The reason is kept for the report.

use faer::Mat;

use super::{DofScaling, StyleCount};
use crate::{Error, Result};

/// What step (iii) hands to step (iv) and the model.
pub(crate) struct StyleBasis {
    /// Every singular value of `F_target^all`, non-increasing.
    pub sigma: Vec<f64>,
    /// The chosen J.
    pub styles: usize,
    /// Fraction of `sum sigma^2` held by the first J.
    pub energy: f64,
    /// Why this J (one line).
    pub reason: String,
    /// M rows of S, each of length J.
    pub style_rows: Vec<Vec<f64>>,
    /// Basis targets, C x (D*J), column `d*J + j`.
    pub basis: Mat<f64>,
    /// Per-DoF scale applied before the SVD (1 when none).
    pub dof_scale: Vec<f64>,
}

/// Per-DoF scale of the targets `rows[m][d*C + c]` (see the module docs).
fn dof_scale(rows: &[Vec<f64>], dn: usize, cn: usize, scaling: DofScaling) -> Vec<f64> {
    let m = rows.len();
    match scaling {
        DofScaling::None => vec![1.0; dn],
        DofScaling::Rms => (0..dn)
            .map(|d| {
                let ss: f64 = rows
                    .iter()
                    .map(|r| r[d * cn..(d + 1) * cn].iter().map(|v| v * v).sum::<f64>())
                    .sum();
                let rms = (ss / (m * cn) as f64).sqrt();
                if rms > 0.0 && rms.is_finite() {
                    rms
                } else {
                    1.0
                }
            })
            .collect(),
    }
}

/// Factors the targets `rows[m][d*C + c]` of M demos with D DoFs on C samples.
pub(crate) fn decompose(
    rows: &[Vec<f64>],
    dn: usize,
    cn: usize,
    scaling: DofScaling,
    count: StyleCount,
) -> Result<StyleBasis> {
    let m = rows.len();
    let dof_scale = dof_scale(rows, dn, cn, scaling);
    let cols = dn * cn;
    let ft = Mat::<f64>::from_fn(cols, m, |r, mm| rows[mm][r] / dof_scale[r / cn]);
    let svd = ft.thin_svd().map_err(|e| Error::Numerical {
        what: "SVD of F_target".into(),
        message: format!("{e:?}"),
    })?;
    let sigma: Vec<f64> = (0..m.min(cols)).map(|i| svd.S()[i]).collect();
    let total: f64 = sigma.iter().map(|s| s * s).sum();
    if !(total.is_finite()) {
        return Err(Error::Numerical {
            what: "SVD of F_target".into(),
            message: "non-finite singular values".into(),
        });
    }
    let mut reason = String::new();
    let jn = match count {
        StyleCount::Fixed(j) => {
            reason = format!("fixed by --styles {j}");
            j.min(sigma.len())
        }
        StyleCount::CrossValidated => {
            let scaled: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| {
                    r.iter()
                        .enumerate()
                        .map(|(i, v)| v / dof_scale[i / cn])
                        .collect()
                })
                .collect();
            let choice = super::rank::choose(&scaled)?;
            reason = choice.reason();
            choice.styles
        }
        StyleCount::Energy(e) => {
            let mut acc = 0.0;
            let mut j = sigma.len();
            for (i, s) in sigma.iter().enumerate() {
                acc += s * s;
                if acc >= e * total * (1.0 - 1e-12) {
                    j = i + 1;
                    break;
                }
            }
            j
        }
    };
    let energy = if total > 0.0 {
        sigma[..jn].iter().map(|s| s * s).sum::<f64>() / total
    } else {
        1.0
    };
    if let StyleCount::Energy(e) = count {
        reason = format!(
            "the first {jn} singular values hold {:.2} % >= {:.2} % of the energy (--energy)",
            100.0 * energy,
            100.0 * e
        );
    }
    let (ua, va) = (svd.U(), svd.V());
    let mut style_rows = vec![vec![0.0; jn]; m];
    let mut basis = Mat::<f64>::zeros(cn, dn * jn);
    for j in 0..jn {
        let sum: f64 = (0..m).map(|mm| va[(mm, j)]).sum();
        let sign = if sum < 0.0 { -1.0 } else { 1.0 };
        for (mm, row) in style_rows.iter_mut().enumerate() {
            row[j] = sign * va[(mm, j)];
        }
        for d in 0..dn {
            for c in 0..cn {
                basis[(c, d * jn + j)] = sign * sigma[j] * ua[(d * cn + c, j)] * dof_scale[d];
            }
        }
    }
    Ok(StyleBasis {
        sigma,
        styles: jn,
        energy,
        reason,
        style_rows,
        basis,
        dof_scale,
    })
}
