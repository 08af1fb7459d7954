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
//! score: min |tip - c|^2 (ball) | clip forearm to the footprint, lowest height (obstacle);
//!        min_d(y_d - lo_d, hi_d - y_d); divergence bit from sum_d |y_d|
//! ```
//!
//! and writes one 16-byte [`Score`]. Full trajectories come back only through
//! [`GpuEngine::trajectories`] (`record = 1`, chosen rollouts only).
//!
//! # Cost per step (the `ball` workload: D = J = 4, the built-in 4-joint arm)
//!
//! Per rollout and step, in FP32 instructions (an FMA counts once, 2 flops):
//!
//! | part | general chain | built-in arm (structure folded) |
//! |---|---|---|
//! | forcing term, D x (J mul-add + 1 mul) | 20 | 20 |
//! | FOH step, D x (4 mul-add) + `y = g + e` | 20 | 20 |
//! | limits, D x (2 sub + 2 min) | 16 | 16 |
//! | divergence check (D abs-add, bit test) | 6 | 6 |
//! | FK `p += R F.p` (joints 1..n-1, tip) | 4 x 9 = 36 | 2 x 3 = 6 (one-axis or zero offsets) |
//! | FK `R F.R` (joints 1..n-1) | 3 x 27 = 81 | 0 (signed permutations: register moves, negations fold) |
//! | FK `R Rz(q)` (joints 0..n-1) | 4 x 12 = 48 | 12 + 3 x 12 = 48 |
//! | sin + cos | 8 SFU | 8 SFU |
//! | ball: 3 sub + 3 mul-add, compare, 2 select | 9 | 9 |
//! | **total** | **~236 + 8 SFU** | **~125 + 8 SFU** |
//!
//! plus 16 phase-table loads (the same address in every lane: broadcast from L1).
//! The chain's structure (which rotations are signed permutations, which offsets lie
//! on one axis) is passed as override constants (`ROT_A`, `ROT_B`, `TRANS`), so once
//! the driver unrolls the joint loop the exact zeros and ones fold away; the general
//! path is the same code with code 0.
//!
//! An H100 SXM issues 132 SMs x 128 FP32 lanes x 1.98 GHz = 3.3e13 FP32
//! instructions/s (SFU: 132 x 16 x 1.98 GHz = 4.2e12/s, i.e. 5e11 steps/s for 8, not
//! binding), so this kernel's issue bound is ~2.6e11 rollout-steps/s on the built-in
//! arm (~1.4e11 for a general chain): the 1e11 target needs ~40 % (general: ~75 %)
//! issue efficiency. The kernel is compute-bound: 16 bytes are written per rollout and
//! per 1000 steps. `obstacle` adds the Liang-Barsky clip (4 divisions, ~30
//! instructions); `joint` without an arm is the first two rows (~40 per step).
//! Not measured on such a GPU here: no GPU was available to this session (lavapipe
//! only, where the numbers say nothing about a real GPU).
//!
//! # Batches, chunks and tau
//!
//! A batch is cut into chunks (see [`chunk`]) that respect the adapter's limits; two sets
//! of chunk buffers are reused (double buffering), so memory is bounded independently of
//! the batch size. Per-rollout tau: rollouts are **grouped by tau** and each group uses
//! its own phase table and step coefficients ([`Problem::tau_groups`],
//! [`Problem::tables_for`]); per-rollout goals are a plain extra input.
//!
//! # Timing
//!
//! [`PhaseTiming`]: `setup` = device (first engine of the process) + pipeline compilation
//! (first use of a problem shape), `upload` = host time writing buffers, encoding and
//! submitting, `dispatch` = host time blocked waiting for the GPU, `readback` = copying
//! mapped scores out. With double buffering, `dispatch` of one chunk overlaps the upload
//! of the next.

pub mod chunk;
pub mod device;
pub mod pipeline;

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use self::chunk::{ChunkConfig, ChunkLimits};
use self::device::GpuContext;
use self::pipeline::{Params, PipelineKey, RolloutPipeline, WORKGROUP};
use super::{BackendInfo, Batch, Engine, PhaseTiming, Problem, Score};
use crate::{Error, Result};

/// Settings of the GPU engine.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GpuConfig {
    /// Chunking knobs (tests force tiny chunks through `max_chunk_rollouts`).
    pub chunk: ChunkConfig,
}

struct Slot {
    cap: usize,
    params: wgpu::Buffer,
    styles: wgpu::Buffer,
    goals: wgpu::Buffer,
    scores: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// 0 idle, 1 mapping requested, 2 mapped, 3 map failed
    state: Arc<AtomicU8>,
    pending: Option<Pending>,
}

