//! Averages of rotations, poses, screw axes and screw motions (paper 2.1.2, 2.2.1.1).

use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};

use crate::{GeomError, Pose, ScrewAxis, ScrewMotion};

/// The weighted average rotation by Markley's method: the unit quaternion that maximises Σ wᵢ (qᵢ · q)², the
/// eigenvector of the largest eigenvalue of M = Σ wᵢ qᵢ qᵢᵀ. Sign-invariant (q and −q are one rotation), so no
/// hemisphere alignment is needed. The result is signed to agree with the first input.
///
/// Weights must be finite and non-negative with a positive sum.
pub fn weighted_rotation_mean(rotations: &[(UnitQuaternion<f64>, f64)]) -> Result<UnitQuaternion<f64>, GeomError> {
    if rotations.is_empty() {
        return Err(GeomError::Empty { what: "rotation average" });
    }
    let mut m = Matrix4::zeros();
    let mut total = 0.0;
    for (q, w) in rotations {
        if !(w.is_finite() && *w >= 0.0) {
            return Err(GeomError::InvalidParameter { name: "weight", expected: "a finite weight >= 0" });
        }
        if !q.coords.iter().all(|x| x.is_finite()) {
            return Err(GeomError::NonFinite { what: "rotation" });
        }
        m += q.coords * q.coords.transpose() * *w;
        total += w;
    }
    if total <= 0.0 {
        return Err(GeomError::InvalidParameter { name: "weight", expected: "weights with a positive sum" });
    }
    let eig = nalgebra::SymmetricEigen::new(m / total);
    let mut order: Vec<usize> = (0..4).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    // Two equal top eigenvalues mean no unique mean (two rotations 180° apart with equal weight, ...).
    if eig.eigenvalues[order[0]] - eig.eigenvalues[order[1]] < 1e-12 {
        return Err(GeomError::Degenerate { what: "rotation average" });
    }
    let mut v = eig.eigenvectors.column(order[0]).into_owned();
    if v.dot(&rotations[0].0.coords) < 0.0 {
        v = -v;
    }
    Ok(UnitQuaternion::from_quaternion(Quaternion::from(v)))
}

/// The average rotation (Markley's method, equal weights). See [`weighted_rotation_mean`].
pub fn rotation_mean(rotations: &[UnitQuaternion<f64>]) -> Result<UnitQuaternion<f64>, GeomError> {
    let weighted: Vec<_> = rotations.iter().map(|&q| (q, 1.0)).collect();
    weighted_rotation_mean(&weighted)
}

/// The average pose: the Markley rotation mean and the arithmetic mean of the translations (as the authors' code's
/// `average_transformation_matrix`).
pub fn pose_mean(poses: &[Pose]) -> Result<Pose, GeomError> {
    let rotations: Vec<_> = poses.iter().map(|p| p.rotation).collect();
    let rotation = rotation_mean(&rotations)?;
    let sum: Vector3<f64> = poses.iter().map(|p| p.translation.vector).sum();
    let t = sum / poses.len() as f64;
    if !t.iter().all(|x| x.is_finite()) {
        return Err(GeomError::NonFinite { what: "translation" });
    }
    Ok(Pose::from_parts(Translation3::from(t), rotation))
}

/// Flips each axis onto the side of the first one (by its direction: ω, or v for a translation) and returns the
/// signs used (+1 or −1).
fn alignment_signs(axes: &[ScrewAxis]) -> Vec<f64> {
    let reference = axes[0].direction();
    axes.iter().map(|s| if s.direction().dot(&reference) < 0.0 { -1.0 } else { 1.0 }).collect()
}

/// The average screw axis: each axis first flipped onto the side of the first one (an axis and its reverse are
/// the same line), then the 6-vectors averaged, then the mean renormalised (which the authors' code forgot).
pub fn screw_axis_mean(axes: &[ScrewAxis]) -> Result<ScrewAxis, GeomError> {
    let weighted: Vec<_> = axes.iter().map(|&s| (s, 1.0)).collect();
    weighted_screw_axis_mean(&weighted)
}

