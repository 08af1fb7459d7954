//! The sweep on the GPU engine (lavapipe in CI) and on the CPU engine gives the same best
//! style. `#[ignore = "needs a Vulkan adapter"]`: run with `-- --include-ignored` (as CI
//! does), and then a missing adapter fails it.
//!
//! The two engines agree on every score to ~1e-5 relative (engine validation), so the
//! cover ranks the same candidates first, the refine draws (same seed) see the same elite
//! order, and the f64 polish starts from the same modes: the best styles agree to far
//! better than the 1e-3 (normalised region units) asserted here, unless two candidates
//! tie within the engines' f32 differences.

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::GpuConfig;

use crate::common;
use sdmp::learn::{learn, Demonstration, Demonstrations, LearnConfig, StyleCount};
use sdmp::measure;
use sdmp::sweep::{self, rng::Rng, SweepConfig};
use sdmp::task::{Ball, Target};

fn demos() -> Demonstrations {
    let mut rng = Rng::new(5);
    let (qs, qe) = ([0.3, 0.4, -0.5, 0.8], [1.4, 0.6, 0.6, 0.5]);
    let mix = [
        [1.0, 0.3, 0.0],
        [0.2, 1.0, 0.4],
        [0.0, 0.5, 1.0],
        [0.6, 0.0, 0.8],
    ];
    let out = (0..10)
        .map(|m| {
            let a: Vec<f64> = (0..3).map(|_| 0.5 * (rng.uniform() - 0.5)).collect();
            let times: Vec<f64> = (0..=150).map(|i| i as f64 / 150.0).collect();
            let mut pos = Vec::new();
            for &u in &times {
                let mj = 10.0 * u * u * u - 15.0 * u.powi(4) + 6.0 * u.powi(5);
                let pi = std::f64::consts::PI;
                let b = [
                    (pi * u).sin().powi(2),
                    (2.0 * pi * u).sin() * (pi * u).sin(),
                    (pi * u).sin().powi(4),
                ];
                for d in 0..4 {
                    pos.push(
                        qs[d]
                            + (qe[d] - qs[d]) * mj
                            + (0..3).map(|k| a[k] * mix[d][k] * b[k]).sum::<f64>(),
                    );
                }
            }
            Demonstration::new(format!("d{m}"), 4, times, pos).unwrap()
        })
        .collect();
    Demonstrations::new((1..=4).map(|d| format!("q{d}")).collect(), out).unwrap()
}

#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_and_cpu_sweeps_agree_on_the_best_style() {
    let mut gpu = common::require_gpu(GpuConfig::default());
    let model = learn(
        &demos(),
        &LearnConfig {
            styles: StyleCount::Fixed(3),
            ..LearnConfig::default()
        },
    )
    .unwrap()
    .0;
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let mean: Vec<f64> = (0..3)
        .map(|j| model.styles.iter().map(|s| s[j]).sum::<f64>() / model.styles.len() as f64)
        .collect();
    let m = measure::motion(&model, &arm, &setup, &mean).unwrap();
    let target = Target::Ball(Ball {
        position: m.tip[m.tip.len() * 2 / 5],
        radius: 0.02,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let mut cfg = SweepConfig {
        samples: 2048,
        rounds: 2,
        top: 3,
        seed: 11,
        ..SweepConfig::default()
    };
    cfg.cem.per_mode = 256;
    let mut cpu = CpuEngine::new();
    let a = sweep::sweep(&mut cpu, &model, &arm, &target, &setup, &cfg, &mut |_| {}).unwrap();
    let b = sweep::sweep(&mut gpu, &model, &arm, &target, &setup, &cfg, &mut |_| {}).unwrap();
    assert_eq!(a.backend.backend, "cpu");
    assert_eq!(b.backend.backend, "gpu");
    assert!(a.met && b.met);
    let d = a.region.distance(&a.best.style, &b.best.style);
    assert!(
        d < 1e-3,
        "best styles differ by {d}: cpu {:?} gpu {:?}",
        a.best.style,
        b.best.style
    );
    assert!(b.best.measures.miss_distance.unwrap() <= 1e-3);
}
