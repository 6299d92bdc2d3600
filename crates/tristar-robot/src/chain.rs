//! Serial kinematic chains read from URDF: the movable joints between a base link and a tip link, with the fixed
//! joints folded into the joint origins.

use std::path::Path;

use nalgebra::{Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::error::ModelError;
use crate::fk::{X4, Xf};

mod urdf;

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
        urdf::chain_from_urdf(robot, source_name, base, tip)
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
        for j in &mut joints {
            let n = j.axis.norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(bad("joint", &j.name, "axis xyz", format!("{:?}", j.axis), "a finite, non-zero direction"));
            }
            j.axis /= n;
            if !tristar_geom::pose::is_finite(&j.t_prev_joint) {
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
            if l.after_joint.is_some_and(|i| i >= joints.len()) || !tristar_geom::pose::is_finite(&l.t_joint_link) {
                return Err(bad(
                    "link",
                    &l.name,
                    "after_joint / t_joint_link",
                    format!("{:?}", l.after_joint),
                    "the index of an existing joint and a finite pose",
                ));
            }
        }
        if !tristar_geom::pose::is_finite(&t_last_tip) {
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
