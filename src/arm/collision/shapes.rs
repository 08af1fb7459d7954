//! A link's URDF `<collision>` elements as spheres and capsules.
//!
//! Each element's `<origin>` `O` places the geometry in the link frame; the link sits at
//! `T_link = Z_joint * offset` ([`crate::arm::LinkFrame`]), so the shape is stored in the
//! frame of the moving body it rides on (`Z_joint`, or the base): `offset * O * local`.
//!
//! * `<sphere radius>`: the sphere, exactly.
//! * `<cylinder radius length>` (axis = the element's z): the capsule with the same radius
//!   around the axis segment `z in [-length/2, length/2]`. The capsule **contains** the
//!   cylinder (it adds two half-balls of the radius at the ends).
//! * `<capsule radius length>` (urdf-rs's extension): that capsule, exactly.
//! * `<box size="x y z">`: its **bounding** capsule along the longest side: the segment is
//!   the long side through the centre (full length), the radius the half-diagonal of the
//!   other two sides. It contains the box (generously for flat boxes).
//! * `<mesh filename scale>`: the capsule of its vertices' bounds ([`super::mesh`]: STL or
//!   OBJ, the file found beside the URDF), unless a sphere file ([`super::spheres`])
//!   gives that link's spheres; a missing or unreadable mesh is an error naming the link
//!   and the file.
//!
//! Sizes must be finite and non-negative; anything else is an error naming the link.

use super::distance::V3;
use crate::arm::Fixed;
use crate::{Error, Result};
use std::path::Path;

/// A sphere or a capsule, in some frame (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre.
        center: V3,
        /// Radius (>= 0).
        radius: f64,
    },
    /// A segment `[a, b]` swept by a ball.
    Capsule {
        /// One end of the centre segment.
        a: V3,
        /// The other end.
        b: V3,
        /// Radius (>= 0).
        radius: f64,
    },
}

impl Shape {
    /// The shape moved by `f` (`f * shape`).
    #[inline]
    pub fn transformed(&self, f: &Fixed) -> Shape {
        match *self {
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: f.apply(center),
                radius,
            },
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: f.apply(a),
                b: f.apply(b),
                radius,
            },
        }
    }

    /// Its radius.
    pub fn radius(&self) -> f64 {
        match *self {
            Shape::Sphere { radius, .. } | Shape::Capsule { radius, .. } => radius,
        }
    }
}

/// Signed distance between two shapes ([`super::distance`]).
#[inline]
pub fn shape_distance(s1: &Shape, s2: &Shape) -> f64 {
    use super::distance::*;
    match (*s1, *s2) {
        (
            Shape::Sphere {
                center: c1,
                radius: r1,
            },
            Shape::Sphere {
                center: c2,
                radius: r2,
            },
        ) => sphere_sphere(c1, r1, c2, r2),
        (Shape::Sphere { center, radius: rs }, Shape::Capsule { a, b, radius: rc })
        | (Shape::Capsule { a, b, radius: rc }, Shape::Sphere { center, radius: rs }) => {
            sphere_capsule(center, rs, a, b, rc)
        }
        (
            Shape::Capsule {
                a: a1,
                b: b1,
                radius: r1,
            },
            Shape::Capsule {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => capsule_capsule(a1, b1, r1, a2, b2, r2),
    }
}

/// Signed distance between a shape and an axis-aligned box ([`super::distance`]).
#[inline]
pub fn shape_box_distance(s: &Shape, bx: &super::distance::Aabb) -> f64 {
    match *s {
        Shape::Sphere { center, radius } => super::distance::sphere_box(center, radius, bx),
        Shape::Capsule { a, b, radius } => super::distance::capsule_box(a, b, radius, bx),
    }
}

fn robot_err(path: Option<&Path>, message: String) -> Error {
    Error::Robot {
        path: path.map(Path::to_path_buf),
        message,
    }
}

fn size(link: &str, what: &str, v: f64, path: Option<&Path>) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(robot_err(
            path,
            format!("link `{link}`: <collision> {what} = {v}; expected a finite value >= 0"),
        ))
    }
}

/// One URDF geometry as a shape in its element frame; for a mesh the inner `Err` holds
/// its [`MeshRef`] (the caller reads it, or takes the link's spheres from a file).
pub fn from_geometry(
    link: &str,
    g: &urdf_rs::Geometry,
    path: Option<&Path>,
) -> Result<std::result::Result<Shape, MeshRef>> {
    let half_z = |h: f64| ([0.0, 0.0, -0.5 * h], [0.0, 0.0, 0.5 * h]);
    Ok(Ok(match g {
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
            center: [0.0; 3],
            radius: size(link, "sphere radius", *radius, path)?,
        },
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => {
            let radius = size(link, "radius", *radius, path)?;
            let (a, b) = half_z(size(link, "length", *length, path)?);
            Shape::Capsule { a, b, radius }
        }
        urdf_rs::Geometry::Box { size: s } => {
            let mut v = [0.0; 3];
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                v[i] = size(link, &format!("box size {axis}"), s[i], path)?;
            }
            box_capsule(v)
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            return Ok(Err(MeshRef {
                filename: filename.clone(),
                scale: scale.map(|v| *v),
            }))
        }
    }))
}

/// The bounding capsule of a box of side lengths `v` centred at the origin: the segment
/// is the longest side (the first of equal ones) through the centre, full length, the
/// radius the half-diagonal of the other two sides.
pub fn box_capsule(v: V3) -> Shape {
    let k = (0..3).fold(0, |k, i| if v[i] > v[k] { i } else { k });
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let radius = 0.5 * (v[i] * v[i] + v[j] * v[j]).sqrt();
    let mut a = [0.0; 3];
    let mut b = [0.0; 3];
    a[k] = -0.5 * v[k];
    b[k] = 0.5 * v[k];
    Shape::Capsule { a, b, radius }
}

/// A `<mesh>` element: read by [`super::mesh`], not here.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshRef {
    /// The mesh's `filename` (resolved against the URDF's folder when the URDF was
    /// loaded: [`crate::arm::urdf`]).
    pub filename: String,
    /// The `scale` attribute (`None`: `1 1 1`).
    pub scale: Option<V3>,
}

/// A link's collision elements as shapes in its body frame (`offset * origin * local`);
/// a mesh is the capsule of its bounds' box ([`super::mesh::mesh_box`]), its file missing or
/// unreadable an error naming the link and the file.
pub fn link_shapes(
    link: &urdf_rs::Link,
    offset: &Fixed,
    path: Option<&Path>,
) -> Result<Vec<Shape>> {
    let mut out = Vec::with_capacity(link.collision.len());
    for c in &link.collision {
        let o = &c.origin;
        if o.xyz.iter().chain(o.rpy.iter()).any(|v| !v.is_finite()) {
            return Err(robot_err(
                path,
                format!("link `{}`: <collision> origin is not finite", link.name),
            ));
        }
        let f = offset.then(&Fixed::from_xyz_rpy(*o.xyz, *o.rpy));
        match from_geometry(&link.name, &c.geometry, path)? {
            Ok(s) => out.push(s.transformed(&f)),
            Err(m) => {
                let (c, sides) =
                    super::mesh::mesh_box(&link.name, Path::new(&m.filename), m.scale)?;
                let at = f.then(&Fixed::from_xyz_rpy(c, [0.0; 3]));
                out.push(box_capsule(sides).transformed(&at));
            }
        }
    }
    Ok(out)
}
