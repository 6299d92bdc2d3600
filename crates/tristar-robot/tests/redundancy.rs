//! Redundant and deficient arms along long rotations: the Baxter arm (7 joints, wrist roll w2 with less than a
//! turn of range) turning a tool a whole turn about the vertical, as stirring does, and the limits of the tracker.

use std::f64::consts::{PI, TAU};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{IkSolver, PathOptions, Placements, plan_path};

fn arm(name: &str) -> (IkSolver, Pose) {
    let dir = shipped_models_dir();
    let p = Placements::from_file(dir.join("placements.ron")).unwrap();
    let (chain, t_table_base) = p.load_chain(name, &dir).unwrap();
    (IkSolver::new(chain), t_table_base)
}

/// The flange pointing down at `height` above the workspace centre, moving on a circle of `radius` while turning
/// a whole turn about the vertical (one pose per degree), in the arm's base frame.
fn stir_circle(t_table_base: &Pose, height: f64, radius: f64) -> Vec<Pose> {
    (0..=360)
        .map(|k| {
            let a = (k as f64).to_radians();
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
            t_table_base.inverse() * Pose::from_parts(Translation3::new(radius * a.cos(), radius * a.sin(), height), r)
        })
        .collect()
}

#[test]
fn baxter_turns_a_tool_a_whole_turn_about_the_vertical() {
    let (solver, t_table_base) = arm("baxter_left_arm");
    let w2 = &solver.chain().joints()[6];
    assert!(w2.upper - w2.lower < TAU, "the test needs a wrist roll with less than a turn of range");
    let poses = stir_circle(&t_table_base, 0.35, 0.03);
    let seed = vec![0.0; 7];
    let starts = solver.solve_all(&poses[0], &seed).unwrap();
    let mut best = None;
    for s in &starts {
        let path = plan_path(&solver, None, &poses, &s.q, &PathOptions::default());
        eprintln!("start {:?}: {} of {} ({:?})", s.q, path.q.len(), poses.len(), path.failure);
        if path.is_complete() {
            best = Some(path);
            break;
        }
    }
    let path = best.expect("some start tracks the whole turn");
    for (q, t) in path.q.iter().zip(&poses) {
        let r = solver.chain().fk(q).unwrap();
        assert!((r.translation.vector - t.translation.vector).norm() < 1e-6);
        assert!(r.rotation.angle_to(&t.rotation) < 1e-6);
        assert!(solver.chain().within_limits(q, 1e-9));
    }
}

#[test]
fn the_limit_avoiding_reference_moves_only_joints_near_a_limit() {
    let (solver, _) = arm("baxter_left_arm");
    let joints = solver.chain().joints();
    let m = solver.options().limit_margin;
    let mut q: Vec<f64> = joints.iter().map(|j| 0.5 * (j.lower + j.upper)).collect();
    q[6] = joints[6].upper - 0.01;
    q[0] = joints[0].lower + 0.05;
    let r = solver.limit_avoiding_reference(&q);
    assert!((r[6] - (joints[6].upper - m)).abs() < 1e-12, "{r:?}");
    assert!((r[0] - (joints[0].lower + m)).abs() < 1e-12, "{r:?}");
    for k in 1..6 {
        assert_eq!(r[k], q[k]);
    }
    // a 6-joint chain is not redundant: no pull away from its limits
    let (ur, _) = arm("ur5e");
    let q6 = vec![6.2, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(ur.limit_avoiding_reference(&q6), q6);
}

#[test]
fn baxter_reaches_poses_with_the_elbow_straight() {
    // e1 = 0 is the straight-elbow singularity (e1's lower limit is -0.05); the solver must still reach FK(q)
    let (solver, _) = arm("baxter_left_arm");
    for q in [[0.3, -0.5, 0.2, 0.0, 0.4, 0.8, -0.6], [-0.8, 0.2, -1.0, 0.0, 1.2, -0.3, 2.0], [0.0; 7]] {
        let t = solver.chain().fk(&q).unwrap();
        let seed = [0.1, -0.3, 0.0, 0.5, 0.0, 0.5, 0.0];
        let s = solver.solve(&t, &seed).unwrap();
        assert!(s.position_error < 1e-6 && s.orientation_error < 1e-6, "{q:?}: {s:?}");
        assert!(solver.chain().within_limits(&s.q, 1e-9));
    }
}

#[test]
fn youbot_keeps_position_and_a_slightly_unreachable_axis() {
    // The 5-joint youBot points its tcp z axis only within the vertical plane through its first joint: a tool axis
    // tilted 2 degrees out of that plane is out of reach exactly, and is reached in position with the axis error
    // left (within IkOptions::axis_tolerance); one tilted 30 degrees out of it is refused.
    let (solver, _) = arm("youbot_arm");
    let seed: Vec<f64> = solver.chain().joints().iter().map(|j| 0.5 * (j.lower + j.upper)).collect();
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    for (tilt_deg, reachable) in [(2.0f64, true), (30.0, false)] {
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt_deg.to_radians());
        let t = Pose::from_parts(Translation3::new(0.25, 0.0, -0.05), tilt * down);
        match solver.solve(&t, &seed) {
            Ok(s) => {
                assert!(reachable, "{tilt_deg} deg: {s:?}");
                assert!(!s.reaches_pose());
                assert!(s.position_error <= solver.options().track_tolerance, "{s:?}");
                assert!(s.axis_error > 0.5f64.to_radians() && s.axis_error <= solver.options().axis_tolerance, "{s:?}");
            }
            Err(e) => assert!(!reachable, "{tilt_deg} deg: {e}"),
        }
    }
}

/// The shipped `models/robots` folder of this source tree.
fn shipped_models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/robots")
}
