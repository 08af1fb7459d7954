//! The CPU backend: the lane-parallel f32 batch integrator of [`crate::rollout::batch`]
//! (rayon over blocks of [`LANES`] rollouts) plus a scoring observer ([`observe`]).
//!
//! There is no integration loop here: [`crate::rollout::batch::run`] integrates (the f32
//! step of ARCHITECTURE.md, bit-identical to the f32 twin) and calls the observer with
//! the block's positions `y[d][lane]` at every sample; [`observe`] scores them as the
//! shader does. The `joint` measure `max_d |y_d(T) - g_d|` is taken here, from the final
//! positions, per rollout goal.
//!
//! **W1 on the affine form.** For the `joint` objective without an arm (final state only)
//! and one goal, [`FinalPath::Affine`] scores `q_T(s) = base + G s`
//! ([`crate::rollout::FinalAffine`], built once per call from the same f32 table and
//! coefficients in f64): O(J D) per rollout instead of O(T D J). The measure is
//! `max_d |q_T,d - g_d|` with `q_T` rounded to f32 (within f32 round-off of the
//! step-by-step path, not bit-equal); a rollout is flagged diverged when the step-by-step
//! path could overflow ([`crate::rollout::FinalAffine::may_overflow_f32`]).
//! [`FinalPath::Stepwise`] (the default of [`CpuEngine::new`], bit-identical to the twin
//! and the shader) stays the reference.
//!
//! Per-rollout tau: grouped by tau like the GPU engine ([`Problem::tau_groups`]).
//! [`CpuEngine::trajectories`] integrates the chosen rollouts with the f32 twin, which is
//! bit-identical to the batch integrator.

mod execute;
pub mod observe;
mod strike;

use rayon::prelude::*;

use self::execute::ExecObserver;
pub use self::observe::{
    clearance_f32, FinalObserver, Observed, ScoreObserver, ScoreState, WithFinal,
};
use super::{
    BackendInfo, Batch, Engine, ExecTables, Executed, Objective, PhaseTiming, Problem, Score,
    TauTables,
};
use crate::dmp::{ForcingScale, StepCoeffsF32};
use crate::engine::score::FLAG_DIVERGED;
use crate::rollout::batch::{self, GoalSpec, LANES};
use crate::rollout::twin::forcing_factors_f32;
use crate::rollout::{final_affine, twin_positions, PhaseTable};
use crate::Result;

fn phase_table(problem: &Problem, t: &TauTables) -> PhaseTable {
    PhaseTable {
        steps: problem.steps(),
        dofs: problem.dofs(),
        styles: problem.n_styles(),
        tau: t.tau,
        dt: problem.dt(),
        data: t.phase.clone(),
        x: t.x.clone(),
        offset_gain: t.offset_gain,
        z0: t.z0.clone(),
    }
}

fn coeffs(t: &TauTables) -> StepCoeffsF32 {
    let c = t.coeffs;
    StepCoeffsF32 {
        p00: c[0],
        p01: c[1],
        p10: c[2],
        p11: c[3],
        a0: c[4],
        a1: c[5],
        b0: c[6],
        b1: c[7],
    }
}

/// How the CPU engine scores final-state workloads (the `joint` objective, no arm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FinalPath {
    /// Step by step, bit-identical to the f32 twin and the shader (the reference).
    #[default]
    Stepwise,
    /// The affine form `q_T(s) = base + G s`, O(J D) per rollout (see the module docs).
    Affine,
}

/// The multi-threaded CPU backend (rayon's global pool).
#[derive(Debug, Default)]
pub struct CpuEngine {
    timing: PhaseTiming,
    final_path: FinalPath,
}

impl CpuEngine {
    /// A CPU engine on the global rayon pool (final states step by step).
    pub fn new() -> CpuEngine {
        CpuEngine::default()
    }

    /// A CPU engine that scores final-state workloads by `path`.
    pub fn with_final_path(path: FinalPath) -> CpuEngine {
        CpuEngine {
            final_path: path,
            ..CpuEngine::default()
        }
    }

