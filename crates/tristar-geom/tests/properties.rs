//! Property tests of tristar-geom: Lie-group identities, screw round trips, interpolation and averages.
//!
//! Angles are drawn with extra weight near 0 and near π, where exp/log formulas lose precision if written naively.
//! 13 properties × 1,000 cases.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;
use std::f64::consts::PI;
use tristar_geom::{
    AngleArc, AxisTolerance, InterpolationStep, Pose, ScrewAxis, ScrewMotion, angle, interpolate, pose_mean,
    rotation_mean, screw_axis_mean, se3, so3,
};

const CASES: u32 = 1000;

fn unit_vector() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0f64..1.0, 0.0f64..(2.0 * PI)).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// Rotation angles in [0, π], a third of them within 1e-6 of 0 and a third within 1e-6 of π.
fn rotation_angle() -> impl Strategy<Value = f64> {
    prop_oneof![0.0f64..1e-6, 1e-6f64..(PI - 1e-6), (PI - 1e-6)..=PI]
}

fn rotation_vector() -> impl Strategy<Value = Vector3<f64>> {
    (unit_vector(), rotation_angle()).prop_map(|(a, t)| a * t)
}

fn translation() -> impl Strategy<Value = Vector3<f64>> {
    (-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn pose() -> impl Strategy<Value = Pose> {
    (rotation_vector(), translation()).prop_map(|(w, t)| Pose::from_parts(Translation3::from(t), so3::exp(&w)))
}

fn screw_axis() -> impl Strategy<Value = ScrewAxis> {
    prop_oneof![
        4 => (unit_vector(), translation(), -0.5f64..0.5)
            .prop_map(|(d, q, h)| ScrewAxis::rotation(&Point3::from(q), &d, h).expect("unit direction")),
        1 => unit_vector().prop_map(|d| ScrewAxis::translation(&d).expect("unit direction")),
    ]
}

fn assert_pose_eq(a: &Pose, b: &Pose, tol: f64) -> Result<(), TestCaseError> {
    let (angle, dist) = tristar_geom::pose::distance(a, b);
    prop_assert!(angle <= tol && dist <= tol, "poses differ by {angle:e} rad and {dist:e} m:\n{a}\n{b}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn so3_log_inverts_exp(w in rotation_vector()) {
        let back = so3::log(&so3::exp(&w));
        if w.norm() < PI - 1e-6 {
            prop_assert!((back - w).norm() <= 1e-12 * (1.0 + w.norm()), "{w} -> {back}");
        } else {
            // At π, ω and −ω are the same rotation.
            prop_assert!((back - w).norm().min((back + w).norm()) <= 1e-9, "{w} -> {back}");
        }
        prop_assert!(back.norm() <= PI + 1e-15);
    }

    #[test]
    fn so3_exp_inverts_log(w in rotation_vector()) {
        let q = so3::exp(&w);
        prop_assert!(q.angle_to(&so3::exp(&so3::log(&q))) <= 1e-14);
    }

    #[test]
    fn se3_exp_inverts_log(t in pose()) {
        assert_pose_eq(&se3::exp(&se3::log(&t)), &t, 1e-10)?;
    }

    #[test]
    fn se3_log_inverts_exp(w in rotation_vector(), v in translation()) {
        prop_assume!(w.norm() < PI - 1e-5);
        let xi = se3::twist(&w, &v);
        let back = se3::log(&se3::exp(&xi));
        prop_assert!((back - xi).norm() <= 1e-8 * (1.0 + xi.norm()), "{xi} -> {back}");
    }

    #[test]
    fn adjoint_is_a_homomorphism(a in pose(), b in pose()) {
        let lhs = se3::adjoint(&(a * b));
        let rhs = se3::adjoint(&a) * se3::adjoint(&b);
        prop_assert!((lhs - rhs).norm() <= 1e-11);
        let inv = se3::adjoint(&a.inverse()) * se3::adjoint(&a);
        prop_assert!((inv - nalgebra::Matrix6::identity()).norm() <= 1e-11);
    }

    #[test]
    fn adjoint_conjugates_the_exponential(t in pose(), w in rotation_vector(), v in translation()) {
        // exp(Ad(T) ξ) = T exp(ξ) T⁻¹: the twist moved to another frame generates the conjugated motion.
        let xi = se3::twist(&w, &v);
        assert_pose_eq(&se3::exp(&se3::transform_twist(&t, &xi)), &(t * se3::exp(&xi) * t.inverse()), 1e-9)?;
    }

    #[test]
    fn screw_motions_round_trip_in_body_and_space_frames(a in pose(), b in pose()) {
        let body = ScrewMotion::between_body(&a, &b);
        let space = ScrewMotion::between_space(&a, &b);
        match (body, space) {
            (Some(body), Some(space)) => {
                assert_pose_eq(&body.apply_body(&a), &b, 1e-9)?;
                assert_pose_eq(&space.apply_space(&a), &b, 1e-9)?;
                prop_assert!((body.theta - space.theta).abs() <= 1e-9);
                let moved = body.axis.transformed(&a);
                prop_assert!((moved.to_vector() - space.axis.to_vector()).norm() <= 1e-8 * (1.0 + space.axis.v().norm()));
            }
            (None, None) => assert_pose_eq(&a, &b, 1e-12)?,
            _ => prop_assert!(false, "body and space disagree on whether there is a motion"),
        }
    }

    #[test]
    fn screw_axes_stay_normalised_and_fix_their_line(s in screw_axis(), t in pose(), theta in -3.0f64..3.0) {
        let moved = s.transformed(&t);
        let n = if moved.is_translation() { moved.v().norm() } else { moved.omega().norm() };
        prop_assert!((n - 1.0).abs() <= 1e-12);
        prop_assert!(moved.agrees_with(&moved, &AxisTolerance::default()));
        if let (Some(q), Some(h)) = (s.point(), s.pitch()) {
            // A point on the axis slides along it by h θ and does not leave it.
            let image = ScrewMotion::new(s, theta).exp() * q;
            let expected = q + s.omega() * (h * theta);
            prop_assert!((image - expected).norm() <= 1e-9 * (1.0 + q.coords.norm()));
        }
    }

    #[test]
    fn rescaling_composes(s in screw_axis(), theta in -3.0f64..3.0, k1 in 0.1f64..3.0, k2 in 0.1f64..3.0) {
        let m = ScrewMotion::new(s, theta);
        let once = m.rescaled(k1 * k2).unwrap();
        let twice = m.rescaled(k1).unwrap().rescaled(k2).unwrap();
        prop_assert!((once.twist() - twice.twist()).norm() <= 1e-12 * (1.0 + once.twist().norm()));
        prop_assert_eq!(m.rescaled(1.0).unwrap(), m);
    }

    #[test]
    fn interpolation_ends_exactly_and_bounds_its_steps(a in pose(), w in rotation_vector(), v in translation()) {
        let xi: Vector6<f64> = se3::twist(&(w * 0.5), &(v * 0.05));
        let b = a * se3::exp(&xi);
        let step = InterpolationStep { angular: 2f64.to_radians(), linear: 2e-3 };
        let path = interpolate(&a, &b, &step).unwrap();
        prop_assert_eq!(path[0], a);
        prop_assert_eq!(*path.last().unwrap(), b);
        for pair in path.windows(2) {
            let (angle, dist) = tristar_geom::pose::distance(&pair[0], &pair[1]);
            prop_assert!(angle <= step.angular + 1e-9, "rotation step {angle}");
            // The chord is never longer than the arc the origin travels.
            prop_assert!(dist <= step.linear + 1e-9, "translation step {dist}");
        }
    }

    #[test]
    fn averages_of_identical_inputs_return_them(t in pose(), s in screw_axis(), n in 1usize..8) {
        let poses = vec![t; n];
        assert_pose_eq(&pose_mean(&poses).unwrap(), &t, 1e-12)?;
        let q: Vec<UnitQuaternion<f64>> = poses.iter().map(|p| p.rotation).collect();
        prop_assert!(rotation_mean(&q).unwrap().angle_to(&t.rotation) <= 1e-7);
        let mean = screw_axis_mean(&vec![s; n]).unwrap();
        prop_assert!((mean.to_vector() - s.to_vector()).norm() <= 1e-12 * (1.0 + s.v().norm()));
    }

    #[test]
    fn enclosing_arcs_hold_their_angles(angles in prop::collection::vec(-10.0f64..10.0, 1..12)) {
        let arc = AngleArc::enclosing(&angles).unwrap();
        for &a in &angles {
            prop_assert!(arc.contains(a), "{a} not in {arc:?}");
        }
        prop_assert!(arc.width >= 0.0 && arc.width < 2.0 * PI);
        // No smaller arc starting at one of the angles holds them all.
        for &a in &angles {
            let width = angles.iter().map(|b| (b - a).rem_euclid(2.0 * PI)).fold(0.0, f64::max);
            prop_assert!(width >= arc.width - 1e-9);
        }
    }

    #[test]
    fn circular_mean_is_rotation_equivariant(angles in prop::collection::vec(-0.5f64..0.5, 1..12), shift in -10.0f64..10.0) {
        let m0 = angle::mean(&angles).unwrap();
        let shifted: Vec<f64> = angles.iter().map(|a| a + shift).collect();
        let m1 = angle::mean(&shifted).unwrap();
        prop_assert!(angle::distance(m1, m0 + shift) <= 1e-9);
    }
}
