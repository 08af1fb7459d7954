//! The GPU engine's chunk stream, its trusted shader module and its pipeline cache, on
//! whatever adapter wgpu finds (lavapipe in CI):
//! * a batch streamed in many small chunks with 2, 3 or 8 in flight gives bitwise the
//!   scores of one call in one chunk, and the CPU f32 scores within the tolerance of
//!   `tests/gpu.rs` (1e-5 relative), also across tau groups;
//! * the module built without runtime checks (the default) and the checked one give
//!   bitwise equal scores and trajectories on every objective;
//! * the pipeline cache file survives a process (written, then loaded), and a corrupt
//!   one is ignored and rewritten, never a failure.
//!
//! `#[ignore = "needs a GPU adapter ..."]` as in `tests/gpu.rs`: run with
//! `-- --include-ignored`; then a missing adapter fails them. The pipeline cache test
//! needs a Vulkan one: on another adapter it fails under `CI=true` and prints
//! `SKIPPED: ...` elsewhere.

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::chunk::ChunkConfig;
use sdmp::engine::gpu::pipeline::ShaderChecks;
use sdmp::engine::gpu::{cache, GpuConfig};
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine, Problem, Score};

use crate::common;
use crate::gpu::assert_scores_close;
use common::require_gpu as gpu;

fn problem(kind: WorkloadKind, steps: usize) -> Problem {
    workload::problem(&workload::synthetic_model(), &Arm::builtin(), kind, steps).unwrap()
}

fn bitwise(a: &[Score], b: &[Score]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| bytemuck::bytes_of(x) == bytemuck::bytes_of(y))
}

fn streamed(in_flight: usize) -> GpuConfig {
    GpuConfig {
        chunk: ChunkConfig {
            max_chunk_rollouts: Some(64),
            ..Default::default()
        },
        in_flight,
        ..Default::default()
    }
}

#[test]
#[ignore = "needs a GPU adapter (lavapipe counts)"]
fn chunks_streamed_in_flight_equal_one_call_and_the_cpu() {
    let p = problem(WorkloadKind::Ball, 150);
    let n = 1000; // 15 full chunks of 64 and one of 40
    let styles = workload::styles(n, p.n_styles(), 2.0);
    let goals: Vec<f32> = (0..n)
        .flat_map(|i| workload::GOAL.map(|g| g as f32 + 0.002 * (i % 5) as f32))
        .collect();
    let taus: Vec<f32> = (0..n).map(|i| [1.0f32, 0.9, 1.1][i % 3]).collect();
    let mut one = gpu(GpuConfig::default());
    let mut cpu = CpuEngine::new();
    for batch in [
        Batch::new(&styles),
        Batch {
            styles: &styles,
            goals: Some(&goals),
            taus: Some(&taus),
        },
    ] {
        let whole = one.score(&p, &batch).unwrap();
        let groups = if batch.taus.is_some() { 3 } else { 1 };
        assert_eq!(one.stream_stats().chunks, groups, "one chunk per tau group");
        let reference = cpu.score(&p, &batch).unwrap();
        assert_scores_close(&whole, &reference, 1e-5, p.dt() as f32, "one call vs cpu");
        for m in [2, 3, 8] {
            let mut e = gpu(streamed(m));
            let got = e.score(&p, &batch).unwrap();
            let st = e.stream_stats();
            let chunks = if groups == 1 { 16 } else { 3 * 6 };
            assert_eq!(st.chunks, chunks, "in_flight {m}: {st:?}");
            // the ring fills: m chunks submitted before the first is read back
            assert_eq!(st.max_in_flight, m.min(chunks), "in_flight {m}: {st:?}");
            assert!(bitwise(&got, &whole), "in_flight {m}: streamed != one call");
        }
    }
}

