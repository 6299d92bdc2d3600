//! The shipped placements load and put the shared workspace within reach of all three arms.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{IkSolver, Placements, shipped_models_dir};

fn workspace() -> Vec<Pose> {
    let mut out = Vec::new();
    for x in [-0.08, 0.0, 0.08] {
        for y in [-0.08, 0.0, 0.08] {
            for z in [0.12, 0.16, 0.20] {
                for yaw in [0.0, 1.5] {
                    let down = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
                        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
                    out.push(Pose::from_parts(Translation3::new(x, y, z), down));
                }
            }
        }
    }
    out
}

#[test]
fn all_three_arms_reach_the_shared_workspace() {
    let dir = shipped_models_dir();
    let p = Placements::from_file(dir.join("placements.ron")).unwrap();
    assert_eq!(p.robots.len(), 3);
    for name in ["ur5e", "baxter_left_arm", "youbot_arm"] {
        let (chain, t_table_base) = p.load_chain(name, &dir).unwrap();
        let solver = IkSolver::new(chain.clone());
        let seed: Vec<f64> = chain.joints().iter().map(|j| 0.5 * (j.lower.max(-3.0) + j.upper.min(3.0))).collect();
        let (mut reached, mut full) = (0, 0);
        let ws = workspace();
        for t_table_ee in &ws {
            let t_base_ee = t_table_base.inverse() * t_table_ee;
            if let Ok(s) = solver.solve(&t_base_ee, &seed) {
                assert!(s.position_error < 1e-6 && s.axis_error < 1e-6);
                reached += 1;
                full += s.reaches_pose() as usize;
            }
        }
        assert_eq!(reached, ws.len(), "{name}: position and tool axis of every workspace pose");
        if name != "youbot_arm" {
            assert_eq!(full, ws.len(), "{name}: full pose of every workspace pose");
        } else {
            assert!(full >= ws.len() * 3 / 4, "youBot full poses: {full} of {}", ws.len());
        }
    }
}

#[test]
fn bad_placements_are_refused() {
    let e = Placements::from_ron_str("(version: 2, table_frame: \"t\", robots: [])", "p.ron").unwrap_err();
    assert!(e.to_string().contains("version 2"), "{e}");
    let e = Placements::from_ron_str("(version: 1)", "p.ron").unwrap_err();
    assert!(e.to_string().contains("p.ron"), "{e}");
    let p = Placements::from_ron_str("(version: 1, table_frame: \"t\", robots: [])", "p.ron").unwrap();
    assert!(p.robot("ur5e").is_err());
}
