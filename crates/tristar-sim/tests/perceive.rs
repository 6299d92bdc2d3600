//! The real-sensor path on views the simulation wrote: two calibrated depth cameras with 2 mm of noise, each view
//! written as a 16-bit millimetre PNG and a camera RON, read back, back-projected, and the objects found on the
//! table with every Star 1 manipulandum known ([`tristar_percept::scene::find_objects`], what `tristar perceive`
//! runs). Each object must be recognised among the seven and its pose recovered within 5 mm and 5° modulo what its
//! shape leaves unobservable.

use std::path::PathBuf;
use std::sync::Arc;

use tristar_percept::camera::{read_camera, write_camera};
use tristar_percept::depth::{MILLIMETRES, read_depth, write_depth_png};
use tristar_percept::scene::{KnownObject, ObjectsParams, Symmetry, View, find_objects};
use tristar_sim::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, Scene, SensorRig, resting_pose};
use tristar_sim::world::SceneObject;

const STAR1: [(&str, Symmetry); 7] = [
    ("gavel_target", Symmetry::Cyclic(4)),
    ("large_bowl", Symmetry::Revolution),
    ("puck", Symmetry::Revolution),
    ("duck", Symmetry::None),
    ("square_putty", Symmetry::Cyclic(4)),
    ("writing_board", Symmetry::Cyclic(2)),
    // the 1.5 mm slot is about one pixel wide: only the screw's axis is observable
    ("slotted_screw", Symmetry::Revolution),
];

fn shipped(name: &str) -> Arc<SceneObject> {
    Arc::new(tristar_sim::Shipped::source_tree().unwrap().object(name).unwrap())
}

/// Views of `scene` by the two-sided rig's cameras, written as files and read back as a robot reads them.
fn views_from_files(scene: &Scene, dir: &std::path::Path, seed: u64) -> Vec<View> {
    let rig = SensorRig::default();
    rig.cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let cam = DepthCamera { intrinsics: CameraIntrinsics::azure_kinect_nfov(2), ..c.clone() };
            let frame = cam.capture(scene, &DepthNoise::gaussian(0.002), seed + i as u64).unwrap();
            let (png, ron) = (dir.join(format!("view{i}.png")), dir.join(format!("view{i}.ron")));
            write_depth_png(&png, &cam.depth_image(&frame).unwrap(), MILLIMETRES).unwrap();
            write_camera(&ron, &cam.calibration()).unwrap();
            let image = read_depth(&png, MILLIMETRES).unwrap();
            let grid = image.back_project(&read_camera(&ron).unwrap(), 0.1, 5.0).unwrap();
            View { cloud: grid.to_cloud().unwrap(), background: None }
        })
        .collect()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tristar-perceive-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_star1_manipulandum_is_found_among_the_seven_and_posed_within_5_mm_and_5_degrees() {
    let known: Vec<KnownObject> =
        STAR1.iter().map(|(n, _)| KnownObject { name: n.to_string(), mesh: shipped(n).mesh.clone() }).collect();
    let dir = temp("star1");
    let mut report = Vec::new();
    for (k, (name, symmetry)) in STAR1.iter().enumerate() {
        let obj = shipped(name);
        let mut scene = Scene::with_table();
        let yaw = 0.4 + 0.9 * k as f64;
        let truth = resting_pose(&obj.mesh, 0.03 - 0.01 * k as f64, -0.02 + 0.008 * k as f64, yaw);
        scene.add(obj, truth);
        let views = views_from_files(&scene, &dir, 500 + 10 * k as u64);
        let found = find_objects(&views, &known, &ObjectsParams::default()).unwrap();
        let line = |s: String| {
            println!("{s}");
            s
        };
        let object = found.objects.iter().find(|o| o.known.is_some()).unwrap_or_else(|| {
            panic!(
                "{name}: no known object found; clusters {:?}",
                found.objects.iter().map(|o| o.points).collect::<Vec<_>>()
            )
        });
        let pose = object.known.as_ref().unwrap();
        let dt = (pose.t_world_object.translation.vector - truth.translation.vector).norm();
        let dr = symmetry.rotation_error(&pose.t_world_object.rotation, &truth.rotation).to_degrees();
        report.push(line(format!(
            "{name:>14}: found as {}, {:.2} mm, {:.2} deg mod symmetry, fitness {:.3}, {} points {:?}, turns {:?}",
            pose.name,
            dt * 1e3,
            dr,
            pose.fitness,
            object.points,
            object.points_per_view,
            pose.equivalent_turns_deg
        )));
        assert_eq!(pose.name, *name, "{}", report.last().unwrap());
        assert!(dt < 0.005 && dr < 5.0, "{}", report.last().unwrap());
        let (tilt, height) = found.table_frame_error();
        assert!(tilt < 0.2f64.to_radians() && height.abs() < 0.001, "the table is the world's z = 0: {tilt} {height}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unknown_object_is_kept_as_a_cluster_and_a_mesh_that_fits_nothing_is_reported() {
    let (duck, mug) = (shipped("duck"), shipped("mug"));
    let mut scene = Scene::with_table();
    let truth = resting_pose(&duck.mesh, -0.06, 0.04, 1.3);
    scene.add(duck.clone(), truth);
    scene.add(mug, resting_pose(&shipped("mug").mesh, 0.08, -0.05, 0.2));
    let dir = temp("two");
    let views = views_from_files(&scene, &dir, 77);
    let known = vec![
        KnownObject { name: "duck".into(), mesh: duck.mesh.clone() },
        KnownObject { name: "gavel_target".into(), mesh: shipped("gavel_target").mesh.clone() },
    ];
    let found = find_objects(&views, &known, &ObjectsParams::default()).unwrap();
    assert_eq!(found.objects.len(), 2, "{:?}", found.objects.iter().map(|o| o.points).collect::<Vec<_>>());
    let named: Vec<Option<&str>> = found.objects.iter().map(|o| o.known.as_ref().map(|k| k.name.as_str())).collect();
    assert!(named.contains(&Some("duck")) && named.contains(&None), "{named:?}");
    assert_eq!(found.not_found, ["gavel_target"]);
    let duck_pose = found.objects.iter().find_map(|o| o.known.as_ref()).unwrap();
    assert!((duck_pose.t_world_object.translation.vector - truth.translation.vector).norm() < 0.005);
    let mug_cluster = found.objects.iter().find(|o| o.known.is_none()).unwrap();
    assert!((mug_cluster.centroid.x - 0.08).abs() < 0.03 && (mug_cluster.centroid.y + 0.05).abs() < 0.03);
    std::fs::remove_dir_all(&dir).ok();
}
