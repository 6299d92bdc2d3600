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

    /// Composition `self * o`.
    #[inline(always)]
    pub fn mul(&self, o: &Xf) -> Xf {
        self.mul_g::<false>(o)
    }

    /// Composition written out element by element (column-major storage) so that it compiles to straight-line
    /// code; with `F` the products and sums are fused multiply-adds (only used where the CPU has FMA).
    #[inline(always)]
    pub fn mul_g<const F: bool>(&self, o: &Xf) -> Xf {
        let a: &[f64; 9] = self.r.as_slice().try_into().expect("a 3x3 matrix holds 9 numbers");
        let b: &[f64; 9] = o.r.as_slice().try_into().expect("a 3x3 matrix holds 9 numbers");
        let mut r = [0.0; 9];
        for j in 0..3 {
            let (b0, b1, b2) = (b[3 * j], b[3 * j + 1], b[3 * j + 2]);
            r[3 * j] = madd::<F>(a[6], b2, madd::<F>(a[3], b1, a[0] * b0));
            r[3 * j + 1] = madd::<F>(a[7], b2, madd::<F>(a[4], b1, a[1] * b0));
            r[3 * j + 2] = madd::<F>(a[8], b2, madd::<F>(a[5], b1, a[2] * b0));
        }
        let (x, y, z) = (o.p.x, o.p.y, o.p.z);
        let p = Vector3::new(
            madd::<F>(a[6], z, madd::<F>(a[3], y, madd::<F>(a[0], x, self.p.x))),
            madd::<F>(a[7], z, madd::<F>(a[4], y, madd::<F>(a[1], x, self.p.y))),
            madd::<F>(a[8], z, madd::<F>(a[5], y, madd::<F>(a[2], x, self.p.z))),
        );
        Xf { r: Matrix3::from_column_slice(&r), p }
    }

    /// `self * Rz(angle)` given its cosine and sine.
    #[inline(always)]
    pub fn rot_z(&mut self, c: f64, s: f64) {
        let m = &mut self.r;
        for i in 0..3 {
            let (c0, c1) = (m[(i, 0)], m[(i, 1)]);
            m[(i, 0)] = c0 * c + c1 * s;
            m[(i, 1)] = c1 * c - c0 * s;
        }
    }

    /// `self * Tz(d)`.
    #[inline(always)]
    pub fn trans_z(&mut self, d: f64) {
        let m = &self.r;
        self.p.x += m[(0, 2)] * d;
        self.p.y += m[(1, 2)] * d;
        self.p.z += m[(2, 2)] * d;
    }
}

/// Sine and cosine together: Cody–Waite reduction by π/2 (three-part constant) and the Cephes minimax
/// polynomials on [-π/4, π/4]; within 1 ulp or so of `f64::sin_cos` for |x| < 1e5 (falls back to it beyond) and
/// several times faster than calling `sin` and `cos` separately.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    sin_cos_g::<false>(x)
}

