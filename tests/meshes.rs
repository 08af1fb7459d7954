//! URDF `<mesh>` collision elements as the capsule of their vertices' bounds
//! (`sdmp::arm::collision::mesh`): a box's 8 vertices written by the test as binary STL,
//! ASCII STL and OBJ, under a scale and a rotated `<origin>`, against the capsule worked
//! out here from the box's sides (the longest side through the centre, the half-diagonal
//! of the other two as the radius); every scaled, turned vertex inside it (parry3d-f64's
//! point-segment distance); `package://` and relative file names found beside the URDF; a
//! missing mesh an error naming the link and the file, unless a sphere file covers it.

use nalgebra::{Rotation3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Segment;
use sdmp::arm::collision::{CollisionModel, Shape};
use sdmp::arm::Arm;
use std::path::Path;

/// The box's corners: x in [lo, lo + 0.2], y in [-0.05, 0.05], z in [0, 0.03] (mesh units).
fn corners() -> Vec<[f64; 3]> {
    (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { 0.1 } else { 0.3 },
                if i & 2 == 0 { -0.05 } else { 0.05 },
                if i & 4 == 0 { 0.0 } else { 0.03 },
            ]
        })
        .collect()
}

/// Twelve triangles over the corners (which ones does not matter for the bounds, only
/// that every corner is used).
fn triangles() -> Vec<[usize; 3]> {
    let mut t = Vec::new();
    for i in 0..8usize {
        t.push([i, (i + 1) % 8, (i + 3) % 8]);
        if i < 4 {
            t.push([i, i + 4, (i + 2) % 8]);
        }
    }
    t
}

