//! The interpolant from ball position to style, fitted on the map's hit balls.
//!
//! * **kNN** ([`InterpolantKind::Knn`]): the `K = 4` nearest hit balls `x_i` (Euclidean,
//!   metres) and their styles `s_i`, weighted by inverse squared distance,
//!
//!   ```text
//!   s(x) = sum_i w_i s_i / sum_i w_i,     w_i = 1 / (|x - x_i|^2 + eps^2)
//!   ```
//!
//! * **RBF** ([`InterpolantKind::Rbf`]): polyharmonic `phi(r) = r` with an affine tail,
//!   exact at every hit ball:
//!
//!   ```text
//!   s(x) = sum_i w_i |x - x_i| + c_0 + c^T x,   [Phi P; P^T 0] [w; c] = [S; 0]
//!   ```
//!
//!   (one dense LU of size `n + 4` when the map is loaded). Where that system is
//!   singular (the hits on one plane leave the affine tail rank-deficient, or repeated
//!   positions) or larger than [`MAX_RBF`] hits, the map answers with kNN instead and
//!   says so ([`Interpolant::note`]).
//!
//! Both answer only a *warm start*: the query ([`super::query`]) polishes it on the exact
//! affine form, so the interpolant has to land in the right basin, not on the answer.
//! Which is better was measured on 200 held-out balls (a 256-ball map of the built-in
//! swing set over its manifest's hitting region; `sdmp-sweep bench --workload query`,
//! BENCHMARKS.md "Style map"): the two are a tie on what matters, the same 187/200 met
//! with the same answering stage and latency (p50 1.83 vs 1.82 ms), median naturalness
//! 1.288 (kNN) vs 1.298 (RBF). **kNN is the default**: it is as good, needs no solve at
//! load, and is local. The most natural hit is not a smooth function of the ball
//! everywhere (where the most natural branch changes the styles jump); RBF, being
//! global, blends branches and rings near a jump, kNN mixes only neighbours, and the
//! query also tries the nearest balls' own styles unblended, which is why the choice
//! matters little once the polish runs.

// Index loops over the style components and the 3 axes read like the equations.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use super::file::InterpolantKind;
#[cfg(test)]
use super::file::MapBall;
use crate::{Error, Result};

/// Neighbours of the kNN interpolant.
pub const KNN: usize = 4;
/// `eps` of the kNN weights, m (keeps an exact hit finite).
const EPS: f64 = 1e-6;
/// Most hit balls of an RBF fit: one dense `(n + 4)^2` LU (4096 hits: 134 MB and a few
/// seconds); a larger map falls back to kNN and says so.
pub const MAX_RBF: usize = 4096;
/// Smallest spread of the hit positions off their best plane, relative to the largest
/// (the smallest over the largest eigenvalue of their scatter): below it the affine tail
/// `[1 x y z]` is rank-deficient and the RBF system singular.
const FLAT: f64 = 1e-12;

/// A fitted interpolant over the hit balls of a map.
#[derive(Debug, Clone)]
pub struct Interpolant {
    kind: InterpolantKind,
    /// Hit positions.
    points: Vec<[f64; 3]>,
    /// Their styles, row-major `n x J`.
    styles: Vec<f64>,
    dims: usize,
    /// RBF: weights `(n + 4) x J`, row-major.
    rbf: Vec<f64>,
    /// Why an RBF fit fell back to kNN.
    note: Option<String>,
}

