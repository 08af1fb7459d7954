//! A flying ball's track on the motion's clock (the motion starts at `t = 0`), and the
//! closest approach of a sampled tip path to it **at the same time**: the groundwork of
//! moving-ball targets (issue 22). Nothing in the searches or engines uses it yet.
//!
//! Two tracks:
//!
//! ```text
//! ballistic  b(t) = p0 + v0 (t - t0) + g (t - t0)^2 / 2          (every t)
//! predicted  b(t) = S(t), the not-a-knot cubic spline through samples (t_i, b_i),
//!            i = 0..n (n + 1 >= 4, t_i strictly increasing), on [t_0, t_n] only
//! ```
//!
//! The spline is C² with a continuous third derivative at `t_1` and `t_{n-1}` (not-a-knot),
//! so it reproduces every cubic, and a sampled ballistic track, exactly. On `[t_i, t_{i+1}]`
//! with `h = t_{i+1} - t_i`, `a = (t_{i+1} - t) / h`, `b = (t - t_i) / h` and `M` the second
//! derivatives at the knots:
//!
//! ```text
//! S(t)  = a b_i + b b_{i+1} + ((a^3 - a) M_i + (b^3 - b) M_{i+1}) h^2 / 6
//! S'(t) = (b_{i+1} - b_i) / h + (-(3 a^2 - 1) M_i + (3 b^2 - 1) M_{i+1}) h / 6
//! ```
//!
//! `M_1 .. M_{n-1}` solve the usual tridiagonal system with `M_0` and `M_n` eliminated
//! through the not-a-knot conditions `(M_1 - M_0) / h_0 = (M_2 - M_1) / h_1` (and its
//! mirror at the end).
//!
//! **Closest approach** ([`closest_approach`]): the tip path sampled at `t_k = k dt` is
//! taken as linear between samples (its position, velocity and racket axis at a time
//! between two samples are the linear interpolation of theirs). On every segment
//! `[t_k, t_{k+1}]` of the window, with the ball also taken as linear there, the relative
//! position `r(w) = r_k + w (r_{k+1} - r_k)`, `r_k = tip_k - b(t_k)`, has its smallest
//! norm in closed form ([`segment_min`]):
//!
//! ```text
//! w* = clamp(-r_k . dr / dr . dr, 0, 1),   dr = r_{k+1} - r_k,   d2 = |r_k + w* dr|^2
//! ```
//!
//! The segment of smallest `d2` wins (ties: the first); the engines stop there, in f32.
//! This f64 reference then refines inside that segment with the ball on its own track,
//! `|lerp(tip)(w) - b(t_k + w dt)|^2` minimised by golden-section search (the ends and
//! `w*` also tried), which moves the miss by at most the ball's deviation from a chord
//! (`|g| dt^2 / 8` for a ballistic ball, 9e-6 m at the swings' 2.7 ms). The miss is the
//! smallest distance found, its time `(k + w) dt` the hit time. A sample where the ball
//! has no position (outside a predicted track's span) never counts, nor do the segments
//! that touch it; a window of one sample is that sample's distance.

use crate::{Error, Result};

/// Gravity when a ballistic track does not give it, m/s² (base frame, z up).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Golden-section iterations of the refinement: the bracket shrinks by 0.618 each, to
/// ~1e-13 of the two sample intervals.
const GOLDEN_ITERATIONS: usize = 64;

/// A ball in free flight: at time `t0` at `position` with `velocity`, under `gravity`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ballistic {
    /// The time of `position` and `velocity`, s (motion clock).
    pub t0: f64,
    /// Position at `t0`, m (base frame).
    pub position: [f64; 3],
    /// Velocity at `t0`, m/s.
    pub velocity: [f64; 3],
    /// Gravity, m/s² ([`DEFAULT_GRAVITY`] by default).
    pub gravity: [f64; 3],
}

