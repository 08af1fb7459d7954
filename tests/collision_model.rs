//! The collision models of `sdmp::arm::collision`: the example arms' pairs (adjacent and
//! SRDF pairs skipped) and rest postures, every shape's placement against an independent
//! one through `Arm::frames` and parry's exact segment queries, the box clearance and the
//! motion scans, shapes from URDF geometry, the sphere-file and SRDF errors, and the
//! example demonstrations keeping clear of themselves.

use crate::collision::{parry_segment_segment, Rng};
use sdmp::arm::collision::{self as col, Aabb, CollisionModel, Shape};
use sdmp::arm::Arm;
use std::path::PathBuf;

/// 1e-9 m, as for the distances themselves (`collision.rs`).
const TOL: f64 = 1e-9;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn arm(name: &str) -> Arm {
    Arm::from_urdf_file(root().join(format!("examples/{name}.urdf")), None, None).unwrap()
}

fn model(name: &str) -> CollisionModel {
    let a = arm(name);
    let path = root().join(format!("examples/{name}.srdf"));
    let srdf = std::fs::read_to_string(&path).unwrap();
    CollisionModel::from_arm(&a)
        .unwrap()
        .with_srdf(&srdf, Some(&path))
        .unwrap()
}

fn pair_names(m: &CollisionModel) -> Vec<(String, String)> {
    m.pairs()
        .iter()
        .map(|&(a, b)| (m.link_name(a).to_string(), m.link_name(b).to_string()))
        .collect()
}

fn has(pairs: &[(String, String)], a: &str, b: &str) -> bool {
    pairs
        .iter()
        .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
}

#[test]
fn arm4_model_pairs_and_rest_posture() {
    let a = arm("arm4");
    let m = model("arm4");
    let pairs = pair_names(&m);
    // Links with geometry: shoulder (torso), upper_arm, forearm, hand, racket; forearm,
    // hand and racket ride on the elbow's body.
    let want = [
        ("shoulder", "forearm"),
        ("shoulder", "hand"),
        ("shoulder", "racket"),
        ("upper_arm", "hand"),
        ("upper_arm", "racket"),
    ];
    assert_eq!(pairs.len(), want.len(), "{pairs:?}");
    for (x, y) in want {
        assert!(has(&pairs, x, y), "{x}-{y} missing from {pairs:?}");
    }
    // The torso and the upper arm are adjacent (the two shoulder joint links between
    // them have no geometry).
    assert!(!has(&pairs, "shoulder", "upper_arm"));
    let d = m.self_distance(&a, &[0.0; 4]).unwrap();
    assert!(d.distance > 0.0, "{d:?}");
    // At rest the closest checked pair is the torso and the forearm: the forearm's capsule
    // (y = 0, r 0.035) and the torso's (y from 0.06): 0.025 m apart.
    assert_eq!(
        (m.link_name(d.a), m.link_name(d.b)),
        ("shoulder", "forearm")
    );
    assert!((d.distance - 0.025).abs() < 1e-12, "{d:?}");
}

#[test]
fn arm7_model_pairs_and_rest_posture() {
    let a = arm("arm7");
    let m = model("arm7");
    let pairs = pair_names(&m);
    for (x, y) in [
        ("wam_base", "wam_link3"),
        ("wam_link4", "wam_link7"),
        ("world", "wam_base"),
        ("wam_link3", "wam_link4"),
        ("wam_link7", "racket"),
    ] {
        assert!(!has(&pairs, x, y), "{x}-{y} should be skipped: {pairs:?}");
    }
    for (x, y) in [
        ("world", "racket"),
        ("wam_link1", "wam_link4"),
        ("wam_link3", "racket"),
        ("wam_base", "wam_link4"),
    ] {
        assert!(has(&pairs, x, y), "{x}-{y} missing from {pairs:?}");
    }
    let d = m.self_distance(&a, &[0.0; 7]).unwrap();
    assert!(d.distance > 0.0, "{d:?}");
    // Without the SRDF the base housing and the upper arm touch at the shoulder.
    let bare = CollisionModel::from_arm(&a).unwrap();
    assert!(bare.pairs().len() == m.pairs().len() + 2);
    assert!(bare.self_distance(&a, &[0.0; 7]).unwrap().distance < 0.0);
}

