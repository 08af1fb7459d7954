//! Helpers shared by the integration tests (each test module that needs them says `use crate::common;`).

#![allow(dead_code)]

pub mod leg3;
pub mod loo_ball;

use std::path::Path;
use std::process::Command;

use sdmp::engine::gpu::{GpuConfig, GpuEngine};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec};

/// The `sdmp-sweep` binary built for this test run.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
}

/// The repository root (for `examples/...`).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The GPU engine of a test marked `#[ignore = "needs a Vulkan adapter"]`. Such a test
/// runs only when asked for (`-- --include-ignored`, as in CI), and then a missing
/// adapter **fails** it: a test that cannot run never counts as passed.
pub fn require_gpu(config: GpuConfig) -> GpuEngine {
    GpuEngine::with_config(config).unwrap_or_else(|e| {
        panic!("this test needs a Vulkan adapter (lavapipe counts) and none works: {e}")
    })
}

/// Whether the tests run under `CI=true` (where a test that cannot run must fail).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// A prerequisite of an `#[ignore = "needs ..."]` test is missing (`why` says which):
/// with `CI=true` this **fails** the test; elsewhere it prints `SKIPPED: <why>` to stderr
/// and the caller returns, so an explicit `--include-ignored` run outside CI shows the
/// skip instead of a silent pass.
pub fn skip_or_fail(why: &str) {
    if in_ci() {
        panic!("CI=true but this test cannot run: {why}");
    }
    // Straight to the process's stderr, not `eprintln!`: the test harness captures the
    // macros' output of a passing test, and a skip must show without `--nocapture`.
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "SKIPPED: {why}");
}

/// For a test with a CPU and a GPU branch (both asserting): a GPU engine when an adapter
/// works (lavapipe counts). With `CI=true` a missing adapter **fails** the test; elsewhere
/// it prints a notice and the caller takes its CPU-only branch.
pub fn gpu_engine(config: GpuConfig) -> Option<GpuEngine> {
    match GpuEngine::with_config(config) {
        Ok(g) => Some(g),
        Err(e) => {
            if in_ci() {
                panic!("CI=true but no usable GPU adapter: {e}");
            }
            eprintln!("notice: no GPU adapter ({e}); GPU part of this test skipped");
            None
        }
    }
}

/// [`gpu_engine`] with the default configuration, as a yes/no.
pub fn gpu_present() -> bool {
    gpu_engine(GpuConfig::default()).is_some()
}

/// The integrator (exact FOH) error on demonstration `k` of `model`: at the default dt
/// (the demo's own sample interval) every DoF's positions stay within 1e-3 of that DoF's
/// range of a 16x finer f64 solution. Returns the worst error relative to the range.
pub fn assert_integrator_error_at_default_dt(model: &Model, k: usize, label: &str) -> f64 {
    let sp = RolloutSpec::for_demo(model, k).unwrap();
    let coarse = rollout(model, &sp).unwrap();
    let mut fine = sp.clone();
    fine.dt = sp.dt / 16.0;
    let fine = rollout(model, &fine).unwrap();
    let mut worst = 0.0f64;
    for d in 0..model.dofs() {
        let (yc, yf) = (coarse.dof(d), fine.dof(d));
        let (lo, hi) = yf
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let err = yc
            .iter()
            .enumerate()
            .map(|(i, v)| (v - yf[16 * i]).abs())
            .fold(0.0, f64::max);
        assert!(
            err <= 1e-3 * (hi - lo),
            "{label} demo {k} dof {d}: err {err}, range {}",
            hi - lo
        );
        worst = worst.max(err / (hi - lo));
    }
    worst
}
