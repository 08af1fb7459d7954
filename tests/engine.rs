//! CPU engine against the f64 reference (`rollout::rollout` + `Arm::fk` + `task`
//! measures), per-rollout tau against separate problems, and batch validation errors.
//! (No GPU needed; `tests/gpu.rs` compares the GPU engine with this backend.)

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine, Objective, Problem, RolloutSetup};
use sdmp::rollout::{rollout, RolloutSpec, StyleSchedule};
use sdmp::task;

fn problem(kind: WorkloadKind, steps: usize) -> Problem {
    workload::problem(&workload::synthetic_model(), &Arm::builtin(), kind, steps).unwrap()
}

/// f64 reference: (measure, time, limit margin).
fn reference(p: &Problem, style: &[f32], tau: f64) -> (f64, f64, f64) {
    let model = workload::synthetic_model();
    let arm = Arm::builtin();
    let s = p.setup();
    let spec = RolloutSpec {
        style: StyleSchedule::Constant(style.iter().map(|&v| v as f64).collect()),
        y0: s.y0.clone(),
        goal: s.goal.clone(),
        tau,
        dt: s.dt,
        duration: s.dt * s.steps as f64,
    };
    let tr = rollout(&model, &spec).unwrap();
    let qs: Vec<&[f64]> = tr.positions.chunks(p.dofs()).collect();
    // no arm in the problem (the `joint` workload, W1): no limits, margin +inf
    let margin = if p.chain().is_some() {
        sdmp::measure::limit_margin(arm.limits(), &qs)
    } else {
        f64::INFINITY
    };
    let poses: Vec<_> = qs.iter().map(|q| arm.fk(q)).collect();
    let elbows: Vec<[f64; 3]> = poses.iter().map(|p| p.elbow).collect();
    let tips: Vec<[f64; 3]> = poses.iter().map(|p| p.tip).collect();
    match p.objective() {
        Objective::Joint => {
            let last = qs[qs.len() - 1];
            let m = last
                .iter()
                .zip(&s.goal)
                .map(|(y, g)| (y - g).abs())
                .fold(0.0, f64::max);
            (m, s.dt * s.steps as f64, margin)
        }
        Objective::Ball(b) => {
            let ball = task::Ball {
                position: b.position,
                radius: b.radius,
                window: b.window,
                hit_velocity: None,
                track: None,
                racket: None,
            };
            let m = task::ball::miss(&ball, &tr.t, &tips);
            (m.distance, m.time, margin)
        }
        Objective::Obstacle(o) => {
            let ob = task::Obstacle {
                height: o.top,
                floor: o.top - 1.0,
                footprint_min: [o.x.0, o.y.0],
                footprint_max: [o.x.1, o.y.1],
                margin: o.margin,
            };
            let c = task::obstacle::clearance(&ob, &tr.t, &elbows, &tips);
            (c.clearance, c.time, margin)
        }
    }
}

#[test]
fn cpu_scores_match_the_f64_reference_over_1000_steps() {
    let mut cpu = CpuEngine::new();
    for kind in [
        WorkloadKind::Joint,
        WorkloadKind::Ball,
        WorkloadKind::Obstacle,
    ] {
        let p = problem(kind, 1000);
        let styles = workload::styles(40, 4, 2.0);
        let scores = cpu.score(&p, &Batch::new(&styles)).unwrap();
        let mut worst = 0.0f64;
        let mut finite = 0;
        for (i, s) in scores.iter().enumerate() {
            assert!(!s.diverged(), "{}: rollout {i} flagged", kind.name());
            let (m, t, margin) = reference(&p, &styles[i * 4..(i + 1) * 4], p.setup().tau);
            if m.is_infinite() {
                assert!(
                    s.measure.is_infinite() && s.time.is_nan(),
                    "{}: rollout {i}: {s:?} vs +inf",
                    kind.name()
                );
                continue;
            }
            finite += 1;
            worst = worst.max((s.measure as f64 - m).abs());
            assert!(
                (s.measure as f64 - m).abs() <= 1e-4,
                "{}: rollout {i}: {} vs {m}",
                kind.name(),
                s.measure
            );
            assert!(
                s.limit_margin as f64 == margin || (s.limit_margin as f64 - margin).abs() <= 1e-4,
                "{}: rollout {i} margin",
                kind.name()
            );
            // the minimum may move by a sample between f32 and f64 only on a near-tie
            assert!(
                (s.time as f64 - t).abs() <= p.dt() * 1.001 + 1e-6,
                "{}: rollout {i} time {} vs {t}",
                kind.name(),
                s.time
            );
        }
        assert!(
            finite >= 10,
            "{}: only {finite} finite measures",
            kind.name()
        );
        eprintln!("{}: CPU f32 vs f64 worst {worst:.3e}", kind.name());
    }
}

#[test]
fn per_rollout_tau_equals_a_problem_with_that_tau() {
    let mut cpu = CpuEngine::new();
    let model = workload::synthetic_model();
    let arm = Arm::builtin();
    let base = problem(WorkloadKind::Ball, 300);
    let styles = workload::styles(50, 4, 1.5);
    let taus: Vec<f32> = (0..50)
        .map(|i| if i % 2 == 0 { 1.0 } else { 1.25 })
        .collect();
    let mixed = cpu
        .score(
            &base,
            &Batch {
                styles: &styles,
                goals: None,
                taus: Some(&taus),
            },
        )
        .unwrap();
    let setup = RolloutSetup {
        tau: 1.25,
        ..base.setup().clone()
    };
    let slow = Problem::new(&model, Some(&arm), base.objective().clone(), setup).unwrap();
    let all_slow = cpu.score(&slow, &Batch::new(&styles)).unwrap();
    let all_base = cpu.score(&base, &Batch::new(&styles)).unwrap();
    for i in 0..50 {
        let want = if i % 2 == 0 { all_base[i] } else { all_slow[i] };
        assert_eq!(
            bytemuck::bytes_of(&mixed[i]),
            bytemuck::bytes_of(&want),
            "rollout {i}"
        );
    }
    // tau matters
    assert!(
        (0..50)
            .filter(|i| all_slow[*i].measure != all_base[*i].measure)
            .count()
            > 40
    );
}

#[test]
fn bad_batches_are_clear_errors() {
    let mut cpu = CpuEngine::new();
    let p = problem(WorkloadKind::Joint, 50);
    let e = cpu
        .score(&p, &Batch::new(&[0.0; 7]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("multiple of the style dimension 4"), "{e}");
    let styles = [0.0f32; 8];
    let e = cpu
        .score(
            &p,
            &Batch {
                styles: &styles,
                goals: Some(&[0.0; 7]),
                taus: None,
            },
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected 8, got 7"), "{e}");
    let mut goals = [0.5f32; 8];
    goals[5] = f32::NAN;
    let e = cpu
        .score(
            &p,
            &Batch {
                styles: &styles,
                goals: Some(&goals),
                taus: None,
            },
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("rollout 1 DoF 1"), "{e}");
    let e = cpu
        .score(
            &p,
            &Batch {
                styles: &styles,
                goals: None,
                taus: Some(&[1.0, -1.0]),
            },
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("rollout 1: tau -1"), "{e}");
    // a ball target without an arm
    let setup = p.setup().clone();
    let ball = Objective::Ball(sdmp::engine::BallSpec {
        position: [0.0; 3],
        radius: 0.1,
        window: None,
        strike: None,
    });
    let e = Problem::new(&workload::synthetic_model(), None, ball, setup)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs an arm"), "{e}");
}
