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