impl Ballistic {
    /// The flight that passes `point` with `velocity` at time `time` under `gravity`,
    /// given at the motion's start (`t0 = 0`): `v0 = v - g t`, `p0 = p - v0 t - g t^2 / 2`.
    pub fn through(point: [f64; 3], velocity: [f64; 3], time: f64, gravity: [f64; 3]) -> Ballistic {
        let v0: [f64; 3] = std::array::from_fn(|k| velocity[k] - gravity[k] * time);
        let p0: [f64; 3] =
            std::array::from_fn(|k| point[k] - v0[k] * time - 0.5 * gravity[k] * time * time);
        Ballistic {
            t0: 0.0,
            position: p0,
            velocity: v0,
            gravity,
        }
    }

    /// `b(t)` (see the module docs).
    pub fn position(&self, t: f64) -> [f64; 3] {
        let u = t - self.t0;
        std::array::from_fn(|i| {
            self.position[i] + self.velocity[i] * u + 0.5 * self.gravity[i] * u * u
        })
    }

    /// `b'(t) = v0 + g (t - t0)`.
    pub fn velocity(&self, t: f64) -> [f64; 3] {
        let u = t - self.t0;
        std::array::from_fn(|i| self.velocity[i] + self.gravity[i] * u)
    }
}

/// A predicted track: the not-a-knot cubic spline through timed samples.
#[derive(Clone, Debug, PartialEq)]
pub struct SplineTrack {
    t: Vec<f64>,
    p: Vec<[f64; 3]>,
    /// Second derivatives at the knots.
    m: Vec<[f64; 3]>,
}

impl SplineTrack {
    /// The spline through `samples` (`[t, x, y, z]` each): at least 4, all finite, `t`
    /// strictly increasing. `what` names the field in errors.
    pub fn new(samples: &[[f64; 4]], what: &str) -> Result<SplineTrack> {
        if samples.len() < 4 {
            return Err(Error::invalid(
                what,
                format!(
                    "needs at least 4 samples [t, x, y, z], got {}",
                    samples.len()
                ),
            ));
        }
        for (i, s) in samples.iter().enumerate() {
            if s.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    what,
                    format!("sample {i} is not finite: {s:?}"),
                ));
            }
            if i > 0 && s[0] <= samples[i - 1][0] {
                return Err(Error::invalid(
                    what,
                    format!(
                        "sample times must increase: sample {i} at t = {} after t = {}",
                        s[0],
                        samples[i - 1][0]
                    ),
                ));
            }
        }
        let t: Vec<f64> = samples.iter().map(|s| s[0]).collect();
        let p: Vec<[f64; 3]> = samples.iter().map(|s| [s[1], s[2], s[3]]).collect();
        let m = not_a_knot_second_derivatives(&t, &p);
        Ok(SplineTrack { t, p, m })
    }

    /// The samples `[t, x, y, z]` the spline passes through, as given.
    pub fn samples(&self) -> Vec<[f64; 4]> {
        self.t
            .iter()
            .zip(&self.p)
            .map(|(&t, p)| [t, p[0], p[1], p[2]])
            .collect()
    }

    /// The span `[t_0, t_n]` of the samples, s.
    pub fn span(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    /// The interval `i` with `t_i <= t <= t_{i+1}` and its `(h, a, b)`; `None` outside
    /// the span.
    fn locate(&self, t: f64) -> Option<(usize, f64, f64, f64)> {
        let (lo, hi) = self.span();
        if !(lo..=hi).contains(&t) {
            return None;
        }
        let i = self
            .t
            .partition_point(|&x| x <= t)
            .clamp(1, self.t.len() - 1)
            - 1;
        let h = self.t[i + 1] - self.t[i];
        let a = (self.t[i + 1] - t) / h;
        Some((i, h, a, 1.0 - a))
    }

    /// `S(t)`; `None` outside the span.
    pub fn position(&self, t: f64) -> Option<[f64; 3]> {
        let (i, h, a, b) = self.locate(t)?;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        Some(std::array::from_fn(|d| {
            a * self.p[i][d]
                + b * self.p[i + 1][d]
                + ((a * a * a - a) * m0[d] + (b * b * b - b) * m1[d]) * h * h / 6.0
        }))
    }

    /// `S'(t)`; `None` outside the span.
    pub fn velocity(&self, t: f64) -> Option<[f64; 3]> {
        let (i, h, a, b) = self.locate(t)?;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        Some(std::array::from_fn(|d| {
            (self.p[i + 1][d] - self.p[i][d]) / h
                + (-(3.0 * a * a - 1.0) * m0[d] + (3.0 * b * b - 1.0) * m1[d]) * h / 6.0
        }))
    }
}

