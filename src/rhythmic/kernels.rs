//! The periodic (von Mises) kernels of the rhythmic primitive and its forcing features.
//!
//! ```text
//! psi_i(phi) = exp(h_i (cos(phi - c_i) - 1)),   c_i = 2 pi i / N,  i = 0..N-1
//! n_i(phi)   = psi_i(phi) / sum_l psi_l(phi)     (no gating by phase: the forcing never fades)
//! ```
//!
//! Widths: `h_i = width_factor ln 2 / (1 - cos(pi / N))`, so that with `width_factor = 1`
//! neighbouring kernels cross at half height, as the discrete kernels do. The
//! normalisation is evaluated shifted by the largest exponent `m = max_l h_l (cos(phi -
//! c_l) - 1)`, identical to the quotient and never 0/0.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// N von Mises kernels on the circle (centres `c_i` in rad, widths `h_i` > 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicKernels {
    /// Centres `c_i`, rad, in [0, 2 pi).
    pub centers: Vec<f64>,
    /// Concentrations `h_i`, > 0.
    pub widths: Vec<f64>,
}

impl PeriodicKernels {
    /// `count` kernels spaced evenly on [0, 2 pi), widths `width_factor ln 2 / (1 - cos(pi / N))`.
    pub fn new(count: usize, width_factor: f64) -> Result<PeriodicKernels> {
        if count < 2 {
            return Err(Error::invalid(
                "kernels",
                format!("need at least 2 kernels, got {count}"),
            ));
        }
        if !(width_factor.is_finite() && width_factor > 0.0) {
            return Err(Error::invalid(
                "kernel width factor",
                format!("must be > 0, got {width_factor}"),
            ));
        }
        let gap = std::f64::consts::TAU / count as f64;
        let h = width_factor * std::f64::consts::LN_2 / (1.0 - (gap / 2.0).cos());
        Ok(PeriodicKernels {
            centers: (0..count).map(|i| i as f64 * gap).collect(),
            widths: vec![h; count],
        })
    }

    /// Checks lengths and values (finite centres, finite positive widths, at least one).
    pub fn validate(&self) -> Result<()> {
        if self.centers.is_empty() || self.centers.len() != self.widths.len() {
            return Err(Error::invalid(
                "kernels",
                format!(
                    "expected as many widths as centres (at least one), got {} and {}",
                    self.centers.len(),
                    self.widths.len()
                ),
            ));
        }
        if self.centers.iter().any(|c| !c.is_finite())
            || self.widths.iter().any(|h| !(h.is_finite() && *h > 0.0))
        {
            return Err(Error::invalid(
                "kernels",
                "centres must be finite and widths finite and > 0",
            ));
        }
        Ok(())
    }

    /// Number of kernels N.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Whether there are no kernels.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// `out[i] = psi_i(phi)`.
    pub fn eval(&self, phi: f64, out: &mut [f64]) {
        for ((o, c), h) in out.iter_mut().zip(&self.centers).zip(&self.widths) {
            *o = (h * ((phi - c).cos() - 1.0)).exp();
        }
    }

    /// `out[i] = psi_i(phi) / sum_l psi_l(phi)`, shifted by the largest exponent.
    pub fn normalized(&self, phi: f64, out: &mut [f64]) {
        let mut m = f64::NEG_INFINITY;
        for ((o, c), h) in out.iter_mut().zip(&self.centers).zip(&self.widths) {
            *o = h * ((phi - c).cos() - 1.0);
            m = m.max(*o);
        }
        let mut sum = 0.0;
        for o in out.iter_mut() {
            *o = (*o - m).exp();
            sum += *o;
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_cross_at_half_height_and_normalised_sum_to_one() {
        let k = PeriodicKernels::new(20, 1.0).unwrap();
        let mut psi = vec![0.0; 20];
        k.eval(std::f64::consts::PI / 20.0, &mut psi);
        assert!((psi[0] - 0.5).abs() < 1e-12 && (psi[1] - 0.5).abs() < 1e-12);
        for phi in [0.0, 1.0, 6.2, -3.0, 40.0] {
            k.normalized(phi, &mut psi);
            assert!((psi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // periodic: phi and phi + 2 pi give the same features
        let mut a = vec![0.0; 20];
        k.normalized(0.3 + std::f64::consts::TAU, &mut a);
        k.normalized(0.3, &mut psi);
        for (x, y) in a.iter().zip(&psi) {
            assert!((x - y).abs() < 1e-12);
        }
    }
}
