//! Every motion the sweep returns under execution limits is executable, re-measured
//! independently from the written trajectory CSV: the peaks of the test's own finite
//! differences of the positions (velocity, acceleration) and of the `_ddot` column
//! (jerk) against the limits of a `joint_limits.yaml` (written here), on
//! `examples/ball.json` with the built-in arm and on strikes of the strikes set with
//! arm7. And when none is: exit 2, naming the binding limit; `--export
//! --strict-limits` refuses an export over any limit.

use std::path::{Path, PathBuf};
use std::process::Output;

use sdmp::arm::dynamics::{Dynamics, Loads};
use sdmp::arm::Arm;

use crate::common::{bin, root};

/// `examples/limits/<arm>_joint_limits.yaml`.
pub(crate) fn example_limits(arm: &str) -> String {
    std::fs::read_to_string(root().join(format!("examples/limits/{arm}_joint_limits.yaml")))
        .unwrap()
}

/// A CSV: its header and rows.
pub(crate) struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    pub(crate) fn read(p: &Path) -> Csv {
        let text = std::fs::read_to_string(p).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        Csv { header, rows }
    }

    pub(crate) fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// The limits of one joint as the test reads them from its own yaml text (`None`: the
/// URDF's or none).
fn yaml_limit(yaml: &str, joint: &str, key: &str) -> Option<f64> {
    let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(yaml).unwrap();
    v["joint_limits"][joint][key].as_f64()
}

/// The URDF `<limit velocity>` of `joint` in `urdf` (read with a plain text search).
fn urdf_velocity(urdf: &str, joint: &str) -> Option<f64> {
    let at = urdf.find(&format!("<joint name=\"{joint}\""))?;
    let rest = &urdf[at..];
    let lim = &rest[rest.find("<limit")?..];
    let v = &lim[lim.find("velocity=\"")? + 10..];
    v[..v.find('"')?].parse().ok()
}

/// Re-measures the CSV against the limits: for every joint, the central differences of
/// the positions give the velocity and the second differences the acceleration; each
/// agrees with the `_dot` / `_ddot` column to the difference's own error bound, times 2
/// as the columns' differences under-estimate the derivatives' maxima between samples:
/// `h² max|q'''| / 6` for the velocity, and for the acceleration `h/6 |q'''(t+) -
/// q'''(t-)|`, as the rollout's forcing is linear between samples (a first-order hold)
/// so the jerk jumps at every sample: `q(t+h) + q(t-h) - 2q(t) = h² q'' + h³/6 (q'''+ -
/// q'''-) + O(h⁴)`; the jump is bounded by `h max|(jerk_k - jerk_{k-1}) / h|`. Each peak is within its limit; the
/// jerk `(qdd_k - qdd_{k-1}) / h` of the `_ddot` column is within the jerk limit.
pub(crate) fn check_executable(csv: &Csv, joints: &[String], yaml: &str, urdf: &str) -> usize {
    let t = csv.col("t");
    let n = t.len();
    assert!(n > 50, "{n} samples");
    let mut checked = 0;
    for j in joints {
        let q = csv.col(j);
        let qd = csv.col(&format!("{j}_dot"));
        let qdd = csv.col(&format!("{j}_ddot"));
        let h = t[1] - t[0];
        let mut jerk = vec![0.0; n];
        for k in 1..n {
            jerk[k] = (qdd[k] - qdd[k - 1]) / (t[k] - t[k - 1]);
        }
        let jerk_peak = jerk.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let snap_peak = (2..n)
            .map(|k| ((jerk[k] - jerk[k - 1]) / (t[k] - t[k - 1])).abs())
            .fold(0.0f64, f64::max);
        let (mut v_fd, mut a_fd) = (0.0f64, 0.0f64);
        for k in 1..n - 1 {
            let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
            let v = (q[k + 1] - q[k - 1]) / (h0 + h1);
            let a = 2.0 * ((q[k + 1] - q[k]) / h1 - (q[k] - q[k - 1]) / h0) / (h0 + h1);
            // + the f64 rounding of the differences (|q| <= 4, eps 2.2e-16: 4 eps |q| / h²)
            let (ev, ea) = (
                2.0 * h * h * jerk_peak / 6.0 + 1e-10,
                2.0 * h * h * snap_peak / 6.0 + 4.0 * 2.2e-16 * 4.0 / (h * h),
            );
            assert!(
                (v - qd[k]).abs() <= ev,
                "{j} at t = {}: position difference {v} vs _dot {} (bound {ev})",
                t[k],
                qd[k]
            );
            assert!(
                (a - qdd[k]).abs() <= ea,
                "{j} at t = {}: second difference {a} vs _ddot {} (bound {ea})",
                t[k],
                qdd[k]
            );
            v_fd = v_fd.max(v.abs());
            a_fd = a_fd.max(a.abs());
        }
        let v_col = qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let a_col = qdd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let vlim = yaml_limit(yaml, j, "max_velocity").or(urdf_velocity(urdf, j));
        if let Some(l) = vlim {
            assert!(v_col <= l, "{j}: |qd| {v_col} > {l}");
            assert!(v_fd <= l, "{j}: |dq/dt| {v_fd} > {l}");
            checked += 1;
        }
        if let Some(l) = yaml_limit(yaml, j, "max_acceleration") {
            assert!(a_col <= l, "{j}: |qdd| {a_col} > {l}");
            assert!(a_fd <= l, "{j}: |d2q/dt2| {a_fd} > {l}");
            checked += 1;
        }
        if let Some(l) = yaml_limit(yaml, j, "max_jerk") {
            assert!(jerk_peak <= l, "{j}: jerk {jerk_peak} > {l}");
            checked += 1;
        }
    }
    checked
}

