//! Everything a batch of rollouts needs, pre-tabulated in f32 once per problem.
//!
//! A [`Problem`] fixes the model (D DoFs, J style dimensions), the rollout setup
//! (`y0`, default goal `g`, `tau`, `dt`, `steps`), the arm (its z-form chain and joint
//! limits, when the target is in task space) and the [`Objective`]. From them it
//! tabulates, in f64 and stored as f32 (ARCHITECTURE.md, "The integrator"):
//!
//! * the phase table `B[k][d][j] = x_k sum_i psi_i(x_k) w_dji / sum_i psi_i(x_k)`,
//!   `x_k = exp(-alpha_x k dt / tau)`, row-major `[k][d][j]`, `k = 0..=steps`;
//! * the FOH step coefficients `p00 p01 p10 p11 a0 a1 b0 b1` of
//!   `[e, z]_{k+1} = Phi [e, z]_k + (G0 - G1) f_k + G1 f_{k+1}`;
//! * the chain `F_0 .. F_{n-1}, F_tip` and the limits `lo_d, hi_d` (unlimited joints get
//!   `-BIG/+BIG`, `BIG = 3e38`, so every backend reports `+inf` for them);
//! * the target ([`Objective`]) and, for a ball, the sample window `k_lo..=k_hi`;
//! * for a strike ([`crate::engine::StrikeSpec`]), the ball per sample,
//!   `ball_k = track.position(k dt)` in f64 stored as f32 `[x, y, z, valid]`
//!   (`valid = 1`, or `0` where a predicted track has no position: such samples and the
//!   segments touching them never count), `k = 0..=steps` ([`Problem::ball_table`]); and
//!   the racket axis turned by the tip frame's fixed rotation, `a' = F_tip.R axis`
//!   (`axis` normalised in f64, `F_tip.R` the f32 chain's entries taken exactly in f64,
//!   the product rounded to f32; [`Problem::racket_axis`]), so that the world axis at a
//!   sample is `R_{n-1} a'` with `R_{n-1}` the FK's rotation right after the last joint.
//!
//! Both tables depend on `tau`. A [`Batch`] may carry a `tau` per rollout; engines then
//! **group the rollouts by tau** (bitwise-equal f32 values) and retabulate once per
//! distinct tau through [`Problem::tables_for`] (cost `O(steps * D * J * N)` per distinct
//! tau on the CPU, independent of the group's size). This keeps the per-step kernel as
//! cheap as the shared-tau case; a batch where every rollout has its own tau pays one
//! table per rollout, which is documented rather than hidden.

use std::sync::Arc;

use super::execution::ExecTables;
use crate::arm::{Arm, ZChainF32};
use crate::dmp::DmpForm;
use crate::dmp::ForcingScale;
use crate::model::Model;
use crate::task::Target;
use crate::{Error, Result};

mod check;

use super::objective::Objective;
use super::tables::model_tabulator;
pub use super::tables::{Tabulator, TauTables};
pub use check::ball_window;

/// Sentinel for "unlimited" joint limits and "nothing found yet" (finite, so that
/// finite-math shader compilers cannot fold it away). Results `>= 1e38` are reported as `+inf`.
pub const BIG: f32 = 3.0e38;

pub use crate::rollout::RolloutSetup;

/// The arm as the engines see it: the f32 z-form chain (`F_0 .. F_{n-1}, F_tip`, elbow
/// joint) and the joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainF32 {
    /// The chain in f32 (shared with the CPU lane FK).
    pub zchain: ZChainF32,
    /// Lower joint limits, rad (`-BIG`: unlimited).
    pub lo: Vec<f32>,
    /// Upper joint limits, rad (`+BIG`: unlimited).
    pub hi: Vec<f32>,
}

impl ChainF32 {
    /// The engines' view of an arm: f32 chain, limits clamped to `[-BIG, BIG]`
    /// (continuous joints, with infinite limits, become `-BIG/+BIG`).
    pub fn from_arm(arm: &Arm) -> ChainF32 {
        let clamp = |v: f64| (v.clamp(-(BIG as f64), BIG as f64)) as f32;
        ChainF32 {
            zchain: arm.zchain_f32(),
            lo: arm.limits().iter().map(|l| clamp(l.0)).collect(),
            hi: arm.limits().iter().map(|l| clamp(l.1)).collect(),
        }
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.zchain.fixed.len().saturating_sub(1)
    }

