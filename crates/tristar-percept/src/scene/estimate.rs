//! Multi-start pose estimation of a known mesh from one or more depth sensors' segmented object clouds (paper
//! 2.1.3, the pose-estimation paragraph), as a robot with calibrated sensors runs it on its own clouds.
//!
//! Per view (one sensor's object points after [`super::segment_object`], in the world frame: z up, the table at
//! z = 0), a uniform sample of the object's mesh (about 2 mm spacing, [`PoseEstimationConfig::model_spacing`]) is
//! registered to the points. First point-to-plane ICP from upright starts at the cloud's centroid
//! ([`PoseEstimationConfig::upright_starts`], 8 yaws: the prior that an object rests on the table the right way
//! up); then, when none of them reaches a fitness of [`PoseEstimationConfig::global_below`] (0.9), FPFH + RANSAC
//! global registration refined by ICP (as [`super::estimate_object_pose`]) at each voxel size of
//! [`PoseEstimationConfig::voxel_sizes`] (5 and 10 mm). The candidate with the highest fitness is kept (ties: lower
//! inlier RMSE), as the reference code keeps the highest fitness over its voxel sweep — except that among
//! candidates within [`PoseEstimationConfig::upright_tie`] (1 %) of the best an upright one (z axis within 45° of
//! world up) is preferred: a block or a puck upside down fits the seen points as well, but puts its top-face
//! features into the table.
//!
//! A view with fewer than [`PoseEstimationConfig::min_points`] object points gives no estimate. Two views'
//! estimates are combined by [`super::fuse_two_sensors`] (of more than two, the two with the highest fitness);
//! then, by default, the fused pose is refined by ICP on all views' object points together
//! ([`PoseEstimationConfig::refine_on_union`]; kept only when it does not lower the fitness on those points; this
//! step is ours, not the paper's: each sensor alone sees one side of a small object). Last, when views carry
//! measured rays ([`ObjectView::rays`]), the pose is refined as an upright object on them
//! ([`super::rays::refine_upright`]) and kept when it explains them better ([`super::rays::ray_cost`]).
//!
//! Objects with symmetries have poses that no sensor can tell apart ([`Symmetry`]); compare estimates modulo the
//! object's symmetry.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::rays::{RayModel, SensorRay, ray_cost, refine_upright};
use super::{FusionRule, PoseEstimate, SceneParams, fuse_two_sensors};
use crate::cloud::PointCloud;
use crate::error::PerceptError;
use crate::kdtree::KdTree;
use crate::mesh::TriangleMesh;
use crate::normals::{NormalOrientation, with_estimated_normals};
use crate::registration::global::{GlobalParams, register_global};
use crate::registration::{IcpParams, evaluate_registration, icp_point_to_plane};
use crate::sampling::sample_uniform;

/// Settings of the multi-start pose estimation. The defaults follow the reference code (original implementation
/// 6.5) where it gives a figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseEstimationConfig {
    /// Fitness distance, model sample size, seed, and the background-subtraction distance the views were segmented
    /// with (the ray model's cutoff). `voxel_size` is overridden by each entry of `voxel_sizes`.
    pub scene: SceneParams,
    /// Voxel sizes of the global-registration sweep, m (the reference sweeps 5-15 mm).
    pub voxel_sizes: Vec<f64>,
    /// Yaw starts (evenly spaced over 360°) of the upright ICP candidates; 0 turns them off.
    pub upright_starts: usize,
    /// The global registration sweep runs only when the best upright candidate's fitness is below this (default
    /// 0.9: a resting object found by the upright starts skips the costly global step; above 1 it always runs).
    pub global_below: f64,
    /// Candidates within this fitness of the best are near-ties, among which an upright pose is preferred (see
    /// the module docs).
    pub upright_tie: f64,
    /// Spacing of the model sample, m: the mesh is sampled with `max(scene.model_points, area / spacing²)` points
    /// (at most 20 000), so that fitness at a few millimetres is not limited by a sparse model on large objects.
    pub model_spacing: f64,
    /// After the two-view rule, refine the pose by ICP on all views' object points together (kept only when it
    /// does not lower the fitness on those points). `false` gives the paper's rule alone.
    pub refine_on_union: bool,
    /// A view needs at least this many object points to give an estimate.
    pub min_points: usize,
    /// The two-view rule.
    pub fusion: FusionRule,
    /// Refine the pose as an upright object on the views' measured rays, when they carry any (default true).
    pub refine_upright_on_rays: bool,
    /// Standard deviation of the sensors' range noise along their rays, m, for the ray model (default 0: no
    /// correction for the points that background subtraction dropped).
    pub range_sigma: f64,
}

