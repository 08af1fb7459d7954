//! `--backend` on `eval` and `rollout`: the engine's score next to the f64 measures, the
//! GPU engine's f32 positions vs the f64 reference, and keyframes being f64-only.

use std::path::{Path, PathBuf};

use crate::common;
use common::{bin, root};

/// Learns the swing demonstrations into `dir/m.json`.
fn learn(dir: &Path) -> PathBuf {
    let model = dir.join("m.json");
    let out = bin()
        .arg("learn")
        .arg("--demos")
        .arg(root().join("examples/demos/swing"))
        .arg("--out")
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "learn failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    model
}

/// The position columns (`t` excluded, `_dot` and FK columns excluded) of a rollout CSV.
fn positions(csv: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let d = header.iter().filter(|h| h.ends_with("_dot")).count();
    assert!(d > 0, "no velocity columns in {header:?}");
    lines
        .map(|l| {
            l.split(',')
                .skip(1)
                .take(d)
                .map(|v| v.parse::<f64>().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn eval_cpu_engine_score_matches_the_f64_miss_distance() {
    let dir = tempfile::tempdir().unwrap();
    let model = learn(dir.path());
    let out = bin()
        .arg("eval")
        .arg("--target")
        .arg(root().join("examples/ball.json"))
        .arg("--model")
        .arg(&model)
        .args(["--demo", "2", "--backend", "cpu", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["backend"], "cpu", "{v}");
    assert!(
        v["adapter"].is_string() && v["device_type"].is_string(),
        "{v}"
    );
    let f64_miss = v["targets"][0]["value"].as_f64().unwrap();
    let e = &v["engine_score"][0];
    assert_eq!(e["kind"], "ball", "{v}");
    assert_eq!(e["diverged"], false, "{v}");
    let miss = e["measure"].as_f64().unwrap();
    assert!(
        (miss - f64_miss).abs() <= 1e-4,
        "engine miss {miss} vs f64 {f64_miss}: {v}"
    );
    assert!(
        (e["limit_margin"].as_f64().unwrap() - v["limit_margin"].as_f64().unwrap()).abs() <= 1e-4,
        "{v}"
    );

    // The text output names the engine too.
    let out = bin()
        .arg("eval")
        .arg("--target")
        .arg(root().join("examples/ball.json"))
        .arg("--model")
        .arg(&model)
        .args(["--demo", "2", "--backend", "cpu"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("engine cpu"), "{text}");
}

#[test]
#[ignore = "needs a Vulkan adapter"]
fn rollout_gpu_positions_agree_with_the_f64_reference() {
    common::require_gpu(sdmp::engine::gpu::GpuConfig::default());
    let dir = tempfile::tempdir().unwrap();
    let model = learn(dir.path());
    let run = |extra: &[&str], csv: &Path| {
        let out = bin()
            .arg("rollout")
            .arg("--model")
            .arg(&model)
            .args(["--style", "0.1,-0.05,0.02"])
            .args(extra)
            .arg("--out")
            .arg(csv)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let (a, b) = (dir.path().join("f64.csv"), dir.path().join("gpu.csv"));
    run(&[], &a);
    let err = run(&["--backend", "gpu"], &b);
    assert!(err.contains("gpu engine"), "{err}");
    let (pa, pb) = (positions(&a), positions(&b));
    assert_eq!(pa.len(), pb.len());
    let mut worst = 0.0f64;
    for (ra, rb) in pa.iter().zip(&pb) {
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(rb) {
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst <= 1e-4, "gpu vs f64 positions differ by {worst}");
}

#[test]
fn rollout_keyframes_with_a_gpu_backend_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let model = learn(dir.path());
    let out = bin()
        .arg("rollout")
        .arg("--model")
        .arg(&model)
        .args([
            "--keyframe",
            "0:0,0,0",
            "--keyframe",
            "0.5:0.1,0,0",
            "--backend",
            "gpu",
        ])
        .arg("--out")
        .arg(dir.path().join("k.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--keyframe") && err.contains("cpu"), "{err}");
    assert!(!dir.path().join("k.csv").exists());
}
