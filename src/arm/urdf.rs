//! URDF loading: the serial chain of revolute joints between a base link and a tip link,
//! rewritten into the canonical z-form ([`super::chain`]).
//!
//! * The path is found by walking parent joints up from the tip link to the base link
//!   (a URDF is a tree, so the path is unique when it exists).
//! * `fixed` joints on the path are multiplied into the neighbouring fixed transforms.
//! * `revolute` joints keep their `<limit lower upper>`; `continuous` joints get
//!   `(-inf, inf)`. A joint's `<limit velocity>` (rad/s) is kept where it is positive and
//!   finite (`None` otherwise: no velocity limit).
//! * `prismatic`, `floating`, `planar`, `spherical` joints, `mimic` joints, zero axes and
//!   revolute joints with `lower >= upper` (or no `<limit>`) are refused with [`Error::Robot`] naming the joint.
//! * Without an explicit base, the tree's root link is the base; without an explicit tip,
//!   the unique leaf link is the tip (several leaves, i.e. a branching tree, is an error
//!   listing them).

use super::chain::Fixed;
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// A link on the chain and where it sits: `T_link = Z_joint * offset`, where `Z_joint` is
/// the frame after `F_joint Rz(q_joint)` (or the base frame when `joint` is `None`).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkFrame {
    /// URDF link name.
    pub name: String,
    /// The last joint before this link on the chain.
    pub joint: Option<usize>,
    /// Fixed transform from that joint's z-form frame (or the base) to the link frame.
    pub offset: Fixed,
}

/// What the URDF loader produces.
#[derive(Clone, Debug)]
pub struct ParsedChain {
    /// Robot name from the URDF.
    pub robot: String,
    /// Base link name.
    pub base: String,
    /// Tip link name.
    pub tip: String,
    /// Revolute/continuous joint names, base to tip.
    pub joint_names: Vec<String>,
    /// Joint limits in radians.
    pub limits: Vec<(f64, f64)>,
    /// Joint velocity limits `<limit velocity>`, rad/s (`None`: not given).
    pub velocity_limits: Vec<Option<f64>>,
    /// `F_0 .. F_{n-1}, F_tip`.
    pub fixed: Vec<Fixed>,
    /// Every link on the path, base to tip.
    pub links: Vec<LinkFrame>,
    /// The whole parsed URDF (its inertials, collision elements and joint `<limit>`s are
    /// read from here by [`crate::arm`]'s dynamics, collision and limits modules).
    pub robot_description: std::sync::Arc<urdf_rs::Robot>,
}

fn robot_err(path: Option<&Path>, message: impl Into<String>) -> Error {
    Error::Robot {
        path: path.map(Path::to_path_buf),
        message: message.into(),
    }
}

/// Parses URDF text and extracts the chain `base -> tip`. `path` labels errors, and its
/// folder is where the collision meshes' relative and `package://` file names are
/// resolved ([`super::collision::mesh::resolve`]; the current folder without a path): the
/// kept [`ParsedChain::robot_description`] holds the resolved names.
pub fn parse_chain(
    text: &str,
    path: Option<&Path>,
    base: Option<&str>,
    tip: Option<&str>,
) -> Result<ParsedChain> {
    let mut robot = urdf_rs::read_from_string(text)
        .map_err(|e| robot_err(path, format!("not a valid URDF: {e}")))?;
    resolve_meshes(&mut robot, path.and_then(Path::parent));
    let robot = std::sync::Arc::new(robot);
    extract(&robot, path, base, tip)
}

/// Every `<collision>` mesh file name of `robot` resolved against `dir`.
fn resolve_meshes(robot: &mut urdf_rs::Robot, dir: Option<&Path>) {
    for c in robot.links.iter_mut().flat_map(|l| l.collision.iter_mut()) {
        if let urdf_rs::Geometry::Mesh { filename, .. } = &mut c.geometry {
            let p = super::collision::mesh::resolve(filename, dir);
            *filename = p.to_string_lossy().into_owned();
        }
    }
}

fn extract(
    robot: &std::sync::Arc<urdf_rs::Robot>,
    path: Option<&Path>,
    base: Option<&str>,
    tip: Option<&str>,
) -> Result<ParsedChain> {
    let tree = Tree::new(robot, path)?;
    let base_name = tree.base(base)?;
    let tip_name = tree.tip(tip, &base_name)?;
    let path_joints = tree.joints_between(&base_name, &tip_name)?;
    let folded = fold_joints(robot, path, &base_name, &path_joints)?;
    if folded.joint_names.is_empty() {
        return Err(robot_err(
            path,
            format!("no revolute joint between `{base_name}` and `{tip_name}`"),
        ));
    }
    Ok(ParsedChain {
        robot: robot.name.clone(),
        base: base_name,
        tip: tip_name,
        joint_names: folded.joint_names,
        limits: folded.limits,
        velocity_limits: folded.velocity_limits,
        fixed: folded.fixed,
        links: folded.links,
        robot_description: robot.clone(),
    })
}

