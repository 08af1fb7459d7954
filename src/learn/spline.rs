//! The natural cubic spline through a demonstration's samples, for step (i) on a demo much
//! coarser than the nominal grid ([`super::targets::align`]).
//!
//! Linear interpolation leaves a piecewise-linear curve whose second derivative is a train
//! of spikes at the demo's samples; once the demo's spacing is more than twice the grid's,
//! the derivative window (7 grid samples) no longer spans enough of them to average the
//! spikes out, and the acceleration-form targets `tau^2 d2y/dt2 + ...` carry them into the
//! SVD basis of every demo (a 50 Hz swing beside 400 Hz ones: every reproduction 3-40x
//! worse). The spline is C², so its second derivative is the data's, not the
//! interpolant's.
//!
//! On knots `t_0 < ... < t_{n-1}` (any spacing) with values `y_k`, the second derivatives
//! `M_k` solve the tridiagonal system (natural ends `M_0 = M_{n-1} = 0`)
//!
//! ```text
//! h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1}
//!     = 6 ((y_{k+1} - y_k) / h_k - (y_k - y_{k-1}) / h_{k-1}),   h_k = t_{k+1} - t_k,
//! ```
//!
//! (the Thomas algorithm: diagonally dominant, no pivoting), and on `[t_k, t_{k+1}]`, with
//! `a = (t_{k+1} - t) / h_k`, `b = 1 - a`:
//! `y(t) = a y_k + b y_{k+1} + ((a^3 - a) M_k + (b^3 - b) M_{k+1}) h_k^2 / 6`.

use crate::demo::Demonstration;

/// The natural cubic spline of every DoF of a demonstration.
pub(super) struct NaturalSpline<'a> {
    demo: &'a Demonstration,
    /// `M_k` per sample and DoF, `[k][d]`.
    m: Vec<f64>,
}

impl<'a> NaturalSpline<'a> {
    /// The spline through `demo`'s samples (at least 2, strictly increasing times).
    pub(super) fn new(demo: &'a Demonstration) -> NaturalSpline<'a> {
        let (n, dn, t) = (demo.samples(), demo.dofs(), demo.times());
        let mut m = vec![0.0; n * dn];
        if n < 3 {
            return NaturalSpline { demo, m };
        }
        let h = |k: usize| t[k + 1] - t[k];
        // forward sweep of the Thomas algorithm on the interior unknowns 1..n-2
        let mut cp = vec![0.0; n];
        let mut dp = vec![0.0; n * dn];
        for k in 1..n - 1 {
            let (hl, hr) = (h(k - 1), h(k));
            let (lo, diag) = (hl, 2.0 * (hl + hr));
            let denom = diag - lo * cp[k - 1];
            cp[k] = hr / denom;
            let (yl, y0, yr) = (demo.position(k - 1), demo.position(k), demo.position(k + 1));
            for d in 0..dn {
                let rhs = 6.0 * ((yr[d] - y0[d]) / hr - (y0[d] - yl[d]) / hl);
                dp[k * dn + d] = (rhs - lo * dp[(k - 1) * dn + d]) / denom;
            }
        }
        for k in (1..n - 1).rev() {
            for d in 0..dn {
                m[k * dn + d] = dp[k * dn + d] - cp[k] * m[(k + 1) * dn + d];
            }
        }
        NaturalSpline { demo, m }
    }

    /// The spline at `t` (clamped to the demo's time span) into `out` (one per DoF).
    pub(super) fn eval(&self, t: f64, out: &mut [f64]) {
        let (n, dn, ts) = (self.demo.samples(), self.demo.dofs(), self.demo.times());
        let k = ts.partition_point(|s| *s <= t).clamp(1, n - 1) - 1;
        let hk = ts[k + 1] - ts[k];
        let a = ((ts[k + 1] - t) / hk).clamp(0.0, 1.0);
        let b = 1.0 - a;
        let (y0, y1) = (self.demo.position(k), self.demo.position(k + 1));
        let (m0, m1) = (
            &self.m[k * dn..(k + 1) * dn],
            &self.m[(k + 1) * dn..(k + 2) * dn],
        );
        let (ca, cb) = (
            (a * a * a - a) * hk * hk / 6.0,
            (b * b * b - b) * hk * hk / 6.0,
        );
        for d in 0..dn {
            out[d] = a * y0[d] + b * y1[d] + ca * m0[d] + cb * m1[d];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A natural spline reproduces a straight line exactly, and a cubic's second
    /// derivative between its knots to the truncation of the natural ends' influence.
    #[test]
    fn a_line_is_exact_and_a_sine_is_close() {
        let times: Vec<f64> = (0..11)
            .map(|k| k as f64 * 0.1 + 0.01 * (k % 3) as f64)
            .collect();
        let pos: Vec<f64> = times
            .iter()
            .flat_map(|t| [2.0 * t - 1.0, (3.0 * t).sin()])
            .collect();
        let d = Demonstration::new("s", 2, times, pos).unwrap();
        let s = NaturalSpline::new(&d);
        let mut q = [0.0; 2];
        for i in 0..=100 {
            let t = d.times()[0] + d.duration() * i as f64 / 100.0;
            s.eval(t, &mut q);
            assert!(
                (q[0] - (2.0 * t - 1.0)).abs() < 1e-12,
                "line at {t}: {}",
                q[0]
            );
            // interior: a C² interpolant of a smooth function, h = 0.1
            if (0.2..0.8).contains(&t) {
                assert!(
                    (q[1] - (3.0 * t).sin()).abs() < 2e-4,
                    "sine at {t}: {}",
                    q[1]
                );
            }
        }
        // at the knots it passes through the data
        for k in 0..d.samples() {
            s.eval(d.times()[k], &mut q);
            assert!((q[1] - d.position(k)[1]).abs() < 1e-12);
        }
    }
}
