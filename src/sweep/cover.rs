//! Stage 1, cover: `N` styles from an Owen-scrambled Sobol sequence ([`super::lowdisc`])
//! mapped onto the search region ([`super::region`]), every one scored by the engine.
//!
//! ```text
//! s_i = lo + u_i * (hi - lo),   u_i = Sobol_seed(i),   i = 0..N
//! ```
//!
//! The `K` best *distinct* styles (greedy in cost order, pairwise at least
//! [`super::cem::CemOptions::min_distance`] apart in normalised region coordinates,
//! [`super::cem::select_distinct`]) become the modes that refine starts from. When every
//! style diverged, the first one is kept (cost `+inf`) so that something is reported.
//!
//! **Warm start.** The demonstrations' own styles `s_demo_m` are scored with the first
//! block (they are a crude map: the demo whose closest approach lies nearest the ball has
//! the smallest miss, so it competes as a candidate like any cover style). They take the
//! indices `N + m` (after the Sobol points) in the tie-break by index.
//!
//! **Adaptive size.** With [`super::SweepConfig::min_samples`] `= N0 < N`, the cover is
//! scored in prefixes `N0/2, N0, 2 N0, 4 N0, ... <= N` of the same Sobol sequence (every
//! prefix of a power-of-two length is itself balanced). After each prefix from `N0` on,
//! the distinct best modes are selected; the cover stops growing when the best cost
//! improved by at most [`super::SweepConfig::cover_tol`] `* max(1, |c_best|)` since the
//! previous prefix and no new distinct mode appeared. `N0 >= N` is the fixed-size cover.
//!
//! Memory is bounded for any `N`: the styles are generated, scored and costed in blocks of
//! [`super::SweepConfig::chunk`], and only a pool of the `P` cheapest finite styles
//! (`P = max(POOL, 64 K)`, ties by index) is kept. The greedy selection over the pool
//! equals the one over all `N` whenever it finds its `K` modes inside the pool (the walk
//! is in cost order, so it never looked further); otherwise the cover is scored again
//! with `P` doubled, until the pool is no longer cut.

// Index loops over small fixed dimensions (style components) read like the equations
// they implement.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::cem::{self, Candidate};
use super::lowdisc::Sobol;
use super::region::Region;
use super::report::StageReport;
use super::scorer::{Progress, Scorer};
use super::SweepConfig;
use crate::Result;

/// Smallest pool of cheapest cover styles kept while streaming.
pub const POOL: usize = 4096;

/// The cheapest finite styles seen so far: `(cost, index, style)`.
struct Pool {
    cap: usize,
    items: Vec<(f64, usize, Vec<f64>)>,
    /// Whether a finite style was ever dropped.
    cut: bool,
}

impl Pool {
    fn push(&mut self, cost: f64, index: usize, style: &[f32]) {
        if !cost.is_finite() {
            return;
        }
        self.items
            .push((cost, index, style.iter().map(|&x| x as f64).collect()));
        if self.items.len() >= 2 * self.cap {
            self.truncate();
        }
    }

    fn truncate(&mut self) {
        if self.items.len() > self.cap {
            self.items
                .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            self.items.truncate(self.cap);
            self.cut = true;
        }
    }
}

/// Scores `samples` cover styles over `region` and returns the distinct best modes (at
/// least one) with the stage's report.
pub fn cover(
    run: &mut Scorer<'_>,
    region: &Region,
    cfg: &SweepConfig,
    samples: usize,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<(Vec<Candidate>, StageReport)> {
    cover_from(run, region, cfg, samples, &[], progress)
}

/// The prefix lengths at which an adaptive cover of at most `samples` checks whether it
/// may stop (see the module docs); the last one is `samples`.
pub fn checkpoints(samples: usize, min_samples: usize) -> Vec<usize> {
    if min_samples == 0 || min_samples >= samples {
        return vec![samples];
    }
    let mut out = Vec::new();
    let mut n = (min_samples / 2).max(1);
    while n < samples {
        out.push(n);
        n = n.saturating_mul(2);
    }
    out.push(samples);
    out
}

/// The pool's distinct modes, in index order of the pool: `(styles, costs, kept)`.
fn select(pool: &mut Pool, region: &Region, cfg: &SweepConfig) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    pool.truncate();
    // index order, so that select_distinct's tie-break by position is by index
    pool.items.sort_by_key(|a| a.1);
    let styles64: Vec<f64> = pool
        .items
        .iter()
        .flat_map(|a| a.2.iter().copied())
        .collect();
    let costs: Vec<f64> = pool.items.iter().map(|a| a.0).collect();
    let keep = cem::select_distinct(&styles64, &costs, region, cfg.top, cfg.cem.min_distance);
    (styles64, costs, keep)
}

