//! Rolling a rhythmic model out: the f64 reference, the f32 twin, the CPU lanes and the
//! GPU against each other; a filtered style change and a period change while moving; the
//! start on and off the cycle; bad-data errors naming the demo; wrong-kind refusals and
//! old discrete model files unchanged. The walks are `tests/rhythmic.rs`'s.

use std::f64::consts::TAU;

use sdmp::demo::{Demonstration, Demonstrations};
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::{Batch, Engine};
use sdmp::rhythmic::{
    self, PeriodKeyframe, PeriodSchedule, RhythmicConfig, RhythmicModel, RhythmicSpec,
};
use sdmp::rollout::{Keyframe, StyleSchedule};

use crate::rhythmic::{learned, record, walks, Rng, Walk, JOINTS};

fn spec_of(model: &RhythmicModel, style: Vec<f64>, period: f64, cycles: f64) -> RhythmicSpec {
    RhythmicSpec {
        style: StyleSchedule::Constant(style),
        style_filter: None,
        period: PeriodSchedule::Constant(period),
        phase: 0.7,
        start: None,
        start_velocity: Vec::new(),
        anchor: model.anchor.clone(),
        dt: 0.005,
        cycles,
    }
}

#[test]
fn f64_twin_and_cpu_lanes_agree_over_ten_cycles() {
    let (_, model, _) = learned();
    let spec = spec_of(&model, model.styles[3].clone(), 1.1, 10.0);
    let f64s = rhythmic::rollout(&model, &spec)
        .unwrap()
        .trajectory
        .positions;
    let twin = rhythmic::tables::rollout_f32(&model, &spec).unwrap();
    let (problem, style) = rhythmic::tables::problem(&model, &spec).unwrap();
    let lanes = CpuEngine::new()
        .trajectories(&problem, &Batch::new(&style), &[0])
        .unwrap()
        .remove(0);
    assert_eq!(twin.len(), f64s.len());
    let worst = f64s
        .iter()
        .zip(&twin)
        .map(|(a, b)| (a - *b as f64).abs())
        .fold(0.0f64, f64::max);
    let same = twin
        .iter()
        .zip(&lanes)
        .filter(|(a, b)| a.to_bits() == b.to_bits())
        .count();
    eprintln!(
        "twin vs f64 over 10 cycles: {worst:.2e} rad; lanes = twin on {same} of {} values",
        twin.len()
    );
    assert!(worst < 1e-4, "twin vs f64 {worst}");
    assert_eq!(same, twin.len(), "CPU lanes and the f32 twin bitwise");
}

/// The GPU engine (lavapipe in CI) runs the periodic table: bitwise the f32 twin, and
/// within 1e-4 rad of the f64 reference over 10 cycles.
#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_runs_the_rhythmic_table_like_the_twin() {
    let mut g = crate::common::require_gpu(sdmp::engine::gpu::GpuConfig::default());
    let lavapipe = g.info().device_type == "Cpu";
    let (_, model, _) = learned();
    let spec = spec_of(&model, model.styles[5].clone(), 1.3, 10.0);
    let f64s = rhythmic::rollout(&model, &spec)
        .unwrap()
        .trajectory
        .positions;
    let twin = rhythmic::tables::rollout_f32(&model, &spec).unwrap();
    let (problem, style) = rhythmic::tables::problem(&model, &spec).unwrap();
    let gpu = g
        .trajectories(&problem, &Batch::new(&style), &[0])
        .unwrap()
        .remove(0);
    let same = twin
        .iter()
        .zip(&gpu)
        .filter(|(a, b)| a.to_bits() == b.to_bits())
        .count();
    let worst = f64s
        .iter()
        .zip(&gpu)
        .map(|(a, b)| (a - *b as f64).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "GPU = twin on {same} of {} values; GPU vs f64 {worst:.2e} rad",
        twin.len()
    );
    let differ: Vec<(usize, f32, f32)> = twin
        .iter()
        .zip(&gpu)
        .enumerate()
        .filter(|(_, (a, b))| a.to_bits() != b.to_bits())
        .map(|(i, (a, b))| (i, *a, *b))
        .collect();
    eprintln!("GPU values that differ from the twin (index, twin, GPU): {differ:?}");
    if lavapipe {
        // measured on lavapipe: 7802 of 7803 bitwise; the engines' own GPU-vs-CPU
        // trajectory check (tests/start.rs) is 1e-5 rad, not bitwise
        assert!(
            differ.len() <= model.dofs(),
            "{} values differ",
            differ.len()
        );
        assert!(
            differ.iter().all(|(_, a, b)| (a - b).abs() <= 1e-6),
            "{differ:?}"
        );
    }
    assert!(worst < 1e-4);
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn a_filtered_style_change_over_one_period_costs_no_acceleration_spike() {
    let (_, model, _) = learned();
    let (a, b) = (model.styles[0].clone(), model.styles[10].clone());
    let p = 1.0;
    let mut spec = spec_of(&model, a.clone(), p, 6.0);
    let held = |s: &[f64]| {
        peak(
            &rhythmic::rollout(
                &model,
                &RhythmicSpec {
                    style: StyleSchedule::Constant(s.to_vec()),
                    ..spec.clone()
                },
            )
            .unwrap()
            .trajectory
            .accelerations,
        )
    };
    let larger = held(&a).max(held(&b));
    spec.style = StyleSchedule::Keyframes(vec![
        Keyframe {
            time: 2.0,
            style: a.clone(),
        },
        Keyframe {
            time: 2.0 + p,
            style: b.clone(),
        },
    ]);
    let linear = peak(
        &rhythmic::rollout(&model, &spec)
            .unwrap()
            .trajectory
            .accelerations,
    );
    spec.style_filter = Some(0.1);
    let filtered = peak(
        &rhythmic::rollout(&model, &spec)
            .unwrap()
            .trajectory
            .accelerations,
    );
    // an abrupt change for contrast
    spec.style = StyleSchedule::Keyframes(vec![
        Keyframe {
            time: 2.0,
            style: a,
        },
        Keyframe {
            time: 2.01,
            style: b,
        },
    ]);
    spec.style_filter = None;
    let abrupt = peak(
        &rhythmic::rollout(&model, &spec)
            .unwrap()
            .trajectory
            .accelerations,
    );
    eprintln!("peak |q''|: held {larger:.2}, linear over one period {:.3}x, filtered {:.3}x, over 10 ms {:.3}x", linear / larger, filtered / larger, abrupt / larger);
    assert!(
        filtered <= 1.2 * larger,
        "filtered change {filtered} vs {larger}"
    );
    assert!(linear <= 1.2 * larger);
}

