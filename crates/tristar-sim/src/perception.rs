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
use crate::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, SensorError, SensorRig, frame_seed};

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
    /// A second, closer look at a small object, and its upright refinement on the sensors' rays ([`CloseLook`]);
    /// `None` turns it off.
    #[serde(default)]
    pub close_look: Option<CloseLook>,
}

/// A second look at an object that a sensor sees with few points, at the sensor's native resolution (the default
/// frames are decimated 3 x 3 for speed), over a region of interest around what the first look saw (the crop a
/// camera driver takes of its own image), followed by an upright refinement of the pose on the rays of that look
/// (see [`refine_upright`]). A 16 mm screw head gives about 18 points per sensor in a default frame and a few
/// hundred in the close look: enough to see the head's top and, with 2 mm of noise, its slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CloseLook {
    /// A sensor that segments at least one and fewer than this many object points looks again (default 100).
    pub below: usize,
    /// The intrinsics of the second look (default: the Azure Kinect's NFOV unbinned mode, 640 x 576).
    pub intrinsics: CameraIntrinsics,
    /// The region of interest: rays within the object's bounding radius plus this of the first look's object
    /// points' centroid (m, default 0.03).
    pub margin: f64,
    /// Frames of the second look (default 3, a tenth of a second at 30 Hz): the first registers, all of them
    /// refine. The simulated noise is independent from frame to frame, which a real sensor's is only in part.
    pub frames: usize,
    /// Frames averaged (pixel by pixel) into the second look's background model (default 16). With a single noisy
    /// background frame, the highest of the table's noisy points near a low object lift the background
    /// subtraction's cutoff by a few σ, which drops the points of the object's top whose noise lowered them (a
    /// 12 mm screw head was fitted 0.3 mm too high at 2 mm of noise).
    pub background_frames: usize,
    /// After registration, refine the pose as an upright object (x, y, z and yaw free, roll and pitch zero) by
    /// comparing the close look's measured ranges with the ranges the mesh gives at the pose; kept when it
    /// explains the rays better than the registered pose (default true).
    pub refine_upright: bool,
}

impl Default for CloseLook {
    fn default() -> Self {
        Self {
            below: 100,
            intrinsics: CameraIntrinsics::azure_kinect_nfov(1),
            margin: 0.03,
            frames: 3,
            background_frames: 16,
            refine_upright: true,
        }
    }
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
            close_look: Some(CloseLook::default()),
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
    /// True when the fused pose was refined on both sensors' points ([`PerceptionConfig::refine_on_union`]) or,
    /// after a close look, upright on its rays ([`CloseLook::refine_upright`]); the fitness and RMSE are then those
    /// on both sensors' points.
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

