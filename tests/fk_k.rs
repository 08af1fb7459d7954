//! FK of the z-form chain against an independent implementation, the `k` crate (which
//! walks the URDF tree with its own joint model; it is built on an older nalgebra, so
//! numbers are compared, not types). Three URDFs: the built-in arm4, a Panda-like 7-DoF
//! arm (all axes z, frames turned by rpy) and a synthetic 7-DoF arm with x/y/-y/-z/tilted
//! unnormalised axes, a continuous joint, fixed joints and a side branch.

use sdmp::arm::{fk_lanes, Arm, FkPlan};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

struct Xs(u64);
impl Xs {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_q(arm: &Arm, rng: &mut Xs) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|&(lo, hi)| {
            let (lo, hi) = if lo.is_finite() {
                (lo, hi)
            } else {
                (-4.0, 4.0)
            };
            lo + (hi - lo) * rng.next()
        })
        .collect()
}

/// Compares every link frame and the tip of `arm` with `k` on 200 random postures.
fn compare_with_k(path: &str, arm: &Arm) {
    let chain = k::Chain::<f64>::from_urdf_file(path).expect("k loads the URDF");
    let k_names: Vec<String> = chain
        .iter_joints()
        .filter(|j| j.is_movable())
        .map(|j| j.name.clone())
        .collect();
    assert_eq!(
        k_names.len(),
        arm.dof(),
        "{path}: same number of movable joints"
    );
    let mut rng = Xs(0x9e37_79b9_7f4a_7c15);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let q = random_q(arm, &mut rng);
        let kq: Vec<f64> = k_names
            .iter()
            .map(|n| q[arm.joint_names().iter().position(|a| a == n).unwrap()])
            .collect();
        chain.set_joint_positions_unchecked(&kq);
        chain.update_transforms();
        let frames = arm.frames(&q);
        for (name, f) in arm.link_names().iter().zip(&frames) {
            let kt = match chain.find_link(name) {
                Some(node) => node.world_transform().unwrap(),
                None => continue, // the root link: identity in both
            };
            let (t, kt_t) = (f.translation.vector, kt.translation.vector);
            let (r, kr) = (
                f.rotation.to_rotation_matrix(),
                kt.rotation.to_rotation_matrix(),
            );
            for i in 0..3 {
                worst = worst.max((t[i] - kt_t[i]).abs());
                for j in 0..3 {
                    worst = worst.max((r[(i, j)] - kr[(i, j)]).abs());
                }
            }
        }
        let tip = arm.fk(&q).tip;
        let kt = chain
            .find_link(arm.tip_link())
            .unwrap()
            .world_transform()
            .unwrap()
            .translation
            .vector;
        for i in 0..3 {
            worst = worst.max((tip[i] - kt[i]).abs());
        }
        // The elbow point is the elbow joint's origin = its child link's origin.
        let elbow_joint = &arm.joint_names()[arm.elbow_joint()];
        let ke = chain
            .find(elbow_joint)
            .unwrap()
            .world_transform()
            .unwrap()
            .translation
            .vector;
        let e = arm.fk(&q).elbow;
        for i in 0..3 {
            worst = worst.max((e[i] - ke[i]).abs());
        }
    }
    // Both are f64 products of a handful of rotations: agreement to round-off.
    assert!(worst < 1e-12, "{path}: worst difference to k {worst:e}");
}

#[test]
fn builtin_arm4_matches_k() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/arm4.urdf");
    let arm = Arm::from_urdf_file(path, None, None).unwrap();
    assert_eq!(
        arm.joint_names(),
        [
            "shoulder_flexion",
            "shoulder_abduction",
            "shoulder_rotation",
            "elbow"
        ]
    );
    assert_eq!(arm.tip_link(), "racket");
    compare_with_k(path, &arm);
    // builtin() is the same chain.
    assert_eq!(Arm::builtin().zchain(), arm.zchain());
}