/// Every shape placed independently: the URDF link pose from `Arm::frames` (nalgebra),
/// the collision origin, each capsule's segment (a sphere's centre); the distance of every
/// checked pair by parry's exact segment queries, minus the radii.
fn parry_self_distance(a: &Arm, m: &CollisionModel, q: &[f64]) -> f64 {
    let frames = a.frames(q);
    let urdf = a.urdf().unwrap();
    let shapes = |i: usize| -> Vec<([f64; 3], [f64; 3], f64)> {
        let link = urdf
            .links
            .iter()
            .find(|l| l.name == m.link_name(i))
            .unwrap();
        link.collision
            .iter()
            .map(|c| {
                let o = sdmp::arm::Fixed::from_xyz_rpy(*c.origin.xyz, *c.origin.rpy).to_isometry();
                let iso = frames[i] * o;
                let (h, r) = match c.geometry {
                    urdf_rs::Geometry::Sphere { radius } => (0.0, radius),
                    urdf_rs::Geometry::Cylinder { radius, length } => (0.5 * length, radius),
                    _ => unreachable!(),
                };
                let p = |z: f64| {
                    let v = iso * nalgebra::Point3::new(0.0, 0.0, z);
                    [v.x, v.y, v.z]
                };
                if h == 0.0 {
                    (p(0.0), p(0.0), r)
                } else {
                    (p(-h), p(h), r)
                }
            })
            .collect()
    };
    let mut best = f64::INFINITY;
    for &(i, j) in m.pairs() {
        for (a1, b1, r1) in shapes(i) {
            for (a2, b2, r2) in shapes(j) {
                best = best.min(parry_segment_segment(a1, b1, a2, b2) - r1 - r2);
            }
        }
    }
    best
}

#[test]
fn model_places_shapes_like_parry_on_random_postures() {
    let mut r = Rng(77);
    for name in ["arm4", "arm7"] {
        let a = arm(name);
        let m = model(name);
        let mut s = m.scratch();
        for _ in 0..300 {
            let q: Vec<f64> = a.limits().iter().map(|&(lo, hi)| r.u(lo, hi)).collect();
            let d = m.self_distance_with(&mut s, &a, &q).unwrap().distance;
            let p = parry_self_distance(&a, &m, &q);
            assert!((d - p).abs() <= TOL, "{name} {q:?}: {d} vs parry {p}");
        }
    }
}

#[test]
fn body_frames_match_joint_frames() {
    let a = arm("arm7");
    let q = [0.3, -0.7, 1.1, 2.0, -0.4, 0.9, -1.3];
    let mut out = Vec::new();
    col::body_frames(a.zchain(), &q, &mut out);
    let z = a.joint_frames(&q);
    for j in 0..7 {
        for r in 0..3 {
            assert!((out[j + 1].trans[r] - z[j].trans[r]).abs() < 1e-14);
            for c in 0..3 {
                assert!((out[j + 1].rot[r][c] - z[j].rot[r][c]).abs() < 1e-14);
            }
        }
    }
}

#[test]
fn box_clearance_of_every_link_and_motion_scans() {
    let a = arm("arm4");
    let m = model("arm4");
    // A box in front of the hanging arm (x from 0.135): 0.1 m from the forearm's capsule
    // (r 0.035), 0.055 m from the racket's ball (r 0.08, at z = -0.72).
    let bx = Aabb::new([0.135, -0.2, -0.8], [0.6, 0.2, -0.35]).unwrap();
    let d = m.box_distance(&a, &[0.0; 4], &bx).unwrap();
    assert!((d.distance - 0.055).abs() < 1e-12, "{d:?}");
    assert_eq!(m.link_name(d.link), "racket");
    let mut per = vec![0.0; m.link_count()];
    m.link_box_distances(&mut m.scratch(), &a, &[0.0; 4], &bx, &mut per);
    let forearm = (0..m.link_count())
        .find(|&i| m.link_name(i) == "forearm")
        .unwrap();
    assert!((per[forearm] - 0.1).abs() < 1e-12, "{per:?}");
    assert!(per[0].is_infinite(), "base-fixed torso is left out");
    // A motion raising the arm forward into the box: the worst sample is the last.
    let times: Vec<f64> = (0..11).map(|k| k as f64 * 0.01).collect();
    let pos: Vec<f64> = (0..11)
        .flat_map(|k| [0.05 * k as f64, 0.0, 0.0, 0.0])
        .collect();
    let w = m
        .motion_box_distance(&a, &times, &pos, &bx)
        .unwrap()
        .unwrap();
    assert_eq!(w.sample, 10);
    assert_eq!(w.time, 0.1);
    let q_last = &pos[40..44];
    assert_eq!(w.link, m.box_distance(&a, q_last, &bx).unwrap());
    let s = m.motion_self_distance(&a, &times, &pos).unwrap().unwrap();
    let each: Vec<f64> = (0..11)
        .map(|k| {
            m.self_distance(&a, &pos[4 * k..4 * k + 4])
                .unwrap()
                .distance
        })
        .collect();
    let k = (0..11)
        .min_by(|&i, &j| each[i].total_cmp(&each[j]))
        .unwrap();
    assert_eq!((s.sample, s.pair.distance), (k, each[k]));
    assert!(m.motion_self_distance(&a, &times, &pos[1..]).is_err());
}

