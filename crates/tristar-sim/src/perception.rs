//! Perception of an object's pose in a simulated [`Scene`]: perfect, or through the two simulated depth sensors and
//! tristar-percept's scene processing (paper 2.1.3, the pose-estimation paragraph).
//!
//! **Perfect** ([`PerceptionMode::Perfect`]) returns the true pose.
//!
//! **Sensors** ([`PerceptionMode::Sensors`]) does what the paper's pipeline does, per sensor of the
//! [`SensorRig`]:
//! 1. render the background (the scene without the object) and the foreground (with it), each frame with its own
//!    noise ([`frame_seed`]: frame 0 background, frame 1 foreground);
//! 2. crop to the workspace box, remove the table with RANSAC (2 mm, 1000 hypotheses), subtract the background
//!    (8 mm) and drop statistical outliers ([`tristar_percept::scene::segment_object`]);
//! 3. register a uniform sample of the object's mesh (about 2 mm spacing, [`PerceptionConfig::model_spacing`]) to
//!    the remaining points. First point-to-plane ICP from upright starts at the cloud's centroid
//!    ([`PerceptionConfig::upright_starts`], 8 yaws: the prior that a manipulandum rests on the table the right way
//!    up); then, when none of them reaches a fitness of [`PerceptionConfig::global_below`] (0.9), FPFH + RANSAC
//!    global registration refined by ICP (as [`tristar_percept::scene::estimate_object_pose`]) at each voxel size of
//!    [`PerceptionConfig::voxel_sizes`] (5 and 10 mm). The candidate with the highest fitness is kept (ties: lower
//!    inlier RMSE), as the reference code keeps the highest fitness over its voxel sweep — except that among
//!    candidates within [`PerceptionConfig::upright_tie`] (1 %) of the best an upright one (z axis within 45° of
//!    world up) is preferred: a block or a puck upside down fits the seen points as well, but puts its top-face
//!    features into the table.
//! 4. fuse the sensors (below), then, by default, refine the fused pose by ICP on both sensors' object points
//!    together ([`PerceptionConfig::refine_on_union`]; kept only when it does not lower the fitness on those
//!    points). This last step is ours, not the paper's: each sensor alone sees one side of a small object.
//!
//! A sensor that sees fewer than [`PerceptionConfig::min_points`] object points gives no estimate. The two sensors'
//! estimates are fused by tristar-percept's rule ([`tristar_percept::scene::fuse_two_sensors`]): the pose with the
//! higher fitness (inlier correspondences over observed points) is taken, unless the two fitness values are within
//! 5 % of the larger, in which case the poses are averaged (mean translation, slerp halfway) — provided they agree
//! within 10° and 2 cm; two disagreeing poses are never averaged. With one sensor's estimate only, that one is
//! used; with none, [`PerceptionError::NotSeen`] (or the registration error, when a sensor saw enough points but
//! could not register them).
//!
//! The estimate carries its error against the true pose ([`PoseError`]), for tests and reports only; nothing in
//! the pipeline reads the true pose except the renderer. Objects with symmetries have poses that no sensor can tell
//! apart ([`Symmetry`]); compare estimates modulo the object's symmetry.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_percept::PerceptError;
use tristar_percept::bbox::Aabb;
use tristar_percept::registration::global::{GlobalParams, register_global};
use tristar_percept::registration::{IcpParams, evaluate_registration, icp_point_to_plane};
use tristar_percept::sampling::sample_uniform;
use tristar_percept::scene::{FusionRule, SceneParams, fuse_two_sensors, segment_object};
use tristar_percept::{KdTree, PointCloud};

pub use crate::sensor::Scene;
use crate::sensor::{CameraIntrinsics, DepthNoise, SensorError, SensorRig, frame_seed};

/// How object poses are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PerceptionMode {
    /// The true pose.
    Perfect,
    /// The two simulated depth sensors and registration to the mesh.
    Sensors {
        /// Standard deviation of the depth noise along each ray, m (the scenarios' "sensor noise": 0.002).
        noise_sigma: f64,
        /// Probability that a pixel gives no depth, in [0, 1).
        #[serde(default)]
        dropout: f64,
    },
}

