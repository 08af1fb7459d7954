//! examples/leg3.urdf's planar forward kinematics, written from the numbers in the URDF's
//! comment (not the library's FK): the tests' independent re-measure of a leg's points.

/// Knee, ankle, toe, heel `[x, z]` (m, the base frame) of posture `q` = (hip, knee, ankle).
pub fn planar(q: &[f64]) -> [[f64; 2]; 4] {
    let (a1, a2) = (q[0], q[0] - q[1]);
    let a3 = a2 + q[2];
    let knee = [0.44 * a1.sin(), 0.93 - 0.44 * a1.cos()];
    let ankle = [knee[0] + 0.42 * a2.sin(), knee[1] - 0.42 * a2.cos()];
    let (s, c) = a3.sin_cos();
    let on = |f: [f64; 2]| {
        [
            ankle[0] + f[0] * c - f[1] * s,
            ankle[1] + f[0] * s + f[1] * c,
        ]
    };
    [knee, ankle, on([0.17, -0.07]), on([-0.05, -0.07])]
}