struct Pending {
    submission: wgpu::SubmissionIndex,
    n: usize,
    /// where the chunk's scores go in the output: contiguous start, or indices
    dest: Dest,
}

enum Dest {
    Range(usize),
    Indices(Vec<u32>),
}

/// The GPU backend (see the module docs).
pub struct GpuEngine {
    ctx: Arc<GpuContext>,
    config: GpuConfig,
    slots: Vec<Slot>,
    slot_shape: (usize, usize),
    phase: Option<(wgpu::Buffer, u64)>,
    dummy: wgpu::Buffer,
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
    /// [`Error::Gpu`] when no adapter exists).
    pub fn new() -> Result<GpuEngine> {
        GpuEngine::with_config(GpuConfig::default())
    }

    /// An engine with explicit settings.
    pub fn with_config(config: GpuConfig) -> Result<GpuEngine> {
        let t0 = Instant::now();
        let ctx = device::context()?;
        // the first engine of the process reports the device creation as its setup
        static FIRST: std::sync::Once = std::sync::Once::new();
        let mut setup = Duration::ZERO;
        FIRST.call_once(|| setup = ctx.setup_time.max(t0.elapsed()));
        let dummy = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("dummy"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        Ok(GpuEngine {
            ctx,
            config,
            slots: Vec::new(),
            slot_shape: (0, 0),
            phase: None,
            dummy,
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

    fn buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        })
    }

    fn ensure_slots(&mut self, cap: usize, j: usize, d: usize) {
        if self.slots.len() == 2
            && self.slots[0].cap >= cap
            && self.slot_shape.0 >= j
            && self.slot_shape.1 >= d
        {
            return;
        }
        use wgpu::BufferUsages as U;
        let (j, d) = (j.max(self.slot_shape.0), d.max(self.slot_shape.1));
        self.slots = (0..2)
            .map(|_| Slot {
                cap,
                params: self.buffer(
                    "params",
                    std::mem::size_of::<Params>() as u64,
                    U::UNIFORM | U::COPY_DST,
                ),
                styles: self.buffer("styles", (cap * j * 4) as u64, U::STORAGE | U::COPY_DST),
                goals: self.buffer("goals", (cap * d * 4) as u64, U::STORAGE | U::COPY_DST),
                scores: self.buffer("scores", (cap * 16) as u64, U::STORAGE | U::COPY_SRC),
                readback: self.buffer("readback", (cap * 16) as u64, U::MAP_READ | U::COPY_DST),
                state: Arc::new(AtomicU8::new(0)),
                pending: None,
            })
            .collect();
        self.slot_shape = (j, d);
    }

    fn upload_phase(&mut self, phase: &[f32]) {
        let bytes = (phase.len() * 4) as u64;
        if self.phase.as_ref().is_none_or(|(_, cap)| *cap < bytes) {
            let b = self.buffer(
                "phase",
                bytes,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            self.phase = Some((b, bytes));
        }
        let (b, _) = self.phase.as_ref().expect("phase buffer");
        self.ctx
            .queue
            .write_buffer(b, 0, bytemuck::cast_slice(phase));
    }

    fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding,
            resource: buffer.as_entire_binding(),
        }
    }