/// The URDF's link tree: its links, each child link's parent joint, the links that have
/// children; checked (every joint's links defined, one parent joint per link).
struct Tree<'r> {
    robot: &'r urdf_rs::Robot,
    path: Option<&'r Path>,
    link_names: Vec<&'r str>,
    /// child link -> joint index
    parent_joint: HashMap<&'r str, usize>,
    has_children: HashMap<&'r str, bool>,
}

impl<'r> Tree<'r> {
    fn new(robot: &'r urdf_rs::Robot, path: Option<&'r Path>) -> Result<Tree<'r>> {
        let link_names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        if link_names.is_empty() {
            return Err(robot_err(path, "the URDF has no links"));
        }
        let mut parent_joint: HashMap<&str, usize> = HashMap::new();
        let mut has_children: HashMap<&str, bool> = HashMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            for l in [&j.parent.link, &j.child.link] {
                if !link_names.contains(&l.as_str()) {
                    return Err(robot_err(
                        path,
                        format!(
                            "joint `{}` refers to link `{l}`, which is not defined",
                            j.name
                        ),
                    ));
                }
            }
            if parent_joint.insert(j.child.link.as_str(), k).is_some() {
                return Err(robot_err(
                    path,
                    format!("link `{}` has two parent joints (not a tree)", j.child.link),
                ));
            }
            has_children.insert(j.parent.link.as_str(), true);
        }
        Ok(Tree {
            robot,
            path,
            link_names,
            parent_joint,
            has_children,
        })
    }

    fn check_link(&self, name: &str, role: &str) -> Result<()> {
        if self.link_names.contains(&name) {
            Ok(())
        } else {
            Err(robot_err(
                self.path,
                format!(
                    "{role} link `{name}` is not in the URDF (links: {})",
                    self.link_names.join(", ")
                ),
            ))
        }
    }

    /// The base link: the given one, else the tree's one root.
    fn base(&self, base: Option<&str>) -> Result<String> {
        if let Some(b) = base {
            self.check_link(b, "base")?;
            return Ok(b.to_string());
        }
        let roots: Vec<&str> = self
            .link_names
            .iter()
            .copied()
            .filter(|l| !self.parent_joint.contains_key(l))
            .collect();
        if roots.len() != 1 {
            return Err(robot_err(
                self.path,
                format!(
                    "expected one root link, found {} ({}); give the base link",
                    roots.len(),
                    roots.join(", ")
                ),
            ));
        }
        Ok(roots[0].to_string())
    }

    /// The tip link: the given one, else the one leaf below `base_name`.
    fn tip(&self, tip: Option<&str>, base_name: &str) -> Result<String> {
        if let Some(t) = tip {
            self.check_link(t, "tip")?;
            return Ok(t.to_string());
        }
        let leaves: Vec<&str> = self
            .link_names
            .iter()
            .copied()
            .filter(|l| !self.has_children.contains_key(l))
            .filter(|l| is_below(l, base_name, &self.parent_joint, self.robot))
            .collect();
        match leaves.len() {
            1 => Ok(leaves[0].to_string()),
            0 => Err(robot_err(
                self.path,
                format!("no link below base `{base_name}`: the chain has no joints"),
            )),
            _ => Err(robot_err(
                self.path,
                format!(
                    "the tree branches below `{base_name}` (leaves: {}); give the tip link",
                    leaves.join(", ")
                ),
            )),
        }
    }

    /// The joints from `base_name` down to `tip_name`, in order (walked up from the tip).
    fn joints_between(&self, base_name: &str, tip_name: &str) -> Result<Vec<usize>> {
        let mut path_joints: Vec<usize> = Vec::new();
        let mut cur = tip_name;
        while cur != base_name {
            match self.parent_joint.get(cur) {
                Some(&k) => {
                    path_joints.push(k);
                    cur = self.robot.joints[k].parent.link.as_str();
                    if path_joints.len() > self.robot.joints.len() {
                        return Err(robot_err(self.path, "the joint graph has a cycle"));
                    }
                }
                None => {
                    return Err(robot_err(
                        self.path,
                        format!("there is no chain from base `{base_name}` down to tip `{tip_name}` (reached root `{cur}`)"),
                    ))
                }
            }
        }
        path_joints.reverse();
        Ok(path_joints)
    }
}

