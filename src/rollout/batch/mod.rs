//! The lane-parallel f32 batch integrator.
//!
//! Rollouts are laid across [`LANES`] SIMD lanes (structure of arrays: `e[d][lane]`,
//! `z[d][lane]`, `f[d][lane]`, `s[j][lane]`); a *block* is one group of `LANES` rollouts,
//! and blocks run in parallel with rayon. Every rollout of a call shares one tau and dt,
//! hence one [`PhaseTable`]: the forcing of DoF d at step k is a J-term dot product of the
//! lane's style with the table row `B[k][d][..]` (a broadcast scalar per j). The step is
//! exactly the f32 arithmetic of [`super::twin`] (same operations, same order, no FMA
//! contraction; in the acceleration form the start term `o_d x_k` is added after the
//! `k_d` product), so a batch rollout equals the twin bit for bit.
//!
//! The step loop allocates nothing: the block state lives in fixed-size arrays
//! (`D <= MAX_DOFS`, `J <= MAX_STYLES`). What happens with the positions is up to a
//! [`BatchObserver`]: the engine's CPU backend adds FK and scoring per step;
//! [`FinalState`] keeps only the final positions (workload W1).
//!
//! Rollouts with different tau: [`run_taus`] groups them by tau (each group its own
//! table and coefficients) and scatters the results back into input order.
//!
//! Many styles in one [`crate::rollout::RolloutSetup`], final positions or whole
//! trajectories into a caller's buffer: [`SetupBatch`] (`setup_batch` module).

use rayon::prelude::*;

use super::PhaseTable;
use crate::dmp::{ForcingScale, StepCoeffsF32};
use crate::model::Model;
use crate::{Error, Result};

mod block;
mod setup_batch;

use block::{run_block, run_block_fixed};
pub use setup_batch::{SetupBatch, FINAL_SLICE};

/// Rollouts per block (SIMD lanes; 16 f32 = one AVX-512 register).
pub const LANES: usize = 16;
/// Largest D the batch path handles.
pub const MAX_DOFS: usize = 16;
/// Largest J the batch path handles.
pub const MAX_STYLES: usize = 16;

/// Per-step hook of the batch integrator.
///
/// One `State` per block of [`LANES`] rollouts: [`BatchObserver::init`] makes it,
/// [`BatchObserver::observe`] sees the absolute positions `y[d][lane]` of the block at
/// samples `k = 0..=steps` (or only at `0` and `steps` when `EVERY_STEP` is false), and
/// [`BatchObserver::finish`] writes one `Output` per *valid* lane (`out.len()` may be
/// less than `LANES` for the last block; padding lanes hold style 0 and must be ignored).
pub trait BatchObserver: Sync {
    /// Per-block accumulator (e.g. running minima per lane).
    type State: Send;
    /// Per-rollout result. `Default` only fills the output buffer before it is written.
    type Output: Send + Copy + Default;
    /// When false, `observe` is called only at `k = 0` and `k = steps` (saves the
    /// per-step `y = g + e` for reductions that need only the final state).
    const EVERY_STEP: bool = true;
    /// A fresh state for a block with `lanes` valid rollouts.
    fn init(&self, lanes: usize) -> Self::State;
    /// When true, the integrator calls [`BatchObserver::observe_state`] instead of
    /// [`BatchObserver::observe`] (every step), with the block's state `e`, `z`, `f`.
    /// False (the default) compiles the state hand-over away.
    const STATE: bool = false;
    /// Called at sample k with absolute positions `y[d][lane]` (length D) of one block.
    fn observe(&self, state: &mut Self::State, k: usize, y: &[[f32; LANES]]);
    /// Called instead of [`BatchObserver::observe`] when `STATE` is true: also the
    /// block's `e_d = y_d - g_d` (the integrator's own, not recomputed), `z_d` and the
    /// forcing `f_d` at sample k (each length D, one SIMD register per DoF).
    fn observe_state(
        &self,
        state: &mut Self::State,
        k: usize,
        y: &[[f32; LANES]],
        _e: &[wide::f32x16],
        _z: &[wide::f32x16],
        _f: &[wide::f32x16],
    ) {
        self.observe(state, k, y);
    }
    /// Writes the results of the block's valid lanes.
    fn finish(&self, state: Self::State, out: &mut [Self::Output]);
}

