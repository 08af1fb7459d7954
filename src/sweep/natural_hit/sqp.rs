//! The SQP of the most natural hit (the method in [`super`]'s docs): from a start
//! style, linearise the miss (as a cone), the limits and the velocity constraint at the
//! current whitened style `u`, take the QP's step `min |u + d|^2` over them (while
//! restoring, `min |d|^2`) within the trust region, and backtrack on the exact
//! evaluation.

use super::bounds::LimitBounds;
use super::closest::ClosestMemo;
use super::problem::HitProblem;
use super::qp::{cone_step, dot3, project_origin};
use super::{HitOptions, HitReport, SAFETY_FRACTION};
use crate::{Error, Result};

/// The most natural hit from the style `start` (see the module docs).
pub fn most_natural_hit(p: &HitProblem<'_>, start: &[f64], opts: &HitOptions) -> Result<HitReport> {
    most_natural_hit_in(p, &LimitBounds::new(p.positions, p.arm), start, opts)
}

/// [`most_natural_hit`] with the bounds of `p.positions` built once by the caller (the
/// same answer, bit for bit; several searches on one form share them).
pub fn most_natural_hit_in(
    p: &HitProblem<'_>,
    bounds: &LimitBounds,
    start: &[f64],
    opts: &HitOptions,
) -> Result<HitReport> {
    most_natural_hit_seeded(p, bounds, start, opts, &mut ClosestMemo::default())
}

