//! Serial kinematic chains read from URDF: the movable joints between a base link and a tip link, with the fixed
//! joints folded into the joint origins.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::error::ModelError;
use crate::fk::{X4, Xf};

/// The kind of a movable joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the axis within `[lower, upper]` (radians).
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis within `[lower, upper]` (metres).
    Prismatic,
}

/// One movable joint of a [`Chain`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The unit joint axis in the joint frame (= the child link frame), as in the URDF `axis` tag.
    pub axis: Vector3<f64>,
    /// The joint frame at zero joint value, in the child-link frame of the previous movable joint (or in the base
    /// link for the first joint). Fixed joints in between are folded in.
    pub t_prev_joint: Pose,
    /// Lower limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Velocity limit from the URDF (rad/s or m/s); 0 when not given.
    pub velocity: f64,
    /// The URDF child link of this joint.
    pub child_link: String,
}

impl Joint {
    /// Whether `value` lies within the joint's limits (with `tolerance`).
    pub fn within_limits(&self, value: f64, tolerance: f64) -> bool {
        value >= self.lower - tolerance && value <= self.upper + tolerance
    }
}

/// A capsule: all points within `radius` of the segment `a`-`b`, in a link frame. Spheres have `a == b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capsule {
    /// One end of the segment.
    pub a: Point3<f64>,
    /// The other end.
    pub b: Point3<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// A link whose pose the chain knows: every link on the base-tip path and every link rigidly attached to one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// The URDF link name.
    pub name: String,
    /// Index of the last movable joint before this link (`None`: rigid with the base).
    pub after_joint: Option<usize>,
    /// The link pose in the child-link frame of joint `after_joint` (or in the base link).
    pub t_joint_link: Pose,
    /// Collision shapes in the link frame, as capsules that bound the URDF shapes (cylinders and capsules keep
    /// their segment and radius, boxes become the capsule along their longest side; meshes are skipped).
    pub collision: Vec<Capsule>,
}

/// A serial chain of movable joints from a base link to a tip link.
///
/// Joint values `q` are ordered from the base to the tip, radians for revolute and metres for prismatic joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub(crate) robot_name: String,
    pub(crate) base: String,
    pub(crate) tip: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) t_last_tip: Pose,
    /// Fast path: per joint, the constant transform from the previous internal frame to this joint's internal frame
    /// (whose z axis is the joint axis).
    pub(crate) fast_origins: Vec<Xf>,
    pub(crate) fast_prismatic: Vec<bool>,
    /// From the last internal frame (or the base) to the tip.
    pub(crate) fast_tip: Xf,
    /// The same constants as 4x4 homogeneous columns, for the vectorised (FMA) path.
    pub(crate) fast_origins4: Vec<X4>,
    pub(crate) fast_tip4: X4,
    /// Per link: from its joint's internal frame (or the base) to the link.
    pub(crate) fast_links: Vec<Xf>,
}

fn pose_from_urdf(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, ya))
}

