//! The most natural hit (issue 9, item 3) on the built-in swing set: the polish returns
//! the most natural style that meets the ball (miss <= radius, re-measured on the written
//! trajectory), honours velocity and speed constraints on the tip at the hit, and every
//! result reports its naturalness next to the demos' own range.

use crate::common;

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::learn::{learn, LearnConfig};
use sdmp::model::Model;
use sdmp::sweep::{self, polish, SweepConfig};
use sdmp::task::{Ball, HitVelocity, Naturalness, Target};
use serde_json::Value;

fn model() -> Model {
    let demos = sdmp::io::demos::load(common::root().join("examples/demos/swing")).unwrap();
    learn(&demos, &LearnConfig::default()).unwrap().0
}

/// The balls of the swing set's manifest.
fn manifest_balls() -> Vec<[f64; 3]> {
    let text =
        std::fs::read_to_string(common::root().join("examples/demos/swing/manifest.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    v["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            let b = d["ball"].as_array().unwrap();
            std::array::from_fn(|i| b[i].as_f64().unwrap())
        })
        .collect()
}

fn ball(position: [f64; 3], radius: f64) -> Target {
    Target::Ball(Ball {
        position,
        radius,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    })
}

fn cfg() -> SweepConfig {
    SweepConfig {
        samples: 16_384,
        ..SweepConfig::default()
    }
}

/// The most natural plain Gauss-Newton hit (miss <= 1 mm, feasible) from the sweep's
/// reported candidates and from every demonstration's style.
fn plain_gauss_newton(
    model: &Model,
    arm: &Arm,
    target: &Target,
    starts: &[Vec<f64>],
) -> Option<f64> {
    let setup = sweep::default_setup(model).unwrap();
    let stats = Naturalness::from_styles(&model.styles).unwrap();
    let Target::Ball(b) = target else {
        unreachable!()
    };
    let aff = sdmp::rollout::affine(
        model,
        &setup.y0,
        &setup.goal,
        setup.tau,
        setup.dt,
        setup.steps,
    )
    .unwrap();
    starts
        .iter()
        .filter_map(|s| {
            let rep = polish::polish_ball(
                &aff,
                arm,
                b.position,
                (0, setup.steps),
                s,
                &stats,
                &Default::default(),
            )
            .ok()?;
            let m = sdmp::measure::reference_measures(model, arm, target, &setup, &stats, &rep.x);
            (m.met && m.miss_distance? <= 1e-3).then_some(m.naturalness)
        })
        .min_by(f64::total_cmp)
}

#[test]
fn the_most_natural_hit_is_more_natural_than_gauss_newton_and_within_the_demos() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let mut engine = CpuEngine::new();
    let balls = manifest_balls();
    // examples/ball.json is the manifest's second ball; take four more.
    for &p in [balls[1], balls[4], balls[7], balls[10], balls[13]].iter() {
        let wide = ball(p, 0.01);
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &wide,
            &setup,
            &cfg(),
            &mut |_| {},
        )
        .unwrap();
        let m = &res.best.measures;
        let miss = m.miss_distance.unwrap();
        let mut starts: Vec<Vec<f64>> = res.top.iter().map(|t| t.style.clone()).collect();
        starts.extend(model.styles.iter().cloned());
        let gn = plain_gauss_newton(&model, &arm, &wide, &starts).expect("a plain hit");
        eprintln!(
            "ball {p:?}: miss {:.2} mm naturalness {:.3} (plain Gauss-Newton {gn:.3}, {})",
            miss * 1e3,
            m.naturalness,
            res.naturalness_demos.label()
        );
        assert!(res.met && miss <= 0.01);
        assert!(m.naturalness <= gn + 1e-9, "{} vs {gn}", m.naturalness);
        assert!(m.naturalness <= res.naturalness_demos.max);
        assert!(!res.naturalness_outside_demos);

        // A 1.5 mm ball asks for a precise hit.
        let precise = ball(p, 0.0015);
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &precise,
            &setup,
            &cfg(),
            &mut |_| {},
        )
        .unwrap();
        let pm = &res.best.measures;
        assert!(res.met && pm.miss_distance.unwrap() <= 0.0015, "{pm:?}");
        // The wider tolerance never gives a less natural style than the precise one by
        // much (both are local optima; the wide one has the larger feasible set).
        assert!(
            m.naturalness <= pm.naturalness + 1e-6,
            "{} vs {}",
            m.naturalness,
            pm.naturalness
        );
    }
}

