//! The shared search: many ball targets under one situation share one cover table, so a
//! ball costs a scan of the table and a polish, not tens of thousands of rollouts.
//!
//! At a fixed start `y0`, goal `g` and `tau` the rollout is exactly affine in the style,
//! `q_k(s) = base_k + gain_k s` ([`crate::rollout::affine`]). The cover styles are the same
//! for every ball (the same Owen-scrambled Sobol points over the same region as the
//! sweep's cover, [`super::cover`], plus the demonstrations' own styles), so their tips are
//! computed once per situation, on the f64 path, and kept as f32:
//!
//! ```text
//! table (once):  tip_ik   = FK(q_k(s_i))                     i < N styles, k <= T samples
//!                margin_i = min_k min_d min(q_kd - lo_d, hi_d - q_kd)
//!                n_i      = |L^-1 (s_i - mu)|                 (naturalness)
//! per ball c:    miss_i   = min_{k in window} |tip_ik - c|
//!                cost_i   = miss_i + W_LIMIT max(0, -margin_i) + W_NAT n_i   (objective::cost)
//!                near_i   = n_i + miss_i / NEAR_SCALE
//! ```
//!
//! The search per ball, from the scan:
//!
//! 1. the cheapest style by `cost_i` (the sweep's best cover style) is polished by
//!    Gauss-Newton ([`super::polish::polish_ball`]): the closest approach, reported when
//!    nothing hits; from that hit the most natural hit
//!    ([`super::natural_hit::most_natural_hit`]);
//! 2. from each of the `K` best distinct styles by `near_i` (natural styles that pass
//!    near the ball, within the joint limits) the most natural hit directly: its
//!    restoration phase moves the style onto the hit set by the smallest whitened step,
//!    then along it towards the demonstrations' mean. This takes the place of the sweep's
//!    refine stage (cross-entropy draws scored by the engine) and finds more natural hits:
//!    on 100 balls over the swing set's hitting region, the same 93 met as the sweep, with
//!    median naturalness 1.14 against the sweep's 1.94, none more than 10 % less natural
//!    (BENCHMARKS.md);
//! 3. every candidate is measured and ranked on the f64 reference path ([`super::rank`]),
//!    so the reported measures are exact as in the sweep.
//!
//! One ball never depends on another: its answer is the same whatever else the run holds.
//!
//! Cost per ball: `N ceil((w + 1) / 16)` box distances for a window of `w + 1` samples
//! (one per style and 16-sample block, vectorised over the styles), the exact
//! `w + 1` squared distances only for the styles that reach the front of the order
//! ([`SharedCover::starts`]), then `K + 1` searches; the table costs
//! `N (T + 1)` f64 FK evaluations, once per situation. The sweep's stages per ball are
//! `shared-cover` (the table's styles scored by the scan) and `polish`.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use rayon::prelude::*;

use super::cem::Candidate;
use super::lowdisc::Sobol;
use super::natural_hit::{self, HitOptions, HitProblem};
use super::objective::{W_LIMIT, W_NAT};
use super::polish::polish_ball_seeded;
use super::rank;
use super::region::Region;
use super::report::{Found, StageReport, SweepResult};
use super::{unreachable_reason, SweepConfig};
use crate::arm::Arm;
use crate::engine::{BackendInfo, RolloutSetup};
use crate::model::Model;
use crate::rollout::{self, AffineRollout};
use crate::task::{Ball, Naturalness, Target};
use crate::{Error, Result};

/// Miss that weighs as much as one unit of naturalness in the second set of starts, m.
pub const NEAR_SCALE: f64 = 0.01;

/// The stage name of the table scan.
pub const STAGE_SHARED: &str = "shared-cover";

/// Samples per tip box of the table ([`SharedCover::starts`]' lower bounds).
const TIP_BLOCK: usize = 16;

/// Indices in increasing order of an exact key (ties by index), from lower bounds of it:
/// a min-heap of `(key, index, exact)`; a popped bound is replaced by its exact key, a
/// popped exact key is next, since every other entry's key is a lower bound of its own
/// exact one. Non-finite keys are left out.
struct LazyOrder {
    heap: std::collections::BinaryHeap<std::cmp::Reverse<(Key, usize, bool)>>,
}

