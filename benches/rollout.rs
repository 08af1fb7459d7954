//! Batch rollout throughput, workload W1: 4 DoF, J = 3, 30 kernels, 1000 steps, 65 536
//! styles, final state only (`FinalState` observer), CPU batch path (all cores).
//!
//! `cargo bench --bench rollout`; criterion reports rollouts/s (group `w1_rollouts`) and
//! rollout-steps/s (group `w1_rollout_steps`, one element = one rollout advanced one step).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::learn::{learn, KernelConfig, LearnConfig, Regressor, StyleCount};
use sdmp::model::Model;
use sdmp::rollout::batch::{self, FinalState, GoalSpec};

mod common;

const N: usize = 65_536;
const STEPS: usize = 1000;

/// The W1 model: J = 3, 30 kernels, learned (LS) from the 15 synthetic 4-DoF demos.
fn w1_model() -> Model {
    let demos = common::synthetic_demos();
    let cfg = LearnConfig {
        styles: StyleCount::Fixed(3),
        kernels: KernelConfig {
            count: 30,
            ..Default::default()
        },
        regressor: Regressor::Ls,
        ..Default::default()
    };
    learn(&demos, &cfg).unwrap().0
}

fn bench(c: &mut Criterion) {
    let model = w1_model();
    let tau = model.constants.tau;
    let dt = model.nominal_duration() / STEPS as f64;
    let table = sdmp::rollout::PhaseTable::from_model(&model, tau, dt, STEPS);
    let coeffs = model.constants.step(tau, dt).unwrap().to_f32();
    let styles: Vec<f32> = (0..N * 3)
        .map(|i| ((i * 7919 % 1000) as f32 / 1000.0 - 0.5) * 0.8)
        .collect();
    let goal: Vec<f32> = model.demos[0].goal.iter().map(|v| *v as f32).collect();
    let y0: Vec<f32> = model.demos[0].y0.iter().map(|v| *v as f32).collect();
    let run = || {
        batch::run(
            &table,
            &coeffs,
            &styles,
            GoalSpec::Shared(&goal),
            &y0,
            model.forcing_scale,
            &FinalState,
        )
        .unwrap()
    };

    let mut g = c.benchmark_group("w1_rollouts");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(20);
    g.bench_function("cpu_batch_65536x1000_final_state", |b| {
        b.iter(|| std::hint::black_box(run()))
    });
    g.finish();

    let mut g = c.benchmark_group("w1_rollout_steps");
    g.throughput(Throughput::Elements((N * STEPS) as u64));
    g.sample_size(20);
    g.bench_function("cpu_batch_65536x1000_final_state", |b| {
        b.iter(|| std::hint::black_box(run()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
