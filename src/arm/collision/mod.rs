//! Collision geometry of an arm and its distances: self-collision between links and the
//! clearance of every link from an axis-aligned box (the obstacle).
//!
//! * **Shapes** ([`shapes`]): every chain link's URDF `<collision>` elements as spheres and
//!   capsules, stored in the frame of the *body* they ride on: body `0` is the base (the
//!   links before the first revolute joint: torso, pedestal, table), body `j + 1` the frame
//!   `Z_j` after `F_j Rz(q_j)` ([`crate::arm::LinkFrame::joint`] `= Some(j)`). A cuRobo
//!   sphere file ([`spheres`]) replaces a link's shapes.
//! * **Pairs**: every pair of links with geometry, except
//!   - links on the same body (they never move relative to each other),
//!   - **adjacent** links: consecutive in the list of chain links *that have geometry*
//!     (so a shoulder whose first two joint links have none still counts the torso and the
//!     upper arm as adjacent),
//!   - pairs listed in an SRDF's `<disable_collisions>` ([`srdf`]).
//! * **Distances** ([`distance`]), f64, closed form: the self-distance of a posture is
//!   `min over pairs (i, j) of min over shapes s in i, u in j of d(s, u)`; the box clearance
//!   `min over links on moving bodies of min over shapes of d(s, box)`. Signed: negative
//!   when overlapping. Base-fixed links are left out of the box clearance (they do not move
//!   with the motion; whether the scene's box cuts the torso or the table is not a
//!   property of a swing).
//!
//! Body frames are computed once per posture with the z-form loop
//! `Z_j = Z_{j-1} F_j Rz(q_j)` ([`body_frames`]) into reused buffers ([`CollisionScratch`]);
//! the motion-level scans allocate nothing per posture.

pub mod distance;
pub mod distance_f32;
pub mod mesh;
pub mod shapes;
pub mod spheres;
pub mod srdf;

pub use distance::{Aabb, V3};
pub use shapes::Shape;

use super::{Arm, Fixed, ZChain};
use crate::{Error, Result};
use std::path::Path;

/// The closest pair of a posture: `distance` (m, signed) between links `a < b`
/// (indices of [`CollisionModel::link_name`], the order of [`Arm::links`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairDistance {
    /// Signed distance, m.
    pub distance: f64,
    /// First link.
    pub a: usize,
    /// Second link.
    pub b: usize,
}

/// The link closest to a box: `distance` (m, signed) and the link index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkDistance {
    /// Signed distance, m.
    pub distance: f64,
    /// The link ([`CollisionModel::link_name`]).
    pub link: usize,
}

/// The smallest self-distance over a motion: when (sample index and time) and which pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionPairDistance {
    /// The closest pair at the worst sample.
    pub pair: PairDistance,
    /// Sample index.
    pub sample: usize,
    /// Its time, s.
    pub time: f64,
}

/// The smallest box clearance over a motion: when and which link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLinkDistance {
    /// The closest link at the worst sample.
    pub link: LinkDistance,
    /// Sample index.
    pub sample: usize,
    /// Its time, s.
    pub time: f64,
}

#[derive(Clone, Debug)]
struct LinkGeom {
    name: String,
    body: usize,
    shapes: Vec<Shape>,
}

/// Per-link shapes in body frames, and the link pairs that are checked.
#[derive(Clone, Debug)]
pub struct CollisionModel {
    links: Vec<LinkGeom>,
    urdf_links: Vec<String>,
    disabled: Vec<(String, String)>,
    pairs: Vec<(usize, usize)>,
    dof: usize,
    /// Flattened: every shape (body frame), its body, and each link's range.
    shapes: Vec<Shape>,
    shape_body: Vec<usize>,
    ranges: Vec<(usize, usize)>,
}

/// Reused buffers for one posture: body frames and shapes in the base frame.
#[derive(Clone, Debug, Default)]
pub struct CollisionScratch {
    bodies: Vec<Fixed>,
    world: Vec<Shape>,
}