#[test]
#[ignore = "needs a GPU adapter (lavapipe counts)"]
fn trusted_and_checked_modules_agree_bitwise() {
    let checked = GpuConfig {
        checks: ShaderChecks::Checked,
        ..Default::default()
    };
    let trusted = GpuConfig {
        checks: ShaderChecks::Trusted,
        ..Default::default()
    };
    let mut c = gpu(checked);
    let mut t = gpu(trusted);
    assert_eq!(c.config().checks, ShaderChecks::Checked);
    for kind in [
        WorkloadKind::Joint,
        WorkloadKind::Ball,
        WorkloadKind::Obstacle,
        WorkloadKind::Strike,
    ] {
        let p = problem(kind, 300);
        // amplitude 4: some rollouts diverge, so the flag path is compared too
        let styles = workload::styles(700, p.n_styles(), 4.0);
        let batch = Batch::new(&styles);
        let a = c.score(&p, &batch).unwrap();
        let b = t.score(&p, &batch).unwrap();
        assert!(bitwise(&a, &b), "{}: checked != trusted", kind.name());
        let finite = a.iter().filter(|s| s.measure.is_finite()).count();
        assert!(finite > 10, "{}: uninformative batch", kind.name());
        let which = [0, 1, 350, 699];
        let ta = c.trajectories(&p, &batch, &which).unwrap();
        let tb = t.trajectories(&p, &batch, &which).unwrap();
        assert_eq!(ta.len(), 4);
        for (x, y) in ta.iter().zip(&tb) {
            assert_eq!(x.len(), (p.steps() + 1) * p.dofs());
            assert!(
                x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits()),
                "{}: trajectories differ",
                kind.name()
            );
        }
    }
}

/// One tiny `bench --backend gpu` in its own process with the cache in `dir`; its stdout.
fn bench_with_cache(dir: &std::path::Path) -> String {
    let out = common::bin()
        .args([
            "bench",
            "--backend",
            "gpu",
            "--workload",
            "joint",
            "--rollouts",
            "64",
            "--steps",
            "10",
            "--repeat",
            "1",
        ])
        .env("SDMP_CACHE_DIR", dir)
        .env_remove("SDMP_PIPELINE_CACHE")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        panic!(
            "this test needs a GPU adapter (lavapipe counts); bench failed: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    stdout
}

fn cache_file(dir: &std::path::Path) -> std::path::PathBuf {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}

#[test]
#[ignore = "needs a Vulkan adapter (lavapipe counts): pipeline caches are Vulkan-only"]
fn pipeline_cache_round_trip_and_a_corrupt_file_is_ignored() {
    let g = gpu(GpuConfig::default());
    let backend = g.context().info.backend;
    if backend != wgpu::Backend::Vulkan {
        return common::skip_or_fail(&format!(
            "pipeline caches are Vulkan-only and this adapter is {backend:?}"
        ));
    }
    let dir = tempfile::tempdir().unwrap();
    let first = bench_with_cache(dir.path());
    assert!(first.contains("pipeline cache: new"), "{first}");
    let file = cache_file(dir.path());
    let bytes = std::fs::read(&file).unwrap();
    let payload = cache::decode(&bytes).expect("a valid envelope").to_vec();
    assert!(!payload.is_empty());
    let second = bench_with_cache(dir.path());
    assert!(
        second.contains(&format!("pipeline cache: loaded {} bytes", payload.len())),
        "{second}"
    );
    // a flipped byte in the driver's data: ignored, the run succeeds, the file is rebuilt
    let mut bad = bytes.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0xff;
    std::fs::write(&file, &bad).unwrap();
    let third = bench_with_cache(dir.path());
    assert!(third.contains("pipeline cache: ignored"), "{third}");
    assert!(cache::decode(&std::fs::read(&file).unwrap()).is_ok());
    // plain garbage too
    std::fs::write(&file, b"not a cache").unwrap();
    let fourth = bench_with_cache(dir.path());
    assert!(fourth.contains("pipeline cache: ignored"), "{fourth}");
    assert!(cache::decode(&std::fs::read(&file).unwrap()).is_ok());
}