impl Default for PoseEstimationConfig {
    fn default() -> Self {
        Self {
            scene: SceneParams::default(),
            voxel_sizes: vec![0.005, 0.01],
            upright_starts: 8,
            global_below: 0.9,
            upright_tie: 0.01,
            model_spacing: 0.002,
            refine_on_union: true,
            min_points: 20,
            fusion: FusionRule::default(),
            refine_upright_on_rays: true,
            range_sigma: 0.0,
        }
    }
}

impl PoseEstimationConfig {
    /// Checks the parameters: at least one voxel size or upright start, positive finite voxel sizes and model
    /// spacing, a finite non-negative range noise.
    pub fn validate(&self) -> Result<(), PerceptError> {
        let invalid = |name, message| Err(PerceptError::InvalidParameter { name, message });
        if self.voxel_sizes.is_empty() && self.upright_starts == 0 {
            return invalid("voxel_sizes/upright_starts", "need at least one voxel size or one upright start".into());
        }
        if let Some(v) = self.voxel_sizes.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return invalid("voxel_sizes", format!("every voxel size must be finite and > 0 m, got {v}"));
        }
        if !(self.model_spacing.is_finite() && self.model_spacing > 0.0) {
            return invalid("model_spacing", format!("must be finite and > 0 m, got {}", self.model_spacing));
        }
        if !(self.range_sigma.is_finite() && self.range_sigma >= 0.0) {
            return invalid("range_sigma", format!("must be finite and >= 0 m, got {}", self.range_sigma));
        }
        Ok(())
    }
}

/// What one depth sensor saw of the object.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjectView {
    /// The sensor's segmented object points (after [`super::segment_object`]), world frame.
    pub cloud: PointCloud,
    /// Measured rays of the object (from the sensor's eye through its object points, [`SensorRay::towards`]),
    /// for the upright refinement; empty to skip it for this view.
    pub rays: Vec<SensorRay>,
}

/// What one view contributed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewEstimate {
    /// Its object points.
    pub object_points: usize,
    /// Its registered pose, when it had enough points and registration succeeded.
    pub estimate: Option<PoseEstimate>,
    /// Why registration failed, when the view had enough points but no pose came out.
    pub failure: Option<String>,
}

/// How the views' estimates were combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Fusion {
    /// Only this view (index into the views) gave an estimate.
    Single(usize),
    /// Two or more gave one; this view's was taken (higher fitness, or the poses disagreed).
    Best(usize),
    /// Two gave close fitness and agreeing poses: the average.
    Averaged,
}

/// The estimated pose of an object seen by one or more views.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MultiViewEstimate {
    /// The pose (world frame), its fitness and inlier RMSE.
    pub pose: PoseEstimate,
    /// How the views were combined.
    pub fusion: Fusion,
    /// True when the fused pose was refined on all views' points ([`PoseEstimationConfig::refine_on_union`]) or
    /// upright on their rays ([`PoseEstimationConfig::refine_upright_on_rays`]); the fitness and RMSE are then
    /// those on all views' points.
    pub refined: bool,
    /// Per view, in the order given.
    pub views: Vec<ViewEstimate>,
}

/// Why no pose could be estimated.
#[derive(Debug, thiserror::Error)]
pub enum PoseEstimationError {
    /// No view has enough object points.
    #[error("the object is not seen: {points_per_view:?} object points per view, at least {needed} needed")]
    NotSeen {
        /// The object points of each view.
        points_per_view: Vec<usize>,
        /// The minimum.
        needed: usize,
    },
    /// A parameter is invalid, the mesh cannot be sampled, or registration failed in every view that had enough
    /// points (the last view's error).
    #[error(transparent)]
    Percept(#[from] PerceptError),
}

/// The symmetry of an object's shape: the rotations (about the object's own z axis, or any for a sphere) that
/// leave its surface unchanged, so that no registration can recover them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Symmetry {
    /// None: the whole orientation is observable.
    None,
    /// `n`-fold about the object's z axis (a square block: 4; a slotted screw head: 2).
    Cyclic(u32),
    /// A solid of revolution about the object's z axis: only the axis is observable.
    Revolution,
    /// A sphere: no orientation is observable.
    Sphere,
}

