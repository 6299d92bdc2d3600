//! The simulated depth sensors and the perception pipeline: clouds where the scene is, determinism, perfect mode,
//! and pose estimation of shipped objects through two noisy sensors.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};
use tristar_percept::scene::{Fusion, PoseEstimationConfig, Symmetry};
use tristar_sim::perception::{PerceptionConfig, PerceptionError, PerceptionMode, estimate_pose, estimate_pose_with};
use tristar_sim::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, Scene, SensorRig, resting_pose};
use tristar_sim::world::SceneObject;

fn shipped(name: &str) -> Arc<SceneObject> {
    Arc::new(tristar_sim::Shipped::source_tree().unwrap().object(name).unwrap())
}

/// The gavel target is a 100 x 100 x 40 mm box centred on its frame.
fn box_scene(yaw: f64) -> (Scene, Isometry3<f64>) {
    let block = shipped("gavel_target");
    let mut scene = Scene::with_table();
    let t = resting_pose(&block.mesh, 0.03, -0.02, yaw);
    scene.add(block, t);
    (scene, t)
}

fn box_mesh() -> tristar_percept::TriangleMesh {
    shipped("gavel_target").mesh.clone()
}

#[test]
fn cloud_of_a_box_lies_on_the_box_or_the_table() {
    let (scene, t_world_box) = box_scene(0.4);
    let h = Vector3::new(0.05, 0.05, 0.02);
    let mesh = box_mesh();
    let rig = SensorRig::default();
    for (sigma, tol) in [(0.0, 1e-6), (0.002, 0.008)] {
        for (i, cam) in rig.cameras.iter().enumerate() {
            let frame = cam.capture(&scene, &DepthNoise::gaussian(sigma), 7 + i as u64).unwrap();
            let cloud = frame.cloud_world().unwrap();
            // the image also looks past the table's far edge, and at table nearer than the 0.5 m minimum range
            assert!(cloud.len() > 15_000 && cloud.len() <= 213 * 192, "{} points", cloud.len());
            let (mut on_box, mut on_top) = (0, 0);
            for p in cloud.points() {
                let pb = t_world_box.inverse() * p;
                // the block's edges are bevelled: distances to its mesh, and to its box for the top face
                let d_box = mesh.closest_point(&pb).distance;
                if d_box <= tol {
                    on_box += 1;
                    if (pb.z - h.z).abs() <= tol + 2e-4 && pb.x.abs() < h.x - 0.005 && pb.y.abs() < h.y - 0.005 {
                        on_top += 1;
                    }
                } else {
                    // everything else is on the table top, outside the box's footprint
                    assert!(p.z.abs() <= tol, "sigma {sigma}: point {p} is neither on the box ({d_box}) nor the table");
                    // (the block's 4 mm bevels let rays reach the table just inside its footprint)
                    let m = 0.0045 + tol;
                    assert!(pb.x.abs() > h.x - m || pb.y.abs() > h.y - m, "a table point under the box: {p}");
                }
            }
            // the top face (100 x 100 mm at ~0.6 m, ~5 mm pixels) and the visible sides are seen
            assert!(on_top > 120 && on_box > on_top + 50, "sigma {sigma}: {on_box} box points, {on_top} on top");
        }
    }
}

#[test]
fn noise_is_along_the_ray_with_the_stated_sigma_and_dropout() {
    let scene = Scene::with_table();
    let cam = &SensorRig::default().cameras[0];
    let exact = cam.capture(&scene, &DepthNoise::NONE, 1).unwrap();
    let noisy = cam.capture(&scene, &DepthNoise::gaussian(0.002), 1).unwrap();
    let exact_at: std::collections::HashMap<[u32; 2], Point3<f64>> =
        exact.pixels.iter().copied().zip(exact.points_camera.iter().copied()).collect();
    // noise may push a range past the 0.5 m minimum: a few pixels differ, no more
    assert!(noisy.len().abs_diff(exact.len()) < exact.len() / 100);
    let errs: Vec<f64> = noisy
        .pixels
        .iter()
        .zip(&noisy.points_camera)
        .filter_map(|(px, b)| exact_at.get(px).map(|a| (a, b)))
        .map(|(a, b)| {
            // same direction, different range
            assert!(a.coords.normalize().dot(&b.coords.normalize()) > 1.0 - 1e-12);
            b.coords.norm() - a.coords.norm()
        })
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 1e-4 && (sd - 0.002).abs() < 1e-4, "mean {mean} sd {sd}");
    let dropped = cam.capture(&scene, &DepthNoise { sigma: 0.0, dropout: 0.3 }, 1).unwrap();
    let kept = dropped.len() as f64 / exact.len() as f64;
    assert!((kept - 0.7).abs() < 0.02, "kept {kept}");
}

