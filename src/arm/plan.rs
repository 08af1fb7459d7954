//! The f32 copy of a z-form chain, and the structure of its fixed transforms.
//!
//! The lane FK ([`super::fk_lanes`](mod@super::fk_lanes)) and the shader read the chain in f32. Most URDF
//! chains have axis-aligned joints, so their fixed rotations `F.R` are signed
//! permutations and their offsets `F.p` lie on one axis or are zero. [`FkPlan`] finds
//! this structure once per chain:
//!
//! * rotation: `Identity`, `Perm { perm, sign }` (column `c` of `F.R` is
//!   `sign[c] e_{perm[c]}`: `R F.R` is a column shuffle with sign flips), or `Dense`;
//! * translation: `Zero`, `Axis(a)` (only component `a` is non-zero), or `Dense`.
//!
//! Skipping the exact zeros and ones changes no bit of a finite result (only the sign of
//! an exact zero may differ). [`chain_codes`] packs the same classification into the
//! shader's override constants `(ROT_A, ROT_B, TRANS)`: per frame 6 bits of rotation
//! code (`0` dense, `1` identity, `1 + 8 perm_index + sign_bits` for a permutation) and
//! 3 bits of translation code (`0` dense, `1` zero, `2 + a` on axis `a`); frames beyond
//! the ninth stay dense.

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

/// How one fixed rotation `F.R` multiplies (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RotKind {
    /// `F.R = I`.
    Identity,
    /// Column `c` of `F.R` is `sign[c] * e_{perm[c]}`.
    Perm {
        /// Row of the one non-zero entry of each column.
        perm: [usize; 3],
        /// Position of `perm` in the table of the six permutations (the lane FK
        /// dispatches on it to a shuffle with compile-time indices).
        index: usize,
        /// Its sign, `+1` or `-1`.
        sign: [f32; 3],
    },
    /// General rotation.
    Dense,
}

/// How one fixed translation `F.p` enters `p += R F.p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum TransKind {
    /// `F.p = 0`.
    Zero,
    /// Only component `a` is non-zero.
    Axis(usize),
    /// General.
    Dense,
}

/// The permutations of `0..3`, in the order of the shader's permutation index.
const PERMS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The chain with the structure of each fixed transform, found once per chain.
#[derive(Debug, Clone)]
pub struct FkPlan {
    /// The chain.
    pub(super) chain: ZChainF32,
    /// `F_i.R`'s structure, `n + 1` entries.
    pub(super) rot: Vec<RotKind>,
    /// `F_i.p`'s structure, `n + 1` entries.
    pub(super) trans: Vec<TransKind>,
}

fn rot_kind(rot: &[[f32; 3]; 3]) -> RotKind {
    let mut perm = [0usize; 3];
    let mut sign = [0.0f32; 3];
    for c in 0..3 {
        let mut nz = (0..3).filter(|&k| rot[k][c] != 0.0);
        let (Some(k), None) = (nz.next(), nz.next()) else {
            return RotKind::Dense;
        };
        if rot[k][c].abs() != 1.0 {
            return RotKind::Dense;
        }
        perm[c] = k;
        sign[c] = rot[k][c];
    }
    if perm[0] == perm[1] || perm[1] == perm[2] || perm[0] == perm[2] {
        RotKind::Dense
    } else if perm == [0, 1, 2] && sign == [1.0; 3] {
        RotKind::Identity
    } else {
        // a permutation of 0..3 (checked above) is always in PERMS
        let index = PERMS.iter().position(|p| *p == perm).unwrap_or(0);
        RotKind::Perm { perm, index, sign }
    }
}

fn trans_kind(trans: &[f32; 3]) -> TransKind {
    let mut nz = (0..3).filter(|&k| trans[k] != 0.0);
    match (nz.next(), nz.next()) {
        (None, _) => TransKind::Zero,
        (Some(a), None) => TransKind::Axis(a),
        _ => TransKind::Dense,
    }
}

impl FkPlan {
    /// Classifies every `F_i` of `chain`.
    pub fn new(chain: &ZChainF32) -> FkPlan {
        FkPlan {
            chain: chain.clone(),
            rot: chain.fixed.iter().map(|f| rot_kind(&f.rot)).collect(),
            trans: chain.fixed.iter().map(|f| trans_kind(&f.trans)).collect(),
        }
    }

    /// The plan that treats every transform as dense (the contract's arithmetic, every
    /// product term evaluated): the reference the structured plan is tested against.
    pub fn dense(chain: &ZChainF32) -> FkPlan {
        FkPlan {
            chain: chain.clone(),
            rot: vec![RotKind::Dense; chain.fixed.len()],
            trans: vec![TransKind::Dense; chain.fixed.len()],
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }
}

/// The structure codes of `chain` for the shader's override constants
/// `(ROT_A, ROT_B, TRANS)` (see the module docs and `shaders/rollout.wgsl`).
pub fn chain_codes(chain: &ZChainF32) -> (u32, u32, u32) {
    let plan = FkPlan::new(chain);
    let (mut rot_a, mut rot_b, mut trans) = (0u32, 0u32, 0u32);
    for (i, (r, t)) in plan.rot.iter().zip(&plan.trans).enumerate().take(9) {
        let rc = match r {
            RotKind::Dense => 0,
            RotKind::Identity => 1,
            RotKind::Perm { index, sign, .. } => {
                let pi = *index as u32;
                let sg = (0..3)
                    .filter(|&c| sign[c] < 0.0)
                    .map(|c| 1u32 << c)
                    .sum::<u32>();
                1 + 8 * pi + sg
            }
        };
        if i < 5 {
            rot_a |= rc << (6 * i);
        } else {
            rot_b |= rc << (6 * (i - 5));
        }
        let tc = match t {
            TransKind::Dense => 0,
            TransKind::Zero => 1,
            TransKind::Axis(a) => 2 + *a as u32,
        };
        trans |= tc << (3 * i);
    }
    (rot_a, rot_b, trans)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::arm::Arm;

    /// The built-in arm with general rotations and offsets in every frame.
    pub(crate) fn dense_chain() -> ZChainF32 {
        let mut dense = Arm::builtin().zchain_f32();
        for (i, f) in dense.fixed.iter_mut().enumerate() {
            let (a, b) = (0.3 + 0.2 * i as f32, -0.7 + 0.1 * i as f32);
            let (sa, ca, sb, cb) = (a.sin(), a.cos(), b.sin(), b.cos());
            // Rz(a) Rx(b)
            f.rot = [
                [ca, -sa * cb, sa * sb],
                [sa, ca * cb, -ca * sb],
                [0.0, sb, cb],
            ];
            f.trans = [0.05 * i as f32, -0.02, 0.1 + 0.01 * i as f32];
        }
        dense
    }

    #[test]
    fn structure_and_shader_codes() {
        let builtin = Arm::builtin().zchain_f32();
        let dense = dense_chain();
        assert_eq!(FkPlan::new(&dense).rot[1], RotKind::Dense);
        assert!(matches!(
            FkPlan::new(&builtin).rot[1],
            RotKind::Perm { .. } | RotKind::Identity
        ));
        // every frame of the built-in arm has a non-dense rotation and translation code
        let (ra, rb, tr) = chain_codes(&builtin);
        for i in 0..=builtin.dof() {
            let rc = if i < 5 {
                (ra >> (6 * i)) & 63
            } else {
                (rb >> (6 * (i - 5))) & 63
            };
            assert_ne!(rc, 0, "frame {i}");
            assert_ne!((tr >> (3 * i)) & 7, 0, "frame {i}");
        }
        assert_eq!(chain_codes(&dense), (0, 0, 0));
    }
}
