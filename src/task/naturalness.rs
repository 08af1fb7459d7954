//! Naturalness of a style: the Mahalanobis distance of `s` to the demonstrations' styles,
//!
//! ```text
//! d(s) = sqrt((s - mu)^T (Sigma + lambda I)^-1 (s - mu)) = |L^-1 (s - mu)|
//! ```
//!
//! with `mu` the mean of the rows of S (one per demonstration), `Sigma` their sample
//! covariance (denominator `M - 1`, or 1 for a single demonstration), the ridge
//! `lambda = 1e-6 * trace(Sigma) / J + 1e-12`, which keeps the inverse defined when the
//! demonstrations do not span style space, and `L` the lower Cholesky factor of
//! `Sigma + lambda I = L L^T`. A demonstration's own style is typically at distance ~1-2;
//! `d` grows as the style leaves the demonstrated region.
//!
//! The same statistics whiten style space: `u = L^-1 (s - mu)` ([`Naturalness::whiten`])
//! has identity covariance over the demonstrations, `d(s) = |u|`, and `s = mu + L u`
//! ([`Naturalness::unwhiten`]) maps back; the sweep searches in these coordinates. This is
//! the one type for these statistics in the crate.
//!
//! [`DemoRange`] is the range `[min_m d(s_m), max_m d(s_m)]` of the demonstrations' own
//! styles `s_m`; every result reports a style's naturalness next to it and flags a style
//! with `d(s) > max` as outside the demos' range (a style more typical than every demo,
//! `d(s) < min`, is not flagged: it is closer to their mean than any of them).

use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Mean and lower Cholesky factor of the regularised covariance of the demonstrations'
/// styles.
#[derive(Clone, Debug)]
pub struct Naturalness {
    mean: DVector<f64>,
    /// Lower Cholesky factor `L` of `Sigma + lambda I` (zero above the diagonal).
    l: DMatrix<f64>,
}