#[test]
fn same_seed_same_cloud_other_seed_other_noise() {
    let (scene, _) = box_scene(0.0);
    let cam = &SensorRig::default().cameras[1];
    let noise = DepthNoise { sigma: 0.002, dropout: 0.05 };
    let a = cam.capture(&scene, &noise, 42).unwrap();
    let b = cam.capture(&scene, &noise, 42).unwrap();
    let c = cam.capture(&scene, &noise, 43).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.cloud_world().unwrap(), b.cloud_world().unwrap());
    assert_ne!(a.points_camera, c.points_camera);
    // the same on one thread
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let one = pool.install(|| cam.capture(&scene, &noise, 42)).unwrap();
    assert_eq!(one, a);
}

#[test]
fn camera_looks_at_its_target_with_image_up_toward_world_up() {
    let k = CameraIntrinsics { width: 41, height: 31, ..CameraIntrinsics::default() };
    let eye = Point3::new(0.1, 0.45, 0.4);
    let target = Point3::new(0.0, 0.0, 0.0);
    let cam = DepthCamera::look_at("c", eye, target, k).unwrap();
    // the centre pixel's ray points at the target
    let d = cam.t_world_camera.rotation * k.ray(20, 15);
    assert!(d.dot(&(target - eye).normalize()) > 1.0 - 1e-12);
    // the top row looks higher than the bottom row (y down in the image)
    assert!((cam.t_world_camera.rotation * k.ray(20, 0)).z > (cam.t_world_camera.rotation * k.ray(20, 30)).z);
    // on an empty table the centre pixel measures the table at the target
    let frame = cam.capture(&Scene::with_table(), &DepthNoise::NONE, 0).unwrap();
    let i = frame.pixels.iter().position(|p| *p == [20, 15]).unwrap();
    let p = frame.t_world_camera * frame.points_camera[i];
    assert!((p - target).norm() < 1e-9, "{p}");
    // a vertical view and a zero view are refused
    assert!(DepthCamera::look_at("c", Point3::new(0.0, 0.0, 1.0), target, k).is_err());
    assert!(DepthCamera::look_at("c", target, target, k).is_err());
    assert!(cam.capture(&Scene::with_table(), &DepthNoise::gaussian(-1.0), 0).is_err());
}

#[test]
fn perfect_perception_is_exact_and_bad_indices_are_errors() {
    let (scene, t) = box_scene(0.3);
    let e = estimate_pose(&scene, 0, PerceptionMode::Perfect, 0).unwrap();
    assert_eq!(e.t_world_object, t);
    assert_eq!(e.fusion, None);
    assert_eq!(e.error.unwrap().translation, 0.0);
    assert!(matches!(
        estimate_pose(&scene, 3, PerceptionMode::Perfect, 0),
        Err(PerceptionError::UnknownObject { index: 3, count: 1 })
    ));
}

#[test]
fn an_object_outside_the_workspace_is_not_seen() {
    let puck = shipped("puck");
    let mut scene = Scene::with_table();
    let t = resting_pose(&puck.mesh, 0.0, 0.55, 0.0); // on the table, outside the workspace crop
    scene.add(puck, t);
    let config = PerceptionConfig::with_intrinsics(CameraIntrinsics::azure_kinect_nfov(8)).unwrap();
    let r = estimate_pose_with(&scene, 0, PerceptionMode::sensors(0.002), &config, 1);
    assert!(matches!(r, Err(PerceptionError::NotSeen { .. })), "{r:?}");
}

