//! Jacobians of the tip: space, body and world-aligned (geometric), each 6 x n with rows (angular; linear).
//!
//! * **Space** Jacobian `J_s`: column i is the screw axis of joint i in the base frame at `q`, so the tip's space
//!   twist is `V_s = J_s q̇` with `V_s = (ω_s, v_s)` and `v_s` the velocity of the base-frame point at the origin.
//! * **Body** Jacobian `J_b = Ad(t_base_tip⁻¹) J_s`: the twist in the tip frame.
//! * **World-aligned** (pinocchio's `LOCAL_WORLD_ALIGNED`): angular velocity and the velocity of the tip origin,
//!   both in base-frame axes. This is what the numerical IK uses.
//!
//! The `_into` forms write into a caller's matrix and allocate nothing.

use nalgebra::{Matrix6xX, Vector3};
use tristar_geom::Pose;

use crate::chain::Chain;
use crate::error::KinematicsError;
use crate::fk::Xf;

/// Which Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// Screw axes in the base frame.
    Space,
    /// Twist in the tip frame.
    Body,
    /// Angular velocity and tip-origin velocity, in base-frame axes.
    WorldAligned,
}

impl Chain {
    /// Writes the space Jacobian into `j` (6 x n) and returns the tip transform.
    ///
    /// Unsafe, and why: calling the `#[target_feature]` kernel. Measured need (`cargo bench -p tristar-robot --bench
    /// kinematics -- 'ur5e/jacobian_space'`, against `ur5e/jacobian_space_portable`, criterion medians): 607 vs
    /// 1495 ns, 0.41 of the portable time (docs/reliability.md, "Unsafe code"). Checked against the portable path
    /// under Miri by `fk::tests::simd_paths_agree_on_chains_in_memory`.
    #[inline]
    #[allow(unsafe_code)] // calling a #[target_feature] function: measured need in the doc comment above
    pub(crate) fn jacobian_space_xf(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Xf {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports FMA and AVX2 (checked on the line above), the features the function enables.
            return unsafe { self.jacobian_space_xf_fma(q, j) };
        }
        self.jacobian_space_xf_g::<false>(q, j)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma,avx2")]
    fn jacobian_space_xf_fma(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Xf {
        if self.fast_origins.len().min(q.len()) > 8 {
            return self.jacobian_space_xf_g::<true>(q, j);
        }
        let prismatic = &self.fast_prismatic;
        self.sweep_avx(q, |i, z, p| {
            let z = Vector3::new(z[0], z[1], z[2]);
            let mut col = j.column_mut(i);
            if prismatic[i] {
                col.fixed_rows_mut::<3>(0).fill(0.0);
                col.fixed_rows_mut::<3>(3).copy_from(&z);
            } else {
                let v = Vector3::new(p[0], p[1], p[2]).cross(&z);
                col.fixed_rows_mut::<3>(0).copy_from(&z);
                col.fixed_rows_mut::<3>(3).copy_from(&v);
            }
        })
    }

    /// The portable (non-FMA) space Jacobian, for comparing the code paths in tests.
    #[cfg(test)]
    pub(crate) fn jacobian_portable_into(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Xf {
        self.jacobian_space_xf_g::<false>(q, j)
    }

    /// The space Jacobian by the portable code path alone (no FMA, no AVX2): for the benchmark that measures what
    /// the vectorised path gains (`benches/kinematics.rs`, `ur5e/jacobian_space_portable`).
    #[doc(hidden)]
    pub fn jacobian_space_portable_into(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Result<Pose, KinematicsError> {
        self.check_jac(q, j)?;
        Ok(self.jacobian_space_xf_g::<false>(q, j).to_pose())
    }

    #[inline(always)]
    fn jacobian_space_xf_g<const F: bool>(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Xf {
        let mut acc = Xf::IDENTITY;
        for (i, &qi) in q.iter().enumerate().take(self.fast_origins.len()) {
            acc = self.step_g::<F>(&acc, i, qi);
            let z: Vector3<f64> = acc.r.column(2).into_owned();
            let mut col = j.column_mut(i);
            if self.fast_prismatic[i] {
                col.fixed_rows_mut::<3>(0).fill(0.0);
                col.fixed_rows_mut::<3>(3).copy_from(&z);
            } else {
                let v = acc.p.cross(&z);
                col.fixed_rows_mut::<3>(0).copy_from(&z);
                col.fixed_rows_mut::<3>(3).copy_from(&v);
            }
        }
        acc.mul_g::<F>(&self.fast_tip)
    }

    fn check_jac(&self, q: &[f64], j: &Matrix6xX<f64>) -> Result<(), KinematicsError> {
        self.check_len(q)?;
        if j.ncols() != self.joints.len() {
            return Err(KinematicsError::BufferSize {
                what: "Jacobian columns",
                expected: self.joints.len(),
                got: j.ncols(),
            });
        }
        Ok(())
    }

    /// Writes the Jacobian in `frame` into `j` (6 x n, rows angular then linear) and returns `t_base_tip`.
    pub fn jacobian_into(
        &self,
        q: &[f64],
        frame: JacobianFrame,
        j: &mut Matrix6xX<f64>,
    ) -> Result<Pose, KinematicsError> {
        self.check_jac(q, j)?;
        let t = self.jacobian_xf_into(q, frame, j);
        Ok(t.to_pose())
    }

    /// As [`jacobian_into`](Self::jacobian_into) with the tip as rotation matrix and translation (no checks).
    #[inline]
    pub(crate) fn jacobian_xf_into(&self, q: &[f64], frame: JacobianFrame, j: &mut Matrix6xX<f64>) -> Xf {
        let t = self.jacobian_space_xf(q, j);
        match frame {
            JacobianFrame::Space => {}
            JacobianFrame::WorldAligned => {
                // v_tip = v_s + ω × p_tip
                for mut col in j.column_iter_mut() {
                    let w = Vector3::new(col[0], col[1], col[2]);
                    let add = w.cross(&t.p);
                    col[3] += add[0];
                    col[4] += add[1];
                    col[5] += add[2];
                }
            }
            JacobianFrame::Body => {
                // Ad(T⁻¹): ω_b = Rᵀ ω, v_b = Rᵀ (v - p × ω)
                let rt = t.r.transpose();
                for mut col in j.column_iter_mut() {
                    let w = Vector3::new(col[0], col[1], col[2]);
                    let v = Vector3::new(col[3], col[4], col[5]);
                    let wb = rt * w;
                    let vb = rt * (v - t.p.cross(&w));
                    col.fixed_rows_mut::<3>(0).copy_from(&wb);
                    col.fixed_rows_mut::<3>(3).copy_from(&vb);
                }
            }
        }
        t
    }

    /// The Jacobian in `frame` at `q` (6 x n, rows angular then linear).
    pub fn jacobian(&self, q: &[f64], frame: JacobianFrame) -> Result<Matrix6xX<f64>, KinematicsError> {
        let mut j = Matrix6xX::zeros(self.joints.len());
        self.jacobian_into(q, frame, &mut j)?;
        Ok(j)
    }

    /// The space Jacobian (screw axes in the base frame).
    pub fn jacobian_space(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        self.jacobian(q, JacobianFrame::Space)
    }

    /// The body Jacobian (twist in the tip frame).
    pub fn jacobian_body(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        self.jacobian(q, JacobianFrame::Body)
    }
}
