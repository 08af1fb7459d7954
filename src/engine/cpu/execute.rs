//! The CPU lanes' execution observer: the task score of [`ScoreObserver`] (unchanged, bit
//! for bit) plus the execution measures of [`crate::engine::execution`], from the
//! integrator's state `e`, `z`, `f` at every sample (the batch integrator's `STATE`
//! hand-over). Rates run on the 16 lanes at once; the body frames and distances run lane
//! by lane on [`crate::engine::execution::geometry`] (the shader's per-invocation code).

#![allow(clippy::needless_range_loop)] // lane loops index several arrays in lockstep

use super::observe::{ScoreObserver, ScoreState};
use crate::arm::fk_lanes::sincos;
use crate::engine::execution::geometry::{self, BodyFrames, Placed};
use crate::engine::execution::{reported, ExecScore, ExecTables, Executed, UNSET};
use crate::engine::problem::{ChainF32, MAX_DOFS as MAXD};
use crate::rollout::batch::{BatchObserver, LANES};

type W = wide::f32x16;

/// The task observer plus the execution measures (see the module docs).
#[derive(Debug, Clone)]
pub struct ExecObserver<'a> {
    inner: ScoreObserver<'a>,
    tables: &'a ExecTables,
    chain: &'a ChainF32,
    tau: f32,
    tt: f32,
    dt: f32,
    steps: usize,
}

impl<'a> ExecObserver<'a> {
    /// The observer for tables of temporal scale `tau` (f64, rounded once).
    pub fn new(
        inner: ScoreObserver<'a>,
        tables: &'a ExecTables,
        chain: &'a ChainF32,
        tau: f64,
        dt: f64,
        steps: usize,
    ) -> Self {
        let tau = tau as f32;
        ExecObserver {
            inner,
            tables,
            chain,
            tau,
            tt: tau * tau,
            dt: dt as f32,
            steps,
        }
    }
}

/// Per-block running values of the execution measures.
#[derive(Debug, Clone)]
pub struct ExecState {
    task: ScoreState,
    peak: [[W; MAXD]; 3],
    prev_a: [W; MAXD],
    self_d: [f32; LANES],
    self_pair: [u32; LANES],
    self_k: [u32; LANES],
    clr: [f32; LANES],
    clr_link: [u32; LANES],
    clr_k: [u32; LANES],
    placed: Vec<Placed>,
    y_final: [[f32; LANES]; MAXD],
}

/// One rollout's output: the score and observation, and `y_d(T)` (for the `joint`
/// measure, which the engine takes per goal).
#[derive(Debug, Clone, Copy, Default)]
pub struct ExecOut {
    /// Score and execution measures.
    pub executed: Executed,
    /// `y_d(T)`.
    pub y_final: [f32; MAXD],
}