/// One case of the pose-estimation test: an object, where it rests, and what of its pose is observable.
struct Case {
    name: &'static str,
    at: (f64, f64, f64),
    symmetry: Symmetry,
    /// Decimation of the Kinect's 640 x 576 pixels (the default is 3).
    decimation: u32,
    /// The stated bound on the rotation error modulo the symmetry, degrees (translation: 5 mm for all).
    max_deg: f64,
}

#[test]
fn poses_of_shipped_objects_through_two_noisy_sensors() {
    let cases = [
        // the duck is small (69 x 44 x 51 mm, ~100 points per sensor at the default resolution) and nearly
        // round: its orientation is the weakest estimate; 2 x 2 binning (320 x 288) brings it to ~2°
        Case { name: "duck", at: (0.02, -0.03, 0.7), symmetry: Symmetry::None, decimation: 3, max_deg: 8.0 },
        Case { name: "duck", at: (-0.05, 0.04, -2.1), symmetry: Symmetry::None, decimation: 3, max_deg: 8.0 },
        Case { name: "duck", at: (0.02, -0.03, 0.7), symmetry: Symmetry::None, decimation: 2, max_deg: 4.0 },
        Case { name: "gavel_target", at: (0.0, 0.0, 0.3), symmetry: Symmetry::Cyclic(4), decimation: 3, max_deg: 5.0 },
        Case {
            name: "gavel_target",
            at: (0.06, -0.05, -0.6),
            symmetry: Symmetry::Cyclic(4),
            decimation: 3,
            max_deg: 5.0,
        },
        Case { name: "puck", at: (0.05, 0.05, 0.0), symmetry: Symmetry::Revolution, decimation: 3, max_deg: 5.0 },
        Case { name: "large_bowl", at: (0.0, 0.02, 1.0), symmetry: Symmetry::Revolution, decimation: 3, max_deg: 5.0 },
        // a 16 mm screw head is 4 pixels across at the default resolution, too few points to register: the
        // Kinect's 2 x 2 binned NFOV mode (320 x 288) sees it; its 1.5 mm slot is still below the pixel pitch, so
        // only the screw's axis is observable
        Case {
            name: "slotted_screw",
            at: (-0.03, -0.02, 0.5),
            symmetry: Symmetry::Revolution,
            decimation: 2,
            max_deg: 5.0,
        },
    ];
    let mut report = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let obj = shipped(c.name);
        let mut scene = Scene::with_table();
        let truth = resting_pose(&obj.mesh, c.at.0, c.at.1, c.at.2);
        scene.add(obj, truth);
        let config = PerceptionConfig::with_intrinsics(CameraIntrinsics::azure_kinect_nfov(c.decimation)).unwrap();
        let e = estimate_pose_with(&scene, 0, PerceptionMode::sensors(0.002), &config, 100 + k as u64).unwrap();
        let dt = e.error.unwrap().translation;
        let dr = c.symmetry.rotation_error(&e.t_world_object.rotation, &truth.rotation);
        report.push(format!(
            "{:>14} {:?}: {:.2} mm, {:.2} deg (mod symmetry), fitness {:.3}, rmse {:.2} mm, {:?}, points {:?}",
            c.name,
            c.at,
            dt * 1e3,
            dr.to_degrees(),
            e.fitness,
            e.inlier_rmse * 1e3,
            e.fusion,
            e.sensors.iter().map(|s| s.view.object_points).collect::<Vec<_>>()
        ));
        println!("{}", report.last().unwrap());
        assert!(dt < 0.005 && dr < c.max_deg.to_radians(), "{}", report.last().unwrap());
        assert!(e.fitness > 0.9, "{}", report.last().unwrap());
        assert!(e.sensors.len() == 2 && e.sensors.iter().all(|s| s.view.estimate.is_some()));
    }
}