/// The weighted average screw axis (as [`screw_axis_mean`], each 6-vector weighted, e.g. by its segment's angle).
/// Weights must be finite and non-negative with a positive sum.
pub fn weighted_screw_axis_mean(axes: &[(ScrewAxis, f64)]) -> Result<ScrewAxis, GeomError> {
    if axes.is_empty() {
        return Err(GeomError::Empty { what: "screw axis average" });
    }
    if axes.iter().any(|(_, w)| !(w.is_finite() && *w >= 0.0)) {
        return Err(GeomError::InvalidParameter { name: "weight", expected: "a finite weight >= 0" });
    }
    let total: f64 = axes.iter().map(|(_, w)| w).sum();
    if total <= 0.0 {
        return Err(GeomError::InvalidParameter { name: "weight", expected: "weights with a positive sum" });
    }
    let plain: Vec<ScrewAxis> = axes.iter().map(|(s, _)| *s).collect();
    let signs = alignment_signs(&plain);
    let sum: Vector6<f64> = axes.iter().zip(&signs).map(|((s, w), k)| s.to_vector() * (*k * w)).sum();
    ScrewAxis::from_vector(&(sum / total)).map_err(|e| match e {
        GeomError::ZeroScrew => GeomError::Degenerate { what: "screw axis average" },
        other => other,
    })
}

