//! examples/leg3.urdf: the planar leg loads with `sdmp::arm::Arm`, and its FK is the
//! hand-computed planar FK of the file's comment.

use sdmp::arm::Arm;
use std::path::Path;

fn leg() -> Arm {
    Arm::from_urdf_file(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/leg3.urdf"),
        None,
        None,
    )
    .unwrap()
}

/// Knee, ankle and toe `[x, z]` by the planar FK of examples/leg3.urdf's comment.
fn planar(q: &[f64; 3]) -> [[f64; 2]; 3] {
    let (a1, a2) = (q[0], q[0] - q[1]);
    let a3 = a2 + q[2];
    let knee = [0.44 * a1.sin(), 0.93 - 0.44 * a1.cos()];
    let ankle = [knee[0] + 0.42 * a2.sin(), knee[1] - 0.42 * a2.cos()];
    let toe = [
        ankle[0] + 0.17 * a3.cos() + 0.07 * a3.sin(),
        ankle[1] + 0.17 * a3.sin() - 0.07 * a3.cos(),
    ];
    [knee, ankle, toe]
}

#[test]
fn leg3_loads_with_its_joints_limits_and_standing_posture() {
    let leg = leg();
    assert_eq!(leg.joint_names(), ["hip", "knee", "ankle"]);
    assert_eq!(leg.base_link(), "ground");
    assert_eq!(leg.tip_link(), "toe");
    assert_eq!(leg.elbow_joint(), 1, "the elbow point is the knee");
    assert_eq!(leg.limits(), [(-0.52, 2.0), (-0.09, 2.3), (-0.87, 0.52)]);
    assert_eq!(leg.velocity_limits(), [Some(12.0), Some(16.0), Some(12.0)]);
    // Standing: the knee 0.49 m, the ankle 0.07 m above the ground, the toe on it.
    let p = leg.fk(&[0.0; 3]);
    let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
    assert!(close(p.elbow, [0.0, 0.0, 0.49]), "{:?}", p.elbow);
    assert!(close(p.tip, [0.17, 0.0, 0.0]), "{:?}", p.tip);
    let ankle = leg.joint_frames(&[0.0; 3])[2].trans;
    assert!(close(ankle, [0.0, 0.0, 0.07]), "{ankle:?}");
}

#[test]
fn leg3_fk_matches_the_planar_fk() {
    let leg = leg();
    let mut worst = 0.0f64;
    for i in 0..200 {
        let f = i as f64 / 200.0;
        let q = [
            -0.5 + 2.4 * f,
            2.2 * ((7.0 * f).sin() * 0.5 + 0.5),
            -0.8 + 1.3 * ((3.0 * f).cos() * 0.5 + 0.5),
        ];
        let [knee, ankle, toe] = planar(&q);
        let p = leg.fk(&q);
        let a = leg.joint_frames(&q)[2].trans;
        for (lib, mine) in [(p.elbow, knee), (a, ankle), (p.tip, toe)] {
            worst = worst
                .max((lib[0] - mine[0]).abs())
                .max(lib[1].abs())
                .max((lib[2] - mine[1]).abs());
        }
    }
    assert!(worst < 1e-12, "worst FK difference {worst:e} m");
}
