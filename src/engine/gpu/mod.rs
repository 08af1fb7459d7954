//! The GPU engine: `shaders/rollout.wgsl` through headless wgpu, one invocation per rollout.
//!
//! # What one invocation does
//!
//! Rollout `i` reads its style `s` (J floats) and, optionally, its goal (D floats), then
//! runs the whole time loop `k = 0..=steps` in registers (ARCHITECTURE.md):
//!
//! ```text
//! fn_d = k_d (s_0 B[k][d][0] + ... + s_{J-1} B[k][d][J-1])        phase table read by all
//! e_d' = p00 e_d + p01 z_d + a0 f_d + a1 fn_d                     FOH step
//! z_d' = p10 e_d + p11 z_d + b0 f_d + b1 fn_d
//! y_d  = g_d + e_d'
//! elbow, tip = FK(y)   (z-form chain, cos/sin per joint)           ball, obstacle
//! score: min |tip - c|^2 (ball) | closest approach to the ball on its track, per segment,
//!        and the racket axis there (strike) | clip forearm to the footprint, lowest
//!        height (obstacle);
//!        min_d(y_d - lo_d, hi_d - y_d); divergence bit from sum_d |y_d|
//! ```
//!
//! and writes one [`Score`]. Full trajectories come back only through
//! [`GpuEngine::trajectories`] (`record = 1`, chosen rollouts only).
//!
//! [`GpuEngine::score_executed`] ([`execute`]) runs the same kernel specialised with the
//! override `EXEC = true`: it also observes the execution measures of
//! [`crate::engine::execution`] (`shaders/execute.wgsl`, the CPU lanes' f32 operations in
//! their order) and writes the score and the [`crate::engine::ExecScore`] per rollout.
//! The plain kernel (`EXEC = false`) compiles those calls away.
//!
//! The chain's structure (which rotations are signed permutations, which offsets lie on
//! one axis, [`crate::arm::chain_codes`]) is passed as override constants (`ROT_A`,
//! `ROT_B`, `TRANS`), so once the driver unrolls the joint loop the exact zeros and ones
//! fold away; a general chain takes the same code with code 0. The instruction count per
//! step and what it means for a large GPU are in BENCHMARKS.md ("Kernel cost per step").
//!
//! # Batches, chunks and tau
//!
//! A batch is cut into chunks (see [`chunk`]) that respect the adapter's limits. A ring
//! of [`GpuConfig::in_flight`] sets of chunk buffers (default 3) is reused, so memory is
//! bounded independently of the batch size ([`stream::ring`]): chunks are submitted
//! without waiting, and the host reads a chunk back (see [`stream`]: a non-blocking
//! poll first, a blocking wait on that one submission only when it is not done) only
//! when its slot is needed again or the call ends, so up to `in_flight` chunks are
//! queued on the GPU at once.
//! [`GpuEngine::call_size`] tells a caller how many rollouts to pass per call to keep
//! that ring full (the sweep uses it through [`Engine::call_size`]).
//! Per-rollout tau: rollouts are **grouped by tau** and each group uses
//! its own phase table and step coefficients ([`Problem::tau_groups`],
//! [`Problem::tables_for`]); per-rollout goals are a plain extra input.
//!
//! # Start-up
//!
//! The device (with the driver's pipeline cache, [`cache`]) is created once per process
//! ([`device::context`]); each pipeline once per problem shape ([`pipeline::pipeline`]);
//! [`GpuEngine::prepare`] does both, and allocates the ring, before the first call. The
//! shader module is built without runtime checks by default; [`pipeline`] says why that
//! is safe, and [`GpuConfig::checks`] switches them back on.
//!
//! # Timing
//!
//! [`PhaseTiming`]: `setup` = device (first engine of the process) + pipeline compilation
//! (first use of a problem shape), `upload` = host time writing buffers, encoding and
//! submitting, `dispatch` = host time blocked waiting for the GPU, `readback` = copying
//! mapped scores out. `dispatch` of one chunk overlaps the upload of the next ones.
//! [`GpuEngine::stream_stats`] counts the chunks, how many were in flight at most and
//! how many read-backs had to block.

pub mod cache;
pub mod chunk;
pub mod device;
pub mod execute;
pub mod pipeline;
pub mod stream;

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::time::{Duration, Instant};

