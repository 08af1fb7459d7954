//! Scrambled Sobol points: the cover stage's low-discrepancy sequence.
//!
//! Dimension `d` of point `i` is the digital (XOR) combination of the direction numbers
//! `v_{d,b}` for the bits `b` set in `i`:
//!
//! ```text
//! x_d(i) = XOR_{b : bit b of i is 1} v_{d,b}          (32-bit fixed point, x / 2^32 in [0, 1))
//! ```
//!
//! Dimension 0 is van der Corput (`v_{0,b} = 2^(31-b)`). Dimension `d >= 1` uses Joe & Kuo's
//! primitive polynomial of degree `s` with coefficients `a` and initial numbers `m_1..m_s`
//! (`new-joe-kuo-6.21201`, dimensions 2..=32 of that table):
//!
//! ```text
//! v_b = m_{b+1} 2^(31-b)                                                   b < s
//! v_b = v_{b-s} ^ (v_{b-s} >> s) ^ XOR_{k=1}^{s-1} a_k v_{b-k}              b >= s
//! ```
//!
//! where `a_k` is bit `s-1-k` of `a`. Every point is then **Owen-scrambled** per dimension
//! with Burley's hash (Practical Hash-based Owen Scrambling, JCGT 2020): reverse the bits,
//! apply the Laine-Karras permutation `x += seed; x ^= x*0x6c50b47c; x ^= x*0xb82f1e52;
//! x ^= x*0xc7afe638; x ^= x*0x8d22f6e6`, reverse back. Nested uniform scrambling keeps
//! the net structure (the first `2^m` points still put one point in every elementary
//! interval a plain Sobol point set does) while making the set a seeded random variable,
//! so different seeds give independent, equally good covers.

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::sweep::rng::Rng;
use crate::{Error, Result};

/// Largest dimension supported (rows of the Joe-Kuo table carried here, plus dimension 0).
pub const MAX_DIMS: usize = 32;

/// Joe & Kuo direction numbers for dimensions 2..=32: `(s, a, [m_1..m_s])`.
const JOE_KUO: [(u32, u32, &[u32]); MAX_DIMS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]),
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]),
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),
];

/// An Owen-scrambled Sobol sequence in `[0, 1)^dims`.
#[derive(Debug, Clone)]
pub struct Sobol {
    dims: usize,
    /// Direction numbers, `dims` rows of 32.
    v: Vec<[u32; 32]>,
    /// One scrambling seed per dimension.
    seeds: Vec<u32>,
}

impl Sobol {
    /// The sequence for `dims` dimensions (1..=[`MAX_DIMS`]), scrambled by `seed`.
    pub fn new(dims: usize, seed: u64) -> Result<Self> {
        if dims == 0 || dims > MAX_DIMS {
            return Err(Error::invalid(
                "style dimension",
                format!("the Sobol cover supports 1..={MAX_DIMS} style dimensions, got {dims}"),
            ));
        }
        let mut v = Vec::with_capacity(dims);
        let mut first = [0u32; 32];
        for (b, x) in first.iter_mut().enumerate() {
            *x = 1u32 << (31 - b);
        }
        v.push(first);
        for &(s, a, m) in JOE_KUO.iter().take(dims - 1) {
            let s = s as usize;
            let mut row = [0u32; 32];
            for b in 0..32 {
                row[b] = if b < s {
                    m[b] << (31 - b)
                } else {
                    let mut x = row[b - s] ^ (row[b - s] >> s);
                    for k in 1..s {
                        if (a >> (s - 1 - k)) & 1 == 1 {
                            x ^= row[b - k];
                        }
                    }
                    x
                };
            }
            v.push(row);
        }
        let mut rng = Rng::new(seed);
        let seeds = (0..dims).map(|_| rng.next_u32()).collect();
        Ok(Sobol { dims, v, seeds })
    }

