//! Poses: `t_a_b` is the pose of frame b expressed in frame a (paper: T^a_b), so `t_a_b * t_b_c == t_a_c`.

use nalgebra::{Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};

use crate::GeomError;

/// A rigid transform. `t_a_b` maps coordinates in frame b to coordinates in frame a.
pub type Pose = nalgebra::Isometry3<f64>;

/// How far from a rotation a stored rotation may be (|‖q‖ − 1|, or ‖RᵀR − I‖ and |det R − 1|) before it is
/// refused.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// Whether every number of `t` (translation and quaternion) is finite.
pub fn is_finite(t: &Pose) -> bool {
    t.translation.vector.iter().chain(t.rotation.coords.iter()).all(|v| v.is_finite())
}

/// Checks a pose that came from outside (a file, a user): every number finite, the quaternion of unit norm within
/// [`ROTATION_TOLERANCE`]. Returns the pose with its quaternion renormalised to full precision.
pub fn validated(t: &Pose) -> Result<Pose, GeomError> {
    if !t.translation.vector.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "translation" });
    }
    let q = t.rotation.quaternion();
    if !q.coords.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "rotation" });
    }
    let deviation = (q.norm() - 1.0).abs();
    if deviation > ROTATION_TOLERANCE {
        return Err(GeomError::NotARotation { deviation });
    }
    Ok(Pose::from_parts(t.translation, UnitQuaternion::from_quaternion(*q)))
}

/// The rotation of a 3×3 matrix that must be orthonormal with determinant +1 (within [`ROTATION_TOLERANCE`]).
pub fn rotation_from_matrix(m: &Matrix3<f64>) -> Result<UnitQuaternion<f64>, GeomError> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "rotation" });
    }
    let deviation = (m.transpose() * m - Matrix3::identity()).norm().max((m.determinant() - 1.0).abs());
    if deviation > ROTATION_TOLERANCE {
        return Err(GeomError::NotARotation { deviation });
    }
    Ok(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m)))
}

/// The pose of a 4×4 homogeneous matrix, refused when its rotation block is not a rotation or its bottom row is not
/// (0, 0, 0, 1).
pub fn pose_from_matrix(m: &Matrix4<f64>) -> Result<Pose, GeomError> {
    let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)] - 1.0];
    if !bottom.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "homogeneous matrix" });
    }
    let deviation = bottom.iter().fold(0.0f64, |d, x| d.max(x.abs()));
    if deviation > ROTATION_TOLERANCE {
        return Err(GeomError::NotARotation { deviation });
    }
    let rotation = rotation_from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned())?;
    let t = m.fixed_view::<3, 1>(0, 3).into_owned();
    if !t.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "translation" });
    }
    Ok(Pose::from_parts(Translation3::from(t), rotation))
}

/// How far apart two poses are: the angle of the relative rotation (rad, in \[0, π\]) and the distance between
/// the origins (m).
pub fn distance(a: &Pose, b: &Pose) -> (f64, f64) {
    (crate::so3::angle_between(&a.rotation, &b.rotation), (a.translation.vector - b.translation.vector).norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Quaternion, Vector3};

    #[test]
    fn refuses_what_is_not_a_pose() {
        let q = UnitQuaternion::new_unchecked(Quaternion::new(1.0, 0.1, 0.0, 0.0));
        let bad = Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), q);
        assert!(matches!(validated(&bad), Err(GeomError::NotARotation { .. })));
        let nan = Pose::translation(f64::NAN, 0.0, 0.0);
        assert_eq!(validated(&nan), Err(GeomError::NonFinite { what: "translation" }));
        let shear = Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(rotation_from_matrix(&shear).is_err());
        let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        assert!(rotation_from_matrix(&mirror).is_err());
    }

    #[test]
    fn matrix_round_trip() {
        let t = Pose::from_parts(Translation3::new(0.1, 0.2, 0.3), UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1));
        let back = pose_from_matrix(&t.to_homogeneous()).unwrap();
        let (angle, dist) = distance(&t, &back);
        assert!(angle < 1e-12 && dist < 1e-15);
        let mut m = t.to_homogeneous();
        m[(3, 0)] = 0.5;
        assert!(pose_from_matrix(&m).is_err());
    }
}