impl Naturalness {
    /// From the demonstrations' styles (each of length J, at least one).
    ///
    /// Errors on no styles, zero-length styles, styles of differing lengths, non-finite
    /// components, or (numerically) a covariance that is not positive definite.
    pub fn from_styles<S: AsRef<[f64]>>(styles: &[S]) -> Result<Naturalness> {
        let m = styles.len();
        if m == 0 {
            return Err(Error::invalid(
                "styles",
                "naturalness needs at least one demonstration style",
            ));
        }
        let j = styles[0].as_ref().len();
        if j == 0 {
            return Err(Error::invalid("styles", "styles have no components"));
        }
        for (k, s) in styles.iter().enumerate() {
            let s = s.as_ref();
            if s.len() != j {
                return Err(Error::Dimension {
                    what: format!("style of demonstration {}", k + 1),
                    expected: j,
                    got: s.len(),
                });
            }
            if s.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    "styles",
                    format!("style of demonstration {} is not finite", k + 1),
                ));
            }
        }
        let mut mean = DVector::zeros(j);
        for s in styles {
            mean += DVector::from_column_slice(s.as_ref());
        }
        mean /= m as f64;
        let mut cov = DMatrix::zeros(j, j);
        for s in styles {
            let d = DVector::from_column_slice(s.as_ref()) - &mean;
            cov += &d * d.transpose();
        }
        cov /= (m.max(2) - 1) as f64;
        let lambda = 1e-6 * cov.trace() / j as f64 + 1e-12;
        for i in 0..j {
            cov[(i, i)] += lambda;
        }
        let l = cov
            .cholesky()
            .map(|c| c.unpack())
            .ok_or_else(|| Error::Numerical {
                what: "naturalness".into(),
                message: "style covariance is not positive definite".into(),
            })?;
        Ok(Naturalness { mean, l })
    }

    /// Style dimension J.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The demonstrations' mean style `mu` (the most natural style, `u = 0`).
    pub fn mean(&self) -> &[f64] {
        self.mean.as_slice()
    }

    /// The lower Cholesky factor `L` of `Sigma + lambda I` (J x J, zero above the
    /// diagonal).
    pub fn cholesky_l(&self) -> &DMatrix<f64> {
        &self.l
    }

    /// The columns of `L` as [`Naturalness::unwhiten`] maps the unit vectors,
    /// `ds/du_i = unwhiten(e_i) - mu`, row-major `J x J` (entry `r * J + i` is row `r` of
    /// column `i`): the chain factor of every derivative taken in whitened coordinates.
    pub fn unwhiten_columns(&self) -> Vec<f64> {
        let jn = self.dim();
        let mut lcol = vec![0.0; jn * jn];
        let mut e = vec![0.0; jn];
        let mut col = vec![0.0; jn];
        for i in 0..jn {
            e.iter_mut().for_each(|v| *v = 0.0);
            e[i] = 1.0;
            self.unwhiten_into(&e, &mut col);
            for r in 0..jn {
                lcol[r * jn + i] = col[r] - self.mean()[r];
            }
        }
        lcol
    }

    /// Mahalanobis distance `|L^-1 (s - mu)|` of `s` (length J; panics otherwise).
    /// No allocation for `J <= 16`.
    pub fn distance(&self, s: &[f64]) -> f64 {
        assert_eq!(s.len(), self.dim(), "naturalness: style length");
        let j = self.dim();
        let mut buf = [0.0f64; 16];
        let mut heap = Vec::new();
        let u = if j <= 16 {
            &mut buf[..j]
        } else {
            heap.resize(j, 0.0);
            &mut heap[..]
        };
        self.whiten_into(s, u);
        u.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// [`Naturalness::distance`] of an f32 style (as the engines see it), computed in f64.
    /// No allocation for `J <= 16`.
    pub fn distance_f32(&self, s: &[f32]) -> f64 {
        let j = self.dim();
        if j > 16 {
            let s: Vec<f64> = s.iter().map(|&x| x as f64).collect();
            return self.distance(&s);
        }
        let mut s64 = [0.0f64; 16];
        for (a, b) in s64.iter_mut().zip(s) {
            *a = *b as f64;
        }
        self.distance(&s64[..j])
    }

    /// Whitened coordinates `u = L^-1 (s - mu)` of a style `s` (length J; panics
    /// otherwise), so that `distance(s) = |u|`.
    pub fn whiten(&self, s: &[f64]) -> Vec<f64> {
        let mut u = vec![0.0; self.dim()];
        self.whiten_into(s, &mut u);
        u
    }

    /// The style `s = mu + L u` of whitened coordinates `u` (length J; panics
    /// otherwise); the inverse of [`Naturalness::whiten`].
    pub fn unwhiten(&self, u: &[f64]) -> Vec<f64> {
        let mut s = vec![0.0; self.dim()];
        self.unwhiten_into(u, &mut s);
        s
    }

    /// [`Naturalness::whiten`] into `u` (forward substitution, no allocation). Both
    /// slices have length J; panics otherwise.
    #[allow(clippy::needless_range_loop)]
    pub fn whiten_into(&self, s: &[f64], u: &mut [f64]) {
        let j = self.dim();
        assert_eq!(s.len(), j, "naturalness: style length");
        assert_eq!(u.len(), j, "naturalness: whitened length");
        for r in 0..j {
            let mut acc = s[r] - self.mean[r];
            for c in 0..r {
                acc -= self.l[(r, c)] * u[c];
            }
            u[r] = acc / self.l[(r, r)];
        }
    }

    /// [`Naturalness::unwhiten`] into `s` (no allocation). Both slices have length J;
    /// panics otherwise.
    #[allow(clippy::needless_range_loop)]
    pub fn unwhiten_into(&self, u: &[f64], s: &mut [f64]) {
        let j = self.dim();
        assert_eq!(u.len(), j, "naturalness: whitened length");
        assert_eq!(s.len(), j, "naturalness: style length");
        for r in 0..j {
            let mut acc = self.mean[r];
            for c in 0..=r {
                acc += self.l[(r, c)] * u[c];
            }
            s[r] = acc;
        }
    }
}

/// The naturalness of the demonstrations' own styles: `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DemoRange {
    /// The smallest naturalness of a demonstration's style.
    pub min: f64,
    /// The largest.
    pub max: f64,
}

impl DemoRange {
    /// Whether a naturalness `n` is outside the range, i.e. `n > max` (or not finite).
    pub fn outside(&self, n: f64) -> bool {
        n.is_nan() || n > self.max
    }

    /// `"demos 0.60-3.40"`.
    pub fn label(&self) -> String {
        format!("demos {:.2}-{:.2}", self.min, self.max)
    }
}

