//! The built-in demonstration sets tie the arm, the tasks and the learner together: an
//! SDMP learned with the learner's defaults from `examples/demos/swing` (resp. `reach`)
//! rolled out from demonstration K's own style, start, goal and duration must pass
//! through the ball demo K was made for within 1 cm (resp. clear demo K's box by the
//! manifest's margin), for all 15 demonstrations of each set. Also checks the sets are
//! what the manifests say (15 demos in file-name order, one posture pair per set).

use sdmp::arm::Arm;
use sdmp::rollout::{rollout, RolloutSpec};
use sdmp::task::{obstacle, Ball, Obstacle, Target};
use serde_json::Value;

const DEMOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/demos");

fn manifest(set: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(format!("{DEMOS}/{set}/manifest.json")).unwrap())
        .unwrap()
}

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Learns with defaults, rolls out each demo's own style, returns (singular values, J, per-demo outcome).
fn own_styles(set: &str, targets: &[Target]) -> (Vec<f64>, usize, Vec<sdmp::task::Outcome>) {
    let arm = Arm::builtin();
    let demos = sdmp::io::demos::load(format!("{DEMOS}/{set}")).unwrap();
    assert_eq!(demos.len(), 15);
    assert_eq!(demos.dof_names(), arm.joint_names());
    let (model, report) = sdmp::learn::learn(&demos, &Default::default()).unwrap();
    let outcomes = targets
        .iter()
        .enumerate()
        .map(|(k, target)| {
            let traj = rollout(&model, &RolloutSpec::for_demo(&model, k).unwrap()).unwrap();
            let poses: Vec<_> = (0..traj.len()).map(|i| arm.fk(traj.position(i))).collect();
            let elbow: Vec<[f64; 3]> = poses.iter().map(|p| p.elbow).collect();
            let tip: Vec<[f64; 3]> = poses.iter().map(|p| p.tip).collect();
            target.evaluate(&traj.t, &elbow, &tip)
        })
        .collect();
    (report.singular_values, report.styles, outcomes)
}

#[test]
fn swing_demos_hit_their_balls_from_their_own_styles() {
    let m = manifest("swing");
    let demos = m["demos"].as_array().unwrap();
    assert_eq!(demos.len(), 15);
    let (lo, hi) = (
        arr(&m["hitting_region"]["min"]),
        arr(&m["hitting_region"]["max"]),
    );
    let targets: Vec<Target> = demos
        .iter()
        .enumerate()
        .map(|(k, d)| {
            assert_eq!(
                d["file"].as_str().unwrap(),
                format!("swing{:02}.csv", k + 1)
            );
            let p = arr(&d["ball"]);
            assert!(
                (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]),
                "ball {k} outside the hitting region"
            );
            Target::Ball(Ball {
                position: [p[0], p[1], p[2]],
                radius: 0.01,
                window: None,
                hit_velocity: None,
                track: None,
                racket: None,
            })
        })
        .collect();
    let (sv, j, outcomes) = own_styles("swing", &targets);
    // The demonstrator varies the ball over two dimensions: three dominant singular values
    // (mean swing + two), then a cliff down to the noise.
    assert_eq!(j, 3, "singular values {sv:?}");
    assert!(
        sv[3] < 1e-2 * sv[2],
        "no cliff after the third singular value: {sv:?}"
    );
    for (k, o) in outcomes.iter().enumerate() {
        assert!(
            o.measure <= 0.01,
            "swing {}: miss {:.4} m",
            k + 1,
            o.measure
        );
        assert!(o.met);
        let hit_time = demos[k]["hit_time"].as_f64().unwrap();
        assert!(
            (o.time - hit_time).abs() < 0.02,
            "swing {}: hit at {} s, demo at {hit_time} s",
            k + 1,
            o.time
        );
    }
}

#[test]
fn reach_demos_clear_their_boxes_from_their_own_styles() {
    let m = manifest("reach");
    let demos = m["demos"].as_array().unwrap();
    let margin = m["margin"].as_f64().unwrap();
    let range = arr(&m["height_range"]);
    let mut heights = Vec::new();
    let targets: Vec<Target> = demos
        .iter()
        .enumerate()
        .map(|(k, d)| {
            assert_eq!(
                d["file"].as_str().unwrap(),
                format!("reach{:02}.csv", k + 1)
            );
            let h = d["height"].as_f64().unwrap();
            assert!(h >= range[0] && h <= range[1]);
            heights.push(h);
            let (mn, mx) = (arr(&d["footprint"]["min"]), arr(&d["footprint"]["max"]));
            Target::Obstacle(Obstacle {
                height: h,
                floor: obstacle::DEFAULT_FLOOR,
                footprint_min: [mn[0], mn[1]],
                footprint_max: [mx[0], mx[1]],
                margin,
            })
        })
        .collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    assert_eq!(heights.len(), 15, "15 different heights");
    let (sv, j, outcomes) = own_styles("reach", &targets);
    // One varied quantity (the height): two dominant singular values, then the noise.
    assert_eq!(j, 2, "singular values {sv:?}");
    assert!(sv[2] < 1e-2 * sv[1], "{sv:?}");
    for (k, o) in outcomes.iter().enumerate() {
        assert!(
            o.measure.is_finite(),
            "reach {}: never over the footprint",
            k + 1
        );
        assert!(
            o.measure >= margin,
            "reach {}: clearance {:.4} m < margin {margin}",
            k + 1,
            o.measure
        );
        assert!(o.met);
        // and it is close to what the demonstration itself achieved
        let demo_clear = demos[k]["clearance"].as_f64().unwrap();
        assert!(
            (o.measure - demo_clear).abs() < 0.01,
            "reach {}: {} vs demo {demo_clear}",
            k + 1,
            o.measure
        );
    }
}

#[test]
fn a_box_raised_far_above_the_demos_is_not_cleared() {
    // The measure can fail: demo 1's motion against the highest box plus 30 cm.
    let m = manifest("reach");
    let d = &m["demos"][0];
    let (mn, mx) = (arr(&d["footprint"]["min"]), arr(&d["footprint"]["max"]));
    let high = Target::Obstacle(Obstacle {
        height: 0.1,
        floor: -1.45,
        footprint_min: [mn[0], mn[1]],
        footprint_max: [mx[0], mx[1]],
        margin: 0.02,
    });
    let (_, _, outcomes) = own_styles("reach", &[high]);
    assert!(!outcomes[0].met && outcomes[0].measure < 0.0);
}
