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
//!
//! `cpu_execution_steps` (`cargo bench --bench engine -- cpu_execution`): the CPU lanes
//! on `examples/arm4.urdf` with an execution (URDF velocity limits, acceleration and
//! jerk limits, the SRDF's collision model), 4 096 rollouts x 1000 steps: `score` (no
//! observation, the unconstrained path), `score_executed` with the rates only (no
//! collision model), and with the rates and the distances (self-distance; obstacle:
//! also every link's clearance).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::arm::collision::CollisionModel;
use sdmp::arm::{Arm, Execution};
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

/// arm4 with an execution: rates only, or rates and its SRDF's collision model.
fn exec_arm(distances: bool) -> Arm {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut arm = Arm::from_urdf_file(root.join("examples/arm4.urdf"), None, None).expect("arm4");
    let mut e = Execution::from_urdf(&arm);
    for j in &mut e.joints {
        j.acceleration = Some(40.0);
        j.jerk = Some(2000.0);
    }
    if distances {
        let path = root.join("examples/arm4.srdf");
        let srdf = std::fs::read_to_string(&path).expect("arm4.srdf");
        let cm = CollisionModel::from_arm(&arm)
            .and_then(|m| m.with_srdf(&srdf, Some(&path)))
            .expect("collision model");
        e.distances = Some(std::sync::Arc::new(cm));
    }
    arm.set_execution(e).expect("execution");
    arm
}

fn bench_execution(c: &mut Criterion) {
    let n = 4096;
    let model = workload::synthetic_model();
    let styles = workload::styles(n, model.n_styles(), 2.0);
    let mut group = c.benchmark_group("cpu_execution_steps");
    group.sample_size(10);
    group.throughput(Throughput::Elements((n * STEPS) as u64));
    let mut cpu = CpuEngine::new();
    for kind in [WorkloadKind::Ball, WorkloadKind::Obstacle] {
        let arm = exec_arm(true);
        let p = workload::problem(&model, &arm, kind, STEPS).expect("problem");
        group.bench_function(format!("{}/score", kind.name()), |b| {
            b.iter(|| cpu.score(&p, &Batch::new(&styles)).expect("score"))
        });
        for (label, dist) in [("rates", false), ("rates_distances", true)] {
            let arm = exec_arm(dist);
            let target = workload::target(&model, &arm, kind);
            let p = workload::problem(&model, &arm, kind, STEPS)
                .and_then(|p| p.with_execution(&arm, target.as_ref()))
                .expect("problem");
            group.bench_function(format!("{}/{label}", kind.name()), |b| {
                b.iter(|| cpu.score_executed(&p, &Batch::new(&styles)).expect("score"))
            });
        }
    }
    group.finish();
}

fn engines(c: &mut Criterion) {
    bench_execution(c);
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
