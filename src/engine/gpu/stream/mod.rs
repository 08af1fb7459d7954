//! Buffers, submission and read-back of the rollout kernel: the one path every dispatch
//! takes, for scores and for recorded trajectories alike.
//!
//! A dispatch writes the uniform block and the inputs of an [`Inputs`] set (params,
//! styles, goals), binds them with the phase table and an output buffer, runs
//! `ceil(n / 64)` workgroups, copies the output into a `MAP_READ` buffer and requests
//! the mapping with `map_async`, whose callback records a [`MapState`]. Nothing blocks
//! at submission.
//!
//! [`Stream::collect`] is called only when a chunk's scores are needed (its slot must be
//! reused, or the call ends). It first polls the device **without** blocking, which runs
//! the callbacks of every finished submission; only when the chunk is still not mapped
//! does it block, on that one submission. With `m` slots in flight (the engine's ring,
//! `GpuConfig::in_flight`, default 3) the GPU has `m - 1` chunks queued behind the one
//! being read, so the host's read-back and the next upload overlap the GPU's work.
//!
//! Bind groups are built by [`Stream::bind`]; the ring ([`ring`]) keeps one per slot and
//! rebuilds it only when the pipeline or the phase buffer changes
//! ([`Stream::phase_generation`]).

pub mod ring;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::device::GpuContext;
use super::pipeline::{Params, RolloutPipeline, WORKGROUP};
use crate::engine::Score;
use crate::{Error, Result};

/// Bytes of one [`Score`] in the output buffer.
pub const SCORE_BYTES: usize = std::mem::size_of::<Score>();

/// Where a read-back buffer's mapping stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapState {
    /// `map_async` called, callback not run yet.
    Requested,
    /// Mapped: the bytes can be read.
    Mapped,
    /// The mapping failed.
    Failed,
}

/// A set of input buffers and a score output with its read-back copy, for up to `cap`
/// rollouts.
pub struct Inputs {
    /// Rollouts the buffers hold.
    pub cap: usize,
    params: wgpu::Buffer,
    styles: wgpu::Buffer,
    goals: wgpu::Buffer,
    /// Scores written by the kernel.
    pub scores: wgpu::Buffer,
    /// Their `MAP_READ` copy.
    pub readback: wgpu::Buffer,
}

/// One submitted dispatch whose output is being mapped.
pub struct InFlight {
    submission: wgpu::SubmissionIndex,
    readback: wgpu::Buffer,
    bytes: u64,
    state: Arc<Mutex<MapState>>,
}

fn state_of(s: &Mutex<MapState>) -> MapState {
    // a poisoned lock only means a callback panicked; its last value still stands
    *s.lock().unwrap_or_else(|e| e.into_inner())
}

/// The buffers and queue of one engine.
pub struct Stream {
    ctx: Arc<GpuContext>,
    phase: Option<(wgpu::Buffer, u64)>,
    phase_gen: u64,
    ball: Option<(wgpu::Buffer, u64)>,
    dummy: wgpu::Buffer,
    /// Binding 6 of a non-strike kernel (read-only: it cannot share `dummy`, which is
    /// bound read-write as `traj` in the same dispatch).
    ball_dummy: wgpu::Buffer,
    /// Bindings 7 and 8 of a plain kernel (the execution record and geometry, unused).
    exec_dummy: (wgpu::Buffer, wgpu::Buffer),
}

/// Bytes of one execution record (binding 7): the [`Score`] and the
/// [`crate::engine::execution::ExecScore`].
pub const EXECUTED_BYTES: usize =
    SCORE_BYTES + std::mem::size_of::<crate::engine::execution::ExecScore>();
const _: () = assert!(EXECUTED_BYTES == 160);

/// How a [`Stream::collect`] went.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Collected {
    /// Host time blocked waiting for the GPU.
    pub waited: Duration,
    /// Host time copying the mapped bytes.
    pub read: Duration,
    /// Whether a blocking wait was needed (false: the non-blocking poll found it mapped).
    pub blocked: bool,
}

impl Stream {
    /// A stream on `ctx` (no phase table yet).
    pub fn new(ctx: Arc<GpuContext>) -> Stream {
        let dummy = buffer(&ctx, "dummy", 16, wgpu::BufferUsages::STORAGE);
        let ball_dummy = buffer(&ctx, "ball dummy", 16, wgpu::BufferUsages::STORAGE);
        let st = wgpu::BufferUsages::STORAGE;
        let exec_dummy = (
            buffer(&ctx, "executed dummy", EXECUTED_BYTES as u64, st),
            buffer(&ctx, "geometry dummy", 64, st),
        );
        Stream {
            ctx,
            phase: None,
            phase_gen: 0,
            ball: None,
            dummy,
            ball_dummy,
            exec_dummy,
        }
    }

    /// Bumped each time the phase or the ball buffer is reallocated (bind groups holding
    /// the old one must be rebuilt).
    pub fn phase_generation(&self) -> u64 {
        self.phase_gen
    }

