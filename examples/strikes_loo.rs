//! Leave-one-out on the strikes set: learn from all strikes but one, sweep for the
//! left-out strike's ball from its own start to its own goal over its own duration, and
//! compare the found motion with the left-out strike.
//!
//! `cargo run --release --example strikes_loo [-- --samples N] [--only K]`
//!
//! Per strike it prints: the miss (m), the phase-normalised joint RMSE of the found motion
//! against the strike (rad), the same for the nearest training strike, the naturalness of
//! the found style with the demos' range, and the chosen J. The distance is
//! `sqrt(mean over 200 phase samples u in [0, 1] and joints of (q_a(u T_a) - q_b(u T_b))^2)`.

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::io;
use sdmp::learn::{self, Demonstration, Demonstrations, LearnConfig};
use sdmp::measure::phase_rmse;
use sdmp::sweep::situation::{Situation, SituationSpec};
use sdmp::sweep::{self, SweepConfig};
use sdmp::task::{Ball, Naturalness, Target};

fn main() -> sdmp::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut samples = 16_384;
    let mut only: Option<usize> = None;
    for w in args.windows(2) {
        match w[0].as_str() {
            "--samples" => samples = w[1].parse().expect("--samples N"),
            "--only" => only = Some(w[1].parse::<usize>().expect("--only K") - 1),
            _ => {}
        }
    }
    let dir = "examples/demos/strikes";
    let demos = io::demos::load(dir)?;
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/manifest.json")).unwrap())
            .unwrap();
    let arm = Arm::from_urdf_file("examples/arm7.urdf", None, None)?;
    let dn = demos.dofs();
    let (mut sum_found, mut sum_near, mut hits, mut inside, mut count) = (0.0, 0.0, 0, 0, 0);
    for k in 0..demos.len() {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let left: &Demonstration = &demos.demos()[k];
        let rest: Vec<Demonstration> = demos
            .demos()
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, d)| d.clone())
            .collect();
        let train = Demonstrations::new(demos.dof_names().to_vec(), rest)?;
        let (model, report) = learn::learn(&train, &LearnConfig::default())?;
        let ball = &manifest["demos"][k]["ball"];
        let position = [0, 1, 2].map(|i| ball[i].as_f64().unwrap());
        let target = Target::Ball(Ball {
            position,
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
        let situation = Situation::default_for(&model)?.with(&spec, "left-out strike", "strike")?;
        let setup = situation.setup();
        let cfg = SweepConfig {
            samples,
            ..Default::default()
        };
        let mut engine = CpuEngine::new();
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &target,
            &setup,
            &cfg,
            &mut |_| {},
        )?;
        let motion = res.best_motion.as_ref().expect("best motion");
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
        let nat = Naturalness::from_styles(&model.styles)?;
        let own: Vec<f64> = model.styles.iter().map(|s| nat.distance(s)).collect();
        let (lo, hi) = own
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        let n = res.best.measures.naturalness;
        let miss = res.best.measures.miss_distance.unwrap_or(f64::INFINITY);
        println!(
            "strike {:>2}: J={} miss {:.4} m, found {:.4} rad, nearest training {:.4} rad, naturalness {:.2} (demos {:.2}-{:.2})",
            k + 1,
            report.styles,
            miss,
            found,
            near,
            n,
            lo,
            hi
        );
        sum_found += found;
        sum_near += near;
        hits += (miss <= 0.01) as usize;
        inside += (n <= hi) as usize;
        count += 1;
    }
    println!(
        "{count} strikes: {hits} hit within 1 cm, mean found {:.4} rad, mean nearest training {:.4} rad, {inside} inside the demos' naturalness range",
        sum_found / count as f64,
        sum_near / count as f64
    );
    Ok(())
}