/// The not-a-knot spline's second derivatives `M_0 .. M_n` (see the module docs):
/// `M_1 .. M_{n-1}` by the Thomas algorithm, then `M_0`, `M_n` from the end conditions.
fn not_a_knot_second_derivatives(t: &[f64], p: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = t.len() - 1; // intervals, >= 3
    let h: Vec<f64> = (0..n).map(|i| t[i + 1] - t[i]).collect();
    let k = n - 1; // unknowns M_1 .. M_{n-1}
    let (mut sub, mut diag, mut sup) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    let mut rhs = vec![[0.0; 3]; k];
    for r in 0..k {
        let i = r + 1;
        sub[r] = h[i - 1];
        diag[r] = 2.0 * (h[i - 1] + h[i]);
        sup[r] = h[i];
        rhs[r] = std::array::from_fn(|d| {
            6.0 * ((p[i + 1][d] - p[i][d]) / h[i] - (p[i][d] - p[i - 1][d]) / h[i - 1])
        });
    }
    // M_0 = (1 + h0/h1) M_1 - (h0/h1) M_2, folded into the first row.
    let q0 = h[0] / h[1];
    diag[0] += h[0] * (1.0 + q0);
    sup[0] -= h[0] * q0;
    // M_n = (1 + h_{n-1}/h_{n-2}) M_{n-1} - (h_{n-1}/h_{n-2}) M_{n-2}, into the last.
    let qn = h[n - 1] / h[n - 2];
    diag[k - 1] += h[n - 1] * (1.0 + qn);
    sub[k - 1] -= h[n - 1] * qn;
    // Thomas forward sweep and back substitution.
    for r in 1..k {
        let w = sub[r] / diag[r - 1];
        diag[r] -= w * sup[r - 1];
        let prev = rhs[r - 1];
        for (x, pv) in rhs[r].iter_mut().zip(prev) {
            *x -= w * pv;
        }
    }
    let mut inner = vec![[0.0; 3]; k];
    for r in (0..k).rev() {
        let next = if r + 1 < k { inner[r + 1] } else { [0.0; 3] };
        let up = if r + 1 < k { sup[r] } else { 0.0 };
        inner[r] = std::array::from_fn(|d| (rhs[r][d] - up * next[d]) / diag[r]);
    }
    let mut m = Vec::with_capacity(n + 1);
    m.push(std::array::from_fn(|d| {
        (1.0 + q0) * inner[0][d] - q0 * inner[1][d]
    }));
    m.extend_from_slice(&inner);
    m.push(std::array::from_fn(|d| {
        (1.0 + qn) * inner[k - 1][d] - qn * inner[k - 2][d]
    }));
    m
}

/// Where the ball is over time.
#[derive(Clone, Debug, PartialEq)]
pub enum BallTrack {
    /// Free flight under gravity.
    Ballistic(Ballistic),
    /// A predicted track through timed samples.
    Spline(SplineTrack),
}

impl BallTrack {
    /// The ball's position at `t` (`None`: outside a predicted track's span).
    pub fn position(&self, t: f64) -> Option<[f64; 3]> {
        match self {
            BallTrack::Ballistic(b) => Some(b.position(t)),
            BallTrack::Spline(s) => s.position(t),
        }
    }

    /// The ball's velocity at `t` (`None`: outside a predicted track's span).
    pub fn velocity(&self, t: f64) -> Option<[f64; 3]> {
        match self {
            BallTrack::Ballistic(b) => Some(b.velocity(t)),
            BallTrack::Spline(s) => s.velocity(t),
        }
    }
}

