//! Target files: the documented schema parses into the right values; every malformed file
//! is refused with `Error::Parse` naming the field; `sdmp-sweep eval` prints every measure.

use sdmp::io::target::{load, parse_str};
use sdmp::task::{Ball, Obstacle, Target};

fn field_error(text: &str) -> String {
    match parse_str(text, "t.json") {
        Err(e @ sdmp::Error::Parse { .. }) => e.to_string(),
        other => panic!("expected a parse error for {text}, got {other:?}"),
    }
}

#[test]
fn examples_parse() {
    let root = env!("CARGO_MANIFEST_DIR");
    let b = load(format!("{root}/examples/ball.json")).unwrap();
    assert_eq!(
        b,
        vec![Target::Ball(Ball {
            position: [0.3647, -0.4216, -0.2916],
            radius: 0.01,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        })]
    );
    let o = load(format!("{root}/examples/obstacle.json")).unwrap();
    assert_eq!(
        o,
        vec![Target::Obstacle(Obstacle {
            height: -0.35,
            floor: -1.45,
            footprint_min: [0.29, -0.26],
            footprint_max: [0.41, -0.10],
            margin: 0.02
        })]
    );
    let all = load(format!("{root}/examples/targets.json")).unwrap();
    assert_eq!(all.len(), 2);
    assert_eq!(
        all[0],
        Target::Ball(Ball {
            position: [0.40, -0.30, -0.20],
            radius: 0.02,
            window: Some((0.2, 0.6)),
            hit_velocity: None,
            track: None,
            racket: None,
        })
    );
    match &all[1] {
        Target::Obstacle(o) => assert_eq!((o.floor, o.margin), (-0.75, 0.03)),
        t => panic!("{t:?}"),
    }
    // defaults: margin 0, floor -1.45
    let d = parse_str(
        r#"{"obstacle": {"height": 0.1, "footprint": {"min": [0, 0], "max": [1, 1]}}}"#,
        "x",
    )
    .unwrap();
    assert_eq!(
        d,
        vec![Target::Obstacle(Obstacle {
            height: 0.1,
            floor: -1.45,
            footprint_min: [0.0, 0.0],
            footprint_max: [1.0, 1.0],
            margin: 0.0
        })]
    );
}

