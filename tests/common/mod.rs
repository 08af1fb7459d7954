//! Helpers shared by the integration tests (each test file that needs them says `mod common;`).

#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

use sdmp::engine::gpu::{GpuConfig, GpuEngine};

/// The `sdmp-sweep` binary built for this test run.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
}

/// The repository root (for `examples/...`).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The one rule for GPU tests: a GPU engine when an adapter works (lavapipe counts).
/// With `CI=true` a missing adapter **fails** the test; elsewhere it prints a notice and
/// the caller skips its GPU part.
pub fn gpu_engine(config: GpuConfig) -> Option<GpuEngine> {
    match GpuEngine::with_config(config) {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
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