    /// W1 on the affine form: `max_d |q_T,d(s) - g_d|` per style (see the module docs).
    fn score_final_affine(
        problem: &Problem,
        tables: &TauTables,
        styles: &[f32],
        scale: ForcingScale,
    ) -> Result<Vec<Score>> {
        let table = phase_table(problem, tables);
        let g = problem.goal();
        let kd = forcing_factors_f32(scale, problem.y0(), g);
        let fa = final_affine(&table, &coeffs(tables), problem.y0(), g, &kd)?;
        let (jn, dn) = (problem.n_styles(), problem.dofs());
        let time = problem.steps() as f32 * problem.dt() as f32;
        // f32 copies: the per-rollout sum runs in f32 like the engines (SIMD-friendly)
        let base: Vec<f32> = fa.base.iter().map(|&v| v as f32).collect();
        let gain: Vec<f32> = fa.gain.iter().map(|&v| v as f32).collect();
        Ok(styles
            .par_chunks(jn * LANES)
            .flat_map_iter(|blk| {
                blk.chunks_exact(jn).map(|s| {
                    let mut m = 0.0f32;
                    for d in 0..dn {
                        let row = &gain[d * jn..(d + 1) * jn];
                        let mut y = base[d];
                        for (a, b) in row.iter().zip(s) {
                            y += a * b;
                        }
                        m = m.max((y - g[d]).abs());
                    }
                    let diverged = fa.may_overflow_f32(s) || !m.is_finite();
                    Score {
                        measure: m,
                        time,
                        limit_margin: f32::INFINITY,
                        flags: if diverged { FLAG_DIVERGED } else { 0 },
                        axis: [0.0; 3],
                        pad: 0,
                    }
                })
            })
            .collect())
    }

    /// Scores rollouts sharing one tau (styles/goals already gathered).
    fn score_group(
        &self,
        problem: &Problem,
        tables: &TauTables,
        styles: &[f32],
        goals: Option<&[f32]>,
    ) -> Result<Vec<Score>> {
        let w1 = problem.chain().is_none() && matches!(problem.objective(), Objective::Joint);
        if w1 && goals.is_none() && self.final_path == FinalPath::Affine {
            let scale = if problem.goal_offset_scale() {
                ForcingScale::GoalOffset
            } else {
                ForcingScale::Unit
            };
            return CpuEngine::score_final_affine(problem, tables, styles, scale);
        }
        let table = phase_table(problem, tables);
        let c = coeffs(tables);
        let goal_spec = match goals {
            Some(g) => GoalSpec::PerRollout(g),
            None => GoalSpec::Shared(problem.goal()),
        };
        let scale = if problem.goal_offset_scale() {
            ForcingScale::GoalOffset
        } else {
            ForcingScale::Unit
        };
        let joint = matches!(problem.objective(), Objective::Joint);
        if !joint {
            // ball, strike, obstacle: the observer's score is the result
            let obs = ScoreObserver::new(problem);
            return batch::run(&table, &c, styles, goal_spec, problem.y0(), scale, &obs);
        }
        let observed = if w1 {
            let obs = FinalObserver {
                steps: problem.steps(),
                dt: problem.dt() as f32,
            };
            batch::run(&table, &c, styles, goal_spec, problem.y0(), scale, &obs)?
        } else {
            let obs = WithFinal {
                inner: ScoreObserver::new(problem),
                steps: problem.steps(),
            };
            batch::run(&table, &c, styles, goal_spec, problem.y0(), scale, &obs)?
        };
        let dn = problem.dofs();
        Ok(observed
            .par_iter()
            .enumerate()
            .map(|(i, o)| {
                let mut s = o.score;
                if joint {
                    let g = goals.map_or(problem.goal(), |g| &g[i * dn..(i + 1) * dn]);
                    s.measure = joint_measure(&o.y_final[..dn], g);
                }
                s
            })
            .collect())
    }
}

/// `max_d |y_d(T) - g_d|`, in d order (the `joint` measure).
fn joint_measure(y_final: &[f32], g: &[f32]) -> f32 {
    y_final[1..]
        .iter()
        .zip(&g[1..])
        .fold((y_final[0] - g[0]).abs(), |m, (y, g)| m.max((y - g).abs()))
}

impl CpuEngine {
    /// [`Engine::score_executed`] for rollouts sharing one tau (styles/goals gathered).
    fn executed_group(
        problem: &Problem,
        exec: &ExecTables,
        tables: &TauTables,
        styles: &[f32],
        goals: Option<&[f32]>,
    ) -> Result<Vec<Executed>> {
        let chain = problem
            .chain()
            .ok_or_else(|| crate::Error::invalid("execution", "the problem has no arm"))?;
        let table = phase_table(problem, tables);
        let goal_spec = match goals {
            Some(g) => GoalSpec::PerRollout(g),
            None => GoalSpec::Shared(problem.goal()),
        };
        let obs = ExecObserver::new(
            ScoreObserver::new(problem),
            exec,
            chain,
            tables.tau,
            problem.dt(),
            problem.steps(),
        );
        let out = batch::run(
            &table,
            &coeffs(tables),
            styles,
            goal_spec,
            problem.y0(),
            scale_of(problem),
            &obs,
        )?;
        let dn = problem.dofs();
        let joint = matches!(problem.objective(), Objective::Joint);
        Ok(out
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let mut x = o.executed;
                if joint {
                    let g = goals.map_or(problem.goal(), |g| &g[i * dn..(i + 1) * dn]);
                    x.score.measure = joint_measure(&o.y_final[..dn], g);
                }
                x
            })
            .collect())
    }
}

