//! A URDF `<mesh filename scale>` collision element as the capsule of its vertices' bounds.
//!
//! The mesh file's vertices `v_i` (its own frame) are scaled, `w_i = scale ⊙ v_i`, and
//! bounded by the box `[lo, hi]`, `lo = min_i w_i`, `hi = max_i w_i` (per axis, in the
//! mesh's frame; [`bounds`]). That box becomes its bounding capsule exactly as a `<box>`
//! ([`super::shapes::box_capsule`], moved to the box's centre): the segment is the box's longest side through its centre
//! `c = (lo + hi) / 2`, the radius the half-diagonal of the other two sides. The
//! element's `<origin>` then places it in the link frame like any other geometry, so a
//! rotated origin turns the tight box of the mesh, not the link-frame bounds of the
//! turned vertices. The capsule contains every vertex, hence the mesh's hull.
//!
//! Files: binary STL (`84 + 50 n` bytes for `n` triangles), ASCII STL (`solid` ...
//! `vertex x y z` lines) and Wavefront OBJ (`v x y z` lines), by content for STL and by
//! the `.obj` extension for OBJ; read here, no mesh crate.
//!
//! **Where the file is** ([`resolve`]), relative to the URDF's folder `D` (the current
//! folder for URDF text without a path):
//!
//! ```text
//! /abs/path.stl              itself
//! file:///abs/path.stl       /abs/path.stl      (file://rel.stl: D/rel.stl)
//! meshes/link.stl            D/meshes/link.stl
//! package://NAME/REST        A/REST   A = the nearest folder named NAME among D and its
//!                                     ancestors (ROS's NAME/urdf/x.urdf, NAME/meshes/..);
//!                            D/REST   when there is none
//! ```

use super::distance::V3;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Where a mesh `filename` of a URDF in folder `dir` is (see the module docs; `None`:
/// the current folder).
pub fn resolve(filename: &str, dir: Option<&Path>) -> PathBuf {
    let d = dir.unwrap_or(Path::new(""));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (name, rest) = rest.split_once('/').unwrap_or((rest, ""));
        let abs = std::path::absolute(d).unwrap_or_else(|_| d.to_path_buf());
        let pkg = abs
            .ancestors()
            .find(|a| a.file_name().is_some_and(|f| f == name));
        return match pkg {
            Some(a) => a.join(rest),
            None => d.join(rest),
        };
    }
    let f = filename.strip_prefix("file://").unwrap_or(filename);
    let p = Path::new(f);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        d.join(p)
    }
}

fn mesh_err(link: &str, file: &Path, message: impl std::fmt::Display) -> Error {
    Error::Robot {
        path: Some(file.to_path_buf()),
        message: format!(
            "link `{link}`: <collision> mesh {}: {message} (or give the link's spheres: --spheres FILE)",
            file.display()
        ),
    }
}

/// The vertices of a mesh file (STL binary or ASCII, OBJ); an error naming `link` and
/// the file when it is missing, unreadable, of another format or holds no vertex.
pub fn read_vertices(link: &str, file: &Path) -> Result<Vec<V3>> {
    let bytes = std::fs::read(file).map_err(|e| mesh_err(link, file, e))?;
    let obj = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let v = if obj {
        text_vertices(link, file, &bytes, "v")?
    } else if let Some(v) = binary_stl(&bytes) {
        v
    } else if bytes.trim_ascii_start().starts_with(b"solid") {
        text_vertices(link, file, &bytes, "vertex")?
    } else {
        return Err(mesh_err(
            link,
            file,
            "neither a binary STL (84 + 50 n bytes) nor an ASCII STL (`solid ...`) nor an .obj",
        ));
    };
    if v.is_empty() {
        return Err(mesh_err(link, file, "holds no vertex"));
    }
    if let Some(p) = v.iter().find(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(mesh_err(link, file, format!("vertex {p:?} is not finite")));
    }
    Ok(v)
}

