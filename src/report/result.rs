//! Writers for a sweep's results: the result JSON and the best motion's CSV.
//!
//! **Result JSON** (`--out`, [`crate::sweep::SweepResult`] serialised with
//! `format_version`): one object for one target, an array of objects for several. Fields:
//! `target`, `met`, `reachable`, `unreachable_reason`, `best` (`style`, `measures`,
//! `stage`), `top` (K distinct styles with their measures, best first), `stages` (per
//! stage: `name`, `rollouts`, `seconds`, `best_cost`), `rollouts`, `seconds`, `backend`
//! (`backend`, `adapter`, `device_type`), `seed`, `samples`, `rounds`, `region`, `setup`,
//! `model`, `arm`, `situation`, `inputs` (absolute paths of the model file or the
//! demonstrations, and of the URDF with its `base`/`tip`, for `sdmp-sweep view`; and
//! `inputs.relative`, the same files relative to the result file's folder,
//! [`record_relative_inputs`], which `view` tries first, [`recorded_input`]). `measures`
//! holds `met`, `hit`/`miss_distance`/`miss_time` (ball) or
//! `cleared`/`clearance`/`clearance_time` (obstacle), `limit_margin`, `feasible`,
//! `naturalness`, `diverged`; on an arm with execution limits (`--limits`,
//! `--velocity-scale`, ...: [`crate::arm::limits`]) also `limits` (per joint `{joint,
//! velocity, acceleration, jerk, torque}`, each `{peak, time, limit}`), `self_distance`
//! (`{distance, time, pair}`), `link_clearance` (obstacle: `{distance, time, link}`) and,
//! when infeasible, `binding` (`{subject, quantity, value, limit, unit, time, ratio}`,
//! [`crate::measure::limits`]); a non-finite number is written as `null`.
//!
//! **Timings** are the fields `seconds` (top level) and `stages[].seconds`, and only
//! those: every other field is a function of the inputs and the seed, so two runs with
//! the same seed write the same `result.json` once these are set aside (`backend.adapter`
//! names the engine, e.g. the shared cover table's size, never its build time).
//!
//! **Motion CSV** (`--trajectory`): the rollout CSV of [`crate::report::trajectory`] (`t`, the
//! joint angles, their velocities `<name>_dot` and accelerations `<name>_ddot`) with the
//! arm columns `tip_x,tip_y,tip_z,elbow_x,elbow_y,elbow_z` ([`arm_columns`], metres, base
//! frame), then `<name>_tau` (Nm, [`torque_columns`]) when the arm has a torque model.
//! With several targets, file K (1-based) of `--trajectory best.csv` is
//! `best-K.csv` ([`numbered`]), and likewise for `--plot`.
//!
//! `situation` (written when the caller sets it): `dof_names`, `start`, `goal`,
//! `duration`, `tau`, `dt` and `source` (`start`, `goal`, `duration`: `"demos' mean"` /
//! `"nominal demo"`, `"target file"` or `"flags"`), the situation every rollout was made in.

use std::path::{Component, Path, PathBuf};

use crate::measure::Motion;
use crate::report::trajectory::ExtraColumns;
use crate::sweep::report::RelativeInputs;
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

/// The torque columns `<name>_tau` (Nm) of a motion (arm joint order) on `arm`, when its
/// execution has a torque model (`None` otherwise): one column per DoF of the CSV, in the
/// CSV's order `dof_names`; `order[a]` is the index in `dof_names` of arm joint `a`
/// (`None`: the same order, as in [`crate::sweep::Fitted`]). `tau_k = ID(q_k, qd_k,
/// qdd_k)` at every sample.
pub fn torque_columns(
    arm: &crate::arm::Arm,
    motion: &Motion,
    dof_names: &[String],
    order: Option<&[usize]>,
) -> Option<ExtraColumns> {
    let model = arm.execution()?.torques.as_ref()?;
    let tr = &motion.trajectory;
    let dn = tr.dofs();
    let names = dof_names.iter().map(|n| format!("{n}_tau")).collect();
    let mut values = vec![0.0; tr.len() * dn];
    for k in 0..tr.len() {
        let tau = model.torques(
            tr.position(k),
            &tr.velocities[k * dn..(k + 1) * dn],
            &tr.accelerations[k * dn..(k + 1) * dn],
        );
        for (a, t) in tau.iter().enumerate().take(dn) {
            let u = order.map_or(a, |o| o[a]);
            values[k * dn + u] = *t;
        }
    }
    Some(ExtraColumns { names, values })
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

/// `path` made absolute against the working folder, `.` and `..` resolved lexically
/// (links are not followed, so two paths built from one working folder compare).
fn lexical_absolute(path: &Path) -> Option<PathBuf> {
    let abs = std::path::absolute(path).ok()?;
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                }
            }
            other => out.push(other),
        }
    }
    Some(out)
}

