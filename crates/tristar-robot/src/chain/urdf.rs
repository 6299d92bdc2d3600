//! A [`Chain`] read from a parsed URDF, in stages: the links and joints indexed and checked as a tree, the path from
//! the base up to the common ancestor and down to the tip, the base side's links (fixed joints only), the tip side's
//! movable joints with the fixed joints between them folded into their origins, and the links rigidly attached to
//! any of those.

use std::collections::{HashMap, HashSet};

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;

use super::{Capsule, Chain, Joint, JointKind, Link};
use crate::error::ModelError;

/// The largest joint offset accepted from a URDF (m).
const MAX_OFFSET: f64 = 1e3;

fn pose_from_urdf(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, ya))
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn capsule_from_collision(c: &urdf_rs::Collision) -> Option<Capsule> {
    let t = pose_from_urdf(&c.origin);
    let seg = |half: f64, axis: Vector3<f64>, radius: f64| {
        let a = t * Point3::from(axis * half);
        let b = t * Point3::from(-axis * half);
        Capsule { a, b, radius }
    };
    match &c.geometry {
        urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
            Some(seg(length / 2.0, Vector3::z(), *radius))
        }
        urdf_rs::Geometry::Sphere { radius } => Some(seg(0.0, Vector3::z(), *radius)),
        urdf_rs::Geometry::Box { size } => {
            let s = size.0;
            let (i, _) = s.iter().enumerate().fold((0, f64::MIN), |m, (i, &v)| if v > m.1 { (i, v) } else { m });
            let mut axis = Vector3::zeros();
            axis[i] = 1.0;
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let radius = ((s[j] / 2.0).powi(2) + (s[k] / 2.0).powi(2)).sqrt();
            Some(seg((s[i] / 2.0 - radius).max(0.0), axis, radius))
        }
        urdf_rs::Geometry::Mesh { .. } => None,
    }
}

fn is_fixed(j: &urdf_rs::Joint) -> bool {
    j.joint_type == urdf_rs::JointType::Fixed
}

/// The chain from link `base` to link `tip` of `robot`; `source_name` names the URDF in errors.
pub(super) fn chain_from_urdf<'a>(
    robot: &'a urdf_rs::Robot,
    source_name: &'a str,
    base: &'a str,
    tip: &'a str,
) -> Result<Chain, ModelError> {
    let tree = UrdfTree::new(robot, source_name)?;
    for name in [base, tip] {
        if !tree.link_index.contains_key(name) {
            return Err(tree.missing(name));
        }
    }
    let path = tree.path(base, tip)?;
    let mut links = LinkSet::default();
    let t_base_link = tree.base_side(base, tip, &path.up, &mut links)?;
    let (joints, t_last_tip) = tree.tip_side(&path.down, t_base_link, &mut links)?;
    tree.rigid_branches(&mut links)?;
    Ok(Chain::assemble(robot.name.clone(), base.to_string(), tip.to_string(), joints, links.links, t_last_tip))
}

/// A URDF robot as a tree: its links by name, each link's parent joint and each link's child joints (indices into
/// the robot's joints). Built only when link and joint names are unique, every joint joins two different existing
/// links and no link is the child of two joints.
struct UrdfTree<'a> {
    robot: &'a urdf_rs::Robot,
    source_name: &'a str,
    link_index: HashMap<&'a str, usize>,
    parent_of: HashMap<&'a str, usize>,
    children: HashMap<&'a str, Vec<usize>>,
}

/// The joints between the base and the tip: `up` climbed from the base to the common ancestor (against their
/// direction), then `down` from it to the tip.
struct ChainPath {
    up: Vec<usize>,
    down: Vec<usize>,
}

/// The links the chain knows so far, each once.
#[derive(Default)]
struct LinkSet<'a> {
    links: Vec<Link>,
    included: HashSet<&'a str>,
}

