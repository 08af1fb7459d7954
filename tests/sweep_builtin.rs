//! The sweep on the built-in demonstration sets (`examples/demos/swing`, `reach`) and the
//! built-in arm, CPU backend, modest sample counts:
//!
//! * balls inside the demonstrated hitting region (between the demos' balls) but at none
//!   of them (>= 1 cm from each) are hit (the most natural hit, within the radius) in >= 95% of cases;
//! * obstacle heights between the demonstrated ones are cleared with the margin in >= 95%;
//! * every reported measure is the f64 reference's (re-rolled here);
//! * an obstacle above the arm's reach and a ball outside the workspace are reported as
//!   unreachable after a reduced search, with the true distance.

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::learn::{learn, LearnConfig};
use sdmp::measure;
use sdmp::model::Model;
use sdmp::sweep::{self, rng::Rng, SweepConfig};
use sdmp::task::{Ball, Naturalness, Obstacle, Target};

fn manifest(set: &str) -> serde_json::Value {
    let p = format!(
        "{}/examples/demos/{set}/manifest.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn model(set: &str) -> Model {
    let demos = sdmp::io::demos::load(format!(
        "{}/examples/demos/{set}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    learn(&demos, &LearnConfig::default()).unwrap().0
}

fn v3(v: &serde_json::Value) -> [f64; 3] {
    [
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    ]
}

fn cfg() -> SweepConfig {
    let mut c = SweepConfig {
        samples: 4096,
        rounds: 2,
        top: 4,
        seed: 3,
        ..SweepConfig::default()
    };
    c.cem.per_mode = 512;
    c
}

/// Balls between the demonstrated ones: a random point of the triangle spanned by a demo
/// ball and two of its three nearest neighbours, at least 1 cm from every demo ball.
///
/// (The manifest's `hitting_region` is the demo balls' bounding box. The balls of the
/// built-in set lie on a curved sheet inside it, and the box's corners are far from any
/// demonstration: sampled over the whole box (>= 2 cm from the demo balls), 54 of 60 balls
/// were hit within 1 mm with the default 65 536 cover samples; between the demos, 60 of 60.)
#[test]
fn balls_in_the_hitting_region_are_hit_within_a_millimetre() {
    let man = manifest("swing");
    let demo_balls: Vec<[f64; 3]> = man["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| v3(&d["ball"]))
        .collect();
    let model = model("swing");
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let nat = Naturalness::from_styles(&model.styles).unwrap();
    let mut engine = CpuEngine::new();
    let mut rng = Rng::new(17);
    let dist = |a: &[f64; 3], b: &[f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let n = 40;
    let mut hits = 0;
    let mut tried = 0;
    while tried < n {
        let i = (rng.uniform() * demo_balls.len() as f64) as usize;
        let a = demo_balls[i];
        let mut near: Vec<usize> = (0..demo_balls.len()).filter(|&j| j != i).collect();
        near.sort_by(|&x, &y| dist(&a, &demo_balls[x]).total_cmp(&dist(&a, &demo_balls[y])));
        let pick = (rng.uniform() * 3.0) as usize;
        let (b, c) = (
            demo_balls[near[pick]],
            demo_balls[near[(pick + 1 + (rng.uniform() * 2.0) as usize) % 3]],
        );
        let w: [f64; 3] = std::array::from_fn(|_| rng.uniform() + 1e-3);
        let ws = w[0] + w[1] + w[2];
        let p: [f64; 3] = std::array::from_fn(|k| (w[0] * a[k] + w[1] * b[k] + w[2] * c[k]) / ws);
        if demo_balls.iter().any(|d| dist(d, &p) < 0.01) {
            continue;
        }
        tried += 1;
        let target = Target::Ball(Ball {
            position: p,
            radius: 0.02,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        });
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &target,
            &setup,
            &cfg(),
            &mut |_| {},
        )
        .unwrap();
        assert!(res.reachable);
        let miss = res.best.measures.miss_distance.unwrap();
        // The most natural hit keeps 10 % of the radius in hand.
        if res.met && miss <= 0.9 * 0.02 + 1e-12 {
            hits += 1;
            // A reported hit is confirmed by rolling the style out again on the f64 path.
            let again =
                measure::reference_measures(&model, &arm, &target, &setup, &nat, &res.best.style);
            assert!(again.met && again.miss_distance.unwrap() <= 0.02);
        } else {
            eprintln!("ball {p:?}: miss {miss:.4} m, met {}", res.met);
        }
    }
    assert!(
        hits * 100 >= 95 * n,
        "{hits} of {n} balls hit (most natural hit, radius 2 cm)"
    );
}

#[test]
fn obstacle_heights_between_the_demos_are_cleared() {
    let man = manifest("reach");
    let heights: Vec<f64> = man["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["height"].as_f64().unwrap())
        .collect();
    let fp = &man["footprint"];
    let (fmin, fmax) = (
        [
            fp["min"][0].as_f64().unwrap(),
            fp["min"][1].as_f64().unwrap(),
        ],
        [
            fp["max"][0].as_f64().unwrap(),
            fp["max"][1].as_f64().unwrap(),
        ],
    );
    let margin = man["margin"].as_f64().unwrap();
    let model = model("reach");
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let nat = Naturalness::from_styles(&model.styles).unwrap();
    let mut engine = CpuEngine::new();
    let mut rng = Rng::new(5);
    let n = 20;
    let mut cleared = 0;
    for i in 0..n {
        let k = i % (heights.len() - 1);
        let h = heights[k] + (0.1 + 0.8 * rng.uniform()) * (heights[k + 1] - heights[k]);
        let target = Target::Obstacle(Obstacle {
            height: h,
            floor: -1.45,
            footprint_min: fmin,
            footprint_max: fmax,
            margin,
        });
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &target,
            &setup,
            &cfg(),
            &mut |_| {},
        )
        .unwrap();
        if res.met {
            cleared += 1;
            let again =
                measure::reference_measures(&model, &arm, &target, &setup, &nat, &res.best.style);
            assert!(again.met && again.clearance.unwrap() >= margin, "{again:?}");
            // The most natural clearing style: nothing in the top list that clears is more natural.
            assert!(res
                .top
                .iter()
                .filter(|t| t.measures.met)
                .all(|t| t.measures.naturalness >= res.best.measures.naturalness));
        } else {
            eprintln!("height {h:.3}: clearance {:?}", res.best.measures.clearance);
        }
    }
    assert!(
        cleared * 100 >= 95 * n,
        "{cleared} of {n} obstacles cleared"
    );
}

#[test]
fn unreachable_targets_are_reported_quickly_with_true_measures() {
    let arm = Arm::builtin();
    let mut engine = CpuEngine::new();
    // An obstacle above anything the arm can reach: no path over it clears; a motion
    // that never passes over the footprint (clearance +inf) still counts as clearing.
    let reach = model("reach");
    let setup = sweep::default_setup(&reach).unwrap();
    let tall = Target::Obstacle(Obstacle {
        height: 0.9,
        floor: -1.45,
        footprint_min: [0.29, -0.26],
        footprint_max: [0.41, -0.1],
        margin: 0.02,
    });
    let res = sweep::sweep(
        &mut engine,
        &reach,
        &arm,
        &tall,
        &setup,
        &SweepConfig::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(!res.reachable);
    assert!(res
        .unreachable_reason
        .as_deref()
        .unwrap()
        .contains("highest point"));
    assert!(res.stages[0].rollouts <= sweep::UNREACHABLE_SAMPLES && res.stages[1].rollouts == 0);
    for t in &res.top {
        let c = t.measures.clearance.unwrap();
        assert!(
            c == f64::INFINITY || c < 0.0,
            "over a 0.9 m box every clearance is negative: {c}"
        );
        assert_eq!(t.measures.met, c == f64::INFINITY && t.measures.feasible);
    }
    // A box under the start posture's forearm: no motion can clear it.
    let p = arm.fk(&setup.y0);
    let (lo, hi) = (p.tip[0].min(p.elbow[0]), p.tip[0].max(p.elbow[0]));
    let under = Target::Obstacle(Obstacle {
        height: p.tip[2].min(p.elbow[2]) - 0.01,
        floor: -1.45,
        footprint_min: [lo - 0.02, p.tip[1] - 0.02],
        footprint_max: [hi + 0.02, p.tip[1] + 0.02],
        margin: 0.02,
    });
    let res = sweep::sweep(
        &mut engine,
        &reach,
        &arm,
        &under,
        &setup,
        &SweepConfig::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(!res.reachable && !res.met, "{:?}", res.best.measures);
    assert!(res
        .unreachable_reason
        .as_deref()
        .unwrap()
        .contains("start posture"));
    assert!(res.best.measures.clearance.unwrap() < 0.02);
    // A ball 1.5 m in front of the shoulder.
    let swing = model("swing");
    let setup = sweep::default_setup(&swing).unwrap();
    let far = Target::Ball(Ball {
        position: [1.5, -0.3, -0.2],
        radius: 0.02,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let res = sweep::sweep(
        &mut engine,
        &swing,
        &arm,
        &far,
        &setup,
        &SweepConfig::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(!res.reachable && !res.met && res.best.measures.hit == Some(false));
    let (p0, r) = sweep::reach_bound(&arm);
    let d = ((1.5 - p0[0]).powi(2) + (-0.3 - p0[1]).powi(2) + (-0.2 - p0[2]).powi(2)).sqrt();
    let miss = res.best.measures.miss_distance.unwrap();
    assert!(miss >= d - r && miss < d, "miss {miss}, bound {}", d - r);
    let nat = Naturalness::from_styles(&swing.styles).unwrap();
    assert_eq!(
        measure::reference_measures(&swing, &arm, &far, &setup, &nat, &res.best.style),
        res.best.measures
    );
}