/// The `_tau` columns are the library's RNEA (Pinocchio-tested, tests/dynamics.rs) on the
/// CSV's own `q`, `_dot`, `_ddot` columns (default gravity, no payload), to 1e-9
/// relative, and each joint's peak is within the URDF's effort.
pub(crate) fn check_torques(csv: &Csv, joints: &[String], arm: &Arm) {
    let dynamics = Dynamics::from_arm(arm)
        .unwrap()
        .expect("the arm has inertials");
    let cols = |suffix: &str| -> Vec<Vec<f64>> {
        joints
            .iter()
            .map(|j| csv.col(&format!("{j}{suffix}")))
            .collect()
    };
    let (q, qd, qdd, tau) = (cols(""), cols("_dot"), cols("_ddot"), cols("_tau"));
    let urdf = arm.urdf().unwrap();
    let n = q[0].len();
    let mut peak = vec![0.0f64; joints.len()];
    for k in 0..n {
        let at = |c: &Vec<Vec<f64>>| -> Vec<f64> { c.iter().map(|col| col[k]).collect() };
        let t = dynamics.torques(&at(&q), &at(&qd), &at(&qdd), &Loads::default());
        for d in 0..joints.len() {
            let err = (t[d] - tau[d][k]).abs();
            assert!(
                err <= 1e-9 * t[d].abs().max(1.0),
                "{} at k = {k}: {} vs {}",
                joints[d],
                tau[d][k],
                t[d]
            );
            peak[d] = peak[d].max(tau[d][k].abs());
        }
    }
    for (d, j) in joints.iter().enumerate() {
        let effort = urdf
            .joints
            .iter()
            .find(|u| &u.name == j)
            .unwrap()
            .limit
            .effort;
        assert!(peak[d] <= effort, "{j}: |tau| {} > {effort}", peak[d]);
    }
}

pub(crate) fn run(args: &[&str], dir: &Path) -> Output {
    bin()
        .current_dir(root())
        .args(args)
        .args(["--backend", "cpu"])
        .arg("--out")
        .arg(dir.join("result.json"))
        .output()
        .expect("sdmp-sweep runs")
}

pub(crate) fn text(o: &Output) -> String {
    format!(
        "exit {:?}\n{}\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

pub(crate) fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

pub(crate) fn result(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap()
}

#[test]
fn ball_swing_under_arm4_limits_is_executable() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let arm4 = example_limits("arm4");
    let yaml = write(d, "limits.yaml", &arm4);
    let csv = d.join("best.csv");
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let r = result(d);
    let m = &r["best"]["measures"];
    assert_eq!(m["met"], true);
    assert_eq!(m["feasible"], true);
    assert!(m.get("binding").is_none(), "{m}");
    let table = m["limits"].as_array().expect("limits table");
    assert_eq!(table.len(), 4);
    assert_eq!(table[0]["acceleration"]["limit"], 50.0);
    assert_eq!(table[0]["velocity"]["limit"], 7.0);
    assert_eq!(table[3]["torque"]["limit"], 40.0, "the URDF's effort");
    let urdf = std::fs::read_to_string(root().join("examples/arm4.urdf")).unwrap();
    let joints: Vec<String> = table
        .iter()
        .map(|r| r["joint"].as_str().unwrap().to_string())
        .collect();
    let c = Csv::read(&csv);
    assert_eq!(check_executable(&c, &joints, &arm4, &urdf), 12);
    check_torques(&c, &joints, &Arm::builtin());
    // the table's peaks are the CSV's (the same f64 motion)
    for row in table {
        let j = row["joint"].as_str().unwrap();
        let v = c
            .col(&format!("{j}_dot"))
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(row["velocity"]["peak"].as_f64().unwrap(), v, "{j}");
    }
    // every reported candidate is measured with the same limits
    for t in r["top"].as_array().unwrap() {
        assert!(t["measures"]["limits"].is_array());
    }
}

#[test]
fn no_feasible_motion_exits_2_naming_the_binding_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // the swing's shoulder_flexion acceleration peaks at about 35 rad/s²
    let yaml = write(
        d,
        "tight.yaml",
        "joint_limits:\n  shoulder_flexion: {has_acceleration_limits: true, max_acceleration: 30}\n",
    );
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("binding limit: shoulder_flexion acceleration")
            && err.contains("> 30.00 rad/s² at t = "),
        "{err}"
    );
    let r = result(d);
    let b = &r["best"]["measures"]["binding"];
    assert_eq!(b["subject"], "shoulder_flexion");
    assert_eq!(b["quantity"], "acceleration");
    assert_eq!(b["limit"], 30.0);
    assert!(b["value"].as_f64().unwrap() > 30.0);
    assert_eq!(r["best"]["measures"]["feasible"], false);
    assert_eq!(r["met"], false);
    assert!(err.contains("--duration MIN,MAX"), "{err}");
    // a duration range lets the search slow the swing down under the limit
    let csv = d.join("slow.csv");
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
            "--duration",
            "0.6,1.2",
            "--trajectory",
            csv.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let r = result(d);
    assert_eq!(r["best"]["measures"]["feasible"], true);
    let qdd = Csv::read(&csv).col("shoulder_flexion_ddot");
    let peak = qdd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak <= 30.0, "{peak}");
}