use self::chunk::{ChunkConfig, ChunkLimits};
use self::device::GpuContext;
use self::pipeline::{Params, PipelineKey, RolloutPipeline, ShaderChecks};
pub use self::stream::ring::StreamStats;
use self::stream::ring::{Dest, Ring};
use self::stream::Stream;
use super::{BackendInfo, Batch, Engine, Executed, PhaseTiming, Problem, Score};
use crate::engine::TauTables;
use crate::Result;

/// Settings of the GPU engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuConfig {
    /// Chunking knobs (tests force tiny chunks through `max_chunk_rollouts`).
    pub chunk: ChunkConfig,
    /// Chunks in flight at most (the ring of chunk buffers; clamped to
    /// `2..=`[`MAX_IN_FLIGHT`]; default 3).
    pub in_flight: usize,
    /// Runtime checks of the shader module (default: none, see [`pipeline`]);
    /// `SDMP_GPU_SHADER_CHECKS=checked` in the environment forces them on.
    pub checks: ShaderChecks,
}

/// Largest [`GpuConfig::in_flight`].
pub const MAX_IN_FLIGHT: usize = 8;

impl Default for GpuConfig {
    fn default() -> Self {
        GpuConfig {
            chunk: ChunkConfig::default(),
            in_flight: 3,
            checks: ShaderChecks::default(),
        }
    }
}

/// The GPU backend (see the module docs).
pub struct GpuEngine {
    ctx: Arc<GpuContext>,
    config: GpuConfig,
    stream: Stream,
    ring: Ring,
    timing: PhaseTiming,
    setup_pending: Duration,
}

impl std::fmt::Debug for GpuEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuEngine")
            .field("adapter", &self.ctx.info.name)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

fn sec(d: Duration) -> f64 {
    d.as_secs_f64()
}

impl GpuEngine {
    /// An engine on the process-wide GPU context (created on first call; an
    /// [`crate::Error::Gpu`] when no adapter exists).
    pub fn new() -> Result<GpuEngine> {
        GpuEngine::with_config(GpuConfig::default())
    }

    /// An engine with explicit settings.
    pub fn with_config(mut config: GpuConfig) -> Result<GpuEngine> {
        config.in_flight = config.in_flight.clamp(2, MAX_IN_FLIGHT);
        config.checks = config.checks.or_env();
        let t0 = Instant::now();
        let ctx = device::context()?;
        // the first engine of the process reports the device creation as its setup
        static FIRST: std::sync::Once = std::sync::Once::new();
        let mut setup = Duration::ZERO;
        FIRST.call_once(|| setup = ctx.setup_time.max(t0.elapsed()));
        Ok(GpuEngine {
            stream: Stream::new(ctx.clone()),
            ring: Ring::new(config.in_flight),
            ctx,
            config,
            timing: PhaseTiming::default(),
            setup_pending: setup,
        })
    }

    /// The shared context (adapter info, limits).
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Rollouts per chunk this engine would use for `problem`.
    pub fn chunk_capacity(&self, problem: &Problem) -> Result<usize> {
        chunk::chunk_capacity(
            ChunkLimits::from(&self.ctx.limits),
            problem.dofs(),
            problem.n_styles(),
            problem.steps(),
            self.config.chunk,
        )
    }

    /// The settings in force (after clamping and the environment override).
    pub fn config(&self) -> GpuConfig {
        self.config
    }

    /// The chunk stream of the last [`Engine::score`] call.
    pub fn stream_stats(&self) -> StreamStats {
        self.ring.stats()
    }

    /// Rollouts per call a caller should pass for `problem` ([`chunk::call_size`]: the
    /// ring of [`GpuConfig::in_flight`] chunks full, host memory bounded).
    pub fn call_size(&self, problem: &Problem) -> Result<usize> {
        let cap = self.chunk_capacity(problem)?;
        Ok(chunk::call_size(
            problem.n_styles(),
            cap,
            self.config.in_flight,
        ))
    }

    /// Compiles the pipeline of `problem` (once per process and shape) and allocates the
    /// ring of chunk buffers, so the first [`Engine::score`] call pays neither; returns
    /// the time spent (also reported as the next call's `setup`).
    pub fn prepare(&mut self, problem: &Problem) -> Result<Duration> {
        let t0 = Instant::now();
        let (_, compile) = pipeline::pipeline(&self.ctx, self.key(problem))?;
        let cap = self.chunk_capacity(problem)?;
        let cap = cap.min(self.call_size(problem)?);
        self.ring
            .ensure(&self.stream, cap, problem.n_styles(), problem.dofs());
        let spent = t0.elapsed().max(compile);
        self.setup_pending += spent;
        Ok(spent)
    }

