//! Striking flying balls on the built-in swings (issue 22): the reference measures of a
//! strike at its hit between samples, and the done-when: 20 incoming ballistic balls,
//! seeded, 2-6 m/s, each crossing the demos' hitting region (a point between the demo
//! balls) at 0.38-0.46 s, 1.5 cm radius, the duration free in [0.6, 0.9] s, swept by the
//! command line; every one is met, re-measured on its written `--trajectory` CSV against
//! the ball's own track at the CSV's own times.

use sdmp::arm::Arm;
use sdmp::learn::{learn, LearnConfig};
use sdmp::measure;
use sdmp::model::Model;
use sdmp::sweep::{rng::Rng, Situation};
use sdmp::task::track::{closest_approach_at, BallTrack, Ballistic, DEFAULT_GRAVITY};
use sdmp::task::{Ball, Target};

fn manifest() -> serde_json::Value {
    let p = format!(
        "{}/examples/demos/swing/manifest.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn model() -> Model {
    let demos = sdmp::io::demos::load(format!(
        "{}/examples/demos/swing",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    learn(&demos, &LearnConfig::default()).unwrap().0
}

fn v3(v: &serde_json::Value) -> [f64; 3] {
    std::array::from_fn(|i| v[i].as_f64().unwrap())
}

/// `n` incoming balls (see the module docs), seeded.
pub fn incoming(n: usize, seed: u64) -> Vec<Ball> {
    let man = manifest();
    let demo_balls: Vec<[f64; 3]> = man["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| v3(&d["ball"]))
        .collect();
    let dist = |a: &[f64; 3], b: &[f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let i = (rng.uniform() * demo_balls.len() as f64) as usize;
        let a = demo_balls[i];
        let mut near: Vec<usize> = (0..demo_balls.len()).filter(|&j| j != i).collect();
        near.sort_by(|&x, &y| dist(&a, &demo_balls[x]).total_cmp(&dist(&a, &demo_balls[y])));
        let (b, c) = (demo_balls[near[0]], demo_balls[near[1]]);
        let w: [f64; 3] = std::array::from_fn(|_| rng.uniform() + 1e-3);
        let ws = w[0] + w[1] + w[2];
        let p: [f64; 3] = std::array::from_fn(|k| (w[0] * a[k] + w[1] * b[k] + w[2] * c[k]) / ws);
        let tc = 0.38 + 0.08 * rng.uniform();
        let speed = 2.0 + 4.0 * rng.uniform();
        let d = [-1.0, 1.4 * rng.uniform() - 0.7, 1.4 * rng.uniform() - 0.7];
        let dn = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let vc: [f64; 3] = std::array::from_fn(|k| speed * d[k] / dn);
        let g = DEFAULT_GRAVITY;
        let ball = Ball::flying(
            BallTrack::Ballistic(Ballistic::through(p, vc, tc, g)),
            0.015,
        );
        out.push(ball);
    }
    out
}

#[test]
fn a_strike_is_measured_between_samples_at_the_same_time() {
    let model = model();
    let arm = Arm::builtin();
    let setup = Situation::default_for(&model).unwrap().setup();
    let style = model.styles[model.nominal].clone();
    let m = measure::motion(&model, &arm, &setup, &style).unwrap();
    let tr = &m.trajectory;
    let dt = setup.dt;
    // a time 30 % into the segment after sample k
    let k = (0.4 / dt) as usize;
    let (w, t_hit) = (0.3, (k as f64 + 0.3) * dt);
    let lerp = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| a[i] + w * (b[i] - a[i]))
    };
    let p_hit = lerp(m.tip[k], m.tip[k + 1]);
    // a ball flying through that point at that time, across the tip's path
    let v = [-3.0, 1.0, 0.5];
    let track = BallTrack::Ballistic(Ballistic {
        t0: t_hit,
        position: p_hit,
        velocity: v,
        gravity: DEFAULT_GRAVITY,
    });
    let axis = [1.0, 0.0, 0.0];
    let n_at = |k: usize| measure::racket_normal(&arm, tr.position(k), axis);
    let n_hit = lerp(n_at(k), n_at(k + 1));
    let nn = (n_hit[0].powi(2) + n_hit[1].powi(2) + n_hit[2].powi(2)).sqrt();
    let mut ball = Ball::at(p_hit, 0.01);
    ball.track = Some(track.clone());
    ball.racket = Some(sdmp::task::RacketNormal {
        normal: n_hit.map(|x| x / nn),
        axis,
        tolerance_deg: 5.0,
    });
    let target = Target::Ball(ball);
    let ms = measure::Measures::of_motion(Some(&m), &arm, &target, 1.0);
    assert!(ms.miss_distance.unwrap() < 1e-6, "{:?}", ms.miss_distance);
    assert!((ms.hit_time.unwrap().unwrap() - t_hit).abs() < 1e-6);
    let b = ms.ball_at_hit.unwrap().unwrap();
    assert!(
        (0..3).all(|i| (b[i] - p_hit[i]).abs() < 1e-5),
        "{b:?} {p_hit:?}"
    );
    assert!(ms.normal_error_deg.unwrap().unwrap() < 0.01);
    assert_eq!(ms.normal_met, Some(true));
    let dn = tr.dofs();
    let vel = |k: usize| {
        measure::tip_velocity(&arm, tr.position(k), &tr.velocities[k * dn..(k + 1) * dn])
    };
    let want = lerp(vel(k), vel(k + 1));
    let got = ms.racket_velocity.unwrap().unwrap();
    // the hit's weight is refined to ~1e-6 of the segment
    assert!(
        (0..3).all(|i| (got[i] - want[i]).abs() < 1e-4),
        "{got:?} {want:?}"
    );
    // the sample miss of the same motion is larger: the ball moves between samples
    let sampled = (0..m.tip.len())
        .map(|j| {
            let c = track.position(j as f64 * dt).unwrap();
            ((m.tip[j][0] - c[0]).powi(2)
                + (m.tip[j][1] - c[1]).powi(2)
                + (m.tip[j][2] - c[2]).powi(2))
            .sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(sampled > 1e-3, "{sampled}");
}

/// The done-when of issue 22 on the command line: the 20 incoming balls in one target
/// file, swept with the duration free, each re-measured on its written `--trajectory`
/// CSV (the tip columns at the CSV's own times) against the ball's own track.
#[test]
fn twenty_incoming_balls_are_met_on_their_written_trajectories() {
    let dir = std::env::temp_dir().join(format!("sdmp-strike-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let balls = incoming(20, 22);
    let entries: Vec<serde_json::Value> = balls
        .iter()
        .map(|b| {
            let mut v = serde_json::to_value(Target::Ball(b.clone())).unwrap();
            v["duration"] = serde_json::json!([0.6, 0.9]);
            v
        })
        .collect();
    let targets = dir.join("incoming.json");
    std::fs::write(&targets, serde_json::to_string(&entries).unwrap()).unwrap();
    let out = crate::common::bin()
        .args(["--target"])
        .arg(&targets)
        .args(["--backend", "cpu", "--quiet", "--out"])
        .arg(dir.join("r.json"))
        .arg("--trajectory")
        .arg(dir.join("b.csv"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
    let results = result
        .as_array()
        .expect("an array of results, one per target");
    assert_eq!(results.len(), 20);
    for (i, (ball, r)) in balls.iter().zip(results).enumerate() {
        assert_eq!(r["met"], true, "ball {i}: {}", r["best"]["measures"]);
        let sit = &r["situation"];
        assert_eq!(sit["source"]["duration"], "search");
        let d = sit["duration"].as_f64().unwrap();
        assert!((0.6..=0.9).contains(&d), "ball {i}: duration {d}");
        let csv = std::fs::read_to_string(dir.join(format!("b-{}.csv", i + 1))).unwrap();
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
        let (ct, cx) = (col("t"), col("tip_x"));
        let (mut times, mut tips) = (Vec::new(), Vec::new());
        for line in lines {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            times.push(v[ct]);
            tips.push([v[cx], v[cx + 1], v[cx + 2]]);
        }
        let ap = closest_approach_at(
            ball.track.as_ref().unwrap(),
            &times,
            &tips,
            (0, tips.len() - 1),
        );
        assert!(
            ap.distance <= ball.radius,
            "ball {i}: {} m on the CSV",
            ap.distance
        );
        let reported = r["best"]["measures"]["miss_distance"].as_f64().unwrap();
        assert!(
            (ap.distance - reported).abs() < 1e-9,
            "ball {i}: {} vs {reported}",
            ap.distance
        );
        let t_hit = r["best"]["measures"]["hit_time"].as_f64().unwrap();
        assert!(
            (ap.time - t_hit).abs() < 1e-6,
            "ball {i}: {} vs {t_hit}",
            ap.time
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A ball that never comes within the arm's reach during the longest motion of the
/// range is reported out of reach after one reduced search (exit 2), with the distance.
#[test]
fn a_flying_ball_out_of_reach_is_reported_so() {
    let dir = std::env::temp_dir().join(format!("sdmp-strike-far-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("far.json");
    std::fs::write(
        &target,
        r#"{"ball": {"trajectory": {"time": 0.0, "position": [5.0, -3.0, 0.0], "velocity": [0.0, 4.0, 2.0]},
            "radius": 0.015}, "duration": [0.6, 0.9]}"#,
    )
    .unwrap();
    let out = crate::common::bin()
        .args(["--target"])
        .arg(&target)
        .args(["--backend", "cpu", "--out"])
        .arg(dir.join("r.json"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
    let why = r["unreachable_reason"].as_str().unwrap();
    assert!(why.contains("flying ball comes no nearer"), "{why}");
    assert_eq!(r["situation"]["duration"], 0.9);
    std::fs::remove_dir_all(&dir).ok();
}
