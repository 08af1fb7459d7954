//! `--export` of a sweep: the JointTrajectory JSON of the best motion, checked against
//! the arm's limits.

use std::path::Path;

use sdmp::arm::Arm;
use sdmp::report;
use sdmp::rollout::Trajectory;
use sdmp::{Error, Result};

/// `--export`: writes `traj` (user DoF order) as JointTrajectory JSON, after checking it
/// against the joint velocity limits (a warning, or with `strict` an error and no file);
/// on an `arm` with an execution (`order` as in [`Fitted`]) against all of its limits,
/// on the exported points.
pub fn export(
    path: &Path,
    traj: &Trajectory,
    limits: &[(String, Option<f64>)],
    rate: Option<f64>,
    strict: bool,
    arm: Option<(&Arm, Option<&[usize]>)>,
) -> Result<()> {
    let jt = report::export::from_trajectory(traj, rate)?;
    let text: Vec<String> = match arm.filter(|(a, _)| a.execution().is_some()) {
        Some((a, order)) => report::export::execution_violations(&jt, a, order)
            .iter()
            .map(ToString::to_string)
            .collect(),
        None => report::export::velocity_excess(&jt, limits)
            .iter()
            .map(ToString::to_string)
            .collect(),
    };
    if !text.is_empty() {
        if strict {
            return Err(Error::invalid(
                "--strict-limits",
                format!("{} not written: {}", path.display(), text.join("; ")),
            ));
        }
        eprintln!(
            "warning: {}: {} (--strict-limits makes this an error)",
            path.display(),
            text.join("; ")
        );
    }
    report::export::write_json(path, &jt)
}

/// The URDF velocity limit of the joint each user DoF (named `dof_names`) drives
/// (`order` as in [`Fitted`]).
pub fn velocity_limits(
    arm: &Arm,
    dof_names: &[String],
    order: Option<&[usize]>,
) -> Vec<(String, Option<f64>)> {
    (0..arm.dof())
        .filter_map(|a| {
            let u = order.map_or(a, |o| o[a]);
            Some((dof_names.get(u)?.clone(), arm.velocity_limits()[a]))
        })
        .collect()
}