    /// The number of dimensions.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Writes point `index` into `out` (length `dims`).
    pub fn point(&self, index: u32, out: &mut [f64]) {
        for (d, o) in out.iter_mut().enumerate().take(self.dims) {
            let mut x = 0u32;
            let mut i = index;
            let mut b = 0;
            while i != 0 {
                if i & 1 == 1 {
                    x ^= self.v[d][b];
                }
                i >>= 1;
                b += 1;
            }
            *o = to_unit(owen_scramble(x, self.seeds[d]));
        }
    }

    /// Points `start .. start + n`, row-major `n x dims`.
    pub fn fill(&self, start: u32, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n * self.dims];
        for (i, row) in out.chunks_exact_mut(self.dims).enumerate() {
            self.point(start.wrapping_add(i as u32), row);
        }
        out
    }
}

fn to_unit(x: u32) -> f64 {
    x as f64 * (1.0 / 4_294_967_296.0)
}

fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut x = x.reverse_bits();
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x.reverse_bits()
}

/// The L2-star discrepancy of a point set in `[0, 1)^dims` (Warnock's formula):
///
/// ```text
/// T^2 = 3^-d - (2^(1-d)/n) sum_i prod_k (1 - x_ik^2) + (1/n^2) sum_i sum_j prod_k (1 - max(x_ik, x_jk))
/// ```
///
/// `O(n^2 d)`; used by the tests to compare the cover with plain random points.
pub fn l2_star_discrepancy(points: &[f64], dims: usize) -> f64 {
    let n = points.len() / dims;
    let rows: Vec<&[f64]> = points.chunks_exact(dims).collect();
    let d = dims as i32;
    let mut s1 = 0.0;
    for r in &rows {
        s1 += r.iter().map(|x| 1.0 - x * x).product::<f64>();
    }
    let mut s2 = 0.0;
    for a in &rows {
        for b in &rows {
            s2 += a
                .iter()
                .zip(b.iter())
                .map(|(x, y)| 1.0 - x.max(*y))
                .product::<f64>();
        }
    }
    let nf = n as f64;
    let t2 = 3f64.powi(-d) - 2f64.powi(1 - d) / nf * s1 + s2 / (nf * nf);
    t2.max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unscrambled_first_points_match_the_textbook_sequence() {
        // Plain Sobol (no scrambling), natural (not Gray-code) order: dimension 1 is van der
        // Corput 0, 1/2, 1/4, 3/4, 1/8, 5/8; dimension 2 (v_b = v_{b-1} ^ v_{b-1} >> 1) gives
        // 0, 1/2, 3/4, 1/4, 5/8, 1/8.
        let s = Sobol::new(2, 0).unwrap();
        let plain = |i: u32, d: usize| {
            let mut x = 0u32;
            for b in 0..32 {
                if (i >> b) & 1 == 1 {
                    x ^= s.v[d][b];
                }
            }
            to_unit(x)
        };
        let d0: Vec<f64> = (0..6).map(|i| plain(i, 0)).collect();
        let d1: Vec<f64> = (0..6).map(|i| plain(i, 1)).collect();
        assert_eq!(d0, vec![0.0, 0.5, 0.25, 0.75, 0.125, 0.625]);
        assert_eq!(d1, vec![0.0, 0.5, 0.75, 0.25, 0.625, 0.125]);
    }

    #[test]
    fn each_dimension_is_stratified_after_scrambling() {
        // The first 2^m points put exactly one point in every interval [k/2^m, (k+1)/2^m)
        // of every coordinate: nested scrambling preserves this.
        let dims = 12;
        let m = 10;
        let n = 1usize << m;
        let s = Sobol::new(dims, 42).unwrap();
        let pts = s.fill(0, n);
        for d in 0..dims {
            let mut seen = vec![false; n];
            for r in pts.chunks_exact(dims) {
                let k = (r[d] * n as f64) as usize;
                assert!(!seen[k], "dimension {d}: two points in stratum {k}");
                seen[k] = true;
            }
        }
    }

    #[test]
    fn two_dimensional_projections_are_nets() {
        // Dimensions 0 and 1 form a (0, 2)-sequence: 2^m points, one in each elementary box
        // of shape 2^-a x 2^-(m-a). Checked for every split a.
        let m = 8;
        let n = 1usize << m;
        let s = Sobol::new(2, 9).unwrap();
        let pts = s.fill(0, n);
        for a in 0..=m {
            let (nx, ny) = (1usize << a, 1usize << (m - a));
            let mut seen = vec![false; n];
            for r in pts.chunks_exact(2) {
                let k = (r[0] * nx as f64) as usize * ny + (r[1] * ny as f64) as usize;
                assert!(!seen[k], "split {a}: box {k} has two points");
                seen[k] = true;
            }
        }
    }

    /// Expected L2-star discrepancy of `n` i.i.d. uniform points: sqrt((2^-d - 3^-d) / n).
    fn random_expectation(dims: usize, n: usize) -> f64 {
        ((0.5f64.powi(dims as i32) - (1.0 / 3f64).powi(dims as i32)) / n as f64).sqrt()
    }

    #[test]
    fn random_points_match_the_expected_discrepancy() {
        // Calibrates the yardstick below: plain random points sit at ratio ~1.
        let (dims, n) = (3, 1024);
        let mut rng = Rng::new(11);
        let mean: f64 = (0..4)
            .map(|_| {
                let p: Vec<f64> = (0..n * dims).map(|_| rng.uniform()).collect();
                l2_star_discrepancy(&p, dims)
            })
            .sum::<f64>()
            / 4.0;
        let ratio = mean / random_expectation(dims, n);
        assert!((0.6..1.5).contains(&ratio), "random ratio {ratio}");
    }

    #[test]
    fn discrepancy_is_far_below_random_points() {
        // Measured ratios to the random expectation (n = 1024): ~0.11 in 3-D, ~0.40 in 6-D.
        // A wrong direction-number table or a broken scramble (degenerate projections)
        // fails these bounds.
        for seed in [1u64, 2, 3] {
            for (dims, bound) in [(2usize, 0.15), (3, 0.2), (6, 0.6)] {
                let n = 1024;
                let ds = l2_star_discrepancy(&Sobol::new(dims, seed).unwrap().fill(0, n), dims);
                let ratio = ds / random_expectation(dims, n);
                assert!(
                    ratio < bound,
                    "seed {seed}, {dims}-D: ratio to random {ratio:.3} >= {bound}"
                );
            }
        }
    }

    #[test]
    fn all_table_dimensions_beat_random_in_pairs() {
        // Every pair of adjacent dimensions (d, d+1) of the full 32-dimensional table,
        // n = 512. Measured: mean ratio ~0.18, worst pair ~0.64 (dims 26-27).
        let n = 512;
        let s = Sobol::new(MAX_DIMS, 5).unwrap().fill(0, n);
        let e = random_expectation(2, n);
        let mut sum = 0.0;
        for d in 0..MAX_DIMS - 1 {
            let pair: Vec<f64> = s
                .chunks_exact(MAX_DIMS)
                .flat_map(|r| [r[d], r[d + 1]])
                .collect();
            let ratio = l2_star_discrepancy(&pair, 2) / e;
            assert!(ratio < 0.8, "dims {d},{}: ratio {ratio:.3}", d + 1);
            sum += ratio;
        }
        assert!(sum / ((MAX_DIMS - 1) as f64) < 0.3);
    }

    #[test]
    fn seeds_change_points_and_same_seed_repeats() {
        let a = Sobol::new(3, 1).unwrap().fill(0, 64);
        let b = Sobol::new(3, 1).unwrap().fill(0, 64);
        let c = Sobol::new(3, 2).unwrap().fill(0, 64);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|x| (0.0..1.0).contains(x)));
    }

    #[test]
    fn bad_dimensions_are_errors() {
        assert!(Sobol::new(0, 1).is_err());
        assert!(Sobol::new(MAX_DIMS + 1, 1).is_err());
    }
}
