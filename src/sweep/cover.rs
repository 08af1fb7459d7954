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
    let t = Instant::now();
    let j = run.n_styles();
    let sobol = Sobol::new(j, cfg.seed)?;
    let mut cap = POOL.max(64 * cfg.top);
    let mut scored = 0;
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
        while i0 < samples {
            let i1 = (i0 + block).min(samples);
            let mut styles = vec![0f32; (i1 - i0) * j];
            for i in i0..i1 {
                sobol.point(i as u32, &mut u);
                region.map_unit(&u, &mut s);
                for k in 0..j {
                    styles[(i - i0) * j + k] = s[k] as f32;
                }
            }
            let scores = run.score(&styles, "cover", i0, samples, progress)?;
            let costs = run.costs(&styles, &scores);
            for (k, c) in costs.iter().enumerate() {
                pool.push(*c, i0 + k, &styles[k * j..(k + 1) * j]);
            }
            i0 = i1;
        }
        scored += samples;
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
