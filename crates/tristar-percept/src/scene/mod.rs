//! Scene processing for object pose estimation (paper 2.1.3): workspace crop, RANSAC table-plane removal,
//! background subtraction, outlier removal, then mesh-to-cloud registration; and the two-sensor rule. The
//! multi-start estimate from one or more sensors' segmented clouds is in [`estimate`]
//! ([`estimate_pose_multi_start`]), the sensors' ray model and the upright refinement on it in [`rays`].
//!
//! **Two sensors.** Each sensor's segmented cloud is registered to the model on its own, giving a pose and a
//! fitness (the share of that sensor's object points that have a model point within `fitness_distance`, i.e.
//! inlier correspondences over observed points, as the paper states). [`fuse_two_sensors`] then takes the pose of
//! the sensor with the higher fitness, unless the two fitness values are within `relative_tolerance` (5 % by
//! default) of the larger one, in which case the two poses are averaged (mean translation, rotation halfway on the
//! geodesic, i.e. slerp at 0.5). Averaging is refused (the better pose is taken) when the poses disagree by more
//! than `max_average_angle` / `max_average_distance`, since averaging two different minima gives a pose that is
//! neither.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::bbox::Aabb;
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result, check_positive};
use crate::filter::{crop_box, remove_statistical_outliers};
use crate::kdtree::KdTree;
use crate::mesh::TriangleMesh;
use crate::normals::{NormalOrientation, smallest_eigenvector, with_estimated_normals};
use crate::registration::global::{GlobalParams, register_global};
use crate::registration::{IcpParams, RegistrationResult, evaluate_registration, icp_point_to_plane};
use crate::sampling::sample_uniform;

pub mod estimate;
pub mod objects;
pub mod rays;

pub use estimate::{
    Fusion, MultiViewEstimate, ObjectView, PoseEstimationConfig, PoseEstimationError, Symmetry, ViewEstimate,
    equivalent_turns, estimate_pose_multi_start,
};
pub use objects::{KnownObject, KnownPose, ObjectsParams, SceneObjects, SeenObject, TablePlane, View, find_objects};
pub use rays::{RayModel, SensorRay, ray_cost, refine_upright};

/// A plane `normal · p + offset = 0` (unit normal).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset, m.
    pub offset: f64,
    /// Indices of the inlier points, ascending.
    pub inliers: Vec<usize>,
}

impl Plane {
    /// Signed distance of `p` to the plane, m.
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.offset
    }
}

/// The dominant plane by RANSAC (3-point hypotheses, `iterations` of them, seeded), refitted by least squares on
/// its inliers (points within `distance_threshold`).
pub fn segment_plane(cloud: &PointCloud, distance_threshold: f64, iterations: usize, seed: u64) -> Result<Plane> {
    check_positive("distance_threshold", distance_threshold)?;
    if cloud.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "plane segmentation", needed: 3, got: cloud.len() });
    }
    let pts = cloud.points();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hyps: Vec<[usize; 3]> = (0..iterations.max(1))
        .map(|_| [rng.random_range(0..pts.len()), rng.random_range(0..pts.len()), rng.random_range(0..pts.len())])
        .collect();
    let count =
        |n: &Vector3<f64>, d: f64| pts.iter().filter(|p| (n.dot(&p.coords) + d).abs() <= distance_threshold).count();
    let scored: Vec<(usize, usize, Vector3<f64>, f64)> = hyps
        .par_iter()
        .enumerate()
        .filter_map(|(k, h)| {
            let (a, b, c) = (pts[h[0]], pts[h[1]], pts[h[2]]);
            let n = (b - a).cross(&(c - a)).try_normalize(1e-12)?;
            let d = -n.dot(&a.coords);
            Some((count(&n, d), k, n, d))
        })
        .collect();
    let best = scored
        .iter()
        .max_by(|x, y| x.0.cmp(&y.0).then(y.1.cmp(&x.1)))
        .ok_or_else(|| PerceptError::NoSolution("plane RANSAC: every sample was degenerate".into()))?;
    let (mut n, mut d) = (best.2, best.3);
    // least-squares refit on the inliers
    let inl: Vec<usize> = (0..pts.len()).filter(|&i| (n.dot(&pts[i].coords) + d).abs() <= distance_threshold).collect();
    if inl.len() >= 3 {
        let mean = inl.iter().fold(Vector3::zeros(), |a, &i| a + pts[i].coords) / inl.len() as f64;
        let mut c = nalgebra::Matrix3::zeros();
        for &i in &inl {
            let v = pts[i].coords - mean;
            c += v * v.transpose();
        }
        let (m, _) = smallest_eigenvector(&c);
        let m = if m.dot(&n) < 0.0 { -m } else { m };
        n = m;
        d = -m.dot(&mean);
    }
    let inliers = (0..pts.len()).filter(|&i| (n.dot(&pts[i].coords) + d).abs() <= distance_threshold).collect();
    Ok(Plane { normal: n, offset: d, inliers })
}

