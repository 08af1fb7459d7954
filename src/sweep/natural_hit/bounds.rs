//! Bounds of the affine positions `q_k(s) = base_k + gain_k s` over blocks of samples
//! ([`LimitBounds`]): per DoF, `min_k q_kd(s) >= min_k base_kd + sum_j s_j (s_j >= 0 ?
//! min_k gain_kdj : max_k gain_kdj)` and likewise from above, which bound the limit
//! margin of a whole block in `O(D J)`; the arm's lever bounds `R_i >= |d tip / d q_i|`
//! ([`lever_bounds`]), which bound how far the tip moves; and the error of the f32 lane
//! FK against the f64 FK, for the closest-sample scans' prefilter ([`super::closest`]).

use crate::arm::Arm;
use crate::rollout::AffineRollout;
use crate::{Error, Result};

/// Per-DoF extremes of the affine positions over all samples, for a bound of the limit
/// margin: `min_k q_kd(s) >= min_k base_kd + sum_j s_j (s_j >= 0 ? min_k gain_kdj :
/// max_k gain_kdj)`, and likewise from above. The same extremes over each block of
/// `LIMIT_BLOCK` (16) consecutive samples bound each block's postures more tightly, so that
/// only the blocks near a limit are computed sample by sample; with the arm's lever
/// bounds they also bound each block's tip distance (the closest-sample scan).
///
/// They depend on the affine form and the arm only: build them once per form
/// ([`LimitBounds::new`]) and pass them to every search on it
/// ([`super::most_natural_hit_in`], [`crate::sweep::polish::polish_ball_in`]). A search
/// given the bounds of another form refuses them ([`LimitBounds::check`]).
#[derive(Debug, Clone)]
pub struct LimitBounds {
    /// Over all samples.
    pub(super) all: Extremes,
    /// Block `b` holds the samples `b * LIMIT_BLOCK ..= min((b + 1) * LIMIT_BLOCK - 1,
    /// steps)`.
    pub(super) blocks: Vec<Extremes>,
    pub(super) steps: usize,
    /// The arm's [`lever_bounds`], for the closest-sample scans.
    pub(super) lever: Vec<f64>,
    /// The arm's f32 kinematics, for the closest-sample scans' prefilter.
    pub(super) plan: crate::arm::FkPlan,
    /// The form's gains style by style, `[j][k * dofs + d]`: a style step's joint moves
    /// over a run of samples are then contiguous (vectorised) sums.
    pub(super) gain_by_style: Vec<f64>,
    /// The form's shape and corner values, to tell its bounds from another form's.
    fingerprint: (usize, usize, [f64; 4]),
}

/// The joint range (radians) where the f32 prefilter of the closest-sample scans is
/// used: the f32 sine's tested range ([`crate::arm::fk_lanes::sincos`]).
pub(super) const F32_FK_RANGE: f64 = 100.0;

/// Samples per block of [`LimitBounds`].
pub(super) const LIMIT_BLOCK: usize = 16;

/// Per-DoF extremes of the affine positions over a range of samples.
#[derive(Debug, Clone)]
pub(super) struct Extremes {
    /// `[d]`: `(min_k base_kd, max_k base_kd)`.
    base: Vec<(f64, f64)>,
    /// `[d][j]`: `(min_k gain_kdj, max_k gain_kdj)`.
    gain: Vec<(f64, f64)>,
    styles: usize,
}

impl Extremes {
    /// The extremes over the samples `k0..=k1`.
    fn new(a: &AffineRollout, k0: usize, k1: usize) -> Extremes {
        let (dn, jn) = (a.dofs, a.styles);
        let mut base = vec![(f64::INFINITY, f64::NEG_INFINITY); dn];
        let mut gain = vec![(f64::INFINITY, f64::NEG_INFINITY); dn * jn];
        for k in k0..=k1 {
            for d in 0..dn {
                let v = a.base[k * dn + d];
                base[d] = (base[d].0.min(v), base[d].1.max(v));
                for j in 0..jn {
                    let g = a.gain[(k * dn + d) * jn + j];
                    let m = &mut gain[d * jn + j];
                    *m = (m.0.min(g), m.1.max(g));
                }
            }
        }
        Extremes {
            base,
            gain,
            styles: jn,
        }
    }

