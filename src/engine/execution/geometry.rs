//! The f32 body frames of a posture and the closest pair / closest link of its shapes,
//! one rollout at a time, in the operations and order that `shaders/rollout.wgsl`
//! writes (`EXEC`): the CPU lanes call these per lane, the shader transcribes them.
//!
//! Body frames (body `0` the base: identity; body `j + 1` the frame after joint `j`), with
//! `F_j` the f32 chain, `(s_j, c_j)` = [`crate::arm::fk_lanes::sincos`]`(q_j)` and
//! `dot(u, v) = (u0 v0 + u1 v1) + u2 v2`:
//!
//! ```text
//! j = 0:   p = F_0.p,                 M = F_0.R
//! j >= 1:  p = p + (dot(R_0, t), dot(R_1, t), dot(R_2, t)),  t = F_j.p
//!          M_r = (R_r0 F_j.R_0 + R_r1 F_j.R_1) + R_r2 F_j.R_2      (row r, F's rows)
//! R_r = (c M_r0 + s M_r1,  c M_r1 - s M_r0,  M_r2)
//! ```
//!
//! A shape point `u` of body `b` is placed at `w_r = dot(R_r, u) + p_r` (body 0: `u`
//! itself). Distances: [`crate::arm::collision::distance_f32`].

use crate::arm::collision::distance_f32 as df;
use crate::arm::collision::Shape;
use crate::arm::plan::ZChainF32;
use crate::engine::problem::MAX_DOFS;

use super::UNSET;

/// A sphere (`kind = 0`, centre `a`) or capsule (`kind = 1`, segment `a..b`) in its body
/// frame, f32 (32 bytes, also the shader's layout).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShapeF32 {
    /// One end (sphere: the centre).
    pub a: [f32; 3],
    /// Radius, m.
    pub radius: f32,
    /// The other end (sphere: the centre again).
    pub b: [f32; 3],
    /// 0 sphere, 1 capsule.
    pub kind: u32,
}

impl ShapeF32 {
    /// The f32 copy of a body-frame [`Shape`].
    pub fn from_shape(s: &Shape) -> ShapeF32 {
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        match *s {
            Shape::Sphere { center, radius } => ShapeF32 {
                a: f(center),
                radius: radius as f32,
                b: f(center),
                kind: 0,
            },
            Shape::Capsule { a, b, radius } => ShapeF32 {
                a: f(a),
                radius: radius as f32,
                b: f(b),
                kind: 1,
            },
        }
    }
}

/// Rotation rows and origin of every body, one posture (`rot[0]`, `p[0]`: the base).
#[derive(Debug, Clone, Copy)]
pub struct BodyFrames {
    /// Rows of each body's rotation.
    pub rot: [[[f32; 3]; 3]; MAX_DOFS + 1],
    /// Each body's origin.
    pub p: [[f32; 3]; MAX_DOFS + 1],
}

#[inline(always)]
fn dot(u: [f32; 3], v: [f32; 3]) -> f32 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

impl BodyFrames {
    /// The body frames of a posture from the joints' `(sin, cos)` (module docs).
    pub fn new(chain: &ZChainF32, sc: &[(f32, f32)]) -> BodyFrames {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut out = BodyFrames {
            rot: [id; MAX_DOFS + 1],
            p: [[0.0; 3]; MAX_DOFS + 1],
        };
        let mut r = id;
        let mut p = [0.0f32; 3];
        for (j, &(s, c)) in sc.iter().enumerate() {
            let f = &chain.fixed[j];
            let m = if j == 0 {
                p = f.trans;
                f.rot
            } else {
                let t = f.trans;
                p = [
                    p[0] + dot(r[0], t),
                    p[1] + dot(r[1], t),
                    p[2] + dot(r[2], t),
                ];
                std::array::from_fn(|row| {
                    let x = r[row];
                    std::array::from_fn(|col| {
                        x[0] * f.rot[0][col] + x[1] * f.rot[1][col] + x[2] * f.rot[2][col]
                    })
                })
            };
            r = m.map(|mr| [c * mr[0] + s * mr[1], c * mr[1] - s * mr[0], mr[2]]);
            out.rot[j + 1] = r;
            out.p[j + 1] = p;
        }
        out
    }