#[test]
fn the_same_seed_gives_the_same_estimate() {
    let obj = shipped("duck");
    let mut scene = Scene::with_table();
    scene.add(obj.clone(), resting_pose(&obj.mesh, 0.0, 0.0, 0.2));
    let config = PerceptionConfig::with_intrinsics(CameraIntrinsics::azure_kinect_nfov(5)).unwrap();
    let mode = PerceptionMode::sensors(0.002);
    let a = estimate_pose_with(&scene, 0, mode, &config, 9).unwrap();
    let b = estimate_pose_with(&scene, 0, mode, &config, 9).unwrap();
    assert_eq!(a, b);
}

#[test]
fn a_sensor_that_misses_the_object_leaves_the_other_alone() {
    let obj = shipped("gavel_target");
    let mut scene = Scene::with_table();
    let truth = resting_pose(&obj.mesh, 0.0, 0.0, 0.5);
    scene.add(obj, truth);
    let mut config = PerceptionConfig::default();
    // the second camera looks at the far corner of the table, away from the block
    let k = config.rig.cameras[1].intrinsics;
    config.rig.cameras[1] =
        DepthCamera::look_at("away", Point3::new(0.3, -0.5, 0.4), Point3::new(0.4, -0.6, 0.0), k).unwrap();
    let e = estimate_pose_with(&scene, 0, PerceptionMode::sensors(0.002), &config, 5).unwrap();
    assert_eq!(e.fusion, Some(Fusion::Single(0)));
    assert!(!e.refined);
    assert_eq!(e.sensors[1].view.object_points, 0);
    assert!(e.sensors[1].view.estimate.is_none());
    let dr = Symmetry::Cyclic(4).rotation_error(&e.t_world_object.rotation, &truth.rotation);
    assert!(e.error.unwrap().translation < 0.005 && dr < 5f64.to_radians(), "{e:?}");
}

#[test]
fn rotation_errors_modulo_symmetry() {
    use nalgebra::UnitQuaternion;
    let truth = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
    let yaw = |a: f64| truth * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
    let tilt = truth * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05);
    let d = |a: f64| a.to_degrees();
    // a quarter turn about the object's own z: invisible for a square block, not for an asymmetric object
    assert!(d(Symmetry::Cyclic(4).rotation_error(&yaw(std::f64::consts::FRAC_PI_2), &truth)) < 1e-6);
    assert!((d(Symmetry::None.rotation_error(&yaw(std::f64::consts::FRAC_PI_2), &truth)) - 90.0).abs() < 1e-6);
    assert!((d(Symmetry::Cyclic(2).rotation_error(&yaw(std::f64::consts::FRAC_PI_2), &truth)) - 90.0).abs() < 1e-6);
    assert!(
        (d(Symmetry::Cyclic(4).rotation_error(&yaw(1.0), &truth)) - d(std::f64::consts::FRAC_PI_2 - 1.0)).abs() < 1e-6
    );
    // any turn about z is invisible for a solid of revolution; a tilt is not
    assert!(Symmetry::Revolution.rotation_error(&yaw(2.0), &truth) < 1e-9);
    assert!((Symmetry::Revolution.rotation_error(&tilt, &truth) - 0.05).abs() < 1e-9);
    assert_eq!(Symmetry::Sphere.rotation_error(&tilt, &truth), 0.0);
}

#[test]
fn global_registration_finds_objects_without_the_upright_prior() {
    // (a) the upright starts turned off: FPFH + RANSAC + ICP alone, on the resting duck and bowl (a block or a
    // puck would do as well, but upside down is then as good a fit: the upright starts are what rule it out);
    // (b) the duck lying on its side: the upright starts fit it poorly, so the global step runs by default
    let on_side = |mesh: &tristar_percept::TriangleMesh| {
        let r = nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.4);
        let lowest = mesh.vertices().iter().map(|v| (r * v).z).fold(f64::INFINITY, f64::min);
        Isometry3::from_parts(nalgebra::Translation3::new(0.02, 0.01, -lowest), r)
    };
    let default = PerceptionConfig::default();
    let global_only = PerceptionConfig {
        estimation: PoseEstimationConfig { upright_starts: 0, ..default.estimation.clone() },
        ..default.clone()
    };
    for (name, side, symmetry, config) in [
        ("duck", false, Symmetry::None, &global_only),
        ("large_bowl", false, Symmetry::Revolution, &global_only),
        ("duck", true, Symmetry::None, &default),
    ] {
        let obj = shipped(name);
        let truth = if side { on_side(&obj.mesh) } else { resting_pose(&obj.mesh, -0.02, 0.03, 1.1) };
        let mut scene = Scene::with_table();
        scene.add(obj, truth);
        let e = estimate_pose_with(&scene, 0, PerceptionMode::sensors(0.002), config, 21).unwrap();
        let dt = e.error.unwrap().translation;
        let dr = symmetry.rotation_error(&e.t_world_object.rotation, &truth.rotation);
        println!(
            "{name} side {side}: {:.2} mm {:.2} deg fitness {:.3} {:?}",
            dt * 1e3,
            dr.to_degrees(),
            e.fitness,
            e.fusion
        );
        assert!(dt < 0.005 && dr < 8f64.to_radians(), "{name}: {:.2} mm {:.2} deg", dt * 1e3, dr.to_degrees());
    }
}