/// [`most_natural_hit_in`] whose closest-sample scans start from `memo` (a scan of this
/// ball on `p.positions` at a style near `start`, on a window holding `p.window`: the
/// same answer, bit for bit, with fewer postures computed); `memo` is left at the
/// search's last evaluation.
pub(crate) fn most_natural_hit_seeded(
    p: &HitProblem<'_>,
    bounds: &LimitBounds,
    start: &[f64],
    opts: &HitOptions,
    memo: &mut ClosestMemo,
) -> Result<HitReport> {
    bounds.check(p.positions)?;
    let a = p.positions;
    let (dn, jn) = (a.dofs, a.styles);
    if start.len() != jn || p.stats.dim() != jn {
        return Err(Error::Dimension {
            what: "most-natural-hit start style".into(),
            expected: jn,
            got: start.len(),
        });
    }
    if p.window.0 > p.window.1.min(a.steps) {
        return Err(Error::invalid("ball window", "holds no sample"));
    }
    if p.constraint().is_some() && p.velocities.is_none() {
        return Err(Error::invalid(
            "most natural hit",
            "a velocity constraint needs the affine velocities",
        ));
    }
    let window = (p.window.0, p.window.1.min(a.steps));
    let p = &HitProblem { window, ..*p };
    let r = p.ball.radius;
    let (r_ok, mut r_aim) = (
        r * (1.0 - SAFETY_FRACTION),
        r * opts.aim.min(1.0 - SAFETY_FRACTION),
    );
    let r_final = r * opts.final_aim.min(1.0 - SAFETY_FRACTION);
    // Columns of L: ds/du.
    let lm = p.stats.cholesky_l();
    let norm = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>().sqrt();

    let u0 = p.stats.whiten(start);
    let mut u = u0.clone();
    let mut cur = p.eval(&u, bounds, memo);
    let mut evaluations = 1;
    let mut best: Option<Vec<f64>> = p.feasible(&cur, r_ok).then(|| u.clone());
    let mut trust = opts.initial_trust;
    let mut q = vec![0.0; dn];
    for it in 0..opts.iterations {
        if trust < opts.min_trust || (best.is_none() && it >= opts.restoration) {
            break;
        }
        let cur_ok = p.feasible(&cur, r_ok);
        let s = p.stats.unwhiten(&u);
        // Rows a . d <= b.
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        // d q_kd / d u = gain_kd L.
        let dq_du = |k: usize, d: usize| -> Vec<f64> {
            let g = &a.gain[(k * dn + d) * jn..(k * dn + d + 1) * jn];
            (0..jn)
                .map(|c| (c..jn).map(|m| g[m] * lm[(m, c)]).sum())
                .collect()
        };
        // The miss, linearised at k*: `e + G d` with `e = tip - c` and `G = J_pos
        // (d q_k* / d u)`. As a cone `|P (e + G d)| <= r_aim` (see the module docs); with
        // `cuts == 0`, as the one tangent row of `|e + G d|` at `d = 0`.
        let mut cone: Option<([f64; 3], Vec<[f64; 3]>)> = None;
        if cur.miss > 1e-12 && cur.miss.is_finite() {
            p.q_at(a, cur.k, &s, &mut q);
            let jp = p.arm.position_jacobian(&q);
            let c = p.ball.position;
            let mut e = [0.0; 3];
            for i in 0..3 {
                e[i] = cur.tip[i] - c[i];
            }
            let dq: Vec<Vec<f64>> = (0..dn).map(|d| dq_du(cur.k, d)).collect();
            let mut gcols: Vec<[f64; 3]> = (0..jn)
                .map(|j| {
                    let mut col = [0.0; 3];
                    for i in 0..3 {
                        col[i] = (0..dn).map(|d| jp[(i, d)] * dq[d][j]).sum();
                    }
                    col
                })
                .collect();
            if opts.cuts == 0 || !cur_ok {
                let row: Vec<f64> = gcols.iter().map(|g| dot3(&e, g) / cur.miss).collect();
                rows.push(row);
                rhs.push(r_aim - cur.miss);
            } else {
                // With k* inside the window, the closest approach slides along the
                // path: the tip's direction of travel there (the neighbouring samples
                // through the Jacobian) is projected out. At the window's edge the cone
                // stays at the fixed sample k*.
                let mut dir = None;
                if cur.k > window.0 && cur.k < window.1 {
                    let (mut qa, mut qb) = (vec![0.0; dn], vec![0.0; dn]);
                    p.q_at(a, cur.k - 1, &s, &mut qa);
                    p.q_at(a, cur.k + 1, &s, &mut qb);
                    let mut v = [0.0; 3];
                    for i in 0..3 {
                        v[i] = (0..dn).map(|d| jp[(i, d)] * (qb[d] - qa[d])).sum();
                    }
                    let vn = dot3(&v, &v).sqrt();
                    if vn.is_finite() && vn > 0.0 {
                        dir = Some([v[0] / vn, v[1] / vn, v[2] / vn]);
                    }
                }
                if let Some(t) = dir {
                    let project = |x: &mut [f64; 3]| {
                        let along = dot3(x, &t);
                        for i in 0..3 {
                            x[i] -= along * t[i];
                        }
                    };
                    project(&mut e);
                    gcols.iter_mut().for_each(project);
                }
                cone = Some((e, gcols));
            }
        }
        // The limit rows, in sample order: a block (and DoF) whose bounds keep every
        // posture more than the band (plus far above round-off) inside both limits has
        // none, the others are computed sample by sample. Of the samples within the band
        // only those where the margin to that limit is a local minimum along the path
        // get a row: their neighbours' rows are nearly parallel (the path is smooth),
        // add little to the linearised set, and slow Hildreth's projection down by
        // orders of magnitude; the exact evaluation still checks every sample.
        let limits = p.arm.limits();
        let band = opts.limit_band;
        let all_clear = bounds.all.margin_lower_bound(&s, limits) > band + 1e-9;
        if !all_clear {
            let mut near = vec![false; dn];
            // Postures of the samples looked at, computed once each.
            let mut posture: Vec<Option<Vec<f64>>> = vec![None; a.steps + 1];
            let at = |k: usize, posture: &mut Vec<Option<Vec<f64>>>| -> Vec<f64> {
                posture[k]
                    .get_or_insert_with(|| {
                        let mut q = vec![0.0; dn];
                        p.q_at(a, k, &s, &mut q);
                        q
                    })
                    .clone()
            };
            for (b, ext) in bounds.blocks.iter().enumerate() {
                for (d, nd) in near.iter_mut().enumerate() {
                    let (lo, hi) = limits[d];
                    let (qmin, qmax) = ext.range(d, &s);
                    *nd = !(qmin - lo > band + 1e-9 && hi - qmax > band + 1e-9);
                }
                if !near.contains(&true) {
                    continue;
                }
                for k in bounds.block(b) {
                    let qk = at(k, &mut posture);
                    let prev = (k > 0).then(|| at(k - 1, &mut posture));
                    let next = (k < a.steps).then(|| at(k + 1, &mut posture));
                    // Whether `m(q_k)` is no larger than at the neighbouring samples.
                    let local_min = |m: &dyn Fn(&[f64]) -> f64| {
                        let mk = m(&qk);
                        prev.as_ref().is_none_or(|q| mk <= m(q))
                            && next.as_ref().is_none_or(|q| mk <= m(q))
                    };
                    for d in 0..dn {
                        if !near[d] {
                            continue;
                        }
                        let (lo, hi) = limits[d];
                        if qk[d] - lo < band && local_min(&|q: &[f64]| q[d] - lo) {
                            rows.push(dq_du(k, d).iter().map(|v| -v).collect());
                            rhs.push(qk[d] - lo);
                        }
                        if hi - qk[d] < band && local_min(&|q: &[f64]| hi - q[d]) {
                            rows.push(dq_du(k, d));
                            rhs.push(hi - qk[d]);
                        }
                    }
                }
            }
        }
        if !cur.g.is_empty() {
            // The closest sample k* moves with u and the tip velocity jumps with it: a
            // central difference over a finite step (re-evaluating k*) follows the trend.
            let h = opts.velocity_step;
            let mut grads = vec![vec![0.0; jn]; cur.g.len()];
            let mut up = u.clone();
            for j in 0..jn {
                up[j] = u[j] + h;
                let gp = p.eval(&up, bounds, memo).g;
                up[j] = u[j] - h;
                let gm = p.eval(&up, bounds, memo).g;
                up[j] = u[j];
                evaluations += 2;
                for (i, gr) in grads.iter_mut().enumerate() {
                    gr[j] = (gp[i] - gm[i]) / (2.0 * h);
                }
            }
            // Aim half a safety deeper, as the miss row aims below the accepted radius.
            let aim = 0.5 * p.constraint().map_or(0.0, |c| c.safety());
            for (gr, g) in grads.into_iter().zip(&cur.g) {
                rows.push(gr);
                rhs.push(-g - aim);
            }
        }
        let solve = |rows: &[Vec<f64>], rhs: &[f64]| -> Vec<f64> {
            if cur_ok {
                // In w = u + d: rows . w <= rhs + rows . u; project the origin.
                let shifted: Vec<f64> = rows
                    .iter()
                    .zip(rhs)
                    .map(|(row, b)| b + row.iter().zip(&u).map(|(x, y)| x * y).sum::<f64>())
                    .collect();
                let w = project_origin(rows, &shifted, 400, 1e-12);
                w.iter().zip(&u).map(|(a, b)| a - b).collect()
            } else {
                // Restoration: the smallest step onto the linearised feasible set.
                project_origin(rows, rhs, 400, 1e-12)
            }
        };
        // The centre the step is drawn towards: the origin in `u` (`d = -u`) while
        // feasible, the current point (`d = 0`) while restoring.
        let centre: Vec<f64> = if cur_ok { u.clone() } else { vec![0.0; jn] };
        let violated = |d: &[f64]| {
            rows.iter()
                .zip(&rhs)
                .any(|(row, b)| row.iter().zip(d).map(|(x, y)| x * y).sum::<f64>() > b + 1e-12)
        };
        let mut d = match &cone {
            Some((pe, gcols)) => cone_step(&centre, *pe, gcols, r_aim),
            None => centre.iter().map(|v| -v).collect(),
        };
        if violated(&d) {
            // Linear rows bind: Hildreth's projection with Kelley's cuts of the cone,
            // the first at the cone's own optimum, the next wherever the predicted
            // projected miss `|pe + G d|` is still beyond the aim.
            let predicted = |d: &[f64], first: bool| -> Option<([f64; 3], f64)> {
                let (pe, gcols) = cone.as_ref()?;
                let mut m = *pe;
                for (g, dj) in gcols.iter().zip(d) {
                    for i in 0..3 {
                        m[i] += g[i] * dj;
                    }
                }
                let mn = dot3(&m, &m).sqrt();
                (mn.is_finite() && mn > 0.0 && (first || mn > r_aim * (1.0 + 1e-3)))
                    .then_some((m, mn))
            };
            for cut in 0..=opts.cuts {
                if let (Some((m, mn)), Some((pe, gcols))) = (predicted(&d, cut == 0), &cone) {
                    let n = [m[0] / mn, m[1] / mn, m[2] / mn];
                    rows.push(gcols.iter().map(|g| dot3(&n, g)).collect());
                    rhs.push(r_aim - dot3(&n, pe));
                } else if cut > 0 {
                    break;
                }
                d = solve(&rows, &rhs);
            }
        }
        // The trust region caps the step's largest component; the shortened step stays
        // inside the (convex) linearised feasible set wherever the current point is, and
        // lowers the model's naturalness.
        let dm = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dm > trust {
            d.iter_mut().for_each(|v| *v *= trust / dm);
        }
        let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dmax.is_nan() || dmax <= 1e-10 {
            break;
        }
        // Converged: the model's own optimum is no more natural than this by the
        // tolerance (the sampled miss wobbles by round-off-sized steps below it).
        if cur_ok {
            let ud: Vec<f64> = u.iter().zip(&d).map(|(x, y)| x + y).collect();
            if norm(&u) - norm(&ud) <= opts.tolerance {
                if r_aim < r_final {
                    r_aim = r_final;
                    continue;
                }
                break;
            }
        }
        let mut accepted = None;
        let mut alpha = 1.0;
        for _ in 0..=opts.backtracks {
            let ut: Vec<f64> = u.iter().zip(&d).map(|(x, y)| x + alpha * y).collect();
            let e = p.eval(&ut, bounds, memo);
            evaluations += 1;
            let ok = p.feasible(&e, r_ok);
            let better = if cur_ok {
                ok && norm(&ut) < norm(&u) - 1e-12
            } else {
                ok || p.violation(&e, r_ok) < p.violation(&cur, r_ok) - 1e-15
            };
            if better {
                accepted = Some((ut, e, alpha));
                break;
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((ut, e, alpha)) => {
                // Restoration that stalls (a local minimum of the miss away from the
                // ball: nothing near this start hits) stops rather than crawl.
                let stalled = !cur_ok
                    && !p.feasible(&e, r_ok)
                    && p.violation(&cur, r_ok) - p.violation(&e, r_ok)
                        < 1e-4 * p.violation(&cur, r_ok);
                u = ut;
                cur = e;
                if stalled {
                    break;
                }
                if alpha == 1.0 {
                    trust = (trust * 2.0).min(4.0 * opts.initial_trust);
                } else {
                    trust = trust.min(alpha * dmax * 2.0);
                }
                if p.feasible(&cur, r_ok) && best.as_ref().is_none_or(|b| norm(&u) < norm(b)) {
                    best = Some(u.clone());
                }
            }
            // Every step down to `dmax / 2^backtracks` failed: the next trust region lies
            // below the shortest of them (`alpha` is already halved past it), rather than
            // trying those lengths again.
            None => trust = alpha * dmax,
        }
    }
    let feasible = best.is_some();
    let ub = best.unwrap_or(u0);
    let style = if feasible {
        p.stats.unwhiten(&ub)
    } else {
        start.to_vec()
    };
    Ok(HitReport {
        naturalness: p.stats.distance(&style),
        style,
        feasible,
        evaluations,
    })
}