impl PerceptionMode {
    /// Sensors with Gaussian depth noise of `noise_sigma` metres and no dropout.
    pub fn sensors(noise_sigma: f64) -> Self {
        Self::Sensors { noise_sigma, dropout: 0.0 }
    }
}

/// Why a pose could not be estimated.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// The scene has no object with that index.
    #[error("the scene has no object {index} (it has {count})")]
    UnknownObject {
        /// The index asked for.
        index: usize,
        /// The number of objects in the scene.
        count: usize,
    },
    /// No sensor saw enough of the object.
    #[error("object `{object}` is not seen: {points_per_sensor:?} object points per sensor, at least {needed} needed")]
    NotSeen {
        /// The object's name.
        object: String,
        /// The segmented object points of each sensor (0 when segmentation found nothing).
        points_per_sensor: Vec<usize>,
        /// The minimum.
        needed: usize,
    },
    /// A parameter is out of range.
    #[error("perception parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected.
        message: String,
    },
    /// The sensors failed.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// Point-cloud processing or registration failed.
    #[error(transparent)]
    Percept(#[from] PerceptError),
}

/// Settings of the sensor pipeline. The defaults follow the reference code (original implementation 6.5) where it
/// gives a figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerceptionConfig {
    /// The cameras.
    pub rig: SensorRig,
    /// Scene processing: workspace crop, plane and background distances, outliers, fitness distance, model sample
    /// size. `voxel_size` is overridden by each entry of `voxel_sizes`; `seed` by the call's seed.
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
    /// After the two-sensor rule, refine the pose by ICP on both sensors' object points together (kept only when
    /// it does not lower the fitness on those points). `false` gives the paper's rule alone.
    pub refine_on_union: bool,
    /// A sensor needs at least this many segmented object points to give an estimate.
    pub min_points: usize,
    /// The two-sensor rule.
    pub fusion: FusionRule,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            rig: SensorRig::default(),
            scene: SceneParams {
                workspace: Aabb { min: Point3::new(-0.4, -0.4, -0.03), max: Point3::new(0.4, 0.4, 0.4) },
                fitness_distance: 0.004,
                model_points: 4000,
                // the simulated noise is Gaussian without flying pixels: a mild filter (3 SD, not percept's 2)
                // keeps the silhouette points that fix a small object's orientation
                outliers: Some((10, 3.0)),
                ..SceneParams::default()
            },
            voxel_sizes: vec![0.005, 0.01],
            upright_starts: 8,
            global_below: 0.9,
            upright_tie: 0.01,
            model_spacing: 0.002,
            refine_on_union: true,
            min_points: 20,
            fusion: FusionRule::default(),
        }
    }
}

impl PerceptionConfig {
    /// The default pipeline with cameras of the given intrinsics (e.g. a coarser resolution for quick runs).
    pub fn with_intrinsics(intrinsics: CameraIntrinsics) -> Result<Self, PerceptionError> {
        Ok(Self { rig: SensorRig::two_sided(intrinsics)?, ..Self::default() })
    }
}

/// The error of an estimate against the true pose (plain, without symmetry; see [`Symmetry`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseError {
    /// Distance between the estimated and true origins, m.
    pub translation: f64,
    /// Angle of the rotation between the estimated and true orientations, rad.
    pub rotation: f64,
}

impl PoseError {
    /// The error of `estimate` against `truth`.
    pub fn between(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> Self {
        Self {
            translation: (estimate.translation.vector - truth.translation.vector).norm(),
            rotation: (estimate.rotation.inverse() * truth.rotation).angle(),
        }
    }
}

/// What one sensor contributed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorEstimate {
    /// The camera's name.
    pub camera: String,
    /// Points of the foreground frame.
    pub frame_points: usize,
    /// Segmented object points (0 when segmentation left nothing).
    pub object_points: usize,
    /// The registered pose, when the sensor saw enough of the object.
    pub t_world_object: Option<Isometry3<f64>>,
    /// Its fitness (share of object points with a model point within the fitness distance).
    pub fitness: f64,
    /// Its inlier RMSE, m.
    pub inlier_rmse: f64,
    /// Why registration failed, when the sensor saw enough points but no pose came out.
    pub failure: Option<String>,
}