/// `a * b + c`, fused when `F`.
#[inline(always)]
pub(crate) fn madd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
#[allow(clippy::excessive_precision)] // the published Cephes constants, digit for digit
pub(crate) fn sin_cos_g<const F: bool>(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    const P1: f64 = 1.570_796_251_296_997_070_31;
    const P2: f64 = 7.549_789_415_861_596_353_36e-8;
    const P3: f64 = 5.390_302_858_158_119_052_90e-15;
    // round to nearest with the 1.5 * 2^52 trick: no libm call, no SSE4.1 needed
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + SHIFT) - SHIFT;
    let r = madd::<F>(-k, P3, madd::<F>(-k, P2, madd::<F>(-k, P1, x)));
    let z = r * r;
    let s = r + r
        * z
        * (((((1.589_623_015_765_465_680_60e-10 * z - 2.505_074_776_285_780_728_66e-8) * z
            + 2.755_731_362_138_572_452_13e-6)
            * z
            - 1.984_126_982_958_953_859_96e-4)
            * z
            + 8.333_333_333_322_118_588_78e-3)
            * z
            - 1.666_666_666_666_663_072_95e-1);
    let c = 1.0 - 0.5 * z
        + z * z
            * (((((-1.135_853_652_138_768_173_00e-11 * z + 2.087_570_084_197_473_167_78e-9) * z
                - 2.755_731_417_929_673_881_12e-7)
                * z
                + 2.480_158_728_885_170_453_48e-5)
                * z
                - 1.388_888_888_887_305_641_16e-3)
                * z
                + 4.166_666_666_666_659_292_18e-2);
    // quadrant without branches: 0 (s, c), 1 (c, -s), 2 (-s, -c), 3 (-c, s)
    let quadrant = (k as i64) & 3;
    let (a, b) = if quadrant & 1 == 1 { (c, s) } else { (s, c) };
    let sign_a = 1.0 - 2.0 * ((quadrant >> 1) & 1) as f64;
    let sign_b = 1.0 - 2.0 * (((quadrant + 1) >> 1) & 1) as f64;
    (sign_a * a, sign_b * b)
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
        self.step_g::<false>(acc, i, qi)
    }

    #[inline(always)]
    pub(crate) fn step_g<const F: bool>(&self, acc: &Xf, i: usize, qi: f64) -> Xf {
        acc.mul_g::<F>(&self.local_g::<F>(i, qi))
    }

    /// The tip transform at `q` (no length check): FMA code path when the CPU has it (checked once, cached by
    /// the standard library), portable code otherwise. Both give the same numbers up to rounding.
    #[inline]
    pub(crate) fn fk_xf(&self, q: &[f64]) -> Xf {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports FMA (checked on the line above), the only feature fk_xf_fma enables.
            return unsafe { self.fk_xf_fma(q) };
        }
        self.fk_xf_g::<false>(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    fn fk_xf_fma(&self, q: &[f64]) -> Xf {
        self.fk_xf_g::<true>(q)
    }

    #[inline(always)]
    fn fk_xf_g<const F: bool>(&self, q: &[f64]) -> Xf {
        // the joint's local transform O_i * Rz(q_i) (or O_i * Tz(q_i)) does not depend on the product so far, so
        // only one 3x3 product per joint lies on the dependency chain
        let mut acc = Xf::IDENTITY;
        for (i, &qi) in q.iter().enumerate().take(self.fast_origins.len()) {
            acc = acc.mul_g::<F>(&self.local_g::<F>(i, qi));
        }
        acc.mul_g::<F>(&self.fast_tip)
    }

    #[inline(always)]
    fn local_g<const F: bool>(&self, i: usize, qi: f64) -> Xf {
        let mut local = self.fast_origins[i];
        if self.fast_prismatic[i] {
            local.trans_z(qi);
        } else {
            let (s, c) = sin_cos_g::<F>(qi);
            local.rot_z(c, s);
        }
        local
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_matches_std() {
        let mut worst: f64 = 0.0;
        let mut x = -50.0;
        while x < 50.0 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            let (s, c) = sin_cos_g::<true>(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 5e-16, "worst error {worst:e}");
        for x in
            [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_4, std::f64::consts::PI, -std::f64::consts::PI, 12345.678]
        {
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-15 && (c - x.cos()).abs() < 1e-15, "{x}");
        }
        let (s, c) = sin_cos(1e7);
        assert_eq!((s, c), 1e7f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    #[test]
    fn both_code_paths_agree() {
        let chain = crate::Chain::from_urdf_file(crate::shipped_models_dir().join("ur5e.urdf"), "base", "tool0")
            .expect("shipped model");
        for k in 0..200 {
            let q: Vec<f64> = (0..6).map(|i| ((k * 37 + i * 11) % 628) as f64 / 100.0 - 3.0).collect();
            let a = chain.fk_xf_g::<false>(&q);
            let b = chain.fk_xf_g::<true>(&q);
            assert!((a.p - b.p).amax() < 1e-14 && (a.r - b.r).amax() < 1e-14);
        }
    }
}