#[test]
fn malformed_targets_name_the_field() {
    let cases = [
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.1, "colour": 1}}"#,
            "ball.colour",
            "unknown key",
        ),
        (
            r#"{"ball": {"position": [0, 0], "radius": 0.1}}"#,
            "ball.position",
            "expected 3 numbers",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0}}"#,
            "ball.radius",
            "> 0",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": -1}}"#,
            "ball.radius",
            "> 0",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0]}}"#,
            "ball.radius",
            "missing",
        ),
        (
            r#"{"ball": {"position": [0, "a", 0], "radius": 1}}"#,
            "ball.position[1]",
            "expected a number",
        ),
        (
            r#"{"ball": {"position": [0, 0, NaN], "radius": 1}}"#,
            "position",
            "not a finite number",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": NaN}}"#,
            "radius",
            "not a finite number",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 1, "window": [2, 1]}}"#,
            "ball.window",
            "t0 <= t1",
        ),
        (
            r#"{"obstacle": {"height": 0.1, "footprint": {"min": [0, 0], "max": [1]}}}"#,
            "obstacle.footprint.max",
            "expected 2 numbers",
        ),
        (
            r#"{"obstacle": {"height": 0.1, "footprint": {"min": [1, 0], "max": [0, 1]}}}"#,
            "obstacle.footprint",
            "below max",
        ),
        (
            r#"{"obstacle": {"height": 0.1, "floor": 0.2, "footprint": {"min": [0, 0], "max": [1, 1]}}}"#,
            "obstacle.floor",
            "below height",
        ),
        (
            r#"{"obstacle": {"height": 0.1, "margin": -0.1, "footprint": {"min": [0, 0], "max": [1, 1]}}}"#,
            "obstacle.margin",
            ">= 0",
        ),
        (
            r#"{"obstacle": {"footprint": {"min": [0, 0], "max": [1, 1]}}}"#,
            "obstacle.height",
            "missing",
        ),
        (
            r#"{"obstacle": {"height": 0.1}}"#,
            "obstacle.footprint",
            "missing",
        ),
        (r#"{"wall": {}}"#, "wall", "unknown key"),
        (
            r#"[{"ball": {"position": [0, 0, 0], "radius": 1}}, {"ball": {"position": [0, 0, 0], "radius": 0}}]"#,
            "[1].ball.radius",
            "> 0",
        ),
        (r#"[]"#, "top level", "no target"),
        (r#"42"#, "top level", "expected a target"),
    ];
    for (text, field, what) in cases {
        let e = field_error(text);
        assert!(
            e.contains(field) && e.contains(what) && e.contains("t.json"),
            "{text}\n -> {e}"
        );
    }
    // Syntax errors give the line and column.
    let e = field_error("{\"ball\": {\n\"position\": [0, 0, 0],, }}");
    assert!(e.contains("line 2"), "{e}");
    let e = load("/nonexistent/target.json").unwrap_err().to_string();
    assert!(e.contains("/nonexistent/target.json"), "{e}");
}

#[test]
fn eval_cli_prints_every_measure() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
        .args([
            "eval",
            "--target",
            &format!("{root}/examples/ball.json"),
            "--demos",
            &format!("{root}/examples/demos/swing"),
            "--demo",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let t = &v["targets"][0];
    assert_eq!(t["kind"], "ball");
    // examples/ball.json is demo 2's ball
    assert!(
        t["value"].as_f64().unwrap() < 0.01 && t["met"] == true,
        "{v}"
    );
    assert!(v["limit_margin"].as_f64().unwrap() > 0.0);
    assert!(v["naturalness"].as_f64().unwrap() < 5.0);
    assert_eq!(v["style"].as_array().unwrap().len(), 3);
    // A style far outside the demonstrations misses (exit code 2) and is unnatural.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
        .args([
            "eval",
            "--target",
            &format!("{root}/examples/ball.json"),
            "--demos",
            &format!("{root}/examples/demos/swing"),
            "--style",
            "0.5,-0.5,0.5",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v["targets"][0]["met"] == false && v["naturalness"].as_f64().unwrap() > 5.0,
        "{v}"
    );
    // Wrong style length is a clear error.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
        .args([
            "eval",
            "--target",
            &format!("{root}/examples/ball.json"),
            "--demos",
            &format!("{root}/examples/demos/swing"),
            "--style",
            "0.5,0.5",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--style"));
}

#[test]
fn obstacle_clearance_matches_dense_sampling_of_the_forearm() {
    // Independent check of the clipped-segment rule: sample 20001 points along random
    // forearm segments, keep those over the footprint, take the lowest z above the top.
    use sdmp::task::obstacle::sample_clearance;
    let o = Obstacle {
        height: -0.2,
        floor: -1.45,
        footprint_min: [0.2, -0.3],
        footprint_max: [0.45, -0.05],
        margin: 0.02,
    };
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = |lo: f64, hi: f64| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    let (mut over, mut beside) = (0, 0);
    for _ in 0..500 {
        let e = [rnd(0.0, 0.6), rnd(-0.5, 0.2), rnd(-0.6, 0.2)];
        let t = [rnd(0.0, 0.6), rnd(-0.5, 0.2), rnd(-0.6, 0.2)];
        let mut brute: Option<f64> = None;
        for k in 0..=20000 {
            let u = k as f64 / 20000.0;
            let p = [
                e[0] + u * (t[0] - e[0]),
                e[1] + u * (t[1] - e[1]),
                e[2] + u * (t[2] - e[2]),
            ];
            if p[0] >= o.footprint_min[0]
                && p[0] <= o.footprint_max[0]
                && p[1] >= o.footprint_min[1]
                && p[1] <= o.footprint_max[1]
            {
                brute = Some(brute.map_or(p[2] - o.height, |b: f64| b.min(p[2] - o.height)));
            }
        }
        match (sample_clearance(&o, e, t), brute) {
            (Some(c), Some(b)) => {
                over += 1;
                // the sampled minimum is at most one sample step (|dz| / 20000) above the exact one
                assert!(
                    c <= b + 1e-12 && b - c <= (t[2] - e[2]).abs() / 20000.0 + 1e-12,
                    "{e:?} {t:?}: {c} vs {b}"
                );
            }
            (None, None) => beside += 1,
            // a segment grazing a corner may be caught by one rule only within a sample step
            (Some(_), None) | (None, Some(_)) => {}
        }
    }
    assert!(
        over > 100 && beside > 100,
        "both cases exercised: {over} over, {beside} beside"
    );
}

// ---- issue 22: a flying ball, the racket's face, a duration range ----

use sdmp::io::target::parse_entries;
use sdmp::task::ball::{RacketNormal, DEFAULT_RACKET_AXIS};
use sdmp::task::track::{BallTrack, Ballistic, DEFAULT_GRAVITY};

fn ball_of(text: &str) -> Ball {
    match parse_str(text, "t.json").unwrap().remove(0) {
        Target::Ball(b) => b,
        t => panic!("{t:?}"),
    }
}

#[test]
fn a_ballistic_trajectory_parses_with_its_defaults() {
    let b = ball_of(
        r#"{"ball": {"trajectory": {"time": 0.1, "position": [0.2, -1.8, -0.6], "velocity": [0.5, 3.5, 3.1]}, "radius": 0.015}}"#,
    );
    let flight = Ballistic {
        t0: 0.1,
        position: [0.2, -1.8, -0.6],
        velocity: [0.5, 3.5, 3.1],
        gravity: DEFAULT_GRAVITY,
    };
    assert_eq!(
        b,
        Ball {
            position: [0.2, -1.8, -0.6],
            radius: 0.015,
            window: None,
            hit_velocity: None,
            track: Some(BallTrack::Ballistic(flight)),
            racket: None,
        }
    );
    assert!(b.is_strike());
    let g = ball_of(
        r#"{"ball": {"trajectory": {"time": 0, "position": [0, 0, 0], "velocity": [1, 0, 0], "gravity": [0, 0, -1.62]}, "radius": 0.01, "window": [0.1, 0.5]}}"#,
    );
    match g.track {
        Some(BallTrack::Ballistic(f)) => assert_eq!(f.gravity, [0.0, 0.0, -1.62]),
        t => panic!("{t:?}"),
    }
    assert_eq!(g.window, Some((0.1, 0.5)));
}

#[test]
fn a_sampled_trajectory_parses_and_its_position_is_the_first_sample() {
    let b = ball_of(
        r#"{"ball": {"trajectory": {"samples": [[0.0, 0.2, -1.6, -0.5], [0.1, 0.3, -1.3, -0.3], [0.2, 0.3, -1.0, -0.1], [0.3, 0.4, -0.7, -0.05]]}, "radius": 0.02}}"#,
    );
    assert_eq!(b.position, [0.2, -1.6, -0.5]);
    let track = b.track.as_ref().unwrap();
    assert!(matches!(track, BallTrack::Spline(_)));
    assert_eq!(track.position(0.2), Some([0.3, -1.0, -0.1]));
    assert_eq!(track.position(0.31), None);
}

#[test]
fn racket_keys_parse_normalised_with_the_default_axis() {
    let b = ball_of(
        r#"{"ball": {"position": [0.4, -0.3, -0.2], "radius": 0.02, "racket_normal": [0, -2, 0], "racket_normal_tolerance": 30}}"#,
    );
    assert_eq!(
        b.racket,
        Some(RacketNormal {
            normal: [0.0, -1.0, 0.0],
            axis: DEFAULT_RACKET_AXIS,
            tolerance_deg: 30.0,
        })
    );
    assert!(b.track.is_none() && b.is_strike());
    let b = ball_of(
        r#"{"ball": {"position": [0.4, -0.3, -0.2], "radius": 0.02, "racket_normal": [3, 0, 4], "racket_normal_tolerance": 180, "racket_axis": [0, 5, 0]}}"#,
    );
    let r = b.racket.unwrap();
    assert_eq!((r.axis, r.tolerance_deg), ([0.0, 1.0, 0.0], 180.0));
    assert!((r.normal[0] - 0.6).abs() < 1e-15 && (r.normal[2] - 0.8).abs() < 1e-15);
}

#[test]
fn a_duration_range_goes_to_the_situation() {
    let e = parse_entries(
        r#"[{"ball": {"position": [0, 0, 0], "radius": 0.1}, "duration": [0.6, 0.9]},
            {"ball": {"position": [0, 0, 0], "radius": 0.1}, "duration": 0.7, "tau": 0.8},
            {"ball": {"position": [0, 0, 0], "radius": 0.1}, "duration": [0.7, 0.7]}]"#,
        "t.json",
    )
    .unwrap();
    assert_eq!(e[0].situation.duration_range, Some((0.6, 0.9)));
    assert_eq!(e[0].situation.duration, None);
    assert_eq!(
        (e[1].situation.duration, e[1].situation.tau),
        (Some(0.7), Some(0.8))
    );
    assert_eq!(e[1].situation.duration_range, None);
    assert_eq!(e[2].situation.duration_range, Some((0.7, 0.7)));
}

#[test]
fn moving_targets_round_trip_through_the_writer() {
    let text = r#"[
        {"ball": {"trajectory": {"time": 0.0, "position": [0.17, -1.81, -0.61524], "velocity": [0.5, 3.5, 3.1202]}, "radius": 0.015}},
        {"ball": {"trajectory": {"time": -0.05, "position": [0.1, 0.2, 0.3], "velocity": [1e-7, 3.3, 0.1], "gravity": [0.1, 0, -9.8]}, "radius": 0.01, "window": [0.2, 0.6], "speed": [1, 3]}},
        {"ball": {"trajectory": {"samples": [[0.0, 0.23, -1.65, -0.5448], [0.1, 0.27, -1.35, -0.28145], [0.2, 0.31, -1.05, -0.1162], [0.3, 0.35, -0.75, -0.04905], [0.4, 0.39, -0.45, -0.08]]}, "radius": 0.015,
                  "racket_normal": [0.3, -1, 0.2], "racket_normal_tolerance": 15, "racket_axis": [1, 1, 0]}},
        {"ball": {"position": [0.4, -0.3, -0.2], "radius": 0.02, "velocity": [0, 2, 0], "velocity_tolerance": 0.5, "racket_normal": [0.1, 0.7, -0.7], "racket_normal_tolerance": 20}}
    ]"#;
    let targets = parse_str(text, "t.json").unwrap();
    let back = serde_json::to_string(&targets).unwrap();
    assert_eq!(parse_str(&back, "back.json").unwrap(), targets, "{back}");
    // the trajectory is written as given: ballistic fields (gravity made explicit), or samples
    let v: serde_json::Value = serde_json::from_str(&back).unwrap();
    assert!(v[0]["ball"].get("position").is_none(), "{back}");
    assert_eq!(
        v[0]["ball"]["trajectory"],
        serde_json::json!({"time": 0.0, "position": [0.17, -1.81, -0.61524], "velocity": [0.5, 3.5, 3.1202], "gravity": [0.0, 0.0, -9.81]})
    );
    assert_eq!(
        v[2]["ball"]["trajectory"]["samples"][4],
        serde_json::json!([0.4, 0.39, -0.45, -0.08])
    );
    assert_eq!(v[2]["ball"]["racket_normal_tolerance"], 15.0);
    assert!(v[3]["ball"]["racket_axis"] == serde_json::json!([0.0, 0.0, 1.0]));
    // a static ball writes exactly today's keys
    let s = serde_json::to_string(
        &parse_str(
            r#"{"ball": {"position": [0.4, -0.3, -0.2], "radius": 0.02, "window": [0.2, 0.6]}}"#,
            "t.json",
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(
        s,
        r#"[{"ball":{"position":[0.4,-0.3,-0.2],"radius":0.02,"window":[0.2,0.6]}}]"#
    );
}

#[test]
fn malformed_moving_balls_name_the_field() {
    let traj = r#""trajectory": {"time": 0, "position": [0, 0, 0], "velocity": [1, 0, 0]}"#;
    let samples =
        |s: &str| format!(r#"{{"ball": {{"trajectory": {{"samples": {s}}}, "radius": 0.01}}}}"#);
    let racket = |s: &str| format!(r#"{{"ball": {{"position": [0, 0, 0], "radius": 0.01, {s}}}}}"#);
    let cases: Vec<(String, &str, &str)> = vec![
        (
            format!(r#"{{"ball": {{"position": [0, 0, 0], {traj}, "radius": 0.01}}}}"#),
            "ball.trajectory",
            "not both",
        ),
        (
            r#"{"ball": {"radius": 0.01}}"#.into(),
            "ball.position",
            "missing",
        ),
        (
            samples("[[0, 0, 0, 0], [0.1, 0, 0, 0], [0.2, 0, 0, 0]]"),
            "ball.trajectory.samples",
            "at least 4",
        ),
        (
            samples("[[0, 0, 0, 0], [0.1, 0, 0, 0], [0.1, 0, 0, 0], [0.2, 0, 0, 0]]"),
            "ball.trajectory.samples",
            "must increase",
        ),
        (
            samples("[[0, 0, 0, 0], [0.1, 0, 0], [0.2, 0, 0, 0], [0.3, 0, 0, 0]]"),
            "ball.trajectory.samples[1]",
            "expected 4 numbers",
        ),
        (
            samples(r#"{"t": 0}"#),
            "ball.trajectory.samples",
            "expected an array of samples",
        ),
        (
            r#"{"ball": {"trajectory": {"time": 0, "position": [0, 0, 0], "velocity": [NaN, 0, 0]}, "radius": 0.01}}"#.into(),
            "velocity",
            "not a finite number",
        ),
        (
            r#"{"ball": {"trajectory": {"time": 0, "position": [0, 0, 0], "velocity": [1, 0, 0], "gravity": [0, 0]}, "radius": 0.01}}"#.into(),
            "ball.trajectory.gravity",
            "expected 3 numbers",
        ),
        (
            r#"{"ball": {"trajectory": {"position": [0, 0, 0], "velocity": [1, 0, 0]}, "radius": 0.01}}"#.into(),
            "ball.trajectory.time",
            "missing",
        ),
        (
            r#"{"ball": {"trajectory": {"time": 0, "position": [0, 0, 0]}, "radius": 0.01}}"#.into(),
            "ball.trajectory.velocity",
            "missing",
        ),
        (
            r#"{"ball": {"trajectory": {"time": 0, "position": [0, 0, 0], "velocity": [1, 0, 0], "spin": 1}, "radius": 0.01}}"#.into(),
            "ball.trajectory.spin",
            "unknown key",
        ),
        (
            r#"{"ball": {"trajectory": {"time": 0, "samples": [[0, 0, 0, 0], [0.1, 0, 0, 0], [0.2, 0, 0, 0], [0.3, 0, 0, 0]]}, "radius": 0.01}}"#.into(),
            "ball.trajectory.time",
            "not both",
        ),
        (
            r#"{"ball": {"trajectory": [0, 0, 0], "radius": 0.01}}"#.into(),
            "ball.trajectory",
            "expected an object",
        ),
        (
            racket(r#""racket_normal": [0, 0, 0], "racket_normal_tolerance": 10"#),
            "ball.racket_normal",
            "nonzero",
        ),
        (
            racket(r#""racket_normal": [0, 0, 1], "racket_normal_tolerance": 0"#),
            "ball.racket_normal_tolerance",
            "> 0",
        ),
        (
            racket(r#""racket_normal": [0, 0, 1], "racket_normal_tolerance": 181"#),
            "ball.racket_normal_tolerance",
            "<= 180",
        ),
        (
            racket(r#""racket_normal": [0, 0, 1]"#),
            "ball.racket_normal_tolerance",
            "missing",
        ),
        (
            racket(r#""racket_axis": [1, 0, 0]"#),
            "ball.racket_axis",
            "only allowed together with `racket_normal`",
        ),
        (
            racket(r#""racket_normal_tolerance": 10"#),
            "ball.racket_normal_tolerance",
            "only allowed together with `racket_normal`",
        ),
        (
            racket(r#""racket_normal": [0, 0, 1], "racket_normal_tolerance": 10, "racket_axis": [0, 0, 0]"#),
            "ball.racket_axis",
            "nonzero",
        ),
        (
            racket(r#""racket_normal": [0, 1], "racket_normal_tolerance": 10"#),
            "ball.racket_normal",
            "expected 3 numbers",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.01}, "duration": [0.9, 0.6]}"#.into(),
            "duration",
            "0 < min <= max",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.01}, "duration": [0, 0.6]}"#.into(),
            "duration",
            "0 < min <= max",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.01}, "duration": [0.6]}"#.into(),
            "duration",
            "expected 2 numbers",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.01}, "duration": "long"}"#.into(),
            "duration",
            "a number (seconds) or a range [min, max]",
        ),
        (
            r#"[{"ball": {"position": [0, 0, 0], "radius": 0.01}}, {"ball": {"position": [0, 0, 0], "radius": 0.01}, "duration": [0.6, 0.9], "tau": 0.7}]"#.into(),
            "[1].tau",
            "not allowed with a duration range",
        ),
        (
            r#"{"ball": {"position": [0, 0, 0], "radius": 0.01}, "tau": 0}"#.into(),
            "tau",
            "> 0",
        ),
        (
            format!(r#"[{{"ball": {{"position": [0, 0, 0], "radius": 0.01}}}}, {{"ball": {{{traj}, "radius": 0.01, "racket_normal": [1, 0, 0]}}}}]"#),
            "[1].ball.racket_normal_tolerance",
            "missing",
        ),
    ];
    for (text, field, what) in &cases {
        let e = match parse_entries(text, "t.json") {
            Err(e @ sdmp::Error::Parse { .. }) => e.to_string(),
            other => panic!("expected a parse error for {text}, got {other:?}"),
        };
        assert!(
            e.contains(&format!("\"{field}\"")) && e.contains(what) && e.contains("t.json"),
            "{text}\n -> {e}"
        );
    }
}

#[test]
fn every_example_target_file_parses() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let names: Vec<_> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for must in ["ball.json", "moving_ball.json", "incoming.json"] {
        assert!(names.iter().any(|n| n == must), "{must} in {names:?}");
    }
    for f in &files {
        // A step_over file (examples/step.json, a rhythmic model's) reads back to itself too.
        let entries = match sdmp::io::target_file::load_any(f).unwrap() {
            sdmp::io::target_file::TargetFile::Discrete(e) => e,
            sdmp::io::target_file::TargetFile::Step(steps) => {
                for s in steps {
                    let back = serde_json::json!({ "step_over": s });
                    let again = sdmp::io::target_step::target(&back, f).unwrap();
                    assert_eq!(again, s, "{f:?}");
                }
                continue;
            }
        };
        let targets: Vec<Target> = entries.iter().map(|e| e.target.clone()).collect();
        let back = serde_json::to_string(&targets).unwrap();
        assert_eq!(parse_str(&back, "back.json").unwrap(), targets, "{f:?}");
    }
}

/// The incoming balls of the examples pass through the built-in swings' hitting region
/// at 0.35-0.5 s, at 2-6 m/s, with the duration free in [0.6, 0.9] s.
#[test]
fn the_example_incoming_balls_cross_the_hitting_region() {
    let root = env!("CARGO_MANIFEST_DIR");
    let (lo, hi) = ([0.3454, -0.4925, -0.3123], [0.4191, -0.1908, -0.0249]);
    let mut entries =
        sdmp::io::target::load_entries(format!("{root}/examples/moving_ball.json")).unwrap();
    assert_eq!(entries.len(), 1);
    entries
        .extend(sdmp::io::target::load_entries(format!("{root}/examples/incoming.json")).unwrap());
    assert_eq!(entries.len(), 6);
    let (mut spline, mut racket) = (0, 0);
    for (i, e) in entries.iter().enumerate() {
        assert_eq!(e.situation.duration_range, Some((0.6, 0.9)), "{i}");
        let Target::Ball(b) = &e.target else {
            panic!("{i}")
        };
        assert_eq!(b.radius, 0.015);
        let track = b.track.as_ref().unwrap();
        spline += matches!(track, BallTrack::Spline(_)) as usize;
        racket += b.racket.is_some() as usize;
        // the times (1 ms grid) the ball is inside the region
        let inside: Vec<f64> = (0..=700)
            .map(|k| k as f64 * 1e-3)
            .filter(|&t| {
                track
                    .position(t)
                    .is_some_and(|p| (0..3).all(|a| p[a] > lo[a] && p[a] < hi[a]))
            })
            .collect();
        assert!(!inside.is_empty(), "ball {i} never crosses the region");
        let mid = inside[inside.len() / 2];
        assert!(
            (0.33..=0.52).contains(&mid),
            "ball {i} in the region at {mid} s"
        );
        let v = track.velocity(mid).unwrap();
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((2.0..=6.1).contains(&speed), "ball {i}: {speed} m/s");
    }
    assert_eq!((spline, racket), (1, 1));
}
