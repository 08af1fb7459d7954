//! The ring of chunk slots: `m` sets of chunk buffers ([`Inputs`]) reused round-robin,
//! so the GPU memory of a call is bounded independently of the batch size.
//!
//! A chunk takes a [`Ring::free_slot`]: a slot with nothing in flight while fewer than
//! `m` chunks are queued, else the oldest slot, once its chunk has been read back
//! ([`Stream::collect`]) into the call's output. [`Ring::submit`] dispatches the chunk
//! without waiting and queues the slot; [`Ring::drain`] reads every chunk still in
//! flight, oldest first, when the call ends. So at most `m` chunks are on the GPU at
//! once and each read-back overlaps the work of the `m - 1` chunks queued behind it.
//!
//! Each slot keeps its bind group, rebuilt only when the pipeline or the phase buffer
//! changes ([`Stream::phase_generation`]).

use std::collections::VecDeque;
use std::sync::Arc;

use super::{InFlight, Inputs, Stream, SCORE_BYTES};
use crate::engine::gpu::pipeline::{Params, RolloutPipeline};
use crate::engine::gpu::sec;
use crate::engine::{PhaseTiming, Score};
use crate::{Error, Result};

/// What the chunk stream of the last [`crate::engine::Engine::score`] call did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Chunks dispatched.
    pub chunks: usize,
    /// Most chunks submitted and not yet read back at one time.
    pub max_in_flight: usize,
    /// Read-backs that had to block (the others found their chunk already mapped).
    pub blocking_waits: usize,
}

/// One slot of the ring: its buffers, its cached bind group and the chunk in flight.
struct Slot {
    inputs: Inputs,
    /// `(phase generation, pipeline address, bind group)` of the last score dispatch.
    bind: Option<(u64, usize, wgpu::BindGroup)>,
    pending: Option<(InFlight, Dest)>,
}

/// Where a chunk's scores go in the output: contiguous from a start, or to indices.
pub enum Dest {
    /// `out[start..start + n]`.
    Range(usize),
    /// `out[indices[r]]` for the chunk's rollout `r`.
    Indices(Vec<u32>),
}

/// The ring of [`crate::engine::gpu::GpuConfig::in_flight`] chunk slots (see the
/// module docs).
pub struct Ring {
    /// Slots the ring holds once allocated.
    size: usize,
    slots: Vec<Slot>,
    /// Slots with a chunk in flight, oldest first.
    order: VecDeque<usize>,
    /// `(styles, DoFs)` the slot buffers were sized for.
    shape: (usize, usize),
    stats: StreamStats,
}

impl Ring {
    /// An empty ring of `size` slots (allocated by [`Ring::ensure`]).
    pub fn new(size: usize) -> Ring {
        Ring {
            size,
            slots: Vec::new(),
            order: VecDeque::new(),
            shape: (0, 0),
            stats: StreamStats::default(),
        }
    }

    /// The chunk stream since the last [`Ring::reset_stats`].
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Starts counting a new call's chunks.
    pub fn reset_stats(&mut self) {
        self.stats = StreamStats::default();
    }

    /// Rollouts one slot holds (call after [`Ring::ensure`]).
    pub fn cap(&self) -> usize {
        self.slots[0].inputs.cap
    }

    /// The first slot's buffers (the trajectory dispatch borrows its inputs; call after
    /// [`Ring::ensure`]).
    pub fn first_inputs(&self) -> &Inputs {
        &self.slots[0].inputs
    }

    /// Makes sure the ring holds its slots, each for at least `cap` rollouts of `j`
    /// styles and `d` DoFs; reallocating drops any chunk left in flight.
    pub fn ensure(&mut self, stream: &Stream, cap: usize, j: usize, d: usize) {
        if self.slots.len() == self.size
            && self.slots[0].inputs.cap >= cap
            && self.shape.0 >= j
            && self.shape.1 >= d
        {
            return;
        }
        let (j, d) = (j.max(self.shape.0), d.max(self.shape.1));
        self.discard_pending(stream);
        self.slots = (0..self.size)
            .map(|_| Slot {
                inputs: stream.inputs(cap, j, d),
                bind: None,
                pending: None,
            })
            .collect();
        self.shape = (j, d);
    }