/// The largest joint offset accepted from a URDF (m).
const MAX_OFFSET: f64 = 1e3;

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A rotation whose z axis is `axis` (unit); exact for the coordinate axes.
pub(crate) fn rotation_z_to(axis: &Vector3<f64>) -> Rotation3<f64> {
    let z = Vector3::z();
    let d = z.dot(axis);
    if d > 1.0 - 1e-15 {
        Rotation3::identity()
    } else if d < -1.0 + 1e-15 {
        Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    } else {
        Rotation3::rotation_between(&z, axis).expect("axis is neither parallel nor antiparallel to z here")
    }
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

impl Chain {
    /// Reads a URDF file and builds the chain from link `base` to link `tip`.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: &str, tip: &str) -> Result<Chain, ModelError> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_path_buf(), source })?;
        Self::from_urdf_str(&text, &path.display().to_string(), base, tip)
    }

    /// Parses URDF text and builds the chain from link `base` to link `tip`. `source_name` names the text in errors.
    ///
    /// The base may also be a link reached from an ancestor of the tip through fixed joints only (e.g. the UR
    /// `base` frame, a sibling of the arm under `base_link`).
    pub fn from_urdf_str(text: &str, source_name: &str, base: &str, tip: &str) -> Result<Chain, ModelError> {
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| ModelError::Parse { source_name: source_name.to_string(), message: e.to_string() })?;
        Self::from_urdf_robot(&robot, source_name, base, tip)
    }

    /// Builds the chain from an already parsed urdf-rs robot.
    pub fn from_urdf_robot(
        robot: &urdf_rs::Robot,
        source_name: &str,
        base: &str,
        tip: &str,
    ) -> Result<Chain, ModelError> {
        let src = || source_name.to_string();
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::Duplicate { source_name: src(), what: "link", name: l.name.clone() });
            }
        }
        let available = || {
            let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
            names.truncate(40);
            names.join(", ")
        };
        let missing =
            |link: &str| ModelError::MissingLink { source_name: src(), link: link.to_string(), available: available() };
        let mut joint_names = HashSet::new();
        // parent joint of each link
        let mut parent_of: HashMap<&str, usize> = HashMap::new();
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(ModelError::Duplicate { source_name: src(), what: "joint", name: joint.name.clone() });
            }
            for l in [&joint.parent.link, &joint.child.link] {
                if !link_index.contains_key(l.as_str()) {
                    return Err(missing(l));
                }
            }
            if joint.parent.link == joint.child.link {
                return Err(ModelError::Loop {
                    source_name: src(),
                    link: joint.child.link.clone(),
                    why: format!("joint `{}` connects the link to itself", joint.name),
                });
            }
            if let Some(&other) = parent_of.get(joint.child.link.as_str()) {
                return Err(ModelError::Loop {
                    source_name: src(),
                    link: joint.child.link.clone(),
                    why: format!(
                        "it is the child of both `{}` and `{}` (a URDF must be a tree)",
                        robot.joints[other].name, joint.name
                    ),
                });
            }
            parent_of.insert(joint.child.link.as_str(), j);
            children.entry(joint.parent.link.as_str()).or_default().push(j);
        }
        for name in [base, tip] {
            if !link_index.contains_key(name) {
                return Err(missing(name));
            }
        }
        // climb from a link to the root: list of joints (child-to-root order) and visited links
        let climb = |start: &str| -> Result<Vec<usize>, ModelError> {
            let mut out = Vec::new();
            let mut link = start;
            while let Some(&j) = parent_of.get(link) {
                out.push(j);
                if out.len() > robot.joints.len() {
                    return Err(ModelError::Loop {
                        source_name: src(),
                        link: link.to_string(),
                        why: "following parent joints from it never reaches a root link".to_string(),
                    });
                }
                link = robot.joints[j].parent.link.as_str();
            }
            Ok(out)
        };
        let tip_up = climb(tip)?;
        let base_up = climb(base)?;
        // links that are ancestors of (or equal to) the tip, with their depth index in tip_up
        let mut tip_ancestors: HashMap<&str, usize> = HashMap::new();
        tip_ancestors.insert(tip, 0);
        for (k, &j) in tip_up.iter().enumerate() {
            tip_ancestors.insert(robot.joints[j].parent.link.as_str(), k + 1);
        }
        // find the common ancestor by climbing from the base
        let mut up_joints = Vec::new(); // joints climbed from base to the common ancestor
        let mut common = base;
        let mut found = tip_ancestors.contains_key(base);
        if !found {
            for &j in &base_up {
                up_joints.push(j);
                common = robot.joints[j].parent.link.as_str();
                if tip_ancestors.contains_key(common) {
                    found = true;
                    break;
                }
            }
        }
        if !found {
            return Err(ModelError::NoPath {
                source_name: src(),
                base: base.to_string(),
                tip: tip.to_string(),
                why: "they are in different trees".to_string(),
            });
        }
        if tip == common && base != tip {
            return Err(ModelError::NoPath {
                source_name: src(),
                base: base.to_string(),
                tip: tip.to_string(),
                why: "the tip is an ancestor of the base; swap base and tip".to_string(),
            });
        }
        let down_count = tip_ancestors[common];
        let down: Vec<usize> = tip_up[..down_count].iter().rev().copied().collect();

        // validate every joint on the path
        let check_joint = |j: &urdf_rs::Joint| -> Result<(), ModelError> {
            let bad = |field: &'static str, value: String, expected: &'static str| ModelError::BadNumber {
                source_name: src(),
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
                return Err(ModelError::Mimic { source_name: src(), joint: j.name.clone(), mimicked: m.joint.clone() });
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
                    source_name: src(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                }),
            }
        };
        let is_fixed = |j: &urdf_rs::Joint| j.joint_type == urdf_rs::JointType::Fixed;

        let mut links: Vec<Link> = Vec::new();
        let mut included: HashSet<&str> = HashSet::new();
        let collision_of = |name: &str| -> Vec<Capsule> {
            let l = &robot.links[link_index[name]];
            l.collision.iter().filter_map(capsule_from_collision).collect()
        };
        let check_link_shapes = |name: &str| -> Result<(), ModelError> {
            for c in &robot.links[link_index[name]].collision {
                let ok = finite3(&c.origin.xyz.0)
                    && finite3(&c.origin.rpy.0)
                    && match &c.geometry {
                        urdf_rs::Geometry::Box { size } => size.0.iter().all(|v| v.is_finite() && *v >= 0.0),
                        urdf_rs::Geometry::Cylinder { radius, length }
                        | urdf_rs::Geometry::Capsule { radius, length } => {
                            radius.is_finite() && length.is_finite() && *radius >= 0.0 && *length >= 0.0
                        }
                        urdf_rs::Geometry::Sphere { radius } => radius.is_finite() && *radius >= 0.0,
                        urdf_rs::Geometry::Mesh { .. } => true,
                    };
                if !ok {
                    return Err(ModelError::BadNumber {
                        source_name: src(),
                        item: "link",
                        name: name.to_string(),
                        field: "collision",
                        value: format!("{:?}", c.geometry),
                        expected: "finite, non-negative sizes and a finite origin",
                    });
                }
            }
            Ok(())
        };

        // base link and the links climbed to the common ancestor (fixed joints only)
        let mut t_base_link = Pose::identity();
        check_link_shapes(base)?;
        links.push(Link {
            name: base.to_string(),
            after_joint: None,
            t_joint_link: t_base_link,
            collision: collision_of(base),
        });
        included.insert(base);
        for &j in &up_joints {
            let joint = &robot.joints[j];
            check_joint(joint)?;
            if !is_fixed(joint) {
                return Err(ModelError::ReversedJoint {
                    source_name: src(),
                    base: base.to_string(),
                    tip: tip.to_string(),
                    joint: joint.name.clone(),
                });
            }
            t_base_link *= pose_from_urdf(&joint.origin).inverse();
            let name = joint.parent.link.as_str();
            check_link_shapes(name)?;
            links.push(Link {
                name: name.to_string(),
                after_joint: None,
                t_joint_link: t_base_link,
                collision: collision_of(name),
            });
            included.insert(name);
        }

        // down the path to the tip
        let mut joints: Vec<Joint> = Vec::new();
        let mut pending = t_base_link; // pose of the current link in the frame of the last movable joint's child
        let mut current: Option<usize> = None;
        for &j in &down {
            let joint = &robot.joints[j];
            check_joint(joint)?;
            let origin = pose_from_urdf(&joint.origin);
            let child = joint.child.link.as_str();
            check_link_shapes(child)?;
            if is_fixed(joint) {
                pending *= origin;
            } else {
                let a = Vector3::from(joint.axis.xyz.0).normalize();
                let kind = match joint.joint_type {
                    urdf_rs::JointType::Revolute if joint.limit.lower.is_finite() => JointKind::Revolute,
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Continuous,
                    _ => JointKind::Prismatic,
                };
                let (lower, upper) = match kind {
                    JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                    _ => (joint.limit.lower, joint.limit.upper),
                };
                joints.push(Joint {
                    name: joint.name.clone(),
                    kind,
                    axis: a,
                    t_prev_joint: pending * origin,
                    lower,
                    upper,
                    velocity: if joint.limit.velocity.is_finite() { joint.limit.velocity } else { 0.0 },
                    child_link: child.to_string(),
                });
                pending = Pose::identity();
                current = Some(joints.len() - 1);
            }
            links.push(Link {
                name: child.to_string(),
                after_joint: current,
                t_joint_link: pending,
                collision: collision_of(child),
            });
            included.insert(child);
        }
        let t_last_tip = pending;

        // rigid side branches: fixed children of included links
        let mut k = 0;
        while k < links.len() {
            let (parent_name, after, t_parent) = (links[k].name.clone(), links[k].after_joint, links[k].t_joint_link);
            if let Some(js) = children.get(parent_name.as_str()) {
                for &j in js {
                    let joint = &robot.joints[j];
                    let child = joint.child.link.as_str();
                    if !is_fixed(joint) || included.contains(child) {
                        continue;
                    }
                    check_joint(joint)?;
                    check_link_shapes(child)?;
                    let t = t_parent * pose_from_urdf(&joint.origin);
                    links.push(Link {
                        name: child.to_string(),
                        after_joint: after,
                        t_joint_link: t,
                        collision: collision_of(child),
                    });
                    included.insert(child);
                }
            }
            k += 1;
        }

        Ok(Chain::assemble(robot.name.clone(), base.to_string(), tip.to_string(), joints, links, t_last_tip))
    }

    /// Builds a chain directly from joints (base to tip), links and the tip pose in the last joint's child frame,
    /// for chains that do not come from a URDF. Links may be empty. Refused (naming the joint or link): a zero or
    /// non-finite axis, non-finite origins, `lower > upper` or NaN limits, a link after a joint that does not exist.
    pub fn from_parts(
        name: &str,
        base: &str,
        tip: &str,
        mut joints: Vec<Joint>,
        links: Vec<Link>,
        t_last_tip: Pose,
    ) -> Result<Chain, ModelError> {
        let bad = |item: &'static str, name: &str, field: &'static str, value: String, expected: &'static str| {
            ModelError::BadNumber {
                source_name: "chain parts".to_string(),
                item,
                name: name.to_string(),
                field,
                value,
                expected,
            }
        };
        let finite_pose = |t: &Pose| t.translation.vector.iter().chain(t.rotation.coords.iter()).all(|v| v.is_finite());
        for j in &mut joints {
            let n = j.axis.norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(bad("joint", &j.name, "axis xyz", format!("{:?}", j.axis), "a finite, non-zero direction"));
            }
            j.axis /= n;
            if !finite_pose(&j.t_prev_joint) {
                return Err(bad("joint", &j.name, "origin", format!("{:?}", j.t_prev_joint), "finite numbers"));
            }
            if j.lower.is_nan() || j.upper.is_nan() || j.lower > j.upper {
                return Err(bad(
                    "joint",
                    &j.name,
                    "limit lower/upper",
                    format!("{} / {}", j.lower, j.upper),
                    "lower <= upper",
                ));
            }
        }
        for l in &links {
            if l.after_joint.is_some_and(|i| i >= joints.len()) || !finite_pose(&l.t_joint_link) {
                return Err(bad(
                    "link",
                    &l.name,
                    "after_joint / t_joint_link",
                    format!("{:?}", l.after_joint),
                    "the index of an existing joint and a finite pose",
                ));
            }
        }
        if !finite_pose(&t_last_tip) {
            return Err(bad("link", tip, "t_last_tip", format!("{t_last_tip:?}"), "finite numbers"));
        }
        Ok(Chain::assemble(name.to_string(), base.to_string(), tip.to_string(), joints, links, t_last_tip))
    }

    fn assemble(
        robot_name: String,
        base: String,
        tip: String,
        joints: Vec<Joint>,
        links: Vec<Link>,
        t_last_tip: Pose,
    ) -> Chain {
        // internal frame of joint i: child-link frame of joint i times C_i, with C_i z = axis_i
        let corr: Vec<Rotation3<f64>> = joints.iter().map(|j| rotation_z_to(&j.axis)).collect();
        let corr_of = |i: Option<usize>| i.map(|i| corr[i]).unwrap_or_else(Rotation3::identity);
        let mut fast_origins = Vec::with_capacity(joints.len());
        for (i, j) in joints.iter().enumerate() {
            let prev = if i == 0 { Rotation3::identity() } else { corr[i - 1] };
            let o = Xf::from_pose(&j.t_prev_joint);
            fast_origins
                .push(Xf { r: prev.matrix().transpose() * o.r * corr[i].matrix(), p: prev.matrix().transpose() * o.p });
        }
        let last = corr_of(joints.len().checked_sub(1));
        let tip_xf = Xf::from_pose(&t_last_tip);
        let fast_tip = Xf { r: last.matrix().transpose() * tip_xf.r, p: last.matrix().transpose() * tip_xf.p };
        let fast_links = links
            .iter()
            .map(|l| {
                let c = corr_of(l.after_joint);
                let x = Xf::from_pose(&l.t_joint_link);
                Xf { r: c.matrix().transpose() * x.r, p: c.matrix().transpose() * x.p }
            })
            .collect();
        let fast_prismatic = joints.iter().map(|j| j.kind == JointKind::Prismatic).collect();
        let fast_origins4 = fast_origins.iter().map(X4::from_xf).collect();
        let fast_tip4 = X4::from_xf(&fast_tip);
        Chain {
            robot_name,
            base,
            tip,
            joints,
            links,
            t_last_tip,
            fast_origins,
            fast_prismatic,
            fast_tip,
            fast_links,
            fast_origins4,
            fast_tip4,
        }
    }

    /// The URDF robot name.
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }

    /// The base link name.
    pub fn base_link(&self) -> &str {
        &self.base
    }

    /// The tip link name.
    pub fn tip_link(&self) -> &str {
        &self.tip
    }

    /// Number of movable joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The links the chain knows (path links first, then rigidly attached side links).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Index of a link in [`links`](Self::links) by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The tip pose in the child-link frame of the last movable joint.
    pub fn t_last_tip(&self) -> &Pose {
        &self.t_last_tip
    }

    /// Returns a copy whose tip is moved by `t_tip_newtip` (e.g. a tool-centre point); the tip name becomes `name`.
    pub fn with_tip_offset(&self, name: &str, t_tip_newtip: &Pose) -> Chain {
        Chain::assemble(
            self.robot_name.clone(),
            self.base.clone(),
            name.to_string(),
            self.joints.clone(),
            self.links.clone(),
            self.t_last_tip * t_tip_newtip,
        )
    }

    /// Lower and upper limits of every joint.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(|j| (j.lower, j.upper)).collect()
    }

    /// Whether every value of `q` lies within its joint's limits (with `tolerance`). False for a wrong length.
    pub fn within_limits(&self, q: &[f64], tolerance: f64) -> bool {
        q.len() == self.joints.len() && self.joints.iter().zip(q).all(|(j, &v)| j.within_limits(v, tolerance))
    }
}