/// An f64 ordered by `total_cmp` (the keys here are never NaN).
#[derive(Clone, Copy, PartialEq)]
struct Key(f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl LazyOrder {
    fn new(bounds: impl Iterator<Item = (f64, usize)>) -> LazyOrder {
        LazyOrder {
            heap: bounds
                .filter(|(k, _)| k.is_finite())
                .map(|(k, i)| std::cmp::Reverse((Key(k), i, false)))
                .collect(),
        }
    }

    /// The next index, `exact(i)` giving index `i`'s exact key (never below its bound).
    fn next(&mut self, mut exact: impl FnMut(usize) -> f64) -> Option<usize> {
        while let Some(std::cmp::Reverse((_, i, is_exact))) = self.heap.pop() {
            if is_exact {
                return Some(i);
            }
            let k = exact(i);
            if k.is_finite() {
                self.heap.push(std::cmp::Reverse((Key(k), i, true)));
            }
        }
        None
    }
}

/// The polish starts of one ball ([`SharedCover::starts`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Starts {
    /// The cheapest style by `cost_i` (the first on ties), if any is finite.
    pub best: Option<Candidate>,
    /// The `K` best distinct styles by `near_i` (within the limits).
    pub near: Vec<Candidate>,
}

/// The cover table of one situation (see the module docs).
pub struct SharedCover {
    setup: RolloutSetup,
    positions: AffineRollout,
    /// `positions`' bounds on the table's arm, shared by every ball's searches.
    bounds: natural_hit::LimitBounds,
    velocities: Option<AffineRollout>,
    /// The f64 reference rollout's basis forcing for the situation (for the ranking).
    basis: rollout::ReferenceBasis,
    region: Region,
    stats: Naturalness,
    /// J.
    styles_dim: usize,
    /// `[i][j]`, the f32 values the engines would see, widened.
    styles: Vec<f64>,
    nat: Vec<f64>,
    margin: Vec<f64>,
    /// Samples per style, `T + 1`.
    samples: usize,
    /// `[i][k]` per axis.
    tip_x: Vec<f32>,
    tip_y: Vec<f32>,
    tip_z: Vec<f32>,
    /// `[a][b][i]`: the box of style `i`'s tips over block `b` ([`TIP_BLOCK`] samples),
    /// `a` = lo_x, lo_y, lo_z, hi_x, hi_y, hi_z (block-major, so a ball's bound runs over
    /// the styles in SIMD lanes), for a lower bound of its miss.
    boxes: [Vec<f32>; 6],
    /// Seconds the table took.
    seconds: f64,
}

impl std::fmt::Debug for SharedCover {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SharedCover")
            .field("styles", &self.len())
            .field("samples", &self.samples)
            .field("setup", &self.setup)
            .finish_non_exhaustive()
    }
}

