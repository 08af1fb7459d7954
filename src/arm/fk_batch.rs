//! f32 forward kinematics over lanes of configurations (structure of arrays), for the CPU
//! scoring backend: `L` configurations at once, every quantity an `[f32; L]`, so the
//! compiler keeps them in SIMD registers (AVX-512: `L = 16`).
//!
//! Same product as the f64 path and the shader (ARCHITECTURE.md, "Kinematics"):
//! `p <- p + R F_i.p`, `R <- (R F_i.R) Rz(q_i)`, elbow = `p` after `F_e`, tip = `p + R F_tip.p`.
//!
//! `cos`/`sin` come from [`sincos_lanes`], a branch-free polynomial: Cody-Waite reduction
//! by `pi/2` (`r = q - k pi/2`, `k = round(2q/pi)`, three-part `pi/2`), then the Cephes
//! minimax polynomials of `sin` and `cos` on `[-pi/4, pi/4]`, swapped and signed by `k mod 4`.
//! Absolute error <= 2e-7 for `|q| <= 100` (tested against f64); the shader uses WGSL's
//! `sin`/`cos`, which is why engines are compared to 1e-5, not bitwise.

use super::chain::ZChain;

/// An f32 copy of [`super::chain::Fixed`] (row-major rotation).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FixedF32 {
    /// Rotation, row-major.
    pub rot: [[f32; 3]; 3],
    /// Translation, metres.
    pub trans: [f32; 3],
}

/// An f32 copy of a [`ZChain`] (`n + 1` fixed transforms, the elbow joint).
#[derive(Clone, Debug, PartialEq)]
pub struct ZChainF32 {
    /// `F_0 .. F_{n-1}, F_tip` in f32.
    pub fixed: Vec<FixedF32>,
    /// Elbow joint index.
    pub elbow: usize,
}

impl ZChainF32 {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.fixed.len() - 1
    }
}

impl From<&ZChain> for ZChainF32 {
    fn from(z: &ZChain) -> Self {
        let fixed = z
            .fixed
            .iter()
            .map(|f| FixedF32 {
                rot: f.rot.map(|row| row.map(|v| v as f32)),
                trans: f.trans.map(|v| v as f32),
            })
            .collect();
        ZChainF32 {
            fixed,
            elbow: z.elbow,
        }
    }
}

const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;

/// `(sin q, cos q)` of one f32, by the same polynomial as [`sincos_lanes`].
#[inline(always)]
pub fn sincos_f32(q: f32) -> (f32, f32) {
    let k = (q * FRAC_2_PI).round_ties_even();
    let r = ((q - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * (-1.951_529_6e-4)));
    let c = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    let ki = k as i32;
    let (sw_s, sw_c) = if ki & 1 == 0 { (s, c) } else { (c, s) };
    let sin = if ki & 2 == 0 { sw_s } else { -sw_s };
    let cos = if ki.wrapping_add(1) & 2 == 0 {
        sw_c
    } else {
        -sw_c
    };
    (sin, cos)
}

/// `(sin, cos)` lane by lane.
#[inline(always)]
pub fn sincos_lanes<const L: usize>(q: &[f32; L]) -> ([f32; L], [f32; L]) {
    let mut s = [0.0f32; L];
    let mut c = [0.0f32; L];
    for l in 0..L {
        let (a, b) = sincos_f32(q[l]);
        s[l] = a;
        c[l] = b;
    }
    (s, c)
}

/// FK of `L` configurations: `q[d][l]` is joint `d` of configuration `l`
/// (`q.len() == chain.dof()`). Writes `elbow_out[axis][l]` and `tip_out[axis][l]`.
/// Panics if `q.len() != chain.dof()`.
///
/// The arithmetic order is the contract's (`R <- (R F.R) Rz(q)`, products summed left to
/// right); `engine::cpu` has a const-generic copy that must stay bitwise equal.
#[inline]
pub fn fk_lanes<const L: usize>(
    chain: &ZChainF32,
    q: &[[f32; L]],
    elbow_out: &mut [[f32; L]; 3],
    tip_out: &mut [[f32; L]; 3],
) {
    let n = chain.dof();
    assert_eq!(
        q.len(),
        n,
        "fk_lanes: expected {n} joint rows, got {}",
        q.len()
    );
    // r[row][col][lane]
    let mut r = [[[0.0f32; L]; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        row[i] = [1.0; L];
    }
    let mut p = [[0.0f32; L]; 3];
    for (i, f) in chain.fixed[..n].iter().enumerate() {
        // p += R F.p
        for row in 0..3 {
            for l in 0..L {
                p[row][l] += r[row][0][l] * f.trans[0]
                    + r[row][1][l] * f.trans[1]
                    + r[row][2][l] * f.trans[2];
            }
        }
        if i == chain.elbow {
            *elbow_out = p;
        }
        // R <- (R F.R) Rz(q), one row and lane at a time (same operations and order as the
        // contract; fused so that the row stays in registers).
        let (s, c) = sincos_lanes(&q[i]);
        for row in r.iter_mut() {
            for l in 0..L {
                let (r0, r1, r2) = (row[0][l], row[1][l], row[2][l]);
                let m0 = r0 * f.rot[0][0] + r1 * f.rot[1][0] + r2 * f.rot[2][0];
                let m1 = r0 * f.rot[0][1] + r1 * f.rot[1][1] + r2 * f.rot[2][1];
                let m2 = r0 * f.rot[0][2] + r1 * f.rot[1][2] + r2 * f.rot[2][2];
                row[0][l] = c[l] * m0 + s[l] * m1;
                row[1][l] = c[l] * m1 - s[l] * m0;
                row[2][l] = m2;
            }
        }
    }
    let t = chain.fixed[n].trans;
    for row in 0..3 {
        for l in 0..L {
            tip_out[row][l] =
                p[row][l] + r[row][0][l] * t[0] + r[row][1][l] * t[1] + r[row][2][l] * t[2];
        }
    }
}

/// Scalar f32 FK with the same arithmetic as [`fk_lanes`] (one lane): `(elbow, tip)`.
pub fn fk_f32(chain: &ZChainF32, q: &[f32]) -> ([f32; 3], [f32; 3]) {
    let rows: Vec<[f32; 1]> = q.iter().map(|&v| [v]).collect();
    let mut e = [[0.0f32; 1]; 3];
    let mut t = [[0.0f32; 1]; 3];
    fk_lanes::<1>(chain, &rows, &mut e, &mut t);
    ([e[0][0], e[1][0], e[2][0]], [t[0][0], t[1][0], t[2][0]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sincos_matches_f64() {
        let mut worst = 0.0f64;
        let mut x = -100.0f32;
        while x <= 100.0 {
            let (s, c) = sincos_f32(x);
            let xd = x as f64;
            worst = worst
                .max((s as f64 - xd.sin()).abs())
                .max((c as f64 - xd.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 2e-7, "worst sincos error {worst}");
    }
}