/// Foreground points farther than `distance` from every background point.
pub fn subtract_background(foreground: &PointCloud, background: &PointCloud, distance: f64) -> Result<PointCloud> {
    check_positive("distance", distance)?;
    if background.is_empty() {
        return Ok(foreground.clone());
    }
    let tree = KdTree::new(background.points())?;
    let keep: Vec<bool> =
        foreground.points().par_iter().with_min_len(256).map(|p| tree.nearest_within(p, distance).is_none()).collect();
    foreground.filter_mask(&keep)
}

/// Parameters of object segmentation and pose estimation. Defaults follow the reference code (6.5).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneParams {
    /// The workspace box (world frame); points outside are dropped.
    pub workspace: Aabb,
    /// Table plane inlier distance, m (reference: 2 mm).
    pub plane_distance: f64,
    /// Plane RANSAC hypotheses (reference: 1000).
    pub plane_iterations: usize,
    /// Background subtraction distance, m (reference: 8 mm).
    pub background_distance: f64,
    /// Statistical outlier removal: neighbours and std ratio (`None` skips it).
    pub outliers: Option<(usize, f64)>,
    /// Voxel size of the global registration, m.
    pub voxel_size: f64,
    /// Distance at which fitness is measured, m.
    pub fitness_distance: f64,
    /// Model points sampled from the mesh.
    pub model_points: usize,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            workspace: Aabb { min: Point3::new(-1.0, -1.0, -0.1), max: Point3::new(1.0, 1.0, 1.0) },
            plane_distance: 0.002,
            plane_iterations: 1000,
            background_distance: 0.008,
            outliers: Some((10, 2.0)),
            voxel_size: 0.005,
            fitness_distance: 0.003,
            model_points: 5000,
            seed: 0,
        }
    }
}

/// The object's points: crop to the workspace, remove the table plane, subtract the background (when given), and
/// drop statistical outliers. Errors when nothing is left.
pub fn segment_object(scene: &PointCloud, background: Option<&PointCloud>, params: &SceneParams) -> Result<PointCloud> {
    let c = crop_box(scene, &params.workspace.min, &params.workspace.max)?;
    if c.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "workspace crop", needed: 3, got: c.len() });
    }
    let plane = segment_plane(&c, params.plane_distance, params.plane_iterations, params.seed)?;
    let mut keep = vec![true; c.len()];
    for &i in &plane.inliers {
        keep[i] = false;
    }
    let mut c = c.filter_mask(&keep)?;
    if let Some(bg) = background {
        c = subtract_background(&c, bg, params.background_distance)?;
    }
    if let Some((k, s)) = params.outliers
        && c.len() > k
    {
        c = remove_statistical_outliers(&c, k, s)?;
    }
    if c.is_empty() {
        return Err(PerceptError::Empty { what: "segmented object cloud" });
    }
    Ok(c)
}

/// A perceived object pose.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseEstimate {
    /// Pose of the object (mesh frame) in the frame of the observed cloud.
    pub t_world_object: Isometry3<f64>,
    /// Share of observed points with a model point within the fitness distance.
    pub fitness: f64,
    /// Their RMS distance, m.
    pub inlier_rmse: f64,
}

/// Registers the observed object points to the mesh: the observed cloud is the source, a seeded uniform sample of
/// the mesh the target, so fitness counts *observed* points that the model explains. Global registration (FPFH +
/// RANSAC) then point-to-plane ICP; `init` (a guess of `t_world_object`) skips the global step.
pub fn estimate_object_pose(
    observed: &PointCloud,
    mesh: &TriangleMesh,
    init: Option<&Isometry3<f64>>,
    params: &SceneParams,
) -> Result<PoseEstimate> {
    let model = sample_uniform(mesh, params.model_points, params.seed)?;
    let r: RegistrationResult = match init {
        Some(t_world_object) => {
            let icp = IcpParams { max_correspondence_distance: 4.0 * params.voxel_size, ..Default::default() };
            icp_point_to_plane(observed, &model, None, &t_world_object.inverse(), &icp)?
        }
        None => {
            let obs = with_estimated_normals(observed, 20, NormalOrientation::Unoriented)?;
            register_global(&obs, &model, &GlobalParams::for_voxel(params.voxel_size, params.seed))?
        }
    };
    let t_object_world = r.t_target_source;
    let tree = KdTree::new(model.points())?;
    let (fitness, inlier_rmse, _) = evaluate_registration(observed, &tree, &t_object_world, params.fitness_distance);
    Ok(PoseEstimate { t_world_object: t_object_world.inverse(), fitness, inlier_rmse })
}

/// How two sensors' estimates are combined (see the module docs for the rule).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FusionRule {
    /// Fitness values within this fraction of the larger are "close" (default 0.05).
    pub relative_tolerance: f64,
    /// Poses further apart than this angle are never averaged, rad (default 10°).
    pub max_average_angle: f64,
    /// Poses further apart than this distance are never averaged, m (default 2 cm).
    pub max_average_distance: f64,
}