    /// Elbow joint index.
    pub fn elbow(&self) -> usize {
        self.zchain.elbow
    }
}

/// A scoring problem: everything a batch needs, in f32.
#[derive(Clone)]
pub struct Problem {
    dofs: usize,
    n_styles: usize,
    setup: RolloutSetup,
    y0: Vec<f32>,
    goal: Vec<f32>,
    goal_offset_scale: bool,
    tables: TauTables,
    tabulator: Tabulator,
    chain: Option<ChainF32>,
    objective: Objective,
    k_window: (u32, u32),
    ball_table: Vec<[f32; 4]>,
    racket_axis: [f32; 3],
    gains: Option<(f64, f64, DmpForm)>,
    exec: Option<Arc<ExecTables>>,
}

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem")
            .field("dofs", &self.dofs)
            .field("n_styles", &self.n_styles)
            .field("setup", &self.setup)
            .field("goal_offset_scale", &self.goal_offset_scale)
            .field("objective", &self.objective)
            .field("chain", &self.chain)
            .finish_non_exhaustive()
    }
}

/// The largest DoF count the engines support (shader register arrays).
pub const MAX_DOFS: usize = 8;
/// The largest number of steps (sample indices stay exact in f32).
pub const MAX_STEPS: usize = 1 << 24;
/// The largest style dimension the engines support.
pub const MAX_STYLES: usize = 16;

/// `z0_d = (tau * v0_d) as f32` (zeros when `v0` is empty: at rest), the start state of
/// every engine for a rollout of temporal scale `tau`.
fn start_z_f32(v0: &[f64], tau: f64, dofs: usize) -> Vec<f32> {
    if v0.is_empty() {
        vec![0.0; dofs]
    } else {
        v0.iter().map(|v| (tau * v) as f32).collect()
    }
}

impl Problem {
    /// The problem of rolling out `model` from `setup`, on `arm` (needed for ball and
    /// obstacle objectives; for `Joint` it adds the joint-limit margin), scored by
    /// `objective`. Tabulates the phase table and step coefficients for `setup.tau`
    /// (and keeps a copy of the model to retabulate for per-rollout taus).
    pub fn new(
        model: &Model,
        arm: Option<&Arm>,
        objective: Objective,
        setup: RolloutSetup,
    ) -> Result<Problem> {
        // validates alpha_z, beta_z, tau, dt once, with a clear error
        model.constants.step(setup.tau, setup.dt)?;
        // the start velocity: its length, values, and none in the paper form
        crate::rollout::start_z(model, &setup.v0, setup.tau)?;
        let tabulator = model_tabulator(model, setup.dt, setup.steps);
        let scaled = model.forcing_scale != ForcingScale::Unit;
        let c = &model.constants;
        let gains = Some((c.alpha_z, c.beta_z, c.form));
        Problem::from_parts(
            model.dofs(),
            model.n_styles(),
            setup,
            scaled,
            tabulator,
            arm.map(ChainF32::from_arm),
            objective,
        )
        .map(|p| Problem { gains, ..p })
    }

    /// This problem with the execution measures of `arm`'s [`crate::arm::Execution`]
    /// observed in the engines ([`crate::engine::execution`]; `target` gives the
    /// obstacle box). Needs the model's gains (a problem made by [`Problem::new`]), an
    /// arm on the problem with the same joints, and the acceleration form.
    pub fn with_execution(self, arm: &Arm, target: Option<&Target>) -> Result<Problem> {
        let gains = self.gains.ok_or_else(|| {
            Error::invalid(
                "execution",
                "a problem from parts has no model gains (use Problem::new)",
            )
        })?;
        let tables = ExecTables::new(arm, target, gains)?;
        self.with_exec_tables(tables)
    }