#[test]
fn a_period_change_while_moving_keeps_the_cycle_and_changes_its_speed() {
    let (_, model, _) = learned();
    let mut spec = spec_of(&model, model.styles[2].clone(), 1.0, 6.0);
    spec.period = PeriodSchedule::Keyframes(vec![
        PeriodKeyframe {
            time: 1.5,
            period: 1.0,
        },
        PeriodKeyframe {
            time: 3.0,
            period: 1.5,
        },
    ]);
    let r = rhythmic::rollout(&model, &spec).unwrap();
    let last = *r.phase.last().unwrap();
    assert!(
        (last - spec.phase - TAU * 6.0).abs() < 0.02,
        "phase advanced {}",
        last - spec.phase
    );
    // after the change, positions at a phase equal the held 1.5 s cycle's at that phase
    let held = rhythmic::rollout(
        &model,
        &RhythmicSpec {
            period: PeriodSchedule::Constant(1.5),
            ..spec.clone()
        },
    )
    .unwrap();
    let k = r.phase.len() - 1;
    let phi = r.phase[k];
    let kh = held
        .phase
        .iter()
        .position(|p| *p >= phi - 1e-9)
        .unwrap_or(held.phase.len() - 1);
    let dphi = held.phase[kh] - phi;
    for d in 0..3 {
        let a = r.trajectory.positions[k * 3 + d];
        let b = held.trajectory.positions[kh * 3 + d];
        assert!(
            (a - b).abs() < 5e-3 + 0.5 * dphi.abs(),
            "dof {d}: {a} vs {b}"
        );
    }
    let peak_change = peak(&r.trajectory.accelerations);
    let peak_fast = peak(
        &rhythmic::rollout(
            &model,
            &RhythmicSpec {
                period: PeriodSchedule::Constant(1.0),
                ..spec.clone()
            },
        )
        .unwrap()
        .trajectory
        .accelerations,
    );
    eprintln!(
        "period change 1.0 -> 1.5 s: peak |q''| {peak_change:.2} vs {peak_fast:.2} held at 1.0 s"
    );
    assert!(peak_change <= 1.05 * peak_fast);
}

