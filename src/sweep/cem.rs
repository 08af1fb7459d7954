//! Refine: cross-entropy search around the best *distinct* candidates.
//!
//! There is often more than one way to hit a ball (a high and a low swing), so the refine
//! stage keeps several modes apart instead of collapsing onto one. It starts from the
//! `K` best candidates of the cover that are pairwise at least `min_distance` apart in the
//! region's normalised coordinates ([`select_distinct`]: greedy in cost order). Each mode
//! `m` holds a diagonal Gaussian `N(mu_m, diag sigma_m^2)`; one round draws `n` styles per
//! mode (clamped to the region), scores all modes' draws in **one** batch, and updates
//!
//! ```text
//! mu_m    <- (1 - a) mu_m    + a mean(elite_m)
//! sigma_m <- max((1 - a) sigma_m + a std(elite_m), sigma_min)
//! ```
//!
//! with `elite_m` the best `ceil(rho n)` draws of mode `m` together with the mode's best so
//! far (elitism: a mode never loses its best point), `a` the smoothing and `sigma_min` a
//! floor relative to the region's width. The initial `sigma_m` is `sigma_0` widths. At the
//! end the modes' bests are merged with [`select_distinct`] again (two modes that walked
//! to the same minimum become one).

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::sweep::region::Region;
use crate::sweep::rng::Rng;
use crate::{Error, Result};

/// Settings of the refine stage.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CemOptions {
    /// Number of rounds.
    pub rounds: usize,
    /// Styles drawn per mode per round.
    pub per_mode: usize,
    /// Elite fraction `rho`.
    pub elite_fraction: f64,
    /// Smoothing `a` of the mean and spread updates (1 = no memory).
    pub smoothing: f64,
    /// Initial spread `sigma_0`, as a fraction of the region's width per dimension.
    pub initial_spread: f64,
    /// Spread floor `sigma_min`, as a fraction of the region's width.
    pub min_spread: f64,
    /// Two candidates closer than this (normalised region coordinates) are the same mode.
    pub min_distance: f64,
}

impl Default for CemOptions {
    fn default() -> Self {
        CemOptions {
            rounds: 4,
            per_mode: 1024,
            elite_fraction: 0.05,
            smoothing: 0.8,
            initial_spread: 0.03,
            min_spread: 1e-4,
            min_distance: 0.05,
        }
    }
}

