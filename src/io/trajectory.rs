//! Reading a motion CSV back as a [`Demonstration`]: the rollout CSV that
//! [`crate::report::trajectory`] writes (or any CSV with a `t` column and one column per
//! DoF), the position columns named as the model's DoFs, every other column ignored.

use std::path::Path;

use crate::demo::Demonstration;
use crate::{Error, Result};

/// Reads a motion CSV: the time column `t` and the position columns named `dof_names`
/// (taken in that order), every other column (`<name>_dot`, `<name>_ddot`, `tip_x`, ...)
/// ignored. A file without a header (columns `q1..qD`) with one column per DoF maps by
/// order. A DoF without a column is an error naming it.
pub fn read_motion(file: &Path, dof_names: &[String]) -> Result<Demonstration> {
    let (names, demo) = crate::io::demos::load_csv(file)?;
    if names == dof_names {
        return Ok(demo);
    }
    if crate::arm::generic_names(&names) && names.len() == dof_names.len() {
        return Ok(demo); // no header: by order
    }
    let idx: Vec<usize> = dof_names
        .iter()
        .filter_map(|n| names.iter().position(|m| m == n))
        .collect();
    if idx.len() != dof_names.len() {
        let missing: Vec<&str> = dof_names
            .iter()
            .filter(|n| !names.contains(n))
            .map(String::as_str)
            .collect();
        return Err(Error::parse(
            file,
            Some("line 1".into()),
            format!(
                "no column for the model's DoF(s) [{}] (columns: {}); the motion needs `t` and one position column per DoF, named as the model's",
                missing.join(", "),
                names.join(", ")
            ),
        ));
    }
    let w = names.len();
    let positions: Vec<f64> = demo
        .positions()
        .chunks_exact(w)
        .flat_map(|row| idx.iter().map(move |&i| row[i]))
        .collect();
    Demonstration::new(
        demo.name().to_string(),
        dof_names.len(),
        demo.times().to_vec(),
        positions,
    )
    .map_err(|e| Error::parse(file, None, e.to_string()))
}
