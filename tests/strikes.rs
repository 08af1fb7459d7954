//! The strikes set (`examples/demos/strikes/`, written by `examples/make_demos.rs`): data
//! shaped like recorded table-tennis strikes of a 7-DoF WAM. Checks its shape (count, DoFs,
//! joint names = `examples/arm7.urdf`'s, durations, sessions, 500 Hz with a few irregular
//! intervals, rest at the start, the ball and the racket's velocity and frame at the hit
//! as the samples give them), that the URDF with fixed base and tool joints loads with
//! the single leaf as tip, that the set learns, and that a sweep hits a manifest ball.
#![allow(clippy::needless_range_loop)]

use std::path::{Path, PathBuf};

use sdmp::arm::Arm;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dir() -> PathBuf {
    root().join("examples/demos/strikes")
}

fn arm7() -> Arm {
    Arm::from_urdf_file(root().join("examples/arm7.urdf"), None, None).expect("arm7.urdf loads")
}

fn manifest() -> serde_json::Value {
    let text = std::fs::read_to_string(dir().join("manifest.json")).expect("manifest");
    serde_json::from_str(&text).expect("manifest is JSON")
}

fn vec3(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[test]
fn arm7_loads_with_fixed_base_and_tool_joints() {
    let arm = arm7();
    assert_eq!(arm.dof(), 7);
    assert_eq!(arm.tip_link(), "racket");
    let names: Vec<String> = (1..=7).map(|i| format!("wam_j{i}")).collect();
    assert_eq!(arm.joint_names(), &names[..]);
    // pointing up at q = 0: pedestal 0.5 + shoulder 0.346 + 0.55 + 0.30 + 0.06 + 0.18
    let p = arm.fk(&[0.0; 7]);
    assert!((p.tip[2] - 1.936).abs() < 1e-9, "{p:?}");
    assert!((p.tip[0] - 0.03).abs() < 1e-9, "{p:?}");
    // the elbow point is wam_j4's origin
    assert_eq!(arm.elbow_joint(), 3);
    assert!((p.elbow[2] - 1.396).abs() < 1e-9 && (p.elbow[0] - 0.045).abs() < 1e-9);
    // the WAM's joint ranges
    assert_eq!(arm.limits()[3], (-0.9, 3.1));
    assert_eq!(arm.limits()[4], (-4.76, 1.24));
}

#[test]
fn strikes_set_has_the_shape_of_recorded_strikes() {
    let demos = sdmp::io::demos::load(dir()).expect("strikes load");
    let arm = arm7();
    let m = manifest();
    let entries = m["demos"].as_array().expect("demos");
    assert!((30..=36).contains(&demos.len()), "{} strikes", demos.len());
    assert_eq!(entries.len(), demos.len());
    assert_eq!(demos.dofs(), 7);
    assert_eq!(demos.dof_names(), arm.joint_names(), "named joint columns");

    let mut sessions = std::collections::BTreeMap::<i64, Vec<f64>>::new();
    let mut irregular = 0;
    for (demo, e) in demos.demos().iter().zip(entries) {
        let name = e["file"].as_str().expect("file");
        assert_eq!(format!("{}.csv", demo.name()), name);
        let t = demo.times();
        assert_eq!(t[0], 0.0, "{name}: t starts at 0");
        let dur = demo.duration();
        assert!((0.35..=0.95).contains(&dur), "{name}: duration {dur}");
        assert!((dur - e["duration"].as_f64().unwrap()).abs() < 1e-4);
        // 500 Hz, with at most a few irregular intervals
        let odd = t
            .windows(2)
            .filter(|w| ((w[1] - w[0]) - 0.002).abs() > 1e-6)
            .count();
        assert!(odd <= 2, "{name}: {odd} irregular intervals");
        if odd > 0 {
            irregular += 1;
            assert!(
                e.get("irregular").is_some(),
                "{name}: irregular but not in the manifest"
            );
        }
        // at rest at the start: over the first 4 ms every joint moves less than 0.1 rad/s
        // on average (one encoder count of the wrist is 0.04 rad/s over 4 ms)
        for d in 0..7 {
            let v = (demo.position(2)[d] - demo.position(0)[d]) / (t[2] - t[0]);
            assert!(v.abs() < 0.1, "{name}: joint {} starts at {v} rad/s", d + 1);
        }
        // starts at its session's posture
        let start = vec3(&e["start"]);
        for d in 0..7 {
            assert!((start[d] - demo.y0()[d]).abs() < 1e-4);
        }
        let s = e["session"].as_i64().expect("session");
        let session_start = sessions.entry(s).or_insert_with(|| demo.y0().to_vec());
        for d in 0..7 {
            assert!(
                (session_start[d] - demo.y0()[d]).abs() < 1e-3,
                "{name}: start differs from its session's"
            );
        }
        // the ball is the racket position at hit_time (the samples bracket it closely)
        let ball = vec3(&e["ball"]);
        let hit = e["hit_time"].as_f64().unwrap();
        let mut q = vec![0.0; 7];
        demo.interpolate(hit, &mut q);
        let tip = arm.fk(&q).tip;
        let miss = (0..3)
            .map(|a| (tip[a] - ball[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            miss < 5e-3,
            "{name}: racket {miss} m from its ball at the hit"
        );
        // the racket at the hit: its velocity J_pos qdot (m/s) and its frame's axes, as
        // the recorded samples give them (qdot by a central difference over +-4 ms)
        let v = vec3(&e["racket_velocity"]);
        let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let peak = e["peak_tip_speed"].as_f64().unwrap();
        assert!(
            (speed - peak).abs() < 2e-3,
            "{name}: |v| {speed} peak {peak}"
        );
        let (mut qa, mut qb) = (vec![0.0; 7], vec![0.0; 7]);
        demo.interpolate(hit - 0.004, &mut qa);
        demo.interpolate(hit + 0.004, &mut qb);
        let qdot: Vec<f64> = (0..7).map(|d| (qb[d] - qa[d]) / 0.008).collect();
        let got = sdmp::measure::tip_velocity(&arm, &q, &qdot);
        let dv = (0..3).map(|a| (got[a] - v[a]).powi(2)).sum::<f64>().sqrt();
        assert!(
            dv < 0.03 * speed,
            "{name}: velocity {got:?} recorded, {v:?} in the manifest"
        );
        let frame: Vec<Vec<f64>> = ["x", "y", "z"]
            .iter()
            .map(|a| vec3(&e["racket_frame"][a]))
            .collect();
        for (i, f) in frame.iter().enumerate() {
            let mut axis = [0.0; 3];
            axis[i] = 1.0;
            let n = sdmp::measure::racket_normal(&arm, &q, axis);
            let dot: f64 = (0..3).map(|a| n[a] * f[a]).sum();
            assert!(
                dot > 1.0f64.to_radians().cos(),
                "{name}: axis {i} {n:?} {f:?}"
            );
        }
        // right-handed and orthonormal (to the manifest's 4 decimals)
        let z = [
            frame[0][1] * frame[1][2] - frame[0][2] * frame[1][1],
            frame[0][2] * frame[1][0] - frame[0][0] * frame[1][2],
            frame[0][0] * frame[1][1] - frame[0][1] * frame[1][0],
        ];
        assert!((0..3).all(|a| (z[a] - frame[2][a]).abs() < 1e-3), "{name}");
        // inside the joint limits
        for c in 0..demo.samples() {
            assert!(arm.limit_margin(demo.position(c)) > 0.05, "{name}");
        }
    }
    assert!(
        (3..=4).contains(&sessions.len()),
        "{} sessions",
        sessions.len()
    );
    assert!(
        (3..=10).contains(&irregular),
        "{irregular} files with irregular intervals"
    );
    // distinct start postures
    let starts: Vec<&Vec<f64>> = sessions.values().collect();
    for a in 0..starts.len() {
        for b in a + 1..starts.len() {
            let dist = (0..7)
                .map(|d| (starts[a][d] - starts[b][d]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(dist > 0.05, "sessions {a} and {b} start {dist} rad apart");
        }
    }
    // the files stay small
    let bytes: u64 = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    assert!(bytes < 5_000_000, "{bytes} bytes");
}

#[test]
fn strikes_learn_with_a_smooth_spectrum() {
    let demos = sdmp::io::demos::load(dir()).expect("strikes load");
    let (model, report) = sdmp::learn::learn(&demos, &Default::default()).expect("learns");
    let sv = &report.singular_values;
    eprintln!(
        "strikes: J = {} (energy {:.4}); singular values {}",
        report.styles,
        report.energy,
        sv.iter()
            .take(12)
            .map(|s| format!("{s:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    assert_eq!(model.dof_names, demos.dof_names());
    // no cliff: no ratio between neighbouring singular values among the first ten
    // exceeds 8 (the built-in sets drop by orders of magnitude after J)
    for w in sv[..10].windows(2) {
        assert!(w[0] / w[1] < 8.0, "cliff in {sv:?}");
    }
    // every strike is reproduced from its own style to a few percent of its range
    for d in &report.demos {
        assert!(
            d.rmse < 0.15 * d.range,
            "{}: rmse {} range {}",
            d.name,
            d.rmse,
            d.range
        );
    }
}

fn sweep(ball: &[f64], out: &Path) -> std::process::Output {
    let target = out.join("ball.json");
    std::fs::write(
        &target,
        format!(
            "{{\"ball\": {{\"position\": [{}, {}, {}], \"radius\": 0.01}}}}",
            ball[0], ball[1], ball[2]
        ),
    )
    .unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
        .arg("--target")
        .arg(&target)
        .arg("--demos")
        .arg(dir())
        .arg("--arm")
        .arg(root().join("examples/arm7.urdf"))
        .args(["--backend", "cpu", "--samples", "16384", "--quiet"])
        .arg("--out")
        .arg(out.join("result.json"))
        .output()
        .expect("sdmp-sweep runs")
}

#[test]
fn sweep_hits_a_manifest_ball_on_arm7() {
    let m = manifest();
    let tmp = tempfile::tempdir().unwrap();
    let ball = vec3(&m["demos"][16]["ball"]);
    let out = sweep(&ball, tmp.path());
    assert!(
        out.status.success(),
        "exit {:?}\n{}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
