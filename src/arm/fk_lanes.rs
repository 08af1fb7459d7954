//! f32 forward kinematics of [`LANES`] configurations at once (structure of arrays), for
//! the CPU scoring engine: every quantity is one `wide::f32x16`, lane = configuration.
//!
//! Same product as the f64 path and the shader (ARCHITECTURE.md, "Kinematics"):
//! `p <- p + R F_i.p`, `R <- (R F_i.R) Rz(q_i)`, elbow = `p` after `F_e`,
//! tip = `p + R F_tip.p`, with `R Rz(q)` mixing the first two columns:
//! `c0' = c c0 + s c1`, `c1' = c c1 - s c0`.
//!
//! Restructured for speed, bit for bit the same result: the chain's structure
//! ([`FkPlan`]) skips exact zeros and ones, the joint count is a constant (the chain
//! unrolls and `R`, `p` stay in registers) and joint 0 starts from `R = I` without
//! multiplying by it. The dense plan ([`FkPlan::dense`]) evaluates every term and is the
//! reference the test below compares with, bitwise.
//!
//! `cos`/`sin` come from [`sincos`], the one f32 sine/cosine of the crate, branch-free:
//! Cody-Waite reduction by `pi/2` (`k = round(2q/pi)`, `r = q - k pi/2` with a three-part
//! `pi/2`), the Cephes minimax polynomials of `sin` and `cos` on `[-pi/4, pi/4]`, swapped
//! and signed by `k mod 4` (computed in f32, so the whole step vectorises). Absolute error
//! <= 2e-7 for `|q| <= 100` (tested against f64). The shader computes the same polynomial
//! with the same f32 operations in the same order (its `sincos`), not WGSL's own
//! `sin`/`cos`, so on lavapipe (no FMA contraction) the GPU's FK is this one, bit for bit.

#![allow(clippy::needless_range_loop)] // row loops index several arrays in lockstep

use super::plan::{FkPlan, RotKind, TransKind, ZChainF32};

/// Configurations per call (one AVX-512 register of f32).
pub const LANES: usize = 16;

/// One quantity for every lane.
pub type Lanes = [f32; LANES];

type W = wide::f32x16;

const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;

/// `(sin q, cos q)` on every lane (see the module docs).
#[inline(always)]
pub fn sincos(x: wide::f32x16) -> (wide::f32x16, wide::f32x16) {
    let k = (x * W::splat(FRAC_2_PI)).round_ties_even();
    let r = ((x - k * W::splat(PIO2_1)) - k * W::splat(PIO2_2)) - k * W::splat(PIO2_3);
    let z = r * r;
    let s = r + r
        * z
        * (W::splat(-1.666_665_5e-1)
            + z * (W::splat(8.332_161e-3) + z * W::splat(-1.951_529_6e-4)));
    let c = W::splat(1.0) - W::splat(0.5) * z
        + z * z
            * (W::splat(4.166_664_6e-2)
                + z * (W::splat(-1.388_731_6e-3) + z * W::splat(2.443_315_7e-5)));
    let kq = k - W::splat(4.0) * (k * W::splat(0.25)).floor(); // k mod 4 in {0, 1, 2, 3}
    let is1 = kq.simd_eq(W::splat(1.0));
    let is2 = kq.simd_eq(W::splat(2.0));
    let is3 = kq.simd_eq(W::splat(3.0));
    let odd = is1 | is3;
    let ss = odd.bitselect(c, s);
    let cc = odd.bitselect(s, c);
    let sin = (is2 | is3).bitselect(-ss, ss);
    let cos = (is1 | is2).bitselect(-cc, cc);
    (sin, cos)
}

/// `p += R[.][A] t_A` (one non-zero offset component, compile-time column `A`).
#[inline(always)]
fn add_axis<const A: usize>(p: &mut [W; 3], r: &[[W; 3]; 3], ta: W) {
    for row in 0..3 {
        p[row] += r[row][A] * ta;
    }
}

/// `p + R t` with `t`'s structure (same sums as the dense form, zero terms skipped).
/// Joint offsets sum `p + (R t)`, the tip `((p + r0 t0) + r1 t1) + r2 t2` (`tip_order`);
/// both agree whenever at most one term is non-zero. The axis is dispatched once per
/// call to code with a compile-time column (no indexing of `R` by a run-time value,
/// which would push `R` out of the registers).
#[inline(always)]
fn add_rt(p: &mut [W; 3], r: &[[W; 3]; 3], t: [f32; 3], kind: TransKind, tip_order: bool) {
    match kind {
        TransKind::Zero => {}
        TransKind::Axis(a) => {
            let ta = W::splat(t[a]);
            match a {
                0 => add_axis::<0>(p, r, ta),
                1 => add_axis::<1>(p, r, ta),
                _ => add_axis::<2>(p, r, ta),
            }
        }
        TransKind::Dense => {
            let t = t.map(W::splat);
            for row in 0..3 {
                if tip_order {
                    p[row] = p[row] + r[row][0] * t[0] + r[row][1] * t[1] + r[row][2] * t[2];
                } else {
                    p[row] += r[row][0] * t[0] + r[row][1] * t[1] + r[row][2] * t[2];
                }
            }
        }
    }
}