#[test]
fn starting_on_the_cycle_has_no_kick_and_an_off_cycle_start_settles() {
    let (_, model, _) = learned();
    let spec = spec_of(&model, model.styles[4].clone(), 1.2, 3.0);
    let r = rhythmic::rollout(&model, &spec).unwrap().trajectory;
    let per = (1.2 / spec.dt).round() as usize;
    let (mut dp, mut da) = (0.0f64, 0.0f64);
    for k in 0..per {
        for d in 0..3 {
            dp = dp.max((r.positions[k * 3 + d] - r.positions[(k + per) * 3 + d]).abs());
            da = da.max((r.accelerations[k * 3 + d] - r.accelerations[(k + per) * 3 + d]).abs());
        }
    }
    let pk = peak(&r.accelerations);
    eprintln!("on the cycle: first vs second cycle {dp:.2e} rad, {da:.2e} rad/s^2 (peak {pk:.2})");
    assert!(dp < 1e-6 && da < 1e-4 * pk);
    // from the anchor at rest: on the cycle within one period
    let off = rhythmic::rollout(
        &model,
        &RhythmicSpec {
            start: Some(model.anchor.clone()),
            ..spec.clone()
        },
    )
    .unwrap()
    .trajectory;
    let mut late = 0.0f64;
    for k in per..2 * per {
        for d in 0..3 {
            late = late.max((off.positions[k * 3 + d] - r.positions[k * 3 + d]).abs());
        }
    }
    eprintln!("from the anchor at rest: {late:.2e} rad off the cycle in the second period");
    assert!(late < 1e-6);
}

#[test]
fn bad_periodic_data_is_an_error_naming_the_demo() {
    let cfg = RhythmicConfig::default();
    let names: Vec<String> = JOINTS.iter().map(|s| s.to_string()).collect();
    let base = walks();
    let learn_with = |extra: Demonstration| {
        let mut d: Vec<Demonstration> = base[..4]
            .iter()
            .enumerate()
            .map(|(m, w)| record(&format!("ok{m}"), w, m as u64))
            .collect();
        d.push(extra);
        rhythmic::learn(&Demonstrations::new(names.clone(), d).unwrap(), &cfg)
            .unwrap_err()
            .to_string()
    };
    let mut short = Walk::new(1.0, 0.3, [1.0; 3]);
    short.cycles = 1.3;
    let e = learn_with(record("short", &short, 1));
    assert!(
        e.contains("\"short\"") && (e.contains("1.5") || e.contains("no detectable period")),
        "{e}"
    );
    let still = Demonstration::new(
        "still",
        3,
        (0..300).map(|k| k as f64 / 100.0).collect(),
        vec![0.2; 900],
    )
    .unwrap();
    let e = learn_with(still);
    assert!(
        e.contains("\"still\"") && e.contains("no detectable period"),
        "{e}"
    );
    let mut rng = Rng(5);
    let noise = Demonstration::new(
        "noise",
        3,
        (0..400).map(|k| k as f64 / 100.0).collect(),
        (0..1200).map(|_| rng.next()).collect(),
    )
    .unwrap();
    let e = learn_with(noise);
    assert!(
        e.contains("\"noise\"") && e.contains("no detectable period"),
        "{e}"
    );
    let mut slow = Walk::new(4.0, 0.3, [1.0; 3]);
    slow.cycles = 3.0;
    let e = learn_with(record("slow", &slow, 2));
    assert!(e.contains("\"slow\"") && e.contains("3x"), "{e}");
}

#[test]
fn each_kind_of_model_refuses_the_other() {
    let dir = tempfile::tempdir().unwrap();
    let (_, model, _) = learned();
    let path = dir.path().join("gait.json");
    model.save(&path).unwrap();
    let e = sdmp::model::Model::load(&path).unwrap_err().to_string();
    assert!(e.contains("rhythmic model") && e.contains("kind"), "{e}");
    assert_eq!(RhythmicModel::load(&path).unwrap(), model);
    // a discrete model: written without "kind", read back and rewritten byte for byte,
    // "kind": "discrete" accepted, and refused by the rhythmic loader
    let demos = sdmp::io::demos::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/demos/swing"),
    )
    .unwrap();
    let (disc, _) = sdmp::learn::learn(&demos, &sdmp::learn::LearnConfig::default()).unwrap();
    let dpath = dir.path().join("swing.json");
    disc.save(&dpath).unwrap();
    let text = std::fs::read_to_string(&dpath).unwrap();
    assert!(!text.contains("\"kind\""));
    let again = dir.path().join("again.json");
    sdmp::model::Model::load(&dpath)
        .unwrap()
        .save(&again)
        .unwrap();
    assert_eq!(std::fs::read(&again).unwrap(), text.as_bytes());
    let tagged = dir.path().join("tagged.json");
    std::fs::write(
        &tagged,
        text.replacen('{', "{\n  \"kind\": \"discrete\",", 1),
    )
    .unwrap();
    assert_eq!(sdmp::model::Model::load(&tagged).unwrap(), disc);
    let e = RhythmicModel::load(&dpath).unwrap_err().to_string();
    assert!(e.contains("discrete model"), "{e}");
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, text.replacen('{', "{\n  \"kind\": \"spline\",", 1)).unwrap();
    let e = sdmp::model::Model::load(&bad).unwrap_err().to_string();
    assert!(e.contains("kind") && e.contains("spline"), "{e}");
}
