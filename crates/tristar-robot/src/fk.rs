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

/// A rigid transform as four homogeneous columns of four (x, y, z, w), 32-byte aligned: the layout of the
/// vectorised path, where each column of a product is four 4-wide fused multiply-adds.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct X4 {
    pub c: [[f64; 4]; 4],
}

impl X4 {
    pub const IDENTITY: X4 =
        X4 { c: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]] };

    pub fn from_xf(x: &Xf) -> X4 {
        let r = &x.r;
        X4 {
            c: [
                [r[(0, 0)], r[(1, 0)], r[(2, 0)], 0.0],
                [r[(0, 1)], r[(1, 1)], r[(2, 1)], 0.0],
                [r[(0, 2)], r[(1, 2)], r[(2, 2)], 0.0],
                [x.p.x, x.p.y, x.p.z, 1.0],
            ],
        }
    }

    pub fn to_xf(self) -> Xf {
        let c = &self.c;
        Xf {
            r: Matrix3::new(c[0][0], c[1][0], c[2][0], c[0][1], c[1][1], c[2][1], c[0][2], c[1][2], c[2][2]),
            p: Vector3::new(c[3][0], c[3][1], c[3][2]),
        }
    }
}

/// Sine and cosine of up to 8 values at once, lane by lane without branches (vectorises under AVX2): the same
/// reduction and polynomials as [`sin_cos`]; lanes with |x| >= 1e5 or NaN are redone with `f64::sin_cos`.
#[inline(always)]
#[allow(clippy::excessive_precision)] // the published Cephes constants, digit for digit
pub(crate) fn sin_cos_lanes(x: &[f64; 8]) -> ([f64; 8], [f64; 8]) {
    const P1: f64 = 1.570_796_251_296_997_070_31;
    const P2: f64 = 7.549_789_415_861_596_353_36e-8;
    const P3: f64 = 5.390_302_858_158_119_052_90e-15;
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let mut s = [0.0; 8];
    let mut c = [0.0; 8];
    for i in 0..8 {
        let xi = x[i];
        let k = (xi * std::f64::consts::FRAC_2_PI + SHIFT) - SHIFT;
        let r = (-k).mul_add(P3, (-k).mul_add(P2, (-k).mul_add(P1, xi)));
        let z = r * r;
        let ps = (((((1.589_623_015_765_465_680_60e-10f64).mul_add(z, -2.505_074_776_285_780_728_66e-8))
            .mul_add(z, 2.755_731_362_138_572_452_13e-6))
        .mul_add(z, -1.984_126_982_958_953_859_96e-4))
        .mul_add(z, 8.333_333_333_322_118_588_78e-3))
        .mul_add(z, -1.666_666_666_666_663_072_95e-1);
        let sr = (r * z).mul_add(ps, r);
        let pc = (((((-1.135_853_652_138_768_173_00e-11f64).mul_add(z, 2.087_570_084_197_473_167_78e-9))
            .mul_add(z, -2.755_731_417_929_673_881_12e-7))
        .mul_add(z, 2.480_158_728_885_170_453_48e-5))
        .mul_add(z, -1.388_888_888_887_305_641_16e-3))
        .mul_add(z, 4.166_666_666_666_659_292_18e-2);
        let cr = (z * z).mul_add(pc, (-0.5f64).mul_add(z, 1.0));
        // quadrant in floating point: q = k mod 4 in {0, 1, 2, 3}
        let q = k - 4.0 * (k * 0.25).floor();
        let half = (q * 0.5).floor(); // 0 for q = 0, 1; 1 for q = 2, 3
        let swap = q - 2.0 * half; // 1 for odd quadrants
        let q1 = q + 1.0 - 4.0 * ((q + 1.0) * 0.25).floor();
        let sign_a = 1.0 - 2.0 * half;
        let sign_b = 1.0 - 2.0 * (q1 * 0.5).floor();
        let a = swap * cr + (1.0 - swap) * sr;
        let b = swap * sr + (1.0 - swap) * cr;
        s[i] = sign_a * a;
        c[i] = sign_b * b;
    }
    for i in 0..8 {
        if x[i].is_nan() || x[i].abs() >= 1e5 {
            (s[i], c[i]) = x[i].sin_cos();
        }
    }
    (s, c)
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
    ///
    /// Unsafe, and why: calling the `#[target_feature]` kernel. Measured need (`cargo bench -p tristar-robot --bench
    /// kinematics -- 'ur5e/fk_tool0_pose'`, against `ur5e/fk_tool0_pose_portable`, criterion medians): 673 vs
    /// 1141 ns and 735 vs 1549 ns, the vectorised path 0.47–0.59 of the portable time (docs/reliability.md,
    /// "Unsafe code"). Checked against the portable path under Miri by `simd_paths_agree_on_chains_in_memory`.
    #[inline]
    #[allow(unsafe_code)] // calling a #[target_feature] function: measured need in the doc comment above
    pub(crate) fn fk_xf(&self, q: &[f64]) -> Xf {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports FMA and AVX2 (checked on the line above), the features fk_xf_fma enables.
            return unsafe { self.fk_xf_fma(q) };
        }
        self.fk_xf_g::<false>(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma,avx2")]
    fn fk_xf_fma(&self, q: &[f64]) -> Xf {
        if self.fast_origins4.len().min(q.len()) > 8 {
            return self.fk_xf_g::<true>(q);
        }
        self.sweep_avx(q, |_, _, _| {})
    }

    /// The vectorised sweep over the joints (at most 8): the running product as four 4-wide columns, each joint's
    /// `(acc O_i) Rz(q_i)` in 16 vector operations with the sines and cosines of all joints computed up front.
    /// `frame(i, z, p)` sees each joint's internal frame (axis `z` and origin `p` in the base frame).
    ///
    /// Unsafe, and why: the unaligned 4-wide loads and stores of the columns. The benchmarks that keep it are those
    /// of [`Self::fk_xf`] and `Chain::jacobian_space_xf` (FK 0.47–0.59, the space Jacobian 0.41 of the portable
    /// time on the UR5e); Miri runs it in `simd_paths_agree_on_chains_in_memory`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma,avx2")]
    #[inline]
    #[allow(unsafe_code)] // unaligned AVX loads and stores of [f64; 4]: measured need in the doc comment above
    pub(crate) fn sweep_avx(&self, q: &[f64], mut frame: impl FnMut(usize, [f64; 4], [f64; 4])) -> Xf {
        use std::arch::x86_64::{
            __m256d, _mm256_fmadd_pd, _mm256_fnmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd,
            _mm256_storeu_pd,
        };
        let n = self.fast_origins4.len().min(q.len()).min(8);
        let mut xs = [0.0; 8];
        xs[..n].copy_from_slice(&q[..n]);
        let (sines, cosines) = sin_cos_lanes(&xs);
        let load = |col: &[f64; 4]| -> __m256d {
            // SAFETY: `col` is a valid, readable [f64; 4]; the unaligned load has no alignment requirement.
            unsafe { _mm256_loadu_pd(col.as_ptr()) }
        };
        let store = |v: __m256d| -> [f64; 4] {
            let mut out = [0.0; 4];
            // SAFETY: `out` is a valid, writable [f64; 4]; the unaligned store has no alignment requirement.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
            out
        };
        // acc * O, broadcasting O's entries (constants) from memory; O's row 3 is (0, 0, 0, 1)
        let times = |acc: &[__m256d; 4], o: &X4| -> [__m256d; 4] {
            let col = |oj: &[f64; 4], last: bool| {
                let v = if last {
                    _mm256_fmadd_pd(acc[2], _mm256_set1_pd(oj[2]), acc[3])
                } else {
                    _mm256_mul_pd(acc[2], _mm256_set1_pd(oj[2]))
                };
                let v = _mm256_fmadd_pd(acc[1], _mm256_set1_pd(oj[1]), v);
                _mm256_fmadd_pd(acc[0], _mm256_set1_pd(oj[0]), v)
            };
            [col(&o.c[0], false), col(&o.c[1], false), col(&o.c[2], false), col(&o.c[3], true)]
        };
        let id = X4::IDENTITY;
        let mut acc = [load(&id.c[0]), load(&id.c[1]), load(&id.c[2]), load(&id.c[3])];
        for i in 0..n {
            let p = times(&acc, &self.fast_origins4[i]);
            if self.fast_prismatic[i] {
                acc = [p[0], p[1], p[2], _mm256_fmadd_pd(p[2], _mm256_set1_pd(q[i]), p[3])];
            } else {
                let (s, c) = (_mm256_set1_pd(sines[i]), _mm256_set1_pd(cosines[i]));
                // (acc O) Rz: column 0 = c p0 + s p1, column 1 = c p1 - s p0
                let c0 = _mm256_fmadd_pd(p[1], s, _mm256_mul_pd(p[0], c));
                let c1 = _mm256_fnmadd_pd(p[0], s, _mm256_mul_pd(p[1], c));
                acc = [c0, c1, p[2], p[3]];
            }
            frame(i, store(acc[2]), store(acc[3]));
        }
        let t = times(&acc, &self.fast_tip4);
        X4 { c: [store(t[0]), store(t[1]), store(t[2]), store(t[3])] }.to_xf()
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

    /// The tip pose by the portable code path alone (no FMA, no AVX2), whatever the CPU has: for the benchmark
    /// that measures what the vectorised path gains (`benches/kinematics.rs`, `ur5e/fk_tool0_pose_portable`).
    #[doc(hidden)]
    pub fn fk_portable(&self, q: &[f64]) -> Result<Pose, KinematicsError> {
        self.check_len(q)?;
        Ok(self.fk_xf_g::<false>(q).to_pose())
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
        // the lane version
        let mut worst: f64 = 0.0;
        let mut x = -50.0;
        while x < 50.0 {
            let xs: [f64; 8] = std::array::from_fn(|i| x + i as f64 * 0.37);
            let (s, c) = sin_cos_lanes(&xs);
            for i in 0..8 {
                worst = worst.max((s[i] - xs[i].sin()).abs()).max((c[i] - xs[i].cos()).abs());
            }
            x += 0.0131;
        }
        assert!(worst < 5e-16, "lanes: worst error {worst:e}");
        let (s, c) = sin_cos_lanes(&[1e7, f64::NAN, 0.0, -0.0, 3.0, -3.0, 1e-300, 2e5]);
        assert_eq!((s[0], c[0]), 1e7f64.sin_cos());
        assert!(s[1].is_nan() && c[1].is_nan());
        assert_eq!((s[7], c[7]), 2e5f64.sin_cos());
        assert!((s[4] - 3f64.sin()).abs() < 1e-16 && (c[5] - (-3f64).cos()).abs() < 1e-16);
    }

    /// The vectorised sweep (the crate's only unsafe code) against the portable path on chains built in memory, so
    /// that Miri can run it (it allows no file access): revolute and prismatic joints, 1 to 8 joints (the sweep's
    /// range) and 9 (the FMA scalar fallback). Under Miri the AVX2 path is taken only when the target features are
    /// enabled at compile time: `RUSTFLAGS="-C target-feature=+avx2,+fma" cargo +nightly miri test -p
    /// tristar-robot --lib simd_paths_agree_on_chains_in_memory`.
    #[test]
    fn simd_paths_agree_on_chains_in_memory() {
        use crate::{Chain, Joint, JointKind};
        use nalgebra::{UnitQuaternion, Vector3};
        let joint = |i: usize| Joint {
            name: format!("j{i}"),
            kind: if i % 4 == 3 { JointKind::Prismatic } else { JointKind::Revolute },
            axis: [Vector3::z(), Vector3::y(), Vector3::new(1.0, 0.0, 1.0).normalize()][i % 3],
            t_prev_joint: Pose::from_parts(
                nalgebra::Translation3::new(0.1 * i as f64, 0.02, 0.15),
                UnitQuaternion::from_euler_angles(0.1 * i as f64, -0.2, 0.3),
            ),
            lower: -3.0,
            upper: 3.0,
            velocity: 1.0,
            child_link: format!("l{i}"),
        };
        let steps = if cfg!(miri) { 3 } else { 50 };
        // Built with the target features (as the Miri command above does), the dispatch must take the AVX2 path,
        // so that the comparison below runs the unsafe code and not the portable code twice.
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2", target_feature = "fma"))]
        assert!(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"));
        for n in [1, 2, 6, 7, 8, 9] {
            let chain = Chain::from_parts(
                "mem",
                "base",
                "tip",
                (0..n).map(joint).collect(),
                vec![],
                Pose::translation(0.0, 0.0, 0.1),
            )
            .expect("a valid chain");
            for k in 0..steps {
                let q: Vec<f64> = (0..n).map(|i| ((k * 37 + i * 11) % 600) as f64 / 100.0 - 3.0).collect();
                let a = chain.fk_xf_g::<false>(&q);
                let c = chain.fk_xf(&q);
                assert!((a.p - c.p).amax() < 1e-13 && (a.r - c.r).amax() < 1e-13, "fk, {n} joints");
                let mut j1 = nalgebra::Matrix6xX::zeros(n);
                let mut j2 = nalgebra::Matrix6xX::zeros(n);
                chain.jacobian_xf_into(&q, crate::JacobianFrame::Space, &mut j1);
                chain.jacobian_portable_into(&q, &mut j2);
                assert!((j1 - j2).amax() < 1e-13, "jacobian, {n} joints");
            }
        }
    }

    #[test]
    fn both_code_paths_agree() {
        let chain = crate::Chain::from_urdf_file(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/robots/ur5e.urdf"),
            "base",
            "tool0",
        )
        .expect("shipped model");
        for k in 0..200 {
            let q: Vec<f64> = (0..6).map(|i| ((k * 37 + i * 11) % 628) as f64 / 100.0 - 3.0).collect();
            let a = chain.fk_xf_g::<false>(&q);
            let b = chain.fk_xf_g::<true>(&q);
            assert!((a.p - b.p).amax() < 1e-14 && (a.r - b.r).amax() < 1e-14);
            let c = chain.fk_xf(&q); // the dispatched (vectorised when available) path
            assert!((a.p - c.p).amax() < 1e-14 && (a.r - c.r).amax() < 1e-14);
            let mut j1 = nalgebra::Matrix6xX::zeros(6);
            let mut j2 = nalgebra::Matrix6xX::zeros(6);
            let t1 = chain.jacobian_xf_into(&q, crate::JacobianFrame::Space, &mut j1);
            chain.jacobian_portable_into(&q, &mut j2);
            assert!((j1 - j2).amax() < 1e-14 && (t1.p - a.p).amax() < 1e-14);
        }
    }
}
