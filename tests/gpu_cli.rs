//! `sdmp-sweep bench` end to end: `--validate --json` on both backends (small batch),
//! a clear error for `--backend gpu` when no adapter matches, and `all` falling back to
//! the CPU with a notice. `select_backend` picks what it says.

use sdmp::engine::{select_backend, BackendChoice};

mod common;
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
    assert_eq!(recs.len(), 3 * backends, "{stdout}");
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
            assert!(r["timing"][k].as_f64().unwrap() >= 0.0);
        }
    }
}

#[test]
fn gpu_backend_without_a_matching_adapter_is_a_clear_error() {
    let out = bin()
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
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("WGPU_ADAPTER_NAME=no-such-adapter-xyz matches no adapter"),
        "{err}"
    );
    // `all` goes on with the CPU and says why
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

#[test]
fn select_backend_reports_its_choice() {
    let (cpu, note) = select_backend(BackendChoice::Cpu).unwrap();
    assert_eq!(cpu.info().backend, "cpu");
    assert!(note.is_none());
    let (auto, note) = select_backend(BackendChoice::Auto).unwrap();
    let note = note.unwrap();
    if gpu_present() {
        assert_eq!(auto.info().backend, "gpu");
        assert!(note.contains("using the GPU adapter"), "{note}");
        assert_eq!(
            select_backend(BackendChoice::Gpu).unwrap().0.info().backend,
            "gpu"
        );
    } else {
        assert_eq!(auto.info().backend, "cpu");
        assert!(note.contains("using the CPU backend"), "{note}");
        assert!(select_backend(BackendChoice::Gpu).is_err());
    }
}