    fn bind_group(
        &self,
        pipe: &RolloutPipeline,
        slot: &Slot,
        scores: &wgpu::Buffer,
        traj: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        let (phase, _) = self.phase.as_ref().expect("phase buffer uploaded");
        self.ctx
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rollout"),
                layout: &pipe.layout,
                entries: &[
                    Self::entry(0, &slot.params),
                    Self::entry(1, phase),
                    Self::entry(2, &slot.styles),
                    Self::entry(3, &slot.goals),
                    Self::entry(4, scores),
                    Self::entry(5, traj),
                ],
            })
    }

    /// Drops chunks left in flight by a call that failed half-way (their scores belong
    /// to that call's output, which no longer exists).
    fn discard_pending(&mut self) {
        for slot in &mut self.slots {
            if let Some(p) = slot.pending.take() {
                let _ = self.ctx.device.poll(wgpu::PollType::Wait {
                    submission_index: Some(p.submission),
                    timeout: None,
                });
                if slot.state.load(Ordering::Acquire) == 2 {
                    slot.readback.unmap();
                }
                slot.state.store(0, Ordering::Release);
            }
        }
    }

    /// Waits for slot `si`'s chunk and writes its scores into `out`.
    fn finish(&mut self, si: usize, out: &mut [Score]) -> Result<()> {
        let Some(p) = self.slots[si].pending.take() else {
            return Ok(());
        };
        let t0 = Instant::now();
        self.ctx
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(p.submission),
                timeout: None,
            })
            .map_err(|e| Error::Gpu {
                message: format!("waiting for the rollout dispatch: {e}"),
            })?;
        let t1 = Instant::now();
        self.timing.dispatch += sec(t1 - t0);
        let slot = &self.slots[si];
        if slot.state.load(Ordering::Acquire) != 2 {
            return Err(Error::Gpu {
                message: "mapping the score read-back buffer failed".into(),
            });
        }
        {
            let view = slot
                .readback
                .slice(..(p.n * 16) as u64)
                .get_mapped_range()
                .map_err(|e| Error::Gpu {
                    message: format!("reading back scores: {e:?}"),
                })?;
            let scores: &[Score] = bytemuck::cast_slice(&view);
            match &p.dest {
                Dest::Range(start) => out[*start..*start + p.n].copy_from_slice(scores),
                Dest::Indices(idx) => {
                    for (s, &i) in scores.iter().zip(idx) {
                        out[i as usize] = *s;
                    }
                }
            }
        }
        slot.readback.unmap();
        slot.state.store(0, Ordering::Release);
        self.timing.readback += sec(t1.elapsed());
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn launch(
        &mut self,
        si: usize,
        pipe: &RolloutPipeline,
        mut params: Params,
        styles: &[f32],
        goals: Option<&[f32]>,
        n: usize,
        dest: Dest,
    ) -> Result<()> {
        let t0 = Instant::now();
        params.n = n as u32;
        params.record = 0;
        let slot = &self.slots[si];
        let q = &self.ctx.queue;
        q.write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        q.write_buffer(&slot.styles, 0, bytemuck::cast_slice(styles));
        if let Some(g) = goals {
            q.write_buffer(&slot.goals, 0, bytemuck::cast_slice(g));
        }
        let bg = self.bind_group(pipe, slot, &slot.scores, &self.dummy);
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("rollout"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("rollout"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipe.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP), 1, 1);
        }
        enc.copy_buffer_to_buffer(&slot.scores, 0, &slot.readback, 0, (n * 16) as u64);
        let submission = q.submit([enc.finish()]);
        let state = slot.state.clone();
        state.store(1, Ordering::Release);
        slot.readback
            .slice(..(n * 16) as u64)
            .map_async(wgpu::MapMode::Read, move |r| {
                state.store(if r.is_ok() { 2 } else { 3 }, Ordering::Release);
            });
        self.slots[si].pending = Some(Pending {
            submission,
            n,
            dest,
        });
        self.timing.upload += sec(t0.elapsed());
        Ok(())
    }

    fn pipeline_for(&mut self, problem: &Problem) -> Result<Arc<RolloutPipeline>> {
        let (p, t) = pipeline::pipeline(&self.ctx, PipelineKey::of(problem))?;
        self.timing.setup += sec(t);
        Ok(p)
    }

    /// Scores one tau group: all rollouts (`indices == None`) or the listed ones.
    #[allow(clippy::too_many_arguments)]
    fn run_group(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        pipe: &RolloutPipeline,
        coeffs: &[f32; 8],
        indices: Option<&[u32]>,
        cap: usize,
        out: &mut [Score],
    ) -> Result<()> {
        let (j, d) = (problem.n_styles(), problem.dofs());
        let params = Params::new(problem, coeffs, batch.goals.is_some());
        let total = indices.map_or(out.len(), |i| i.len());
        let mut gs: Vec<f32> = Vec::new();
        let mut gg: Vec<f32> = Vec::new();
        for (c, start) in (0..total).step_by(cap).enumerate() {
            let n = cap.min(total - start);
            let si = c % 2;
            self.finish(si, out)?;
            let t0 = Instant::now();
            let (styles, goals, dest): (&[f32], Option<&[f32]>, Dest) = match indices {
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
                        &gs,
                        batch.goals.map(|_| &gg[..]),
                        Dest::Indices(idx.to_vec()),
                    )
                }
            };
            self.timing.upload += sec(t0.elapsed());
            self.launch(si, pipe, params, styles, goals, n, dest)?;
        }
        self.finish(0, out)?;
        self.finish(1, out)?;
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
        self.discard_pending();
        let n = problem.check_batch(batch)?;
        if let Some(&bad) = which.iter().find(|&&w| w >= n) {
            return Err(Error::invalid(
                "trajectory index",
                format!("rollout {bad} of a batch of {n}"),
            ));
        }
        let (j, d, steps) = (problem.n_styles(), problem.dofs(), problem.steps());
        let pipe = self.pipeline_for(problem)?;
        let cap = chunk::trajectory_capacity(ChunkLimits::from(&self.ctx.limits), d, steps)?;
        let per = (steps + 1) * d;
        let mut out = Vec::with_capacity(which.len());
        for group in which.chunks(cap) {
            // each rollout in its own tau group would be wasteful; group within this chunk
            let mut by_tau: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
            for &w in group {
                let tau = batch.taus.map_or(problem.setup().tau as f32, |t| t[w]);
                by_tau.entry(tau.to_bits()).or_default().push(w);
            }
            let mut got: std::collections::HashMap<usize, Vec<f32>> = Default::default();
            for (bits, ws) in by_tau {
                let tables = problem.tables_for(f32::from_bits(bits))?;
                self.upload_phase(&tables.phase);
                self.ensure_slots(ws.len().max(1), j, d);
                let mut params = Params::new(problem, &tables.coeffs, batch.goals.is_some());
                params.n = ws.len() as u32;
                params.record = 1;
                let styles: Vec<f32> = ws
                    .iter()
                    .flat_map(|&w| batch.styles[w * j..(w + 1) * j].iter().copied())
                    .collect();
                let goals: Option<Vec<f32>> = batch.goals.map(|g| {
                    ws.iter()
                        .flat_map(|&w| g[w * d..(w + 1) * d].iter().copied())
                        .collect()
                });
                let bytes = (ws.len() * per * 4) as u64;
                use wgpu::BufferUsages as U;
                let traj = self.buffer("traj", bytes, U::STORAGE | U::COPY_SRC);
                let rb = self.buffer("traj readback", bytes, U::MAP_READ | U::COPY_DST);
                let q = &self.ctx.queue;
                let slot = &self.slots[0];
                q.write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
                q.write_buffer(&slot.styles, 0, bytemuck::cast_slice(&styles));
                if let Some(g) = &goals {
                    q.write_buffer(&slot.goals, 0, bytemuck::cast_slice(g));
                }
                let bg = self.bind_group(&pipe, slot, &slot.scores, &traj);
                let mut enc =
                    self.ctx
                        .device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("traj"),
                        });
                {
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("traj"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(&pipe.pipeline);
                    pass.set_bind_group(0, &bg, &[]);
                    pass.dispatch_workgroups((ws.len() as u32).div_ceil(WORKGROUP), 1, 1);
                }
                enc.copy_buffer_to_buffer(&traj, 0, &rb, 0, bytes);
                let sub = q.submit([enc.finish()]);
                let ok = Arc::new(AtomicU8::new(0));
                let ok2 = ok.clone();
                rb.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    ok2.store(if r.is_ok() { 2 } else { 3 }, Ordering::Release)
                });
                self.ctx
                    .device
                    .poll(wgpu::PollType::Wait {
                        submission_index: Some(sub),
                        timeout: None,
                    })
                    .map_err(|e| Error::Gpu {
                        message: format!("waiting for the trajectory dispatch: {e}"),
                    })?;
                if ok.load(Ordering::Acquire) != 2 {
                    return Err(Error::Gpu {
                        message: "mapping the trajectory read-back buffer failed".into(),
                    });
                }
                {
                    let view = rb.slice(..).get_mapped_range().map_err(|e| Error::Gpu {
                        message: format!("reading back trajectories: {e:?}"),
                    })?;
                    let all: &[f32] = bytemuck::cast_slice(&view);
                    for (r, &w) in ws.iter().enumerate() {
                        got.insert(w, all[r * per..(r + 1) * per].to_vec());
                    }
                }
                rb.unmap();
            }
            for &w in group {
                out.push(got[&w].clone());
            }
        }
        Ok(out)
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
        self.discard_pending();
        let n = problem.check_batch(batch)?;
        let mut out = vec![bytemuck::Zeroable::zeroed(); n];
        if n == 0 {
            return Ok(out);
        }
        let pipe = self.pipeline_for(problem)?;
        let cap = self.chunk_capacity(problem)?.min(n);
        self.ensure_slots(cap, problem.n_styles(), problem.dofs());
        let cap = self.slots[0].cap.min(cap.max(1));
        match problem.tau_groups(batch) {
            None => {
                let t0 = Instant::now();
                self.upload_phase(&problem.tables().phase);
                self.timing.upload += sec(t0.elapsed());
                let coeffs = problem.tables().coeffs;
                self.run_group(problem, batch, &pipe, &coeffs, None, cap, &mut out)?;
            }
            Some(groups) => {
                for (tau, idx) in groups {
                    let t0 = Instant::now();
                    let tables = problem.tables_for(tau)?;
                    self.upload_phase(&tables.phase);
                    let coeffs = tables.coeffs;
                    self.timing.upload += sec(t0.elapsed());
                    self.run_group(problem, batch, &pipe, &coeffs, Some(&idx), cap, &mut out)?;
                }
            }
        }
        Ok(out)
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