/// Goals of a batch.
#[derive(Debug, Clone, Copy)]
pub enum GoalSpec<'a> {
    /// One goal (length D) for every rollout.
    Shared(&'a [f32]),
    /// One goal per rollout, row-major `n x D`.
    PerRollout(&'a [f32]),
}

/// Final positions of one rollout (the first D entries are used).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinalPositions {
    /// `y_d(T)`, d < D; the rest are 0.
    pub y: [f32; MAX_DOFS],
}

/// Keeps only the final state (workload W1).
#[derive(Debug, Clone, Copy, Default)]
pub struct FinalState;

impl BatchObserver for FinalState {
    type State = [[f32; LANES]; MAX_DOFS];
    type Output = FinalPositions;
    const EVERY_STEP: bool = false;
    fn init(&self, _lanes: usize) -> Self::State {
        [[0.0; LANES]; MAX_DOFS]
    }
    fn observe(&self, state: &mut Self::State, _k: usize, y: &[[f32; LANES]]) {
        state[..y.len()].copy_from_slice(y);
    }
    fn finish(&self, state: Self::State, out: &mut [FinalPositions]) {
        for (lane, o) in out.iter_mut().enumerate() {
            for (d, row) in state.iter().enumerate() {
                o.y[d] = row[lane];
            }
        }
    }
}

/// Checks the inputs of [`run`]; returns the number of rollouts n.
fn check(table: &PhaseTable, styles: &[f32], goals: GoalSpec<'_>, y0: &[f32]) -> Result<usize> {
    let (dn, jn) = (table.dofs, table.styles);
    if dn == 0 || dn > MAX_DOFS {
        return Err(Error::invalid(
            "batch",
            format!("D = {dn} DoFs; the batch path handles 1..={MAX_DOFS}"),
        ));
    }
    if jn == 0 || jn > MAX_STYLES {
        return Err(Error::invalid(
            "batch",
            format!("J = {jn} styles; the batch path handles 1..={MAX_STYLES}"),
        ));
    }
    if table.data.len() != (table.steps + 1) * dn * jn {
        return Err(Error::Dimension {
            what: "phase table".into(),
            expected: (table.steps + 1) * dn * jn,
            got: table.data.len(),
        });
    }
    if table.x.len() != table.steps + 1 {
        return Err(Error::Dimension {
            what: "phase table x".into(),
            expected: table.steps + 1,
            got: table.x.len(),
        });
    }
    if !styles.len().is_multiple_of(jn) {
        return Err(Error::invalid(
            "batch styles",
            format!("length {} is not a multiple of J = {jn}", styles.len()),
        ));
    }
    let n = styles.len() / jn;
    if y0.len() != dn {
        return Err(Error::Dimension {
            what: "batch y0".into(),
            expected: dn,
            got: y0.len(),
        });
    }
    match goals {
        GoalSpec::Shared(g) if g.len() != dn => {
            return Err(Error::Dimension {
                what: "batch goal".into(),
                expected: dn,
                got: g.len(),
            })
        }
        GoalSpec::PerRollout(g) if g.len() != n * dn => {
            return Err(Error::Dimension {
                what: "batch goals (n x D)".into(),
                expected: n * dn,
                got: g.len(),
            })
        }
        _ => {}
    }
    Ok(n)
}