    /// Bounds `(lo, hi)` of `q_kd(s)` over the range's samples.
    pub(super) fn range(&self, d: usize, s: &[f64]) -> (f64, f64) {
        let jn = self.styles;
        let (mut qmin, mut qmax) = self.base[d];
        for (j, &sj) in s.iter().enumerate() {
            let (gmin, gmax) = self.gain[d * jn + j];
            if sj >= 0.0 {
                qmin += sj * gmin;
                qmax += sj * gmax;
            } else {
                qmin += sj * gmax;
                qmax += sj * gmin;
            }
        }
        (qmin, qmax)
    }

    /// A lower bound of the limit margin of style `s` over the range (NaN components are
    /// passed over by `min`).
    pub(super) fn margin_lower_bound(&self, s: &[f64], limits: &[(f64, f64)]) -> f64 {
        let mut m = f64::INFINITY;
        for (d, &(lo, hi)) in limits.iter().enumerate() {
            let (qmin, qmax) = self.range(d, s);
            m = m.min(qmin - lo).min(hi - qmax);
        }
        m
    }
}

impl LimitBounds {
    /// The bounds of the affine positions `a` on `arm`.
    pub fn new(a: &AffineRollout, arm: &Arm) -> LimitBounds {
        let blocks: Vec<Extremes> = (0..=a.steps)
            .step_by(LIMIT_BLOCK)
            .map(|k0| Extremes::new(a, k0, (k0 + LIMIT_BLOCK - 1).min(a.steps)))
            .collect();
        // The extremes over all samples are those of the blocks' (min and max are exact).
        let mut all = Extremes {
            base: vec![(f64::INFINITY, f64::NEG_INFINITY); a.dofs],
            gain: vec![(f64::INFINITY, f64::NEG_INFINITY); a.dofs * a.styles],
            styles: a.styles,
        };
        for b in &blocks {
            for (m, v) in all.base.iter_mut().zip(&b.base) {
                *m = (m.0.min(v.0), m.1.max(v.1));
            }
            for (m, v) in all.gain.iter_mut().zip(&b.gain) {
                *m = (m.0.min(v.0), m.1.max(v.1));
            }
        }
        let rows = (a.steps + 1) * a.dofs;
        let mut gain_by_style = vec![0.0; rows * a.styles];
        for (r, g) in a.gain.chunks_exact(a.styles).enumerate() {
            for (j, v) in g.iter().enumerate() {
                gain_by_style[j * rows + r] = *v;
            }
        }
        LimitBounds {
            all,
            blocks,
            steps: a.steps,
            lever: lever_bounds(arm),
            plan: crate::arm::FkPlan::new(&arm.zchain_f32()),
            gain_by_style,
            fingerprint: Self::fingerprint_of(a),
        }
    }

    fn fingerprint_of(a: &AffineRollout) -> (usize, usize, [f64; 4]) {
        let corner = |v: &[f64], last: bool| {
            let x = if last { v.last() } else { v.first() };
            x.copied().unwrap_or(0.0)
        };
        (
            a.steps,
            a.dofs * 1000 + a.styles,
            [
                corner(&a.base, false),
                corner(&a.base, true),
                corner(&a.gain, false),
                corner(&a.gain, true),
            ],
        )
    }

    /// Whether these bounds were built from `a`'s shape and values (compared by shape and
    /// corner values, bit for bit): an error naming the mismatch otherwise.
    pub fn check(&self, a: &AffineRollout) -> Result<()> {
        let f = Self::fingerprint_of(a);
        let same = f.0 == self.fingerprint.0
            && f.1 == self.fingerprint.1
            && f.2
                .iter()
                .zip(&self.fingerprint.2)
                .all(|(x, y)| x.to_bits() == y.to_bits());
        if same {
            Ok(())
        } else {
            Err(Error::invalid(
                "limit bounds",
                "were built for another affine form",
            ))
        }
    }

