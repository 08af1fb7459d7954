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
    let mut styles = vec![0f32; samples * j];
    {
        let mut u = vec![0.0; j];
        let mut s = vec![0.0; j];
        for i in 0..samples {
            sobol.point(i as u32, &mut u);
            region.map_unit(&u, &mut s);
            for k in 0..j {
                styles[i * j + k] = s[k] as f32;
            }
        }
    }
    let scores = run.score(&styles, "cover", 0, samples, progress)?;
    let costs = run.costs(&styles, &scores);
    let styles64: Vec<f64> = styles.iter().map(|&x| x as f64).collect();
    let keep = cem::select_distinct(&styles64, &costs, region, cfg.top, cfg.cem.min_distance);
    let mut modes: Vec<Candidate> = keep
        .iter()
        .map(|&i| Candidate {
            style: styles64[i * j..(i + 1) * j].to_vec(),
            cost: costs[i],
        })
        .collect();
    if modes.is_empty() {
        // Every cover style diverged: keep the first one so that something is reported.
        modes.push(Candidate {
            style: styles64[..j].to_vec(),
            cost: f64::INFINITY,
        });
    }
    let report = StageReport {
        name: "cover".into(),
        rollouts: samples,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: modes[0].cost,
    };
    Ok((modes, report))
}