    /// Drops chunks left in flight by a call that failed half-way (their scores belong
    /// to that call's output, which no longer exists).
    pub fn discard_pending(&mut self, stream: &Stream) {
        self.order.clear();
        for slot in &mut self.slots {
            if let Some((f, _)) = slot.pending.take() {
                stream.discard(f);
            }
        }
    }

    /// A slot with no chunk in flight: a free one while the ring is not full, else the
    /// oldest one, once its chunk is read back into `out`.
    pub fn free_slot(
        &mut self,
        stream: &Stream,
        out: &mut [Score],
        timing: &mut PhaseTiming,
    ) -> Result<usize> {
        if self.order.len() < self.slots.len() {
            if let Some(si) = self.slots.iter().position(|s| s.pending.is_none()) {
                return Ok(si);
            }
        }
        let si = self.order.pop_front().ok_or_else(|| Error::Gpu {
            message: "internal: no chunk slot".into(),
        })?;
        self.finish(stream, si, out, timing)?;
        Ok(si)
    }

    /// Reads every chunk still in flight into `out`, oldest first.
    pub fn drain(
        &mut self,
        stream: &Stream,
        out: &mut [Score],
        timing: &mut PhaseTiming,
    ) -> Result<()> {
        while let Some(si) = self.order.pop_front() {
            self.finish(stream, si, out, timing)?;
        }
        Ok(())
    }

    /// Dispatches `params.n` rollouts (`styles`, `goals`) from slot `si` (from
    /// [`Ring::free_slot`]) without waiting, and queues the slot; its scores go to `dest`
    /// when it is read back.
    #[allow(clippy::too_many_arguments)]
    pub fn submit(
        &mut self,
        stream: &Stream,
        si: usize,
        pipe: &Arc<RolloutPipeline>,
        params: &Params,
        styles: &[f32],
        goals: Option<&[f32]>,
        dest: Dest,
    ) -> Result<()> {
        let bg = self.slot_bind(stream, si, pipe)?;
        let slot = &self.slots[si];
        let bytes = (params.n as usize * SCORE_BYTES) as u64;
        let f = stream.dispatch(
            pipe,
            &bg,
            &slot.inputs,
            params,
            styles,
            goals,
            &slot.inputs.scores,
            &slot.inputs.readback,
            bytes,
        )?;
        self.slots[si].pending = Some((f, dest));
        self.order.push_back(si);
        self.stats.chunks += 1;
        self.stats.max_in_flight = self.stats.max_in_flight.max(self.order.len());
        Ok(())
    }

    /// The bind group of slot `si` for `pipe` (cached until the pipeline or the phase
    /// buffer changes).
    fn slot_bind(
        &mut self,
        stream: &Stream,
        si: usize,
        pipe: &Arc<RolloutPipeline>,
    ) -> Result<wgpu::BindGroup> {
        let key = (stream.phase_generation(), Arc::as_ptr(pipe) as usize);
        let slot = &mut self.slots[si];
        if let Some((g, p, bg)) = &slot.bind {
            if (*g, *p) == key {
                return Ok(bg.clone());
            }
        }
        let bg = stream.bind(pipe, &slot.inputs, &slot.inputs.scores, false)?;
        slot.bind = Some((key.0, key.1, bg.clone()));
        Ok(bg)
    }

    /// Waits for slot `si`'s chunk and writes its scores into `out`.
    fn finish(
        &mut self,
        stream: &Stream,
        si: usize,
        out: &mut [Score],
        timing: &mut PhaseTiming,
    ) -> Result<()> {
        let Some((f, dest)) = self.slots[si].pending.take() else {
            return Ok(());
        };
        let got = stream.collect(f, |bytes| {
            let scores: &[Score] = bytemuck::cast_slice(bytes);
            match &dest {
                Dest::Range(start) => out[*start..*start + scores.len()].copy_from_slice(scores),
                Dest::Indices(idx) => {
                    for (s, &i) in scores.iter().zip(idx) {
                        out[i as usize] = *s;
                    }
                }
            }
        })?;
        timing.dispatch += sec(got.waited);
        timing.readback += sec(got.read);
        self.stats.blocking_waits += got.blocked as usize;
        Ok(())
    }
}
