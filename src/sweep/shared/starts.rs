//! A ball's polish starts from the table ([`SharedCover::starts`]): the cheapest style and
//! the `K` best distinct natural styles near the ball.
//!
//! ```text
//! cost_i = miss_i + W_LIMIT max(0, -margin_i) + W_NAT n_i             (objective::cost)
//! near_i = n_i + miss_i / NEAR_SCALE      (margin_i >= 0 and cost_i finite; else +inf)
//! best   = argmin_i cost_i                (the first on ties)
//! near   = the greedy distinct picks of cem::select_distinct in increasing near_i
//! ```
//!
//! Both keys grow with `miss_i`, so the tip-box lower bounds of the miss bound them, and
//! `LazyOrder` scans the exact miss only of the styles that reach the front.

use super::table::LazyOrder;
use super::{SharedCover, NEAR_SCALE};
use crate::sweep::cem::Candidate;
use crate::sweep::objective::{W_LIMIT, W_NAT};
use crate::sweep::SweepConfig;
use crate::task::Ball;

/// The polish starts of one ball ([`SharedCover::starts`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Starts {
    /// The cheapest style by `cost_i` (the first on ties), if any is finite.
    pub best: Option<Candidate>,
    /// The `K` best distinct styles by `near_i` (within the limits).
    pub near: Vec<Candidate>,
}

impl SharedCover {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Arm;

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
            near: crate::sweep::cem::select_distinct(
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
        let model = crate::answer::learn_default(&root.join("examples/demos/swing")).unwrap();
        let arm = Arm::builtin();
        let setup = crate::sweep::default_setup(&model).unwrap();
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
                    track: None,
                    racket: None,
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