    /// Point `u` of body `b` in the base frame.
    #[inline(always)]
    pub fn place(&self, b: usize, u: [f32; 3]) -> [f32; 3] {
        if b == 0 {
            return u;
        }
        let (r, p) = (&self.rot[b], &self.p[b]);
        [
            dot(r[0], u) + p[0],
            dot(r[1], u) + p[1],
            dot(r[2], u) + p[2],
        ]
    }
}

/// A placed shape: ends `a`, `b` (equal for a sphere), radius, kind.
#[derive(Debug, Clone, Copy, Default)]
pub struct Placed {
    a: [f32; 3],
    b: [f32; 3],
    r: f32,
    kind: u32,
}

/// Places every shape of links `ranges` (`(start, end, body)`) into `out`.
pub fn place_all(
    frames: &BodyFrames,
    shapes: &[super::ShapeF32],
    ranges: &[(u32, u32, u32)],
    out: &mut [Placed],
) {
    for &(s0, s1, body) in ranges {
        for i in s0 as usize..s1 as usize {
            let sh = &shapes[i];
            out[i] = Placed {
                a: frames.place(body as usize, sh.a),
                b: frames.place(body as usize, sh.b),
                r: sh.radius,
                kind: sh.kind,
            };
        }
    }
}

/// Signed distance of two placed shapes (sphere-sphere, sphere-capsule, capsule-capsule).
#[inline]
pub fn pair_distance(u: &Placed, v: &Placed) -> f32 {
    match (u.kind, v.kind) {
        (0, 0) => df::sphere_sphere(u.a, u.r, v.a, v.r),
        (0, _) => df::sphere_capsule(u.a, u.r, v.a, v.b, v.r),
        (_, 0) => df::sphere_capsule(v.a, v.r, u.a, u.b, u.r),
        _ => df::capsule_capsule(u.a, u.b, u.r, v.a, v.b, v.r),
    }
}

/// Signed distance of a placed shape to the box `[lo, hi]`.
#[inline]
pub fn box_distance(u: &Placed, lo: [f32; 3], hi: [f32; 3]) -> f32 {
    if u.kind == 0 {
        df::sphere_box(u.a, u.r, lo, hi)
    } else {
        df::capsule_box(u.a, u.b, u.r, lo, hi)
    }
}

/// The closest checked pair of one posture: `(distance, pair index)`, the first strict
/// minimum over pairs and shapes in order (`(UNSET, u32::MAX)` when none).
pub fn closest_pair(
    placed: &[Placed],
    ranges: &[(u32, u32, u32)],
    pairs: &[(u32, u32)],
) -> (f32, u32) {
    let mut best = (UNSET, u32::MAX);
    for (pi, &(a, b)) in pairs.iter().enumerate() {
        let (ra, rb) = (ranges[a as usize], ranges[b as usize]);
        for u in &placed[ra.0 as usize..ra.1 as usize] {
            for v in &placed[rb.0 as usize..rb.1 as usize] {
                let d = pair_distance(u, v);
                if d < best.0 {
                    best = (d, pi as u32);
                }
            }
        }
    }
    best
}

/// The moving link closest to the box `[lo, hi]`: `(distance, link)` (first strict
/// minimum; `(UNSET, u32::MAX)` when no moving link has a shape).
pub fn closest_link(
    placed: &[Placed],
    ranges: &[(u32, u32, u32)],
    lo: [f32; 3],
    hi: [f32; 3],
) -> (f32, u32) {
    let mut best = (UNSET, u32::MAX);
    for (li, &(s0, s1, body)) in ranges.iter().enumerate() {
        if body == 0 {
            continue;
        }
        for u in &placed[s0 as usize..s1 as usize] {
            let d = box_distance(u, lo, hi);
            if d < best.0 {
                best = (d, li as u32);
            }
        }
    }
    best
}