    fn key(&self, problem: &Problem) -> PipelineKey {
        PipelineKey::of(problem, self.config.checks)
    }

    fn pipeline_for(&mut self, problem: &Problem) -> Result<Arc<RolloutPipeline>> {
        let (p, t) = pipeline::pipeline(&self.ctx, self.key(problem))?;
        self.timing.setup += sec(t);
        Ok(p)
    }

    /// Scores one tau group: all rollouts (`indices == None`) or the listed ones.
    #[allow(clippy::too_many_arguments)]
    fn run_group(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        pipe: &Arc<RolloutPipeline>,
        tables: &TauTables,
        indices: Option<&[u32]>,
        cap: usize,
        out: &mut [Score],
    ) -> Result<()> {
        let (j, d) = (problem.n_styles(), problem.dofs());
        let mut params = Params::new(problem, tables, batch.goals.is_some());
        let total = indices.map_or(out.len(), |i| i.len());
        let mut gs: Vec<f32> = Vec::new();
        let mut gg: Vec<f32> = Vec::new();
        for start in (0..total).step_by(cap) {
            let n = cap.min(total - start);
            let si = self.ring.free_slot(&self.stream, out, &mut self.timing)?;
            let t0 = Instant::now();
            let (styles, goals, dest) =
                chunk_of(batch, indices, start, n, (j, d), &mut gs, &mut gg);
            params.n = n as u32;
            params.record = 0;
            self.ring
                .submit(&self.stream, si, pipe, &params, styles, goals, dest)?;
            self.timing.upload += sec(t0.elapsed());
        }
        Ok(())
    }

    /// The joint trajectories `y[k][d]` (`(steps + 1) * D` values each) of the rollouts
    /// `which` of `batch`, integrated by the same shader with recording on.
    pub fn trajectories(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        which: &[usize],
    ) -> Result<Vec<Vec<f32>>> {
        self.ring.discard_pending(&self.stream);
        problem.check_trajectories(batch, which)?;
        let (j, d, steps) = (problem.n_styles(), problem.dofs(), problem.steps());
        let pipe = self.pipeline_for(problem)?;
        let cap = chunk::trajectory_capacity(ChunkLimits::from(&self.ctx.limits), d, steps)?;
        let per = (steps + 1) * d;
        let gather = |src: &[f32], width: usize, ws: &[usize]| -> Vec<f32> {
            ws.iter()
                .flat_map(|&w| src[w * width..(w + 1) * width].iter().copied())
                .collect()
        };
        let mut out = Vec::with_capacity(which.len());
        for group in which.chunks(cap) {
            // each rollout in its own tau group would be wasteful; group within this chunk
            let mut by_tau: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
            for &w in group {
                let tau = batch.taus.map_or(problem.setup().tau as f32, |t| t[w]);
                by_tau.entry(tau.to_bits()).or_default().push(w);
            }
            let mut got: HashMap<usize, Vec<f32>> = HashMap::new();
            for (bits, ws) in by_tau {
                let tables = problem.tables_for(f32::from_bits(bits))?;
                self.stream.upload_phase(&tables.phase, &tables.x);
                self.stream.upload_ball(problem.ball_table());
                self.ring.ensure(&self.stream, ws.len().max(1), j, d);
                let mut params = Params::new(problem, &tables, batch.goals.is_some());
                params.n = ws.len() as u32;
                params.record = 1;
                let styles = gather(batch.styles, j, &ws);
                let goals = batch.goals.map(|g| gather(g, d, &ws));
                let bytes = (ws.len() * per * 4) as u64;
                use wgpu::BufferUsages as U;
                let traj = self.stream.buffer("traj", bytes, U::STORAGE | U::COPY_SRC);
                let rb = self
                    .stream
                    .buffer("traj readback", bytes, U::MAP_READ | U::COPY_DST);
                let inputs = self.ring.first_inputs();
                let bg = self.stream.bind(&pipe, inputs, &traj, true)?;
                let f = self.stream.dispatch(
                    &pipe,
                    &bg,
                    inputs,
                    &params,
                    &styles,
                    goals.as_deref(),
                    &traj,
                    &rb,
                    bytes,
                )?;
                self.stream.collect(f, |b| {
                    let all: &[f32] = bytemuck::cast_slice(b);
                    for (r, &w) in ws.iter().enumerate() {
                        got.insert(w, all[r * per..(r + 1) * per].to_vec());
                    }
                })?;
            }
            for &w in group {
                out.push(got.get(&w).cloned().unwrap_or_default());
            }
        }
        Ok(out)
    }
}

