//! The `learn`, `rollout` and `style` subcommands end to end through the binary.

use std::path::Path;

use crate::common;
use common::bin;

/// Six 2-DoF demos of different amplitude and duration, as CSV files in `dir`.
fn write_demos(dir: &Path) -> Vec<Vec<[f64; 3]>> {
    let mut all = Vec::new();
    for m in 0..6 {
        let dur = 1.0 + 0.2 * m as f64;
        let a = 0.5 + 0.1 * m as f64;
        let mut rows = Vec::new();
        let mut text = String::from("t,px,py\n");
        for i in 0..200 {
            let t = dur * i as f64 / 199.0;
            let u = t / dur;
            let x = a * (std::f64::consts::PI * u).sin().powi(2) + u;
            let y =
                (0.3 + 0.05 * ((m * m) % 5) as f64) * (2.0 * std::f64::consts::PI * u).sin() - u;
            text.push_str(&format!("{t},{x},{y}\n"));
            rows.push([t, x, y]);
        }
        std::fs::write(dir.join(format!("demo_{m}.csv")), text).unwrap();
        all.push(rows);
    }
    all
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn learn_rollout_demo_and_style_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let demos = dir.path().join("demos");
    std::fs::create_dir(&demos).unwrap();
    let data = write_demos(&demos);
    let model = dir.path().join("model.json");

    let out = bin()
        .args(["learn", "--demos"])
        .arg(&demos)
        // these demos start moving (dx/dt(0) = 1/T): the paper's form reproduces a start
        // velocity, the default acceleration form starts at rest
        .args(["--styles", "3", "--form", "paper", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("chosen J = 3")
            && text.contains("singular spectrum")
            && text.contains("demo_5"),
        "{text}"
    );

    // --demo 2 reproduces the second demonstration (file-name order): its start, goal, duration
    let traj = dir.path().join("traj.csv");
    let out = bin()
        .args(["rollout", "--model"])
        .arg(&model)
        .args(["--demo", "2", "--out"])
        .arg(&traj)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = read_csv(&traj);
    assert_eq!(
        header,
        ["t", "px", "py", "px_dot", "py_dot", "px_ddot", "py_ddot"]
    );
    let demo = &data[1];
    assert_eq!(rows.len(), demo.len());
    let mut worst = 0.0f64;
    for (r, d) in rows.iter().zip(demo) {
        assert!(
            (r[0] - d[0]).abs() < 1e-9,
            "time grid differs: {} vs {}",
            r[0],
            d[0]
        );
        worst = worst.max((r[1] - d[1]).abs()).max((r[2] - d[2]).abs());
    }
    assert!(worst < 0.01, "max deviation from demo 2: {worst}");

    // style: the inferred style of demo 2 is close to its learned style (printed first line)
    let out = bin()
        .args(["style", "--model"])
        .arg(&model)
        .arg("--motion")
        .arg(demos.join("demo_1.csv"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let learned: Vec<f64> = m["styles"][1]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for j in 0..3 {
        assert!((s[j] - learned[j]).abs() < 1e-2, "{s:?} vs {learned:?}");
    }
    assert!(String::from_utf8_lossy(&out.stderr).contains("nearest demonstration: 2"));

    // an explicit style, goal, tau and duration (both given: taken as given, so the
    // motion runs on past its own time): the goal is reached when it runs long enough
    let out = bin()
        .args(["rollout", "--model"])
        .arg(&model)
        .args([
            "--style",
            &format!("{},{},{}", learned[0], learned[1], learned[2]),
            "--goal",
            "2,-3",
            "--tau",
            &m["constants"]["tau"].to_string(),
            "--duration",
            "6",
            "--out",
        ])
        .arg(&traj)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, rows) = read_csv(&traj);
    let last = rows.last().unwrap();
    assert!(
        (last[1] - 2.0).abs() < 1e-3 && (last[2] + 3.0).abs() < 1e-3,
        "{last:?}"
    );
}

#[test]
fn bad_flags_and_files_fail_with_clear_messages() {
    let dir = tempfile::tempdir().unwrap();
    let demos = dir.path().join("demos");
    std::fs::create_dir(&demos).unwrap();
    write_demos(&demos);
    let model = dir.path().join("model.json");
    let ok = bin()
        .args(["learn", "--demos"])
        .arg(&demos)
        .args(["--styles", "2", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(ok.status.success());
    let traj = dir.path().join("t.csv");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "learn".into(),
                "--demos".into(),
                dir.path().join("none").display().to_string(),
                "--out".into(),
                "x.json".into(),
            ],
            "none",
        ),
        (
            vec![
                "learn".into(),
                "--demos".into(),
                demos.display().to_string(),
                "--styles".into(),
                "9".into(),
                "--out".into(),
                "x.json".into(),
            ],
            "--styles",
        ),
        (
            vec![
                "learn".into(),
                "--demos".into(),
                demos.display().to_string(),
                "--kernels".into(),
                "1".into(),
                "--out".into(),
                "x.json".into(),
            ],
            "--kernels",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                model.display().to_string(),
                "--style".into(),
                "1,2,3".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "expected 2",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                model.display().to_string(),
                "--demo".into(),
                "7".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "--demo",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                model.display().to_string(),
                "--demo".into(),
                "0".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "1-based",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                model.display().to_string(),
                "--style".into(),
                "1,x".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "not a number",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                model.display().to_string(),
                "--demo".into(),
                "1".into(),
                "--dt".into(),
                "-1".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "--dt",
        ),
        (
            vec![
                "rollout".into(),
                "--model".into(),
                demos.join("demo_0.csv").display().to_string(),
                "--demo".into(),
                "1".into(),
                "--out".into(),
                traj.display().to_string(),
            ],
            "demo_0.csv",
        ),
    ];
    for (args, needle) in cases {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: `{err}` lacks `{needle}`");
    }
}

#[test]
fn rollout_with_arm_adds_tip_and_elbow_columns() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/arm4.urdf");
    let swing = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/demos/swing");
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json");
    let out = bin()
        .args(["learn", "--demos"])
        .arg(&swing)
        .args(["--styles", "3", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let traj = dir.path().join("t.csv");
    let out = bin()
        .args(["rollout", "--model"])
        .arg(&model)
        .args(["--demo", "1", "--arm"])
        .arg(&urdf)
        .arg("--out")
        .arg(&traj)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = read_csv(&traj);
    assert_eq!(
        &header[header.len() - 6..],
        ["tip_x", "tip_y", "tip_z", "elbow_x", "elbow_y", "elbow_z"]
    );
    // the columns are the arm's FK of the joint columns
    let arm = sdmp::arm::Arm::from_urdf_file(&urdf, None, None).unwrap();
    for r in rows.iter().step_by(37) {
        let pose = arm.fk(&r[1..5]);
        for (a, b) in pose.tip.iter().chain(&pose.elbow).zip(&r[r.len() - 6..]) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
