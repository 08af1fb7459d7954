//! Scoring batches of styles: one trait, two backends.
//!
//! An [`Engine`] takes a [`Problem`] (a learned model, an optional arm, a target and the
//! rollout setup, pre-tabulated in f32 as described in `ARCHITECTURE.md`) and a [`Batch`]
//! of styles (optionally with per-rollout goals and tau), integrates every rollout and
//! returns one [`Score`] per rollout. `cpu` is the multi-threaded SIMD-friendly f32
//! backend; `gpu` runs the same arithmetic in `shaders/rollout.wgsl`.
//!
//! `problem` holds the pre-tabulated inputs, `score` the per-rollout result, `workload`
//! the synthetic benchmark problems; the backends share no code but `problem`, `score` and the
//! arm's f32 chain ([`crate::arm::plan`]).

pub mod cpu;
pub mod execution;
pub mod gpu;
pub mod objective;
pub mod problem;
pub mod score;
mod tables;
pub mod workload;

pub use execution::{ExecScore, ExecTables, Executed, Judgement};
pub use objective::{BallSpec, Objective, ObstacleSpec, StrikeSpec};
pub use problem::{Batch, ChainF32, Problem, RolloutSetup, TauTables};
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

    /// [`Engine::score`] plus the execution measures of a problem made
    /// [`Problem::with_execution`] ([`execution`]): one [`Executed`] per rollout, in
    /// batch order, its score bit for bit the one [`Engine::score`] returns. An error
    /// when the problem observes no execution or the backend cannot observe it.
    fn score_executed(&mut self, _problem: &Problem, _batch: &Batch<'_>) -> Result<Vec<Executed>> {
        Err(crate::Error::invalid(
            "engine",
            "this backend does not observe execution measures",
        ))
    }

    /// Where the time of the last [`Engine::score`] call went.
    fn timing(&self) -> PhaseTiming {
        PhaseTiming::default()
    }

    /// How many rollouts this engine would like per [`Engine::score`] call for
    /// `problem` (the GPU: enough to keep its ring of chunks full); `None`: no
    /// preference, the caller's own size is fine.
    fn call_size(&self, _problem: &Problem) -> Option<usize> {
        None
    }

    /// The joint trajectories `y[k][d]` (`(steps + 1) * D` values, row-major) of the
    /// rollouts `which` of `batch`, integrated exactly as [`Engine::score`] does.
    fn trajectories(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        which: &[usize],
    ) -> Result<Vec<Vec<f32>>>;
}

/// Time split of one scoring call, seconds.
///
/// `setup`: device creation (first GPU engine of the process) and pipeline compilation
/// (first use of a problem shape); `upload`: writing inputs; `dispatch`: computing
/// (GPU: host time blocked on the queue; CPU: the whole parallel integration);
/// `readback`: copying scores out.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTiming {
    /// Device / pipeline creation, s.
    pub setup: f64,
    /// Input upload, s.
    pub upload: f64,
    /// Compute, s.
    pub dispatch: f64,
    /// Score read-back, s.
    pub readback: f64,
}

impl PhaseTiming {
    /// Sum of the four phases, s.
    pub fn total(&self) -> f64 {
        self.setup + self.upload + self.dispatch + self.readback
    }
}

/// Which engine to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BackendChoice {
    /// A hardware GPU adapter when one exists, else the CPU backend: a software adapter
    /// (`DeviceType::Cpu`: llvmpipe, SwiftShader, WARP) counts as none
    /// ([`gpu::device::hardware_probe`]).
    #[default]
    Auto,
    /// The GPU engine; an error when no adapter exists.
    Gpu,
    /// The CPU engine.
    Cpu,
}

/// Creates the engine for `choice`. Returns it and, for `Auto`, a note saying which
/// backend was picked and why (e.g. "backend auto: using the CPU backend, because only
/// software adapters (llvmpipe ...) ...").
pub fn select_backend(choice: BackendChoice) -> Result<(Box<dyn Engine>, Option<String>)> {
    match choice {
        BackendChoice::Cpu => Ok((Box::new(cpu::CpuEngine::new()), None)),
        BackendChoice::Gpu => Ok((Box::new(gpu::GpuEngine::new()?), None)),
        BackendChoice::Auto => match gpu::device::hardware_probe()
            .and_then(|_| gpu::GpuEngine::new().map_err(|e| e.to_string()))
        {
            Ok(g) => {
                let i = g.info();
                let note = format!(
                    "backend auto: using the GPU adapter {} [{}]",
                    i.adapter, i.device_type
                );
                Ok((Box::new(g), Some(note)))
            }
            Err(e) => Ok((
                Box::new(cpu::CpuEngine::new()),
                Some(format!("backend auto: using the CPU backend, because {e}")),
            )),
        },
    }
}