impl ExecObserver<'_> {
    /// Rates of one sample on all lanes (module docs of [`crate::engine::execution`]).
    #[inline(always)]
    fn rates(&self, st: &mut ExecState, k: usize, e: &[W], z: &[W], f: &[W]) {
        let (tau, tt, dt) = (W::splat(self.tau), W::splat(self.tt), W::splat(self.dt));
        let (az, nbz) = (
            W::splat(self.tables.alpha_z),
            W::splat(self.tables.neg_beta_z),
        );
        for d in 0..e.len() {
            let v = z[d] / tau;
            let a = (az * (nbz * e[d] - z[d]) + f[d]) / tt;
            st.peak[0][d] = st.peak[0][d].max(v.abs());
            st.peak[1][d] = st.peak[1][d].max(a.abs());
            if k >= 1 {
                let j = (a - st.prev_a[d]) / dt;
                st.peak[2][d] = st.peak[2][d].max(j.abs());
            }
            st.prev_a[d] = a;
        }
    }

    /// Distances of one sample, lane by lane.
    fn distances(&self, st: &mut ExecState, k: usize, y: &[[f32; LANES]]) {
        let t = self.tables;
        let n = y.len();
        let mut sc = [[(0.0f32, 0.0f32); LANES]; MAXD];
        for d in 0..n {
            let (s, c) = sincos(W::from(y[d]));
            let (s, c) = (s.to_array(), c.to_array());
            for l in 0..LANES {
                sc[d][l] = (s[l], c[l]);
            }
        }
        for l in 0..LANES {
            let q: [(f32, f32); MAXD] = std::array::from_fn(|d| sc[d][l]);
            let frames = BodyFrames::new(&self.chain.zchain, &q[..n]);
            geometry::place_all(&frames, &t.shapes, &t.ranges, &mut st.placed);
            if !t.pairs.is_empty() {
                let (d, p) = geometry::closest_pair(&st.placed, &t.ranges, &t.pairs);
                if d < st.self_d[l] {
                    (st.self_d[l], st.self_pair[l], st.self_k[l]) = (d, p, k as u32);
                }
            }
            if let Some((lo, hi)) = t.obstacle {
                let (d, i) = geometry::closest_link(&st.placed, &t.ranges, lo, hi);
                if d < st.clr[l] {
                    (st.clr[l], st.clr_link[l], st.clr_k[l]) = (d, i, k as u32);
                }
            }
        }
    }
}

impl BatchObserver for ExecObserver<'_> {
    type State = ExecState;
    type Output = ExecOut;
    const STATE: bool = true;

    fn init(&self, lanes: usize) -> ExecState {
        let zero = W::splat(0.0);
        ExecState {
            task: self.inner.init(lanes),
            peak: [[zero; MAXD]; 3],
            prev_a: [zero; MAXD],
            self_d: [UNSET; LANES],
            self_pair: [u32::MAX; LANES],
            self_k: [0; LANES],
            clr: [UNSET; LANES],
            clr_link: [u32::MAX; LANES],
            clr_k: [0; LANES],
            placed: vec![Placed::default(); self.tables.shapes.len()],
            y_final: [[0.0; LANES]; MAXD],
        }
    }

    fn observe(&self, st: &mut ExecState, k: usize, y: &[[f32; LANES]]) {
        // STATE is true: the integrator calls observe_state
        self.inner.observe(&mut st.task, k, y);
    }

    #[inline]
    fn observe_state(
        &self,
        st: &mut ExecState,
        k: usize,
        y: &[[f32; LANES]],
        e: &[W],
        z: &[W],
        f: &[W],
    ) {
        self.inner.observe(&mut st.task, k, y);
        if k == self.steps {
            st.y_final[..y.len()].copy_from_slice(y);
        }
        self.rates(st, k, e, z, f);
        if self.tables.has_distances() {
            self.distances(st, k, y);
        }
    }

    fn finish(&self, st: ExecState, out: &mut [ExecOut]) {
        let mut scores = [crate::engine::Score::default(); LANES];
        let n = out.len().min(LANES);
        self.inner.finish(st.task, &mut scores[..n]);
        let peaks = st.peak.map(|q| q.map(|v| v.to_array()));
        for (l, o) in out.iter_mut().enumerate().take(n) {
            let mut x = ExecScore::default();
            for d in 0..MAXD {
                x.velocity[d] = peaks[0][d][l];
                x.acceleration[d] = peaks[1][d][l];
                x.jerk[d] = peaks[2][d][l];
            }
            x.self_distance = reported(st.self_d[l]);
            x.self_pair = st.self_pair[l];
            x.self_step = st.self_k[l];
            x.clearance = reported(st.clr[l]);
            x.clearance_link = st.clr_link[l];
            x.clearance_step = st.clr_k[l];
            *o = ExecOut {
                executed: Executed {
                    score: scores[l],
                    exec: x,
                },
                y_final: std::array::from_fn(|d| st.y_final[d][l]),
            };
        }
    }
}
