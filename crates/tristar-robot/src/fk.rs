//! Forward kinematics: the pose of the tip and of every known link, allocation free.
//!
//! The fast path keeps each transform as a rotation matrix and a translation, with every joint frame turned so
//! that its axis is the local z axis and the fixed joints folded into the constant origins: one joint costs a
//! sine/cosine pair and a 3x3 product.

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;

use crate::chain::Chain;
use crate::error::KinematicsError;

/// A rigid transform as rotation matrix and translation (internal fast representation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Xf {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Xf {
    pub const IDENTITY: Xf =
        Xf { r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), p: Vector3::new(0.0, 0.0, 0.0) };

    pub fn from_pose(t: &Pose) -> Xf {
        Xf { r: *t.rotation.to_rotation_matrix().matrix(), p: t.translation.vector }
    }

    pub fn to_pose(self) -> Pose {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.r));
        Pose::from_parts(Translation3::from(self.p), q)
    }

    #[inline(always)]
    pub fn mul(&self, o: &Xf) -> Xf {
        Xf { r: self.r * o.r, p: self.r * o.p + self.p }
    }

    /// `self * Rz(angle)` given its cosine and sine.
    #[inline(always)]
    pub fn rot_z(&mut self, c: f64, s: f64) {
        let c0 = self.r.column(0).into_owned();
        let c1 = self.r.column(1).into_owned();
        self.r.set_column(0, &(c0 * c + c1 * s));
        self.r.set_column(1, &(c1 * c - c0 * s));
    }

    /// `self * Tz(d)`.
    #[inline(always)]
    pub fn trans_z(&mut self, d: f64) {
        self.p += self.r.column(2) * d;
    }
}

impl Chain {
    #[inline]
    pub(crate) fn check_len(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() == self.joints.len() {
            Ok(())
        } else {
            Err(KinematicsError::WrongLength { expected: self.joints.len(), got: q.len() })
        }
    }

    /// Internal frame of joint `i` after its motion, folded into `acc`.
    #[inline(always)]
    pub(crate) fn step(&self, acc: &Xf, i: usize, qi: f64) -> Xf {
        let mut f = acc.mul(&self.fast_origins[i]);
        if self.fast_prismatic[i] {
            f.trans_z(qi);
        } else {
            let (s, c) = qi.sin_cos();
            f.rot_z(c, s);
        }
        f
    }

    #[inline]
    pub(crate) fn fk_xf(&self, q: &[f64]) -> Xf {
        let mut acc = Xf::IDENTITY;
        for (i, &qi) in q.iter().enumerate().take(self.fast_origins.len()) {
            acc = self.step(&acc, i, qi);
        }
        acc.mul(&self.fast_tip)
    }

    /// The tip pose in the base frame, `t_base_tip`, at joint values `q`. Allocates nothing.
    pub fn fk(&self, q: &[f64]) -> Result<Pose, KinematicsError> {
        self.check_len(q)?;
        Ok(self.fk_xf(q).to_pose())
    }

    /// The tip pose as a rotation matrix and a translation (skips the conversion to a quaternion).
    pub fn fk_matrix(&self, q: &[f64]) -> Result<(Matrix3<f64>, Vector3<f64>), KinematicsError> {
        self.check_len(q)?;
        let x = self.fk_xf(q);
        Ok((x.r, x.p))
    }

    /// The pose in the base frame of every link of [`Chain::links`], written into `out` (same order). Allocates
    /// nothing.
    pub fn link_poses_into(&self, q: &[f64], out: &mut [Pose]) -> Result<(), KinematicsError> {
        self.check_len(q)?;
        if out.len() != self.links.len() {
            return Err(KinematicsError::BufferSize { what: "link poses", expected: self.links.len(), got: out.len() });
        }
        let mut frames = [Xf::IDENTITY; 16];
        let n = self.joints.len();
        if n <= frames.len() {
            let mut acc = Xf::IDENTITY;
            for (i, &qi) in q.iter().enumerate() {
                acc = self.step(&acc, i, qi);
                frames[i] = acc;
            }
            for ((l, x), o) in self.links.iter().zip(&self.fast_links).zip(out.iter_mut()) {
                let f = l.after_joint.map(|i| frames[i]).unwrap_or(Xf::IDENTITY);
                *o = f.mul(x).to_pose();
            }
        } else {
            let mut all = Vec::with_capacity(n);
            let mut acc = Xf::IDENTITY;
            for (i, &qi) in q.iter().enumerate() {
                acc = self.step(&acc, i, qi);
                all.push(acc);
            }
            for ((l, x), o) in self.links.iter().zip(&self.fast_links).zip(out.iter_mut()) {
                let f = l.after_joint.map(|i| all[i]).unwrap_or(Xf::IDENTITY);
                *o = f.mul(x).to_pose();
            }
        }
        Ok(())
    }

    /// The pose in the base frame of every link of [`Chain::links`] (same order).
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Pose>, KinematicsError> {
        let mut out = vec![Pose::identity(); self.links.len()];
        self.link_poses_into(q, &mut out)?;
        Ok(out)
    }

    /// The pose in the base frame of the link called `name`, if the chain knows it.
    pub fn link_pose(&self, q: &[f64], name: &str) -> Result<Option<Pose>, KinematicsError> {
        let poses = self.link_poses(q)?;
        Ok(self.link_index(name).map(|i| poses[i]))
    }

    /// The joint frames in the base frame (joint `i`'s frame after its motion, i.e. its child link frame).
    pub fn joint_frames(&self, q: &[f64]) -> Result<Vec<Pose>, KinematicsError> {
        self.check_len(q)?;
        let mut out = Vec::with_capacity(q.len());
        let mut acc = Xf::IDENTITY;
        for (i, &qi) in q.iter().enumerate() {
            acc = self.step(&acc, i, qi);
            // internal frame * C_i^T = child link frame
            let c = crate::chain::rotation_z_to(&self.joints[i].axis);
            out.push(Xf { r: acc.r * c.matrix().transpose(), p: acc.p }.to_pose());
        }
        Ok(out)
    }
}