    /// This problem with given execution tables (checked against the problem's arm).
    pub fn with_exec_tables(mut self, tables: ExecTables) -> Result<Problem> {
        let Some(c) = &self.chain else {
            return Err(Error::invalid("execution", "the problem has no arm"));
        };
        check::exec(&tables, c)?;
        self.exec = Some(Arc::new(tables));
        Ok(self)
    }

    /// The execution tables, when the engines observe the execution measures.
    pub fn execution(&self) -> Option<&ExecTables> {
        self.exec.as_deref()
    }

    /// Builds a problem from its parts (the low-level constructor behind `Problem::new`).
    ///
    /// `tabulator(tau)` must return the phase table (`(steps + 1) * dofs * n_styles`
    /// values) and step coefficients for that tau; it is called once here for
    /// `setup.tau` and again by engines for per-rollout taus. `goal_offset_scale`
    /// selects `k_d = g_d - y0_d` instead of `k_d = 1`.
    pub fn from_parts(
        dofs: usize,
        n_styles: usize,
        setup: RolloutSetup,
        goal_offset_scale: bool,
        tabulator: Tabulator,
        chain: Option<ChainF32>,
        objective: Objective,
    ) -> Result<Problem> {
        check::setup(dofs, n_styles, &setup)?;
        if let Some(c) = &chain {
            check::chain(c, dofs)?;
        }
        let (k_window, ball_table, racket_axis) =
            check::objective(&objective, chain.as_ref(), &setup)?;
        let mut tables = tabulator(setup.tau)?;
        tables.z0 = start_z_f32(&setup.v0, setup.tau, dofs);
        let expect = (setup.steps + 1) * dofs * n_styles;
        if tables.phase.len() != expect || tables.x.len() != setup.steps + 1 {
            return Err(Error::Dimension {
                what: "phase table (B and x)".into(),
                expected: expect + setup.steps + 1,
                got: tables.phase.len() + tables.x.len(),
            });
        }
        let y0 = setup.y0.iter().map(|&v| v as f32).collect();
        let goal = setup.goal.iter().map(|&v| v as f32).collect();
        Ok(Problem {
            dofs,
            n_styles,
            setup,
            y0,
            goal,
            goal_offset_scale,
            tables,
            tabulator,
            chain,
            objective,
            k_window,
            ball_table,
            racket_axis,
            gains: None,
            exec: None,
        })
    }

