//! [`GpuEngine::score_executed`]: the execution measures of [`crate::engine::execution`]
//! in the shader: the rollout kernel specialised with `EXEC = true`
//! (`shaders/execute.wgsl`, appended to `shaders/rollout.wgsl`), bit for bit the CPU
//! lanes' [`crate::engine::cpu::CpuEngine::score_executed`] on an adapter that does not
//! contract `a * b + c` into an FMA (lavapipe; `tests/gpu_execution.rs`).
//!
//! Per rollout the kernel writes one 160-byte record (binding 7): its [`Score`] (bit for
//! bit the plain kernel's) followed by its [`ExecScore`]. The arm's shapes, checked pairs
//! and the obstacle box go in as one table of `vec4` rows (binding 8,
//! [`geometry_table`]):
//!
//! ```text
//! [0] alpha_z, -beta_z, 0, 0
//! [1] box lo xyz, n_links          [2] box hi xyz, n_pairs
//! [3] has_box, L, Q, S             (the bases of the three lists below)
//! L + l:       start, end, body, 0     link l's shapes: start..end, on body `body`
//! Q + p:       a, b, 0, 0              checked pair p: links a, b
//! S + 2s, +1:  a xyz, radius; b xyz, kind    shape s (0 sphere, b = a; 1 capsule)
//! ```
//!
//! integers as their bits. `tau` and `tau * tau` (f32, rounded once on the host, as the
//! CPU observer rounds them) travel in the uniform block ([`Params::tau`]).
//!
//! Chunks run one after the other (dispatch, then read back), each at most
//! [`GpuEngine::chunk_capacity`] rollouts and what one binding of records holds; a
//! distance-checked step costs several times a plain one, so this path is for scoring
//! candidates, not the ring-streamed bulk of [`crate::engine::Engine::score`].

use std::time::Instant;

use super::chunk::ChunkLimits;
use super::pipeline::{self, Params, PipelineKey, RolloutPipeline};
use super::stream::ring::Dest;
use super::stream::{EXECUTED_BYTES, SCORE_BYTES};
use super::{chunk_of, sec, GpuEngine};
use crate::engine::execution::{ExecScore, ExecTables, Executed};
use crate::engine::problem::MAX_DOFS;
use crate::engine::{Batch, PhaseTiming, Problem, Score, TauTables};
use crate::{Error, Result};

/// The geometry table of binding 8 (module docs), as `u32` bits; an error when a link's
/// shape range, body or a pair's link is out of range (the shader trusts the table).
pub fn geometry_table(t: &ExecTables) -> Result<Vec<[u32; 4]>> {
    let (nl, np, ns) = (t.ranges.len(), t.pairs.len(), t.shapes.len());
    for (l, &(s0, s1, body)) in t.ranges.iter().enumerate() {
        if s0 > s1 || s1 as usize > ns || body as usize > MAX_DOFS {
            return Err(Error::invalid(
                "execution tables",
                format!(
                    "link {l}: shapes {s0}..{s1} of {ns} on body {body} (bodies 0..={MAX_DOFS})"
                ),
            ));
        }
    }
    if let Some(p) = t
        .pairs
        .iter()
        .position(|&(a, b)| a as usize >= nl || b as usize >= nl)
    {
        return Err(Error::invalid(
            "execution tables",
            format!("pair {p} names a link past the {nl} links"),
        ));
    }
    let as_u32 = |n: usize| -> Result<u32> {
        u32::try_from(n).map_err(|_| Error::invalid("execution tables", "too many shapes"))
    };
    let (lb, pb) = (4, 4 + nl);
    let sb = pb + np;
    let (lo, hi) = t.obstacle.unwrap_or(([0.0; 3], [0.0; 3]));
    let b = |v: f32| v.to_bits();
    let mut g = Vec::with_capacity(sb + 2 * ns);
    g.push([b(t.alpha_z), b(t.neg_beta_z), 0, 0]);
    g.push([b(lo[0]), b(lo[1]), b(lo[2]), as_u32(nl)?]);
    g.push([b(hi[0]), b(hi[1]), b(hi[2]), as_u32(np)?]);
    g.push([
        t.obstacle.is_some() as u32,
        as_u32(lb)?,
        as_u32(pb)?,
        as_u32(sb)?,
    ]);
    g.extend(t.ranges.iter().map(|&(s0, s1, body)| [s0, s1, body, 0]));
    g.extend(t.pairs.iter().map(|&(a, c)| [a, c, 0, 0]));
    for s in &t.shapes {
        g.push([b(s.a[0]), b(s.a[1]), b(s.a[2]), b(s.radius)]);
        g.push([b(s.b[0]), b(s.b[1]), b(s.b[2]), s.kind]);
    }
    Ok(g)
}

/// The buffers of one [`GpuEngine::score_executed`] call.
struct ExecBuffers {
    records: wgpu::Buffer,
    readback: wgpu::Buffer,
    geometry: wgpu::Buffer,
    cap: usize,
}