/// `M[.][c] = +-R[.][P_c]` with compile-time columns `(A, B, C)` and sign masks (`-0.0`
/// flips the sign bit: the same bits as negation).
#[inline(always)]
fn perm_cols<const A: usize, const B: usize, const C: usize>(
    r: &[[W; 3]; 3],
    mask: &[W; 3],
    m: &mut [[W; 3]; 3],
) {
    for row in 0..3 {
        m[row] = [
            r[row][A] ^ mask[0],
            r[row][B] ^ mask[1],
            r[row][C] ^ mask[2],
        ];
    }
}

/// `M = R F.R` with `F.R`'s structure; a permutation is dispatched once per call to a
/// shuffle with compile-time columns.
#[inline(always)]
fn mul_rot(r: &[[W; 3]; 3], rot: &[[f32; 3]; 3], kind: RotKind, m: &mut [[W; 3]; 3]) {
    match kind {
        RotKind::Identity => *m = *r,
        RotKind::Perm { index, sign, .. } => {
            let mask = sign.map(|s| W::splat(if s < 0.0 { -0.0 } else { 0.0 }));
            // the order of plan::PERMS
            match index {
                0 => perm_cols::<0, 1, 2>(r, &mask, m),
                1 => perm_cols::<0, 2, 1>(r, &mask, m),
                2 => perm_cols::<1, 0, 2>(r, &mask, m),
                3 => perm_cols::<1, 2, 0>(r, &mask, m),
                4 => perm_cols::<2, 0, 1>(r, &mask, m),
                _ => perm_cols::<2, 1, 0>(r, &mask, m),
            }
        }
        RotKind::Dense => {
            for row in 0..3 {
                for col in 0..3 {
                    m[row][col] = r[row][0] * W::splat(rot[0][col])
                        + r[row][1] * W::splat(rot[1][col])
                        + r[row][2] * W::splat(rot[2][col]);
                }
            }
        }
    }
}

/// The walk over `n` joints; inlined into [`fk_fixed`] with a constant `n`.
#[inline(always)]
fn walk(plan: &FkPlan, n: usize, q: &[Lanes]) -> Frame {
    let f = &plan.chain.fixed;
    let zero = W::splat(0.0);
    let mut r = [[zero; 3]; 3];
    let mut p = [zero; 3];
    let mut el = [zero; 3];
    // The joints' sines and cosines first: independent of each other and of the chain,
    // they overlap in the pipeline instead of waiting on the rotation chain.
    let mut sc = [(zero, zero); 8];
    if n <= 8 {
        for i in 0..n {
            sc[i] = sincos(W::from(q[i]));
        }
    }
    for i in 0..n {
        let fi = &f[i];
        let mut m = [[zero; 3]; 3];
        if i == 0 {
            // R = I: p = F.p and M = F.R (what 1 * t0 + 0 * t1 + 0 * t2 gives for finite t)
            p = fi.trans.map(W::splat);
            for row in 0..3 {
                m[row] = fi.rot[row].map(W::splat);
            }
        } else {
            add_rt(&mut p, &r, fi.trans, plan.trans[i], false);
            mul_rot(&r, &fi.rot, plan.rot[i], &mut m);
        }
        if i == plan.chain.elbow {
            el = p;
        }
        let (s, c) = if n <= 8 { sc[i] } else { sincos(W::from(q[i])) };
        for row in 0..3 {
            let (a, b) = (m[row][0], m[row][1]);
            r[row] = [c * a + s * b, c * b - s * a, m[row][2]];
        }
    }
    add_rt(&mut p, &r, f[n].trans, plan.trans[n], true);
    (el, p, r)
}

/// `(elbow, tip, R)`: `R` (rows) is the rotation right after the last joint, before the
/// tip frame's fixed rotation.
type Frame = ([W; 3], [W; 3], [[W; 3]; 3]);

#[inline(always)]
fn fk_fixed<const N: usize>(plan: &FkPlan, q: &[Lanes]) -> Frame {
    walk(plan, N, q)
}

/// Elbow and tip of [`LANES`] postures: `q[d][lane]` is joint `d` of configuration
/// `lane`; writes `elbow[axis][lane]` and `tip[axis][lane]`. Panics if
/// `q.len() != plan.dof()` (callers validate dimensions once, at the edge).
#[inline]
pub fn fk_lanes(plan: &FkPlan, q: &[Lanes], elbow: &mut [Lanes; 3], tip: &mut [Lanes; 3]) {
    let (e, t) = fk_lanes_simd(plan, q);
    for row in 0..3 {
        elbow[row] = e[row].to_array();
        tip[row] = t[row].to_array();
    }
}

