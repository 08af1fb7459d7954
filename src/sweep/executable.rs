//! The obstacle polish on an arm with an [`crate::arm::Execution`]: the engines score the
//! clearance of the forearm only, without the execution limits, so every point the
//! most-natural-feasible search ([`super::natural`]) would accept is first checked on the
//! f64 reference path ([`crate::measure::reference`]): it must **meet** the target there
//! (every limit held, every moving link at least the margin from the box).
//!
//! With the f64 key `(class, value)` of [`super::rank::rank_key`] (class 0: met, value the
//! naturalness; class 1: not met, value the violation):
//!
//! ```text
//! restoration  (the mode is not met in f64)
//!     u <- p   for each of RESTORE_POINTS points p in a ball of radius r around u
//!              that lowers the key (class, then value)
//!     r <- r / 2 when nothing lowers the violation; stop at class 0 or `iterations`
//! search       (super::natural::most_natural_feasible from the restored u)
//!     feasible(p) = engine clears(p) and [ |p| >= best or f64 met(p) ]
//! ```
//!
//! The f64 check in the search is lazy: within a batch only the engine-clearing points
//! below the best norm so far count (the search keeps the smallest-norm feasible point),
//! and a bisection over them in order of norm finds one that is met in f64; the points
//! before it are taken as failing. A batch costs about `log2(L + P)` f64 rollouts, not one
//! per point.

use super::rank;
use super::rng::Rng;
use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::measure;
use crate::model::Model;
use crate::task::{Naturalness, Target};

/// Random points per restoration iteration (each one f64 reference measure, about a
/// millisecond on arm4: a restoration costs at most `iterations x 16` of them).
pub const RESTORE_POINTS: usize = 16;

/// What the f64 check of a style needs.
pub struct F64Check<'a> {
    /// The learned model.
    pub model: &'a Model,
    /// The arm, with its execution.
    pub arm: &'a Arm,
    /// The target.
    pub target: &'a Target,
    /// The rollout setup.
    pub setup: &'a RolloutSetup,
    /// The style statistics (naturalness, whitening).
    pub stats: &'a Naturalness,
}

impl F64Check<'_> {
    /// The f64 ranking key of style `s` ([`rank::rank_key`]).
    pub fn key(&self, s: &[f64]) -> (u8, f64) {
        let (m, _) =
            measure::reference(self.model, self.arm, self.target, self.setup, self.stats, s);
        rank::rank_key(self.target, &m)
    }

    /// The f64 key of whitened point `u`.
    pub fn key_u(&self, u: &[f64]) -> (u8, f64) {
        let mut s = vec![0.0; u.len()];
        self.stats.unwhiten_into(u, &mut s);
        // The engines see f32 styles: check what they scored.
        for v in &mut s {
            *v = *v as f32 as f64;
        }
        self.key(&s)
    }

    /// Whether whitened `u` meets the target in f64.
    pub fn met_u(&self, u: &[f64]) -> bool {
        self.key_u(u).0 == 0
    }

    /// The lazy f64 filter of one batch (see the module docs): of the points of the
    /// row-major `batch` that the engine clears (`ok[i]`) below the norm `*best`, in order
    /// of norm, a bisection finds one that meets the target in f64 (about `log2` of their
    /// number of checks), assuming the failing ones come first; every point before it
    /// is cleared from `ok` (checked or not: never accepted unchecked), and `*best`
    /// becomes its norm. None passing: all of them are cleared.
    pub fn filter(&self, batch: &[f64], ok: &mut [bool], best: &mut f64) {
        let n = batch.len() / ok.len().max(1);
        let norm = |i: usize| {
            batch[i * n..(i + 1) * n]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
        };
        let mut order: Vec<(f64, usize)> = (0..ok.len())
            .filter(|&i| ok[i])
            .map(|i| (norm(i), i))
            .filter(|&(r, _)| r < *best)
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let hi = first_passing(order.len(), |k| {
            let i = order[k].1;
            self.met_u(&batch[i * n..(i + 1) * n])
        });
        for &(_, i) in &order[..hi] {
            ok[i] = false;
        }
        if let Some(&(r, _)) = order.get(hi) {
            *best = r;
        }
    }
}

