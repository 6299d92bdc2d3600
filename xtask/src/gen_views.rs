//! `cargo xtask gen-views`: regenerates `fixtures/views/`, the tutorial's depth views. The knocking block of
//! `fixtures/configs/knocking.ron` on the table with a puck beside it, seen by the two simulated cameras of the
//! default rig at the Azure Kinect's 2 x 2 binned resolution (320 x 288) with 2 mm of depth noise: each view a
//! 16-bit millimetre PNG (`<side>.png`) and its camera (`<side>.ron`), as a real camera's driver and calibration give
//! them.

use std::path::Path;
use std::sync::Arc;

use tristar_percept::camera::write_camera;
use tristar_percept::depth::{MILLIMETRES, write_depth_png};
use tristar_sim::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, Scene, SensorRig, resting_pose};

/// The views' noise seed.
const SEED: u64 = 2021;

pub fn run(root: &Path) -> anyhow::Result<()> {
    let shipped = tristar_sim::Shipped::source_tree().ok_or_else(|| anyhow::anyhow!("no models folder"))?;
    let config_path = root.join("fixtures/configs/knocking.ron");
    let config = tristar_skill::TaskConfig::from_ron(&std::fs::read_to_string(&config_path)?)?;
    let mut scene = Scene::with_table();
    scene.add(Arc::new(shipped.object("gavel_target")?), config.t_world_man_start);
    let puck = Arc::new(shipped.object("puck")?);
    let at = resting_pose(&puck.mesh, -0.09, 0.1, 0.0);
    scene.add(puck, at);
    let out = root.join("fixtures/views");
    std::fs::create_dir_all(&out)?;
    for (i, (side, camera)) in ["left", "right"].iter().zip(&SensorRig::default().cameras).enumerate() {
        let cam = DepthCamera { intrinsics: CameraIntrinsics::azure_kinect_nfov(2), ..camera.clone() };
        let frame = cam.capture(&scene, &DepthNoise::gaussian(0.002), SEED + i as u64)?;
        write_depth_png(out.join(format!("{side}.png")), &cam.depth_image(&frame)?, MILLIMETRES)?;
        write_camera(out.join(format!("{side}.ron")), &cam.calibration())?;
        println!("wrote fixtures/views/{side}.png and {side}.ron ({} points)", frame.len());
    }
    Ok(())
}
