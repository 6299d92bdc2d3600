//! Multi-start pose estimation of a shipped mesh from two synthetic depth views (no simulator): each view's points
//! are where the rays of a pinhole sensor first meet the mesh at a known pose, with seeded range noise.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_percept::scene::{
    ObjectView, PoseEstimationConfig, PoseEstimationError, SceneParams, SensorRay, estimate_pose_multi_start,
};
use tristar_percept::{PointCloud, TriangleMesh};

fn duck() -> TriangleMesh {
    tristar_percept::io::read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/objects/duck.obj")).unwrap()
}

/// The points a sensor at `eye`, looking at `target`, measures of `mesh` at `t_world_object`: a square grid of
/// rays `fov` wide, `n` x `n`, with Gaussian range noise `sigma` (Box-Muller, seeded).
fn view(
    mesh: &TriangleMesh,
    t_world_object: &Isometry3<f64>,
    eye: Point3<f64>,
    target: Point3<f64>,
    sigma: f64,
    seed: u64,
) -> ObjectView {
    let (n, fov) = (120, 0.3);
    let forward = (target - eye).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let up = right.cross(&forward);
    let t_object_world = t_world_object.inverse();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (u, v) = (fov * (i as f64 / (n - 1) as f64 - 0.5), fov * (j as f64 / (n - 1) as f64 - 0.5));
            let d = (forward + right * u + up * v).normalize();
            let (u1, u2): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random_range(0.0..1.0));
            let noise = sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            if let Some((_, t)) = mesh.first_hit(&(t_object_world * eye), &(t_object_world.rotation * d), 2.0) {
                points.push(eye + d * (t + noise));
            }
        }
    }
    let cloud = PointCloud::new(points).unwrap();
    let rays = cloud.points().iter().filter_map(|p| SensorRay::towards(&eye, p)).collect();
    ObjectView { cloud, rays }
}

fn config() -> PoseEstimationConfig {
    PoseEstimationConfig {
        scene: SceneParams { fitness_distance: 0.004, model_points: 4000, seed: 11, ..SceneParams::default() },
        range_sigma: 0.001,
        ..PoseEstimationConfig::default()
    }
}

#[test]
fn a_resting_duck_seen_by_two_sensors_is_found_within_5_mm_and_5_degrees() {
    let mesh = duck();
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.8);
    let lowest = mesh.vertices().iter().map(|v| (rot * v).z).fold(f64::INFINITY, f64::min);
    let truth = Isometry3::from_parts(Translation3::new(0.03, -0.02, -lowest), rot);
    let target = Point3::new(0.03, -0.02, 0.03);
    let views = [
        view(&mesh, &truth, Point3::new(0.6, 0.1, 0.5), target, 0.001, 1),
        view(&mesh, &truth, Point3::new(-0.5, -0.3, 0.5), target, 0.001, 2),
    ];
    assert!(views.iter().all(|v| v.cloud.len() > 200), "{:?}", views.iter().map(|v| v.cloud.len()).collect::<Vec<_>>());
    let e = estimate_pose_multi_start(&views, &mesh, &config()).unwrap();
    let dt = (e.pose.t_world_object.translation.vector - truth.translation.vector).norm();
    let dr = (e.pose.t_world_object.rotation.inverse() * truth.rotation).angle();
    assert!(dt < 0.005 && dr < 5f64.to_radians(), "{:.2} mm, {:.2} deg, {e:?}", dt * 1e3, dr.to_degrees());
    assert!(e.pose.fitness > 0.9 && e.views.iter().all(|v| v.estimate.is_some()), "{e:?}");
    // the same inputs give the same estimate
    assert_eq!(estimate_pose_multi_start(&views, &mesh, &config()).unwrap(), e);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mesh = duck();
    // no views, or views with too few points: not seen
    assert!(matches!(
        estimate_pose_multi_start(&[], &mesh, &config()),
        Err(PoseEstimationError::NotSeen { needed: 20, .. })
    ));
    let few = ObjectView { cloud: PointCloud::new(vec![Point3::new(0.0, 0.0, 0.01); 5]).unwrap(), rays: Vec::new() };
    assert!(matches!(
        estimate_pose_multi_start(&[few.clone(), ObjectView::default()], &mesh, &config()),
        Err(PoseEstimationError::NotSeen { ref points_per_view, .. }) if points_per_view == &[5, 0]
    ));
    // a mesh with no faces, and out-of-range parameters
    let empty = TriangleMesh::new(vec![Point3::origin()], Vec::new());
    if let Ok(empty) = empty {
        assert!(estimate_pose_multi_start(std::slice::from_ref(&few), &empty, &config()).is_err());
    }
    let bad = PoseEstimationConfig { voxel_sizes: vec![f64::NAN], ..config() };
    assert!(matches!(
        estimate_pose_multi_start(std::slice::from_ref(&few), &mesh, &bad),
        Err(PoseEstimationError::Percept(_))
    ));
    let none = PoseEstimationConfig { voxel_sizes: Vec::new(), upright_starts: 0, ..config() };
    assert!(estimate_pose_multi_start(&[few], &mesh, &none).is_err());
    // a degenerate cloud (every point the same) with enough points: an error or a pose, never a panic
    let same = ObjectView { cloud: PointCloud::new(vec![Point3::new(0.0, 0.0, 0.01); 50]).unwrap(), rays: Vec::new() };
    let _ = estimate_pose_multi_start(&[same], &mesh, &config());
}
