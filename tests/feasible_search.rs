//! Feasibility everywhere (issue 23): the shared search, the map and the obstacle rule
//! return only executable motions under the example limits, each re-measured from its
//! written trajectory CSV by the test's own finite differences (`executable.rs`'s
//! `check_executable`: velocity and acceleration from the positions, jerk from the
//! `_ddot` column, against the yaml's limits and the URDF's velocities) and its torques by
//! RNEA on the CSV's columns against the URDF's efforts; the shared search steered under
//! a limit its unsteered answer broke; a ball reachable only over a torque limit exits 2
//! naming the joint in the shared search; a map built without limits never answers an
//! unexecutable stored motion as met; the reach over the box exits 2 under limits no
//! reach demonstration keeps; the SRDF beside the URDF is found without `--srdf`.

use std::path::Path;

use sdmp::arm::Arm;

use crate::common::{bin, root};
use crate::executable::{
    check_executable, check_torques, example_limits, result, run, text, write, Csv,
};

/// Three balls of the swing demonstrations (2, 3 and 9 of the manifest; 2 is
/// `examples/ball.json`'s) that have executable hits under arm4's example limits (six of
/// the fifteen do not, in the sweep as in the shared search: their follow-through needs
/// 29-50 rad/s² at shoulder_rotation against 25).
const BALLS: [[f64; 3]; 3] = [
    [0.3647, -0.4216, -0.2916],
    [0.3873, -0.3443, -0.2767],
    [0.4105, -0.246, -0.158],
];

fn targets(d: &Path) -> String {
    let balls: Vec<String> = BALLS
        .iter()
        .map(|p| {
            format!(
                "{{\"ball\": {{\"position\": [{}, {}, {}], \"radius\": 0.01}}}}",
                p[0], p[1], p[2]
            )
        })
        .collect();
    let p = write(d, "targets.json", &format!("[{}]", balls.join(",")));
    p.to_str().unwrap().to_string()
}

/// The results of a run of several targets.
fn results(d: &Path) -> Vec<serde_json::Value> {
    let v = result(d);
    v["results"]
        .as_array()
        .or(v.as_array())
        .cloned()
        .unwrap_or_else(|| vec![v.clone()])
}

fn arm4_joints() -> Vec<String> {
    [
        "shoulder_flexion",
        "shoulder_abduction",
        "shoulder_rotation",
        "elbow",
    ]
    .map(String::from)
    .to_vec()
}

/// Every result feasible and met, and its CSV `best-K.csv` executable by the test's own
/// measurement (12 limits: velocity, acceleration and jerk of each of arm4's joints).
fn assert_all_executable(d: &Path, n: usize, yaml: &str) {
    let urdf = std::fs::read_to_string(root().join("examples/arm4.urdf")).unwrap();
    let rs = results(d);
    assert_eq!(rs.len(), n);
    for (k, r) in rs.iter().enumerate() {
        let m = &r["best"]["measures"];
        assert_eq!(m["feasible"], true, "target {}: {m}", k + 1);
        assert_eq!(m["met"], true, "target {}", k + 1);
        let csv = Csv::read(&d.join(format!("best-{}.csv", k + 1)));
        assert_eq!(check_executable(&csv, &arm4_joints(), yaml, &urdf), 12);
        check_torques(&csv, &arm4_joints(), &Arm::builtin());
    }
}

#[test]
fn shared_search_returns_only_executable_motions() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let arm4 = example_limits("arm4");
    let yaml = write(d, "limits.yaml", &arm4);
    let csv = d.join("best.csv");
    let o = run(
        &[
            "--targets",
            &targets(d),
            "--search",
            "shared",
            "--limits",
            yaml.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_all_executable(d, 3, &arm4);
    // Steered: under 34 rad/s² at shoulder_flexion the most natural hit of the example
    // ball (35.1 rad/s²) breaks it; the shared search without execution rows answered
    // its Gauss-Newton point at 34.6 (exit 2), with them a hit at 33.8.
    let tight = arm4.replace("max_acceleration: 50.0", "max_acceleration: 34.0");
    assert_ne!(tight, arm4);
    let yaml = write(d, "tight.yaml", &tight);
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--search",
            "shared",
            "--limits",
            yaml.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let m = &result(d)["best"]["measures"];
    assert_eq!(m["feasible"], true, "{m}");
    let urdf = std::fs::read_to_string(root().join("examples/arm4.urdf")).unwrap();
    let c = Csv::read(&csv);
    assert_eq!(check_executable(&c, &arm4_joints(), &tight, &urdf), 12);
    check_torques(&c, &arm4_joints(), &Arm::builtin());
}

/// The example ball's elbow torque peak under the example limits (shared search), and
/// a limits file whose elbow effort is 90 % of it.
fn tight_elbow(d: &Path, search: &str) -> (f64, std::path::PathBuf) {
    let yaml = write(d, "limits.yaml", &example_limits("arm4"));
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--search",
            search,
            "--limits",
            yaml.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    let peak = result(d)["best"]["measures"]["limits"][3]["torque"]["peak"]
        .as_f64()
        .unwrap();
    let limit = (0.9 * peak * 100.0).round() / 100.0;
    let tight = write(
        d,
        "torque.yaml",
        &format!("joint_limits:\n  elbow: {{has_effort_limits: true, max_effort: {limit}}}\n"),
    );
    (limit, tight)
}

fn assert_exit_2_elbow_torque(o: &std::process::Output, d: &Path, limit: f64) {
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("binding limit: elbow torque") && err.contains(" Nm at t = "),
        "{err}"
    );
    let r = result(d);
    let b = &r["best"]["measures"]["binding"];
    assert_eq!(
        (b["subject"].as_str(), b["quantity"].as_str()),
        (Some("elbow"), Some("torque"))
    );
    assert_eq!(b["limit"].as_f64(), Some(limit));
    assert!(b["value"].as_f64().unwrap() > limit);
    assert_eq!(r["best"]["measures"]["feasible"], false);
}

