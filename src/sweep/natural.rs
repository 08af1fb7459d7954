//! Most natural feasible point: the obstacle polish's search, generic over a feasibility
//! oracle (a closure), so it is tested on analytic sets.
//!
//! In whitened style coordinates `u = L^-1 (s - mu)` ([`crate::task::Naturalness`]) the
//! naturalness is `|u|`. Starting from a feasible `u`, each iteration scores one batch:
//! `L` points on the segment from `u` to the origin (the most natural style) and `P` random
//! points in a ball of radius `r` around `u`; the feasible point of smallest norm replaces
//! `u`; when none improves, `r <- r / 2`. It stops after `iterations` or when `r` is below
//! `tolerance`. On a convex feasible set this converges to the nearest feasible point.
//! [`polish_obstacle`] runs it from every clearing mode of the sweep.

use super::cem::Candidate;
use super::executable::F64Check;
use super::objective;
use super::rng::Rng;
use super::scorer::{Progress, Scorer};
use crate::{Error, Result};

/// Settings of the most-natural-feasible search.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NaturalOptions {
    /// Most iterations (one batch each).
    pub iterations: usize,
    /// Points on the segment towards the origin per batch (`L`).
    pub line_points: usize,
    /// Random points around the current one per batch (`P`).
    pub random_points: usize,
    /// Initial radius `r` of the random points (whitened units).
    pub initial_radius: f64,
    /// Stop when `r` falls below this.
    pub tolerance: f64,
}

impl Default for NaturalOptions {
    fn default() -> Self {
        NaturalOptions {
            iterations: 30,
            line_points: 32,
            random_points: 96,
            initial_radius: 0.5,
            tolerance: 1e-3,
        }
    }
}

/// What the most-natural-feasible search reached.
#[derive(Debug, Clone, PartialEq)]
pub struct NaturalReport {
    /// The most natural feasible point found (whitened coordinates).
    pub u: Vec<f64>,
    /// Its norm (the naturalness).
    pub norm: f64,
    /// Points scored.
    pub evaluations: usize,
}

/// From a feasible `u0`, finds a feasible point of small norm. `feasible` scores a
/// row-major batch of points (each `u0.len()` long) and says which are feasible.
pub fn most_natural_feasible<F>(
    u0: &[f64],
    opts: &NaturalOptions,
    rng: &mut Rng,
    mut feasible: F,
) -> Result<NaturalReport>
where
    F: FnMut(&[f64]) -> Result<Vec<bool>>,
{
    let n = u0.len();
    let norm = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut u = u0.to_vec();
    let mut best = norm(&u);
    let mut radius = opts.initial_radius.max(opts.tolerance);
    let mut evaluations = 0;
    let total = opts.line_points + opts.random_points;
    let mut batch = vec![0.0; total * n];
    for _ in 0..opts.iterations {
        if radius < opts.tolerance || best == 0.0 {
            break;
        }
        for i in 0..opts.line_points {
            let t = i as f64 / opts.line_points as f64; // 0 (origin) .. just below 1
            for j in 0..n {
                batch[i * n + j] = t * u[j];
            }
        }
        for i in opts.line_points..total {
            // Uniform direction, radius uniform in the ball's volume.
            let mut z: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let zn = norm(&z).max(1e-300);
            let rr = radius * rng.uniform().powf(1.0 / n as f64);
            for v in z.iter_mut() {
                *v *= rr / zn;
            }
            for j in 0..n {
                batch[i * n + j] = u[j] + z[j];
            }
        }
        let ok = feasible(&batch)?;
        if ok.len() != total {
            return Err(Error::Dimension {
                what: "feasibility batch".into(),
                expected: total,
                got: ok.len(),
            });
        }
        evaluations += total;
        let mut improved = false;
        for (i, &f) in ok.iter().enumerate() {
            let p = &batch[i * n..(i + 1) * n];
            let pn = norm(p);
            if f && pn < best {
                best = pn;
                u = p.to_vec();
                improved = true;
            }
        }
        if !improved {
            radius *= 0.5;
        } else {
            radius = radius.min(best.max(opts.tolerance));
        }
    }
    Ok(NaturalReport {
        u,
        norm: best,
        evaluations,
    })
}

