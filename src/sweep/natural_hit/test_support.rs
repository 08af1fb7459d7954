//! Helpers of the natural-hit unit tests: a seeded uniform generator and the example arms.

use crate::arm::Arm;

/// A uniform draw in `[0, 1)` from a 64-bit LCG seeded with `seed`.
pub(super) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The built-in 4-DoF arm and the 7-DoF example arm.
pub(super) fn test_arms() -> Vec<Arm> {
    let urdf = include_str!("../../../examples/arm7.urdf");
    vec![
        Arm::builtin(),
        Arm::from_urdf_str(urdf, None, None).expect("examples/arm7.urdf"),
    ]
}