/// Rolls out `styles.len() / J` rollouts (styles row-major `n x J`) sharing one table and
/// coefficients, and returns the observer's output per rollout, in input order.
pub fn run<O: BatchObserver>(
    table: &PhaseTable,
    coeffs: &StepCoeffsF32,
    styles: &[f32],
    goals: GoalSpec<'_>,
    y0: &[f32],
    scale: ForcingScale,
    observer: &O,
) -> Result<Vec<O::Output>> {
    let n = check(table, styles, goals, y0)?;
    let mut out = vec![O::Output::default(); n];
    let (dn, jn) = (table.dofs, table.styles);
    macro_rules! arms {
        ($( ($d:literal, $j:literal) ),*) => {
            match (dn, jn) {
                $( ($d, $j) => out.par_chunks_mut(LANES).enumerate().for_each(|(b, chunk)| {
                    run_block_fixed::<O, $d, $j>(table, coeffs, styles, goals, y0, scale, observer, b * LANES, chunk)
                }), )*
                _ => out.par_chunks_mut(LANES).enumerate().for_each(|(b, chunk)| {
                    run_block(table, coeffs, styles, goals, y0, scale, observer, b * LANES, chunk)
                }),
            }
        };
    }
    arms!(
        (1, 1),
        (1, 2),
        (1, 3),
        (1, 4),
        (1, 5),
        (1, 6),
        (1, 7),
        (1, 8),
        (2, 1),
        (2, 2),
        (2, 3),
        (2, 4),
        (2, 5),
        (2, 6),
        (2, 7),
        (2, 8),
        (3, 1),
        (3, 2),
        (3, 3),
        (3, 4),
        (3, 5),
        (3, 6),
        (3, 7),
        (3, 8),
        (4, 1),
        (4, 2),
        (4, 3),
        (4, 4),
        (4, 5),
        (4, 6),
        (4, 7),
        (4, 8),
        (5, 1),
        (5, 2),
        (5, 3),
        (5, 4),
        (5, 5),
        (5, 6),
        (5, 7),
        (5, 8),
        (6, 1),
        (6, 2),
        (6, 3),
        (6, 4),
        (6, 5),
        (6, 6),
        (6, 7),
        (6, 8),
        (7, 1),
        (7, 2),
        (7, 3),
        (7, 4),
        (7, 5),
        (7, 6),
        (7, 7),
        (7, 8)
    );
    Ok(out)
}

/// Like [`run`] for rollouts with their own tau (`taus.len() = n`): groups equal taus,
/// builds each group's table and coefficients from `model`, and restores input order.
#[allow(clippy::too_many_arguments)]
pub fn run_taus<O: BatchObserver>(
    model: &Model,
    dt: f64,
    steps: usize,
    taus: &[f64],
    styles: &[f32],
    goals: GoalSpec<'_>,
    y0: &[f32],
    observer: &O,
) -> Result<Vec<O::Output>> {
    let (dn, jn) = (model.dofs(), model.n_styles());
    let n = taus.len();
    if styles.len() != n * jn {
        return Err(Error::Dimension {
            what: "batch styles (n x J)".into(),
            expected: n * jn,
            got: styles.len(),
        });
    }
    if let Some(t) = taus.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(Error::invalid(
            "tau",
            format!("must be finite and > 0 s, got {t}"),
        ));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| taus[*a].total_cmp(&taus[*b]));
    let mut out = vec![O::Output::default(); n];
    let mut start = 0;
    while start < n {
        let tau = taus[order[start]];
        let end = start
            + order[start..]
                .iter()
                .take_while(|i| taus[**i] == tau)
                .count();
        let idx = &order[start..end];
        let table = PhaseTable::from_model(model, tau, dt, steps);
        let coeffs = model.constants.step(tau, dt)?.to_f32();
        let s: Vec<f32> = idx
            .iter()
            .flat_map(|i| styles[i * jn..(i + 1) * jn].iter().copied())
            .collect();
        let g_buf: Vec<f32>;
        let g = match goals {
            GoalSpec::Shared(g) => GoalSpec::Shared(g),
            GoalSpec::PerRollout(g) => {
                if g.len() != n * dn {
                    return Err(Error::Dimension {
                        what: "batch goals (n x D)".into(),
                        expected: n * dn,
                        got: g.len(),
                    });
                }
                g_buf = idx
                    .iter()
                    .flat_map(|i| g[i * dn..(i + 1) * dn].iter().copied())
                    .collect();
                GoalSpec::PerRollout(&g_buf)
            }
        };
        let res = run(&table, &coeffs, &s, g, y0, model.forcing_scale, observer)?;
        for (r, i) in res.into_iter().zip(idx) {
            out[*i] = r;
        }
        start = end;
    }
    Ok(out)
}