/// The bisection of [`F64Check::filter`]: an index `h <= len` such that `pass(h)` holds
/// (`len`: none found) and every index before it is taken as failing, with about
/// `log2(len) + 1` calls; exact (the first passing index) when `pass` is monotone
/// (false, ..., false, true, ...).
pub fn first_passing(len: usize, mut pass: impl FnMut(usize) -> bool) -> usize {
    // `[..lo]` fail (or are taken to), `hi` passes (`len`: none yet).
    let (mut lo, mut hi) = (0, len);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pass(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    hi
}

/// How long a restoration runs: at most `iterations` rounds of [`RESTORE_POINTS`] points,
/// from radius `radius`, until the radius falls below `tolerance` (whitened units; the
/// obstacle polish passes its own [`super::natural::NaturalOptions`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestoreOptions {
    /// Most rounds.
    pub iterations: usize,
    /// Initial radius of the random points.
    pub radius: f64,
    /// Stop when the radius falls below this.
    pub tolerance: f64,
}

/// Restoration from whitened `u0` (see the module docs): the point of least f64
/// violation found, and the f64 evaluations made; `u0` itself when it is met.
pub fn restore(
    u0: &[f64],
    check: &F64Check<'_>,
    opts: &RestoreOptions,
    rng: &mut Rng,
) -> (Vec<f64>, usize) {
    restore_with(u0, opts, rng, |u| check.key_u(u))
}

/// [`restore`] over any key (class 0: feasible; class 1: the violation to lower).
pub fn restore_with<F>(
    u0: &[f64],
    opts: &RestoreOptions,
    rng: &mut Rng,
    mut key: F,
) -> (Vec<f64>, usize)
where
    F: FnMut(&[f64]) -> (u8, f64),
{
    let n = u0.len();
    let mut u = u0.to_vec();
    let mut cur = key(&u);
    let mut evaluations = 1;
    let mut radius = opts.radius.max(opts.tolerance);
    let mut p = vec![0.0; n];
    for _ in 0..opts.iterations {
        if cur.0 == 0 || radius < opts.tolerance {
            break;
        }
        let mut improved = false;
        for _ in 0..RESTORE_POINTS {
            // Uniform direction, radius uniform in the ball's volume.
            let z: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let zn = z.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
            let rr = radius * rng.uniform().powf(1.0 / n as f64);
            for j in 0..n {
                p[j] = u[j] + z[j] * rr / zn;
            }
            let k = key(&p);
            evaluations += 1;
            if k.0 < cur.0 || (k.0 == cur.0 && k.1 < cur.1) {
                cur = k;
                u.copy_from_slice(&p);
                improved = true;
                if cur.0 == 0 {
                    break;
                }
            }
        }
        if !improved {
            radius *= 0.5;
        }
    }
    (u, evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_finds_the_first_passing_index_of_a_monotone_list() {
        for len in [0usize, 1, 2, 7, 128] {
            for first in 0..=len {
                let mut calls = 0;
                let h = first_passing(len, |k| {
                    calls += 1;
                    k >= first
                });
                assert_eq!(h, first, "len {len}");
                assert!(calls <= (len as f64).log2().ceil() as usize + 1, "{calls}");
            }
        }
    }

    #[test]
    fn restoration_reaches_a_half_plane_from_outside() {
        // Feasible: u . n >= 1 with n = (0.6, 0.8); violation 1 - u . n.
        let mut rng = Rng::new(5);
        let key = |u: &[f64]| {
            let v = 1.0 - (0.6 * u[0] + 0.8 * u[1]);
            if v <= 0.0 {
                (0, 0.0)
            } else {
                (1, v)
            }
        };
        let opts = RestoreOptions {
            iterations: 30,
            radius: 0.5,
            tolerance: 1e-3,
        };
        let (u, e) = restore_with(&[-1.0, -1.0], &opts, &mut rng, key);
        assert_eq!(key(&u).0, 0, "{u:?} after {e}");
        // From a feasible point: itself, one evaluation.
        let (u, e) = restore_with(&[2.0, 2.0], &opts, &mut rng, key);
        assert_eq!((u, e), (vec![2.0, 2.0], 1));
    }
}