    /// A buffer of at least 16 bytes.
    pub fn buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        buffer(&self.ctx, label, size, usage)
    }

    /// Input and score buffers for `cap` rollouts of `j` styles and `d` DoFs.
    pub fn inputs(&self, cap: usize, j: usize, d: usize) -> Inputs {
        use wgpu::BufferUsages as U;
        let score_bytes = (cap * SCORE_BYTES) as u64;
        Inputs {
            cap,
            params: self.buffer(
                "params",
                std::mem::size_of::<Params>() as u64,
                U::UNIFORM | U::COPY_DST,
            ),
            styles: self.buffer("styles", (cap * j * 4) as u64, U::STORAGE | U::COPY_DST),
            goals: self.buffer("goals", (cap * d * 4) as u64, U::STORAGE | U::COPY_DST),
            scores: self.buffer("scores", score_bytes, U::STORAGE | U::COPY_SRC),
            readback: self.buffer("readback", score_bytes, U::MAP_READ | U::COPY_DST),
        }
    }

    /// Writes the phase table `B` followed by the phases `x_k` (growing the buffer when
    /// needed); the shader reads `x_k` at `(steps + 1) D J + k`.
    pub fn upload_phase(&mut self, phase: &[f32], x: &[f32]) {
        let bytes = ((phase.len() + x.len()) * 4) as u64;
        let fits = matches!(&self.phase, Some((_, cap)) if *cap >= bytes);
        if !fits {
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
            self.phase = Some((self.buffer("phase", bytes, usage), bytes));
            self.phase_gen += 1;
        }
        if let Some((b, _)) = &self.phase {
            self.ctx
                .queue
                .write_buffer(b, 0, bytemuck::cast_slice(phase));
            self.ctx
                .queue
                .write_buffer(b, (phase.len() * 4) as u64, bytemuck::cast_slice(x));
        }
    }

    /// Writes a strike's ball table (`[x, y, z, valid]` per sample, binding 6), growing
    /// the buffer when needed; an empty table (other objectives) writes nothing.
    pub fn upload_ball(&mut self, table: &[[f32; 4]]) {
        if table.is_empty() {
            return;
        }
        let bytes = (table.len() * 16) as u64;
        let fits = matches!(&self.ball, Some((_, cap)) if *cap >= bytes);
        if !fits {
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
            self.ball = Some((self.buffer("ball", bytes, usage), bytes));
            self.phase_gen += 1;
        }
        if let Some((b, _)) = &self.ball {
            self.ctx
                .queue
                .write_buffer(b, 0, bytemuck::cast_slice(table));
        }
    }

    /// The bind group of `inputs` with the phase table and the outputs: `output` is the
    /// score buffer, or the trajectory buffer when `recording` (the scores then go to
    /// `inputs.scores`).
    pub fn bind(
        &self,
        pipe: &RolloutPipeline,
        inputs: &Inputs,
        output: &wgpu::Buffer,
        recording: bool,
    ) -> Result<wgpu::BindGroup> {
        self.bind_with(pipe, inputs, output, recording, None)
    }

    /// The bind group of an execution kernel: the scores go to `inputs.scores`, the
    /// records ([`EXECUTED_BYTES`] each) to `executed`, the geometry table is `geometry`.
    pub fn bind_exec(
        &self,
        pipe: &RolloutPipeline,
        inputs: &Inputs,
        executed: &wgpu::Buffer,
        geometry: &wgpu::Buffer,
    ) -> Result<wgpu::BindGroup> {
        self.bind_with(
            pipe,
            inputs,
            &inputs.scores,
            false,
            Some((executed, geometry)),
        )
    }

    fn bind_with(
        &self,
        pipe: &RolloutPipeline,
        inputs: &Inputs,
        output: &wgpu::Buffer,
        recording: bool,
        exec: Option<(&wgpu::Buffer, &wgpu::Buffer)>,
    ) -> Result<wgpu::BindGroup> {
        let Some((phase, _)) = &self.phase else {
            return Err(Error::Gpu {
                message: "internal: dispatch before the phase table was uploaded".into(),
            });
        };
        let (scores, traj) = if recording {
            (&inputs.scores, output)
        } else {
            (output, &self.dummy)
        };
        let ball = match (&self.ball, pipe.strike) {
            (Some((b, _)), true) => b,
            (None, true) => {
                return Err(Error::Gpu {
                    message: "internal: strike dispatch before the ball table was uploaded".into(),
                })
            }
            (_, false) => &self.ball_dummy,
        };
        let (executed, geometry) = exec.unwrap_or((&self.exec_dummy.0, &self.exec_dummy.1));
        Ok(self
            .ctx
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rollout"),
                layout: &pipe.layout,
                entries: &[
                    entry(0, &inputs.params),
                    entry(1, phase),
                    entry(2, &inputs.styles),
                    entry(3, &inputs.goals),
                    entry(4, scores),
                    entry(5, traj),
                    entry(6, ball),
                    entry(7, executed),
                    entry(8, geometry),
                ],
            }))
    }

    /// Uploads `params`, `styles` and `goals` into `inputs`, runs the kernel on
    /// `params.n` rollouts with bind group `bg` (from [`Stream::bind`] for these
    /// `inputs` and `output`) and copies `bytes` of its output into `readback`, whose
    /// mapping is requested. Does not block.
    #[allow(clippy::too_many_arguments)]
    pub fn dispatch(
        &self,
        pipe: &RolloutPipeline,
        bg: &wgpu::BindGroup,
        inputs: &Inputs,
        params: &Params,
        styles: &[f32],
        goals: Option<&[f32]>,
        output: &wgpu::Buffer,
        readback: &wgpu::Buffer,
        bytes: u64,
    ) -> Result<InFlight> {
        if self.phase.is_none() {
            return Err(Error::Gpu {
                message: "internal: dispatch before the phase table was uploaded".into(),
            });
        }
        let q = &self.ctx.queue;
        q.write_buffer(&inputs.params, 0, bytemuck::bytes_of(params));
        q.write_buffer(&inputs.styles, 0, bytemuck::cast_slice(styles));
        if let Some(g) = goals {
            q.write_buffer(&inputs.goals, 0, bytemuck::cast_slice(g));
        }
        let device = &self.ctx.device;
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("rollout"),
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("rollout"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipe.pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups(params.n.div_ceil(WORKGROUP), 1, 1);
        }
        enc.copy_buffer_to_buffer(output, 0, readback, 0, bytes);
        let submission = q.submit([enc.finish()]);
        let state = Arc::new(Mutex::new(MapState::Requested));
        let cb = state.clone();
        readback
            .slice(..bytes)
            .map_async(wgpu::MapMode::Read, move |r| {
                let mut s = cb.lock().unwrap_or_else(|e| e.into_inner());
                *s = if r.is_ok() {
                    MapState::Mapped
                } else {
                    MapState::Failed
                };
            });
        Ok(InFlight {
            submission,
            readback: readback.clone(),
            bytes,
            state,
        })
    }

    /// Whether `f`'s mapping callback has run (mapped or failed), after a non-blocking
    /// poll of the device.
    pub fn ready(&self, f: &InFlight) -> bool {
        if state_of(&f.state) != MapState::Requested {
            return true;
        }
        // a failed poll shows up as a failed wait in `collect`
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        state_of(&f.state) != MapState::Requested
    }

    fn wait(&self, f: &InFlight) -> Result<()> {
        self.ctx
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(f.submission.clone()),
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| Error::Gpu {
                message: format!("waiting for the rollout dispatch: {e}"),
            })
    }

    /// Passes `f`'s mapped bytes to `read` and unmaps, blocking only when a
    /// non-blocking poll does not find the chunk mapped ([`Stream::ready`]).
    pub fn collect(&self, f: InFlight, read: impl FnOnce(&[u8])) -> Result<Collected> {
        let t0 = Instant::now();
        let blocked = !self.ready(&f);
        if blocked {
            self.wait(&f)?;
        }
        // A wait on the submission can return before the mapping's callback has run
        // (seen on lavapipe under load, with several chunks in flight): then wait for the
        // whole queue, which runs every pending callback, before calling it failed.
        if state_of(&f.state) == MapState::Requested {
            self.ctx
                .device
                .poll(wgpu::PollType::Wait {
                    submission_index: None,
                    timeout: None,
                })
                .map_err(|e| Error::Gpu {
                    message: format!("waiting for the read-back mapping: {e}"),
                })?;
        }
        let t1 = Instant::now();
        match state_of(&f.state) {
            MapState::Mapped => {}
            MapState::Failed => {
                return Err(Error::Gpu {
                    message: "mapping the read-back buffer failed (the driver refused it)".into(),
                })
            }
            MapState::Requested => {
                return Err(Error::Gpu {
                    message:
                        "mapping the read-back buffer never completed after the queue was idle"
                            .into(),
                })
            }
        }
        {
            let view = f
                .readback
                .slice(..f.bytes)
                .get_mapped_range()
                .map_err(|e| Error::Gpu {
                    message: format!("reading back results: {e:?}"),
                })?;
            read(&view);
        }
        f.readback.unmap();
        Ok(Collected {
            waited: t1 - t0,
            read: t1.elapsed(),
            blocked,
        })
    }

    /// Waits for `f` and drops its results (a call that failed half-way left it).
    pub fn discard(&self, f: InFlight) {
        let _ = self.wait(&f);
        if state_of(&f.state) == MapState::Mapped {
            f.readback.unmap();
        }
    }
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

fn buffer(ctx: &GpuContext, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage,
        mapped_at_creation: false,
    })
}