/// How the final pose was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fusion {
    /// Perfect perception: the true pose.
    Perfect,
    /// Only this sensor (index into the rig) gave an estimate.
    Single(usize),
    /// Both gave one; this sensor's was taken (higher fitness, or the poses disagreed).
    Best(usize),
    /// Both gave close fitness and agreeing poses: the average.
    Averaged,
}

/// An estimated object pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseEstimate {
    /// The object's name.
    pub object: String,
    /// Pose of the object's (mesh) frame in the world frame.
    pub t_world_object: Isometry3<f64>,
    /// Fitness of the pose (1 for perfect perception).
    pub fitness: f64,
    /// Inlier RMSE, m (0 for perfect perception).
    pub inlier_rmse: f64,
    /// How the sensors were combined.
    pub fusion: Fusion,
    /// True when the fused pose was refined on both sensors' points ([`PerceptionConfig::refine_on_union`]); the
    /// fitness and RMSE are then those on both sensors' points.
    pub refined: bool,
    /// Per sensor (empty for perfect perception).
    pub sensors: Vec<SensorEstimate>,
    /// The error against the true pose, when the truth is known (always, in the simulation).
    pub error: Option<PoseError>,
}

/// The symmetry of an object's shape: the rotations (about the object's own z axis, or any for a sphere) that
/// leave its surface unchanged, so that no registration can recover them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
    /// The rotation error of `estimate` against `truth` modulo the symmetry, rad.
    pub fn rotation_error(&self, estimate: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
        match *self {
            Symmetry::None => (estimate.inverse() * truth).angle(),
            Symmetry::Cyclic(n) => {
                let n = n.max(1);
                (0..n)
                    .map(|k| {
                        let s = UnitQuaternion::from_axis_angle(
                            &Vector3::z_axis(),
                            k as f64 * std::f64::consts::TAU / n as f64,
                        );
                        (estimate.inverse() * truth * s).angle()
                    })
                    .fold(f64::INFINITY, f64::min)
            }
            Symmetry::Revolution => (estimate * Vector3::z()).angle(&(truth * Vector3::z())),
            Symmetry::Sphere => 0.0,
        }
    }
}

/// Estimates the pose of object `object` (an index into `scene.objects`) with the default [`PerceptionConfig`].
pub fn estimate_pose(
    scene: &Scene,
    object: usize,
    mode: PerceptionMode,
    seed: u64,
) -> Result<PoseEstimate, PerceptionError> {
    estimate_pose_with(scene, object, mode, &PerceptionConfig::default(), seed)
}

