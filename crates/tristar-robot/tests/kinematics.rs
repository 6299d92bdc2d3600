//! Jacobians against finite differences, IK(FK(q)) round trips, limits, and the closed form against the
//! numerical solver.

use std::path::PathBuf;

use nalgebra::{Matrix6xX, Vector6};
use proptest::prelude::*;
use tristar_geom::Pose;
use tristar_robot::{Chain, IkGoal, IkOptions, IkSolver, JacobianFrame};

fn model(name: &str, base: &str, tip: &str) -> Chain {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/robots").join(name);
    Chain::from_urdf_file(p, base, tip).unwrap()
}

fn ur5e() -> Chain {
    model("ur5e.urdf", "base_link", "tool0")
}
fn baxter() -> Chain {
    model("baxter_left_arm.urdf", "base", "left_gripper")
}
fn youbot() -> Chain {
    model("youbot_arm.urdf", "arm_link_0", "tcp")
}

/// Finite-difference twist between two nearby poses: (ω; ṗ) with ω from log(b a⁻¹) and ṗ the velocity of the
/// tip origin, both per unit of the parameter step `dt`.
fn fd(a: &Pose, b: &Pose, dt: f64) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let w = (b.rotation * a.rotation.inverse()).scaled_axis() / dt;
    let pdot = (b.translation.vector - a.translation.vector) / dt;
    (w, pdot)
}

fn check_jacobians(chain: &Chain, q: &[f64]) {
    let h = 1e-6;
    let js = chain.jacobian(q, JacobianFrame::Space).unwrap();
    let jb = chain.jacobian(q, JacobianFrame::Body).unwrap();
    let jw = chain.jacobian(q, JacobianFrame::WorldAligned).unwrap();
    let t0 = chain.fk(q).unwrap();
    for i in 0..chain.dof() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let tp = chain.fk(&qp).unwrap();
        let tm = chain.fk(&qm).unwrap();
        let (w, pdot) = fd(&tm, &tp, 2.0 * h);
        let p = t0.translation.vector;
        // space: ω and the velocity of the base-frame point at the origin, v_s = ṗ - ω × p
        let vs = pdot - w.cross(&p);
        let fd_s = Vector6::new(w.x, w.y, w.z, vs.x, vs.y, vs.z);
        let col = js.column(i);
        assert!((col - fd_s).amax() < 1e-7, "space column {i}: {col} vs {fd_s}");
        // body: both in the tip frame, v_b = Rᵀ ṗ
        let rt = t0.rotation.inverse();
        let (wb, vb) = (rt * w, rt * pdot);
        let fd_b = Vector6::new(wb.x, wb.y, wb.z, vb.x, vb.y, vb.z);
        assert!((jb.column(i) - fd_b).amax() < 1e-7, "body column {i}: {} vs {fd_b}", jb.column(i));
        // world aligned: ω and ṗ in base axes
        let c = jw.column(i);
        assert!((c.fixed_rows::<3>(3) - pdot).amax() < 1e-7, "world-aligned column {i}");
        assert!((c.fixed_rows::<3>(0) - col.fixed_rows::<3>(0)).amax() < 1e-12);
    }
    // the _into form writes the same numbers and returns the tip pose
    let mut j = Matrix6xX::zeros(chain.dof());
    let t = chain.jacobian_into(q, JacobianFrame::Space, &mut j).unwrap();
    assert_eq!(j, js);
    assert!((t.translation.vector - t0.translation.vector).norm() < 1e-14);
}

fn q_in_limits(chain: &Chain, u: &[f64]) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .zip(u)
        .map(|(j, &x)| {
            let lo = if j.lower.is_finite() { j.lower } else { -3.0 };
            let hi = if j.upper.is_finite() { j.upper } else { 3.0 };
            lo + (hi - lo) * x
        })
        .collect()
}