impl<'a> UrdfTree<'a> {
    fn new(robot: &'a urdf_rs::Robot, source_name: &'a str) -> Result<Self, ModelError> {
        let mut tree = Self {
            robot,
            source_name,
            link_index: HashMap::new(),
            parent_of: HashMap::new(),
            children: HashMap::new(),
        };
        for (i, l) in robot.links.iter().enumerate() {
            if tree.link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::Duplicate { source_name: tree.src(), what: "link", name: l.name.clone() });
            }
        }
        let mut joint_names = HashSet::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(ModelError::Duplicate { source_name: tree.src(), what: "joint", name: joint.name.clone() });
            }
            for l in [&joint.parent.link, &joint.child.link] {
                if !tree.link_index.contains_key(l.as_str()) {
                    return Err(tree.missing(l));
                }
            }
            if joint.parent.link == joint.child.link {
                return Err(ModelError::Loop {
                    source_name: tree.src(),
                    link: joint.child.link.clone(),
                    why: format!("joint `{}` connects the link to itself", joint.name),
                });
            }
            if let Some(&other) = tree.parent_of.get(joint.child.link.as_str()) {
                return Err(ModelError::Loop {
                    source_name: tree.src(),
                    link: joint.child.link.clone(),
                    why: format!(
                        "it is the child of both `{}` and `{}` (a URDF must be a tree)",
                        robot.joints[other].name, joint.name
                    ),
                });
            }
            tree.parent_of.insert(joint.child.link.as_str(), j);
            tree.children.entry(joint.parent.link.as_str()).or_default().push(j);
        }
        Ok(tree)
    }

    fn src(&self) -> String {
        self.source_name.to_string()
    }

    /// The error for a link the URDF does not have, naming (the first 40 of) those it has.
    fn missing(&self, link: &str) -> ModelError {
        let mut names: Vec<&str> = self.robot.links.iter().map(|l| l.name.as_str()).collect();
        names.truncate(40);
        ModelError::MissingLink { source_name: self.src(), link: link.to_string(), available: names.join(", ") }
    }

    /// The joints from `start` up to the root, child to root.
    fn climb(&self, start: &'a str) -> Result<Vec<usize>, ModelError> {
        let mut out = Vec::new();
        let mut link = start;
        while let Some(&j) = self.parent_of.get(link) {
            out.push(j);
            if out.len() > self.robot.joints.len() {
                return Err(ModelError::Loop {
                    source_name: self.src(),
                    link: link.to_string(),
                    why: "following parent joints from it never reaches a root link".to_string(),
                });
            }
            link = self.robot.joints[j].parent.link.as_str();
        }
        Ok(out)
    }

    /// The path from `base` to `tip` through their common ancestor.
    fn path(&self, base: &'a str, tip: &'a str) -> Result<ChainPath, ModelError> {
        let joints = &self.robot.joints;
        let tip_up = self.climb(tip)?;
        let base_up = self.climb(base)?;
        // links that are ancestors of (or equal to) the tip, with their depth index in tip_up
        let mut tip_ancestors: HashMap<&str, usize> = HashMap::new();
        tip_ancestors.insert(tip, 0);
        for (k, &j) in tip_up.iter().enumerate() {
            tip_ancestors.insert(joints[j].parent.link.as_str(), k + 1);
        }
        // find the common ancestor by climbing from the base
        let mut up = Vec::new(); // joints climbed from base to the common ancestor
        let mut common = base;
        let mut found = tip_ancestors.contains_key(base);
        if !found {
            for &j in &base_up {
                up.push(j);
                common = joints[j].parent.link.as_str();
                if tip_ancestors.contains_key(common) {
                    found = true;
                    break;
                }
            }
        }
        let no_path = |why: &str| ModelError::NoPath {
            source_name: self.src(),
            base: base.to_string(),
            tip: tip.to_string(),
            why: why.to_string(),
        };
        if !found {
            return Err(no_path("they are in different trees"));
        }
        if tip == common && base != tip {
            return Err(no_path("the tip is an ancestor of the base; swap base and tip"));
        }
        let down_count = tip_ancestors[common];
        let down: Vec<usize> = tip_up[..down_count].iter().rev().copied().collect();
        Ok(ChainPath { up, down })
    }

    /// A joint on the path, or rigidly attached to it, checked: finite origin of at most [`MAX_OFFSET`], no mimic,
    /// a supported kind with a finite non-zero axis and (but for continuous joints) proper limits.
    fn check_joint(&self, j: &urdf_rs::Joint) -> Result<(), ModelError> {
        let bad = |field: &'static str, value: String, expected: &'static str| ModelError::BadNumber {
            source_name: self.src(),
            item: "joint",
            name: j.name.clone(),
            field,
            value,
            expected,
        };
        // a joint offset past a kilometre is a unit error or a corrupt file, and products of such numbers
        // overflow to infinity in FK
        if !finite3(&j.origin.xyz.0) || j.origin.xyz.0.iter().any(|v| v.abs() > MAX_OFFSET) {
            return Err(bad("origin xyz", format!("{:?}", j.origin.xyz.0), "finite numbers of at most 1000 m"));
        }
        if !finite3(&j.origin.rpy.0) {
            return Err(bad("origin rpy", format!("{:?}", j.origin.rpy.0), "finite numbers (radians)"));
        }
        if let Some(m) = &j.mimic {
            return Err(ModelError::Mimic {
                source_name: self.src(),
                joint: j.name.clone(),
                mimicked: m.joint.clone(),
            });
        }
        match j.joint_type {
            urdf_rs::JointType::Fixed => Ok(()),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => {
                let a = j.axis.xyz.0;
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if !finite3(&a) || n < 1e-9 {
                    return Err(bad("axis xyz", format!("{a:?}"), "a finite, non-zero direction"));
                }
                if j.joint_type != urdf_rs::JointType::Continuous {
                    let (lo, hi) = (j.limit.lower, j.limit.upper);
                    let both_inf = lo == f64::NEG_INFINITY && hi == f64::INFINITY;
                    if lo.is_nan() || hi.is_nan() || !(both_inf || (lo.is_finite() && hi.is_finite())) {
                        return Err(bad(
                            "limit lower/upper",
                            format!("{lo} / {hi}"),
                            "finite limits (or none at all for URDF 1.2)",
                        ));
                    }
                    if lo >= hi {
                        return Err(bad(
                            "limit lower/upper",
                            format!("{lo} / {hi}"),
                            "lower < upper (a <limit> tag is required for revolute and prismatic joints)",
                        ));
                    }
                }
                Ok(())
            }
            ref other => Err(ModelError::UnsupportedJoint {
                source_name: self.src(),
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            }),
        }
    }

    /// A link's collision shapes checked: finite origins and finite, non-negative sizes.
    fn check_link_shapes(&self, name: &str) -> Result<(), ModelError> {
        for c in &self.robot.links[self.link_index[name]].collision {
            let ok = finite3(&c.origin.xyz.0)
                && finite3(&c.origin.rpy.0)
                && match &c.geometry {
                    urdf_rs::Geometry::Box { size } => size.0.iter().all(|v| v.is_finite() && *v >= 0.0),
                    urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
                        radius.is_finite() && length.is_finite() && *radius >= 0.0 && *length >= 0.0
                    }
                    urdf_rs::Geometry::Sphere { radius } => radius.is_finite() && *radius >= 0.0,
                    urdf_rs::Geometry::Mesh { .. } => true,
                };
            if !ok {
                return Err(ModelError::BadNumber {
                    source_name: self.src(),
                    item: "link",
                    name: name.to_string(),
                    field: "collision",
                    value: format!("{:?}", c.geometry),
                    expected: "finite, non-negative sizes and a finite origin",
                });
            }
        }
        Ok(())
    }

    /// The link `name` (its shapes checked) at `t_joint_link` after joint `after_joint`, added to `links`.
    fn add_link(
        &self,
        links: &mut LinkSet<'a>,
        name: &'a str,
        after_joint: Option<usize>,
        t_joint_link: Pose,
    ) -> Result<(), ModelError> {
        self.check_link_shapes(name)?;
        let l = &self.robot.links[self.link_index[name]];
        let collision = l.collision.iter().filter_map(capsule_from_collision).collect();
        links.links.push(Link { name: name.to_string(), after_joint, t_joint_link, collision });
        links.included.insert(name);
        Ok(())
    }

    /// The base link and the links climbed from it to the common ancestor, through fixed joints only; the pose of
    /// the common ancestor in the base link.
    fn base_side(&self, base: &'a str, tip: &str, up: &[usize], links: &mut LinkSet<'a>) -> Result<Pose, ModelError> {
        let mut t_base_link = Pose::identity();
        self.add_link(links, base, None, t_base_link)?;
        for &j in up {
            let joint = &self.robot.joints[j];
            self.check_joint(joint)?;
            if !is_fixed(joint) {
                return Err(ModelError::ReversedJoint {
                    source_name: self.src(),
                    base: base.to_string(),
                    tip: tip.to_string(),
                    joint: joint.name.clone(),
                });
            }
            t_base_link *= pose_from_urdf(&joint.origin).inverse();
            self.add_link(links, joint.parent.link.as_str(), None, t_base_link)?;
        }
        Ok(t_base_link)
    }

    /// Down the path to the tip from the common ancestor (at `t_base_link`): the movable joints, each fixed joint
    /// folded into the next movable joint's origin (or into the tip's pose), and every link passed. The joints and
    /// the tip's pose in the last movable joint's child frame.
    fn tip_side(
        &self,
        down: &[usize],
        t_base_link: Pose,
        links: &mut LinkSet<'a>,
    ) -> Result<(Vec<Joint>, Pose), ModelError> {
        let mut joints: Vec<Joint> = Vec::new();
        let mut pending = t_base_link; // pose of the current link in the frame of the last movable joint's child
        let mut current: Option<usize> = None;
        for &j in down {
            let joint = &self.robot.joints[j];
            self.check_joint(joint)?;
            let origin = pose_from_urdf(&joint.origin);
            let child = joint.child.link.as_str();
            if is_fixed(joint) {
                pending *= origin;
            } else {
                joints.push(movable_joint(joint, pending * origin));
                pending = Pose::identity();
                current = Some(joints.len() - 1);
            }
            self.add_link(links, child, current, pending)?;
        }
        Ok((joints, pending))
    }

    /// The rigid side branches: every link attached by a fixed joint to a link the chain knows, and so on.
    fn rigid_branches(&self, links: &mut LinkSet<'a>) -> Result<(), ModelError> {
        let mut k = 0;
        while k < links.links.len() {
            let (after, t_parent) = (links.links[k].after_joint, links.links[k].t_joint_link);
            if let Some(js) = self.children.get(links.links[k].name.as_str()) {
                for &j in js {
                    let joint = &self.robot.joints[j];
                    let child = joint.child.link.as_str();
                    if !is_fixed(joint) || links.included.contains(child) {
                        continue;
                    }
                    self.check_joint(joint)?;
                    self.add_link(links, child, after, t_parent * pose_from_urdf(&joint.origin))?;
                }
            }
            k += 1;
        }
        Ok(())
    }
}

/// A movable URDF joint (checked) whose frame at zero is `t_prev_joint` in the previous movable joint's child frame.
fn movable_joint(joint: &urdf_rs::Joint, t_prev_joint: Pose) -> Joint {
    let kind = match joint.joint_type {
        urdf_rs::JointType::Revolute if joint.limit.lower.is_finite() => JointKind::Revolute,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Continuous,
        _ => JointKind::Prismatic,
    };
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (joint.limit.lower, joint.limit.upper),
    };
    Joint {
        name: joint.name.clone(),
        kind,
        axis: Vector3::from(joint.axis.xyz.0).normalize(),
        t_prev_joint,
        lower,
        upper,
        velocity: if joint.limit.velocity.is_finite() { joint.limit.velocity } else { 0.0 },
        child_link: joint.child.link.to_string(),
    }
}