/// The chain's joints folded into the canonical z-form (the fixed joints absorbed).
struct Folded {
    joint_names: Vec<String>,
    limits: Vec<(f64, f64)>,
    velocity_limits: Vec<Option<f64>>,
    fixed: Vec<Fixed>,
    links: Vec<LinkFrame>,
}

/// Folds the joints `path_joints` (base to tip) into `F_0 Rz(q_0) ... F_tip`: every
/// revolute joint's axis rotated onto z (`Q`), the fixed joints' origins accumulated into
/// the next `F`, and each link's frame as an offset from its joint's frame.
fn fold_joints(
    robot: &urdf_rs::Robot,
    path: Option<&Path>,
    base_name: &str,
    path_joints: &[usize],
) -> Result<Folded> {
    let mut f = Folded {
        joint_names: Vec::new(),
        limits: Vec::new(),
        velocity_limits: Vec::new(),
        fixed: Vec::new(),
        links: vec![LinkFrame {
            name: base_name.to_string(),
            joint: None,
            offset: Fixed::IDENTITY,
        }],
    };
    // Accumulated URDF transform since the last revolute joint's child frame (or base),
    // and that joint's Q (axis rotation).
    let mut acc = Fixed::IDENTITY;
    let mut q_prev = Fixed::IDENTITY;
    for &k in path_joints {
        let j = &robot.joints[k];
        let origin = Fixed::from_xyz_rpy(*j.origin.xyz, *j.origin.rpy);
        for v in j.origin.xyz.iter().chain(j.origin.rpy.iter()) {
            if !v.is_finite() {
                return Err(robot_err(
                    path,
                    format!("joint `{}`: origin is not finite", j.name),
                ));
            }
        }
        match j.joint_type {
            urdf_rs::JointType::Fixed => {
                acc = acc.then(&origin);
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                if j.mimic.is_some() {
                    return Err(robot_err(path, format!("joint `{}` is a mimic joint, which is not supported", j.name)));
                }
                let a = *j.axis.xyz;
                let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if !norm.is_finite() || norm < 1e-12 {
                    return Err(robot_err(path, format!("joint `{}`: axis {a:?} is zero or not finite", j.name)));
                }
                let axis = [a[0] / norm, a[1] / norm, a[2] / norm];
                let q = Fixed::z_to_axis(axis);
                let a_i = acc.then(&origin);
                f.fixed.push(q_prev.inverse().then(&a_i).then(&q).cleaned());
                let lim = joint_range(j, path)?;
                f.joint_names.push(j.name.clone());
                f.limits.push(lim);
                let v = j.limit.velocity;
                f.velocity_limits
                    .push((v.is_finite() && v > 0.0).then_some(v));
                q_prev = q;
                acc = Fixed::IDENTITY;
            }
            ref other => {
                return Err(robot_err(
                    path,
                    format!(
                        "joint `{}` is {other:?}; only revolute, continuous and fixed joints are supported",
                        j.name
                    ),
                ))
            }
        }
        let joint = if f.joint_names.is_empty() {
            None
        } else {
            Some(f.joint_names.len() - 1)
        };
        let offset = if joint.is_some() {
            q_prev.inverse().then(&acc).cleaned()
        } else {
            acc
        };
        f.links.push(LinkFrame {
            name: j.child.link.clone(),
            joint,
            offset,
        });
    }
    // F_tip = Q_{n-1}^T A_tip (with no revolute joint the caller refuses the chain).
    // F_0 = A_0 Q_0 (q_prev for joint 0 was identity, so the formula above already holds).
    f.fixed.push(q_prev.inverse().then(&acc).cleaned());
    Ok(f)
}

/// A revolute joint's range `[lower, upper]` (a continuous joint's is unbounded).
fn joint_range(j: &urdf_rs::Joint, path: Option<&Path>) -> Result<(f64, f64)> {
    if j.joint_type == urdf_rs::JointType::Continuous {
        return Ok((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    if lo == hi {
        return Err(robot_err(
            path,
            format!(
                "revolute joint `{}` has no range (missing <limit lower upper>, or lower == upper = {lo}); use type=\"continuous\" for an unlimited joint",
                j.name
            ),
        ));
    }
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return Err(robot_err(
            path,
            format!("joint `{}`: limit lower {lo} > upper {hi}", j.name),
        ));
    }
    Ok((lo, hi))
}

fn is_below(
    link: &str,
    base: &str,
    parent_joint: &HashMap<&str, usize>,
    robot: &urdf_rs::Robot,
) -> bool {
    let mut cur = link;
    for _ in 0..=robot.joints.len() {
        if cur == base {
            return true;
        }
        match parent_joint.get(cur) {
            Some(&k) => cur = robot.joints[k].parent.link.as_str(),
            None => return false,
        }
    }
    false
}
