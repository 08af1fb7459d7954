//! Engine throughput per workload (ARCHITECTURE.md "Scores"): `joint` (W1, integration
//! only), `ball` (W1 + built-in arm FK + ball miss distance every step), `obstacle`
//! (W1 + FK + forearm clearance) and `strike` (W1 + FK with the rotation + closest
//! approach to a flying ball per segment and the racket axis), on the synthetic 4-DoF model of
//! `sdmp::engine::workload`, 1000 steps.
//!
//! `cargo bench --bench engine`; one criterion element = one rollout advanced one step,
//! so the reported throughput is rollout-steps/s. CPU: 16 384 rollouts per batch; GPU:
//! 4 096 on lavapipe (`DeviceType::Cpu`), 1 048 576 on a real GPU. Without an adapter
//! the GPU group is skipped with a notice.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::GpuEngine;
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine};

const STEPS: usize = 1000;
const KINDS: [WorkloadKind; 4] = [
    WorkloadKind::Joint,
    WorkloadKind::Ball,
    WorkloadKind::Obstacle,
    WorkloadKind::Strike,
];

fn bench_engine(c: &mut Criterion, name: &str, engine: &mut dyn Engine, n: usize) {
    let model = workload::synthetic_model();
    let arm = Arm::builtin();
    let styles = workload::styles(n, model.n_styles(), 2.0);
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    group.throughput(Throughput::Elements((n * STEPS) as u64));
    for kind in KINDS {
        let p = workload::problem(&model, &arm, kind, STEPS).expect("workload problem");
        // warm-up: device and pipeline setup stay out of the measurement
        engine.score(&p, &Batch::new(&styles)).expect("score");
        group.bench_function(kind.name(), |b| {
            b.iter(|| engine.score(&p, &Batch::new(&styles)).expect("score"))
        });
    }
    group.finish();
}

fn engines(c: &mut Criterion) {
    bench_engine(c, "cpu_rollout_steps", &mut CpuEngine::new(), 16_384);
    match GpuEngine::new() {
        Ok(mut g) => {
            let n = if g.context().info.device_type == wgpu::DeviceType::Cpu {
                4096
            } else {
                1 << 20
            };
            bench_engine(c, "gpu_rollout_steps", &mut g, n);
        }
        Err(e) => eprintln!("notice: GPU benchmarks skipped: {e}"),
    }
}

criterion_group!(benches, engines);
criterion_main!(benches);