impl Symmetry {
    /// The rotation between `estimate` and `reference` modulo the symmetry, rad.
    pub fn rotation_error(&self, estimate: &UnitQuaternion<f64>, reference: &UnitQuaternion<f64>) -> f64 {
        match *self {
            Symmetry::None => (estimate.inverse() * reference).angle(),
            Symmetry::Cyclic(n) => {
                let n = n.max(1);
                (0..n)
                    .map(|k| {
                        let s = UnitQuaternion::from_axis_angle(
                            &Vector3::z_axis(),
                            k as f64 * std::f64::consts::TAU / n as f64,
                        );
                        (estimate.inverse() * reference * s).angle()
                    })
                    .fold(f64::INFINITY, f64::min)
            }
            Symmetry::Revolution => (estimate * Vector3::z()).angle(&(reference * Vector3::z())),
            Symmetry::Sphere => 0.0,
        }
    }
}

/// The model a view's points are registered to: a seeded uniform sample of the mesh with estimated normals, and
/// its k-d tree.
struct MeshModel {
    with_normals: PointCloud,
    tree: KdTree,
}

impl MeshModel {
    fn new(mesh: &TriangleMesh, config: &PoseEstimationConfig) -> Result<Self, PerceptError> {
        let params = &config.scene;
        let by_area = (mesh.area() / (config.model_spacing * config.model_spacing)).ceil().min(20_000.0) as usize;
        let model = sample_uniform(mesh, params.model_points.max(by_area), params.seed)?;
        let tree = KdTree::new(model.points())?;
        let with_normals = with_estimated_normals(&model, 20, NormalOrientation::Unoriented)?;
        Ok(Self { with_normals, tree })
    }
}

/// Estimates the pose of `mesh` (its frame in the world frame) from the views' object points (see the module
/// docs); the same inputs give the same estimate.
pub fn estimate_pose_multi_start(
    views: &[ObjectView],
    mesh: &TriangleMesh,
    config: &PoseEstimationConfig,
) -> Result<MultiViewEstimate, PoseEstimationError> {
    config.validate()?;
    let model = MeshModel::new(mesh, config)?;
    let params = &config.scene;
    let mut outcomes = Vec::with_capacity(views.len());
    let mut estimates: Vec<(usize, PoseEstimate)> = Vec::new();
    let mut union = PointCloud::default();
    let mut last_failure: Option<PerceptError> = None;
    for (i, view) in views.iter().enumerate() {
        let mut outcome = ViewEstimate { object_points: view.cloud.len(), estimate: None, failure: None };
        if view.cloud.len() >= config.min_points {
            // a view whose registration fails gives no estimate; another may still
            match register(&view.cloud, mesh, &model, config) {
                Ok(est) => {
                    outcome.estimate = Some(est);
                    estimates.push((i, est));
                    union.extend(&view.cloud);
                }
                Err(e) => {
                    outcome.failure = Some(e.to_string());
                    last_failure = Some(e);
                }
            }
        }
        outcomes.push(outcome);
    }
    let (mut best, fusion) = match estimates.as_slice() {
        [] => {
            if let Some(e) = last_failure {
                return Err(e.into());
            }
            return Err(PoseEstimationError::NotSeen {
                points_per_view: outcomes.iter().map(|v| v.object_points).collect(),
                needed: config.min_points,
            });
        }
        [(i, e)] => (*e, Fusion::Single(*i)),
        [(ia, a), (ib, b), ..] => {
            // more than two views: the two best by fitness are fused
            let mut all: Vec<&(usize, PoseEstimate)> = estimates.iter().collect();
            all.sort_by(|x, y| y.1.fitness.total_cmp(&x.1.fitness).then(x.0.cmp(&y.0)));
            let ((ia, a), (ib, b)) = if estimates.len() > 2 { (*all[0], *all[1]) } else { ((*ia, *a), (*ib, *b)) };
            let f = fuse_two_sensors(&a, &b, &config.fusion);
            let how = if f == a {
                Fusion::Best(ia)
            } else if f == b {
                Fusion::Best(ib)
            } else {
                Fusion::Averaged
            };
            (f, how)
        }
    };
    let mut refined = false;
    if config.refine_on_union && estimates.len() >= 2 {
        let (f0, _, _) =
            evaluate_registration(&union, &model.tree, &best.t_world_object.inverse(), params.fitness_distance);
        let icp = IcpParams {
            max_correspondence_distance: 0.01,
            max_iterations: 50,
            fitness_distance: Some(params.fitness_distance),
            ..Default::default()
        };
        let r =
            icp_point_to_plane(&union, &model.with_normals, Some(&model.tree), &best.t_world_object.inverse(), &icp)?;
        let (f1, rmse1, _) = evaluate_registration(&union, &model.tree, &r.t_target_source, params.fitness_distance);
        if f1 >= f0 {
            best = PoseEstimate { t_world_object: r.t_target_source.inverse(), fitness: f1, inlier_rmse: rmse1 };
            refined = true;
        }
    }
    let rays: Vec<SensorRay> = views.iter().flat_map(|v| v.rays.iter().copied()).collect();
    if config.refine_upright_on_rays && !rays.is_empty() {
        let ray_model = RayModel {
            truncation: params.fitness_distance.max(3.0 * config.range_sigma),
            sigma: config.range_sigma,
            cutoff: params.background_distance,
        };
        let before = ray_cost(mesh, &rays, &best.t_world_object, &ray_model);
        let refined_pose = refine_upright(mesh, &rays, &best.t_world_object, &ray_model);
        if ray_cost(mesh, &rays, &refined_pose, &ray_model) < before {
            let cloud = if union.is_empty() { None } else { Some(&union) };
            let (fitness, inlier_rmse) = cloud.map_or((best.fitness, best.inlier_rmse), |c| {
                let (f, r, _) = evaluate_registration(c, &model.tree, &refined_pose.inverse(), params.fitness_distance);
                (f, r)
            });
            best = PoseEstimate { t_world_object: refined_pose, fitness, inlier_rmse };
            refined = true;
        }
    }
    Ok(MultiViewEstimate { pose: best, fusion, refined, views: outcomes })
}