/// A binary STL's vertices, `None` when the length is not `84 + 50 n`.
fn binary_stl(b: &[u8]) -> Option<Vec<V3>> {
    let n = u32::from_le_bytes(b.get(80..84)?.try_into().ok()?) as usize;
    if b.len() != 84 + 50 * n {
        return None;
    }
    let f = |at: usize| f32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes")) as f64;
    let mut v = Vec::with_capacity(3 * n);
    for t in 0..n {
        // 12 bytes of normal, then three vertices of 12 bytes, then 2 attribute bytes.
        let base = 84 + 50 * t + 12;
        for k in 0..3 {
            let at = base + 12 * k;
            v.push([f(at), f(at + 4), f(at + 8)]);
        }
    }
    Some(v)
}

/// The `key x y z` lines of a text mesh (ASCII STL: `vertex`; OBJ: `v`).
fn text_vertices(link: &str, file: &Path, b: &[u8], key: &str) -> Result<Vec<V3>> {
    let text = std::str::from_utf8(b).map_err(|_| mesh_err(link, file, "not UTF-8 text"))?;
    let mut v = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        if w.next() != Some(key) {
            continue;
        }
        let mut p = [0.0; 3];
        for c in &mut p {
            *c = w.next().and_then(|t| t.parse().ok()).ok_or_else(|| {
                mesh_err(
                    link,
                    file,
                    format!("line {}: expected `{key} x y z`", i + 1),
                )
            })?;
        }
        v.push(p);
    }
    Ok(v)
}

/// The box of the scaled vertices' bounds in the mesh's frame: its centre
/// `(lo + hi) / 2` and side lengths `hi - lo`. `vertices` must not be empty.
pub fn bounds(vertices: &[V3], scale: V3) -> (V3, V3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in vertices {
        for a in 0..3 {
            let w = scale[a] * p[a];
            lo[a] = lo[a].min(w);
            hi[a] = hi[a].max(w);
        }
    }
    (
        [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a])),
        [0, 1, 2].map(|a| hi[a] - lo[a]),
    )
}

/// A `<mesh>` element of `link` as the box of its bounds (centre, sides) in the element
/// frame: the file (already resolved, [`resolve`]) read, `scale` applied (default
/// `1 1 1`; every component finite). [`super::shapes`] makes it the box's capsule.
pub fn mesh_box(link: &str, file: &Path, scale: Option<V3>) -> Result<(V3, V3)> {
    let scale = scale.unwrap_or([1.0; 3]);
    if scale.iter().any(|s| !s.is_finite()) {
        return Err(mesh_err(
            link,
            file,
            format!("scale {scale:?}: expected finite numbers"),
        ));
    }
    Ok(bounds(&read_vertices(link, file)?, scale))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_paths_find_the_named_ancestor() {
        let d = std::env::temp_dir().join("sdmp_mesh_pkg/desc/urdf");
        std::fs::create_dir_all(&d).unwrap();
        let r = resolve("package://desc/meshes/a.stl", Some(&d));
        assert!(r.ends_with("sdmp_mesh_pkg/desc/meshes/a.stl"), "{r:?}");
        let r = resolve("package://other/meshes/a.stl", Some(&d));
        assert_eq!(r, d.join("meshes/a.stl"));
        assert_eq!(resolve("m/a.obj", Some(&d)), d.join("m/a.obj"));
        assert_eq!(resolve("file:///x/a.stl", Some(&d)), Path::new("/x/a.stl"));
        assert_eq!(resolve("/x/a.stl", None), Path::new("/x/a.stl"));
    }

    #[test]
    fn a_scaled_box_has_the_scaled_bounds() {
        let v: Vec<V3> = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { 1.0 } else { 3.0 },
                    if i & 2 == 0 { -0.5 } else { 0.5 },
                    if i & 4 == 0 { 0.0 } else { 0.2 },
                ]
            })
            .collect();
        let (c, size) = bounds(&v, [1.0, 2.0, -1.0]);
        assert_eq!(c, [2.0, 0.0, -0.1]);
        assert_eq!(size, [2.0, 2.0, 0.2]);
    }
}