/// The closest approach of the tip to the ball at the same time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// The smallest tip-to-ball distance, m (`+inf`: no counted sample).
    pub distance: f64,
    /// Its time, s (NaN when nothing counted): the hit time, `(segment + weight) dt`.
    pub time: f64,
    /// The sample that starts the segment of the hit (`usize::MAX` when nothing counted).
    pub segment: usize,
    /// Where in the segment, `0 <= weight <= 1` (0 when the segment is a single sample):
    /// the tip's position, velocity and axis at the hit are `(1 - w) x_k + w x_{k+1}`.
    pub weight: f64,
}

impl Approach {
    /// Nothing counted.
    pub const NONE: Approach = Approach {
        distance: f64::INFINITY,
        time: f64::NAN,
        segment: usize::MAX,
        weight: 0.0,
    };

    /// `(1 - w) x_k + w x_{k+1}` of per-sample values `x` at the hit (`None` when nothing
    /// counted).
    pub fn lerp(&self, x: &[[f64; 3]]) -> Option<[f64; 3]> {
        let k = self.segment;
        let a = *x.get(k)?;
        let b = if self.weight > 0.0 { *x.get(k + 1)? } else { a };
        Some(std::array::from_fn(|d| a[d] + self.weight * (b[d] - a[d])))
    }
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]) * (a[i] - b[i])).sum()
}