/// The forcing scale of a problem.
fn scale_of(problem: &Problem) -> ForcingScale {
    if problem.goal_offset_scale() {
        ForcingScale::GoalOffset
    } else {
        ForcingScale::Unit
    }
}

/// Runs `f` once per tau group of `batch` (once for the whole batch without per-rollout
/// tau) and scatters the results back into batch order.
fn by_tau<T: Clone + Default>(
    problem: &Problem,
    batch: &Batch<'_>,
    n: usize,
    mut f: impl FnMut(&TauTables, &[f32], Option<&[f32]>) -> Result<Vec<T>>,
) -> Result<Vec<T>> {
    let Some(groups) = problem.tau_groups(batch) else {
        return f(problem.tables(), batch.styles, batch.goals);
    };
    let mut out = vec![T::default(); n];
    let (j, d) = (problem.n_styles(), problem.dofs());
    for (tau, idx) in groups {
        let tables = problem.tables_for(tau)?;
        let s = gather(batch.styles, j, &idx);
        let g = batch.goals.map(|g| gather(g, d, &idx));
        for (r, &i) in f(&tables, &s, g.as_deref())?.into_iter().zip(&idx) {
            out[i as usize] = r;
        }
    }
    Ok(out)
}

fn gather(src: &[f32], width: usize, idx: &[u32]) -> Vec<f32> {
    idx.iter()
        .flat_map(|&i| {
            src[i as usize * width..(i as usize + 1) * width]
                .iter()
                .copied()
        })
        .collect()
}

impl Engine for CpuEngine {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: format!(
                "{} threads, {LANES} f32 lanes{}",
                rayon::current_num_threads(),
                if self.final_path == FinalPath::Affine {
                    ", affine final state"
                } else {
                    ""
                }
            ),
            device_type: "Cpu".into(),
        }
    }

    fn score(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Score>> {
        let t0 = std::time::Instant::now();
        let n = problem.check_batch(batch)?;
        let out = by_tau(problem, batch, n, |t, s, g| {
            self.score_group(problem, t, s, g)
        })?;
        self.timing = PhaseTiming {
            dispatch: t0.elapsed().as_secs_f64(),
            ..Default::default()
        };
        Ok(out)
    }

    fn timing(&self) -> PhaseTiming {
        self.timing
    }

    fn score_executed(&mut self, problem: &Problem, batch: &Batch<'_>) -> Result<Vec<Executed>> {
        let t0 = std::time::Instant::now();
        let n = problem.check_batch(batch)?;
        let exec = problem.execution().ok_or_else(|| {
            crate::Error::invalid("execution", "the problem observes no execution")
        })?;
        let out = by_tau(problem, batch, n, |t, s, g| {
            CpuEngine::executed_group(problem, exec, t, s, g)
        })?;
        self.timing = PhaseTiming {
            dispatch: t0.elapsed().as_secs_f64(),
            ..Default::default()
        };
        Ok(out)
    }

    fn trajectories(
        &mut self,
        problem: &Problem,
        batch: &Batch<'_>,
        which: &[usize],
    ) -> Result<Vec<Vec<f32>>> {
        problem.check_trajectories(batch, which)?;
        let (j, d) = (problem.n_styles(), problem.dofs());
        let scale = if problem.goal_offset_scale() {
            ForcingScale::GoalOffset
        } else {
            ForcingScale::Unit
        };
        let mut out = Vec::with_capacity(which.len());
        for &w in which {
            let tau = batch.taus.map_or(problem.setup().tau as f32, |t| t[w]);
            let tables = problem.tables_for(tau)?;
            let table = phase_table(problem, &tables);
            let s = &batch.styles[w * j..(w + 1) * j];
            let g = batch
                .goals
                .map_or(problem.goal(), |g| &g[w * d..(w + 1) * d]);
            let kd = forcing_factors_f32(scale, problem.y0(), g);
            let mut y = vec![0.0f32; (problem.steps() + 1) * d];
            // the f32 twin: bit-identical to the batch integrator
            twin_positions(&table, &coeffs(&tables), s, g, problem.y0(), &kd, &mut y);
            out.push(y);
        }
        Ok(out)
    }
}
