//! How many rollouts go into one dispatch (a chunk), from the adapter's limits.
//!
//! A chunk of `c` rollouts needs the buffers `styles` (`4 J c` bytes), `goals`
//! (`4 D c`), `scores` and its read-back copy (`32 c` each: `size_of::<Score>() = 32`). The capacity is the
//! largest multiple of the workgroup size (64) such that
//!
//! * every buffer fits `max_storage_buffer_binding_size` and `max_buffer_size`;
//! * `ceil(c / 64) <= max_compute_workgroups_per_dimension` (1-D dispatch);
//! * `c * (steps + 1) <= max_rollout_steps_per_dispatch` (watchdog: on an H100-class
//!   GPU the default `2^30` rollout-steps is ~10 ms; on a GPU 100x slower, ~1 s, under
//!   the 2 s Windows TDR limit);
//! * `c <= max_chunk_rollouts` when set (tests force tiny chunks this way).
//!
//! The engine allocates `m` sets of chunk buffers (`GpuConfig::in_flight`, default 3:
//! chunk `i` is read back while chunks `i + 1 .. i + m - 1` are queued on the GPU) and
//! reuses them for every chunk, so GPU memory is `m * c * (4 J + 4 D + 64)` bytes plus
//! the phase table, independent of the batch size.
//!
//! # Call size
//!
//! [`call_size`] is how many rollouts a caller (the sweep) should hand the engine per
//! call: enough to fill the ring (`m * c`), so that the stream of chunks overlaps, and
//! never under [`MIN_CALL`] (a large GPU holds ~2^18 resident threads: an H100 has
//! 132 SMs x 2048), but bounded by [`HOST_BUDGET`] bytes of the caller's styles and
//! scores (`n * (4 J + 32)`), so host memory stays bounded too.

use crate::engine::Score;
use crate::{Error, Result};

use super::pipeline::WORKGROUP;

/// Smallest call size [`call_size`] proposes (2^18 rollouts: one resident thread per
/// rollout on an H100-class GPU).
pub const MIN_CALL: usize = 1 << 18;

/// Host bytes of styles + scores one call may hold (64 MiB).
pub const HOST_BUDGET: u64 = 64 << 20;

/// Rollouts per engine call for a problem of `dofs`, `n_styles`, `steps` and a ring of
/// `in_flight` chunks of `chunk` rollouts (the module docs): `in_flight * chunk`, at
/// least [`MIN_CALL`], at most what [`HOST_BUDGET`] allows; a multiple of the workgroup
/// size (64).
pub fn call_size(n_styles: usize, chunk: usize, in_flight: usize) -> usize {
    let per = (4 * n_styles + std::mem::size_of::<Score>()) as u64;
    let budget = (HOST_BUDGET / per) as usize;
    let want = (chunk * in_flight.max(1)).max(MIN_CALL).min(budget);
    let wg = WORKGROUP as usize;
    (want - want % wg).max(wg)
}

/// Knobs of the chunk planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkConfig {
    /// Upper bound on rollouts per chunk (None: limits only).
    pub max_chunk_rollouts: Option<usize>,
    /// Upper bound on `rollouts * (steps + 1)` per dispatch (watchdog).
    pub max_rollout_steps_per_dispatch: u64,
}

impl Default for ChunkConfig {
    fn default() -> Self {
        ChunkConfig {
            max_chunk_rollouts: None,
            max_rollout_steps_per_dispatch: 1 << 30,
        }
    }
}

/// The limits the planner respects (a copy of the relevant `wgpu::Limits`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkLimits {
    /// `max_storage_buffer_binding_size`, bytes.
    pub max_binding: u64,
    /// `max_buffer_size`, bytes.
    pub max_buffer: u64,
    /// `max_compute_workgroups_per_dimension`.
    pub max_workgroups: u32,
}

impl From<&wgpu::Limits> for ChunkLimits {
    fn from(l: &wgpu::Limits) -> Self {
        ChunkLimits {
            max_binding: l.max_storage_buffer_binding_size,
            max_buffer: l.max_buffer_size,
            max_workgroups: l.max_compute_workgroups_per_dimension,
        }
    }
}