/// The obstacle polish: from every clearing mode (cost below [`objective::FAIL`]), the
/// most natural style that still meets the target with `clearance >= margin + SAFETY`,
/// searched in whitened coordinates and scored on the engine. Returns the polished styles
/// (rounded to f32, exactly as scored) and the rollouts used.
///
/// With `check` (an arm with an execution, [`super::executable`]) a mode that is not met
/// in f64 is first restored, and every point the search would accept is checked in f64.
pub fn polish_obstacle(
    run: &mut Scorer<'_>,
    margin: f64,
    modes: &[Candidate],
    opts: &NaturalOptions,
    rng: &mut Rng,
    check: Option<&F64Check<'_>>,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<(Vec<Vec<f64>>, usize)> {
    let j = run.n_styles();
    let target = run.target;
    let mut styles = Vec::new();
    let mut rollouts = 0;
    for (idx, m) in modes.iter().enumerate() {
        if m.cost >= objective::FAIL {
            continue;
        }
        let mut u0 = vec![0.0; j];
        run.stats.whiten_into(&m.style, &mut u0);
        let stats = run.stats.clone();
        if let Some(c) = check {
            let restore = super::executable::RestoreOptions {
                iterations: opts.iterations,
                radius: opts.initial_radius,
                tolerance: opts.tolerance,
            };
            let (u, e) = super::executable::restore(&u0, c, &restore, rng);
            rollouts += e;
            u0 = u;
            if !c.met_u(&u0) {
                // Not executable anywhere near: the least violating point, for the ranking.
                styles.push(f32_style(&stats, &u0));
                continue;
            }
        }
        let mut best = u0.iter().map(|v| v * v).sum::<f64>().sqrt();
        let total = opts.iterations * (opts.line_points + opts.random_points);
        let mut done = 0;
        let rep = most_natural_feasible(&u0, opts, rng, |us| {
            let mut batch = vec![0f32; us.len()];
            let mut s = vec![0.0; j];
            for (row, out) in us.chunks_exact(j).zip(batch.chunks_exact_mut(j)) {
                stats.unwhiten_into(row, &mut s);
                for (o, v) in out.iter_mut().zip(&s) {
                    *o = *v as f32;
                }
            }
            let sc = run.score(
                &batch,
                "polish",
                idx * total + done,
                modes.len() * total,
                progress,
            )?;
            done += sc.len();
            let mut ok: Vec<bool> = sc
                .iter()
                .map(|x| {
                    objective::met(target, x) && x.measure as f64 >= margin + objective::SAFETY
                })
                .collect();
            if let Some(c) = check {
                c.filter(us, &mut ok, &mut best);
            }
            Ok(ok)
        })?;
        rollouts += rep.evaluations;
        styles.push(f32_style(&stats, &rep.u));
    }
    Ok((styles, rollouts))
}

/// The style of whitened `u`, rounded to f32 (the engine saw f32 styles: keep exactly
/// what was scored).
fn f32_style(stats: &crate::task::Naturalness, u: &[f64]) -> Vec<f64> {
    let mut s = vec![0.0; u.len()];
    stats.unwhiten_into(u, &mut s);
    s.iter().map(|&v| v as f32 as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn most_natural_feasible_finds_the_nearest_point_of_a_half_plane() {
        // Feasible: u . n >= 1.5 with n = (0.6, 0.8): the nearest point is 1.5 n.
        let nrm = [0.6, 0.8];
        let mut rng = Rng::new(3);
        let rep = most_natural_feasible(
            &[3.0, 2.0],
            &NaturalOptions {
                iterations: 80,
                ..Default::default()
            },
            &mut rng,
            |b| {
                Ok(b.chunks_exact(2)
                    .map(|u| u[0] * nrm[0] + u[1] * nrm[1] >= 1.5)
                    .collect())
            },
        )
        .unwrap();
        assert!((rep.norm - 1.5).abs() < 5e-3, "{rep:?}");
        assert!(
            (rep.u[0] - 0.9).abs() < 0.05 && (rep.u[1] - 1.2).abs() < 0.05,
            "{rep:?}"
        );
        assert!(rep.u[0] * nrm[0] + rep.u[1] * nrm[1] >= 1.5);
    }

    #[test]
    fn most_natural_feasible_on_a_non_convex_set() {
        // Feasible: |u| >= 1 and u_y >= 0.5 (the outside of the unit disk, upper part):
        // every point of the unit circle with u_y >= 0.5 is a nearest one, norm 1.
        let mut rng = Rng::new(8);
        let rep = most_natural_feasible(
            &[4.0, 3.0],
            &NaturalOptions {
                iterations: 80,
                ..Default::default()
            },
            &mut rng,
            |b| {
                Ok(b.chunks_exact(2)
                    .map(|u| u[0] * u[0] + u[1] * u[1] >= 1.0 && u[1] >= 0.5)
                    .collect())
            },
        )
        .unwrap();
        assert!((rep.norm - 1.0).abs() < 0.01, "{rep:?}");
        assert!(rep.u[1] >= 0.5);
        assert!(rep.evaluations > 0);
    }
}