impl Default for FusionRule {
    fn default() -> Self {
        Self { relative_tolerance: 0.05, max_average_angle: 10f64.to_radians(), max_average_distance: 0.02 }
    }
}

/// The two-sensor rule: the better fitness wins, or the average when both are close and the poses agree.
pub fn fuse_two_sensors(a: &PoseEstimate, b: &PoseEstimate, rule: &FusionRule) -> PoseEstimate {
    let best = if b.fitness > a.fitness { b } else { a };
    let hi = a.fitness.max(b.fitness);
    let close = (a.fitness - b.fitness).abs() <= rule.relative_tolerance * hi;
    let d = a.t_world_object.inverse() * b.t_world_object;
    let agree = d.rotation.angle() <= rule.max_average_angle
        && (a.t_world_object.translation.vector - b.t_world_object.translation.vector).norm()
            <= rule.max_average_distance;
    if !(close && agree) {
        return *best;
    }
    let rot = a.t_world_object.rotation.slerp(&b.t_world_object.rotation, 0.5);
    let tr = (a.t_world_object.translation.vector + b.t_world_object.translation.vector) / 2.0;
    PoseEstimate {
        t_world_object: Isometry3::from_parts(Translation3::from(tr), rot),
        fitness: (a.fitness + b.fitness) / 2.0,
        inlier_rmse: (a.inlier_rmse + b.inlier_rmse) / 2.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registration::pose_error;
    use crate::shapes::hammer_mesh;
    use nalgebra::UnitQuaternion;

    fn table(n: usize, seed: u64) -> Vec<Point3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| Point3::new(rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4), 0.0)).collect()
    }

    #[test]
    fn plane_is_found_and_removed() {
        let mut pts = table(3000, 1);
        pts.extend((0..300).map(|i| Point3::new(0.0, 0.0, 0.01 + i as f64 * 1e-3)));
        let c = PointCloud::new(pts).unwrap();
        let p = segment_plane(&c, 0.002, 200, 3).unwrap();
        assert!(p.normal.z.abs() > 0.9999);
        assert_eq!(p.inliers.len(), 3000);
    }

    #[test]
    fn object_pose_from_a_scene_with_table_and_clutter() {
        let mesh = hammer_mesh().unwrap();
        // hammer lying on the table: rotate so the handle is along x, lift it above z = 0
        let t_world_object = Isometry3::from_parts(
            Translation3::new(0.1, -0.05, 0.02),
            UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.7),
        );
        let obj = sample_uniform(&mesh, 4000, 5).unwrap().transformed(&t_world_object);
        // the sensor sees only the upper half
        let top: Vec<Point3<f64>> = obj.points().iter().filter(|p| p.z > 0.02).copied().collect();
        let clutter: Vec<Point3<f64>> = (0..200).map(|i| Point3::new(-0.3, 0.3, 0.01 + i as f64 * 1e-4)).collect();
        let mut scene_pts = table(4000, 2);
        scene_pts.extend(top.iter().copied());
        scene_pts.extend(clutter.iter().copied());
        scene_pts.push(Point3::new(5.0, 5.0, 5.0)); // outside the workspace
        let scene = PointCloud::new(scene_pts).unwrap();
        let background = PointCloud::new(clutter).unwrap();
        let params = SceneParams::default();
        let seg = segment_object(&scene, Some(&background), &params).unwrap();
        assert!(
            seg.len() as f64 > 0.9 * top.len() as f64 && seg.len() <= top.len() + 5,
            "{} vs {}",
            seg.len(),
            top.len()
        );
        let est = estimate_object_pose(&seg, &mesh, None, &params).unwrap();
        let (er, et) = pose_error(&est.t_world_object, &t_world_object);
        assert!(er.to_degrees() < 2.0 && et < 3e-3, "rot {} deg trans {} mm", er.to_degrees(), et * 1e3);
        assert!(est.fitness > 0.9);
    }

    #[test]
    fn fusion_rule() {
        let p = |x: f64, f: f64| PoseEstimate {
            t_world_object: Isometry3::translation(x, 0.0, 0.0),
            fitness: f,
            inlier_rmse: 0.001,
        };
        let r = FusionRule::default();
        // close fitness, close poses: averaged
        let a = fuse_two_sensors(&p(0.0, 0.90), &p(0.01, 0.88), &r);
        assert!((a.t_world_object.translation.x - 0.005).abs() < 1e-12);
        // clearly better fitness wins
        let b = fuse_two_sensors(&p(0.0, 0.60), &p(0.01, 0.90), &r);
        assert_eq!(b.t_world_object.translation.x, 0.01);
        // close fitness but different poses: the better one, not an average
        let c = fuse_two_sensors(&p(0.0, 0.90), &p(0.5, 0.89), &r);
        assert_eq!(c.t_world_object.translation.x, 0.0);
    }
}