#[test]
fn other_objects_are_background_and_dropout_is_tolerated() {
    // the puck between a block and a bowl; 20 % of the pixels give no depth
    let (block, puck, bowl) = (shipped("gavel_target"), shipped("puck"), shipped("large_bowl"));
    let mut scene = Scene::with_table();
    scene.add(block.clone(), resting_pose(&block.mesh, 0.12, 0.1, 0.3));
    let truth = resting_pose(&puck.mesh, 0.0, -0.02, 0.0);
    let i = scene.add(puck, truth);
    scene.add(bowl.clone(), resting_pose(&bowl.mesh, -0.15, -0.12, 0.0));
    assert_eq!(scene.index_of("puck"), Some(i));
    let mode = PerceptionMode::Sensors { noise_sigma: 0.002, dropout: 0.2 };
    let e = estimate_pose_with(&scene, i, mode, &PerceptionConfig::default(), 8).unwrap();
    let dt = e.error.unwrap().translation;
    let dr = Symmetry::Revolution.rotation_error(&e.t_world_object.rotation, &truth.rotation);
    assert!(dt < 0.005 && dr < 5f64.to_radians(), "{:.2} mm {:.2} deg", dt * 1e3, dr.to_degrees());
    // only puck points were segmented: a puck is 76 mm across, the other objects are not in the cloud
    assert!(e.sensors.iter().all(|s| s.view.object_points > 50 && s.view.object_points < 400), "{:?}", e.sensors);
    assert!(e.fitness > 0.9);
}