impl Naturalness {
    /// The [`DemoRange`] of `styles` (the demonstrations' styles these statistics were
    /// made from; each of length J, panics otherwise). Empty: `[inf, -inf]`.
    pub fn demo_range<S: AsRef<[f64]>>(&self, styles: &[S]) -> DemoRange {
        let d: Vec<f64> = styles.iter().map(|s| self.distance(s.as_ref())).collect();
        DemoRange {
            min: d.iter().copied().fold(f64::INFINITY, f64::min),
            max: d.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_aligned_gaussian() {
        // Styles on a cross: variance 2/3*... computed by hand: x in {-1,0,1} (y = 0) and y in {-2, 2}.
        let styles = vec![
            vec![-1.0, 0.0],
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![0.0, -2.0],
            vec![0.0, 2.0],
        ];
        let n = Naturalness::from_styles(&styles).unwrap();
        // var_x = 2/4 = 0.5, var_y = 8/4 = 2, cov = 0.
        let d = n.distance(&[1.0, 0.0]);
        assert!((d - (1.0f64 / 0.5).sqrt()).abs() < 1e-5, "{d}");
        let d = n.distance(&[0.0, 2.0]);
        assert!((d - (4.0f64 / 2.0).sqrt()).abs() < 1e-5, "{d}");
        assert!(n.distance(&[0.0, 0.0]) < 1e-12);
        let r = n.demo_range(&styles);
        assert!(
            (r.min - 0.0).abs() < 1e-6 && (r.max - 2.0f64.sqrt()).abs() < 1e-5,
            "{r:?}"
        );
        assert!(!r.outside(0.0) && !r.outside(1.0) && r.outside(1.5) && r.outside(f64::NAN));
        assert_eq!(r.label(), format!("demos 0.00-{:.2}", r.max));
        assert!(Naturalness::from_styles::<Vec<f64>>(&[]).is_err());
        assert!(Naturalness::from_styles(&[vec![1.0], vec![1.0, 2.0]]).is_err());
    }

    #[test]
    fn whitening_round_trips_and_matches_the_quadratic_form() {
        let styles = vec![
            vec![0.3, -1.0, 2.0],
            vec![0.5, -0.2, 1.0],
            vec![-0.1, 0.4, 1.5],
            vec![0.2, 0.1, 0.2],
            vec![0.9, -0.7, 1.1],
        ];
        let n = Naturalness::from_styles(&styles).unwrap();
        let l = n.cholesky_l();
        assert_eq!((l.nrows(), l.ncols()), (3, 3));
        assert_eq!((l[(0, 1)], l[(0, 2)], l[(1, 2)]), (0.0, 0.0, 0.0));
        let inv = (l * l.transpose()).try_inverse().unwrap();
        let mu = DVector::from_column_slice(n.mean());
        for s in [[0.0, 0.0, 0.0], [1.0, -2.0, 3.0], [0.3, -1.0, 2.0]] {
            let d = DVector::from_column_slice(&s) - &mu;
            let q = (d.transpose() * &inv * &d)[(0, 0)].sqrt();
            let u = n.whiten(&s);
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((n.distance(&s) - q).abs() < 1e-9 * (1.0 + q), "{q}");
            assert!((norm - n.distance(&s)).abs() < 1e-12 * (1.0 + q));
            let back = n.unwhiten(&u);
            for i in 0..3 {
                assert!((back[i] - s[i]).abs() < 1e-12);
            }
        }
        assert!(n.distance(n.mean()) < 1e-12);
        assert_eq!(n.unwhiten(&[0.0; 3]), n.mean().to_vec());
        // Whitened demonstrations have (nearly) identity sample covariance.
        let us: Vec<Vec<f64>> = styles.iter().map(|s| n.whiten(s)).collect();
        for a in 0..3 {
            for b in 0..3 {
                let c: f64 = us.iter().map(|u| u[a] * u[b]).sum::<f64>() / 4.0;
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((c - want).abs() < 1e-5, "{a} {b} {c}");
            }
        }
    }

    #[test]
    fn f32_distance_matches_f64() {
        let styles = vec![vec![0.3, -1.0], vec![0.5, -0.2], vec![-0.1, 0.4]];
        let n = Naturalness::from_styles(&styles).unwrap();
        for s in [[0.25f32, -0.5], [1.0, 2.0]] {
            let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
            assert_eq!(n.distance_f32(&s), n.distance(&s64));
        }
    }

    #[test]
    fn single_demonstration_and_invalid_styles() {
        // One demonstration: Sigma = 0, only the ridge 1e-12 remains.
        let n = Naturalness::from_styles(&[vec![1.0, 2.0]]).unwrap();
        assert!(n.distance(&[1.0, 2.0]) < 1e-12);
        assert!((n.distance(&[1.001, 2.0]) - 1e3).abs() < 1.0);
        assert!(Naturalness::from_styles(&[vec![1.0, f64::NAN]]).is_err());
        assert!(Naturalness::from_styles(&[vec![1.0], vec![f64::INFINITY]]).is_err());
        assert!(Naturalness::from_styles::<Vec<f64>>(&[vec![]]).is_err());
    }
}
