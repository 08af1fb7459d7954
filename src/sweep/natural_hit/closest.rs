//! The closest sample: the sample `k` of the ball's window `[k0, k1]` whose tip is
//! nearest the ball's centre `c`, `argmin_k |tip(q_k(s)) - c|^2` (the first on ties),
//! exactly as FK at every sample gives it, with FK at far fewer. A sample is skipped only
//! when a lower bound of its distance, `|tip_j - c| - sum_i R_i |q_ki - q_ji|` from a
//! sample `j` already FK'd ([`super::bounds::lever_bounds`]), or the f32 lane FK's
//! distance less its error bound, exceeds the best distance so far. [`ClosestMemo`]
//! carries the bounds from one evaluation of a search to the next.

// Index loops over small fixed dimensions (DoFs) read like the equations they implement.
#![allow(clippy::needless_range_loop)]

use super::bounds::{LimitBounds, F32_FK_RANGE, LIMIT_BLOCK};
use crate::arm::{Arm, LANES};
use crate::rollout::AffineRollout;

impl LimitBounds {
    /// The sample of `window` nearest `c` (the first on ties) of the affine positions `a`
    /// (the form these bounds were made from) at style `s`, `(k, |tip_k - c|^2, tip_k)`:
    /// exactly what FK at every sample of `window` gives, computing postures only where
    /// they can matter.
    ///
    /// - **First call** (or a new ball or window): each block's sample `j = r0 +
    ///   ANCHOR_STRIDE` (one of its scan's anchors) is FK'd; the block's extremes bound
    ///   every posture in it, so `|tip_k - c| >= |tip_j - c| - sum_i R_i max(qmax_i -
    ///   q_ji, q_ji - qmin_i)` for all its samples `k`, and a block whose bound exceeds
    ///   the best distance so far is skipped whole. The others (nearest bound first) are
    ///   scanned as [`scan_samples`] does.
    /// - **Later calls** on the same ball and window, or a window inside the memo's (the
    ///   steps of one search, or a search seeded from a scan of a wider window):
    ///   `memo` holds a lower bound `l_k` of every sample's distance at the last style
    ///   `s'` (the exact distance where it was FK'd). The tip moves at most `sum_i R_i
    ///   |gain_ki . (s - s')|` between the two styles, so `l_k` minus that bounds the
    ///   distance at `s`. The last nearest sample is FK'd first; the samples whose bound
    ///   does not rule them out against it go through the f32 lane FK
    ///   ([`crate::arm::fk_lanes`](mod@crate::arm::fk_lanes), 16 postures at once), whose distance less
    ///   [`LimitBounds::f32_fk_error`] bounds theirs from below; then, nearest bound first,
    ///   f64 FK only where that bound is not above the best distance so far (typically 1
    ///   to 3 samples a call). Postures beyond the f32 sine's range go straight to f64.
    ///
    /// All skip a sample only when it is provably farther, so the answer is the same,
    /// bit for bit, whatever the memo holds. A memo serves one affine form, and the
    /// bounds the arm they were made with.
    pub(crate) fn closest(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        window: (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (usize, f64, [f64; 3]) {
        let (k0, k1) = (window.0, window.1.min(self.steps));
        if k0 > k1 {
            memo.valid = false;
            return (window.0, f64::INFINITY, [f64::NAN; 3]);
        }
        let same = memo.valid
            && memo.window.0 <= k0
            && k1 <= memo.window.1
            && memo
                .centre
                .iter()
                .zip(&c)
                .all(|(x, y)| x.to_bits() == y.to_bits())
            && memo.style.len() == s.len();
        if same && memo.window != (k0, k1) {
            // A sub-window of the memo's: its samples' bounds hold as they are.
            let w0 = memo.window.0;
            let (i0, i1) = (k0 - w0, k1 - w0 + 1);
            memo.lb.truncate(i1);
            memo.lb.drain(..i0);
        }
        let best = if same {
            self.closest_near(arm, a, s, c, (k0, k1), memo)
        } else {
            memo.lb.clear();
            memo.lb.resize(k1 - k0 + 1, f64::NEG_INFINITY);
            self.closest_full(arm, a, s, c, (k0, k1), memo)
        };
        memo.valid = true;
        memo.window = (k0, k1);
        memo.centre = c;
        memo.style.clear();
        memo.style.extend_from_slice(s);
        memo.nearest = best.1;
        (best.1, best.0, best.2)
    }

    /// The first call of [`LimitBounds::closest`]: block bounds, then anchored scans;
    /// leaves a lower bound of every sample's distance in `memo.lb`.
    fn closest_full(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        (k0, k1): (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (f64, usize, [f64; 3]) {
        let dn = a.dofs;
        let mut best = (f64::INFINITY, k0, [f64::NAN; 3]);
        let (b0, b1) = (k0 / LIMIT_BLOCK, k1 / LIMIT_BLOCK);
        let span = |b: usize| {
            (
                (b * LIMIT_BLOCK).max(k0),
                ((b + 1) * LIMIT_BLOCK - 1).min(k1),
            )
        };
        let qs = &mut memo.qs;
        qs.clear();
        qs.resize(dn, 0.0);
        let lbs = &mut memo.blocks;
        lbs.clear();
        for b in b0..=b1 {
            let (r0, r1) = span(b);
            // one of the block scan's own anchors (`r0 + ANCHOR_STRIDE`, or its last)
            let j = (r0 + ANCHOR_STRIDE).min(r1);
            a.q_at(j, s, qs);
            let (d2, p) = tip_dist2(arm, qs, c);
            take_sample(&mut best, j, d2, p);
            let ext = &self.blocks[b];
            let mut reach = 0.0;
            for d in 0..dn {
                let (lo, hi) = ext.range(d, s);
                reach += self.lever[d] * (hi - qs[d]).max(qs[d] - lo).max(0.0);
            }
            lbs.push((d2.sqrt() - reach, b, j, d2.sqrt()));
        }
        lbs.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(lb, b, j, dj) in lbs.iter() {
            let (r0, r1) = span(b);
            memo.lb[j - k0] = dj;
            if farther(lb, best.0) {
                for k in r0..=r1 {
                    if k != j {
                        memo.lb[k - k0] = lb;
                    }
                }
                continue;
            }
            qs.resize((r1 - r0 + 1) * dn, 0.0);
            for k in r0..=r1 {
                a.q_at(k, s, &mut qs[(k - r0) * dn..(k - r0 + 1) * dn]);
            }
            scan_samples(
                arm,
                &self.lever,
                qs,
                r0,
                c,
                (r0, r1),
                Some((j, dj)),
                &mut best,
                Some((&mut memo.lb, k0)),
            );
        }
        best
    }

    /// A later call of [`LimitBounds::closest`]: the memo's bounds moved to `s`, the
    /// last nearest sample first, then outward.
    fn closest_near(
        &self,
        arm: &Arm,
        a: &AffineRollout,
        s: &[f64],
        c: [f64; 3],
        (k0, k1): (usize, usize),
        memo: &mut ClosestMemo,
    ) -> (f64, usize, [f64; 3]) {
        let dn = a.dofs;
        // The joints' moves `gain_k (s - s')` over the window, style by style, then how
        // far each sample's tip can have moved (NaN when the step is not finite, and then
        // the bound never skips): the bounds at `s`.
        let rows = (self.steps + 1) * dn;
        let dq = &mut memo.step;
        dq.clear();
        dq.resize((k1 - k0 + 1) * dn, 0.0);
        for (j, (x, y)) in s.iter().zip(&memo.style).enumerate() {
            let sj = x - y;
            let g = &self.gain_by_style[j * rows + k0 * dn..j * rows + (k1 + 1) * dn];
            for (m, gv) in dq.iter_mut().zip(g) {
                *m += gv * sj;
            }
        }
        for (lb, dqk) in memo.lb.iter_mut().zip(dq.chunks_exact(dn)) {
            let moved: f64 = dqk.iter().zip(&self.lever).map(|(m, r)| r * m.abs()).sum();
            *lb -= moved;
        }
        let mut best = (f64::INFINITY, k0, [f64::NAN; 3]);
        let q = &mut memo.qs;
        q.clear();
        q.resize(dn, 0.0);
        let lbs = &mut memo.lb;
        let exact = |k: usize, best: &mut (f64, usize, [f64; 3]), q: &mut [f64]| {
            a.q_at(k, s, q);
            let (d2, p) = tip_dist2(arm, q, c);
            take_sample(best, k, d2, p);
            d2.sqrt()
        };
        // The last nearest sample, exactly; then the samples its distance cannot rule out.
        let kb = memo.nearest.clamp(k0, k1);
        lbs[kb - k0] = exact(kb, &mut best, q);
        let cand = &mut memo.cand;
        cand.clear();
        // `farther(lb, best)`, its threshold computed once (a NaN bound never skips).
        let far = skip_above(best.0);
        let ruled_out = |lb: f64| lb > far;
        cand.extend((k0..=k1).filter(|&k| k != kb && !ruled_out(lbs[k - k0])));
        // Their tips in f32, LANES at a time: `|tip_f32 - c| - eps` bounds the distance
        // from below (`f32_fk_error`); then FK in f64, nearest bound first, where that
        // bound does not rule a sample out.
        let approx = &mut memo.approx;
        approx.clear();
        let lanes = &mut memo.lanes;
        lanes.clear();
        lanes.resize(dn, [0.0f32; LANES]);
        for chunk in cand.chunks(LANES) {
            let mut eps = [f64::NEG_INFINITY; LANES];
            for (l, &k) in chunk.iter().enumerate() {
                a.q_at(k, s, q);
                if q.iter().all(|v| v.abs() <= F32_FK_RANGE) {
                    eps[l] = self.f32_fk_error(q);
                }
                for (row, v) in lanes.iter_mut().zip(q.iter()) {
                    row[l] = *v as f32;
                }
            }
            let (_, tip) = crate::arm::fk_lanes::fk_lanes_simd(&self.plan, lanes);
            let t = tip.map(|w| w.to_array());
            for (l, &k) in chunk.iter().enumerate() {
                let lb = if eps[l].is_finite() {
                    let d2: f64 = (0..3).map(|i| (t[i][l] as f64 - c[i]).powi(2)).sum();
                    d2.sqrt() - eps[l]
                } else {
                    // outside the f32 sine's tested range (or not finite): FK in f64
                    f64::NEG_INFINITY
                };
                approx.push((if lb.is_nan() { f64::NEG_INFINITY } else { lb }, k));
            }
        }
        approx.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(lb, k) in approx.iter() {
            lbs[k - k0] = if farther(lb, best.0) {
                lb
            } else {
                exact(k, &mut best, q)
            };
        }
        best
    }
}

/// The memory of [`LimitBounds::closest`] from one call to the next within one search
/// (one affine form, one ball): the last style, window, ball centre and nearest sample,
/// and a lower bound of every window sample's distance at that style; plus scratch.
#[derive(Debug, Clone, Default)]
pub(crate) struct ClosestMemo {
    valid: bool,
    window: (usize, usize),
    centre: [f64; 3],
    style: Vec<f64>,
    nearest: usize,
    /// `[k - window.0]`: a lower bound of `|tip_k - c|` at `style`.
    lb: Vec<f64>,
    /// Scratch: the samples a call must look at, their f32 lower bounds, their postures.
    cand: Vec<usize>,
    approx: Vec<(f64, usize)>,
    lanes: Vec<[f32; LANES]>,
    /// Scratch: the joints' moves of a step, `[k - window.0][d]`.
    step: Vec<f64>,
    qs: Vec<f64>,
    blocks: Vec<(f64, usize, usize, f64)>,
}

/// Anchor spacing of [`scan_samples`]: FK at every `ANCHOR_STRIDE`-th sample first.
const ANCHOR_STRIDE: usize = 8;

/// [`scan_samples`] alone: the sample `k` in `window` (inclusive) whose tip is nearest
/// `c`, `(k, |tip_k - c|^2, tip_k)`, the first such `k` on ties (the kernel's test).
#[cfg(test)]
fn closest_sample(
    arm: &Arm,
    lever: &[f64],
    qs: &[f64],
    first: usize,
    c: [f64; 3],
    window: (usize, usize),
) -> (usize, f64, [f64; 3]) {
    let mut best = (f64::INFINITY, window.0, [f64::NAN; 3]);
    scan_samples(arm, lever, qs, first, c, window, None, &mut best, None);
    (best.1, best.0, best.2)
}

/// Whether a sample whose distance is at least `lb` is provably farther than the best
/// squared distance `best_d2`: a relative margin far above round-off keeps every skip
/// exact, and a NaN bound never skips.
fn farther(lb: f64, best_d2: f64) -> bool {
    lb > skip_above(best_d2)
}

/// The distance above which [`farther`] skips, for the best squared distance `best_d2`.
fn skip_above(best_d2: f64) -> f64 {
    best_d2.sqrt() * (1.0 + 1e-9) + 1e-12
}

/// `best` (ordered by `(d2, k)`) lowered to the nearest sample of `window`, if nearer.
fn take_sample(best: &mut (f64, usize, [f64; 3]), k: usize, d2: f64, p: [f64; 3]) {
    if d2 < best.0 || (d2 == best.0 && k < best.1) {
        *best = (d2, k, p);
    }
}

/// `|tip(q) - c|^2` and the tip.
fn tip_dist2(arm: &Arm, q: &[f64], c: [f64; 3]) -> (f64, [f64; 3]) {
    let p = arm.fk(q).tip;
    (
        (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2),
        p,
    )
}

/// The anchored scan over `window`: lowers `best` `(d2, k, tip)` (ordered by `(d2, k)`;
/// it may already hold a sample from elsewhere, and the skips prune against it) to the
/// sample nearest `c`, exactly as FK at every sample would, with FK at far fewer. FK runs
/// at every [`ANCHOR_STRIDE`]-th sample (and the window's last) first; a sample `k`
/// between anchors `j` is then skipped when its lower bound `max_j (|tip_j - c| - sum_i
/// R_i |q_ki - q_ji|)` (the tip moves at most `R_i` per radian of joint `i`, `lever`)
/// exceeds the best distance found so far, since then `|tip_k - c| >` that best. `qs`
/// holds `[k - first][d]` for the samples from `first` (at most `window.0`) to at least
/// `window.1`. `lbs` `(l, first)`, when given, receives `l[k - first]`: each FK'd
/// sample's distance and each skipped one's bound.
// A private kernel of two callers; its arguments are the scan's state, not options.
#[allow(clippy::too_many_arguments)]
fn scan_samples(
    arm: &Arm,
    lever: &[f64],
    qs: &[f64],
    first: usize,
    c: [f64; 3],
    window: (usize, usize),
    known: Option<(usize, f64)>,
    best: &mut (f64, usize, [f64; 3]),
    mut lbs: Option<(&mut [f64], usize)>,
) {
    let dn = lever.len();
    // `lbs[k - first]`: the distance of each FK'd sample, the bound of each skipped one.
    let mut record = |k: usize, v: f64| {
        if let Some((l, first)) = lbs.as_mut() {
            l[k - *first] = v;
        }
    };
    let (k0, k1) = window;
    let q = |k: usize| &qs[(k - first) * dn..(k - first + 1) * dn];
    let next = |k: usize| {
        if k >= k1 {
            None
        } else {
            Some((k + ANCHOR_STRIDE).min(k1))
        }
    };
    // (anchor, its distance); a block of `LIMIT_BLOCK` samples has at most 3 anchors.
    let mut anchors: Vec<(usize, f64)> = Vec::with_capacity(4);
    let mut k = Some(k0);
    while let Some(j) = k {
        match known {
            // already FK'd and taken by the caller
            Some((kj, dj)) if kj == j => anchors.push((j, dj)),
            _ => {
                let (d2, p) = tip_dist2(arm, q(j), c);
                take_sample(best, j, d2, p);
                anchors.push((j, d2.sqrt()));
                record(j, d2.sqrt());
            }
        }
        k = next(j);
    }
    let bound = |k: usize, j: usize, dj: f64| {
        let (qk, qj) = (q(k), q(j));
        dj - (0..dn)
            .map(|i| lever[i] * (qk[i] - qj[i]).abs())
            .sum::<f64>()
    };
    for w in anchors.windows(2) {
        let ((ja, da), (jb, db)) = (w[0], w[1]);
        for k in ja + 1..jb {
            let lb = bound(k, ja, da).max(bound(k, jb, db));
            if farther(lb, best.0) {
                record(k, lb);
                continue;
            }
            let (d2, p) = tip_dist2(arm, q(k), c);
            take_sample(best, k, d2, p);
            record(k, d2.sqrt());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::natural_hit::bounds::lever_bounds;
    use crate::sweep::natural_hit::test_support::{test_arms, uniform};

    /// The pruned scan returns exactly what FK at every sample gives (the same sample,
    /// the same bits), on a smooth path that passes the ball and on random postures.
    #[test]
    fn closest_sample_equals_the_full_scan() {
        let arm = Arm::builtin();
        let dn = arm.dof();
        let lever = lever_bounds(&arm);
        let mut rnd = uniform(12345);
        for case in 0..200 {
            let steps = 300;
            let smooth = case % 2 == 0;
            let (a, b): (Vec<f64>, Vec<f64>) = (
                (0..dn).map(|_| rnd() * 2.0 - 1.0).collect(),
                (0..dn).map(|_| rnd() * 2.0 - 1.0).collect(),
            );
            let mut qs = vec![0.0; (steps + 1) * dn];
            for k in 0..=steps {
                for d in 0..dn {
                    qs[k * dn + d] = if smooth {
                        let t = k as f64 / steps as f64;
                        a[d] + (b[d] - a[d]) * t + 0.3 * (6.0 * t + d as f64).sin()
                    } else {
                        rnd() * 3.0 - 1.5
                    };
                }
            }
            let mid = arm.fk(&qs[150 * dn..151 * dn]).tip;
            let c = [mid[0] + 0.005, mid[1] - 0.003, mid[2] + 0.002];
            let k0 = (rnd() * 100.0) as usize;
            let k1 = (k0 + 1 + (rnd() * 199.0) as usize).min(steps);
            let mut full = (f64::INFINITY, k0, [f64::NAN; 3]);
            for k in k0..=k1 {
                let p = arm.fk(&qs[k * dn..(k + 1) * dn]).tip;
                let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
                if d2 < full.0 {
                    full = (d2, k, p);
                }
            }
            let got = closest_sample(&arm, &lever, &qs, 0, c, (k0, k1));
            assert_eq!(
                (got.0, got.1.to_bits()),
                (full.1, full.0.to_bits()),
                "case {case}"
            );
            assert_eq!(got.2, full.2, "case {case}");
        }
    }

    /// The block-pruned scan of the affine form returns exactly what FK at every sample
    /// gives (the same sample, the same bits), over random styles and windows, balls on
    /// the path and off it, and a non-finite style, on both example arms.
    #[test]
    fn affine_closest_equals_the_full_scan() {
        for arm in test_arms() {
            closest_equals_the_full_scan_on(&arm);
        }
    }

    fn closest_equals_the_full_scan_on(arm: &Arm) {
        let (dn, jn, steps) = (arm.dof(), 3, 300);
        let mut rnd = uniform(987);
        let (mut base, mut gain) = (
            vec![0.0; (steps + 1) * dn],
            vec![0.0; (steps + 1) * dn * jn],
        );
        let phase: Vec<f64> = (0..dn * (jn + 1)).map(|_| rnd() * 6.0).collect();
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            for d in 0..dn {
                base[k * dn + d] = 1.2 * (3.0 * t + phase[d]).sin();
                for j in 0..jn {
                    gain[(k * dn + d) * jn + j] =
                        0.4 * t * (5.0 * t + phase[dn + d * jn + j]).cos();
                }
            }
        }
        let a = AffineRollout {
            dofs: dn,
            styles: jn,
            steps,
            dt: 0.0025,
            base,
            gain,
        };
        let bounds = LimitBounds::new(&a, arm);
        let mut q = vec![0.0; dn];
        let full_scan = |s: &[f64], c: [f64; 3], k0: usize, k1: usize, q: &mut [f64]| {
            let mut full = (f64::INFINITY, k0, [f64::NAN; 3]);
            for k in k0..=k1.min(steps) {
                a.q_at(k, s, q);
                let (d2, p) = tip_dist2(arm, q, c);
                take_sample(&mut full, k, d2, p);
            }
            full
        };
        for case in 0..300 {
            let mut s: Vec<f64> = (0..jn).map(|_| rnd() * 4.0 - 2.0).collect();
            if case == 299 {
                s[1] = f64::NAN;
            }
            let k0 = (rnd() * 150.0) as usize;
            let k1 = if case % 3 == 0 {
                k0
            } else {
                (k0 + (rnd() * 200.0) as usize).min(steps + 5)
            };
            // a ball near the path at a random sample, or anywhere
            let km = k0 + (rnd() * (k1.min(steps) - k0) as f64) as usize;
            a.q_at(km.min(steps), &s, &mut q);
            let p = arm.fk(&q).tip;
            let off = if case % 2 == 0 { 0.01 } else { 0.5 };
            let c = [
                p[0] + off * (rnd() - 0.5),
                p[1] + off * (rnd() - 0.5),
                p[2] + off,
            ];
            // A search's sequence of styles on one memo: shrinking steps (the memo's
            // moved bounds), a large jump, a repeat, a non-finite style and back; then
            // another window and another ball (the memo starts over).
            let mut memo = ClosestMemo::default();
            let mut seq = vec![s.clone()];
            for i in 0..6 {
                let h = 0.3 / (1 << i) as f64;
                let last = seq.last().unwrap().clone();
                seq.push(last.iter().map(|v| v + h * (rnd() - 0.5)).collect());
            }
            seq.push(s.iter().map(|v| v + 1.5).collect());
            seq.push(seq.last().unwrap().clone());
            seq.push(vec![f64::INFINITY; jn]);
            seq.push(s.clone());
            // postures beyond the f32 prefilter's range (FK in f64), and back
            seq.push(s.iter().map(|v| v * 400.0 + 1.0).collect());
            seq.push(s.clone());
            for (i, st) in seq.iter().enumerate() {
                let full = full_scan(st, c, k0, k1, &mut q);
                let got = bounds.closest(arm, &a, st, c, (k0, k1), &mut memo);
                assert_eq!(
                    (got.0, got.1.to_bits()),
                    (full.1, full.0.to_bits()),
                    "case {case} step {i}"
                );
                assert_eq!(
                    got.2.map(f64::to_bits),
                    full.2.map(f64::to_bits),
                    "case {case} step {i}"
                );
            }
            // A window inside the memo's (a search seeded from a wider scan).
            let inner = (
                k0 + (k1.min(steps) - k0) / 4,
                k1.min(steps) - (k1.min(steps) - k0) / 4,
            );
            let st: Vec<f64> = s.iter().map(|v| v + 0.01).collect();
            let full = full_scan(&st, c, inner.0, inner.1, &mut q);
            let got = bounds.closest(arm, &a, &st, c, inner, &mut memo);
            assert_eq!(
                (got.0, got.1.to_bits()),
                (full.1, full.0.to_bits()),
                "case {case}, inner window"
            );
            let (k0b, k1b) = (k0 / 2, (k1 + 7).min(steps));
            let cb = [c[0] + 0.02, c[1], c[2] - 0.01];
            for (w, cc) in [((k0b, k1b), c), ((k0b, k1b), cb)] {
                let full = full_scan(&s, cc, w.0, w.1, &mut q);
                let got = bounds.closest(arm, &a, &s, cc, w, &mut memo);
                assert_eq!(
                    (got.0, got.1.to_bits()),
                    (full.1, full.0.to_bits()),
                    "case {case}"
                );
            }
        }
    }
}