/// A slotted screw standing in its hole (its head 12 mm above the table, as the Star 1 trials place it): the close
/// look at native resolution and the upright refinement on its rays find the head within a fraction of a
/// millimetre and the slot's direction (modulo its half turn) within a few degrees at 2 mm of depth noise; the
/// first look alone sees too few points to register at all.
#[test]
fn the_screws_slot_is_found_at_2_mm_of_noise() {
    let screw = shipped("slotted_screw");
    let (_, hi) = screw.mesh.bounds();
    let no_close = PerceptionConfig { close_look: None, ..PerceptionConfig::default() };
    for (k, (x, y, yaw)) in [(0.03, -0.04, 0.7), (-0.05, 0.02, 2.4)].into_iter().enumerate() {
        let truth = Isometry3::from_parts(
            Vector3::new(x, y, 0.012 - hi.z).into(),
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        let mut scene = Scene::with_table();
        scene.add(screw.clone(), truth);
        let mode = PerceptionMode::sensors(0.002);
        assert!(matches!(
            estimate_pose_with(&scene, 0, mode, &no_close, 300 + k as u64),
            Err(PerceptionError::NotSeen { .. })
        ));
        let e = estimate_pose(&scene, 0, mode, 300 + k as u64).unwrap();
        let d = e.t_world_object.translation.vector - truth.translation.vector;
        let slot = Symmetry::Cyclic(2).rotation_error(&e.t_world_object.rotation, &truth.rotation);
        let msg = format!("{:?} mm, slot {:.1}°, {:?}", d * 1e3, slot.to_degrees(), e.sensors);
        assert!(d.xy().norm() < 0.001 && d.z.abs() < 0.0005, "{msg}");
        assert!(slot < 8f64.to_radians(), "{msg}");
        assert!(e.refined && e.sensors.iter().all(|s| s.view.object_points >= 40), "{msg}");
    }
}

/// The range model's cost is least at the true pose among nearby upright poses when the depths are exact.
#[test]
fn the_ray_cost_is_least_at_the_truth_on_exact_depths() {
    use tristar_percept::scene::{RayModel, SensorRay, ray_cost};
    let screw = shipped("slotted_screw");
    let truth = Isometry3::from_parts(
        Vector3::new(0.01, 0.02, 0.0).into(),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
    );
    let mut scene = Scene::with_table();
    scene.add(screw.clone(), truth);
    let cam = DepthCamera::look_at(
        "near",
        Point3::new(0.10, 0.45, 0.40),
        Point3::new(0.0, 0.0, 0.02),
        CameraIntrinsics::azure_kinect_nfov(1),
    )
    .unwrap();
    let c = Point3::from(truth.translation.vector);
    let frame = cam.capture_region(&scene, &DepthNoise::NONE, 1, &c, 0.04).unwrap();
    let eye = Point3::from(cam.t_world_camera.translation.vector);
    let rays: Vec<SensorRay> = frame
        .cloud_world()
        .unwrap()
        .points()
        .iter()
        .filter(|p| p.z > 0.001)
        .filter_map(|p| SensorRay::towards(&eye, p))
        .collect();
    assert!(rays.len() > 100, "{} rays", rays.len());
    let model = RayModel { truncation: 0.004, sigma: 0.0, cutoff: 0.008 };
    let at_truth = ray_cost(&screw.mesh, &rays, &truth, &model);
    assert!(at_truth < 1e-12, "{at_truth}");
    for off in [
        Isometry3::translation(0.0005, 0.0, 0.0),
        Isometry3::translation(0.0, 0.0, 0.0003),
        Isometry3::rotation(Vector3::z() * 10f64.to_radians()),
    ] {
        assert!(ray_cost(&screw.mesh, &rays, &(truth * off), &model) > at_truth + 1e-8);
    }
}

/// A simulated view written as a real camera's files (a 16-bit millimetre PNG or a float32 `.npy`, and the camera
/// RON) and read back by the real-sensor path gives the cloud the simulation measured: within the millimetre
/// quantisation from the PNG, within float32 rounding from the `.npy`, pixel for pixel.
#[test]
fn a_simulated_view_read_back_from_its_files_is_the_same_cloud() {
    use tristar_percept::{camera, depth};
    let (scene, _) = box_scene(0.4);
    let rig = SensorRig::default();
    let cam = &rig.cameras[0];
    let frame = cam.capture(&scene, &DepthNoise::gaussian(0.002), 7).unwrap();
    let image = cam.depth_image(&frame).unwrap();
    let dir = std::env::temp_dir().join(format!("tristar-sim-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    camera::write_camera(dir.join("camera.ron"), &cam.calibration()).unwrap();
    depth::write_depth_png(dir.join("depth.png"), &image, depth::MILLIMETRES).unwrap();
    depth::write_depth_npy(dir.join("depth.npy"), &image).unwrap();
    let camera = camera::read_camera(dir.join("camera.ron")).unwrap();
    let truth = frame.cloud_world().unwrap();
    let k = cam.intrinsics;
    for (file, tolerance) in [("depth.png", 0.0005), ("depth.npy", 1e-6)] {
        let read = depth::read_depth(dir.join(file), depth::MILLIMETRES).unwrap();
        let grid = read.back_project(&camera, 0.0, k.max_range).unwrap();
        assert_eq!(grid.valid_count(), frame.len(), "{file}: every measured pixel and no other");
        for ([u, v], p) in frame.pixels.iter().zip(truth.points()) {
            let q = grid.get(*u, *v).unwrap();
            // a depth error dz moves the point by dz / cos(angle off the axis): at most 1.4 dz inside this view
            assert!((q - p).norm() <= 1.4 * tolerance + 1e-9, "{file}: pixel ({u}, {v}) off by {}", (q - p).norm());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