/// Estimates the pose of object `object` (an index into `scene.objects`) with `config`; the same inputs and seed
/// give the same estimate.
pub fn estimate_pose_with(
    scene: &Scene,
    object: usize,
    mode: PerceptionMode,
    config: &PerceptionConfig,
    seed: u64,
) -> Result<PoseEstimate, PerceptionError> {
    let placed = scene
        .objects
        .get(object)
        .ok_or(PerceptionError::UnknownObject { index: object, count: scene.objects.len() })?;
    let truth = placed.t_world_object;
    let name = placed.name().to_string();
    let (noise_sigma, dropout) = match mode {
        PerceptionMode::Perfect => {
            return Ok(PoseEstimate {
                object: name,
                t_world_object: truth,
                fitness: 1.0,
                inlier_rmse: 0.0,
                fusion: Fusion::Perfect,
                refined: false,
                sensors: Vec::new(),
                error: Some(PoseError { translation: 0.0, rotation: 0.0 }),
            });
        }
        PerceptionMode::Sensors { noise_sigma, dropout } => (noise_sigma, dropout),
    };
    validate(config)?;
    let noise = DepthNoise { sigma: noise_sigma, dropout };
    noise.validate()?;
    let background = scene.without(object);
    let mesh = &placed.object.mesh;
    let mut params = config.scene.clone();
    params.seed = seed;
    let by_area = (mesh.area() / (config.model_spacing * config.model_spacing)).ceil().min(20_000.0) as usize;
    params.model_points = params.model_points.max(by_area);
    let model = sample_uniform(mesh, params.model_points, seed)?;
    let model_tree = KdTree::new(model.points())?;
    let model_n = tristar_percept::normals::with_estimated_normals(
        &model,
        20,
        tristar_percept::normals::NormalOrientation::Unoriented,
    )?;

    let mut sensors = Vec::with_capacity(config.rig.cameras.len());
    let mut estimates = Vec::new();
    let mut union = PointCloud::default();
    let mut last_failure: Option<PerceptionError> = None;
    for (i, camera) in config.rig.cameras.iter().enumerate() {
        let bg = camera.capture(&background, &noise, frame_seed(seed, i, 0))?.cloud_world()?;
        let fg_frame = camera.capture(scene, &noise, frame_seed(seed, i, 1))?;
        let fg = fg_frame.cloud_world()?;
        let observed = match segment_object(&fg, Some(&bg), &params) {
            Ok(c) => c,
            // nothing left after crop / table / background: the object is not seen by this sensor
            Err(PerceptError::Empty { .. } | PerceptError::TooFewPoints { .. }) => PointCloud::default(),
            Err(e) => return Err(e.into()),
        };
        let mut s = SensorEstimate {
            camera: camera.name.clone(),
            frame_points: fg_frame.len(),
            object_points: observed.len(),
            t_world_object: None,
            fitness: 0.0,
            inlier_rmse: 0.0,
            failure: None,
        };
        if observed.len() >= config.min_points {
            // a sensor whose registration fails gives no estimate; the other may still
            match register(&observed, mesh, &model_n, &model_tree, config, &params) {
                Ok(est) => {
                    s.t_world_object = Some(est.t_world_object);
                    s.fitness = est.fitness;
                    s.inlier_rmse = est.inlier_rmse;
                    estimates.push((i, est));
                    union.extend(&observed);
                }
                Err(e) => {
                    s.failure = Some(e.to_string());
                    last_failure = Some(e);
                }
            }
        }
        sensors.push(s);
    }
    let (best, fusion) = match estimates.as_slice() {
        [] => {
            if let Some(e) = last_failure {
                return Err(e);
            }
            return Err(PerceptionError::NotSeen {
                object: name,
                points_per_sensor: sensors.iter().map(|s| s.object_points).collect(),
                needed: config.min_points,
            });
        }
        [(i, e)] => (*e, Fusion::Single(*i)),
        [(ia, a), (ib, b), ..] => {
            // more than two sensors: the two best by fitness are fused
            let mut all: Vec<&(usize, tristar_percept::scene::PoseEstimate)> = estimates.iter().collect();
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
    let mut best = best;
    if config.refine_on_union && estimates.len() >= 2 {
        let (f0, _, _) =
            evaluate_registration(&union, &model_tree, &best.t_world_object.inverse(), params.fitness_distance);
        let icp = IcpParams {
            max_correspondence_distance: 0.01,
            max_iterations: 50,
            fitness_distance: Some(params.fitness_distance),
            ..Default::default()
        };
        let r = icp_point_to_plane(&union, &model_n, Some(&model_tree), &best.t_world_object.inverse(), &icp)?;
        let (f1, rmse1, _) = evaluate_registration(&union, &model_tree, &r.t_target_source, params.fitness_distance);
        if f1 >= f0 {
            best = tristar_percept::scene::PoseEstimate {
                t_world_object: r.t_target_source.inverse(),
                fitness: f1,
                inlier_rmse: rmse1,
            };
            refined = true;
        }
    }
    Ok(PoseEstimate {
        object: name,
        t_world_object: best.t_world_object,
        fitness: best.fitness,
        inlier_rmse: best.inlier_rmse,
        fusion,
        refined,
        sensors,
        error: Some(PoseError::between(&best.t_world_object, &truth)),
    })
}

fn validate(config: &PerceptionConfig) -> Result<(), PerceptionError> {
    if config.voxel_sizes.is_empty() && config.upright_starts == 0 {
        return Err(PerceptionError::InvalidParameter {
            name: "voxel_sizes/upright_starts",
            message: "need at least one voxel size or one upright start".into(),
        });
    }
    if let Some(v) = config.voxel_sizes.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(PerceptionError::InvalidParameter {
            name: "voxel_sizes",
            message: format!("every voxel size must be finite and > 0 m, got {v}"),
        });
    }
    if !(config.model_spacing.is_finite() && config.model_spacing > 0.0) {
        return Err(PerceptionError::InvalidParameter {
            name: "model_spacing",
            message: format!("must be finite and > 0 m, got {}", config.model_spacing),
        });
    }
    if config.rig.cameras.is_empty() {
        return Err(PerceptionError::InvalidParameter { name: "rig", message: "needs at least one camera".into() });
    }
    Ok(())
}

/// One sensor's registration: the global sweep plus the upright starts; the highest fitness wins (ties: the lower
/// inlier RMSE, then the earlier candidate), except that among candidates within `upright_tie` of the best an
/// upright one is preferred. Candidates whose registration fails are skipped; when all fail, the last error is
/// returned.
fn register(
    observed: &PointCloud,
    mesh: &tristar_percept::TriangleMesh,
    model_n: &PointCloud,
    model_tree: &KdTree,
    config: &PerceptionConfig,
    params: &SceneParams,
) -> Result<tristar_percept::scene::PoseEstimate, PerceptionError> {
    let mut candidates: Vec<tristar_percept::scene::PoseEstimate> = Vec::new();
    let mut last_err = None;
    let scored = |t_object_world: Isometry3<f64>| {
        let (fitness, inlier_rmse, _) =
            evaluate_registration(observed, model_tree, &t_object_world, params.fitness_distance);
        tristar_percept::scene::PoseEstimate { t_world_object: t_object_world.inverse(), fitness, inlier_rmse }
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
        // global registration (FPFH + RANSAC, then point-to-plane ICP) as in
        // tristar_percept::scene::estimate_object_pose, on the shared model sample
        for &v in &config.voxel_sizes {
            match register_global(observed, model_n, &GlobalParams::for_voxel(v, params.seed)) {
                Ok(r) => candidates.push(scored(r.t_target_source)),
                Err(e) => last_err = Some(e),
            }
        }
    }
    let Some(top) = candidates.iter().map(|c| c.fitness).reduce(f64::max) else {
        return Err(match last_err {
            Some(e) => e.into(),
            None => PerceptError::NoSolution("no registration candidate".into()).into(),
        });
    };
    // near-ties: prefer an upright pose (the object's z axis within 45° of world up), as a resting object's
    // symmetric twin upside down (a block, a puck) fits the seen points as well
    let upright =
        |c: &tristar_percept::scene::PoseEstimate| (c.t_world_object.rotation * Vector3::z()).z > 0.5_f64.sqrt();
    let ties: Vec<&tristar_percept::scene::PoseEstimate> =
        candidates.iter().filter(|c| c.fitness >= top - config.upright_tie).collect();
    let pool: Vec<&tristar_percept::scene::PoseEstimate> =
        if ties.iter().any(|c| upright(c)) { ties.into_iter().filter(|c| upright(c)).collect() } else { ties };
    let best =
        pool.into_iter()
            .reduce(|b, e| {
                if e.fitness > b.fitness || (e.fitness == b.fitness && e.inlier_rmse < b.inlier_rmse) { e } else { b }
            })
            .copied()
            .expect("the pool holds at least the top candidate");
    Ok(best)
}
