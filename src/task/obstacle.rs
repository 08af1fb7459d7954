//! The obstacle target: a box whose top face is `z = height` over the footprint
//! rectangle `[min_x, max_x] x [min_y, max_y]` (base frame), standing on `z = floor`.
//!
//! Clearance of one sample: the forearm segment `P(u) = E + u (T - E)`, `u in [0, 1]`
//! (elbow `E`, tip `T`; the tip is its `u = 1` end) is clipped to the footprint in xy
//! (Liang-Barsky on the slab `min <= x, y <= max`, boundaries inclusive; a segment with no
//! xy extent counts when its xy lies inside). If a part `[u_a, u_b]` remains, the
//! sample's clearance is `min(z(u_a), z(u_b)) - height` (z is linear along the segment);
//! otherwise the sample does not count. The motion's clearance is the minimum over the
//! samples (first sample on ties), `+inf` when no sample counts. Cleared when
//! `clearance >= margin`. Negative clearance means the forearm is inside the box.
//! The floor only describes the box (it is drawn, and validated below the top); the
//! measure treats everything over the footprint as having to pass above the top.

/// Default `floor`: ground level below a standing adult's shoulder, metres.
pub const DEFAULT_FLOOR: f64 = -1.45;

/// A box obstacle (metres, base frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// z of the top face.
    pub height: f64,
    /// z of the bottom face (`< height`; default [`DEFAULT_FLOOR`]).
    pub floor: f64,
    /// `[x, y]` of the footprint's lower corner.
    pub footprint_min: [f64; 2],
    /// `[x, y]` of the footprint's upper corner (each `>` the lower).
    pub footprint_max: [f64; 2],
    /// Required clearance above the top, metres (>= 0).
    pub margin: f64,
}

/// The result of [`clearance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Lowest height above the top of anything over the footprint (`+inf`: never over it).
    pub clearance: f64,
    /// Time of that sample (NaN when none counted).
    pub time: f64,
    /// Its index.
    pub index: Option<usize>,
}

/// The segment `elbow -> tip` clipped to the footprint: `Some((u_a, u_b))` or `None`.
pub fn clip_to_footprint(o: &Obstacle, elbow: [f64; 3], tip: [f64; 3]) -> Option<(f64, f64)> {
    let mut lo = 0.0f64;
    let mut hi = 1.0f64;
    for a in 0..2 {
        let p0 = elbow[a];
        let d = tip[a] - elbow[a];
        let (mn, mx) = (o.footprint_min[a], o.footprint_max[a]);
        if d == 0.0 {
            if p0 < mn || p0 > mx {
                return None;
            }
        } else {
            let u1 = (mn - p0) / d;
            let u2 = (mx - p0) / d;
            lo = lo.max(u1.min(u2));
            hi = hi.min(u1.max(u2));
        }
    }
    if lo <= hi {
        Some((lo, hi))
    } else {
        None
    }
}

/// The clearance of one sample (`None` when no part of the forearm is over the footprint).
pub fn sample_clearance(o: &Obstacle, elbow: [f64; 3], tip: [f64; 3]) -> Option<f64> {
    let (ua, ub) = clip_to_footprint(o, elbow, tip)?;
    let dz = tip[2] - elbow[2];
    let za = elbow[2] + ua * dz;
    let zb = elbow[2] + ub * dz;
    Some(za.min(zb) - o.height)
}

/// The clearance of a motion (elbow and tip points sampled at `times`, same lengths).
pub fn clearance(o: &Obstacle, times: &[f64], elbow: &[[f64; 3]], tip: &[[f64; 3]]) -> Clearance {
    let mut best = Clearance {
        clearance: f64::INFINITY,
        time: f64::NAN,
        index: None,
    };
    for (k, ((&t, &e), &p)) in times.iter().zip(elbow).zip(tip).enumerate() {
        if let Some(c) = sample_clearance(o, e, p) {
            if c < best.clearance || best.index.is_none() {
                best = Clearance {
                    clearance: c,
                    time: t,
                    index: Some(k),
                };
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed() -> Obstacle {
        Obstacle {
            height: 0.0,
            floor: DEFAULT_FLOOR,
            footprint_min: [0.0, -0.1],
            footprint_max: [0.2, 0.1],
            margin: 0.05,
        }
    }

    #[test]
    fn clipped_segment_lowest_point() {
        let o = boxed();
        // Sloping forearm from (-0.2, 0, 0.3) to (0.4, 0, 0.0): over x in [0, 0.2] it goes
        // from u = 1/3 (z = 0.2) to u = 2/3 (z = 0.1).
        let c = sample_clearance(&o, [-0.2, 0.0, 0.3], [0.4, 0.0, 0.0]).unwrap();
        assert!((c - 0.1).abs() < 1e-12, "{c}");
        // Entirely beside the footprint.
        assert_eq!(
            sample_clearance(&o, [-0.2, 0.2, 0.3], [0.4, 0.2, 0.0]),
            None
        );
        // Vertical forearm over the box: its lower end.
        let c = sample_clearance(&o, [0.1, 0.0, 0.5], [0.1, 0.0, 0.2]).unwrap();
        assert!((c - 0.2).abs() < 1e-12);
        // Tip inside the box: negative.
        let c = sample_clearance(&o, [0.1, 0.0, 0.3], [0.1, 0.05, -0.04]).unwrap();
        assert!((c + 0.04).abs() < 1e-12);
    }

    #[test]
    fn motion_minimum_and_never_over() {
        let o = boxed();
        let times = [0.0, 0.1, 0.2];
        let elbow = [[-1.0, 0.0, 0.5]; 3];
        let tip = [[-0.5, 0.0, 0.4], [0.1, 0.0, 0.1], [0.5, 0.0, 0.3]];
        let c = clearance(&o, &times, &elbow, &tip);
        assert_eq!(c.index, Some(1));
        assert!((c.clearance - 0.1).abs() < 1e-12);
        let c = clearance(&o, &times[..1], &elbow[..1], &tip[..1]);
        assert_eq!(c.clearance, f64::INFINITY);
        assert!(c.time.is_nan());
    }
}