proptest! {
    // a fixed stream: the same cases every run (the project's determinism rule); change the seed to explore
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261212),
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    #[test]
    fn jacobians_match_finite_differences(u in proptest::collection::vec(0.02f64..0.98, 7)) {
        for chain in [ur5e(), baxter(), youbot()] {
            let q = q_in_limits(&chain, &u);
            check_jacobians(&chain, &q);
        }
    }

    #[test]
    fn ur5e_ik_of_fk_reaches_the_pose(u in proptest::collection::vec(0.0f64..1.0, 6)) {
        let chain = ur5e();
        let q = q_in_limits(&chain, &u);
        let target = chain.fk(&q).unwrap();
        let solver = IkSolver::new(chain.clone());
        let all = solver.solve_all(&target, &[0.0; 6]).unwrap();
        prop_assert!(!all.is_empty() && all.len() <= 8);
        // the true configuration is one of the branches (modulo 2π)
        let found = all.iter().any(|s| s.q.iter().zip(&q).all(|(a, b)| {
            let d = (a - b).rem_euclid(std::f64::consts::TAU);
            // joint space agrees up to the conditioning of the pose (near shoulder or wrist singularities a pose
            // error of 1e-10 allows joint differences of ~1e-6)
            d.min(std::f64::consts::TAU - d) < 1e-4
        }));
        // (at the wrist singularity, sin q5 = 0, joints 4 and 6 share a continuum: any split is a solution)
        prop_assert!(found || q[4].sin().abs() < 1e-6, "q {:?} not among {:?}", q, all.iter().map(|s| &s.q).collect::<Vec<_>>());
        for s in &all {
            let t = chain.fk(&s.q).unwrap();
            prop_assert!((t.translation.vector - target.translation.vector).norm() < 1e-6);
            prop_assert!(t.rotation.angle_to(&target.rotation) < 1e-6);
            prop_assert!(chain.within_limits(&s.q, 0.0));
            prop_assert!(s.reaches_pose());
        }
    }

    #[test]
    fn numerical_ur5e_agrees_with_the_closed_form(u in proptest::collection::vec(0.05f64..0.95, 6)) {
        let chain = ur5e();
        let q = q_in_limits(&chain, &u);
        let target = chain.fk(&q).unwrap();
        let analytic = IkSolver::new(chain.clone());
        let numeric = IkSolver::with_options(chain.clone(), IkOptions { use_analytic: false, ..IkOptions::default() });
        prop_assert!(analytic.analytic().is_some());
        prop_assert!(numeric.analytic().is_none());
        let n = numeric.solve(&target, &[0.1, -1.0, 1.0, -1.0, 1.0, 0.1]).unwrap();
        let branches = analytic.solve_all(&target, &n.q).unwrap();
        // the numerical answer is one of the closed-form branches
        let nearest = &branches[0];
        let d = nearest.q.iter().zip(&n.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        // joint values agree up to the conditioning of the pose (near the straight-elbow singularity a pose error
        // of 1e-10 allows joint differences of a few 1e-6), and both reach the pose
        prop_assert!(d < 1e-4, "numeric {:?} vs nearest branch {:?}", n.q, nearest.q);
        for s in [&n, nearest] {
            let t = chain.fk(&s.q).unwrap();
            prop_assert!((t.translation.vector - target.translation.vector).norm() < 1e-6);
            prop_assert!(t.rotation.angle_to(&target.rotation) < 1e-6);
        }
    }

    #[test]
    fn baxter_ik_of_fk_within_limits(u in proptest::collection::vec(0.02f64..0.98, 7)) {
        let chain = baxter();
        let q = q_in_limits(&chain, &u);
        let target = chain.fk(&q).unwrap();
        let solver = IkSolver::new(chain.clone());
        let s = solver.solve(&target, &[0.0; 7]).unwrap();
        let t = chain.fk(&s.q).unwrap();
        prop_assert!((t.translation.vector - target.translation.vector).norm() < 1e-6);
        prop_assert!(t.rotation.angle_to(&target.rotation) < 1e-6);
        prop_assert!(chain.within_limits(&s.q, 0.0));
    }

    #[test]
    fn youbot_ik_of_fk_within_limits(u in proptest::collection::vec(0.02f64..0.98, 5)) {
        let chain = youbot();
        let q = q_in_limits(&chain, &u);
        let target = chain.fk(&q).unwrap();
        let solver = IkSolver::new(chain.clone());
        let s = solver.solve(&target, &[2.9, 1.1, -2.5, 1.8, 2.9]).unwrap();
        prop_assert!(s.reaches_pose(), "reachable pose reached only as {:?}", s.goal);
        let t = chain.fk(&s.q).unwrap();
        prop_assert!((t.translation.vector - target.translation.vector).norm() < 1e-6);
        prop_assert!(t.rotation.angle_to(&target.rotation) < 1e-6);
        prop_assert!(chain.within_limits(&s.q, 0.0));
    }
}

