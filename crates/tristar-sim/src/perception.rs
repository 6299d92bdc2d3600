//! Perception of an object's pose in a simulated [`Scene`]: perfect, or through the two simulated depth sensors and
//! tristar-percept's scene processing and pose estimation (paper 2.1.3, the pose-estimation paragraph).
//!
//! **Perfect** ([`PerceptionMode::Perfect`]) returns the true pose.
//!
//! **Sensors** ([`PerceptionMode::Sensors`]) does what the paper's pipeline does, per sensor of the
//! [`SensorRig`]:
//! 1. render the background (the scene without the object) and the foreground (with it), each frame with its own
//!    noise (`frame_seed`: frame 0 background, frame 1 foreground);
//! 2. crop to the workspace box, remove the table with RANSAC (2 mm, 1000 hypotheses), subtract the background
//!    (8 mm) and drop statistical outliers ([`tristar_percept::scene::segment_object`]);
//! 3. for a small object that a sensor sees with few points, look again at the sensor's native resolution around
//!    what the first looks saw ([`CloseLook`]), keeping that look's rays for the upright refinement;
//! 4. estimate the pose from the sensors' object clouds with
//!    [`tristar_percept::scene::estimate_pose_multi_start`]: upright multi-start ICP, the FPFH + RANSAC fallback,
//!    the upright-tie preference, the two-sensor rule, the refinement on the union of the sensors' points and the
//!    upright refinement on the close look's rays (see [`tristar_percept::scene::estimate`]).
//!
//! A sensor that sees fewer than [`PoseEstimationConfig::min_points`] object points gives no estimate; with none,
//! [`PerceptionError::NotSeen`] (or the registration error, when a sensor saw enough points but could not
//! register them).
//!
//! The estimate carries its error against the true pose ([`PoseError`]), for tests and reports only; nothing in
//! the pipeline reads the true pose except the renderer. Objects with symmetries have poses that no sensor can tell
//! apart ([`tristar_percept::scene::Symmetry`]); compare estimates modulo the object's symmetry.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_percept::PerceptError;
use tristar_percept::PointCloud;
use tristar_percept::bbox::Aabb;
use tristar_percept::scene::{
    Fusion, ObjectView, PoseEstimationConfig, PoseEstimationError, SceneParams, SensorRay, ViewEstimate,
    estimate_pose_multi_start, segment_object,
};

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
    /// Scene processing (workspace crop, plane and background distances, outliers) and pose estimation
    /// (fitness distance, model sample, the multi-start and its fallbacks, the two-sensor rule). `scene.seed` is
    /// overridden by the call's seed, `range_sigma` by the sensors' noise.
    pub estimation: PoseEstimationConfig,
    /// A second, closer look at a small object, whose rays feed the upright refinement
    /// ([`PoseEstimationConfig::refine_upright_on_rays`]); `None` turns it off.
    #[serde(default)]
    pub close_look: Option<CloseLook>,
}

/// A second look at an object that a sensor sees with few points, at the sensor's native resolution (the default
/// frames are decimated 3 x 3 for speed), over a region of interest around what the first look saw (the crop a
/// camera driver takes of its own image), whose rays feed an upright refinement of the pose
/// ([`tristar_percept::scene::refine_upright`]). A 16 mm screw head gives about 18 points per sensor in a default frame and a few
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
}

impl Default for CloseLook {
    fn default() -> Self {
        Self {
            below: 100,
            intrinsics: CameraIntrinsics::azure_kinect_nfov(1),
            margin: 0.03,
            frames: 3,
            background_frames: 16,
        }
    }
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            rig: SensorRig::default(),
            estimation: PoseEstimationConfig {
                scene: SceneParams {
                    workspace: Aabb { min: Point3::new(-0.4, -0.4, -0.03), max: Point3::new(0.4, 0.4, 0.4) },
                    fitness_distance: 0.004,
                    model_points: 4000,
                    // the simulated noise is Gaussian without flying pixels: a mild filter (3 SD, not percept's 2)
                    // keeps the silhouette points that fix a small object's orientation
                    outliers: Some((10, 3.0)),
                    ..SceneParams::default()
                },
                ..PoseEstimationConfig::default()
            },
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

/// The error of an estimate against the true pose (plain, without symmetry; see [`tristar_percept::scene::Symmetry`]).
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
    /// Its segmented object points (0 when segmentation left nothing), registered pose and failure.
    pub view: ViewEstimate,
}

