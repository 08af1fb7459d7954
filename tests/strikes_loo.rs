//! Leave-one-out on the strikes set (issue "real swings", done-when): learn from all
//! strikes but one, sweep for the left-out strike's ball (the racket position at peak
//! speed) from its start to its goal over its duration, and compare the found motion with
//! the left-out strike, for all 34 strikes (8192 cover samples each; the example
//! `cargo run --release --example strikes_loo` prints the per-strike figures with the
//! default 16384: 34/34 hit within 1 cm, mean 0.039 rad from the left-out strike against
//! 0.047 rad for the nearest training strike, every naturalness inside the demos' range).

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::io;
use sdmp::learn::{self, Demonstrations, LearnConfig};
use sdmp::measure::phase_rmse;
use sdmp::sweep::situation::{Situation, SituationSpec};
use sdmp::sweep::{self, SweepConfig};
use sdmp::task::{Ball, Target};

#[test]
fn left_out_strikes_are_hit_naturally_and_close_to_the_real_one() {
    let dir = "examples/demos/strikes";
    let demos = io::demos::load(dir).unwrap();
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/manifest.json")).unwrap())
            .unwrap();
    let arm = Arm::from_urdf_file("examples/arm7.urdf", None, None).unwrap();
    let dn = demos.dofs();
    let (mut found_sum, mut near_sum, mut n) = (0.0, 0.0, 0);
    for k in 0..demos.len() {
        let left = &demos.demos()[k];
        let rest: Vec<_> = (0..demos.len())
            .filter(|i| *i != k)
            .map(|i| demos.demos()[i].clone())
            .collect();
        let train = Demonstrations::new(demos.dof_names().to_vec(), rest).unwrap();
        let (model, _) = learn::learn(&train, &LearnConfig::default()).unwrap();
        let b = &manifest["demos"][k]["ball"];
        let target = Target::Ball(Ball {
            position: [0, 1, 2].map(|i| b[i].as_f64().unwrap()),
            radius: 0.01,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        });
        let spec = SituationSpec {
            start: Some(left.y0().to_vec()),
            goal: Some(left.goal().to_vec()),
            duration: Some(left.duration()),
            tau: None,
            duration_range: None,
        };
        let situation = Situation::default_for(&model)
            .unwrap()
            .with(&spec, "left-out strike", "strike")
            .unwrap();
        let cfg = SweepConfig {
            samples: 8192,
            ..Default::default()
        };
        let res = sweep::sweep(
            &mut CpuEngine::new(),
            &model,
            &arm,
            &target,
            &situation.setup(),
            &cfg,
            &mut |_| {},
        )
        .unwrap();
        let m = &res.best.measures;
        assert!(res.met, "strike {}: {m:?}", k + 1);
        assert!(m.miss_distance.unwrap() <= 0.01, "strike {}: {m:?}", k + 1);
        assert!(
            !res.naturalness_outside_demos,
            "strike {}: naturalness {} outside the demos' range",
            k + 1,
            m.naturalness
        );
        let motion = res.best_motion.as_ref().unwrap();
        let found = phase_rmse(
            &motion.trajectory.t,
            &motion.trajectory.positions,
            left.times(),
            left.positions(),
            dn,
        );
        let near = train
            .demos()
            .iter()
            .map(|d| phase_rmse(d.times(), d.positions(), left.times(), left.positions(), dn))
            .fold(f64::INFINITY, f64::min);
        found_sum += found;
        near_sum += near;
        n += 1;
    }
    let (found, near) = (found_sum / n as f64, near_sum / n as f64);
    assert!(
        found <= 0.12,
        "mean distance to the left-out strikes {found} rad"
    );
    assert!(
        found <= near,
        "mean distance {found} rad is farther than the nearest training strikes' {near} rad"
    );
}