/// The closed-form minimum of `|r0 + w (r1 - r0)|^2` over `w in [0, 1]`: `(d2, w)`, the
/// segment step of every engine (`w = clamp(-r0.dr / dr.dr, 0, 1)`, `w = 0` when
/// `dr = 0`).
pub fn segment_min(r0: [f64; 3], r1: [f64; 3]) -> (f64, f64) {
    let dr: [f64; 3] = std::array::from_fn(|d| r1[d] - r0[d]);
    let dd = dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2];
    let w = if dd > 0.0 {
        (-(r0[0] * dr[0] + r0[1] * dr[1] + r0[2] * dr[2]) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let m: [f64; 3] = std::array::from_fn(|d| r0[d] + w * dr[d]);
    (m[0] * m[0] + m[1] * m[1] + m[2] * m[2], w)
}

/// The closest approach (see the module docs) of the tip path `tip` (sample `k` at
/// `t_k = k dt`) to `track` over the samples `window = (k0, k1)` inclusive (`k0 > k1`:
/// none).
pub fn closest_approach(
    track: &BallTrack,
    tip: &[[f64; 3]],
    dt: f64,
    window: (usize, usize),
) -> Approach {
    let times: Vec<f64> = (0..tip.len()).map(|k| k as f64 * dt).collect();
    closest_approach_at(track, &times, tip, window)
}

/// [`closest_approach`] of a tip path sampled at `times` (one per tip sample, increasing;
/// a recorded or written trajectory's own times): the time inside segment `k` is
/// `t_k + w (t_{k+1} - t_k)`.
pub fn closest_approach_at(
    track: &BallTrack,
    times: &[f64],
    tip: &[[f64; 3]],
    (k0, k1): (usize, usize),
) -> Approach {
    let k1 = k1.min(tip.len().min(times.len()).saturating_sub(1));
    let at = |k: usize, w: f64| {
        if w > 0.0 {
            times[k] + w * (times[k + 1] - times[k])
        } else {
            times[k]
        }
    };
    // (d2, segment, weight) of the best segment, the first on ties
    let mut best = (f64::INFINITY, usize::MAX, 0.0);
    let mut prev: Option<[f64; 3]> = None;
    for (k, p) in tip.iter().enumerate().take(k1 + 1).skip(k0) {
        let Some(b) = track.position(times[k]) else {
            prev = None;
            continue;
        };
        let r: [f64; 3] = std::array::from_fn(|d| p[d] - b[d]);
        let (d2, seg, w) = match prev {
            Some(r0) => {
                let (d2, w) = segment_min(r0, r);
                (d2, k - 1, w)
            }
            None => (dist2(*p, b), k, 0.0),
        };
        if d2 < best.0 {
            best = (d2, seg, w);
        }
        prev = Some(r);
    }
    let (d2, seg, w) = best;
    if seg == usize::MAX {
        return Approach::NONE;
    }
    let found = Approach {
        distance: d2.sqrt(),
        time: at(seg, w),
        segment: seg,
        weight: w,
    };
    if seg + 1 > k1 || track.position(times[seg + 1]).is_none() {
        return found;
    }
    // Refine on the segment with the ball's own track (the closed form took the ball as
    // linear between samples too).
    let gap = |w: f64| -> f64 {
        let p: [f64; 3] =
            std::array::from_fn(|d| tip[seg][d] + w * (tip[seg + 1][d] - tip[seg][d]));
        track
            .position(at(seg, w))
            .map_or(f64::INFINITY, |b| dist2(p, b))
    };
    let mut cands = vec![(gap(w), w)];
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (gap(x1), gap(x2));
    for _ in 0..GOLDEN_ITERATIONS {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = gap(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = gap(x2);
        }
    }
    cands.push(if f1 <= f2 { (f1, x1) } else { (f2, x2) });
    cands.push((gap(0.0), 0.0));
    cands.push((gap(1.0), 1.0));
    let (g2, gw) = cands
        .into_iter()
        .fold((f64::INFINITY, 0.0), |a, c| if c.0 < a.0 { c } else { a });
    if !g2.is_finite() {
        return found;
    }
    Approach {
        distance: g2.sqrt(),
        time: at(seg, gw),
        segment: seg,
        weight: gw,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight() -> Ballistic {
        Ballistic {
            t0: 0.1,
            position: [1.2, -0.3, 0.4],
            velocity: [-2.0, 0.5, 1.5],
            gravity: DEFAULT_GRAVITY,
        }
    }

    #[test]
    fn the_spline_reproduces_a_sampled_flight_between_irregular_samples() {
        let f = flight();
        let times = [0.0, 0.07, 0.21, 0.26, 0.4, 0.61, 0.66, 0.9];
        let samples: Vec<[f64; 4]> = times
            .iter()
            .map(|&t| {
                let p = f.position(t);
                [t, p[0], p[1], p[2]]
            })
            .collect();
        let s = SplineTrack::new(&samples, "track").unwrap();
        for i in 0..=180 {
            let t = 0.9 * i as f64 / 180.0;
            let (a, b) = (s.position(t).unwrap(), f.position(t));
            let (va, vb) = (s.velocity(t).unwrap(), f.velocity(t));
            for d in 0..3 {
                assert!((a[d] - b[d]).abs() < 1e-12, "t {t}: {a:?} vs {b:?}");
                assert!((va[d] - vb[d]).abs() < 1e-10, "t {t}: {va:?} vs {vb:?}");
            }
        }
        assert_eq!(s.position(0.9 + 1e-9), None);
        assert_eq!(s.position(-1e-9), None);
    }

    #[test]
    fn the_spline_reproduces_a_cubic_and_is_c2() {
        // Not-a-knot reproduces every cubic exactly.
        let c = |t: f64| [t * t * t - 2.0 * t, 0.5 * t * t, 3.0 - t * t * t];
        let times = [0.0, 0.3, 0.35, 1.0, 1.7];
        let samples: Vec<[f64; 4]> = times
            .iter()
            .map(|&t| {
                let p = c(t);
                [t, p[0], p[1], p[2]]
            })
            .collect();
        let s = SplineTrack::new(&samples, "track").unwrap();
        for i in 0..=100 {
            let t = 1.7 * i as f64 / 100.0;
            let (a, b) = (s.position(t).unwrap(), c(t));
            for d in 0..3 {
                assert!((a[d] - b[d]).abs() < 1e-11, "t {t}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn the_refined_approach_finds_a_crossing_between_samples() {
        // The tip moves along x at 1 m/s; the ball, in flight, is at the tip's point
        // (0.37, 0, 0) at t = 0.37 s, between the samples of dt = 0.1 s.
        let t_hit = 0.37;
        let v = [1.0 - 2.0, 0.5, 3.0];
        let g = DEFAULT_GRAVITY;
        let at = [t_hit, 0.0, 0.0];
        let f = Ballistic {
            t0: t_hit,
            position: at,
            velocity: v,
            gravity: g,
        };
        let tip: Vec<[f64; 3]> = (0..=10).map(|k| [k as f64 * 0.1, 0.0, 0.0]).collect();
        let a = closest_approach(&BallTrack::Ballistic(f), &tip, 0.1, (0, 10));
        assert!(a.distance < 1e-9, "{a:?}");
        assert!((a.time - t_hit).abs() < 1e-6, "{a:?}");
        // The sampled miss alone is far larger: at t = 0.4 the ball is 9 cm away.
        let b4 = f.position(0.4);
        assert!(dist2(b4, tip[4]).sqrt() > 0.05);
        // A window that leaves the crossing out does not find it.
        let late = closest_approach(&BallTrack::Ballistic(f), &tip, 0.1, (6, 10));
        assert!(late.distance > 0.1 && late.time >= 0.6 - 1e-12, "{late:?}");
        // An empty window counts nothing.
        let none = closest_approach(&BallTrack::Ballistic(f), &tip, 0.1, (5, 4));
        assert!(none.distance.is_infinite() && none.time.is_nan());
    }

    #[test]
    fn a_resting_ball_is_missed_by_its_distance_to_the_tip_polyline() {
        // A ball at rest: the refined miss is the exact distance from the ball to the
        // piecewise-linear tip path near the closest sample (point to segment).
        let c = [0.3, 0.1, -0.2];
        let still = Ballistic {
            t0: 0.0,
            position: c,
            velocity: [0.0; 3],
            gravity: [0.0; 3],
        };
        let dt = 0.05;
        let tip: Vec<[f64; 3]> = (0..=20)
            .map(|k| {
                let t = k as f64 * dt;
                [t.cos() * 0.4, t.sin() * 0.3, -0.2 + 0.1 * t]
            })
            .collect();
        let segment = |a: [f64; 3], b: [f64; 3]| -> (f64, f64) {
            let ab: [f64; 3] = std::array::from_fn(|d| b[d] - a[d]);
            let ac: [f64; 3] = std::array::from_fn(|d| c[d] - a[d]);
            let w = ((0..3).map(|d| ab[d] * ac[d]).sum::<f64>()
                / (0..3).map(|d| ab[d] * ab[d]).sum::<f64>())
            .clamp(0.0, 1.0);
            let p: [f64; 3] = std::array::from_fn(|d| a[d] + w * ab[d]);
            (dist2(p, c).sqrt(), w)
        };
        let (want, k, w) = (0..20)
            .map(|k| {
                let (d, w) = segment(tip[k], tip[k + 1]);
                (d, k, w)
            })
            .fold(
                (f64::INFINITY, 0, 0.0),
                |b, x| if x.0 < b.0 { x } else { b },
            );
        let sampled = (0..=20)
            .map(|k| dist2(tip[k], c).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(
            want < sampled - 1e-4,
            "the nearest point is between samples"
        );
        let a = closest_approach(&BallTrack::Ballistic(still), &tip, dt, (0, 20));
        assert!((a.distance - want).abs() < 1e-9, "{a:?} vs {want}");
        assert!(
            (a.time - (k as f64 + w) * dt).abs() < 1e-6,
            "{a:?} vs segment {k} at {w}"
        );
    }

    #[test]
    fn bad_samples_are_errors_naming_the_field() {
        let e = SplineTrack::new(&[[0.0; 4]; 3], "ball.trajectory.samples").unwrap_err();
        assert!(e.to_string().contains("ball.trajectory.samples"), "{e}");
        assert!(e.to_string().contains("at least 4"), "{e}");
        let mut s = vec![
            [0.0, 0.0, 0.0, 0.0],
            [0.1, 0.0, 0.0, 0.0],
            [0.1, 1.0, 0.0, 0.0],
        ];
        s.push([0.3, 0.0, 0.0, 0.0]);
        let e = SplineTrack::new(&s, "samples").unwrap_err();
        assert!(e.to_string().contains("must increase"), "{e}");
        s[2] = [0.2, f64::NAN, 0.0, 0.0];
        let e = SplineTrack::new(&s, "samples").unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }
}
