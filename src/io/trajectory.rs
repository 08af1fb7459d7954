//! Writing a rolled-out trajectory as CSV.
//!
//! Columns: `t` (s), one position column per DoF (named as in the demonstrations),
//! one velocity column per DoF (`<name>_dot`, units/s), then any extra columns the
//! caller adds (e.g. `tip_x,tip_y,tip_z,elbow_x,elbow_y,elbow_z` in m from an arm's FK).
//! Numbers are written in Rust's shortest round-trip form.

use std::io::Write;
use std::path::Path;

use crate::rollout::Trajectory;
use crate::{Error, Result};

/// Extra per-sample columns appended after the velocities.
#[derive(Debug, Clone, Default)]
pub struct ExtraColumns {
    /// Column names.
    pub names: Vec<String>,
    /// Values `[k][column]`, `names.len()` per sample.
    pub values: Vec<f64>,
}

/// Writes `traj` (and `extra`, if any) as CSV to `path`.
pub fn write_csv(
    path: impl AsRef<Path>,
    traj: &Trajectory,
    extra: Option<&ExtraColumns>,
) -> Result<()> {
    let path = path.as_ref();
    let mut buf = Vec::new();
    write_to(&mut buf, traj, extra)?;
    crate::io::atomic::write_bytes(path, &buf)
}

/// Writes the CSV text to any writer.
pub fn write_to(
    out: &mut impl Write,
    traj: &Trajectory,
    extra: Option<&ExtraColumns>,
) -> Result<()> {
    let d = traj.dofs();
    let n = traj.len();
    if let Some(x) = extra {
        if x.values.len() != x.names.len() * n {
            return Err(Error::Dimension {
                what: "extra trajectory columns".into(),
                expected: x.names.len() * n,
                got: x.values.len(),
            });
        }
    }
    let io = |e: std::io::Error| Error::io("<trajectory csv>", e);
    let mut header = vec!["t".to_string()];
    header.extend(traj.dof_names.iter().cloned());
    header.extend(traj.dof_names.iter().map(|s| format!("{s}_dot")));
    if let Some(x) = extra {
        header.extend(x.names.iter().cloned());
    }
    writeln!(out, "{}", header.join(",")).map_err(io)?;
    for k in 0..n {
        let mut line = format!("{}", traj.t[k]);
        for v in traj
            .position(k)
            .iter()
            .chain(&traj.velocities[k * d..(k + 1) * d])
        {
            line.push(',');
            line.push_str(&v.to_string());
        }
        if let Some(x) = extra {
            let w = x.names.len();
            for v in &x.values[k * w..(k + 1) * w] {
                line.push(',');
                line.push_str(&v.to_string());
            }
        }
        writeln!(out, "{line}").map_err(io)?;
    }
    Ok(())
}
