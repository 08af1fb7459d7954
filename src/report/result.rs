//! Writers for a sweep's results: the result JSON and the best motion's CSV.
//!
//! **Result JSON** (`--out`, [`crate::sweep::SweepResult`] serialised with
//! `format_version`): one object for one target, an array of objects for several. Fields:
//! `target`, `met`, `reachable`, `unreachable_reason`, `best` (`style`, `measures`,
//! `stage`), `top` (K distinct styles with their measures, best first), `stages` (per
//! stage: `name`, `rollouts`, `seconds`, `best_cost`), `rollouts`, `seconds`, `backend`
//! (`backend`, `adapter`, `device_type`), `seed`, `samples`, `rounds`, `region`, `setup`,
//! `model`, `arm`, `situation`, `inputs` (absolute paths of the model file or the
//! demonstrations, and of the URDF with its `base`/`tip`, for `sdmp-sweep view`). `measures` holds `met`, `hit`/`miss_distance`/`miss_time` (ball) or
//! `cleared`/`clearance`/`clearance_time` (obstacle), `limit_margin`, `feasible`,
//! `naturalness`, `diverged`; a non-finite number is written as `null`.
//!
//! **Motion CSV** (`--trajectory`): the rollout CSV of [`crate::report::trajectory`] (`t`, the
//! joint angles, their velocities `<name>_dot` and accelerations `<name>_ddot`) with the
//! arm columns `tip_x,tip_y,tip_z,elbow_x,elbow_y,elbow_z` ([`arm_columns`], metres, base
//! frame). With several targets, file K (1-based) of `--trajectory best.csv` is
//! `best-K.csv` ([`numbered`]), and likewise for `--plot`.
//!
//! `situation` (written when the caller sets it): `dof_names`, `start`, `goal`,
//! `duration`, `tau`, `dt` and `source` (`start`, `goal`, `duration`: `"demos' mean"` /
//! `"nominal demo"`, `"target file"` or `"flags"`), the situation every rollout was made in.

use std::path::Path;

use crate::measure::Motion;
use crate::report::trajectory::ExtraColumns;
use crate::sweep::SweepResult;
use crate::{Error, Result};

/// The JSON text of one or more results (object for one, array for several).
pub fn to_json(results: &[SweepResult]) -> Result<String> {
    let text = if results.len() == 1 {
        serde_json::to_string_pretty(&results[0])
    } else {
        serde_json::to_string_pretty(results)
    };
    text.map_err(|e| Error::invalid("result", format!("could not serialise: {e}")))
}

/// Writes [`to_json`] to `path` atomically ([`crate::io::atomic`]; `-` writes to stdout).
pub fn write_json(path: impl AsRef<Path>, results: &[SweepResult]) -> Result<()> {
    let mut text = to_json(results)?;
    text.push('\n');
    crate::io::atomic::write_bytes(path.as_ref(), text.as_bytes())
}

/// The arm columns `tip_x,tip_y,tip_z,elbow_x,elbow_y,elbow_z` of a motion, for
/// [`crate::report::trajectory::write_csv`].
pub fn arm_columns(motion: &Motion) -> ExtraColumns {
    let names = ["tip_x", "tip_y", "tip_z", "elbow_x", "elbow_y", "elbow_z"]
        .map(String::from)
        .to_vec();
    let values = motion
        .tip
        .iter()
        .zip(&motion.elbow)
        .flat_map(|(t, e)| [t[0], t[1], t[2], e[0], e[1], e[2]])
        .collect();
    ExtraColumns { names, values }
}

/// `best.csv` -> `best-2.csv` for the second of several targets (`index` 0-based; the
/// first keeps `stem-1`). With one target the path is unchanged.
pub fn numbered(path: &Path, index: usize, count: usize) -> std::path::PathBuf {
    if count <= 1 {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(e) => format!("{stem}-{}.{}", index + 1, e.to_string_lossy()),
        None => format!("{stem}-{}", index + 1),
    };
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_paths() {
        assert_eq!(
            numbered(Path::new("out/best.csv"), 0, 1),
            Path::new("out/best.csv")
        );
        assert_eq!(
            numbered(Path::new("out/best.csv"), 1, 3),
            Path::new("out/best-2.csv")
        );
        assert_eq!(numbered(Path::new("plot"), 0, 2), Path::new("plot-1"));
    }
}