#[test]
fn baxter_redundancy_stays_near_the_seed() {
    let chain = baxter();
    let q = [0.2, -0.4, 0.3, 1.2, -0.3, 0.9, 0.2];
    let target = chain.fk(&q).unwrap();
    // seed: the true configuration moved along the self-motion is unknown, so seed near q and expect near q
    let seed = [0.25, -0.45, 0.35, 1.15, -0.25, 0.95, 0.25];
    let s = IkSolver::new(chain.clone()).solve(&target, &seed).unwrap();
    let far = IkSolver::with_options(chain.clone(), IkOptions { redundancy_gain: 0.0, ..IkOptions::default() })
        .solve(&target, &seed)
        .unwrap();
    let dist = |a: &[f64]| a.iter().zip(&seed).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    assert!(s.position_error < 1e-6 && s.orientation_error < 1e-6);
    assert!(
        dist(&s.q) <= dist(&far.q) + 1e-9,
        "pull toward the seed made it farther: {} vs {}",
        dist(&s.q),
        dist(&far.q)
    );
    assert!(dist(&s.q) < 0.15, "solution {:?} far from the seed", s.q);
}

#[test]
fn youbot_unreachable_orientation_falls_back_to_position_and_axis() {
    let chain = youbot();
    // joint 5 turns about the tool axis over 335 deg; a target turned into the 25 deg gap beyond its lower stop
    // keeps position and tool axis reachable, the full pose not (the flipped branch is outside joint 2's range)
    let q = [2.5, 1.2, -2.0, 1.5, 0.05];
    let t = chain.fk(&q).unwrap();
    // joint 5 turns about -z: a positive turn about the tool z is a negative joint change
    let turn = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.25);
    let target = Pose::from_parts(t.translation, t.rotation * turn);
    let solver = IkSolver::new(chain.clone());
    let s = solver.solve(&target, &q).unwrap();
    assert!(matches!(s.goal, IkGoal::PositionAndAxis { .. }), "{s:?}");
    assert!(s.position_error < 1e-6, "{}", s.position_error);
    assert!(s.axis_error < 1e-6, "{}", s.axis_error);
    assert!(s.orientation_error > 0.2 - 1e-3 && s.orientation_error < 0.25 + 1e-3, "residual {}", s.orientation_error);
    assert!(chain.within_limits(&s.q, 0.0));
    // a tool axis out of the arm's plane is not reachable at all: an error with the residual
    let tilt = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.6);
    let out_of_plane = Pose::from_parts(t.translation, tilt * t.rotation);
    match IkSolver::with_options(chain, IkOptions { max_restarts: 5, ..IkOptions::default() }).solve(&out_of_plane, &q)
    {
        Err(tristar_robot::IkError::Unreachable { best }) => {
            assert!(best.axis_error > 1e-3 || best.position_error > 1e-4)
        }
        Ok(s) => panic!("out-of-plane axis reached? {s:?}"),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn youbot_keeps_a_line_through_a_point_off_the_tip() {
    // a tool line 0.12 m out along the tip's z axis, pointing along x (a gavel's strike face held across the
    // gripper): a target turned about that line is out of exact reach (the tip's z axis would leave the arm's
    // plane), but the line itself is where the configuration `q` put it, so position + axis at the line's point
    // must be met exactly, with the tip's origin moved off its target
    let chain = youbot();
    let q = [2.6, 1.0, -1.8, 1.7, 2.0];
    let t = chain.fk(&q).unwrap();
    let (c, d) = (nalgebra::Vector3::new(0.0, 0.0, 0.12), nalgebra::Vector3::x());
    let about = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(d), 0.4);
    let t_tip_turned = Pose::from_parts((c - about * c).into(), about);
    let target = t * t_tip_turned;
    assert!(((target * nalgebra::Point3::from(c)) - (t * nalgebra::Point3::from(c))).norm() < 1e-12);
    let solver =
        IkSolver::with_options(chain.clone(), IkOptions { tool_axis: d, tool_point: c, ..IkOptions::default() });
    let s = solver.solve(&target, &q).unwrap();
    assert!(matches!(s.goal, IkGoal::PositionAndAxis { .. }), "{s:?}");
    let reached = chain.fk(&s.q).unwrap();
    let point = |p: &Pose| p * nalgebra::Point3::from(c);
    assert!((point(&reached) - point(&target)).norm() < 1e-6, "{}", (point(&reached) - point(&target)).norm());
    assert!((reached.rotation * d).angle(&(target.rotation * d)) < 1e-6);
    assert!(s.position_error < 1e-6 && s.axis_error < 1e-6, "{s:?}");
    assert!((reached.translation.vector - target.translation.vector).norm() > 1e-3, "the tip kept its origin");
    assert!(chain.within_limits(&s.q, 0.0));
    // the axis given per call (`track_with_axis`, as a line fixed in the world is) and tracked from `q`: `q`
    // itself keeps the line, so tracking stays there
    let tracked = solver.track_with_axis(&target, &q, &d).unwrap();
    assert!(distance(&tracked.q, &q) < 1e-4, "{:?} vs {q:?}", tracked.q);
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

#[test]
fn unreachable_pose_reports_the_residual() {
    let chain = ur5e();
    let solver = IkSolver::with_options(chain, IkOptions { max_restarts: 3, ..IkOptions::default() });
    let far = Pose::translation(2.0, 0.0, 0.3);
    match solver.solve(&far, &[0.0; 6]) {
        Err(tristar_robot::IkError::Unreachable { best }) => {
            assert!(best.position_error > 0.9, "{}", best.position_error);
        }
        other => panic!("expected unreachable, got {other:?}"),
    }
    // wrong seed length is an error, not a panic
    assert!(solver.solve(&Pose::identity(), &[0.0; 3]).is_err());
    assert!(solver.solve(&Pose::translation(f64::NAN, 0.0, 0.0), &[0.0; 6]).is_err());
}

#[test]
fn same_query_same_answer() {
    let chain = baxter();
    let target = chain.fk(&[0.5, -0.2, -0.4, 1.6, 0.2, 0.4, -0.7]).unwrap();
    let a = IkSolver::new(chain.clone()).solve(&target, &[0.0; 7]).unwrap();
    let b = IkSolver::new(chain).solve(&target, &[0.0; 7]).unwrap();
    assert_eq!(a.q, b.q);
}

#[test]
fn success_rates_on_random_reachable_targets() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    // UR5e, as in the peers' benchmark: q ~ U(-π, π), closed form with checks, from zero
    let chain = ur5e();
    let solver = IkSolver::new(chain.clone());
    let mut ok = 0;
    for _ in 0..500 {
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)).collect();
        let t = chain.fk(&q).unwrap();
        ok += solver.solve(&t, &[0.0; 6]).is_ok_and(|s| s.position_error < 1e-6 && s.orientation_error < 1e-6) as usize;
    }
    assert!(ok >= 498, "UR5e closed form: {ok} of 500");
    // Baxter, numerical from zero
    let chain = baxter();
    let solver = IkSolver::new(chain.clone());
    let mut ok = 0;
    for _ in 0..200 {
        let q: Vec<f64> = chain.joints().iter().map(|j| rng.random_range(j.lower..j.upper)).collect();
        let t = chain.fk(&q).unwrap();
        ok += solver.solve(&t, &[0.0; 7]).is_ok_and(|s| s.position_error < 1e-6 && s.orientation_error < 1e-6) as usize;
    }
    assert!(ok >= 198, "Baxter numerical: {ok} of 200");
}