/// The turns about the world vertical through the object's centre that explain `observed` as well as the pose
/// `t_world_object` does: from each turn of `step` (rad) the pose is refined by ICP, and a refined pose counts when
/// its fitness is within `tolerance` of the pose's own, it stays upright to 5° of it, and it is more than 5° from
/// it. Returned in degrees, in (0, 360), each once (within 5°). A block seen from above gives its quarter turns, a
/// puck or a bowl every turn (a solid of revolution), an object whose shape the view pins down none: what the view
/// cannot tell apart, whatever the mesh's own symmetry.
pub fn equivalent_turns(
    observed: &PointCloud,
    mesh: &TriangleMesh,
    t_world_object: &Isometry3<f64>,
    config: &PoseEstimationConfig,
    step: f64,
    tolerance: f64,
) -> Result<Vec<f64>, PerceptError> {
    config.validate()?;
    if !(step.is_finite() && step > 0.0 && step < std::f64::consts::PI) {
        return Err(PerceptError::InvalidParameter {
            name: "step",
            message: format!("must be in (0, pi) rad, got {step}"),
        });
    }
    let model = MeshModel::new(mesh, config)?;
    let d = config.scene.fitness_distance;
    let (f0, _, _) = evaluate_registration(observed, &model.tree, &t_world_object.inverse(), d);
    let (lo, hi) = mesh.bounds();
    let centre = t_world_object * nalgebra::center(&lo, &hi);
    let icp = IcpParams {
        max_correspondence_distance: 0.01,
        max_iterations: 30,
        fitness_distance: Some(d),
        ..Default::default()
    };
    let mut turns: Vec<f64> = Vec::new();
    let n = (std::f64::consts::TAU / step).round() as usize;
    for k in 1..n {
        let turn = Isometry3::rotation_wrt_point(
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::TAU / n as f64),
            centre,
        );
        let start = turn * t_world_object;
        let r = icp_point_to_plane(observed, &model.with_normals, Some(&model.tree), &start.inverse(), &icp)?;
        let (f, _, _) = evaluate_registration(observed, &model.tree, &r.t_target_source, d);
        let refined = r.t_target_source.inverse();
        let delta = refined.rotation * t_world_object.rotation.inverse();
        let tilt = (delta * Vector3::z()).angle(&Vector3::z());
        let (ax, ay) = (delta * Vector3::x(), Vector3::x());
        let yaw = (ay.cross(&ax).z).atan2(ay.dot(&ax)).to_degrees().rem_euclid(360.0);
        let apart = yaw.min(360.0 - yaw);
        if f >= f0 - tolerance
            && tilt < 5f64.to_radians()
            && apart > 5.0
            && !turns.iter().any(|t| {
                let g = (t - yaw).rem_euclid(360.0);
                g.min(360.0 - g) <= 5.0
            })
        {
            turns.push(yaw);
        }
    }
    turns.sort_by(f64::total_cmp);
    Ok(turns)
}

