//! Per-rollout scores, the only thing that comes back from a batch (see `ARCHITECTURE.md`).

/// Bit of [`Score::flags`]: a NaN or infinity appeared in the rollout's state.
pub const FLAG_DIVERGED: u32 = 1;

/// The score of one rollout. Same layout on the CPU and in the WGSL shader (32 bytes).
#[repr(C)]
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Default,
    bytemuck::Pod,
    bytemuck::Zeroable,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Score {
    /// Task measure: final goal error (joint), miss distance in m (ball), clearance in m (obstacle).
    pub measure: f32,
    /// Time in s at which `measure` was attained.
    pub time: f32,
    /// Smallest distance to a joint limit over the motion, rad (negative: violated).
    pub limit_margin: f32,
    /// Bit flags, see [`FLAG_DIVERGED`].
    pub flags: u32,
    /// Strike: the racket's normal at the hit, `R_tip axis` linearly interpolated
    /// between the hit segment's two samples (not normalised); zero otherwise.
    pub axis: [f32; 3],
    /// Padding (0), so the layout is 32 bytes on the CPU and in WGSL.
    pub pad: u32,
}

impl Score {
    /// Whether the rollout produced a NaN or infinity.
    pub fn diverged(&self) -> bool {
        self.flags & FLAG_DIVERGED != 0
    }
}