    let (lo, hi) = mesh.bounds();
    let object_radius = 0.5 * (hi - lo).norm();
    // the close looks' rays, for the upright refinement
    let mut rays: Vec<SensorRay> = Vec::new();
    let mut sensors = Vec::with_capacity(config.rig.cameras.len());
    let mut estimates = Vec::new();
    let mut union = PointCloud::default();
    let mut last_failure: Option<PerceptionError> = None;
    let segment = |fg: &PointCloud, bg: &PointCloud| match segment_object(fg, Some(bg), &params) {
        Ok(c) => Ok(c),
        // nothing left after crop / table / background: the object is not seen by this sensor
        Err(PerceptError::Empty { .. } | PerceptError::TooFewPoints { .. }) => Ok(PointCloud::default()),
        Err(e) => Err(PerceptionError::from(e)),
    };
    // the first look of every sensor: (foreground points, object points)
    let mut first = Vec::with_capacity(config.rig.cameras.len());
    for (i, camera) in config.rig.cameras.iter().enumerate() {
        let bg = camera.capture(&background, &noise, frame_seed(seed, i, 0))?.cloud_world()?;
        let fg_frame = camera.capture(scene, &noise, frame_seed(seed, i, 1))?;
        let observed = segment(&fg_frame.cloud_world()?, &bg)?;
        first.push((fg_frame.len(), observed));
    }
    // Where the close look aims: of the first looks' object points (all sensors), the one with the most of them
    // within the object's radius. A few points of a small object stand together in both sensors; the table's
    // noise that survives background subtraction is scattered.
    let all: Vec<Point3<f64>> = first.iter().flat_map(|(_, o)| o.points().iter().copied()).collect();
    let aim = all.iter().max_by_key(|p| all.iter().filter(|q| (*q - *p).norm() <= object_radius).count()).map(|p| {
        let near: Vec<&Point3<f64>> = all.iter().filter(|q| (*q - p).norm() <= object_radius).collect();
        Point3::from(near.iter().map(|q| q.coords).sum::<Vector3<f64>>() / near.len() as f64)
    });
    for (i, (camera, (frame_points, mut observed))) in config.rig.cameras.iter().zip(first).enumerate() {
        if let Some(look) = &config.close_look
            && !observed.is_empty()
            && observed.len() < look.below
            && let Some(aim) = aim
        {
            // the second look: native resolution around what the first looks saw, `frames` frames (2, 3, ... of
            // this sensor: background and foreground in turn)
            let near = DepthCamera { intrinsics: look.intrinsics, ..camera.clone() };
            let radius = object_radius + look.margin;
            let eye = Point3::from(camera.t_world_camera.translation.vector);
            let mut again = PointCloud::default();
            let mut seen = Vec::new();
            // the background model: the mean of `background_frames` frames of the scene without the object (frames
            // 2, 3, ... of this sensor), as a robot builds one of a static table at leisure; the object's frames
            // follow
            let bg_frames = (0..look.background_frames.max(1) as u64)
                .map(|k| near.capture_region(&background, &noise, frame_seed(seed, i, 2 + k), &aim, radius))
                .collect::<Result<Vec<_>, _>>()?;
            let bg = mean_frame(&bg_frames).cloud_world()?;
            let first_fg = 2 + look.background_frames.max(1) as u64;
            for k in 0..look.frames.max(1) as u64 {
                let fg = near.capture_region(scene, &noise, frame_seed(seed, i, first_fg + k), &aim, radius)?;
                let cloud = segment(&fg.cloud_world()?, &bg)?;
                seen.extend(cloud.points().iter().filter_map(|p| SensorRay::towards(&eye, p)));
                if again.is_empty() {
                    again = cloud;
                }
            }
            if again.len() > observed.len() {
                observed = again;
                if observed.len() >= config.min_points {
                    rays.extend(seen);
                }
            }
        }
        let mut s = SensorEstimate {
            camera: camera.name.clone(),
            frame_points,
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
    if let Some(look) = &config.close_look
        && look.refine_upright
        && !rays.is_empty()
    {
        let model = RayModel {
            truncation: params.fitness_distance.max(3.0 * noise_sigma),
            sigma: noise_sigma,
            cutoff: params.background_distance,
        };
        let before = ray_cost(mesh, &rays, &best.t_world_object, &model);
        let refined_pose = refine_upright(mesh, &rays, &best.t_world_object, &model);
        if ray_cost(mesh, &rays, &refined_pose, &model) < before {
            let cloud = if union.is_empty() { None } else { Some(&union) };
            let (fitness, inlier_rmse) = cloud.map_or((best.fitness, best.inlier_rmse), |c| {
                let (f, r, _) = evaluate_registration(c, &model_tree, &refined_pose.inverse(), params.fitness_distance);
                (f, r)
            });
            best = tristar_percept::scene::PoseEstimate { t_world_object: refined_pose, fitness, inlier_rmse };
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

/// One measured range: the ray from a sensor's eye through an object point, and the range it measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorRay {
    /// The sensor's eye (world frame).
    pub origin: Point3<f64>,
    /// The unit direction of the ray (world frame).
    pub direction: Vector3<f64>,
    /// The measured range along it (m).
    pub range: f64,
}

impl SensorRay {
    /// The ray from `eye` through the measured point `p`; `None` when they coincide.
    pub fn towards(eye: &Point3<f64>, p: &Point3<f64>) -> Option<Self> {
        let d = p - eye;
        let range = d.norm();
        d.try_normalize(1e-9).map(|direction| Self { origin: *eye, direction, range })
    }
}

/// What the sensors and the segmentation do to a measured range, for [`ray_cost`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RayModel {
    /// Squared range errors are capped at this (m): a ray that misses the mesh, or meets it far from where it
    /// measured, costs this squared.
    pub truncation: f64,
    /// The sensors' range noise (standard deviation, m); 0 drops the correction below.
    pub sigma: f64,
    /// Background subtraction drops points within about this of the table (m, its height z = 0), so a surface
    /// standing only a few σ above it keeps the points whose noise lifted them and loses those it lowered.
    pub cutoff: f64,
}

/// How badly the mesh at `t_world_object` explains the measured rays: the negative log-likelihood (times 2σ²)
/// of the measured ranges under the pose. Per ray: the squared difference between the measured range and the
/// range at which the ray meets the mesh, capped at `model.truncation`² (a ray that misses the mesh costs the
/// cap), plus, for a Gaussian noise of `model.sigma` whose measurements below `model.cutoff` were dropped by the
/// segmentation, the log of the share kept (2σ² ln Φ(e_max / σ), with e_max the range error that would take the
/// point to the cutoff): without it, a screw head 12 mm high, 4 mm over the 8 mm cutoff, is fitted 0.3 mm too
/// high at 2 mm of noise. The sensors' noise is along their rays, so this compares ranges, not point sets.
pub fn ray_cost(
    mesh: &tristar_percept::TriangleMesh,
    rays: &[SensorRay],
    t_world_object: &Isometry3<f64>,
    model: &RayModel,
) -> f64 {
    let t_object_world = t_world_object.inverse();
    let cap = model.truncation * model.truncation;
    let sigma = model.sigma;
    rays.iter()
        .map(|r| {
            let o = t_object_world * r.origin;
            let d = t_object_world.rotation * r.direction;
            match mesh.first_hit(&o, &d, r.range + model.truncation) {
                Some((_, t)) => {
                    let e = r.range - t;
                    let kept = if sigma > 0.0 && r.direction.z < -1e-6 {
                        // the hit's height above the table, and the range error that takes it to the cutoff
                        let z = r.origin.z + r.direction.z * t;
                        let e_max = (z - model.cutoff) / -r.direction.z;
                        2.0 * sigma * sigma * ln_normal_cdf((e_max / sigma).max(-4.0))
                    } else {
                        0.0
                    };
                    (e * e).min(cap) + kept
                }
                None => cap,
            }
        })
        .sum()
}

/// ln Φ(x) of the standard normal distribution (Abramowitz and Stegun 7.1.26 for erfc, error below 1.5e-7).
fn ln_normal_cdf(x: f64) -> f64 {
    let z = -x / std::f64::consts::SQRT_2;
    let erfc = |z: f64| {
        let t = 1.0 / (1.0 + 0.327_591_1 * z.abs());
        let poly =
            t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        let e = poly * (-z * z).exp();
        if z >= 0.0 { e } else { 2.0 - e }
    };
    (0.5 * erfc(z)).max(1e-300).ln()
}

/// Refines the pose of an object that stands upright (its frame's z axis along world up; only x, y, z and the yaw
/// unknown: a manipulandum on the table, a screw in its hole) on measured rays, by [`ray_cost`]. Starts: the
/// given pose turned upright, and the object's top at the highest measured points over their centroid; from each,
/// every yaw at 3° steps is scored, the best few (at least 20° apart) are refined by a pattern search over
/// (x, y, z, yaw) down to 0.05 mm and 0.1°, and the lowest cost wins. A small feature that registration's
/// nearest-point matching cannot lock onto (a screw's slot, 1.5 mm deep) is then found by the rays that fall into
/// it. The yaw is found modulo the object's own symmetry: a slotted head gives the slot's direction, not its
/// sign.
pub fn refine_upright(
    mesh: &tristar_percept::TriangleMesh,
    rays: &[SensorRay],
    start: &Isometry3<f64>,
    model: &RayModel,
) -> Isometry3<f64> {
    use std::f64::consts::TAU;
    let pose = |x: &[f64; 4]| {
        Isometry3::from_parts(
            Vector3::new(x[0], x[1], x[2]).into(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), x[3]),
        )
    };
    let cost = |x: &[f64; 4]| ray_cost(mesh, rays, &pose(x), model);
    let x_axis = start.rotation * Vector3::x();
    let yaw0 = x_axis.y.atan2(x_axis.x);
    let t0 = start.translation.vector;
    let mut starts = vec![[t0.x, t0.y, t0.z]];
    let points: Vec<Point3<f64>> = rays.iter().map(|r| r.origin + r.direction * r.range).collect();
    if !points.is_empty() {
        let n = points.len() as f64;
        let c: Vector3<f64> = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
        let mut z: Vec<f64> = points.iter().map(|p| p.z).collect();
        z.sort_by(f64::total_cmp);
        let top = z[(z.len() * 9 / 10).min(z.len() - 1)];
        let (lo, hi) = mesh.bounds();
        let centre = nalgebra::center(&lo, &hi);
        // the bounding-box centre (any yaw: the shipped meshes are centred) under the centroid, the top at the top
        starts.push([c.x - centre.x, c.y - centre.y, top - hi.z]);
    }
    // pattern search over the coordinates `free` of x, from `step` down to `floor`
    let search = |x0: [f64; 4], step0: [f64; 4], free: usize| {
        let (mut c, mut x) = (cost(&x0), x0);
        let mut step = step0;
        let floor = [5e-5, 5e-5, 5e-5, 0.1f64.to_radians()];
        while (0..free).any(|k| step[k] >= floor[k]) {
            let mut moved = false;
            for k in 0..free {
                if step[k] < floor[k] {
                    continue;
                }
                for sign in [1.0, -1.0] {
                    let mut y = x;
                    y[k] += sign * step[k];
                    let cy = cost(&y);
                    if cy < c {
                        (c, x) = (cy, y);
                        moved = true;
                        break;
                    }
                }
            }
            if !moved {
                for s in &mut step {
                    *s *= 0.5;
                }
            }
        }
        (c, x)
    };
    // 1. the position (the yaw held): the head's top and rim fix it whatever the yaw of a small feature
    let position = starts
        .iter()
        .map(|s| search([s[0], s[1], s[2], yaw0], [1e-3, 1e-3, 5e-4, 0.0], 3))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, x)| x)
        .unwrap_or([t0.x, t0.y, t0.z, yaw0]);
    // 2. every yaw at 3° steps there; the best few, at least 20° apart, are the seeds
    let steps = (TAU / 3f64.to_radians()).round() as usize;
    let mut scored: Vec<(f64, [f64; 4])> = (0..steps)
        .map(|k| {
            let x = [position[0], position[1], position[2], yaw0 + k as f64 * TAU / steps as f64];
            (cost(&x), x)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut seeds: Vec<[f64; 4]> = Vec::new();
    for (_, x) in scored {
        let apart = seeds.iter().all(|k| {
            let d = (x[3] - k[3]).rem_euclid(TAU);
            d.min(TAU - d) >= 20f64.to_radians()
        });
        if apart {
            seeds.push(x);
        }
        if seeds.len() == 3 {
            break;
        }
    }
    // 3. all four coordinates from each seed; the lowest cost wins
    let best = seeds
        .into_iter()
        .map(|x| search(x, [5e-4, 5e-4, 2.5e-4, 1.5f64.to_radians()], 4))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, mut x)) = best else { return *start };
    // 4. the height again, on the rays that meet a face looking up (the head's top, the slot's floor) only: the
    // background subtraction keeps the points of a low side wall whose noise lifted them and drops those it
    // lowered, which biases a fit on the side walls upwards (by 0.2-0.4 mm at 2 mm of noise); the top stands
    // clear of it
    let at = pose(&x).inverse();
    let up: Vec<SensorRay> = rays
        .iter()
        .filter(|r| {
            mesh.cast_ray(&(at * r.origin), &(at.rotation * r.direction), r.range + model.truncation)
                .is_some_and(|h| h.normal.z.abs() > 0.9)
        })
        .copied()
        .collect();
    if up.len() >= 10 {
        let cost_up = |x: &[f64; 4]| ray_cost(mesh, &up, &pose(x), model);
        let (mut c, mut step) = (cost_up(&x), 2.5e-4);
        while step >= 1e-5 {
            let moved = [step, -step].into_iter().find_map(|d| {
                let mut y = x;
                y[2] += d;
                let cy = cost_up(&y);
                (cy < c).then_some((cy, y))
            });
            match moved {
                Some((cy, y)) => (c, x) = (cy, y),
                None => step *= 0.5,
            }
        }
    }
    pose(&x)
}