fn binary_stl(v: &[[f64; 3]], t: &[[usize; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(t.len() as u32).to_le_bytes());
    for tri in t {
        b.extend(std::iter::repeat_n(0u8, 12));
        for &k in tri {
            for c in v[k] {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn ascii_stl(v: &[[f64; 3]], t: &[[usize; 3]]) -> String {
    let mut s = String::from("solid box\n");
    for tri in t {
        s += "  facet normal 0 0 1\n    outer loop\n";
        for &k in tri {
            let p = v[k].map(|c| c as f32);
            s += &format!("      vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid box\n"
}

fn obj(v: &[[f64; 3]], t: &[[usize; 3]]) -> String {
    let mut s = String::from("# a box\no box\n");
    for p in v {
        let p = p.map(|c| c as f32);
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for tri in t {
        s += &format!("f {} {} {}\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
    }
    s
}

const RPY: [f64; 3] = [0.3, -0.4, 1.1];
const XYZ: [f64; 3] = [0.02, -0.01, 0.05];
const SCALE: [f64; 3] = [1.5, 0.5, 2.0];

/// A two-link arm whose `hand` collides as `filename` (scale, turned origin) and whose
/// `base` is a ball.
fn urdf(filename: &str) -> String {
    format!(
        r#"<robot name="m">
  <link name="base"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="hand">
    <collision>
      <origin xyz="{} {} {}" rpy="{} {} {}"/>
      <geometry><mesh filename="{filename}" scale="{} {} {}"/></geometry>
    </collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="hand"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#,
        XYZ[0], XYZ[1], XYZ[2], RPY[0], RPY[1], RPY[2], SCALE[0], SCALE[1], SCALE[2]
    )
}

/// The capsule worked out from the box: scaled sides (0.3, 0.05, 0.06), centre (0.3, 0,
/// 0.03); the longest side is x, so the segment runs along x over the full 0.3 and the
/// radius is half the y-z diagonal; then the origin's rotation and shift.
fn expected() -> ([f64; 3], [f64; 3], f64) {
    let (sx, sy, sz) = (0.2 * SCALE[0], 0.1 * SCALE[1], 0.03 * SCALE[2]);
    let c = [0.2 * SCALE[0], 0.0, 0.015 * SCALE[2]];
    let r = Rotation3::from_euler_angles(RPY[0], RPY[1], RPY[2]);
    let place = |x: f64| {
        let p = r * Vector3::new(c[0] + x, c[1], c[2]);
        [p.x + XYZ[0], p.y + XYZ[1], p.z + XYZ[2]]
    };
    (
        place(-0.5 * sx),
        place(0.5 * sx),
        0.5 * (sy * sy + sz * sz).sqrt(),
    )
}

/// The hand's single shape (its body frame is the link frame here: the joint sits at the
/// base with an identity origin and the z axis).
fn hand_capsule(dir: &Path, urdf_text: &str) -> ([f64; 3], [f64; 3], f64) {
    let p = dir.join("m.urdf");
    std::fs::write(&p, urdf_text).unwrap();
    let arm = Arm::from_urdf_file(&p, None, None).unwrap();
    let m = CollisionModel::from_arm(&arm).unwrap();
    let i = (0..m.link_count())
        .find(|&i| m.link_name(i) == "hand")
        .unwrap();
    match m.link_shapes(i) {
        [Shape::Capsule { a, b, radius }] => (*a, *b, *radius),
        s => panic!("expected one capsule, got {s:?}"),
    }
}

fn assert_close(got: ([f64; 3], [f64; 3], f64), want: ([f64; 3], [f64; 3], f64), what: &str) {
    // The vertices went through f32 in the files: 0.3 m at f32's 6e-8 relative.
    let tol = 1e-7;
    let d = |x: [f64; 3], y: [f64; 3]| (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max);
    assert!(
        d(got.0, want.0) < tol && d(got.1, want.1) < tol && (got.2 - want.2).abs() < tol,
        "{what}: {got:?} vs {want:?}"
    );
}

#[test]
fn a_box_mesh_in_every_format_is_its_bounding_capsule() {
    let dir = tempfile::tempdir().unwrap();
    let (v, t) = (corners(), triangles());
    std::fs::write(dir.path().join("b.stl"), binary_stl(&v, &t)).unwrap();
    std::fs::write(dir.path().join("a.stl"), ascii_stl(&v, &t)).unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    std::fs::write(dir.path().join("meshes/box.obj"), obj(&v, &t)).unwrap();
    let want = expected();
    for (name, what) in [
        ("b.stl", "binary STL"),
        ("a.stl", "ASCII STL"),
        ("meshes/box.obj", "OBJ, relative folder"),
    ] {
        let got = hand_capsule(dir.path(), &urdf(name));
        assert_close(got, want, what);
        // Every scaled, turned corner lies inside (parry's point-segment distance).
        let v3 = |p: [f64; 3]| Vector::new(p[0], p[1], p[2]);
        let seg = Segment::new(v3(got.0), v3(got.1));
        let r = Rotation3::from_euler_angles(RPY[0], RPY[1], RPY[2]);
        let mut touching = 0;
        for p in &v {
            let w = r * Vector3::new(p[0] * SCALE[0], p[1] * SCALE[1], p[2] * SCALE[2]);
            let w = v3([w.x + XYZ[0], w.y + XYZ[1], w.z + XYZ[2]]);
            let d = seg.distance_to_local_point(w, true);
            assert!(d <= got.2 + 1e-9, "{what}: corner {p:?} at {d} > {}", got.2);
            touching += usize::from((d - got.2).abs() < 1e-7);
        }
        // The capsule is tight: the corners are on its surface (the radius is theirs).
        assert_eq!(touching, 8, "{what}");
    }
}

#[test]
fn package_names_resolve_against_the_named_folder_above_the_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("my_arm");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(
        pkg.join("meshes/box.stl"),
        binary_stl(&corners(), &triangles()),
    )
    .unwrap();
    let got = hand_capsule(&pkg.join("urdf"), &urdf("package://my_arm/meshes/box.stl"));
    assert_close(got, expected(), "package://");
}

#[test]
fn a_missing_mesh_names_the_link_and_the_file_unless_spheres_cover_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.urdf");
    std::fs::write(&p, urdf("meshes/gone.stl")).unwrap();
    let arm = Arm::from_urdf_file(&p, None, None).unwrap();
    let e = CollisionModel::from_arm(&arm).unwrap_err().to_string();
    assert!(e.contains("`hand`") && e.contains("gone.stl"), "{e}");
    let spheres = "collision_spheres:\n  hand:\n    - center: [0.1, 0, 0]\n      radius: 0.04\n";
    let m = CollisionModel::from_arm_with_spheres(&arm, spheres, None).unwrap();
    let i = (0..m.link_count())
        .find(|&i| m.link_name(i) == "hand")
        .unwrap();
    assert!(matches!(
        m.link_shapes(i),
        [Shape::Sphere { radius, .. }] if *radius == 0.04
    ));
    // Not a mesh: an error that says what the file is not.
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    std::fs::write(dir.path().join("meshes/gone.stl"), "hello").unwrap();
    let e = CollisionModel::from_arm(&arm).unwrap_err().to_string();
    assert!(e.contains("`hand`") && e.contains("binary STL"), "{e}");
}
