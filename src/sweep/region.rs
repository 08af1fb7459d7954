//! The search region: the box the demonstrations' styles span, grown by a factor.
//!
//! With the demonstrated styles `s^(1..M)` (the rows of `S`), per style dimension `j`
//!
//! ```text
//! lo_j = min_m s_j^(m) - g * w_j,    hi_j = max_m s_j^(m) + g * w_j,    w_j = max(max_m s_j^(m) - min_m s_j^(m), w_min)
//! ```
//!
//! where `g` is the growth factor ([`DEFAULT_GROWTH`] = 0.5: the box is twice the demos'
//! span in every dimension, centred on it) and `w_min = 1e-3 * max_j w_j` keeps a
//! dimension the demos do not vary in from collapsing to a point. The cover maps a unit
//! point `u in [0, 1)^J` to `s = lo + u * (hi - lo)`. Distances between candidates (for
//! "distinct") are measured in the region's normalised coordinates `(s_j - lo_j) / (hi_j - lo_j)`.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::{Error, Result};

/// Default growth factor `g` of the demos' style box (each side moves out by `g` spans).
pub const DEFAULT_GROWTH: f64 = 0.5;

/// An axis-aligned box in style space.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Region {
    /// Lower corner, one entry per style dimension.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// The growth factor the box was built with.
    pub growth: f64,
}

impl Region {
    /// The box spanned by `styles` (row-major `m x dims`) grown by `growth` spans per side.
    pub fn from_styles(styles: &[f64], dims: usize, growth: f64) -> Result<Self> {
        if dims == 0 {
            return Err(Error::invalid("styles", "style dimension is 0"));
        }
        if styles.is_empty() || !styles.len().is_multiple_of(dims) {
            return Err(Error::Dimension {
                what: "demo styles (rows x dims)".into(),
                expected: dims,
                got: styles.len(),
            });
        }
        if !(growth.is_finite() && growth >= 0.0) {
            return Err(Error::invalid(
                "growth",
                format!("must be a finite number >= 0, got {growth}"),
            ));
        }
        if let Some(bad) = styles.iter().find(|x| !x.is_finite()) {
            return Err(Error::invalid(
                "styles",
                format!("non-finite style entry {bad}"),
            ));
        }
        let mut mn = vec![f64::INFINITY; dims];
        let mut mx = vec![f64::NEG_INFINITY; dims];
        for row in styles.chunks_exact(dims) {
            for j in 0..dims {
                mn[j] = mn[j].min(row[j]);
                mx[j] = mx[j].max(row[j]);
            }
        }
        let widest = (0..dims).map(|j| mx[j] - mn[j]).fold(0.0, f64::max);
        let w_min = if widest > 0.0 { 1e-3 * widest } else { 1.0 };
        let (mut lo, mut hi) = (vec![0.0; dims], vec![0.0; dims]);
        for j in 0..dims {
            let w = (mx[j] - mn[j]).max(w_min);
            let mid = 0.5 * (mx[j] + mn[j]);
            let half = 0.5 * w + growth * w;
            lo[j] = mid - half;
            hi[j] = mid + half;
        }
        Ok(Region { lo, hi, growth })
    }

    /// The number of style dimensions.
    pub fn dims(&self) -> usize {
        self.lo.len()
    }

    /// Side lengths `hi - lo`.
    pub fn widths(&self) -> Vec<f64> {
        self.lo.iter().zip(&self.hi).map(|(l, h)| h - l).collect()
    }

    /// Maps a unit point `u` to the style `lo + u (hi - lo)`, written into `out`.
    pub fn map_unit(&self, u: &[f64], out: &mut [f64]) {
        for j in 0..self.dims() {
            out[j] = self.lo[j] + u[j] * (self.hi[j] - self.lo[j]);
        }
    }

    /// The normalised coordinates `(s - lo) / (hi - lo)` of a style.
    pub fn to_unit(&self, s: &[f64]) -> Vec<f64> {
        (0..self.dims())
            .map(|j| (s[j] - self.lo[j]) / (self.hi[j] - self.lo[j]))
            .collect()
    }

    /// Euclidean distance between two styles in normalised coordinates.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        (0..self.dims())
            .map(|j| {
                let d = (a[j] - b[j]) / (self.hi[j] - self.lo[j]);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }

    /// Whether `s` lies inside the box (boundary included).
    pub fn contains(&self, s: &[f64]) -> bool {
        (0..self.dims()).all(|j| s[j] >= self.lo[j] && s[j] <= self.hi[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_is_demo_span_grown_per_side() {
        // Two dims: span [0, 2] and [-1, 3]; growth 0.5 adds half a span per side.
        let styles = [0.0, -1.0, 2.0, 3.0, 1.0, 0.0];
        let r = Region::from_styles(&styles, 2, 0.5).unwrap();
        assert_eq!(r.lo, vec![-1.0, -3.0]);
        assert_eq!(r.hi, vec![3.0, 5.0]);
        let mut s = [0.0; 2];
        r.map_unit(&[0.5, 0.25], &mut s);
        assert_eq!(s, [1.0, -1.0]);
        assert_eq!(r.to_unit(&s), vec![0.5, 0.25]);
        assert!((r.distance(&[-1.0, -3.0], &[3.0, 5.0]) - 2f64.sqrt()).abs() < 1e-12);
        for row in styles.chunks_exact(2) {
            assert!(r.contains(row));
        }
        assert!(!r.contains(&[3.5, 0.0]));
    }

    #[test]
    fn growth_zero_is_the_tight_box_and_flat_dims_get_a_floor() {
        let styles = [0.0, 5.0, 4.0, 5.0];
        let r = Region::from_styles(&styles, 2, 0.0).unwrap();
        assert_eq!(r.lo[0], 0.0);
        assert_eq!(r.hi[0], 4.0);
        // The second dim does not vary: width floor 1e-3 * 4.
        assert!((r.hi[1] - r.lo[1] - 4e-3).abs() < 1e-12);
        assert!((0.5 * (r.hi[1] + r.lo[1]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(Region::from_styles(&[], 2, 0.5).is_err());
        assert!(Region::from_styles(&[1.0, 2.0, 3.0], 2, 0.5).is_err());
        assert!(Region::from_styles(&[1.0, f64::NAN], 2, 0.5).is_err());
        assert!(Region::from_styles(&[1.0, 2.0], 2, -1.0).is_err());
    }
}