#[test]
fn panda_7dof_matches_k() {
    let path = format!("{DATA}/panda.urdf");
    let arm = Arm::from_urdf_file(&path, None, None).unwrap();
    assert_eq!(arm.dof(), 7);
    assert_eq!(arm.tip_link(), "panda_hand");
    assert_eq!(arm.elbow_joint(), 3);
    compare_with_k(&path, &arm);
}

#[test]
fn mixed_axes_7dof_with_branch_matches_k() {
    let path = format!("{DATA}/mixed7.urdf");
    // Two leaves (tool, camera): the tip must be named.
    let err = Arm::from_urdf_file(&path, None, None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("branches") && err.contains("camera") && err.contains("tool"),
        "{err}"
    );
    let arm = Arm::from_urdf_file(&path, None, Some("tool")).unwrap();
    assert_eq!(arm.dof(), 7);
    assert_eq!(
        arm.limits()[2],
        (f64::NEG_INFINITY, f64::INFINITY),
        "j3 is continuous"
    );
    compare_with_k(&path, &arm);
}

#[test]
fn f32_lanes_match_f64() {
    for (path, tip) in [
        (
            concat!(env!("CARGO_MANIFEST_DIR"), "/examples/arm4.urdf").to_string(),
            None,
        ),
        (format!("{DATA}/mixed7.urdf"), Some("tool")),
    ] {
        let arm = Arm::from_urdf_file(&path, None, tip).unwrap();
        let z = arm.zchain_f32();
        let mut rng = Xs(42);
        let qs: Vec<Vec<f64>> = (0..16).map(|_| random_q(&arm, &mut rng)).collect();
        let lanes: Vec<[f32; 16]> = (0..arm.dof())
            .map(|d| std::array::from_fn(|l| qs[l][d] as f32))
            .collect();
        let mut e = [[0.0f32; 16]; 3];
        let mut t = [[0.0f32; 16]; 3];
        fk_lanes::fk_lanes(&FkPlan::new(&z), &lanes, &mut e, &mut t);
        for (l, q) in qs.iter().enumerate() {
            let q32: Vec<f64> = q.iter().map(|&v| v as f32 as f64).collect();
            let p = arm.fk(&q32);
            for i in 0..3 {
                // f32 round-off over 7 joints and ~1 m of links: a few 1e-7 m.
                assert!((p.tip[i] - t[i][l] as f64).abs() < 2e-6, "{path} lane {l}");
                assert!(
                    (p.elbow[i] - e[i][l] as f64).abs() < 2e-6,
                    "{path} lane {l}"
                );
            }
            let (se, st) = fk_lanes::fk_f32(&z, &q.iter().map(|&v| v as f32).collect::<Vec<_>>());
            assert_eq!(se, [e[0][l], e[1][l], e[2][l]]);
            assert_eq!(st, [t[0][l], t[1][l], t[2][l]]);
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    for (path, tip) in [
        (
            concat!(env!("CARGO_MANIFEST_DIR"), "/examples/arm4.urdf").to_string(),
            None,
        ),
        (format!("{DATA}/panda.urdf"), None),
        (format!("{DATA}/mixed7.urdf"), Some("tool")),
    ] {
        let arm = Arm::from_urdf_file(&path, None, tip).unwrap();
        let mut rng = Xs(7);
        for _ in 0..20 {
            let q = random_q(&arm, &mut rng);
            let j = arm.jacobian(&q);
            let jp = arm.position_jacobian(&q);
            let h = 1e-6;
            for d in 0..arm.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[d] += h;
                qm[d] -= h;
                let (fp, fm) = (arm.joint_frames(&qp), arm.joint_frames(&qm));
                let n = arm.dof();
                // linear part: central difference of the tip position
                for i in 0..3 {
                    let fd = (fp[n].trans[i] - fm[n].trans[i]) / (2.0 * h);
                    // central differences: O(h^2) truncation + 1e-16/h round-off ~ 1e-9
                    assert!((fd - j[(i, d)]).abs() < 1e-8, "{path} linear ({i},{d})");
                    assert_eq!(jp[(i, d)], j[(i, d)]);
                }
                // angular part: (R(q+h) - R(q-h))/(2h) R^T = [w]x
                let r0 = arm.joint_frames(&q)[n].rot;
                let dr: [[f64; 3]; 3] = std::array::from_fn(|a| {
                    std::array::from_fn(|b| {
                        (0..3)
                            .map(|c| (fp[n].rot[a][c] - fm[n].rot[a][c]) / (2.0 * h) * r0[b][c])
                            .sum::<f64>()
                    })
                });
                let w = [dr[2][1], dr[0][2], dr[1][0]];
                for i in 0..3 {
                    assert!(
                        (w[i] - j[(i + 3, d)]).abs() < 1e-8,
                        "{path} angular ({i},{d})"
                    );
                }
            }
        }
    }
}

#[test]
fn refused_descriptions_say_why() {
    let base = |joint: &str| {
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
            <joint name="j0" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
            {joint}</robot>"#
        )
    };
    let cases = [
        (
            r#"<joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>"#,
            "slide",
        ),
        (
            r#"<joint name="free" type="floating"><parent link="b"/><child link="c"/></joint>"#,
            "free",
        ),
        (
            r#"<joint name="flat" type="planar"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/></joint>"#,
            "flat",
        ),
        (
            r#"<joint name="zero" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            "zero",
        ),
        (
            r#"<joint name="nolimit" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/></joint>"#,
            "nolimit",
        ),
        (
            r#"<joint name="inv" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
            "inv",
        ),
    ];
    for (joint, name) in cases {
        let err = Arm::from_urdf_str(&base(joint), None, None).unwrap_err();
        assert!(matches!(err, sdmp::Error::Robot { .. }), "{err}");
        assert!(err.to_string().contains(name), "{err}");
    }
    // No path between two links of different branches.
    let tree = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j0" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j1" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let err = Arm::from_urdf_str(tree, Some("b"), Some("c"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("no chain"), "{err}");
    // With no base given, the chain runs from the root to the named tip: a -j1-> c.
    let arm = Arm::from_urdf_str(tree, None, Some("c")).unwrap();
    assert_eq!(arm.tip_link(), "c");
    assert_eq!(arm.joint_names(), ["j1".to_string()]);
    assert_eq!(arm.limits(), [(-1.0, 1.0)]);
    let err = Arm::from_urdf_str(tree, None, Some("nope"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("nope"), "{err}");
    let err = Arm::from_urdf_str("<robot", None, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("URDF"), "{err}");
    let err = Arm::from_urdf_file("/nonexistent/arm.urdf", None, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/arm.urdf"), "{err}");
}

#[test]
fn limit_margin_and_ik() {
    let arm = Arm::builtin();
    // elbow limits are [0, 2.6]; flexion [-1, 3]
    assert!((arm.limit_margin(&[0.5, 0.5, 0.0, 0.1]) - 0.1).abs() < 1e-12);
    assert!(arm.limit_margin(&[0.5, 0.5, 0.0, -0.2]) < 0.0);
    let target = [0.35, -0.25, -0.1];
    let rest = [0.8, 0.4, 0.3, 1.2];
    let q = sdmp::arm::ik::position_ik(&arm, target, &rest, &rest, &Default::default()).unwrap();
    let tip = arm.fk(&q).tip;
    assert!((0..3).all(|i| (tip[i] - target[i]).abs() < 1e-8), "{tip:?}");
    assert!(arm.limit_margin(&q) >= 0.0);
    assert!(
        sdmp::arm::ik::position_ik(&arm, [2.0, 0.0, 0.0], &rest, &rest, &Default::default())
            .is_err()
    );
}
