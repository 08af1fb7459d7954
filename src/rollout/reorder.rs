//! A trajectory's DoFs in another order (the user's or the model's DoF order, before a
//! trajectory is written or handed back): a pure permutation of the columns, no value
//! changes.

use super::Trajectory;
use crate::{Error, Result};

/// `traj` with its DoFs in the order of `names` (each a name of `traj.dof_names`).
pub fn reordered(traj: &Trajectory, names: &[String]) -> Result<Trajectory> {
    let d = traj.dofs();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            traj.dof_names.iter().position(|m| m == n).ok_or_else(|| {
                Error::invalid(
                    "trajectory",
                    format!("has no DoF `{n}` (it has {:?})", traj.dof_names),
                )
            })
        })
        .collect::<Result<_>>()?;
    let pick = |v: &[f64]| -> Vec<f64> {
        v.chunks_exact(d)
            .flat_map(|row| idx.iter().map(move |&i| row[i]))
            .collect()
    };
    Ok(Trajectory {
        dof_names: names.to_vec(),
        t: traj.t.clone(),
        positions: pick(&traj.positions),
        velocities: pick(&traj.velocities),
        accelerations: pick(&traj.accelerations),
    })
}
