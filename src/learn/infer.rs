//! Style inference: the style of a new demonstration under a learned model.
//!
//! The demonstration is aligned to the nominal grid and its targets `f_dc` computed as in
//! steps (i)-(ii) (divided by `g_d - y0_d` under the goal-offset forcing scale). The style
//! is the weighted least-squares projection onto the model's basis forcings
//! `B_dj(x_c)` (the learned runtime form, eq (9) without s and k_d):
//!
//! `s = argmin_s sum_{c,d} w_d (f_dc - sum_j s_j B_dj(x_c))^2`, `w_d = 1 / scale_d^2`,
//!
//! with the same DoF weighting as the SVD. The J x J normal equations get a relative
//! ridge `1e-12 trace / J` and are solved by Cholesky (faer).

use faer::Mat;

use super::targets::{align, targets};
use super::Demonstration;
use crate::dmp::ForcingScale;
use crate::model::Model;
use crate::{Error, Result};

/// Infers the style of a new demonstration under `model` (least-squares projection onto
/// the model's basis forcings; see the module docs).
pub fn infer_style(model: &Model, demo: &Demonstration) -> Result<Vec<f64>> {
    let (dn, jn, cn) = (model.dofs(), model.n_styles(), model.samples);
    if demo.dofs() != dn {
        return Err(Error::Dimension {
            what: format!("DoFs of demonstration \"{}\"", demo.name()),
            expected: dn,
            got: demo.dofs(),
        });
    }
    let y = align(demo, cn);
    let mut f = targets(&y, dn, model.dt, &model.constants, model.constants.tau);
    if model.forcing_scale == ForcingScale::GoalOffset {
        for d in 0..dn {
            let k = demo.goal()[d] - demo.y0()[d];
            if k == 0.0 {
                return Err(Error::invalid(
                    "demonstration",
                    format!(
                        "g - y0 = 0 for DoF {} under the goal_offset forcing scale",
                        d + 1
                    ),
                ));
            }
            f[d * cn..(d + 1) * cn].iter_mut().for_each(|v| *v /= k);
        }
    }
    project_style(&model.dof_scale, jn, cn, &f, "style inference", |c, out| {
        let x = model
            .constants
            .phase(c as f64 * model.dt, model.constants.tau);
        model.basis_forcing(x, out);
    })
}

/// The weighted least-squares style of the targets `f` (`[d][c]`, `C = cn` points) on the
/// basis forcings that `basis(c, out)` writes (`out[d * J + j]`): the normal equations of
/// `sum_{c,d} w_d (f_dc - sum_j s_j B_dj(c))^2`, `w_d = 1 / scale_d^2`, with the relative
/// ridge `1e-12 trace / J`, by Cholesky. Shared by the discrete and the rhythmic
/// inference; `what` names the failing one.
pub(crate) fn project_style(
    dof_scale: &[f64],
    jn: usize,
    cn: usize,
    f: &[f64],
    what: &str,
    mut basis: impl FnMut(usize, &mut [f64]),
) -> Result<Vec<f64>> {
    let dn = dof_scale.len();
    let mut a = Mat::<f64>::zeros(jn, jn);
    let mut b = Mat::<f64>::zeros(jn, 1);
    let mut row = vec![0.0; dn * jn];
    for c in 0..cn {
        basis(c, &mut row);
        for d in 0..dn {
            let w = 1.0 / (dof_scale[d] * dof_scale[d]);
            for j in 0..jn {
                let bj = row[d * jn + j];
                b[(j, 0)] += w * bj * f[d * cn + c];
                for l in 0..jn {
                    a[(j, l)] += w * bj * row[d * jn + l];
                }
            }
        }
    }
    let trace: f64 = (0..jn).map(|j| a[(j, j)]).sum();
    for j in 0..jn {
        a[(j, j)] += 1e-12 * trace / jn as f64;
    }
    let llt = a.llt(faer::Side::Lower).map_err(|e| Error::Numerical {
        what: what.into(),
        message: format!("normal equations are singular ({e:?})"),
    })?;
    let s = faer::linalg::solvers::Solve::solve(&llt, &b);
    let style: Vec<f64> = (0..jn).map(|j| s[(j, 0)]).collect();
    if style.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical {
            what: what.into(),
            message: "non-finite style".into(),
        });
    }
    Ok(style)
}
