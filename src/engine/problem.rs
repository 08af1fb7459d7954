//! engine::problem (placeholder; the engine owner replaces it).

/// The rollout setup shared by a batch (placeholder).
#[derive(Debug, Clone)]
pub struct RolloutSetup {}
/// A scoring problem (placeholder).
#[derive(Debug)]
pub struct Problem {}
/// A batch of styles (placeholder).
#[derive(Debug)]
pub struct Batch<'a> {
    /// Styles, row-major n x J.
    pub styles: &'a [f32],
}