/// The average screw motion: axes aligned and averaged as in [`screw_axis_mean`], and the angles, each negated
/// when its axis was flipped, averaged.
///
/// Near a half turn the logarithm picks the sign of the axis arbitrarily, so two demonstrations of one rotation of π
/// can come out as (S, π) and (−S, π), aligned (S, π) and (S, −π), whose plain mean is no rotation at all. So when
/// the first angle and another are both within a logarithm's range (|θ| ≤ π) but more than π apart after
/// alignment, the other is taken as the same end pose turned 2π the other way about the same line, with the same
/// travel along it (π − 0.01 about −z, i.e. π + 0.01 about z, next to π − 0.01 about z). Angles beyond π (merged
/// multi-turn motions, whose turn count matters) are averaged as they are.
pub fn screw_motion_mean(motions: &[ScrewMotion]) -> Result<ScrewMotion, GeomError> {
    if motions.is_empty() {
        return Err(GeomError::Empty { what: "screw motion average" });
    }
    let axes: Vec<_> = motions.iter().map(|m| m.axis).collect();
    let signs = alignment_signs(&axes);
    let mut aligned: Vec<ScrewMotion> = motions
        .iter()
        .zip(&signs)
        .map(|(m, k)| if *k < 0.0 { ScrewMotion::new(m.axis.reversed(), -m.theta) } else { *m })
        .collect();
    let reference = aligned[0].theta;
    for m in aligned.iter_mut().skip(1) {
        let gap = m.theta - reference;
        let in_log_range = |t: f64| t.abs() <= std::f64::consts::PI + 1e-9;
        if m.axis.is_translation()
            || gap.abs() <= std::f64::consts::PI
            || !in_log_range(m.theta)
            || !in_log_range(reference)
        {
            continue;
        }
        let shifted = m.theta - std::f64::consts::TAU * gap.signum();
        let (Some(point), Some(pitch)) = (m.axis.point(), m.axis.pitch()) else { continue };
        if shifted.abs() < 1e-12 {
            continue;
        }
        let axis = ScrewAxis::rotation(&point, &m.axis.direction(), pitch * m.theta / shifted)?;
        *m = ScrewMotion::new(axis, shifted);
    }
    let axis = screw_axis_mean(&aligned.iter().map(|m| m.axis).collect::<Vec<_>>())?;
    let theta = aligned.iter().map(|m| m.theta).sum::<f64>() / aligned.len() as f64;
    Ok(ScrewMotion::new(axis, theta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Point3;

    #[test]
    fn rotation_mean_of_a_symmetric_spread() {
        let axis = Vector3::z_axis();
        let qs = [
            UnitQuaternion::from_axis_angle(&axis, 0.5),
            UnitQuaternion::from_axis_angle(&axis, 0.7),
            UnitQuaternion::from_axis_angle(&axis, 0.9),
        ];
        let m = rotation_mean(&qs).unwrap();
        assert_relative_eq!(m.angle_to(&UnitQuaternion::from_axis_angle(&axis, 0.7)), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn rotation_mean_ignores_quaternion_sign() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 2.0);
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        let m = rotation_mean(&[q, neg, q]).unwrap();
        assert_relative_eq!(m.angle_to(&q), 0.0, epsilon = 1e-12);
        assert!(m.coords.dot(&q.coords) > 0.0);
    }

    #[test]
    fn degenerate_and_empty_rotation_means() {
        let a = UnitQuaternion::identity();
        let b = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
        assert_eq!(rotation_mean(&[a, b]), Err(GeomError::Degenerate { what: "rotation average" }));
        assert_eq!(rotation_mean(&[]), Err(GeomError::Empty { what: "rotation average" }));
        assert!(weighted_rotation_mean(&[(a, -1.0)]).is_err());
    }

    #[test]
    fn screw_axis_mean_aligns_and_renormalises() {
        let s1 = ScrewAxis::rotation(&Point3::origin(), &Vector3::new(0.1, 0.0, 1.0), 0.0).unwrap();
        let s2 = ScrewAxis::rotation(&Point3::origin(), &Vector3::new(-0.1, 0.0, 1.0), 0.0).unwrap().reversed();
        let m = screw_axis_mean(&[s1, s2]).unwrap();
        assert_relative_eq!(m.omega().norm(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(*m.omega(), Vector3::z(), epsilon = 1e-15);
    }

    #[test]
    fn weighted_screw_axis_mean_leans_to_the_heavy_axis() {
        let a = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), 0.0).unwrap();
        let b = ScrewAxis::rotation(&Point3::origin(), &Vector3::x(), 0.0).unwrap();
        let m = weighted_screw_axis_mean(&[(a, 3.0), (b, 1.0)]).unwrap();
        assert_relative_eq!(*m.omega(), Vector3::new(1.0, 0.0, 3.0).normalize(), epsilon = 1e-15);
        assert!(weighted_screw_axis_mean(&[(a, 0.0)]).is_err());
    }

    #[test]
    fn screw_motion_mean_flips_angles_with_axes() {
        let z = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), 0.0).unwrap();
        let m = screw_motion_mean(&[ScrewMotion::new(z, 1.0), ScrewMotion::new(z.reversed(), -2.0)]).unwrap();
        assert_eq!(m.axis, z);
        assert_relative_eq!(m.theta, 1.5, epsilon = 1e-15);
    }

    #[test]
    fn screw_motion_mean_of_half_turns_whose_log_picked_opposite_axes() {
        let z = ScrewAxis::rotation(&Point3::new(0.1, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        let pi = std::f64::consts::PI;
        let motions = [ScrewMotion::new(z, pi), ScrewMotion::new(z.reversed(), pi), ScrewMotion::new(z.reversed(), pi)];
        let m = screw_motion_mean(&motions).unwrap();
        assert_relative_eq!(m.theta.abs(), pi, epsilon = 1e-12);
        let (rot, trans) = crate::pose::distance(&m.exp(), &motions[0].exp());
        assert!(rot < 1e-9 && trans < 1e-12, "{rot} {trans}");
        // with noise: π − 0.01 about z and π + 0.01 about z (logged as π − 0.01 about −z) average to π
        let m =
            screw_motion_mean(&[ScrewMotion::new(z, pi - 0.01), ScrewMotion::new(z.reversed(), pi - 0.01)]).unwrap();
        assert_relative_eq!(m.theta, pi, epsilon = 1e-12);
        // a pitched half turn keeps its travel along the axis
        let h = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), 0.01).unwrap();
        let a = ScrewMotion::new(h, pi);
        let b = ScrewMotion::log(&a.exp()).unwrap();
        let m = screw_motion_mean(&[a, ScrewMotion::new(b.axis.reversed(), -b.theta), b]).unwrap();
        let (rot, trans) = crate::pose::distance(&m.exp(), &a.exp());
        assert!(rot < 1e-9 && trans < 1e-9, "{rot} {trans}");
        // multi-turn motions keep their turn counts: 1 and 3 turns average to 2
        let tau = std::f64::consts::TAU;
        let m = screw_motion_mean(&[ScrewMotion::new(h, tau), ScrewMotion::new(h, 3.0 * tau)]).unwrap();
        assert_relative_eq!(m.theta, 2.0 * tau, epsilon = 1e-12);
        assert_relative_eq!(m.axis.pitch().unwrap(), 0.01, epsilon = 1e-15);
    }

    #[test]
    fn pose_mean_of_two() {
        let a = Pose::translation(0.0, 0.0, 0.0);
        let b = Pose::from_parts(Translation3::new(2.0, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4));
        let m = pose_mean(&[a, b]).unwrap();
        assert_relative_eq!(m.translation.vector, Vector3::new(1.0, 0.0, 0.0), epsilon = 1e-15);
        assert_relative_eq!(m.rotation.angle(), 0.2, epsilon = 1e-12);
    }
}