/// The styles, goals and destination of the chunk `start..start + n` of a tau group: all
/// rollouts of `batch` (`indices == None`, slices of it) or the listed ones (gathered
/// into `gs`, `gg`).
fn chunk_of<'a>(
    batch: &'a Batch<'_>,
    indices: Option<&[u32]>,
    start: usize,
    n: usize,
    (j, d): (usize, usize),
    gs: &'a mut Vec<f32>,
    gg: &'a mut Vec<f32>,
) -> (&'a [f32], Option<&'a [f32]>, Dest) {
    match indices {
        None => (
            &batch.styles[start * j..(start + n) * j],
            batch.goals.map(|g| &g[start * d..(start + n) * d]),
            Dest::Range(start),
        ),
        Some(idx) => {
            let idx = &idx[start..start + n];
            gs.clear();
            gg.clear();
            for &i in idx {
                let i = i as usize;
                gs.extend_from_slice(&batch.styles[i * j..(i + 1) * j]);
                if let Some(g) = batch.goals {
                    gg.extend_from_slice(&g[i * d..(i + 1) * d]);
                }
            }
            (
                &gs[..],
                batch.goals.map(|_| &gg[..]),
                Dest::Indices(idx.to_vec()),
            )
        }
    }
}

impl Engine for GpuEngine {
    fn info(&self) -> BackendInfo {
        let i = &self.ctx.info;
        BackendInfo {
            backend: "gpu".into(),
            adapter: format!("{} ({:?})", i.name, i.backend),
            device_type: format!("{:?}", i.device_type),
        }
    }

    fn score(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Score>> {
        self.timing = PhaseTiming {
            setup: sec(std::mem::take(&mut self.setup_pending)),
            ..Default::default()
        };
        self.ring.discard_pending(&self.stream);
        self.ring.reset_stats();
        let n = problem.check_batch(batch)?;
        let mut out = vec![bytemuck::Zeroable::zeroed(); n];
        if n == 0 {
            return Ok(out);
        }
        let pipe = self.pipeline_for(problem)?;
        let cap = self.chunk_capacity(problem)?.min(n);
        self.ring
            .ensure(&self.stream, cap, problem.n_styles(), problem.dofs());
        let cap = self.ring.cap().min(cap.max(1));
        let t0 = Instant::now();
        self.stream.upload_ball(problem.ball_table());
        self.timing.upload += sec(t0.elapsed());
        match problem.tau_groups(batch) {
            None => {
                let t0 = Instant::now();
                self.stream
                    .upload_phase(&problem.tables().phase, &problem.tables().x);
                self.timing.upload += sec(t0.elapsed());
                self.run_group(problem, batch, &pipe, problem.tables(), None, cap, &mut out)?;
            }
            Some(groups) => {
                for (tau, idx) in groups {
                    let t0 = Instant::now();
                    let tables = problem.tables_for(tau)?;
                    self.stream.upload_phase(&tables.phase, &tables.x);
                    self.timing.upload += sec(t0.elapsed());
                    // the next group's table may overwrite the phase buffer while this
                    // group's chunks are in flight: queue writes are ordered after the
                    // submissions before them, so those chunks still read their table
                    self.run_group(problem, batch, &pipe, &tables, Some(&idx), cap, &mut out)?;
                }
            }
        }
        self.ring.drain(&self.stream, &mut out, &mut self.timing)?;
        Ok(out)
    }

    fn call_size(&self, problem: &Problem) -> Option<usize> {
        GpuEngine::call_size(self, problem).ok()
    }

    fn score_executed(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Executed>> {
        GpuEngine::score_executed(self, problem, batch)
    }

    fn timing(&self) -> PhaseTiming {
        self.timing
    }

    fn trajectories(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        which: &[usize],
    ) -> Result<Vec<Vec<f32>>> {
        GpuEngine::trajectories(self, problem, batch, which)
    }
}