/// Runs the CLI on a target JSON text; returns (exit code, result, trajectory CSV text).
fn cli(target: &str) -> (i32, Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.json");
    std::fs::write(&t, target).unwrap();
    let (out, csv) = (dir.path().join("r.json"), dir.path().join("best.csv"));
    let o = common::bin()
        .current_dir(common::root())
        .args(["--backend", "cpu", "--samples", "16384", "--target"])
        .arg(&t)
        .arg("--out")
        .arg(&out)
        .arg("--trajectory")
        .arg(&csv)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    let r: Value = serde_json::from_str(
        &std::fs::read_to_string(&out).unwrap_or_else(|e| panic!("{e}: {stderr}")),
    )
    .unwrap();
    assert!(
        stderr.contains("naturalness") && stderr.contains("(demos "),
        "summary: {stderr}"
    );
    (
        o.status.code().unwrap(),
        r,
        std::fs::read_to_string(&csv).unwrap(),
    )
}

/// The smallest tip-to-`c` distance over the rows of a trajectory CSV.
fn csv_miss(text: &str, c: [f64; 3]) -> f64 {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (x, y, z) = (col("tip_x"), col("tip_y"), col("tip_z"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            ((v[x] - c[0]).powi(2) + (v[y] - c[1]).powi(2) + (v[z] - c[2]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

const BALL: [f64; 3] = [0.3647, -0.4216, -0.2916];

#[test]
fn the_written_trajectory_meets_the_radius() {
    for r in [0.01, 0.0015] {
        let (code, res, csv) = cli(&format!(
            r#"{{"ball": {{"position": {BALL:?}, "radius": {r}}}}}"#
        ));
        assert_eq!(code, 0);
        let miss = csv_miss(&csv, BALL);
        let json_miss = res["best"]["measures"]["miss_distance"].as_f64().unwrap();
        assert!(miss <= r, "radius {r}: trajectory misses by {miss}");
        assert!((miss - json_miss).abs() < 1e-9, "{miss} vs {json_miss}");
        // The naturalness range and the flag.
        let lo = res["naturalness_demos"]["min"].as_f64().unwrap();
        let hi = res["naturalness_demos"]["max"].as_f64().unwrap();
        let n = res["best"]["measures"]["naturalness"].as_f64().unwrap();
        assert!(0.0 < lo && lo < hi && n <= hi, "{lo} {hi} {n}");
        assert_eq!(res["naturalness_outside_demos"], false);
        assert!(res["best"]["measures"]["hit_speed"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn speed_and_velocity_constraints_are_met_or_reported() {
    // The natural hit's own tip speed, then a faster and an impossible one.
    let (_, res, _) = cli(&format!(
        r#"{{"ball": {{"position": {BALL:?}, "radius": 0.01}}}}"#
    ));
    let speed = res["best"]["measures"]["hit_speed"].as_f64().unwrap();
    let v: Vec<f64> = res["best"]["measures"]["hit_velocity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let (lo, hi) = (speed * 1.15, speed * 1.3);
    let (code, res, _) = cli(&format!(
        r#"{{"ball": {{"position": {BALL:?}, "radius": 0.01, "speed": [{lo}, {hi}]}}}}"#
    ));
    let m = &res["best"]["measures"];
    assert_eq!(code, 0, "{m}");
    let s = m["hit_speed"].as_f64().unwrap();
    assert!(lo <= s && s <= hi && m["velocity_met"] == true, "{m}");
    assert_eq!(res["target"]["ball"]["speed"][0].as_f64().unwrap(), lo);
    let fast: Vec<f64> = m["hit_velocity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();

    // The faster hit's velocity (a feasible one, away from the natural hit's), within
    // 0.1 m/s.
    let want = [fast[0], fast[1], fast[2]];
    let dv = (0..3).map(|i| (want[i] - v[i]).powi(2)).sum::<f64>().sqrt();
    assert!(dv > 0.1, "the natural hit already meets it ({dv} m/s)");
    let (code, res, _) = cli(&format!(
        r#"{{"ball": {{"position": {BALL:?}, "radius": 0.01, "velocity": {want:?}, "velocity_tolerance": 0.1}}}}"#
    ));
    let m = &res["best"]["measures"];
    assert_eq!(code, 0, "{m}");
    let got: Vec<f64> = m["hit_velocity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let err = (0..3)
        .map(|i| (got[i] - want[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err <= 0.1 && m["velocity_met"] == true, "{m}");

    // 20-30 m/s is out of reach of this arm: reported unmet, exit 2.
    let (code, res, _) = cli(&format!(
        r#"{{"ball": {{"position": {BALL:?}, "radius": 0.01, "speed": [20, 30]}}}}"#
    ));
    assert_eq!(code, 2);
    assert_eq!(res["met"], false);
    assert_eq!(res["best"]["measures"]["velocity_met"], false);
    assert_eq!(res["best"]["measures"]["hit"], true);
}

#[test]
fn velocity_constraint_in_the_library_verdict() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let stats = Naturalness::from_styles(&model.styles).unwrap();
    let style = &model.styles[1];
    let free = ball(BALL, 0.05);
    let m = sdmp::measure::reference_measures(&model, &arm, &free, &setup, &stats, style);
    let v = m.hit_velocity.unwrap();
    assert!(m.met && m.velocity_met.is_none());
    let with = |c: HitVelocity| {
        let t = Target::Ball(Ball {
            position: BALL,
            radius: 0.05,
            window: None,
            hit_velocity: Some(c),
            track: None,
            racket: None,
        });
        sdmp::measure::reference_measures(&model, &arm, &t, &setup, &stats, style)
    };
    let ok = with(HitVelocity::Velocity {
        velocity: v,
        tolerance: 1e-6,
    });
    assert!(ok.met && ok.velocity_met == Some(true));
    let sp = m.hit_speed.unwrap();
    let bad = with(HitVelocity::Speed {
        min: sp + 0.1,
        max: sp + 0.2,
    });
    assert!(!bad.met && bad.hit == Some(true) && bad.velocity_met == Some(false));
}

#[test]
fn naturalness_range_is_reported_for_obstacles_and_in_eval() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    let o = common::bin()
        .current_dir(common::root())
        .args([
            "--target",
            "examples/obstacle.json",
            "--backend",
            "cpu",
            "--samples",
            "4096",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("(demos "), "{stderr}");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(r["naturalness_demos"]["max"].as_f64().unwrap() > 0.0);
    assert_eq!(r["naturalness_outside_demos"], false);

    // eval: a demo's own style lies inside; a far style is flagged.
    let run = |style: Option<&str>| {
        let mut c = common::bin();
        c.current_dir(common::root()).args([
            "eval",
            "--demos",
            "examples/demos/swing",
            "--target",
            "examples/ball.json",
            "--backend",
            "cpu",
            "--json",
        ]);
        match style {
            Some(s) => c.args(["--style", s]),
            None => c.args(["--demo", "2"]),
        };
        let o = c.output().unwrap();
        serde_json::from_slice::<Value>(&o.stdout).unwrap()
    };
    let v = run(None);
    let n = v["naturalness"].as_f64().unwrap();
    let (lo, hi) = (
        v["naturalness_demos"]["min"].as_f64().unwrap(),
        v["naturalness_demos"]["max"].as_f64().unwrap(),
    );
    assert!(
        lo <= n && n <= hi && v["naturalness_outside_demos"] == false,
        "{v}"
    );
    let v = run(Some("3,-3,3"));
    assert_eq!(v["naturalness_outside_demos"], true, "{v}");
}