/// One view's registration: the upright starts plus (when they fall short) the global sweep; the highest fitness
/// wins (ties: the lower inlier RMSE, then the earlier candidate), except that among candidates within
/// `upright_tie` of the best an upright one is preferred. Candidates whose registration fails are skipped; when
/// all fail, the last error is returned.
fn register(
    observed: &PointCloud,
    mesh: &TriangleMesh,
    model: &MeshModel,
    config: &PoseEstimationConfig,
) -> Result<PoseEstimate, PerceptError> {
    let params = &config.scene;
    let (model_n, model_tree) = (&model.with_normals, &model.tree);
    let mut candidates: Vec<PoseEstimate> = Vec::new();
    let mut last_err = None;
    let scored = |t_object_world: Isometry3<f64>| {
        let (fitness, inlier_rmse, _) =
            evaluate_registration(observed, model_tree, &t_object_world, params.fitness_distance);
        PoseEstimate { t_world_object: t_object_world.inverse(), fitness, inlier_rmse }
    };
    if config.upright_starts > 0 {
        let centroid = observed.centroid().ok_or(PerceptError::Empty { what: "segmented object cloud" })?;
        let (lo, hi) = mesh.bounds();
        let centre = nalgebra::center(&lo, &hi);
        let icp = IcpParams {
            max_correspondence_distance: 0.02,
            max_iterations: 40,
            fitness_distance: Some(params.fitness_distance),
            ..Default::default()
        };
        for k in 0..config.upright_starts {
            let yaw = k as f64 * std::f64::consts::TAU / config.upright_starts as f64;
            let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
            // upright (a turn about z keeps heights): the mesh's bounding-box centre over the cloud's centroid,
            // its lowest vertex on the table
            let c = rot * centre.coords;
            let t_world_object =
                Isometry3::from_parts(Vector3::new(centroid.x - c.x, centroid.y - c.y, -lo.z).into(), rot);
            match icp_point_to_plane(observed, model_n, Some(model_tree), &t_world_object.inverse(), &icp) {
                Ok(r) => candidates.push(scored(r.t_target_source)),
                Err(e) => last_err = Some(e),
            }
        }
    }
    let upright_best = candidates.iter().map(|c| c.fitness).fold(f64::NEG_INFINITY, f64::max);
    if upright_best < config.global_below {
        // global registration (FPFH + RANSAC, then point-to-plane ICP) as in super::estimate_object_pose, on the
        // shared model sample
        for &v in &config.voxel_sizes {
            match register_global(observed, model_n, &GlobalParams::for_voxel(v, params.seed)) {
                Ok(r) => candidates.push(scored(r.t_target_source)),
                Err(e) => last_err = Some(e),
            }
        }
    }
    let Some(top) = candidates.iter().map(|c| c.fitness).reduce(f64::max) else {
        return Err(last_err.unwrap_or_else(|| PerceptError::NoSolution("no registration candidate".into())));
    };
    // near-ties: prefer an upright pose (the object's z axis within 45° of world up), as a resting object's
    // symmetric twin upside down (a block, a puck) fits the seen points as well
    let upright = |c: &PoseEstimate| (c.t_world_object.rotation * Vector3::z()).z > 0.5_f64.sqrt();
    let ties: Vec<&PoseEstimate> = candidates.iter().filter(|c| c.fitness >= top - config.upright_tie).collect();
    let pool: Vec<&PoseEstimate> =
        if ties.iter().any(|c| upright(c)) { ties.into_iter().filter(|c| upright(c)).collect() } else { ties };
    pool.into_iter()
        .reduce(
            |b, e| {
                if e.fitness > b.fitness || (e.fitness == b.fitness && e.inlier_rmse < b.inlier_rmse) { e } else { b }
            },
        )
        .copied()
        .ok_or_else(|| PerceptError::NoSolution("no registration candidate with a finite fitness".into()))
}
