//! Naturalness of a style: the Mahalanobis distance of `s` to the demonstrations' styles,
//!
//! ```text
//! d(s) = sqrt((s - mu)^T (Sigma + lambda I)^-1 (s - mu))
//! ```
//!
//! with `mu` the mean of the rows of S (one per demonstration), `Sigma` their sample
//! covariance (denominator `M - 1`, or 1 for a single demonstration) and the ridge
//! `lambda = 1e-6 * trace(Sigma) / J + 1e-12`, which keeps the inverse defined when the
//! demonstrations do not span style space. A demonstration's own style is typically at
//! distance ~1-2; `d` grows as the style leaves the demonstrated region.

use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Mean and regularised inverse covariance of the demonstrations' styles.
#[derive(Clone, Debug)]
pub struct Naturalness {
    mean: DVector<f64>,
    inv_cov: DMatrix<f64>,
}

impl Naturalness {
    /// From the demonstrations' styles (each of length J, at least one).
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
        let inv_cov = cov
            .cholesky()
            .map(|c| c.inverse())
            .ok_or_else(|| Error::Numerical {
                what: "naturalness".into(),
                message: "style covariance is not positive definite".into(),
            })?;
        Ok(Naturalness { mean, inv_cov })
    }

    /// Style dimension J.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The demonstrations' mean style.
    pub fn mean(&self) -> &[f64] {
        self.mean.as_slice()
    }

    /// Mahalanobis distance of `s` (length J; panics otherwise).
    pub fn distance(&self, s: &[f64]) -> f64 {
        assert_eq!(s.len(), self.dim(), "naturalness: style length");
        let d = DVector::from_column_slice(s) - &self.mean;
        (d.transpose() * &self.inv_cov * &d)[(0, 0)].max(0.0).sqrt()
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
        assert!(Naturalness::from_styles::<Vec<f64>>(&[]).is_err());
        assert!(Naturalness::from_styles(&[vec![1.0], vec![1.0, 2.0]]).is_err());
    }
}
