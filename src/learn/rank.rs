//! How many styles J to keep: the default rule, a leave-one-out cross-validation.
//!
//! The 99 %-energy rule of v0.1 counts how much of the *training* forcing energy the first
//! J singular vectors hold. On a smoothly decaying spectrum (real recordings) that is a
//! fragile number: noise directions hold energy too, the rule picks J = 10-11 of 34 and
//! flips between them on subsets. What matters for a style is whether it **generalises**:
//! whether it explains a demonstration that it was not learned from.
//!
//! **The rule.** Let `f_m` be row m of `F_target^all` (demo m's forcing targets, after the
//! optional DoF scaling). For each m, take the thin SVD of the other M - 1 rows and let
//! `V_J` hold their first J right singular vectors. The left-out error of J styles is
//!
//! ```text
//! e_m(J) = || f_m - V_J V_J^T f_m ||^2 / || f_m ||^2,     E(J) = mean_m e_m(J)
//! ```
//!
//! (`E(0) = 1`). Style J is **kept** when it explains at least [`MIN_GAIN`] of the
//! left-out forcing energy, `E(J - 1) - E(J) >= MIN_GAIN`, and J is the number of leading
//! styles kept (the first one that gains less ends the count). Directions that only fit
//! one demonstration's noise gain ~0 on the others, so a spectrum with a cliff gives the
//! J before the cliff (J = 3 on the built-in swings, 2 on the reaches); a smooth spectrum
//! gives the styles that each carry at least 1 % of an unseen motion. A set of M
//! demonstrations supports at most `M - 1` cross-validated styles.
//!
//! Cost: M thin SVDs of a `(D C) x (M - 1)` matrix, `O(M^3 D C)`.

use faer::Mat;

use crate::{Error, Result};

/// Least fraction of a left-out demonstration's forcing energy a kept style must explain.
pub const MIN_GAIN: f64 = 0.01;

/// What the cross-validation found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RankChoice {
    /// The chosen J (>= 1).
    pub styles: usize,
    /// `E(J)` for J = 0..=J_max: mean left-out error fraction (`E(0) = 1`).
    pub left_out_error: Vec<f64>,
}

impl RankChoice {
    /// One line saying why: e.g. "leave-one-out: styles 1-3 each explain >= 1 % of an
    /// unseen demonstration's forcing energy, style 4 explains 0.00 %".
    pub fn reason(&self) -> String {
        let j = self.styles;
        let gain = |k: usize| 100.0 * (self.left_out_error[k - 1] - self.left_out_error[k]);
        let kept = if j == 1 {
            "style 1 explains".to_string()
        } else {
            format!("styles 1-{j} each explain")
        };
        let next = if j + 1 < self.left_out_error.len() {
            format!(", style {} explains {:.2} %", j + 1, gain(j + 1))
        } else {
            String::from(", no further style can be cross-validated")
        };
        format!(
            "leave-one-out rule: {kept} >= {:.0} % of an unseen demonstration's forcing energy{next}; left-out error {:.2} %",
            100.0 * MIN_GAIN,
            100.0 * self.left_out_error[j]
        )
    }
}

/// Chooses J for the rows of `F_target^all` (one row per demonstration, equal lengths).
pub fn choose(rows: &[Vec<f64>]) -> Result<RankChoice> {
    let m = rows.len();
    if m < 2 {
        return Err(Error::invalid(
            "demonstrations",
            "style-count cross-validation needs at least 2",
        ));
    }
    let cols = rows[0].len();
    let jmax = m - 1;
    let mut sum = vec![0.0; jmax + 1];
    for out in 0..m {
        let f = &rows[out];
        let norm: f64 = f.iter().map(|v| v * v).sum();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(Error::invalid(
                "demonstrations",
                "a demonstration has no forcing (it is motionless or its targets are not finite)",
            ));
        }
        let a = Mat::<f64>::from_fn(cols, m - 1, |r, c| rows[if c < out { c } else { c + 1 }][r]);
        let svd = a.thin_svd().map_err(|e| Error::Numerical {
            what: "style-count cross-validation".into(),
            message: format!("{e:?}"),
        })?;
        let u = svd.U();
        let mut resid = norm;
        sum[0] += 1.0;
        for (j, s) in sum.iter_mut().enumerate().skip(1) {
            let p: f64 = (0..cols).map(|r| u[(r, j - 1)] * f[r]).sum();
            resid -= p * p;
            *s += resid.max(0.0) / norm;
        }
    }
    let e: Vec<f64> = sum.iter().map(|s| s / m as f64).collect();
    let mut styles = 1;
    while styles < jmax && e[styles] - e[styles + 1] >= MIN_GAIN {
        styles += 1;
    }
    Ok(RankChoice {
        styles,
        left_out_error: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows from `rank` fixed directions with decaying weights plus tiny noise.
    fn rows(m: usize, rank: usize, noise: f64) -> Vec<Vec<f64>> {
        let cols = 60;
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let dirs: Vec<Vec<f64>> = (0..rank)
            .map(|k| {
                (0..cols)
                    .map(|c| ((k + 1) as f64 * c as f64 * 0.1).sin())
                    .collect()
            })
            .collect();
        (0..m)
            .map(|_| {
                let w: Vec<f64> = (0..rank)
                    .map(|k| (1.0 + rnd()) * 0.8f64.powi(k as i32))
                    .collect();
                (0..cols)
                    .map(|c| (0..rank).map(|k| w[k] * dirs[k][c]).sum::<f64>() + noise * rnd())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn a_cliff_gives_the_rank() {
        for rank in 1..=4 {
            let c = choose(&rows(15, rank, 1e-6)).unwrap();
            assert_eq!(c.styles, rank, "{:?}", c.left_out_error);
            assert!(c.reason().contains("leave-one-out"));
        }
    }

    #[test]
    fn motionless_rows_are_refused() {
        assert!(choose(&[vec![0.0; 5], vec![1.0; 5]]).is_err());
    }
}