/// `path` relative to the folder `dir`: both made absolute (lexically), then the
/// components of `path` after their common prefix, behind one `..` for every component
/// of `dir` beyond it (`/a/b/c.json` from `/a/d` is `../b/c.json`; `.` for `dir`
/// itself). `None` when the two share no root (another drive).
pub fn relative_path(path: &Path, dir: &Path) -> Option<String> {
    let (p, d) = (lexical_absolute(path)?, lexical_absolute(dir)?);
    let (pc, dc): (Vec<Component>, Vec<Component>) =
        (p.components().collect(), d.components().collect());
    if pc.first() != dc.first() {
        return None;
    }
    let common = pc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..dc.len() {
        rel.push("..");
    }
    for c in &pc[common..] {
        rel.push(c.as_os_str());
    }
    if rel.as_os_str().is_empty() {
        rel.push(".");
    }
    Some(rel.display().to_string())
}

/// The folder a result file lies in (`.` for a bare file name).
fn folder_of(result_file: &Path) -> &Path {
    match result_file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Records in `result.inputs.relative` its input files relative to the folder of
/// `result_file` (the `--out` it is written to); nothing for `-` (stdout) or a result
/// without `inputs`.
pub fn record_relative_inputs(result: &mut SweepResult, result_file: &Path) {
    if crate::io::atomic::is_stdout(result_file) {
        return;
    }
    let Some(inputs) = result.inputs.as_mut() else {
        return;
    };
    let dir = folder_of(result_file);
    let rel = |p: &Option<String>| p.as_deref().and_then(|p| relative_path(Path::new(p), dir));
    inputs.relative = Some(RelativeInputs {
        map_file: rel(&inputs.map_file),
        model_file: rel(&inputs.model_file),
        demos: rel(&inputs.demos),
        arm_file: rel(&inputs.arm_file),
    });
}

/// The input file a result records under `key` (`"map_file"`, `"model_file"`, `"demos"`,
/// `"arm_file"`) in its `inputs` (JSON): the relative path joined to the folder of
/// `result_file` when that exists (the folder was moved with its inputs), else the
/// absolute path as recorded (which may be gone: the caller says so). `None` when the
/// result records no such file.
pub fn recorded_input(
    inputs: &serde_json::Value,
    key: &str,
    result_file: &Path,
) -> Option<PathBuf> {
    let absolute = inputs[key].as_str().map(PathBuf::from);
    let relative = inputs["relative"][key]
        .as_str()
        .map(|r| folder_of(result_file).join(r))
        .filter(|p| p.exists());
    relative.or(absolute)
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

    #[test]
    fn relative_paths_climb_out_of_the_result_folder() {
        let rel = |p: &str, d: &str| relative_path(Path::new(p), Path::new(d)).unwrap();
        assert_eq!(rel("/a/b/c.json", "/a/d"), "../b/c.json");
        assert_eq!(rel("/a/b/c.json", "/a/b"), "c.json");
        assert_eq!(rel("/a/b", "/a/b"), ".");
        assert_eq!(rel("/a/./x/../b/c", "/a/e/f/"), "../../b/c");
        assert_eq!(rel("/c", "/a/b"), "../../c");
        // Relative inputs against the same working folder.
        assert_eq!(
            rel("examples/demos/swing", "out"),
            "../examples/demos/swing"
        );
    }

    #[test]
    fn a_recorded_input_is_looked_up_relative_first() {
        let dir = std::env::temp_dir().join(format!("sdmp-recorded-input-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("demos")).unwrap();
        let result = dir.join("r.json");
        let inputs = serde_json::json!({
            "demos": "/nonexistent/demos",
            "arm_file": "/nonexistent/arm.urdf",
            "relative": {"demos": "demos", "arm_file": "arm.urdf"}
        });
        // The relative file exists: it wins; it does not: the absolute path, as recorded.
        assert_eq!(
            recorded_input(&inputs, "demos", &result),
            Some(dir.join("demos"))
        );
        assert_eq!(
            recorded_input(&inputs, "arm_file", &result),
            Some(PathBuf::from("/nonexistent/arm.urdf"))
        );
        assert_eq!(recorded_input(&inputs, "model_file", &result), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
