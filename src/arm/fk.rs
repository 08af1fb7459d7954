//! f64 forward kinematics of a z-form chain (ARCHITECTURE.md, "Kinematics").
//!
//! Walks `T = F_0 Rz(q_0) ... F_{n-1} Rz(q_{n-1}) F_tip` as
//! `p <- p + R F_i.p`, `R <- R F_i.R Rz(q_i)`; the elbow point is `p` right after
//! `F_e` is applied (the elbow joint's origin), the tip is `p + R F_tip.p`.
//! `R Rz(q)` only mixes the first two columns of `R`:
//! `c0' = c c0 + s c1`, `c1' = -s c0 + c c1`.
//!
//! `sin`/`cos` are `f64::sin_cos`: this is the reference the f32 paths are measured
//! against.

use super::chain::{Fixed, ZChain};

/// Elbow and tip positions (metres, base frame).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ArmPose {
    /// Origin of the elbow joint.
    pub elbow: [f64; 3],
    /// Origin of the tip link (racket / hand centre).
    pub tip: [f64; 3],
}

/// Column-major 3x3 rotation (`c[col][row]`), convenient for `R Rz(q)`.
type Cols = [[f64; 3]; 3];

#[inline(always)]
fn rot_mul(r: &Cols, f: &[[f64; 3]; 3]) -> Cols {
    // (R F)[:, j] = sum_k R[:, k] F[k][j]
    let mut out = [[0.0; 3]; 3];
    for j in 0..3 {
        for i in 0..3 {
            out[j][i] = r[0][i] * f[0][j] + r[1][i] * f[1][j] + r[2][i] * f[2][j];
        }
    }
    out
}

#[inline(always)]
fn rot_vec(r: &Cols, v: &[f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2];
    }
    out
}

#[inline(always)]
fn rot_z(r: &mut Cols, q: f64) {
    let (s, c) = q.sin_cos();
    let c0 = r[0];
    let c1 = r[1];
    for i in 0..3 {
        r[0][i] = c * c0[i] + s * c1[i];
        r[1][i] = c * c1[i] - s * c0[i];
    }
}

/// Visits the frame after each `F_i Rz(q_i)` (rotation columns, origin), then returns the tip.
#[inline(always)]
fn walk(chain: &ZChain, q: &[f64], mut visit: impl FnMut(usize, &Cols, &[f64; 3])) -> [f64; 3] {
    let n = chain.dof();
    assert_eq!(q.len(), n, "fk: expected {n} joint values, got {}", q.len());
    let mut r: Cols = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut p = [0.0; 3];
    for (i, f) in chain.fixed[..n].iter().enumerate() {
        let d = rot_vec(&r, &f.trans);
        p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
        r = rot_mul(&r, &f.rot);
        rot_z(&mut r, q[i]);
        visit(i, &r, &p);
    }
    let d = rot_vec(&r, &chain.fixed[n].trans);
    [p[0] + d[0], p[1] + d[1], p[2] + d[2]]
}

/// Elbow and tip positions at `q`. Panics if `q.len() != chain.dof()`
/// (callers validate dimensions once, at the edge).
///
/// Same product as [`joint_frames`], evaluated as `R <- R (F_i.R Rz(q_i))` (the bracket
/// does not depend on `R`, which shortens the dependency chain), starting from `R = F_0.R Rz(q_0)`
/// and ending with `p_tip = p + R (F.R Rz(q) F_tip.p)` for the last joint.
#[inline]
pub fn fk(chain: &ZChain, q: &[f64]) -> ArmPose {
    let n = chain.dof();
    assert_eq!(q.len(), n, "fk: expected {n} joint values, got {}", q.len());
    fk_body(chain, n, |i| q[i].sin_cos())
}

#[inline(always)]
fn fk_body(chain: &ZChain, n: usize, sc: impl Fn(usize) -> (f64, f64)) -> ArmPose {
    let tip_t = chain.fixed[n].trans;
    let mut elbow = [0.0; 3];
    let mut r: Cols = [[0.0; 3]; 3];
    let mut p = [0.0; 3];
    for (i, f) in chain.fixed[..n].iter().enumerate() {
        if i == 0 {
            p = f.trans;
        } else {
            let d = rot_vec(&r, &f.trans);
            p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
        }
        if i == chain.elbow {
            elbow = p;
        }
        let (s, c) = sc(i);
        // M = F.R Rz(q), column-major
        let fr = &f.rot;
        let m: Cols = [
            [
                c * fr[0][0] + s * fr[0][1],
                c * fr[1][0] + s * fr[1][1],
                c * fr[2][0] + s * fr[2][1],
            ],
            [
                c * fr[0][1] - s * fr[0][0],
                c * fr[1][1] - s * fr[1][0],
                c * fr[2][1] - s * fr[2][0],
            ],
            [fr[0][2], fr[1][2], fr[2][2]],
        ];
        if i + 1 == n {
            let v = rot_vec(&m, &tip_t);
            let d = if i == 0 { v } else { rot_vec(&r, &v) };
            return ArmPose {
                elbow,
                tip: [p[0] + d[0], p[1] + d[1], p[2] + d[2]],
            };
        }
        r = if i == 0 { m } else { cols_mul(&r, &m) };
    }
    unreachable!("a chain has at least one joint")
}

#[inline(always)]
fn cols_mul(a: &Cols, b: &Cols) -> Cols {
    // (A B)[:, j] = sum_k A[:, k] B[k][j] with B column-major: B[k][j] = b[j][k]
    let mut out = [[0.0; 3]; 3];
    for j in 0..3 {
        for i in 0..3 {
            out[j][i] = a[0][i] * b[j][0] + a[1][i] * b[j][1] + a[2][i] * b[j][2];
        }
    }
    out
}

/// The z-form frame after every joint (`Z_i = F_0 Rz(q_0) ... F_i Rz(q_i)`) followed by the
/// tip frame (`Z_{n-1} F_tip`): `n + 1` transforms.
pub fn joint_frames(chain: &ZChain, q: &[f64]) -> Vec<Fixed> {
    let n = chain.dof();
    let mut out = Vec::with_capacity(n + 1);
    walk(chain, q, |_, r, p| {
        out.push(Fixed {
            rot: cols_to_rows(r),
            trans: *p,
        });
    });
    let last = out[n - 1];
    out.push(last.then(&chain.fixed[n]));
    out
}

fn cols_to_rows(c: &Cols) -> [[f64; 3]; 3] {
    [
        [c[0][0], c[1][0], c[2][0]],
        [c[0][1], c[1][1], c[2][1]],
        [c[0][2], c[1][2], c[2][2]],
    ]
}
