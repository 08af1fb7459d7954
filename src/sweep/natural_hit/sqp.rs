//! The SQP of the most natural hit (the method in the docs of [`super`]): from a start
//! style, every iteration linearises the miss (as a cone), the limits and the velocity
//! constraint at the current whitened style `u` (`linearise.rs`), takes the QP's step
//! `min |u + d|^2` over them (while restoring, `min |d|^2`) capped by the trust region
//! `|d|_inf <= Delta`, backtracks `d, d/2, d/4, ...` on the exact evaluation, and updates
//! `Delta` and the most natural feasible point so far.

use super::bounds::LimitBounds;
use super::closest::ClosestMemo;
use super::linearise::Linearised;
use super::problem::{Eval, HitProblem};
use super::qp::{cone_step, project_origin};
use super::search::{Sqp, State};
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
    let window = checked_window(p, bounds, start)?;
    let p = &HitProblem { window, ..*p };
    let r = p.ball.radius;
    let (r_ok, r_aim) = (
        r * (1.0 - SAFETY_FRACTION),
        r * opts.aim.min(1.0 - SAFETY_FRACTION),
    );
    let r_final = r * opts.final_aim.min(1.0 - SAFETY_FRACTION);
    let sqp = Sqp {
        p,
        bounds,
        opts,
        lm: p.stats.cholesky_l(),
        r_ok,
        r_final,
    };
    let u0 = p.stats.whiten(start);
    let cur = p.eval(&u0, bounds, memo);
    let mut state = State {
        best: p.feasible(&cur, r_ok).then(|| u0.clone()),
        u: u0.clone(),
        cur,
        trust: opts.initial_trust,
        r_aim,
        evaluations: 1,
    };
    sqp.run(&mut state, memo);
    let feasible = state.best.is_some();
    let ub = state.best.unwrap_or(u0);
    let style = if feasible {
        p.stats.unwhiten(&ub)
    } else {
        start.to_vec()
    };
    Ok(HitReport {
        naturalness: p.stats.distance(&style),
        style,
        feasible,
        evaluations: state.evaluations,
    })
}

/// The ball's window clipped to the form's samples, after checking that `bounds` are the
/// form's, that the start and the statistics have the form's style dimension, that the
/// window holds a sample and that a velocity constraint comes with the affine velocities.
fn checked_window(
    p: &HitProblem<'_>,
    bounds: &LimitBounds,
    start: &[f64],
) -> Result<(usize, usize)> {
    bounds.check(p.positions)?;
    let a = p.positions;
    let jn = a.styles;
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
    Ok((p.window.0, p.window.1.min(a.steps)))
}

