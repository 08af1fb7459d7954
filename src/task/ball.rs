//! The ball (via-point) target: miss distance `min_k |tip_k - c|` over the samples whose
//! time lies in the window `[t0, t1]` (all samples without a window), its time, and
//! hit when `miss <= radius`. Ties go to the first sample; no counted sample gives
//! `+inf` with time NaN.

/// A ball of radius `radius` (m) centred at `position` (m, base frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Ball {
    /// Centre, metres.
    pub position: [f64; 3],
    /// Radius, metres (> 0): the hit tolerance.
    pub radius: f64,
    /// Optional time window `(t0, t1)`, seconds, `t0 <= t1`, inclusive.
    pub window: Option<(f64, f64)>,
}

/// The result of [`miss`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Miss {
    /// Smallest tip-to-centre distance, metres.
    pub distance: f64,
    /// Time of that sample (NaN when none counted).
    pub time: f64,
    /// Its index.
    pub index: Option<usize>,
}

/// Miss distance of the tip trajectory `tip` sampled at `times` (same length).
pub fn miss(ball: &Ball, times: &[f64], tip: &[[f64; 3]]) -> Miss {
    let c = ball.position;
    let mut best = Miss {
        distance: f64::INFINITY,
        time: f64::NAN,
        index: None,
    };
    let mut best_sq = f64::INFINITY;
    for (k, (&t, p)) in times.iter().zip(tip).enumerate() {
        if let Some((t0, t1)) = ball.window {
            if t < t0 || t > t1 {
                continue;
            }
        }
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if sq < best_sq || (best.index.is_none() && sq.is_nan()) {
            best_sq = sq;
            best = Miss {
                distance: sq.sqrt(),
                time: t,
                index: Some(k),
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_past_a_ball() {
        // Tip moves along x at y = 0.1 through x = -1..1; ball at the origin.
        let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
        let tip: Vec<[f64; 3]> = times.iter().map(|t| [t - 1.0, 0.1, 0.0]).collect();
        let b = Ball {
            position: [0.0; 3],
            radius: 0.05,
            window: None,
        };
        let m = miss(&b, &times, &tip);
        assert!((m.distance - 0.1).abs() < 1e-12);
        assert_eq!(m.index, Some(100));
        assert!((m.time - 1.0).abs() < 1e-12);
        let w = Ball {
            window: Some((1.5, 2.0)),
            ..b
        };
        let m = miss(&w, &times, &tip);
        assert!(
            (m.distance - (0.5f64 * 0.5 + 0.01).sqrt()).abs() < 1e-12,
            "{m:?}"
        );
        let none = Ball {
            window: Some((5.0, 6.0)),
            ..b
        };
        assert_eq!(miss(&none, &times, &tip).distance, f64::INFINITY);
    }
}