    /// A bound of `|tip_f32(q) - tip(q)|`, the f32 lane FK ([`crate::arm::fk_lanes`](mod@crate::arm::fk_lanes)) of
    /// `q` rounded to f32 against the f64 FK, for `|q_i| <= F32_FK_RANGE`: the rounding
    /// of `q` (`2^-24 |q_i|`, moving the tip by at most `R_i` per radian) plus, per
    /// joint, the f32 sine's and cosine's error (<= 2e-7, tested) and the rounding of
    /// the frame products and the f32 transforms, each bounded by `2e-6` of the chain's
    /// reach `R_0` (about 10 times what they can add up to: tested in
    /// `f32_fk_error_bounds_the_lanes`).
    pub(super) fn f32_fk_error(&self, q: &[f64]) -> f64 {
        let reach = self.lever.first().copied().unwrap_or(0.0);
        let rounding: f64 = q
            .iter()
            .zip(&self.lever)
            .map(|(v, r)| r * v.abs() * 1.2e-7)
            .sum();
        reach * (q.len() + 1) as f64 * 2e-6 + rounding + 1e-9
    }

    /// The samples of block `b`.
    pub(super) fn block(&self, b: usize) -> std::ops::RangeInclusive<usize> {
        b * LIMIT_BLOCK..=((b + 1) * LIMIT_BLOCK - 1).min(self.steps)
    }
}

/// `R_i`, a bound of the tip's distance from joint `i`'s axis in any posture: the sum of
/// the link offsets `|F_m.trans|` from joint `i` to the tip (every joint of a z-form chain
/// is revolute), so `|d tip / d q_i| <= R_i` everywhere.
pub(super) fn lever_bounds(arm: &Arm) -> Vec<f64> {
    let f = &arm.zchain().fixed;
    let mut r = vec![0.0; f.len() - 1];
    let mut acc = 0.0;
    for i in (0..r.len()).rev() {
        let t = f[i + 1].trans;
        acc += (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        r[i] = acc;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::LANES;
    use crate::sweep::natural_hit::test_support::{test_arms, uniform};

    /// `LimitBounds::f32_fk_error` bounds the f32 lane FK's distance from the f64 FK with
    /// a margin of 4 (it is documented as about 10 times the error), over random
    /// postures up to `F32_FK_RANGE`, on both example arms.
    #[test]
    fn f32_fk_error_bounds_the_lanes() {
        let mut rnd = uniform(4242);
        for arm in test_arms() {
            let dn = arm.dof();
            let a = AffineRollout {
                dofs: dn,
                styles: 1,
                steps: 1,
                dt: 0.01,
                base: vec![0.0; 2 * dn],
                gain: vec![0.0; 2 * dn],
            };
            let bounds = LimitBounds::new(&a, &arm);
            let mut worst = 0.0f64;
            for range in [1.0, 3.5, 20.0, F32_FK_RANGE] {
                for _ in 0..64 {
                    let qs: Vec<Vec<f64>> = (0..LANES)
                        .map(|_| (0..dn).map(|_| (2.0 * rnd() - 1.0) * range).collect())
                        .collect();
                    let lanes: Vec<[f32; LANES]> = (0..dn)
                        .map(|d| std::array::from_fn(|l| qs[l][d] as f32))
                        .collect();
                    let (_, tip) = crate::arm::fk_lanes::fk_lanes_simd(&bounds.plan, &lanes);
                    let t = tip.map(|w| w.to_array());
                    for (l, q) in qs.iter().enumerate() {
                        let p = arm.fk(q).tip;
                        let err = (0..3)
                            .map(|i| (t[i][l] as f64 - p[i]).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        let eps = bounds.f32_fk_error(q);
                        worst = worst.max(err / eps);
                        assert!(
                            err <= eps / 4.0,
                            "{} DoF, range {range}: error {err:e} against the bound {eps:e}",
                            dn
                        );
                    }
                }
            }
            assert!(
                worst > 0.0,
                "the f32 FK equals the f64 FK exactly: suspicious"
            );
        }
    }
}