/// `|u|`: the naturalness of the whitened style `u`.
fn norm(u: &[f64]) -> f64 {
    u.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// What the backtracking found.
enum Backtrack {
    /// The point `u + alpha d`, its evaluation and `alpha`.
    Accepted(Vec<f64>, Eval, f64),
    /// No length was accepted: `alpha` halved past the shortest one tried.
    Rejected(f64),
}

impl Sqp<'_, '_> {
    /// The iterations, until [`HitOptions::iterations`], a trust region below
    /// [`HitOptions::min_trust`], a restoration past [`HitOptions::restoration`], or an
    /// iteration that stops the search.
    fn run(&self, st: &mut State, memo: &mut ClosestMemo) {
        let mut q = vec![0.0; self.p.positions.dofs];
        for it in 0..self.opts.iterations {
            if st.trust < self.opts.min_trust || (st.best.is_none() && it >= self.opts.restoration)
            {
                break;
            }
            if !self.iterate(st, memo, &mut q) {
                break;
            }
        }
    }

    /// One iteration at `st.u`: linearise, take the QP's step within the trust region,
    /// check convergence, backtrack and take the outcome. Whether the search goes on.
    fn iterate(&self, st: &mut State, memo: &mut ClosestMemo, q: &mut [f64]) -> bool {
        let cur_ok = self.p.feasible(&st.cur, self.r_ok);
        let mut lin = self.linearise(st, cur_ok, memo, q);
        let mut d = self.qp_step(&mut lin, &st.u, cur_ok, st.r_aim);
        // The trust region caps the step's largest component; the shortened step stays
        // inside the (convex) linearised feasible set wherever the current point is, and
        // lowers the model's naturalness.
        let dm = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dm > st.trust {
            d.iter_mut().for_each(|v| *v *= st.trust / dm);
        }
        let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if dmax.is_nan() || dmax <= 1e-10 {
            return false;
        }
        // Converged: the model's own optimum is no more natural than this by the
        // tolerance (the sampled miss wobbles by round-off-sized steps below it).
        if cur_ok {
            let ud: Vec<f64> = st.u.iter().zip(&d).map(|(x, y)| x + y).collect();
            if norm(&st.u) - norm(&ud) <= self.opts.tolerance {
                if st.r_aim < self.r_final {
                    st.r_aim = self.r_final;
                    return true;
                }
                return false;
            }
        }
        let outcome = self.backtrack(st, &d, cur_ok, memo);
        self.take(st, outcome, cur_ok, dmax)
    }

    /// The QP's step `d` over the linearised set `lin`: towards `-u` while feasible,
    /// towards `0` while restoring. The cone alone in closed form ([`cone_step`]); when
    /// that breaks a row, Hildreth's projection with Kelley's cuts of the cone
    /// ([`HitOptions::cuts`] at most), the first at the cone's own optimum, the next
    /// wherever the predicted projected miss `|pe + G d|` is still beyond the aim.
    fn qp_step(&self, lin: &mut Linearised, u: &[f64], cur_ok: bool, r_aim: f64) -> Vec<f64> {
        let jn = self.p.positions.styles;
        // The centre the step is drawn towards: the origin in `u` (`d = -u`) while
        // feasible, the current point (`d = 0`) while restoring.
        let centre: Vec<f64> = if cur_ok { u.to_vec() } else { vec![0.0; jn] };
        let mut d = match &lin.cone {
            Some((pe, gcols)) => cone_step(&centre, *pe, gcols, r_aim),
            None => centre.iter().map(|v| -v).collect(),
        };
        if lin.violated(&d) {
            for cut in 0..=self.opts.cuts {
                if !lin.add_cut(&d, cut == 0, r_aim) && cut > 0 {
                    break;
                }
                d = solve_rows(&lin.rows, &lin.rhs, u, cur_ok);
            }
        }
        d
    }

    /// Backtracks `d, d/2, d/4, ...` ([`HitOptions::backtracks`] halvings) on the exact
    /// evaluation: a step is accepted when it is feasible and more natural, or, while the
    /// current point is infeasible, when it is feasible or lowers the violation.
    fn backtrack(
        &self,
        st: &mut State,
        d: &[f64],
        cur_ok: bool,
        memo: &mut ClosestMemo,
    ) -> Backtrack {
        let (p, r_ok) = (self.p, self.r_ok);
        let mut alpha = 1.0;
        for _ in 0..=self.opts.backtracks {
            let ut: Vec<f64> = st.u.iter().zip(d).map(|(x, y)| x + alpha * y).collect();
            let e = p.eval(&ut, self.bounds, memo);
            st.evaluations += 1;
            let ok = p.feasible(&e, r_ok);
            let better = if cur_ok {
                ok && norm(&ut) < norm(&st.u) - 1e-12
            } else {
                ok || p.violation(&e, r_ok) < p.violation(&st.cur, r_ok) - 1e-15
            };
            if better {
                return Backtrack::Accepted(ut, e, alpha);
            }
            alpha *= 0.5;
        }
        Backtrack::Rejected(alpha)
    }

    /// Takes the backtracking's outcome: moves to an accepted point, doubles `Delta` after
    /// a full step or caps it at twice the accepted one, and keeps the most natural
    /// feasible point; lowers `Delta` below the shortest step tried when none was
    /// accepted. Whether the search goes on (a stalled restoration stops it).
    fn take(&self, st: &mut State, outcome: Backtrack, cur_ok: bool, dmax: f64) -> bool {
        let (p, r_ok) = (self.p, self.r_ok);
        match outcome {
            Backtrack::Accepted(ut, e, alpha) => {
                // Restoration that stalls (a local minimum of the miss away from the
                // ball: nothing near this start hits) stops rather than crawl.
                let stalled = !cur_ok
                    && !p.feasible(&e, r_ok)
                    && p.violation(&st.cur, r_ok) - p.violation(&e, r_ok)
                        < 1e-4 * p.violation(&st.cur, r_ok);
                st.u = ut;
                st.cur = e;
                if stalled {
                    return false;
                }
                if alpha == 1.0 {
                    st.trust = (st.trust * 2.0).min(4.0 * self.opts.initial_trust);
                } else {
                    st.trust = st.trust.min(alpha * dmax * 2.0);
                }
                if p.feasible(&st.cur, r_ok)
                    && st.best.as_ref().is_none_or(|b| norm(&st.u) < norm(b))
                {
                    st.best = Some(st.u.clone());
                }
            }
            // Every step down to `dmax / 2^backtracks` failed: the next trust region lies
            // below the shortest of them (`alpha` is already halved past it), rather than
            // trying those lengths again.
            Backtrack::Rejected(alpha) => st.trust = alpha * dmax,
        }
        true
    }
}

/// Hildreth's projection onto the rows `rows . d <= rhs`: while feasible, in `w = u + d`
/// (`rows . w <= rhs + rows . u`) the point nearest the origin, as `d = w - u`; while
/// restoring, the smallest step `d` onto the linearised feasible set.
fn solve_rows(rows: &[Vec<f64>], rhs: &[f64], u: &[f64], cur_ok: bool) -> Vec<f64> {
    if cur_ok {
        // In w = u + d: rows . w <= rhs + rows . u; project the origin.
        let shifted: Vec<f64> = rows
            .iter()
            .zip(rhs)
            .map(|(row, b)| b + row.iter().zip(u).map(|(x, y)| x * y).sum::<f64>())
            .collect();
        let w = project_origin(rows, &shifted, 400, 1e-12);
        w.iter().zip(u).map(|(a, b)| a - b).collect()
    } else {
        // Restoration: the smallest step onto the linearised feasible set.
        project_origin(rows, rhs, 400, 1e-12)
    }
}