const MESH_URDF: &str = r#"<robot name="m">
  <link name="base"><collision><geometry><box size="0.1 0.4 0.2"/></geometry></collision></link>
  <link name="l1"><collision><geometry><mesh filename="package://m/l1.stl"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/></joint>
</robot>"#;

#[test]
fn shapes_from_urdf_and_a_missing_mesh_needs_spheres() {
    let a = Arm::from_urdf_str(MESH_URDF, None, None).unwrap();
    let e = CollisionModel::from_arm(&a).unwrap_err().to_string();
    assert!(
        // (the mesh is read now: package://m/ resolves to the current folder, no `m`
        // above it, where there is no l1.stl)
        e.contains("`l1`") && e.contains("l1.stl") && e.contains("--spheres"),
        "{e}"
    );
    let yaml = "collision_spheres:\n  l1:\n    - center: [0, 0, 0.1]\n      radius: 0.04\n    - {center: [0, 0, 0.2], radius: 0.03}\n";
    let m = CollisionModel::from_arm_with_spheres(&a, yaml, None).unwrap();
    assert_eq!(m.link_shapes(1).len(), 2);
    // The box 0.1 x 0.4 x 0.2 as its capsule along y: segment y in [-0.2, 0.2], radius
    // half the diagonal of 0.1 x 0.2.
    match m.link_shapes(0) {
        [Shape::Capsule { a, b, radius }] => {
            assert_eq!((a[1], b[1]), (-0.2, 0.2));
            assert!((radius - 0.5 * (0.01f64 + 0.04).sqrt()).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // l2's sphere rides on joint j2's body: 0.5 m above l2's frame, which is 0.3 m above
    // the base at q = 0.
    assert_eq!(m.link_body(2), 2);
    let mut bodies = Vec::new();
    col::body_frames(a.zchain(), &[0.0, 0.0], &mut bodies);
    match m.link_shapes(2)[0].transformed(&bodies[2]) {
        Shape::Sphere { center, radius } => {
            assert_eq!(radius, 0.05);
            assert!(
                (center[2] - 0.8).abs() < 1e-15 && center[0].abs() < 1e-15,
                "{center:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    // base, l1, l2 in a row: only base-l2 is not adjacent; at q = 0 the sphere (0.8 m up,
    // r 0.05) and the base's capsule (at z = 0, r 0.112) are 0.8 - 0.05 - 0.112 apart.
    assert_eq!(m.pairs(), &[(0, 2)]);
    let d = m.self_distance(&a, &[0.0, 0.0]).unwrap().distance;
    assert!(
        (d - (0.8 - 0.05 - 0.5 * 0.05f64.sqrt())).abs() < 1e-15,
        "{d}"
    );
    // Nested under robot_cfg.kinematics (cuRobo's robot file) is read too.
    let nested = "robot_cfg:\n  kinematics:\n    collision_spheres:\n      l1: [{center: [0, 0, 0], radius: 0.1}]\n";
    let m2 = CollisionModel::from_arm_with_spheres(&a, nested, None).unwrap();
    assert_eq!(m2.link_shapes(1).len(), 1);
}

#[test]
fn bad_sphere_files_name_the_key() {
    let a = arm("arm4");
    let m = CollisionModel::from_arm(&a).unwrap();
    let p = std::path::Path::new("spheres.yml");
    let cases = [
        ("collision_spheres:\n  elbo: [{center: [0, 0, 0], radius: 0.1}]\n", "collision_spheres.elbo"),
        ("collision_spheres:\n  forearm: [{center: [0, 0, 0], radius: -0.1}]\n", "collision_spheres.forearm[0].radius"),
        ("collision_spheres:\n  forearm:\n    - {center: [0, 0, 0], radius: 0.1}\n    - {center: [0, .nan, 0], radius: 0.1}\n", "collision_spheres.forearm[1].center"),
        ("collision_spheres:\n  forearm: [{center: [0, 0], radius: 0.1}]\n", "collision_spheres.forearm[0].center"),
        ("collision_spheres:\n  forearm: [{center: [0, 0, 0], radius: .inf}]\n", "collision_spheres.forearm[0].radius"),
        ("collision_spheres:\n  forearm: [{center: [0, 0, 0]}]\n", "collision_spheres.forearm[0]"),
        ("spheres: {}\n", "collision_spheres"),
        ("robot_cfg:\n  kinematics:\n    collision_spheres: spheres/arm.yml\n", "spheres/arm.yml"),
    ];
    for (yaml, key) in cases {
        let e = m
            .clone()
            .with_spheres(&a, yaml, Some(p))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && e.contains("spheres.yml"), "{yaml}: {e}");
    }
    // A good file replaces the forearm's capsule by its spheres.
    let m = m
        .with_spheres(
            &a,
            "collision_spheres:\n  forearm: [{center: [0, 0, -0.1], radius: 0.03}]\n",
            None,
        )
        .unwrap();
    let f = (0..m.link_count())
        .find(|&i| m.link_name(i) == "forearm")
        .unwrap();
    assert_eq!(m.link_shapes(f).len(), 1);
}

#[test]
fn bad_srdf_names_the_link() {
    let a = arm("arm4");
    let m = CollisionModel::from_arm(&a).unwrap();
    let p = std::path::Path::new("arm.srdf");
    let e = m
        .clone()
        .with_srdf("<robot>\n<disable_collisions link1=\"shoulder\" link2=\"elbo\" reason=\"x\"/>\n</robot>", Some(p))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`elbo`") && e.contains("arm.srdf") && e.contains("line 2"),
        "{e}"
    );
    let e = m
        .clone()
        .with_srdf(
            "<robot><disable_collisions link1=\"shoulder\"/></robot>",
            None,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("link2"), "{e}");
    assert!(m.clone().with_srdf("<robot", None).is_err());
    // Disabling a checked pair removes it.
    let n = m.pairs().len();
    let m = m
        .with_srdf(
            "<robot><disable_collisions link1=\"racket\" link2=\"shoulder\"/></robot>",
            None,
        )
        .unwrap();
    assert_eq!(m.pairs().len(), n - 1);
}

#[test]
fn arm_without_urdf_has_an_empty_model() {
    let a = Arm::builtin();
    let m = CollisionModel::from_arm(&a).unwrap();
    assert!(!m.is_empty());
    let z = Arm::from_zchain(a.zchain().clone(), a.limits().to_vec()).unwrap();
    let m = CollisionModel::from_arm(&z).unwrap();
    assert!(m.is_empty() && m.self_distance(&z, &[0.0; 4]).is_none());
}

/// A CSV motion (`t` then columns named as the arm's joints, others ignored): times and
/// row-major positions in the arm's joint order.
fn csv_motion(a: &Arm, path: &std::path::Path) -> (Vec<f64>, Vec<f64>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let head = rd.headers().unwrap().clone();
    let col = |n: &str| {
        head.iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{n} in {path:?}"))
    };
    let cols: Vec<usize> = a.joint_names().iter().map(|n| col(n)).collect();
    let t = col("t");
    let (mut times, mut pos) = (Vec::new(), Vec::new());
    for r in rd.records() {
        let r = r.unwrap();
        times.push(r[t].parse::<f64>().unwrap());
        pos.extend(cols.iter().map(|&c| r[c].parse::<f64>().unwrap()));
    }
    (times, pos)
}

/// The smallest self-distance over every CSV in `dir` (or the files themselves).
fn min_over(name: &str, files: &[PathBuf]) -> (f64, String) {
    let a = arm(name);
    let m = model(name);
    let mut worst = (f64::INFINITY, String::new());
    for f in files {
        let (t, p) = csv_motion(&a, f);
        let w = m.motion_self_distance(&a, &t, &p).unwrap().unwrap();
        if w.pair.distance < worst.0 {
            worst = (
                w.pair.distance,
                format!(
                    "{} t={} {}-{}",
                    f.display(),
                    w.time,
                    m.link_name(w.pair.a),
                    m.link_name(w.pair.b)
                ),
            );
        }
    }
    worst
}

fn csvs(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    v.sort();
    v
}

#[test]
fn example_demonstrations_keep_clear_of_themselves() {
    // The geometry was sized so that the recorded-like motions of both sets never touch:
    // the swing set on arm4 (torso included), the strikes on arm7 (pedestal and table).
    // Measured: 0.203 m (swing14, torso-forearm) and 0.102 m (strike01, wrist-racket).
    let (d, at) = min_over("arm4", &csvs("examples/demos/swing"));
    assert!(d > 0.1, "arm4 swing demos: {d} at {at}");
    let (d, at) = min_over("arm7", &csvs("examples/demos/strikes"));
    assert!(d > 0.05, "arm7 strikes: {d} at {at}");
}
