//! Scoring batches of styles: one trait, two backends.
//!
//! An [`Engine`] takes a [`Problem`] (a learned model, an optional arm, a target and the
//! rollout setup, pre-tabulated in f32 as described in `ARCHITECTURE.md`) and a [`Batch`]
//! of styles (optionally with per-rollout goals and tau), integrates every rollout and
//! returns one [`Score`] per rollout. `cpu` is the multi-threaded SIMD-friendly f32
//! backend; `gpu` runs the same arithmetic in `shaders/rollout.wgsl`.
//!
//! (Interface sketch; the engine owner fills in `problem`, `score`, `cpu`, `gpu`.)

pub mod cpu;
pub mod gpu;
pub mod problem;
pub mod score;

pub use problem::{Batch, Problem, RolloutSetup};
pub use score::Score;

use crate::Result;

/// Which backend produced a result, and on what hardware.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BackendInfo {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// The adapter's name (GPU) or the CPU model and thread count.
    pub adapter: String,
    /// wgpu's device type (`DiscreteGpu`, `Cpu` for lavapipe, ...) or `"Cpu"` for the CPU backend.
    pub device_type: String,
}

/// Something that scores batches of styles.
pub trait Engine {
    /// The backend and adapter this engine runs on.
    fn info(&self) -> BackendInfo;

    /// Integrates every rollout of `batch` under `problem` and scores it against the
    /// problem's target. Returns one [`Score`] per rollout, in batch order.
    fn score(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Score>>;
}