/// One record of binding 7.
fn record(bytes: &[u8]) -> Executed {
    Executed {
        score: bytemuck::pod_read_unaligned::<Score>(&bytes[..SCORE_BYTES]),
        exec: bytemuck::pod_read_unaligned::<ExecScore>(&bytes[SCORE_BYTES..EXECUTED_BYTES]),
    }
}

impl GpuEngine {
    /// [`crate::engine::Engine::score_executed`] in the shader (module docs): one
    /// [`Executed`] per rollout, in batch order. Errors: the problem observes no
    /// execution or has no arm; the GPU errors of [`crate::engine::Engine::score`].
    pub fn score_executed(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
    ) -> Result<Vec<Executed>> {
        self.timing = PhaseTiming {
            setup: sec(std::mem::take(&mut self.setup_pending)),
            ..Default::default()
        };
        self.ring.discard_pending(&self.stream);
        self.ring.reset_stats();
        let n = problem.check_batch(batch)?;
        let exec = problem
            .execution()
            .ok_or_else(|| Error::invalid("execution", "the problem observes no execution"))?;
        if problem.chain().is_none() {
            return Err(Error::invalid("execution", "the problem has no arm"));
        }
        let mut out = vec![Executed::default(); n];
        if n == 0 {
            return Ok(out);
        }
        let geom = geometry_table(exec)?;
        let key = PipelineKey {
            exec: true,
            ..self.key(problem)
        };
        let (pipe, compiled) = pipeline::pipeline(&self.ctx, key)?;
        self.timing.setup += sec(compiled);
        let t0 = Instant::now();
        let limits = ChunkLimits::from(&self.ctx.limits);
        let per_binding = limits.max_binding.min(limits.max_buffer);
        let cap = self
            .chunk_capacity(problem)?
            .min((per_binding / EXECUTED_BYTES as u64) as usize)
            .min(n)
            .max(1);
        let (j, d) = (problem.n_styles(), problem.dofs());
        self.ring.ensure(&self.stream, cap, j, d);
        let cap = self.ring.cap().min(cap);
        use wgpu::BufferUsages as U;
        let bytes = (cap * EXECUTED_BYTES) as u64;
        let bufs = ExecBuffers {
            records: self
                .stream
                .buffer("executed", bytes, U::STORAGE | U::COPY_SRC),
            readback: self
                .stream
                .buffer("executed readback", bytes, U::MAP_READ | U::COPY_DST),
            geometry: self.stream.buffer(
                "execution geometry",
                (geom.len() * 16) as u64,
                U::STORAGE | U::COPY_DST,
            ),
            cap,
        };
        self.ctx
            .queue
            .write_buffer(&bufs.geometry, 0, bytemuck::cast_slice(&geom));
        self.stream.upload_ball(problem.ball_table());
        self.timing.upload += sec(t0.elapsed());
        match problem.tau_groups(batch) {
            None => self.exec_group(
                problem,
                batch,
                &pipe,
                problem.tables(),
                None,
                &bufs,
                &mut out,
            )?,
            Some(groups) => {
                for (tau, idx) in groups {
                    let tables = problem.tables_for(tau)?;
                    self.exec_group(problem, batch, &pipe, &tables, Some(&idx), &bufs, &mut out)?;
                }
            }
        }
        Ok(out)
    }

    /// The records of one tau group (all rollouts, or the listed ones), chunk by chunk.
    #[allow(clippy::too_many_arguments)]
    fn exec_group(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        pipe: &RolloutPipeline,
        tables: &TauTables,
        indices: Option<&[u32]>,
        bufs: &ExecBuffers,
        out: &mut [Executed],
    ) -> Result<()> {
        let t0 = Instant::now();
        self.stream.upload_phase(&tables.phase, &tables.x);
        let inputs = self.ring.first_inputs();
        let bg = self
            .stream
            .bind_exec(pipe, inputs, &bufs.records, &bufs.geometry)?;
        let mut params = Params::new(problem, tables, batch.goals.is_some());
        params.record = 0;
        let dims = (problem.n_styles(), problem.dofs());
        let total = indices.map_or(out.len(), |i| i.len());
        let (mut gs, mut gg) = (Vec::new(), Vec::new());
        self.timing.upload += sec(t0.elapsed());
        for start in (0..total).step_by(bufs.cap) {
            let t0 = Instant::now();
            let n = bufs.cap.min(total - start);
            let (styles, goals, dest) = chunk_of(batch, indices, start, n, dims, &mut gs, &mut gg);
            params.n = n as u32;
            let f = self.stream.dispatch(
                pipe,
                &bg,
                inputs,
                &params,
                styles,
                goals,
                &bufs.records,
                &bufs.readback,
                (n * EXECUTED_BYTES) as u64,
            )?;
            self.timing.upload += sec(t0.elapsed());
            let got = self.stream.collect(f, |b| {
                for (r, rec) in b.chunks_exact(EXECUTED_BYTES).enumerate() {
                    let i = match &dest {
                        Dest::Range(s) => s + r,
                        Dest::Indices(idx) => idx[r] as usize,
                    };
                    out[i] = record(rec);
                }
            })?;
            self.timing.dispatch += sec(got.waited);
            self.timing.readback += sec(got.read);
        }
        Ok(())
    }
}
