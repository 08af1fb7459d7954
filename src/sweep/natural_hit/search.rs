//! What one most-natural-hit search holds: [`Sqp`], fixed for the search (the problem,
//! its bounds, the options, the whitening factor `L = ds/du` and the radii it accepts and
//! aims at), and [`State`], where it is. `sqp.rs` iterates on them and `linearise.rs`
//! linearises the constraints at a state; both import this file, not each other.

use nalgebra::DMatrix;

use super::bounds::LimitBounds;
use super::problem::{Eval, HitProblem};
use super::HitOptions;

/// What one search holds fixed: the problem (its window clipped to the form), the bounds
/// of its form, the options, `L` (its columns are `ds/du`), the accepted miss
/// `r_ok = (1 - SAFETY_FRACTION) r` and the final aim `r_final`.
pub(super) struct Sqp<'s, 'p> {
    /// The problem, its window clipped.
    pub(super) p: &'s HitProblem<'p>,
    /// The bounds of `p.positions`.
    pub(super) bounds: &'s LimitBounds,
    /// The search's settings.
    pub(super) opts: &'s HitOptions,
    /// The Cholesky factor `L` of the style covariance: `ds/du`.
    pub(super) lm: &'s DMatrix<f64>,
    /// The accepted miss `r_ok = (1 - SAFETY_FRACTION) r`.
    pub(super) r_ok: f64,
    /// The final aim `r_final`.
    pub(super) r_final: f64,
}

/// Where the search is: the current whitened style and its evaluation, the most natural
/// feasible point so far, the trust region `Delta`, the current aim, the evaluations made.
pub(super) struct State {
    /// The current whitened style `u`.
    pub(super) u: Vec<f64>,
    /// Its exact evaluation.
    pub(super) cur: Eval,
    /// The most natural feasible point so far.
    pub(super) best: Option<Vec<f64>>,
    /// The trust region `Delta`.
    pub(super) trust: f64,
    /// The miss the QP aims at: `aim r`, once converged there `final_aim r`.
    pub(super) r_aim: f64,
    /// Affine evaluations made.
    pub(super) evaluations: usize,
}