#[test]
fn strict_export_checks_every_limit_on_the_exported_points() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // a jerk limit the swing breaks (its elbow jerk peaks near 450 rad/s³)
    let yaml = write(
        d,
        "jerk.yaml",
        "joint_limits:\n  elbow: {has_jerk_limits: true, max_jerk: 300}\n",
    );
    let export = d.join("export.json");
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
            "--export",
            export.to_str().unwrap(),
            "--strict-limits",
            "--rate",
            "250",
        ],
        d,
    );
    // the search already finds it infeasible (exit 2), the export is refused (exit 1)
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--strict-limits") && err.contains("elbow jerk"),
        "{err}"
    );
    assert!(!export.exists());
    // with the limits it meets, the export is written
    let yaml = write(d, "ok.yaml", &example_limits("arm4"));
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
            "--export",
            export.to_str().unwrap(),
            "--strict-limits",
            "--rate",
            "250",
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(export.exists());
}

#[test]
fn strikes_under_arm7_limits_are_executable() {
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("examples/demos/strikes/manifest.json")).unwrap(),
    )
    .unwrap();
    let urdf = std::fs::read_to_string(root().join("examples/arm7.urdf")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let arm7 = example_limits("arm7");
    let yaml = write(d, "arm7.yaml", &arm7);
    for i in [3, 16, 25] {
        let b = &manifest["demos"][i]["ball"];
        let target = write(
            d,
            "ball.json",
            &format!("{{\"ball\": {{\"position\": {b}, \"radius\": 0.01}}}}"),
        );
        let csv = d.join(format!("strike{i}.csv"));
        let o = run(
            &[
                "--target",
                target.to_str().unwrap(),
                "--demos",
                "examples/demos/strikes",
                "--arm",
                "examples/arm7.urdf",
                "--limits",
                yaml.to_str().unwrap(),
                // the WAM's always-touching pairs (wam_link4/wam_link7 overlap at the start)
                "--srdf",
                "examples/arm7.srdf",
                "--samples",
                "16384",
                "--trajectory",
                csv.to_str().unwrap(),
            ],
            d,
        );
        assert!(o.status.success(), "strike {i}: {}", text(&o));
        let r = result(d);
        assert_eq!(r["best"]["measures"]["feasible"], true, "strike {i}");
        let sd = &r["best"]["measures"]["self_distance"];
        assert!(sd["distance"].as_f64().unwrap() >= 0.0, "strike {i}: {sd}");
        let joints: Vec<String> = (1..=7).map(|k| format!("wam_j{k}")).collect();
        let c = Csv::read(&csv);
        let n = check_executable(&c, &joints, &arm7, &urdf);
        assert_eq!(n, 21, "strike {i}: every limit checked");
        let arm = Arm::from_urdf_file(root().join("examples/arm7.urdf"), None, None).unwrap();
        check_torques(&c, &joints, &arm);
    }
}

#[test]
fn a_ball_reachable_only_over_a_torque_limit_exits_2_naming_the_joint() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let yaml = write(d, "limits.yaml", &example_limits("arm4"));
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            yaml.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let r = result(d);
    let peak = r["best"]["measures"]["limits"][3]["torque"]["peak"]
        .as_f64()
        .unwrap();
    assert!(peak > 1.0, "elbow torque {peak}");
    // the elbow's effort just under the swing's peak torque
    let limit = (0.9 * peak * 100.0).round() / 100.0;
    let tight = write(
        d,
        "torque.yaml",
        &format!("joint_limits:\n  elbow: {{has_effort_limits: true, max_effort: {limit}}}\n"),
    );
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--limits",
            tight.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("binding limit: elbow torque") && err.contains(" Nm at t = "),
        "{err}"
    );
    let b = &result(d)["best"]["measures"]["binding"];
    assert_eq!(
        (b["subject"].as_str(), b["quantity"].as_str()),
        (Some("elbow"), Some("torque"))
    );
    assert_eq!(b["limit"].as_f64(), Some(limit));
}