/// The RBF weights `(n + 4) x J` (row-major) of the hits, or why there are none: fewer
/// than 4 hits, more than [`MAX_RBF`], hits on one plane (the affine tail is singular),
/// or a singular or non-finite solve (repeated positions).
fn rbf_weights(
    points: &[[f64; 3]],
    styles: &[f64],
    dims: usize,
) -> std::result::Result<Vec<f64>, String> {
    let n = points.len();
    if n < 4 {
        return Err(format!(
            "{n} hit balls, fewer than the 4 its affine tail needs"
        ));
    }
    if n > MAX_RBF {
        return Err(format!(
            "{n} hit balls, more than the {MAX_RBF} of one dense solve"
        ));
    }
    let mean: [f64; 3] = [0, 1, 2].map(|a| points.iter().map(|p| p[a]).sum::<f64>() / n as f64);
    let mut scatter = nalgebra::Matrix3::<f64>::zeros();
    for p in points {
        let d = nalgebra::Vector3::new(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
        scatter += d * d.transpose();
    }
    let ev = scatter.symmetric_eigenvalues();
    let (lo, hi) = (ev.min(), ev.max());
    if lo.is_nan() || lo <= FLAT * hi {
        return Err(format!(
            "singular system: the {n} hit balls lie on one plane (spread off it {:.1e} of \
             the largest), so the affine tail is singular",
            (lo.max(0.0) / hi.max(f64::MIN_POSITIVE)).sqrt()
        ));
    }
    let m = n + 4;
    let mut a = DMatrix::<f64>::zeros(m, m);
    for i in 0..n {
        for k in 0..n {
            a[(i, k)] = dist(points[i], points[k]);
        }
        a[(i, n)] = 1.0;
        a[(n, i)] = 1.0;
        for c in 0..3 {
            a[(i, n + 1 + c)] = points[i][c];
            a[(n + 1 + c, i)] = points[i][c];
        }
    }
    let lu = a.lu();
    let mut rbf = vec![0.0; m * dims];
    for j in 0..dims {
        let mut rhs = DVector::<f64>::zeros(m);
        for i in 0..n {
            rhs[i] = styles[i * dims + j];
        }
        let w = lu
            .solve(&rhs)
            .filter(|w| w.iter().all(|v| v.is_finite()))
            .ok_or("singular system (repeated ball positions)")?;
        for i in 0..m {
            rbf[i * dims + j] = w[i];
        }
    }
    Ok(rbf)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Interpolant {
    /// Fits `kind` on the hits (position and style, `dims` style components each: a
    /// map's box balls that hit and its grown balls, [`super::MapFile::hits`]).
    pub fn fit<'a>(
        kind: InterpolantKind,
        hits: impl IntoIterator<Item = ([f64; 3], &'a [f64])>,
        dims: usize,
    ) -> Result<Interpolant> {
        let (mut points, mut styles) = (Vec::new(), Vec::new());
        for (p, s) in hits {
            if s.len() != dims {
                return Err(Error::Dimension {
                    what: "map style".into(),
                    expected: dims,
                    got: s.len(),
                });
            }
            points.push(p);
            styles.extend_from_slice(s);
        }
        let (mut kind, mut rbf, mut note) = (kind, Vec::new(), None);
        if kind == InterpolantKind::Rbf {
            match rbf_weights(&points, &styles, dims) {
                Ok(w) => rbf = w,
                Err(why) => {
                    kind = InterpolantKind::Knn;
                    note = Some(format!(
                        "RBF interpolant: {why}; using kNN (K = {KNN}) instead"
                    ));
                }
            }
        }
        Ok(Interpolant {
            kind,
            points,
            styles,
            dims,
            rbf,
            note,
        })
    }

    /// Why the RBF asked for is not used (its system is singular or too large): the
    /// interpolant is then kNN, and this says so.
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// Hit balls the interpolant holds.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether it holds no hit ball (it then answers nothing).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The indices (into the hit balls) of the `k` nearest to `x`, nearest first.
    pub fn nearest(&self, x: [f64; 3], k: usize, out: &mut Vec<(f64, usize)>) {
        out.clear();
        for (i, p) in self.points.iter().enumerate() {
            let d = dist(x, *p);
            if out.len() < k {
                out.push((d, i));
                out.sort_by(|a, b| a.0.total_cmp(&b.0));
            } else if k > 0 && d < out[k - 1].0 {
                out[k - 1] = (d, i);
                out.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
        }
    }

    /// Hit ball `i`'s style.
    pub fn style(&self, i: usize) -> &[f64] {
        &self.styles[i * self.dims..(i + 1) * self.dims]
    }

    /// Hit ball `i`'s position.
    pub fn position(&self, i: usize) -> [f64; 3] {
        self.points[i]
    }

    /// The interpolated style at `x` (`None`: no hit ball).
    pub fn eval(&self, x: [f64; 3]) -> Option<Vec<f64>> {
        if self.points.is_empty() {
            return None;
        }
        let j = self.dims;
        let mut out = vec![0.0; j];
        if self.kind == InterpolantKind::Rbf && !self.rbf.is_empty() {
            let n = self.points.len();
            for (i, p) in self.points.iter().enumerate() {
                let phi = dist(x, *p);
                for c in 0..j {
                    out[c] += self.rbf[i * j + c] * phi;
                }
            }
            for c in 0..j {
                out[c] += self.rbf[n * j + c];
                for a in 0..3 {
                    out[c] += self.rbf[(n + 1 + a) * j + c] * x[a];
                }
            }
            return Some(out);
        }
        let mut near = Vec::with_capacity(KNN);
        self.nearest(x, KNN, &mut near);
        let mut wsum = 0.0;
        for &(d, i) in &near {
            let w = 1.0 / (d * d + EPS * EPS);
            wsum += w;
            for (o, s) in out.iter_mut().zip(self.style(i)) {
                *o += w * s;
            }
        }
        out.iter_mut().for_each(|o| *o /= wsum);
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hits(balls: &[MapBall]) -> impl Iterator<Item = ([f64; 3], &[f64])> {
        balls
            .iter()
            .filter_map(|b| b.style.as_deref().map(|s| (b.position, s)))
    }

    fn ball(i: u32, p: [f64; 3], s: f64) -> MapBall {
        MapBall {
            index: i,
            position: p,
            style: Some(vec![s, 2.0 * s]),
            naturalness: Some(s.abs()),
        }
    }

    /// Both interpolants reproduce an affine function of the position exactly (RBF by
    /// its affine tail; kNN only at the data points).
    #[test]
    fn rbf_is_exact_on_affine_data_and_knn_at_the_nodes() {
        let f = |p: [f64; 3]| 1.0 + 2.0 * p[0] - p[1] + 0.5 * p[2];
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.3, 0.7, 0.2],
        ];
        let balls: Vec<MapBall> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| ball(i as u32, *p, f(*p)))
            .collect();
        let rbf = Interpolant::fit(InterpolantKind::Rbf, hits(&balls), 2).unwrap();
        assert!(rbf.note().is_none());
        let x = [0.4, 0.2, 0.9];
        let s = rbf.eval(x).unwrap();
        assert!((s[0] - f(x)).abs() < 1e-9, "{s:?}");
        assert!((s[1] - 2.0 * f(x)).abs() < 1e-9, "{s:?}");
        let knn = Interpolant::fit(InterpolantKind::Knn, hits(&balls), 2).unwrap();
        let s = knn.eval(pts[5]).unwrap();
        assert!((s[0] - f(pts[5])).abs() < 1e-6, "{s:?}");
        let mut near = Vec::new();
        knn.nearest([0.9, 0.1, 0.0], 2, &mut near);
        assert_eq!(near[0].1, 1);
    }

    /// Coplanar hits (all at z = 0.2, the singular case) fall back to kNN and say so:
    /// the interpolant then answers kNN's value, exact at a hit.
    #[test]
    fn coplanar_hits_fall_back_to_knn() {
        let balls: Vec<MapBall> = (0..9)
            .map(|i| {
                let p = [(i % 3) as f64 * 0.1, (i / 3) as f64 * 0.1, 0.2];
                ball(i, p, i as f64)
            })
            .collect();
        let r = Interpolant::fit(InterpolantKind::Rbf, hits(&balls), 2).unwrap();
        let note = r.note().unwrap();
        assert!(note.contains("one plane") && note.contains("kNN"), "{note}");
        let s = r.eval(balls[4].position).unwrap();
        assert!((s[0] - 4.0).abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn no_hit_ball_answers_nothing() {
        let b = MapBall {
            index: 0,
            position: [0.0; 3],
            style: None,
            naturalness: None,
        };
        let k = Interpolant::fit(InterpolantKind::Knn, hits(&[b]), 2).unwrap();
        assert!(k.is_empty() && k.eval([0.0; 3]).is_none());
    }
}
