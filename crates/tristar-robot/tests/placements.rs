//! The shipped placements load and put the shared workspace within reach of all three arms.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{IkSolver, Placements};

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

#[test]
fn stations_are_extra_base_poses_after_the_own_one() {
    let dir = shipped_models_dir();
    let p = Placements::from_file(dir.join("placements.ron")).unwrap();
    for name in ["ur5e", "baxter_left_arm"] {
        let r = p.robot(name).unwrap();
        assert!(r.stations.is_empty(), "{name} is a fixed arm");
        assert_eq!(r.bases(), vec![r.t_table_base.to_pose()]);
    }
    let youbot = p.robot("youbot_arm").unwrap();
    let bases = youbot.bases();
    assert_eq!(bases.len(), youbot.stations.len() + 1);
    assert!(youbot.stations.len() >= 2, "the youBot's mobile base has stations");
    assert_eq!(bases[0], youbot.t_table_base.to_pose());
    // every station keeps the 0.075 m arm base clear of the +-0.08 m workspace square, and faces its centre
    for b in &bases {
        let v = b.translation.vector;
        assert!(v.x.abs().max(v.y.abs()) >= 0.08 + 0.075 - 1e-9, "{b:?}");
        let forward = b.rotation * Vector3::x();
        let to_centre = -Vector3::new(v.x, v.y, 0.0).normalize();
        assert!(forward.dot(&to_centre) > 1.0 - 1e-9, "{b:?} does not face the workspace centre");
    }
    // the mobile base stands behind the table, beside it on either side and at its far side: from behind only, a
    // 5-joint arm cannot push away from itself or sideways (the stroke's tool axis leaves its reach)
    let sides = |pred: &dyn Fn(&Vector3<f64>) -> bool| bases.iter().filter(|b| pred(&b.translation.vector)).count();
    assert!(sides(&|v| v.x < -0.15) >= 2);
    assert!(sides(&|v| v.y < -0.15) >= 2);
    assert!(sides(&|v| v.y > 0.15) >= 2);
    assert!(sides(&|v| v.x > 0.15) >= 2);
    let bad = "(version: 1, table_frame: \"t\", robots: [(name: \"a\", urdf: \"a.urdf\", base_link: \"b\", \
               tip_link: \"t\", t_table_base: (xyz: (0.0, 0.0, 0.0), rpy: (0.0, 0.0, 0.0)), \
               stations: [(xyz: (inf, 0.0, 0.0), rpy: (0.0, 0.0, 0.0))], notes: \"\")])";
    let e = Placements::from_ron_str(bad, "p.ron").unwrap_err();
    assert!(e.to_string().contains("station"), "{e}");
}

/// The shipped `models/robots` folder of this source tree.
fn shipped_models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/robots")
}