/// The body frames of posture `q`: `out[0]` the base (identity), `out[j + 1] = Z_j =
/// F_0 Rz(q_0) ... F_j Rz(q_j)`. Reuses `out`. Panics if `q.len() != chain.dof()`.
pub fn body_frames(chain: &ZChain, q: &[f64], out: &mut Vec<Fixed>) {
    let n = chain.dof();
    assert_eq!(
        q.len(),
        n,
        "collision: expected {n} joint values, got {}",
        q.len()
    );
    out.clear();
    let mut cur = Fixed::IDENTITY;
    out.push(cur);
    for (f, &qj) in chain.fixed[..n].iter().zip(q) {
        cur = cur.then(f).then(&Fixed::rot_z(qj));
        out.push(cur);
    }
}

impl CollisionModel {
    /// The arm's URDF `<collision>` elements ([`shapes`]); empty for an arm without a URDF
    /// or without collision elements. A mesh is the capsule of its vertices' bounds
    /// ([`mesh`]); a missing or unreadable one is an error naming the link and the file
    /// (see [`CollisionModel::from_arm_with_spheres`] for links whose spheres are given).
    pub fn from_arm(arm: &Arm) -> Result<CollisionModel> {
        Self::build(arm, &[])
    }

    /// Like [`CollisionModel::from_arm`], with the links of a cuRobo sphere file taking
    /// their spheres from it instead of the URDF (so their meshes need no other form).
    /// `path` labels errors.
    pub fn from_arm_with_spheres(
        arm: &Arm,
        yaml: &str,
        path: Option<&Path>,
    ) -> Result<CollisionModel> {
        let names = urdf_link_names(arm);
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let parsed = spheres::parse_spheres(yaml, path, &names)?;
        Self::build(arm, &parsed)
    }

    fn build(arm: &Arm, sphere_links: &[(String, Vec<Shape>)]) -> Result<CollisionModel> {
        let urdf = arm.urdf();
        let mut links = Vec::with_capacity(arm.links().len());
        for lf in arm.links() {
            let mut g = LinkGeom {
                name: lf.name.clone(),
                body: lf.joint.map_or(0, |j| j + 1),
                shapes: Vec::new(),
            };
            if let Some((_, s)) = sphere_links.iter().find(|(n, _)| *n == lf.name) {
                g.shapes = s.iter().map(|s| s.transformed(&lf.offset)).collect();
            } else if let Some(l) = urdf.and_then(|u| u.links.iter().find(|l| l.name == lf.name)) {
                g.shapes = shapes::link_shapes(l, &lf.offset, None)?;
            }
            links.push(g);
        }
        let mut m = CollisionModel {
            links,
            urdf_links: urdf_link_names(arm),
            disabled: Vec::new(),
            pairs: Vec::new(),
            dof: arm.dof(),
            shapes: Vec::new(),
            shape_body: Vec::new(),
            ranges: Vec::new(),
        };
        m.finish();
        Ok(m)
    }

    /// Replaces the shapes of the links named in a cuRobo sphere file ([`spheres`]) by its
    /// spheres (link frames; links off the chain are ignored). `path` labels errors.
    pub fn with_spheres(mut self, arm: &Arm, yaml: &str, path: Option<&Path>) -> Result<Self> {
        let names: Vec<&str> = self.urdf_links.iter().map(String::as_str).collect();
        let parsed = spheres::parse_spheres(yaml, path, &names)?;
        for (name, s) in parsed {
            if let Some(lf) = arm.links().iter().find(|l| l.name == name) {
                if let Some(g) = self.links.iter_mut().find(|g| g.name == name) {
                    g.shapes = s.iter().map(|s| s.transformed(&lf.offset)).collect();
                }
            }
        }
        self.finish();
        Ok(self)
    }

    /// Skips the pairs of an SRDF's `<disable_collisions>` ([`srdf`]); `path` labels errors.
    pub fn with_srdf(mut self, srdf: &str, path: Option<&Path>) -> Result<Self> {
        let names: Vec<&str> = self.urdf_links.iter().map(String::as_str).collect();
        let pairs = srdf::disabled_pairs(srdf, path, &names)?;
        self.disabled.extend(pairs);
        self.finish();
        Ok(self)
    }

