//! Numerical robustness at singular configurations (issue 9): the UR5e at its zero pose (shoulder and wrist
//! singular, the arm stretched out), with its wrist straight (q5 = 0) and its elbow straight (q3 = 0); Baxter's
//! arm with the elbow straight. FK, the Jacobians and every IK entry point must return a result or a typed error,
//! never panic, and a solution they do return must reach its target.

use std::path::PathBuf;

use nalgebra::Matrix6xX;
use proptest::prelude::*;
use tristar_geom::Pose;
use tristar_robot::{Chain, IkOptions, IkSolver, JacobianFrame};

const CASES: u32 = 64;

fn model(name: &str, base: &str, tip: &str) -> Chain {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/robots").join(name);
    Chain::from_urdf_file(p, base, tip).expect("a shipped model")
}

/// FK, all three Jacobians and IK (closed form when the chain has it, the numerical solver, all branches) at the
/// pose of `q`, seeded from `seed`: finite results, and whatever IK returns reaches the target.
fn check_at(chain: &Chain, q: &[f64], seed: &[f64]) {
    let target = chain.fk(q).expect("the vector has the chain's length");
    assert!(target.translation.vector.iter().chain(target.rotation.coords.iter()).all(|x| x.is_finite()));
    let mut j = Matrix6xX::zeros(chain.dof());
    for frame in [JacobianFrame::Space, JacobianFrame::Body, JacobianFrame::WorldAligned] {
        chain.jacobian_into(q, frame, &mut j).expect("sizes match");
        assert!(j.iter().all(|x| x.is_finite()), "{frame:?} Jacobian at {q:?}");
    }
    let reached = |sol_q: &[f64], t: &Pose| {
        let got = chain.fk(sol_q).expect("a solution has the chain's length");
        (got.translation.vector - t.translation.vector).norm()
    };
    for solver in [
        IkSolver::new(chain.clone()),
        IkSolver::with_options(chain.clone(), IkOptions { use_analytic: false, ..IkOptions::default() }),
    ] {
        match solver.solve(&target, seed) {
            Ok(s) => {
                assert!(s.q.iter().all(|x| x.is_finite()));
                let err = reached(&s.q, &target);
                assert!((err - s.position_error).abs() < 1e-9, "the reported error is the real one: {err} vs {s:?}");
                assert!(s.position_error < 1e-4, "a returned solution reaches the target: {s:?}");
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
        if let Ok(all) = solver.solve_all(&target, seed) {
            for s in all {
                assert!(reached(&s.q, &target) < 1e-4, "every branch reaches the target: {s:?}");
            }
        }
    }
}

fn small() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), -1e-9f64..1e-9, -1e-4f64..1e-4]
}

#[test]
fn ur5e_zero_pose_from_many_seeds() {
    let chain = model("ur5e.urdf", "base_link", "tool0");
    let zero = [0.0; 6];
    check_at(&chain, &zero, &zero);
    for seed in [[0.1; 6], [-1.0, -1.5, 1.5, -1.5, -1.5, 0.0], [3.0, -3.0, 3.0, -3.0, 3.0, -3.0]] {
        check_at(&chain, &zero, &seed);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    /// The UR5e near its zero pose, with the wrist straight (q5 = 0, where q4 and q6 line up) and the elbow
    /// straight (q3 = 0) or not.
    #[test]
    fn ur5e_singular_configurations(
        q1 in -3.0f64..3.0, q2 in -3.0f64..0.0, q4 in -3.0f64..3.0, q6 in -3.0f64..3.0,
        e3 in small(), e5 in small(), straight_elbow: bool,
        seed in proptest::collection::vec(-3.0f64..3.0, 6),
    ) {
        let chain = model("ur5e.urdf", "base_link", "tool0");
        let q3 = if straight_elbow { e3 } else { 1.2 + e3 };
        check_at(&chain, &[q1, q2, q3, q4, e5, q6], &seed);
        check_at(&chain, &[e3, e5, e3, e5, e3, e5], &seed);
    }

    /// Baxter's left arm with its elbow (e1, the fourth joint) straight: the shoulder and wrist axes can line up.
    #[test]
    fn baxter_straight_elbow(
        s0 in -1.0f64..1.0, s1 in -1.0f64..0.5, e0 in -1.5f64..1.5, e1 in small(),
        w0 in -1.5f64..1.5, w1 in small(), w2 in -1.5f64..1.5,
        seed in proptest::collection::vec(-0.5f64..0.5, 7),
    ) {
        let chain = model("baxter_left_arm.urdf", "base", "left_gripper");
        let (lo, hi): (Vec<f64>, Vec<f64>) = chain.limits().into_iter().unzip();
        let q: Vec<f64> = [s0, s1, e0, e1, w0, w1, w2].iter().enumerate().map(|(i, v)| v.clamp(lo[i], hi[i])).collect();
        check_at(&chain, &q, &seed);
        check_at(&chain, &[0.0; 7], &seed);
    }
}
