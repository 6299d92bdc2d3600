//! What `apply` and `substitute` print is right, not only well formed: the executed tool poses are the chosen
//! candidate's, a turned copy of the source tool maps back onto it, and a wooden spoon held by its handle knocks
//! with the back of its bowl.

mod common;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

use common::{run_in, scratch};

fn pose(v: &Value) -> Isometry3<f64> {
    let a: Vec<f64> = serde_json::from_value(v.clone()).expect("7 numbers");
    assert_eq!(a.len(), 7);
    Isometry3::from_parts(
        Translation3::new(a[0], a[1], a[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(a[6], a[3], a[4], a[5])),
    )
}

fn learn_knocking(dir: &std::path::Path) {
    let (c, _, e) = run_in(
        dir,
        &[
            "learn",
            "models/demos/knocking",
            "-o",
            "knocking.ron",
            "--tool",
            "models/objects/gavel.obj",
            "--manipulandum",
            "models/objects/gavel_target.obj",
        ],
    );
    assert_eq!(c, 0, "{e}");
}

#[test]
fn the_executed_tool_poses_are_the_chosen_candidates() {
    let dir = scratch("results-apply");
    learn_knocking(&dir);
    for robot in ["ur5e", "baxter_left_arm"] {
        let (c, out, e) = run_in(
            &dir,
            &[
                "apply",
                "knocking.ron",
                "--config",
                "fixtures/configs/knocking.ron",
                "--robot-name",
                robot,
                "--range-step",
                "20",
                "--format",
                "json",
            ],
        );
        assert_eq!(c, 0, "{e}");
        let v: Value = serde_json::from_str(&out).expect("JSON");
        let exec = &v["execution"];
        let chosen = exec["candidate"].as_u64().unwrap() as usize;
        let planned = v["candidates"][chosen]["waypoints"].as_array().unwrap();
        let trajectory = exec["trajectory"].as_array().unwrap();
        let mut matched = 0;
        for w in trajectory {
            let Some(i) = w["waypoint"].as_u64() else { continue };
            let want = pose(&planned[i as usize]["pose"]);
            let got = pose(&w["tool_pose"]);
            assert!((want.translation.vector - got.translation.vector).norm() < 1e-5, "{robot}: waypoint {i}");
            assert!(want.rotation.angle_to(&got.rotation) < 1e-5, "{robot}: waypoint {i}");
            assert_eq!(w["component"], planned[i as usize]["component"]);
            matched += 1;
        }
        assert_eq!(exec["status"], "full");
        assert_eq!(matched, planned.len(), "{robot}: every planned waypoint was executed");
        // The joint names come from each arm's URDF.
        let names = exec["joint_names"].as_array().unwrap().len();
        assert_eq!(names, if robot == "ur5e" { 6 } else { 7 });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_turned_copy_of_the_source_tool_maps_back() {
    let dir = scratch("results-substitute");
    learn_knocking(&dir);
    // The gavel turned 70° about (1, 2, 3) and moved: p_sub = t_sub_src p_src.
    let t_sub_src = Isometry3::from_parts(
        Translation3::new(0.03, -0.02, 0.01),
        UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::new(1.0, 2.0, 3.0)),
            70f64.to_radians(),
        ),
    );
    let gavel = tristar_percept::io::read_mesh(dir.join("models/objects/gavel.obj")).unwrap();
    tristar_percept::io::write_obj(dir.join("turned.obj"), &gavel.transformed(&t_sub_src).unwrap()).unwrap();
    let (c, out, e) = run_in(
        &dir,
        &[
            "substitute",
            "--skill",
            "knocking.ron",
            "--tool",
            "turned.obj",
            "--manipulandum",
            "models/objects/gavel_target.obj",
            "--format",
            "json",
        ],
    );
    assert_eq!(c, 0, "{e}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    let t_src_sub = pose(&v["t_srctool_subtool"]);
    // The gavel's head has two equal ends: the mapping is the inverse turn, or that and a half turn about the
    // handle (z).
    let half = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let err = |extra: &UnitQuaternion<f64>| (t_src_sub.rotation * t_sub_src.rotation).angle_to(extra).to_degrees();
    let e_rot = err(&UnitQuaternion::identity()).min(err(&half));
    assert!(e_rot < 2.0, "rotation off by {e_rot:.2} deg");
    // The substitute's contact area lies where the source's is on the turned copy (or on the other, equal end
    // of the head). (Mapped back with t_srctool_subtool the centroids coincide by construction: not a check.)
    let skill = tristar_skill::Skill::from_ron(&std::fs::read_to_string(dir.join("knocking.ron")).unwrap()).unwrap();
    let g = skill.geometry.as_ref().unwrap();
    let a = skill.contact_areas.as_ref().unwrap();
    let src = a.tool.iter().fold(Vector3::zeros(), |s, &i| s + g.tool_points[i].coords) / a.tool.len() as f64;
    let c: Vec<f64> = serde_json::from_value(v["tool"]["contact_centroid"].clone()).unwrap();
    let found = Point3::new(c[0], c[1], c[2]);
    let d = [Point3::from(src), half * Point3::from(src)]
        .iter()
        .map(|p| (t_sub_src * p - found).norm())
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "turned gavel: rotation error {e_rot:.3} deg, contact centroid {:.2} mm from the turned source's",
        d * 1e3
    );
    assert!(d < 0.005, "the substitute's contact area is {:.1} mm from the turned source's", d * 1e3);
    // Same manipulandum: its mapping is (close to) the identity up to the block's symmetry, and no rescale.
    assert!((v["functional_scale"].as_f64().unwrap() - 1.0).abs() < 0.02);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_wooden_spoon_held_by_its_handle_knocks_with_its_back() {
    let dir = scratch("results-substitute-spoon");
    learn_knocking(&dir);
    // Where the back of the spoon's bowl (its -y, models/objects/wooden_spoon.ron) faces in the gavel's frame; the
    // gavel strikes along +x.
    let spoon = |extra: &[&str]| {
        let mut args = vec![
            "substitute",
            "--skill",
            "knocking.ron",
            "--tool",
            "models/objects/wooden_spoon.obj",
            "--manipulandum",
            "models/objects/tin_can.obj",
        ];
        args.extend_from_slice(extra);
        run_in(&dir, &args)
    };
    let back = |handles: &[&str]| {
        let (c, out, e) = spoon(&[handles, &["--format", "json"]].concat());
        assert_eq!(c, 0, "{e}");
        let v: Value = serde_json::from_str(&out).expect("JSON");
        pose(&v["t_srctool_subtool"]).rotation * -Vector3::y()
    };
    // The handles (the `handle` features) let the alignment decide the two faces as the robot holds the spoon.
    let held =
        back(&["--tool-handle", "-5.69e-5,0.0014926,-0.0694785", "--source-handle", "2.08e-5,2.67e-5,-0.040921"]);
    assert!(held.x > 30f64.to_radians().cos(), "held by its handle, the back faces {held}");
    // Without them the shape alone lays the bowl's concave side onto the gavel's face.
    let unheld = back(&[]);
    assert!(unheld.x < -0.8, "by shape alone, the back faces {unheld}");
    let (c, _, e) = spoon(&["--tool-handle", "1,2", "--source-handle", "0,0,0"]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains("--tool-handle"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