/// The pixel-by-pixel mean of frames of one camera (same pose and intrinsics): each pixel's point averaged over the
/// frames that measured it (points of one pixel lie on one ray, so this averages ranges). Empty for no frames.
fn mean_frame(frames: &[crate::sensor::DepthFrame]) -> crate::sensor::DepthFrame {
    use std::collections::BTreeMap;
    let Some(first) = frames.first() else {
        return crate::sensor::DepthFrame {
            camera: String::new(),
            t_world_camera: Isometry3::identity(),
            points_camera: Vec::new(),
            pixels: Vec::new(),
        };
    };
    let mut sum: BTreeMap<(u32, u32), (Vector3<f64>, usize)> = BTreeMap::new();
    for f in frames {
        for (p, px) in f.points_camera.iter().zip(&f.pixels) {
            let e = sum.entry((px[1], px[0])).or_insert((Vector3::zeros(), 0));
            e.0 += p.coords;
            e.1 += 1;
        }
    }
    let (pixels, points_camera) = sum.into_iter().map(|((v, u), (s, n))| ([u, v], Point3::from(s / n as f64))).unzip();
    crate::sensor::DepthFrame {
        camera: first.camera.clone(),
        t_world_camera: first.t_world_camera,
        points_camera,
        pixels,
    }
}