/// An object pose as the simulation perceives it, with its error against the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerceivedPose {
    /// The object's name.
    pub object: String,
    /// Pose of the object's (mesh) frame in the world frame.
    pub t_world_object: Isometry3<f64>,
    /// Fitness of the pose (1 for perfect perception).
    pub fitness: f64,
    /// Inlier RMSE, m (0 for perfect perception).
    pub inlier_rmse: f64,
    /// How the sensors were combined (`None` for perfect perception: the true pose).
    pub fusion: Option<Fusion>,
    /// True when the fused pose was refined on both sensors' points or upright on the close look's rays (see
    /// [`tristar_percept::scene::MultiViewEstimate::refined`]).
    pub refined: bool,
    /// Per sensor (empty for perfect perception).
    pub sensors: Vec<SensorEstimate>,
    /// The error against the true pose, when the truth is known (always, in the simulation).
    pub error: Option<PoseError>,
}

/// Estimates the pose of object `object` (an index into `scene.objects`) with the default [`PerceptionConfig`].
pub fn estimate_pose(
    scene: &Scene,
    object: usize,
    mode: PerceptionMode,
    seed: u64,
) -> Result<PerceivedPose, PerceptionError> {
    estimate_pose_with(scene, object, mode, &PerceptionConfig::default(), seed)
}

/// Estimates the pose of object `object` (an index into `scene.objects`) with `config`: renders and segments each
/// sensor's frames, then calls [`estimate_pose_multi_start`]; the same inputs and seed give the same estimate.
pub fn estimate_pose_with(
    scene: &Scene,
    object: usize,
    mode: PerceptionMode,
    config: &PerceptionConfig,
    seed: u64,
) -> Result<PerceivedPose, PerceptionError> {
    let placed = scene
        .objects
        .get(object)
        .ok_or(PerceptionError::UnknownObject { index: object, count: scene.objects.len() })?;
    let truth = placed.t_world_object;
    let name = placed.name().to_string();
    let (noise_sigma, dropout) = match mode {
        PerceptionMode::Perfect => {
            return Ok(PerceivedPose {
                object: name,
                t_world_object: truth,
                fitness: 1.0,
                inlier_rmse: 0.0,
                fusion: None,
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
    let mut estimation = config.estimation.clone();
    estimation.scene.seed = seed;
    estimation.range_sigma = noise_sigma;
    let params = &estimation.scene;

    let (lo, hi) = mesh.bounds();
    let object_radius = 0.5 * (hi - lo).norm();
    let segment = |fg: &PointCloud, bg: &PointCloud| match segment_object(fg, Some(bg), params) {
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
    let mut views = Vec::with_capacity(first.len());
    let mut frame_points = Vec::with_capacity(first.len());
    for (i, (camera, (points, mut observed))) in config.rig.cameras.iter().zip(first).enumerate() {
        let mut rays = Vec::new();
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
                if observed.len() >= estimation.min_points {
                    rays = seen;
                }
            }
        }
        views.push(ObjectView { cloud: observed, rays });
        frame_points.push(points);
    }
    let estimate = estimate_pose_multi_start(&views, mesh, &estimation).map_err(|e| match e {
        PoseEstimationError::NotSeen { points_per_view, needed } => {
            PerceptionError::NotSeen { object: name.clone(), points_per_sensor: points_per_view, needed }
        }
        PoseEstimationError::Percept(e) => PerceptionError::Percept(e),
    })?;
    let sensors = config
        .rig
        .cameras
        .iter()
        .zip(frame_points)
        .zip(estimate.views)
        .map(|((camera, frame_points), view)| SensorEstimate { camera: camera.name.clone(), frame_points, view })
        .collect();
    let best = estimate.pose;
    Ok(PerceivedPose {
        object: name,
        t_world_object: best.t_world_object,
        fitness: best.fitness,
        inlier_rmse: best.inlier_rmse,
        fusion: Some(estimate.fusion),
        refined: estimate.refined,
        sensors,
        error: Some(PoseError::between(&best.t_world_object, &truth)),
    })
}

/// The estimation's own checks ([`PoseEstimationConfig::validate`]) and a rig with a camera, before any rendering.
fn validate(config: &PerceptionConfig) -> Result<(), PerceptionError> {
    config.estimation.validate().map_err(|e| match e {
        PerceptError::InvalidParameter { name, message } => PerceptionError::InvalidParameter { name, message },
        e => PerceptionError::Percept(e),
    })?;
    if config.rig.cameras.is_empty() {
        return Err(PerceptionError::InvalidParameter { name: "rig", message: "needs at least one camera".into() });
    }
    Ok(())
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