#[test]
fn shared_search_over_a_torque_limit_exits_2_naming_the_joint() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (limit, tight) = tight_elbow(d, "shared");
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--search",
            "shared",
            "--limits",
            tight.to_str().unwrap(),
        ],
        d,
    );
    assert_exit_2_elbow_torque(&o, d, limit);
}

/// `sdmp-sweep map` over the hitting region, 6 balls of 512 samples each.
fn build_map(d: &Path, extra: &[&str]) -> std::path::PathBuf {
    let map = d.join("map.json");
    let o = bin()
        .current_dir(root())
        .args(["map", "--points", "6", "--samples", "512", "--quiet"])
        .args(extra)
        .arg("--out")
        .arg(&map)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    map
}

#[test]
fn map_answers_are_executable_and_an_unlimited_map_is_not_trusted() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let arm4 = example_limits("arm4");
    let yaml = write(d, "limits.yaml", &arm4);
    let y = yaml.to_str().unwrap();
    // A map built under the limits stores only executable hits; its answers are too.
    let map = build_map(d, &["--limits", y]);
    let csv = d.join("best.csv");
    let o = run(
        &[
            "--targets",
            &targets(d),
            "--map",
            map.to_str().unwrap(),
            "--limits",
            y,
            "--trajectory",
            csv.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_all_executable(d, 3, &arm4);
    // A map built without limits, asked under an elbow effort of 1 Nm (gravity alone
    // needs more: the swings peak at 4-8 Nm): its stored styles are not executable, the
    // answer is not met, exit 2, its elbow torque over the limit (before the map's arm
    // carried the limits, the answer was measured without them and exited 0). (Which
    // limit binds depends on the least violating candidate: the map's local search can
    // rank one over a position limit first.)
    let plain = build_map(d, &[]);
    let limit = 1.0;
    let tight = write(
        d,
        "torque.yaml",
        "joint_limits:\n  elbow: {has_effort_limits: true, max_effort: 1.0}\n",
    );
    let o = run(
        &[
            "--target",
            "examples/ball.json",
            "--map",
            plain.to_str().unwrap(),
            "--limits",
            tight.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("binding limit: "));
    let m = &result(d)["best"]["measures"];
    assert_eq!(m["feasible"], false);
    let elbow = &m["limits"][3];
    assert_eq!(elbow["joint"], "elbow");
    assert_eq!(elbow["torque"]["limit"].as_f64(), Some(limit));
    assert!(elbow["torque"]["peak"].as_f64().unwrap() > limit, "{elbow}");
}

#[test]
fn the_obstacle_reach_is_executable_under_human_limits_and_exits_2_under_the_swings() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let human = example_limits("arm4_human");
    let yaml = write(d, "limits.yaml", &human);
    let csv = d.join("reach.csv");
    let o = run(
        &[
            "--target",
            "examples/obstacle.json",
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
    assert_eq!(m["feasible"], true, "{m}");
    assert_eq!(m["met"], true);
    // every moving link (the racket head binds) at least the box's margin, 0.02 m, away
    let lc = m["link_clearance"]["distance"].as_f64().unwrap();
    assert!(lc >= 0.02, "{m}");
    let urdf = std::fs::read_to_string(root().join("examples/arm4.urdf")).unwrap();
    let c = Csv::read(&csv);
    assert_eq!(check_executable(&c, &arm4_joints(), &human, &urdf), 12);
    check_torques(&c, &arm4_joints(), &Arm::builtin());
    // The swing's limits: no reach keeps the elbow's 30 rad/s² (its demos need 33-68).
    let swing = write(d, "swing.yaml", &example_limits("arm4"));
    let o = run(
        &[
            "--target",
            "examples/obstacle.json",
            "--limits",
            swing.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("binding limit: elbow"), "{err}");
    assert_eq!(result(d)["best"]["measures"]["feasible"], false);
}

#[test]
fn the_srdf_beside_the_urdf_is_found_and_srdf_wins() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let yaml = write(d, "arm7.yaml", &example_limits("arm7"));
    let y = yaml.to_str().unwrap();
    // The sweep of the README's arm7 ball, small: the self-distance of its answer.
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "--target",
            "examples/ball7.json",
            "--demos",
            "examples/demos/strikes",
            "--arm",
            "examples/arm7.urdf",
            "--limits",
            y,
            "--samples",
            "1024",
            "--rounds",
            "0",
        ];
        args.extend_from_slice(extra);
        let o = run(&args, d);
        let r = result(d);
        let sd = r["best"]["measures"]["self_distance"].clone();
        (o, sd)
    };
    let (o, found) = sweep(&[]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        err.matches("srdf: using examples/arm7.srdf").count(),
        1,
        "said once: {}",
        text(&o)
    );
    let (o, given) = sweep(&["--srdf", "examples/arm7.srdf"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("srdf: using"));
    assert_eq!(found, given, "the same pairs, the same answer");
    assert!(found["distance"].as_f64().unwrap() >= 0.0, "{found}");
    // --srdf wins: one that disables nothing measures the always-touching pairs (the
    // start posture is then in collision).
    let none = write(d, "none.srdf", "<robot name=\"wam\"/>\n");
    let (o, v) = sweep(&["--srdf", none.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(v["distance"].as_f64().unwrap() < 0.0, "{v}");
}