impl SharedCover {
    /// The table for `model` (DoFs in the arm's order) on `arm` under `setup`: the first
    /// `samples` cover styles of `cfg`'s seed and region, then (with `cfg.warm_start`) the
    /// demonstrations' styles. `with_velocity` also builds the affine joint velocities
    /// (needed by balls with a hit-velocity constraint; built on first need otherwise).
    pub fn new(
        model: &Model,
        arm: &Arm,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
        samples: usize,
        with_velocity: bool,
    ) -> Result<SharedCover> {
        cfg.validate()?;
        let t = Instant::now();
        if arm.dof() != model.dofs() {
            return Err(Error::Dimension {
                what: "arm joints (must equal the model's DoFs)".into(),
                expected: model.dofs(),
                got: arm.dof(),
            });
        }
        if samples == 0 || samples > cfg.samples.max(1) {
            return Err(Error::invalid(
                "shared cover samples",
                format!("must be in 1..={}, got {samples}", cfg.samples),
            ));
        }
        let j = model.n_styles();
        let demo_styles: Vec<f64> = model.styles.iter().flatten().copied().collect();
        let region = Region::from_styles(&demo_styles, j, cfg.growth)?;
        let stats = Naturalness::from_styles(&model.styles)?;
        let positions = rollout::AffineRollout::positions(model, setup)?;
        let velocities = if with_velocity {
            Some(rollout::AffineRollout::velocities(model, setup)?)
        } else {
            None
        };
        let sobol = Sobol::new(j, cfg.seed)?;
        let n_warm = if cfg.warm_start {
            model.styles.len()
        } else {
            0
        };
        let n = samples + n_warm;
        let mut styles = vec![0.0; n * j];
        {
            let (mut u, mut s) = (vec![0.0; j], vec![0.0; j]);
            for i in 0..samples {
                sobol.point(i as u32, &mut u);
                region.map_unit(&u, &mut s);
                for k in 0..j {
                    styles[i * j + k] = s[k] as f32 as f64;
                }
            }
            for (m, st) in model.styles.iter().take(n_warm).enumerate() {
                for k in 0..j {
                    styles[(samples + m) * j + k] = st[k] as f32 as f64;
                }
            }
        }
        let nat: Vec<f64> = styles.chunks_exact(j).map(|s| stats.distance(s)).collect();
        let ns = setup.steps + 1;
        let dn = positions.dofs;
        let limits = arm.limits();
        // Per style: (margin, tips [axis][k]).
        let rows: Vec<(f64, Vec<f32>)> = styles
            .par_chunks_exact(j)
            .map(|s| {
                let mut q = vec![0.0; dn];
                let mut tips = vec![0f32; 3 * ns];
                let mut margin = f64::INFINITY;
                for k in 0..ns {
                    for d in 0..dn {
                        let g = &positions.gain[(k * dn + d) * j..(k * dn + d + 1) * j];
                        q[d] = positions.base[k * dn + d]
                            + g.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
                    }
                    let m = crate::arm::limit_margin(limits, &q);
                    margin = if m.is_nan() { f64::NAN } else { margin.min(m) };
                    let p = arm.fk(&q).tip;
                    tips[k] = p[0] as f32;
                    tips[ns + k] = p[1] as f32;
                    tips[2 * ns + k] = p[2] as f32;
                }
                (margin, tips)
            })
            .collect();
        let mut tip_x = Vec::with_capacity(n * ns);
        let mut tip_y = Vec::with_capacity(n * ns);
        let mut tip_z = Vec::with_capacity(n * ns);
        let mut margin = Vec::with_capacity(n);
        for (m, tips) in rows {
            margin.push(m);
            tip_x.extend_from_slice(&tips[..ns]);
            tip_y.extend_from_slice(&tips[ns..2 * ns]);
            tip_z.extend_from_slice(&tips[2 * ns..]);
        }
        let blocks = ns.div_ceil(TIP_BLOCK);
        let mut boxes: [Vec<f32>; 6] = std::array::from_fn(|_| vec![0.0; blocks * n]);
        for b in 0..blocks {
            for i in 0..n {
                let r = i * ns + b * TIP_BLOCK..i * ns + ((b + 1) * TIP_BLOCK).min(ns);
                // f32::min/max pass over NaN: the box holds the finite tips, and a block
                // with none is empty (lo = +inf), farther than anything.
                for (a, axis) in [&tip_x, &tip_y, &tip_z].into_iter().enumerate() {
                    let (lo, hi) = axis[r.clone()]
                        .iter()
                        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                            (lo.min(v), hi.max(v))
                        });
                    boxes[a][b * n + i] = lo;
                    boxes[3 + a][b * n + i] = hi;
                }
            }
        }
        Ok(SharedCover {
            bounds: natural_hit::LimitBounds::new(&positions, arm),
            boxes,
            basis: rollout::ReferenceBasis::new(model, setup.tau, setup.dt, setup.steps),
            setup: setup.clone(),
            positions,
            velocities,
            region,
            stats,
            styles_dim: j,
            styles,
            nat,
            margin,
            samples: ns,
            tip_x,
            tip_y,
            tip_z,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Styles in the table (cover and demonstrations).
    pub fn len(&self) -> usize {
        self.nat.len()
    }

    /// Whether the table holds no style.
    pub fn is_empty(&self) -> bool {
        self.nat.is_empty()
    }

    /// Style `i` of the table (the first ones the cover's Sobol points, then the
    /// demonstrations'). Panics when `i >= len()`.
    pub fn style(&self, i: usize) -> &[f64] {
        &self.styles[i * self.styles_dim..(i + 1) * self.styles_dim]
    }

    /// The situation the table was built for.
    pub fn setup(&self) -> &RolloutSetup {
        &self.setup
    }

    /// Seconds the table took to build.
    pub fn build_seconds(&self) -> f64 {
        self.seconds
    }

    /// The search region (the sweep's).
    pub fn region(&self) -> &Region {
        &self.region
    }

    /// `miss_i` of every style for a ball at `c` over the samples `window` (inclusive; an
    /// empty window gives `+inf`), into `out`.
    pub fn misses(&self, c: [f64; 3], window: (usize, usize), out: &mut Vec<f64>) {
        out.clear();
        let ns = self.samples;
        let (k0, k1) = (window.0, window.1.min(ns - 1));
        if k0 > k1 {
            out.resize(self.len(), f64::INFINITY);
            return;
        }
        let c = [c[0] as f32, c[1] as f32, c[2] as f32];
        out.extend((0..self.len()).map(|i| self.miss_of(i, c, k0, k1)));
    }

    /// `miss_i` over the samples `k0..=k1` (inside the table), the f32 scan.
    fn miss_of(&self, i: usize, c: [f32; 3], k0: usize, k1: usize) -> f64 {
        const L: usize = 8;
        let ns = self.samples;
        let r = i * ns + k0..i * ns + k1 + 1;
        let (x, y, z) = (
            &self.tip_x[r.clone()],
            &self.tip_y[r.clone()],
            &self.tip_z[r],
        );
        // eight independent running minima (vectorised), then the tail
        let mut best = [f32::INFINITY; L];
        let mut xs = x.chunks_exact(L);
        let mut ys = y.chunks_exact(L);
        let mut zs = z.chunks_exact(L);
        for ((xc, yc), zc) in (&mut xs).zip(&mut ys).zip(&mut zs) {
            for l in 0..L {
                let (dx, dy, dz) = (xc[l] - c[0], yc[l] - c[1], zc[l] - c[2]);
                let d2 = dx * dx + dy * dy + dz * dz;
                best[l] = if d2 < best[l] { d2 } else { best[l] };
            }
        }
        let mut b = f32::INFINITY;
        for ((xv, yv), zv) in xs
            .remainder()
            .iter()
            .zip(ys.remainder())
            .zip(zs.remainder())
        {
            let (dx, dy, dz) = (xv - c[0], yv - c[1], zv - c[2]);
            let d2 = dx * dx + dy * dy + dz * dz;
            b = if d2 < b { d2 } else { b };
        }
        for v in best {
            b = if v < b { v } else { b };
        }
        (b as f64).sqrt()
    }

    /// Lower bounds of [`Self::miss_of`] for every style, from the boxes of the blocks
    /// that hold `k0..=k1`: per axis the gap `max(lo - c, c - hi, 0)` is, in the same f32
    /// arithmetic, no larger than any tip's `|x - c|` in the box (rounding is monotone),
    /// and so is the sum of squares.
    fn miss_lower_bounds(&self, c: [f32; 3], k0: usize, k1: usize) -> Vec<f64> {
        let n = self.len();
        let mut best = vec![f32::INFINITY; n];
        for b in k0 / TIP_BLOCK..=k1 / TIP_BLOCK {
            let r = b * n..(b + 1) * n;
            let [lx, ly, lz, hx, hy, hz] = &self.boxes;
            let rows = lx[r.clone()]
                .iter()
                .zip(&ly[r.clone()])
                .zip(&lz[r.clone()])
                .zip(&hx[r.clone()])
                .zip(&hy[r.clone()])
                .zip(&hz[r]);
            for (m, (((((lx, ly), lz), hx), hy), hz)) in best.iter_mut().zip(rows) {
                let dx = (lx - c[0]).max(c[0] - hx).max(0.0);
                let dy = (ly - c[1]).max(c[1] - hy).max(0.0);
                let dz = (lz - c[2]).max(c[2] - hz).max(0.0);
                let d2 = dx * dx + dy * dy + dz * dz;
                *m = if d2 < *m { d2 } else { *m };
            }
        }
        best.into_iter().map(|b| (b as f64).sqrt()).collect()
    }

    /// The polish starts for a ball (see the module docs).
    ///
    /// The same as scoring every style ([`Self::misses`]) and sorting, but lazily: each
    /// style's miss is first bounded from below by its tip boxes, and the exact scan runs
    /// only for the styles that reach the front of the order (a min-heap of bounds and
    /// exact values, ties by index), so most of the table is never scanned.
    pub fn starts(&self, ball: &Ball, window: (usize, usize), cfg: &SweepConfig) -> Starts {
        let ns = self.samples;
        let (k0, k1) = (window.0, window.1.min(ns - 1));
        if k0 > k1 {
            return Starts {
                best: None,
                near: Vec::new(),
            };
        }
        let p = ball.position;
        let c = [p[0] as f32, p[1] as f32, p[2] as f32];
        let n = self.len();
        let cost_of = |i: usize, miss: f64| {
            let lim = (-self.margin[i]).max(0.0);
            let v = miss + W_LIMIT * lim + W_NAT * self.nat[i];
            if v.is_nan() {
                f64::INFINITY
            } else {
                v
            }
        };
        let near_of = |i: usize, miss: f64| {
            if cost_of(i, miss).is_finite() && self.margin[i] >= 0.0 {
                let v = self.nat[i] + miss / NEAR_SCALE;
                if v.is_nan() {
                    f64::INFINITY
                } else {
                    v
                }
            } else {
                f64::INFINITY
            }
        };
        let bound = self.miss_lower_bounds(c, k0, k1);
        // NaN: not scanned yet (an exact miss is never NaN).
        let mut exact = vec![f64::NAN; n];
        let mut miss = |i: usize| {
            if exact[i].is_nan() {
                exact[i] = self.miss_of(i, c, k0, k1);
            }
            exact[i]
        };
        // Both keys grow with the miss, so a bound of the miss bounds them.
        let best =
            LazyOrder::new((0..n).map(|i| (cost_of(i, bound[i]), i))).next(|i| cost_of(i, miss(i)));
        let j = self.styles_dim;
        let style = |i: usize| &self.styles[i * j..(i + 1) * j];
        let mut order = LazyOrder::new((0..n).map(|i| (near_of(i, bound[i]), i)));
        let mut kept: Vec<usize> = Vec::with_capacity(cfg.top);
        while kept.len() < cfg.top {
            let Some(i) = order.next(|i| near_of(i, miss(i))) else {
                break;
            };
            // the greedy rule of super::cem::select_distinct
            if kept
                .iter()
                .all(|&k| self.region.distance(style(i), style(k)) >= cfg.cem.min_distance)
            {
                kept.push(i);
            }
        }
        let near = kept
            .into_iter()
            .map(|i| Candidate {
                style: style(i).to_vec(),
                cost: cost_of(i, miss(i)),
            })
            .collect();
        Starts {
            best: best.map(|i| Candidate {
                style: style(i).to_vec(),
                cost: cost_of(i, miss(i)),
            }),
            near,
        }
    }

    /// Searches the most natural style that hits `target` (a ball) under the table's
    /// situation; `model` and `arm` must be the ones the table was built with. The
    /// result's `model` and `arm` labels are left empty for the caller.
    pub fn sweep(
        &self,
        model: &Model,
        arm: &Arm,
        target: &Target,
        cfg: &SweepConfig,
    ) -> Result<SweepResult> {
        let t_all = Instant::now();
        let Target::Ball(ball) = target else {
            return Err(Error::invalid(
                "target",
                "the shared search answers ball targets; an obstacle needs the sweep",
            ));
        };
        if model.n_styles() != self.styles_dim || arm.dof() != self.positions.dofs {
            return Err(Error::Dimension {
                what: "model/arm of the shared cover".into(),
                expected: self.styles_dim,
                got: model.n_styles(),
            });
        }
        let setup = &self.setup;
        let window = crate::engine::problem::ball_window(setup, ball.window)?;
        let reason = unreachable_reason(arm, target, setup);
        let t = Instant::now();
        let starts = self.starts(ball, window, cfg);
        let best_cost = starts.best.as_ref().map_or(f64::INFINITY, |c| c.cost);
        let cover = StageReport {
            name: STAGE_SHARED.into(),
            rollouts: self.len(),
            seconds: t.elapsed().as_secs_f64(),
            best_cost,
        };
        let t = Instant::now();
        let vel_owned;
        let velocities = match (&self.velocities, ball.hit_velocity) {
            (Some(v), _) => Some(v),
            (None, Some(_)) => {
                vel_owned = rollout::AffineRollout::velocities(model, setup)?;
                Some(&vel_owned)
            }
            (None, None) => None,
        };
        let mut pool: Vec<(Vec<f64>, &'static str)> = Vec::new();
        let mut evaluations = 0;
        let hit_opts = HitOptions::default();
        let hp = HitProblem {
            positions: &self.positions,
            velocities,
            arm,
            ball,
            window,
            stats: &self.stats,
        };
        let scored = window.0 <= window.1;
        if let Some(m) = &starts.best {
            pool.push((m.style.clone(), STAGE_SHARED));
            if scored && m.cost.is_finite() {
                // The closest approach (reported when nothing hits), and its most natural hit.
                // (the most natural hit's closest-sample scans seeded from Gauss-Newton's)
                let mut memo = natural_hit::ClosestMemo::default();
                let rep = polish_ball_seeded(
                    &self.positions,
                    arm,
                    &self.bounds,
                    ball.position,
                    window,
                    &m.style,
                    &self.stats,
                    &cfg.gauss_newton,
                    &mut memo,
                )?;
                evaluations += rep.evaluations;
                if rep.x.iter().all(|v| v.is_finite()) {
                    let nat = natural_hit::most_natural_hit_seeded(
                        &hp,
                        &self.bounds,
                        &rep.x,
                        &hit_opts,
                        &mut memo,
                    )?;
                    evaluations += nat.evaluations;
                    pool.push((rep.x, "polish"));
                    if nat.feasible {
                        pool.push((nat.style, "polish"));
                    }
                }
            }
        }
        for m in starts.near.iter().filter(|_| scored) {
            // A natural style that passes near the ball: the SQP's restoration phase moves
            // it onto the hit set by the smallest whitened step, then along it.
            let nat = natural_hit::most_natural_hit_in(&hp, &self.bounds, &m.style, &hit_opts)?;
            evaluations += nat.evaluations;
            if nat.feasible {
                pool.push((nat.style, "polish"));
            }
        }
        if pool.is_empty() {
            // Nothing finite anywhere: report the first style so that something is.
            pool.push((self.styles[..self.styles_dim].to_vec(), STAGE_SHARED));
        }
        let ranked = rank::rank_with(
            model,
            arm,
            target,
            setup,
            &self.stats,
            pool,
            Some(&self.basis),
        );
        let (top, best_motion) =
            rank::distinct_top(ranked, &self.region, cfg.top, cfg.cem.min_distance);
        let best = top[0].clone();
        let polish = StageReport {
            name: "polish".into(),
            rollouts: evaluations,
            seconds: t.elapsed().as_secs_f64(),
            best_cost: rank::rank_key(target, &best.measures).1,
        };
        let backend = BackendInfo {
            backend: "cpu".into(),
            adapter: format!(
                "shared cover table ({} styles x {} samples, f64 affine form; built once in {:.3} s)",
                self.len(),
                self.samples,
                self.seconds
            ),
            device_type: "Cpu".into(),
        };
        Ok(SweepResult::new(
            Found {
                target: target.clone(),
                best,
                best_motion,
                top,
                stages: vec![cover, polish],
                unreachable_reason: reason,
                seconds: t_all.elapsed().as_secs_f64(),
                backend,
                seed: cfg.seed,
                samples: self.len()
                    - if cfg.warm_start {
                        model.styles.len()
                    } else {
                        0
                    },
                rounds: 0,
                region: self.region.clone(),
            },
            &self.stats,
            &model.styles,
            setup,
        ))
    }
}

/// Answers many ball targets that share `setup`, in parallel over the targets on all
/// cores, from one [`SharedCover`] of `samples` styles; results in target order.
pub fn sweep_balls(
    model: &Model,
    arm: &Arm,
    targets: &[Target],
    setup: &RolloutSetup,
    cfg: &SweepConfig,
    samples: usize,
) -> Result<Vec<Result<SweepResult>>> {
    let vel = targets
        .iter()
        .any(|t| matches!(t, Target::Ball(b) if b.hit_velocity.is_some()));
    let table = SharedCover::new(model, arm, setup, cfg, samples, vel)?;
    Ok(targets
        .par_iter()
        .map(|t| table.sweep(model, arm, t, cfg))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The starts as the module docs define them: every style scored, sorted, and the
    /// distinct ones picked by `cem::select_distinct`.
    fn starts_by_full_scan(
        t: &SharedCover,
        ball: &Ball,
        window: (usize, usize),
        cfg: &SweepConfig,
    ) -> Starts {
        let mut miss = Vec::new();
        t.misses(ball.position, window, &mut miss);
        let j = t.styles_dim;
        let cost: Vec<f64> = (0..t.len())
            .map(|i| {
                let c = miss[i] + W_LIMIT * (-t.margin[i]).max(0.0) + W_NAT * t.nat[i];
                if c.is_nan() {
                    f64::INFINITY
                } else {
                    c
                }
            })
            .collect();
        let near: Vec<f64> = (0..t.len())
            .map(|i| {
                if cost[i].is_finite() && t.margin[i] >= 0.0 {
                    t.nat[i] + miss[i] / NEAR_SCALE
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let best = (0..t.len())
            .filter(|&i| cost[i].is_finite())
            .min_by(|&a, &b| cost[a].total_cmp(&cost[b]).then(a.cmp(&b)));
        let cand = |i: usize| Candidate {
            style: t.styles[i * j..(i + 1) * j].to_vec(),
            cost: cost[i],
        };
        Starts {
            best: best.map(cand),
            near: super::super::cem::select_distinct(
                &t.styles,
                &near,
                &t.region,
                cfg.top,
                cfg.cem.min_distance,
            )
            .into_iter()
            .map(cand)
            .collect(),
        }
    }

    /// The lazy starts (tip-box bounds, exact scans only at the front of the order) are
    /// exactly the full scan's: balls on, near and far from the paths, windows that cut
    /// blocks, one sample, an empty window, and a table with a NaN tip.
    #[test]
    fn lazy_starts_equal_the_full_scan() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let demos = crate::io::demos::load(root.join("examples/demos/swing")).unwrap();
        let model = crate::learn::learn(&demos, &crate::learn::LearnConfig::default())
            .unwrap()
            .0;
        let arm = Arm::builtin();
        let setup = super::super::default_setup(&model).unwrap();
        let cfg = SweepConfig::default();
        let mut table = SharedCover::new(&model, &arm, &setup, &cfg, 1024, false).unwrap();
        let ns = table.samples;
        let windows = [(0, ns - 1), (37, 250), (100, 100), (130, 171), (5, 4)];
        let mut seed = 4242u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = 0;
        for round in 0..2 {
            if round == 1 {
                // A NaN tip inside style 3's path and a NaN naturalness: skipped as the
                // full scan skips them.
                table.tip_y[3 * ns + 120] = f32::NAN;
                table.nat[7] = f64::NAN;
            }
            for b in 0..40 {
                // Tips of table styles (a hit), jittered by up to 5 cm, and far balls.
                let i = (rnd() * table.len() as f64) as usize % table.len();
                let k = (rnd() * ns as f64) as usize % ns;
                let spread = if b % 5 == 4 { 0.5 } else { 0.05 * rnd() };
                let position = [
                    table.tip_x[i * ns + k] as f64 + spread * (rnd() - 0.5),
                    table.tip_y[i * ns + k] as f64 + spread * (rnd() - 0.5),
                    table.tip_z[i * ns + k] as f64 + spread * (rnd() - 0.5),
                ];
                let ball = Ball {
                    position,
                    radius: 0.01,
                    window: None,
                    hit_velocity: None,
                };
                let window = windows[b % windows.len()];
                let want = starts_by_full_scan(&table, &ball, window, &cfg);
                assert_eq!(
                    table.starts(&ball, window, &cfg),
                    want,
                    "ball {b} round {round}"
                );
                checked += usize::from(want.best.is_some());
            }
        }
        assert!(checked > 50, "{checked}");
    }
}