    /// Recomputes the checked pairs and the flattened shape arrays.
    fn finish(&mut self) {
        let geo: Vec<usize> = (0..self.links.len())
            .filter(|&i| !self.links[i].shapes.is_empty())
            .collect();
        self.pairs.clear();
        for x in 0..geo.len() {
            for y in x + 2..geo.len() {
                let (a, b) = (&self.links[geo[x]], &self.links[geo[y]]);
                let off = self
                    .disabled
                    .iter()
                    .any(|(p, q)| (*p == a.name && *q == b.name) || (*p == b.name && *q == a.name));
                if a.body != b.body && !off {
                    self.pairs.push((geo[x], geo[y]));
                }
            }
        }
        self.shapes.clear();
        self.shape_body.clear();
        self.ranges.clear();
        for g in &self.links {
            let start = self.shapes.len();
            self.shapes.extend_from_slice(&g.shapes);
            self.shape_body
                .extend(std::iter::repeat_n(g.body, g.shapes.len()));
            self.ranges.push((start, self.shapes.len()));
        }
    }

    /// Whether no link has geometry.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The checked link pairs `(a, b)`, `a < b`.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Number of links (every chain link, with or without geometry; [`Arm::links`]' order).
    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    /// The URDF name of link `i`. Panics if `i >= link_count()`.
    pub fn link_name(&self, i: usize) -> &str {
        &self.links[i].name
    }

    /// Link `i`'s body: `0` the base, `j + 1` the frame after joint `j`.
    pub fn link_body(&self, i: usize) -> usize {
        self.links[i].body
    }

    /// Link `i`'s shapes in its body frame.
    pub fn link_shapes(&self, i: usize) -> &[Shape] {
        &self.links[i].shapes
    }

    /// Fresh buffers for [`CollisionModel::self_distance_with`] and friends.
    pub fn scratch(&self) -> CollisionScratch {
        CollisionScratch {
            bodies: Vec::with_capacity(self.dof + 1),
            world: vec![
                Shape::Sphere {
                    center: [0.0; 3],
                    radius: 0.0
                };
                self.shapes.len()
            ],
        }
    }

    /// Every shape in the base frame at posture `q` (in `s.world`).
    fn place(&self, arm: &Arm, q: &[f64], s: &mut CollisionScratch) {
        body_frames(arm.zchain(), q, &mut s.bodies);
        s.world.resize(
            self.shapes.len(),
            Shape::Sphere {
                center: [0.0; 3],
                radius: 0.0,
            },
        );
        for ((w, sh), &b) in s.world.iter_mut().zip(&self.shapes).zip(&self.shape_body) {
            *w = sh.transformed(&s.bodies[b]);
        }
    }

    /// The closest checked pair at posture `q`; `None` when no pair is checked.
    /// Panics if `q.len() != arm.dof()`.
    pub fn self_distance(&self, arm: &Arm, q: &[f64]) -> Option<PairDistance> {
        self.self_distance_with(&mut self.scratch(), arm, q)
    }

    /// [`CollisionModel::self_distance`] with reused buffers.
    pub fn self_distance_with(
        &self,
        s: &mut CollisionScratch,
        arm: &Arm,
        q: &[f64],
    ) -> Option<PairDistance> {
        if self.pairs.is_empty() {
            return None;
        }
        self.place(arm, q, s);
        let mut best: Option<PairDistance> = None;
        for &(a, b) in &self.pairs {
            let (ra, rb) = (self.ranges[a], self.ranges[b]);
            for sa in &s.world[ra.0..ra.1] {
                for sb in &s.world[rb.0..rb.1] {
                    let d = shapes::shape_distance(sa, sb);
                    if best.is_none_or(|p| d < p.distance) {
                        best = Some(PairDistance { distance: d, a, b });
                    }
                }
            }
        }
        best
    }

    /// The link on a moving body closest to the box at posture `q`; `None` when no moving
    /// link has geometry. Panics if `q.len() != arm.dof()`.
    pub fn box_distance(&self, arm: &Arm, q: &[f64], bx: &Aabb) -> Option<LinkDistance> {
        self.box_distance_with(&mut self.scratch(), arm, q, bx)
    }

