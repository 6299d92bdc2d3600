//! Redundant and deficient arms along long rotations: the Baxter arm (7 joints, wrist roll w2 with less than a
//! turn of range) turning a tool a whole turn about the vertical, as stirring does, and the limits of the tracker.

use std::f64::consts::{PI, TAU};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{IkSolver, PathOptions, Placements, plan_path, shipped_models_dir};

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
            t_table_base.inverse()
                * Pose::from_parts(Translation3::new(radius * a.cos(), radius * a.sin(), height), r)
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