/// [`fk_lanes`] returning `(elbow, tip)` as SIMD vectors (one per axis, lane =
/// configuration), so that a caller's scoring stays in registers. Panics if
/// `q.len() != plan.dof()`.
#[inline(always)]
pub fn fk_lanes_simd(plan: &FkPlan, q: &[Lanes]) -> ([W; 3], [W; 3]) {
    let (e, t, _) = fk_lanes_rot_simd(plan, q);
    (e, t)
}

/// [`fk_lanes_simd`] that also returns the rows of the rotation `R_{n-1}` right after
/// the last joint (the tip frame is `R_{n-1} F_tip.R`): `(elbow, tip, [row0, row1,
/// row2])`, `R[row][col]` one SIMD vector per entry. The elbow and tip are bit for bit
/// those of [`fk_lanes_simd`] (the same walk; the rows are what it drops). Panics if
/// `q.len() != plan.dof()`.
#[inline(always)]
pub fn fk_lanes_rot_simd(plan: &FkPlan, q: &[Lanes]) -> ([W; 3], [W; 3], [[W; 3]; 3]) {
    let n = plan.dof();
    assert_eq!(
        q.len(),
        n,
        "fk_lanes: expected {n} joint rows, got {}",
        q.len()
    );
    match n {
        1 => fk_fixed::<1>(plan, q),
        2 => fk_fixed::<2>(plan, q),
        3 => fk_fixed::<3>(plan, q),
        4 => fk_fixed::<4>(plan, q),
        5 => fk_fixed::<5>(plan, q),
        6 => fk_fixed::<6>(plan, q),
        7 => fk_fixed::<7>(plan, q),
        8 => fk_fixed::<8>(plan, q),
        _ => walk_any(plan, q),
    }
}

/// Chains of more than 8 joints (not unrolled; kept out of line so that the unrolled
/// cases stay small enough to inline into the scoring loop).
#[inline(never)]
fn walk_any(plan: &FkPlan, q: &[Lanes]) -> Frame {
    walk(plan, plan.dof(), q)
}

/// One configuration through [`fk_lanes`] (every lane the same): `(elbow, tip)`.
/// Panics if `q.len() != chain.dof()`.
pub fn fk_f32(chain: &ZChainF32, q: &[f32]) -> ([f32; 3], [f32; 3]) {
    let rows: Vec<Lanes> = q.iter().map(|&v| [v; LANES]).collect();
    let mut e = [[0.0f32; LANES]; 3];
    let mut t = [[0.0f32; LANES]; 3];
    fk_lanes(&FkPlan::new(chain), &rows, &mut e, &mut t);
    ([e[0][0], e[1][0], e[2][0]], [t[0][0], t[1][0], t[2][0]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::plan::tests::dense_chain;
    use crate::arm::Arm;

    #[test]
    fn sincos_matches_f64() {
        let mut worst = 0.0f64;
        let mut x = -100.0f32;
        while x <= 100.0 {
            let xs: Lanes = std::array::from_fn(|l| x + l as f32 * 0.000_731);
            let (s, c) = sincos(W::from(xs));
            for (l, (s, c)) in s.to_array().into_iter().zip(c.to_array()).enumerate() {
                let xd = xs[l] as f64;
                worst = worst
                    .max((s as f64 - xd.sin()).abs())
                    .max((c as f64 - xd.cos()).abs());
            }
            x += 16.0 * 0.000_731;
        }
        assert!(worst < 2e-7, "worst sincos error {worst}");
    }

    #[test]
    fn structured_plan_is_bitwise_the_dense_one() {
        // the built-in arm (signed-permutation frames, one-axis offsets), a chain with
        // general rotations and offsets, and a 10-joint chain (the non-unrolled walk)
        let builtin = Arm::builtin().zchain_f32();
        let mut long = builtin.clone();
        let tip = long.fixed.pop().expect("tip frame");
        let joints = long.fixed.clone();
        while long.fixed.len() < 10 {
            long.fixed.extend_from_slice(&joints);
        }
        long.fixed.truncate(10);
        long.fixed.push(tip);
        for chain in [builtin, dense_chain(), long] {
            let (fast, dense) = (FkPlan::new(&chain), FkPlan::dense(&chain));
            let n = chain.dof();
            for b in 0..200 {
                let q: Vec<Lanes> = (0..n)
                    .map(|d| {
                        std::array::from_fn(|l| {
                            ((b * 16 + l) as f32 * 0.173 + d as f32 * 1.1).sin() * (3.0 + b as f32)
                        })
                    })
                    .collect();
                let mut out = [[[0.0; LANES]; 3]; 4];
                let [e1, t1, e2, t2] = &mut out;
                fk_lanes(&dense, &q, e1, t1);
                fk_lanes(&fast, &q, e2, t2);
                for a in 0..3 {
                    for l in 0..LANES {
                        let (e1, e2, t1, t2) = (e1[a][l], e2[a][l], t1[a][l], t2[a][l]);
                        assert_eq!(e1.to_bits(), e2.to_bits(), "elbow {a} lane {l} block {b}");
                        assert_eq!(t1.to_bits(), t2.to_bits(), "tip {a} lane {l} block {b}");
                    }
                }
            }
        }
    }
}