/// [`cover`] with warm-start styles `warm` (row-major, J per style, f64) scored with the
/// first block (see the module docs).
pub fn cover_from(
    run: &mut Scorer<'_>,
    region: &Region,
    cfg: &SweepConfig,
    samples: usize,
    warm: &[f64],
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<(Vec<Candidate>, StageReport)> {
    let t = Instant::now();
    let j = run.n_styles();
    let sobol = Sobol::new(j, cfg.seed)?;
    let mut cap = POOL.max(64 * cfg.top);
    let mut scored = 0;
    let n_warm = warm.len().checked_div(j).unwrap_or(0);
    let stops = checkpoints(samples, cfg.min_samples);
    // The cover's size: decided by the first pass, kept by the passes with a larger pool.
    let mut size: Option<usize> = None;
    let (keep_styles, keep_costs, keep) = loop {
        let mut pool = Pool {
            cap,
            items: Vec::new(),
            cut: false,
        };
        let block = run.chunk.max(1);
        let mut u = vec![0.0; j];
        let mut s = vec![0.0; j];
        let mut i0 = 0;
        let mut warm_done = n_warm == 0;
        let mut last: Option<(f64, usize)> = None;
        let mut stop_at = size.unwrap_or(samples);
        let mut next_stop = 0;
        while i0 < stop_at {
            let target_end = match size {
                Some(n) => n,
                None => stops[next_stop],
            };
            let i1 = (i0 + block).min(target_end);
            let extra = if warm_done { 0 } else { n_warm };
            let mut styles = vec![0f32; (i1 - i0 + extra) * j];
            for i in i0..i1 {
                sobol.point(i as u32, &mut u);
                region.map_unit(&u, &mut s);
                for k in 0..j {
                    styles[(i - i0) * j + k] = s[k] as f32;
                }
            }
            let off = (i1 - i0) * j;
            for k in 0..extra * j {
                styles[off + k] = warm[k] as f32;
            }
            let scores = run.score(&styles, "cover", i0, stop_at, progress)?;
            let costs = run.costs(&styles, &scores);
            for (k, c) in costs.iter().enumerate() {
                let index = if k < i1 - i0 {
                    i0 + k
                } else {
                    samples + (k - (i1 - i0))
                };
                pool.push(*c, index, &styles[k * j..(k + 1) * j]);
            }
            scored += styles.len() / j.max(1);
            warm_done = true;
            i0 = i1;
            if size.is_none() && i0 == stops[next_stop] {
                if i0 < samples {
                    let (_, costs, keep) = select(&mut pool, region, cfg);
                    let best = keep.first().map_or(f64::INFINITY, |&i| costs[i]);
                    let now = (best, keep.len());
                    if i0 >= cfg.min_samples {
                        if let Some((b0, n0)) = last {
                            let tol = cfg.cover_tol * best.abs().max(1.0);
                            let settled = best.is_finite() && b0 - best <= tol && now.1 <= n0;
                            if settled {
                                stop_at = i0;
                            }
                        }
                    }
                    last = Some(now);
                }
                next_stop += 1;
            }
        }
        size = Some(stop_at);
        let (styles64, costs, keep) = select(&mut pool, region, cfg);
        if keep.len() >= cfg.top || !pool.cut {
            break (styles64, costs, keep);
        }
        cap *= 2;
    };
    let mut modes: Vec<Candidate> = keep
        .iter()
        .map(|&i| Candidate {
            style: keep_styles[i * j..(i + 1) * j].to_vec(),
            cost: keep_costs[i],
        })
        .collect();
    if modes.is_empty() {
        // Every cover style diverged: keep the first one so that something is reported.
        let mut u = vec![0.0; j];
        let mut s = vec![0.0; j];
        sobol.point(0, &mut u);
        region.map_unit(&u, &mut s);
        modes.push(Candidate {
            style: s.iter().map(|&x| x as f32 as f64).collect(),
            cost: f64::INFINITY,
        });
    }
    let report = StageReport {
        name: "cover".into(),
        rollouts: scored,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: modes[0].cost,
    };
    Ok((modes, report))
}