    /// DoFs D.
    pub fn dofs(&self) -> usize {
        self.dofs
    }
    /// Style dimension J.
    pub fn n_styles(&self) -> usize {
        self.n_styles
    }
    /// Steps T (samples `0..=T`).
    pub fn steps(&self) -> usize {
        self.setup.steps
    }
    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.setup.dt
    }
    /// The setup this problem was built from.
    pub fn setup(&self) -> &RolloutSetup {
        &self.setup
    }
    /// `y0` in f32.
    pub fn y0(&self) -> &[f32] {
        &self.y0
    }
    /// Default goal in f32.
    pub fn goal(&self) -> &[f32] {
        &self.goal
    }
    /// Whether `k_d = g_d - y0_d` (else 1).
    pub fn goal_offset_scale(&self) -> bool {
        self.goal_offset_scale
    }
    /// The tables for the setup's tau.
    pub fn tables(&self) -> &TauTables {
        &self.tables
    }
    /// The arm, when the objective needs one (or one was given).
    pub fn chain(&self) -> Option<&ChainF32> {
        self.chain.as_ref()
    }
    /// The objective.
    pub fn objective(&self) -> &Objective {
        &self.objective
    }
    /// Ball: the scored sample range `k_lo..=k_hi` (empty when `k_lo > k_hi`); else `0..=steps`.
    pub fn k_window(&self) -> (u32, u32) {
        self.k_window
    }

    /// Strike: the ball per sample `[x, y, z, valid]`, `k = 0..=steps` (see the module
    /// docs); empty for every other objective.
    pub fn ball_table(&self) -> &[[f32; 4]] {
        &self.ball_table
    }
    /// Strike: the racket axis in the frame right after the last joint,
    /// `a' = F_tip.R axis` (see the module docs); zero for every other objective.
    pub fn racket_axis(&self) -> [f32; 3] {
        self.racket_axis
    }

    /// The tables for `tau` (the setup's own when bitwise equal in f32, else retabulated).
    pub fn tables_for(&self, tau: f32) -> Result<std::borrow::Cow<'_, TauTables>> {
        if tau.to_bits() == (self.setup.tau as f32).to_bits() {
            return Ok(std::borrow::Cow::Borrowed(&self.tables));
        }
        if !(tau.is_finite() && tau > 0.0) {
            return Err(Error::invalid(
                "tau",
                format!("{tau} (expected a finite tau > 0)"),
            ));
        }
        let mut t = (self.tabulator)(tau as f64)?;
        t.z0 = start_z_f32(&self.setup.v0, tau as f64, self.dofs);
        if t.phase.len() != self.tables.phase.len() {
            return Err(Error::Dimension {
                what: "phase table".into(),
                expected: self.tables.phase.len(),
                got: t.phase.len(),
            });
        }
        Ok(std::borrow::Cow::Owned(t))
    }

    /// [`Problem::check_batch`], and that every index of `which` names a rollout of it
    /// (the arguments of `Engine::trajectories`).
    pub fn check_trajectories(&self, batch: &Batch<'_>, which: &[usize]) -> Result<()> {
        let n = self.check_batch(batch)?;
        match which.iter().find(|&&w| w >= n) {
            Some(&bad) => Err(Error::invalid(
                "trajectory index",
                format!("rollout {bad} of a batch of {n}"),
            )),
            None => Ok(()),
        }
    }

    /// Checks a batch against this problem and returns its number of rollouts.
    pub fn check_batch(&self, batch: &Batch<'_>) -> Result<usize> {
        let j = self.n_styles;
        if !batch.styles.len().is_multiple_of(j) {
            return Err(Error::invalid(
                "styles",
                format!(
                    "{} values is not a multiple of the style dimension {j}",
                    batch.styles.len()
                ),
            ));
        }
        let n = batch.styles.len() / j;
        if let Some(g) = batch.goals {
            if g.len() != n * self.dofs {
                return Err(Error::Dimension {
                    what: "per-rollout goals (n * D)".into(),
                    expected: n * self.dofs,
                    got: g.len(),
                });
            }
            if let Some(i) = g.iter().position(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    "goals",
                    format!(
                        "rollout {} DoF {}: {} is not finite",
                        i / self.dofs,
                        i % self.dofs,
                        g[i]
                    ),
                ));
            }
        }
        if let Some(t) = batch.taus {
            if t.len() != n {
                return Err(Error::Dimension {
                    what: "per-rollout tau".into(),
                    expected: n,
                    got: t.len(),
                });
            }
            if let Some(i) = t.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::invalid(
                    "taus",
                    format!("rollout {i}: tau {} (expected finite > 0)", t[i]),
                ));
            }
        }
        Ok(n)
    }

    /// Splits a batch's rollouts into groups of equal tau: `(tau, indices)`; `None` when
    /// the batch has no per-rollout tau (one group: all rollouts, in order).
    pub fn tau_groups(&self, batch: &Batch<'_>) -> Option<Vec<(f32, Vec<u32>)>> {
        let taus = batch.taus?;
        let mut map: std::collections::BTreeMap<u32, Vec<u32>> = std::collections::BTreeMap::new();
        for (i, t) in taus.iter().enumerate() {
            map.entry(t.to_bits()).or_default().push(i as u32);
        }
        Some(
            map.into_iter()
                .map(|(b, v)| (f32::from_bits(b), v))
                .collect(),
        )
    }
}

/// A batch of styles, optionally with per-rollout goals and tau.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    /// Styles, row-major `n x J`.
    pub styles: &'a [f32],
    /// Per-rollout goals, row-major `n x D` (else the problem's goal).
    pub goals: Option<&'a [f32]>,
    /// Per-rollout tau, `n` values (else the problem's tau).
    pub taus: Option<&'a [f32]>,
}

impl<'a> Batch<'a> {
    /// A batch of styles with the problem's goal and tau.
    pub fn new(styles: &'a [f32]) -> Batch<'a> {
        Batch {
            styles,
            goals: None,
            taus: None,
        }
    }
}
