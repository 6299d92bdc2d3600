//! Probe: screw-driving perception errors and outcomes at a depth noise (not part of the suite).
use nalgebra::Vector3;
use tristar_sim::Task;
use tristar_sim::scenario::{Arm, Method, ScenarioParams, TaskRun, TaskSetup, run_trial, trials};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(10);
    let noise: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.002);
    let arm = Arm::shipped("ur5e")?;
    let setup = TaskSetup::learn(Task::ScrewDriving)?;
    let run = TaskRun::source(&setup);
    for m in &setup.skill.template.functional {
        println!(
            "functional: pitch {:?} mm/turn, theta {:.1} deg, omega {:?}",
            m.axis.pitch().map(|p| p * std::f64::consts::TAU * 1e3),
            m.theta.to_degrees(),
            m.axis.omega()
        );
    }
    let params = ScenarioParams { trials: n, perception_noise: noise, ..ScenarioParams::default() };
    let t0 = std::time::Instant::now();
    let ts = trials(&run, &params);
    println!("perception of {n} trials: {:.2} s", t0.elapsed().as_secs_f64());
    for t in ts.iter().take(3) {
        raw_residuals(&run.manipulandum, &t.t_world_man_start, noise);
    }
    for (i, t) in ts.iter().enumerate() {
        let p = t.config.t_world_man_start;
        let d = p.translation.vector - t.t_world_man_start.translation.vector;
        let x_est = p.rotation * Vector3::x();
        let x_true = t.t_world_man_start.rotation * Vector3::x();
        let yaw = (x_true.x * x_est.y - x_true.y * x_est.x).atan2(x_true.dot(&x_est)).to_degrees();
        let tilt = (p.rotation * Vector3::z()).angle(&Vector3::z()).to_degrees();
        let rel = p.inverse() * t.config.t_world_man_goal;
        let truth_rel = t.t_world_man_start.inverse() * t.config.t_world_man_goal;
        let ang = |q: &nalgebra::UnitQuaternion<f64>| {
            let x = q * Vector3::x();
            x.y.atan2(x.x).to_degrees()
        };
        println!(
            "   rel: depth {:.3} mm (truth {:.3}) angle {:.1} (truth {:.1}) target {:?}",
            1e3 * rel.translation.z,
            1e3 * truth_rel.translation.z,
            ang(&rel.rotation),
            ang(&truth_rel.rotation),
            t.target
        );
        for sym in [None, Some(2)] {
            let mut c = t.config.clone();
            c.symmetry = sym;
            let apply = tristar_skill::ApplyParams { range_step: params.range_step, ..Default::default() };
            let cands = setup.skill.apply(&c, &apply)?;
            let f = cands[0].trajectory.component(tristar_skill::Component::Functional);
            let mut turn = 0.0;
            for w in f.windows(2) {
                let q = w[0].t_world_tool.rotation.inverse() * w[1].t_world_tool.rotation;
                turn += q.scaled_axis().z.signum() * q.angle();
            }
            println!(
                "   sym {sym:?}: functional {} waypoints, turn {:.1} deg, segments {}",
                f.len(),
                turn.to_degrees(),
                setup.skill.template.functional.len()
            );
        }
        let r = run_trial(&run, &arm, t, i, Method::TriStar, &params).result;
        println!(
            "{i}: dxy {:.2} mm dz {:.2} mm yaw {:.1} deg tilt {:.1} | failed {:?} | aborted {:?} | {:?}",
            1e3 * (d.x * d.x + d.y * d.y).sqrt(),
            1e3 * d.z,
            yaw,
            tilt,
            t.perception_failed,
            r.aborted.as_deref(),
            r.outcome.map(|o| (
                o.success,
                o.metrics.get("roll_error_deg").copied(),
                o.metrics.get("depth_error_mm").copied()
            ))
        );
    }
    Ok(())
}

#[allow(dead_code)]
pub fn raw_residuals(man: &tristar_sim::world::SceneObject, truth: &nalgebra::Isometry3<f64>, sigma: f64) {
    use tristar_sim::sensor::*;
    let mut scene = Scene::with_table();
    scene.add(std::sync::Arc::new(man.clone()), *truth);
    let rig = SensorRig::two_sided(CameraIntrinsics::azure_kinect_nfov(1)).unwrap();
    let inv = truth.inverse();
    for (i, cam) in rig.cameras.iter().enumerate() {
        let c = nalgebra::Point3::from(truth.translation.vector);
        let f = cam.capture_region(&scene, &DepthNoise::gaussian(sigma), 7 + i as u64, &c, 0.05).unwrap();
        let eye = nalgebra::Point3::from(cam.t_world_camera.translation.vector);
        let bgscene = scene.without(0);
        let bg = cam
            .capture_region(&bgscene, &DepthNoise::gaussian(sigma), 99 + i as u64, &c, 0.05)
            .unwrap()
            .cloud_world()
            .unwrap();
        let params = tristar_sim::perception::PerceptionConfig::default().scene;
        let fgc = f.cloud_world().unwrap();
        let stage = std::env::var("STAGE").unwrap_or_default();
        let cloud = match stage.as_str() {
            "seg" => tristar_percept::scene::segment_object(&fgc, Some(&bg), &params).unwrap(),
            "bg" => tristar_percept::scene::subtract_background(&fgc, &bg, 0.008).unwrap(),
            _ => fgc,
        };
        let mut up = vec![];
        for p in cloud.points() {
            let d = (p - eye).normalize();
            let r = (p - eye).norm();
            if let Some(h) = man.mesh.cast_ray(&(inv * eye), &(inv.rotation * d), 5.0) {
                if h.normal.z.abs() > 0.9 {
                    up.push(r - h.distance);
                }
            }
        }
        println!("raw sensor {i}: up {} mean {:.3} mm", up.len(), 1e3 * up.iter().sum::<f64>() / up.len() as f64);
    }
}