/// Rollouts per chunk for a problem of `dofs`, `n_styles`, `steps`; an error when even
/// the phase table does not fit one binding.
pub fn chunk_capacity(
    limits: ChunkLimits,
    dofs: usize,
    n_styles: usize,
    steps: usize,
    config: ChunkConfig,
) -> Result<usize> {
    let per_binding = limits.max_binding.min(limits.max_buffer);
    let phase_bytes = (steps as u64 + 1) * (dofs as u64 * n_styles as u64 + 1) * 4;
    if phase_bytes > per_binding {
        return Err(Error::Gpu {
            message: format!(
                "the phase table ({} steps x {dofs} DoFs x {n_styles} styles = {phase_bytes} bytes) exceeds the adapter's \
                 storage binding limit of {per_binding} bytes; use fewer steps",
                steps
            ),
        });
    }
    let widest = (4 * n_styles.max(dofs)).max(std::mem::size_of::<Score>()) as u64;
    let wg = WORKGROUP as u64;
    let mut cap = per_binding / widest;
    cap = cap.min(limits.max_workgroups as u64 * wg);
    cap = cap.min((config.max_rollout_steps_per_dispatch / (steps as u64 + 1)).max(1));
    if let Some(m) = config.max_chunk_rollouts {
        cap = cap.min(m.max(1) as u64);
    }
    if cap >= wg {
        cap -= cap % wg;
    }
    Ok(cap.max(1) as usize)
}

/// Trajectories per recording dispatch: `(steps + 1) * D * 4` bytes each must fit a binding.
pub fn trajectory_capacity(limits: ChunkLimits, dofs: usize, steps: usize) -> Result<usize> {
    let per_binding = limits.max_binding.min(limits.max_buffer);
    let each = (steps as u64 + 1) * dofs as u64 * 4;
    let cap = per_binding / each;
    if cap == 0 {
        return Err(Error::Gpu {
            message: format!("one trajectory ({each} bytes) exceeds the adapter's storage binding limit of {per_binding} bytes"),
        });
    }
    Ok(cap.min(4096) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAVAPIPE: ChunkLimits = ChunkLimits {
        max_binding: 128 << 20,
        max_buffer: 256 << 20,
        max_workgroups: 65_535,
    };

    #[test]
    fn capacity_respects_every_limit() {
        // watchdog bound: 2^30 / 1001 = 1_072_669 -> multiple of 64
        let c = chunk_capacity(LAVAPIPE, 4, 4, 1000, ChunkConfig::default()).unwrap();
        assert_eq!(c, 1_072_669 - 1_072_669 % 64);
        // workgroup bound: 65535 * 64
        let c = chunk_capacity(
            LAVAPIPE,
            4,
            4,
            10,
            ChunkConfig {
                max_chunk_rollouts: None,
                max_rollout_steps_per_dispatch: u64::MAX,
            },
        )
        .unwrap();
        assert_eq!(c, 65_535 * 64);
        // binding bound: 1 MiB / 64 bytes per rollout (16 styles)
        let small = ChunkLimits {
            max_binding: 1 << 20,
            ..LAVAPIPE
        };
        let c = chunk_capacity(
            small,
            4,
            16,
            10,
            ChunkConfig {
                max_chunk_rollouts: None,
                max_rollout_steps_per_dispatch: u64::MAX,
            },
        )
        .unwrap();
        assert_eq!(c, (1 << 20) / 64);
        // forced tiny chunk, not rounded below the request
        let c = chunk_capacity(
            LAVAPIPE,
            4,
            4,
            1000,
            ChunkConfig {
                max_chunk_rollouts: Some(5),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(c, 5);
    }

    #[test]
    fn call_size_fills_the_ring_within_the_host_budget() {
        // small chunks: the floor MIN_CALL
        assert_eq!(call_size(4, 1000, 3), MIN_CALL);
        // 3 chunks of 2^18 = 786 432 rollouts, 48 bytes each host side (4 styles + the
        // 32-byte score): within 64 MiB
        assert_eq!(call_size(4, 1 << 18, 3), 3 << 18);
        // 16 styles, 96 bytes each: 64 MiB / 96 = 699 050 -> multiple of 64
        let c = call_size(16, 1 << 20, 3);
        assert_eq!(c, 699_050 - 699_050 % 64);
        assert!(c as u64 * 96 <= HOST_BUDGET);
    }

    #[test]
    fn oversized_phase_table_is_an_error() {
        let tiny = ChunkLimits {
            max_binding: 1024,
            ..LAVAPIPE
        };
        let e = chunk_capacity(tiny, 4, 4, 1000, ChunkConfig::default()).unwrap_err();
        assert!(e.to_string().contains("phase table"), "{e}");
    }
}