impl CemOptions {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.per_mode < 2 {
            return Err(Error::invalid(
                "refine samples per mode",
                format!("need at least 2, got {}", self.per_mode),
            ));
        }
        let in01 = |x: f64| x.is_finite() && x > 0.0 && x <= 1.0;
        if !in01(self.elite_fraction) {
            return Err(Error::invalid(
                "elite fraction",
                format!("must be in (0, 1], got {}", self.elite_fraction),
            ));
        }
        if !in01(self.smoothing) {
            return Err(Error::invalid(
                "smoothing",
                format!("must be in (0, 1], got {}", self.smoothing),
            ));
        }
        for (what, v) in [
            ("initial spread", self.initial_spread),
            ("min spread", self.min_spread),
            ("min distance", self.min_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    what,
                    format!("must be a finite number >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// One candidate style and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The style (as scored: the f32 values the engine saw, widened to f64).
    pub style: Vec<f64>,
    /// Its cost (lower is better; NaN is treated as +inf).
    pub cost: f64,
}

/// What the refine stage found.
#[derive(Debug, Clone)]
pub struct Refined {
    /// The modes' best candidates, distinct, best first.
    pub modes: Vec<Candidate>,
    /// Styles scored.
    pub evaluations: usize,
}

fn key(c: f64) -> f64 {
    if c.is_nan() {
        f64::INFINITY
    } else {
        c
    }
}

/// Indices of up to `k` candidates, best cost first, pairwise at least `min_distance`
/// apart in `region`'s normalised coordinates (greedy: walk in cost order, keep a
/// candidate when it is far enough from every kept one). Non-finite costs are skipped.
pub fn select_distinct(
    styles: &[f64],
    costs: &[f64],
    region: &Region,
    k: usize,
    min_distance: f64,
) -> Vec<usize> {
    let dims = region.dims();
    let mut order: Vec<usize> = (0..costs.len()).filter(|&i| costs[i].is_finite()).collect();
    order.sort_by(|&a, &b| key(costs[a]).total_cmp(&key(costs[b])).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::with_capacity(k);
    for i in order {
        if kept.len() >= k {
            break;
        }
        let s = &styles[i * dims..(i + 1) * dims];
        if kept
            .iter()
            .all(|&j| region.distance(s, &styles[j * dims..(j + 1) * dims]) >= min_distance)
        {
            kept.push(i);
        }
    }
    kept
}

struct Mode {
    mean: Vec<f64>,
    spread: Vec<f64>,
    best: Candidate,
}

/// Runs the cross-entropy refine from `starts` (distinct candidates, e.g. from
/// [`select_distinct`] over the cover). `cost` scores a row-major batch of f32 styles and
/// returns one cost per style. Deterministic for a given `rng` state.
pub fn refine<F>(
    starts: &[Candidate],
    region: &Region,
    opts: &CemOptions,
    rng: &mut Rng,
    mut cost: F,
) -> Result<Refined>
where
    F: FnMut(&[f32]) -> Result<Vec<f64>>,
{
    opts.validate()?;
    let dims = region.dims();
    let widths = region.widths();
    let mut modes: Vec<Mode> = starts
        .iter()
        .map(|c| Mode {
            mean: c.style.clone(),
            spread: widths
                .iter()
                .map(|w| w * opts.initial_spread.max(opts.min_spread))
                .collect(),
            best: Candidate {
                style: c.style.clone(),
                cost: key(c.cost),
            },
        })
        .collect();
    let mut evaluations = 0;
    let n = opts.per_mode;
    let n_elite = ((opts.elite_fraction * n as f64).ceil() as usize).clamp(1, n);
    let mut batch = vec![0f32; modes.len() * n * dims];
    for _ in 0..opts.rounds {
        if modes.is_empty() {
            break;
        }
        for (m, mode) in modes.iter().enumerate() {
            for i in 0..n {
                let row = &mut batch[(m * n + i) * dims..(m * n + i + 1) * dims];
                for j in 0..dims {
                    let x = mode.mean[j] + mode.spread[j] * rng.normal();
                    row[j] = x.clamp(region.lo[j], region.hi[j]) as f32;
                }
            }
        }
        let costs = cost(&batch)?;
        if costs.len() != batch.len() / dims {
            return Err(Error::Dimension {
                what: "refine costs".into(),
                expected: batch.len() / dims,
                got: costs.len(),
            });
        }
        evaluations += costs.len();
        for (m, mode) in modes.iter_mut().enumerate() {
            let c = &costs[m * n..(m + 1) * n];
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| key(c[a]).total_cmp(&key(c[b])).then(a.cmp(&b)));
            let style_of = |i: usize| -> Vec<f64> {
                batch[(m * n + i) * dims..(m * n + i + 1) * dims]
                    .iter()
                    .map(|&x| x as f64)
                    .collect()
            };
            if key(c[order[0]]) < mode.best.cost {
                mode.best = Candidate {
                    style: style_of(order[0]),
                    cost: c[order[0]],
                };
            }
            let mut elite: Vec<Vec<f64>> = order[..n_elite]
                .iter()
                .filter(|&&i| c[i].is_finite())
                .map(|&i| style_of(i))
                .collect();
            elite.push(mode.best.style.clone());
            let ne = elite.len() as f64;
            for j in 0..dims {
                let mu = elite.iter().map(|s| s[j]).sum::<f64>() / ne;
                let var = elite.iter().map(|s| (s[j] - mu) * (s[j] - mu)).sum::<f64>() / ne;
                mode.mean[j] = (1.0 - opts.smoothing) * mode.mean[j] + opts.smoothing * mu;
                let sd = (1.0 - opts.smoothing) * mode.spread[j] + opts.smoothing * var.sqrt();
                mode.spread[j] = sd.max(opts.min_spread * widths[j]);
            }
        }
    }
    let styles: Vec<f64> = modes
        .iter()
        .flat_map(|m| m.best.style.iter().copied())
        .collect();
    let costs: Vec<f64> = modes.iter().map(|m| m.best.cost).collect();
    let keep = select_distinct(&styles, &costs, region, modes.len(), opts.min_distance);
    let modes = keep.into_iter().map(|i| modes[i].best.clone()).collect();
    Ok(Refined { modes, evaluations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::lowdisc::Sobol;

    /// Two minima: a at (-1, 0.5) with value 0, b at (1.2, -0.7) with value 0.01.
    fn two_minima(s: &[f64]) -> f64 {
        let da = (s[0] + 1.0).powi(2) + (s[1] - 0.5).powi(2);
        let db = (s[0] - 1.2).powi(2) + (s[1] + 0.7).powi(2) + 0.01;
        da.min(db)
    }

    fn cover(region: &Region, n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let sob = Sobol::new(2, seed).unwrap();
        let u = sob.fill(0, n);
        let mut styles = vec![0.0; n * 2];
        for i in 0..n {
            region.map_unit(&u[2 * i..2 * i + 2], &mut styles[2 * i..2 * i + 2]);
        }
        let costs = styles.chunks_exact(2).map(two_minima).collect();
        (styles, costs)
    }

    #[test]
    fn select_distinct_keeps_modes_apart() {
        let region = Region {
            lo: vec![0.0, 0.0],
            hi: vec![1.0, 1.0],
            growth: 0.0,
        };
        // Three points near (0.1, 0.1), one at (0.9, 0.9).
        let styles = [0.1, 0.1, 0.11, 0.1, 0.9, 0.9, 0.1, 0.12];
        let costs = [0.0, 0.1, 0.5, 0.2];
        let k = select_distinct(&styles, &costs, &region, 3, 0.1);
        assert_eq!(k, vec![0, 2]);
        // NaN costs are never chosen.
        let k = select_distinct(&styles, &[f64::NAN, 0.1, 0.5, 0.2], &region, 3, 0.1);
        assert_eq!(k, vec![1, 2]);
    }

    #[test]
    fn refine_finds_both_minima_of_a_two_minimum_function() {
        let region = Region {
            lo: vec![-2.0, -2.0],
            hi: vec![2.0, 2.0],
            growth: 0.0,
        };
        for seed in [1u64, 2, 3, 4] {
            let (styles, costs) = cover(&region, 256, seed);
            let starts: Vec<Candidate> = select_distinct(&styles, &costs, &region, 4, 0.1)
                .into_iter()
                .map(|i| Candidate {
                    style: styles[2 * i..2 * i + 2].to_vec(),
                    cost: costs[i],
                })
                .collect();
            let mut rng = Rng::new(seed);
            let opts = CemOptions {
                rounds: 12,
                per_mode: 128,
                initial_spread: 0.05,
                ..CemOptions::default()
            };
            let out = refine(&starts, &region, &opts, &mut rng, |b| {
                Ok(b.chunks_exact(2)
                    .map(|s| two_minima(&[s[0] as f64, s[1] as f64]))
                    .collect())
            })
            .unwrap();
            assert_eq!(out.evaluations, 12 * 128 * starts.len());
            let near = |p: [f64; 2]| {
                out.modes.iter().any(|m| {
                    ((m.style[0] - p[0]).powi(2) + (m.style[1] - p[1]).powi(2)).sqrt() < 2e-3
                })
            };
            assert!(
                near([-1.0, 0.5]),
                "seed {seed}: global minimum missing: {:?}",
                out.modes
            );
            assert!(
                near([1.2, -0.7]),
                "seed {seed}: second minimum missing: {:?}",
                out.modes
            );
            // Best first, and the global one is first.
            assert!(out.modes[0].cost < 1e-5 && (out.modes[0].style[0] + 1.0).abs() < 2e-3);
            assert!(out.modes.windows(2).all(|w| w[0].cost <= w[1].cost));
        }
    }

    #[test]
    fn refine_is_deterministic_and_validates() {
        let region = Region {
            lo: vec![-2.0, -2.0],
            hi: vec![2.0, 2.0],
            growth: 0.0,
        };
        let starts = vec![Candidate {
            style: vec![0.0, 0.0],
            cost: 1.0,
        }];
        let run = || {
            let mut rng = Rng::new(5);
            refine(
                &starts,
                &region,
                &CemOptions {
                    rounds: 3,
                    per_mode: 64,
                    ..Default::default()
                },
                &mut rng,
                |b| {
                    Ok(b.chunks_exact(2)
                        .map(|s| two_minima(&[s[0] as f64, s[1] as f64]))
                        .collect())
                },
            )
            .unwrap()
            .modes
        };
        assert_eq!(run(), run());
        let mut rng = Rng::new(5);
        let bad = CemOptions {
            elite_fraction: 0.0,
            ..Default::default()
        };
        assert!(refine(&starts, &region, &bad, &mut rng, |b| Ok(vec![
            0.0;
            b.len() / 2
        ]))
        .is_err());
        // A cost function returning the wrong count is an error, not a panic.
        assert!(
            refine(&starts, &region, &CemOptions::default(), &mut rng, |_| Ok(
                vec![0.0]
            ))
            .is_err()
        );
    }
}
