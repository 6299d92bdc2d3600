//! `tristar perceive` on views the simulation wrote as a real camera's files: a puck and a block on the table, two
//! cameras with 2 mm of noise, each a millimetre PNG and a camera RON (one as a ROS camera_info YAML).

mod common;

use std::path::Path;
use std::sync::Arc;

use common::{run_in, scratch};
use tristar_percept::camera::write_camera;
use tristar_percept::depth::{DepthImage, MILLIMETRES, write_depth_png};
use tristar_percept::scene::SceneObjects;
use tristar_sim::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, Scene, SensorRig, resting_pose};

fn write_views(dir: &Path) -> nalgebra::Isometry3<f64> {
    let shipped = tristar_sim::Shipped::source_tree().unwrap();
    let (puck, block) = (Arc::new(shipped.object("puck").unwrap()), Arc::new(shipped.object("gavel_target").unwrap()));
    let mut scene = Scene::with_table();
    let truth = resting_pose(&puck.mesh, -0.05, 0.06, 0.0);
    scene.add(puck, truth);
    scene.add(block.clone(), resting_pose(&block.mesh, 0.07, -0.06, 0.5));
    for (i, c) in SensorRig::default().cameras.iter().enumerate() {
        let cam = DepthCamera { intrinsics: CameraIntrinsics::azure_kinect_nfov(2), ..c.clone() };
        let frame = cam.capture(&scene, &DepthNoise::gaussian(0.002), 40 + i as u64).unwrap();
        write_depth_png(dir.join(format!("view{i}.png")), &cam.depth_image(&frame).unwrap(), MILLIMETRES).unwrap();
        let calibration = cam.calibration();
        write_camera(dir.join(format!("view{i}.ron")), &calibration).unwrap();
        // the same camera as `camera_calibration` writes it, with the pose added
        let (k, t) = (calibration.intrinsics, calibration.t_world_camera);
        let (p, q) = (t.translation.vector, t.rotation.coords);
        let yaml = format!(
            "image_width: {}\nimage_height: {}\ncamera_name: view{i}\ncamera_matrix:\n  rows: 3\n  cols: 3\n  \
             data: [{}, 0, {}, 0, {}, {}, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  \
             cols: 5\n  data: [0, 0, 0, 0, 0]\nt_world_camera: [{}, {}, {}, {}, {}, {}, {}]\n",
            k.width, k.height, k.fx, k.cx, k.fy, k.cy, p.x, p.y, p.z, q.x, q.y, q.z, q.w
        );
        std::fs::write(dir.join(format!("view{i}.yaml")), yaml).unwrap();
    }
    truth
}

#[test]
fn perceive_finds_the_known_puck_writes_the_scene_and_keeps_the_block_as_unknown() {
    let dir = scratch("perceive");
    let truth = write_views(&dir);
    let (code, out, err) = run_in(
        &dir,
        &[
            "perceive",
            "--depth",
            "view0.png",
            "--camera",
            "view0.ron",
            "--depth",
            "view1.png",
            "--camera",
            "view1.yaml",
            "--known",
            "puck=models/objects/puck.obj",
            "-o",
            "scene.ron",
            "--picture",
            "scene.svg",
            "--clusters",
            "clusters",
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("puck at") && out.contains("unknown"), "{out}");
    let scene: SceneObjects = ron::from_str(&std::fs::read_to_string(dir.join("scene.ron")).unwrap()).unwrap();
    let puck = scene.objects.iter().find_map(|o| o.known.as_ref()).unwrap();
    assert!((puck.t_world_object.translation.vector - truth.translation.vector).norm() < 0.005, "{out}");
    assert!(puck.equivalent_turns_deg.len() > 12, "a puck's every turn fits: {:?}", puck.equivalent_turns_deg);
    assert_eq!(scene.objects.len(), 2, "{out}");
    assert!(dir.join("clusters/object_1.ply").exists());
    assert!(std::fs::read_to_string(dir.join("scene.svg")).unwrap().contains("puck"));
}

#[test]
fn perceive_refuses_bad_views_and_says_which_mesh_fits_nothing() {
    let dir = scratch("perceive-bad");
    write_views(&dir);
    let base = ["perceive", "--depth", "view0.png", "--camera", "view0.ron"];
    let run = |extra: &[&str]| run_in(&dir, &[&base[..], extra].concat());
    // a mesh that fits nothing in the view: exit 1, the scene is still written
    let (code, _, err) = run(&["--known", "duck=models/objects/duck.obj", "-o", "scene.ron"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("duck") && err.contains("fit no object"), "{err}");
    assert!(dir.join("scene.ron").exists());
    // intrinsics for another image size: exit 2, naming the file
    let mut camera = tristar_percept::camera::read_camera(dir.join("view0.ron")).unwrap();
    camera.intrinsics.width += 1;
    write_camera(dir.join("wrong.ron"), &camera).unwrap();
    let (code, _, err) = run_in(&dir, &["perceive", "--depth", "view0.png", "--camera", "wrong.ron"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("view0.png") && err.contains("intrinsics"), "{err}");
    // an empty view
    write_depth_png(dir.join("empty.png"), &DepthImage::new(320, 288, vec![0.0; 320 * 288]).unwrap(), MILLIMETRES)
        .unwrap();
    let (code, _, err) = run_in(&dir, &["perceive", "--depth", "empty.png", "--camera", "view0.ron"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("empty.png") && err.contains("no pixel"), "{err}");
    // a camera file that is not one, and mismatched counts
    std::fs::write(dir.join("bad.yaml"), "width: 320\nheight: 288\nk: [1, 2]\n").unwrap();
    let (code, _, err) = run_in(&dir, &["perceive", "--depth", "view0.png", "--camera", "bad.yaml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.yaml") && err.contains("9 numbers"), "{err}");
    let (code, _, err) = run(&["--depth", "view1.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--camera"), "{err}");
}
