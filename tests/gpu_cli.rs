//! `sdmp-sweep bench` end to end: `--validate --json` on both backends (small batch),
//! a clear error for `--backend gpu` when no adapter matches, and `all` falling back to
//! the CPU with a notice. `select_backend` picks what it says.

use sdmp::engine::{select_backend, BackendChoice};

use crate::common;
use common::{bin, gpu_present};

#[test]
fn bench_validate_writes_json_with_every_backend_and_workload() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = bin()
        .args([
            "bench",
            "--rollouts",
            "256",
            "--steps",
            "200",
            "--repeat",
            "1",
            "--validate",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "bench failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let recs = v.as_array().unwrap();
    let backends = if gpu_present() { 2 } else { 1 };
    // every workload on every backend, and W1 once more on the CPU's affine path
    assert_eq!(recs.len(), 3 * backends + 1, "{stdout}");
    assert!(recs.iter().any(|r| r["workload"] == "joint"
        && r["adapter"]
            .as_str()
            .unwrap()
            .contains("affine final state")));
    for r in recs {
        assert!(r["rollout_steps_per_s"].as_f64().unwrap() > 0.0);
        let val = &r["validation"];
        assert_eq!(val["vs_cpu_f32_flag_mismatches"], 0);
        assert_eq!(val["same_best_style"], true);
        assert!(
            val["vs_cpu_f32_outside_tolerance"].as_u64().unwrap() == 0,
            "{r}"
        );
        assert!(val["vs_f64_max_abs"].as_f64().unwrap() <= 1e-4, "{r}");
        for k in ["setup", "upload", "dispatch", "readback"] {
            assert!(r["timing"][k].is_number(), "timing.{k}: {r}");
        }
    }
}

/// `bench --backend gpu` with `WGPU_ADAPTER_NAME` set to no adapter.
fn bench_gpu_no_such_adapter() -> std::process::Output {
    bin()
        .args([
            "bench",
            "--backend",
            "gpu",
            "--rollouts",
            "64",
            "--steps",
            "10",
        ])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-xyz")
        .output()
        .unwrap()
}

/// Without a usable adapter, on any machine: `--backend gpu` is a clear error (exit 1),
/// `--backend all` goes on with the CPU and says why.
#[test]
fn gpu_backend_without_a_usable_adapter_is_a_clear_error() {
    let out = bench_gpu_no_such_adapter();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    // with a Vulkan loader and driver the name matches nothing; with none there is no adapter
    assert!(
        err.contains("WGPU_ADAPTER_NAME=no-such-adapter-xyz matches no adapter")
            || err.contains("no GPU adapter found"),
        "{err}"
    );
    let out = bin()
        .args([
            "bench",
            "--backend",
            "all",
            "--workload",
            "joint",
            "--rollouts",
            "64",
            "--steps",
            "10",
            "--repeat",
            "1",
        ])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-xyz")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("notice: GPU backend skipped"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("cpu joint"));
}

/// Where adapters exist, a name that matches none of them says so and lists them.
#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_backend_with_an_unmatched_adapter_name_lists_the_adapters() {
    common::require_gpu(sdmp::engine::gpu::GpuConfig::default());
    let out = bench_gpu_no_such_adapter();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("WGPU_ADAPTER_NAME=no-such-adapter-xyz matches no adapter; found: "),
        "{err}"
    );
}

#[test]
fn select_backend_reports_its_choice() {
    let (cpu, note) = select_backend(BackendChoice::Cpu).unwrap();
    assert_eq!(cpu.info().backend, "cpu");
    assert!(note.is_none());
    let (auto, note) = select_backend(BackendChoice::Auto).unwrap();
    let note = note.unwrap();
    let hardware = sdmp::engine::gpu::device::hardware_probe().is_ok();
    if gpu_present() {
        // `gpu` takes any adapter, lavapipe included; `auto` only a hardware one.
        assert_eq!(
            select_backend(BackendChoice::Gpu).unwrap().0.info().backend,
            "gpu"
        );
    }
    if hardware {
        assert_eq!(auto.info().backend, "gpu");
        assert!(note.contains("using the GPU adapter"), "{note}");
    } else {
        assert_eq!(auto.info().backend, "cpu");
        assert!(note.contains("using the CPU backend, because"), "{note}");
        if !gpu_present() {
            assert!(select_backend(BackendChoice::Gpu).is_err());
        }
    }
}