    /// [`CollisionModel::box_distance`] with reused buffers.
    pub fn box_distance_with(
        &self,
        s: &mut CollisionScratch,
        arm: &Arm,
        q: &[f64],
        bx: &Aabb,
    ) -> Option<LinkDistance> {
        self.place(arm, q, s);
        let mut best: Option<LinkDistance> = None;
        for (link, &(lo, hi)) in self.ranges.iter().enumerate() {
            if self.links[link].body == 0 {
                continue;
            }
            for sh in &s.world[lo..hi] {
                let d = shapes::shape_box_distance(sh, bx);
                if best.is_none_or(|p| d < p.distance) {
                    best = Some(LinkDistance { distance: d, link });
                }
            }
        }
        best
    }

    /// Every link's clearance from the box at `q` into `out` (one per link; `+inf` for a
    /// link without geometry, and for base-fixed links). Panics if `out.len() !=
    /// link_count()` or `q.len() != arm.dof()`.
    pub fn link_box_distances(
        &self,
        s: &mut CollisionScratch,
        arm: &Arm,
        q: &[f64],
        bx: &Aabb,
        out: &mut [f64],
    ) {
        assert_eq!(out.len(), self.links.len(), "one output per link");
        self.place(arm, q, s);
        for (link, &(lo, hi)) in self.ranges.iter().enumerate() {
            out[link] = if self.links[link].body == 0 {
                f64::INFINITY
            } else {
                s.world[lo..hi]
                    .iter()
                    .map(|sh| shapes::shape_box_distance(sh, bx))
                    .fold(f64::INFINITY, f64::min)
            };
        }
    }

    fn check_motion(&self, arm: &Arm, times: &[f64], positions: &[f64]) -> Result<()> {
        if arm.dof() != self.dof {
            return Err(Error::Dimension {
                what: "collision model joints".into(),
                expected: self.dof,
                got: arm.dof(),
            });
        }
        if positions.len() != times.len() * self.dof {
            return Err(Error::Dimension {
                what: "motion positions (samples x joints)".into(),
                expected: times.len() * self.dof,
                got: positions.len(),
            });
        }
        Ok(())
    }

    /// The smallest self-distance over a sampled motion (`positions` row-major
    /// `[sample][joint]` in the arm's joint order, `times` one per sample): which pair,
    /// when. `Ok(None)` when no pair is checked or there are no samples; the first sample
    /// wins ties.
    pub fn motion_self_distance(
        &self,
        arm: &Arm,
        times: &[f64],
        positions: &[f64],
    ) -> Result<Option<MotionPairDistance>> {
        self.check_motion(arm, times, positions)?;
        let mut s = self.scratch();
        let mut best: Option<MotionPairDistance> = None;
        for (k, (&time, q)) in times
            .iter()
            .zip(positions.chunks_exact(self.dof.max(1)))
            .enumerate()
        {
            if let Some(pair) = self.self_distance_with(&mut s, arm, q) {
                if best.is_none_or(|b| pair.distance < b.pair.distance) {
                    best = Some(MotionPairDistance {
                        pair,
                        sample: k,
                        time,
                    });
                }
            }
        }
        Ok(best)
    }

    /// The smallest clearance of any moving link from the box over a sampled motion (as
    /// [`CollisionModel::motion_self_distance`]): which link, when.
    pub fn motion_box_distance(
        &self,
        arm: &Arm,
        times: &[f64],
        positions: &[f64],
        bx: &Aabb,
    ) -> Result<Option<MotionLinkDistance>> {
        self.check_motion(arm, times, positions)?;
        let mut s = self.scratch();
        let mut best: Option<MotionLinkDistance> = None;
        for (k, (&time, q)) in times
            .iter()
            .zip(positions.chunks_exact(self.dof.max(1)))
            .enumerate()
        {
            if let Some(link) = self.box_distance_with(&mut s, arm, q, bx) {
                if best.is_none_or(|b| link.distance < b.link.distance) {
                    best = Some(MotionLinkDistance {
                        link,
                        sample: k,
                        time,
                    });
                }
            }
        }
        Ok(best)
    }
}

fn urdf_link_names(arm: &Arm) -> Vec<String> {
    match arm.urdf() {
        Some(u) => u.links.iter().map(|l| l.name.clone()).collect(),
        None => arm.links().iter().map(|l| l.name.clone()).collect(),
    }
}
