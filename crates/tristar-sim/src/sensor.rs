//! Simulated depth sensors: pinhole depth cameras that ray-cast a [`Scene`] (the table slab and every object's mesh
//! at its pose) and return point clouds, with a depth-noise model.
//!
//! **Camera.** A pinhole camera with `width x height` pixels and horizontal / vertical fields of view
//! ([`CameraIntrinsics`]). The camera frame is the optical frame of depth cameras (Azure Kinect, OpenCV): z along the
//! viewing direction, x to the right of the image, y down. `t_world_camera` is the camera's pose in the world (table)
//! frame. Each pixel casts one ray through its centre. The defaults follow the Azure Kinect's NFOV unbinned depth
//! mode that the paper used (640 x 576 pixels, 75° x 65°, ranges 0.5-3.86 m), decimated 3 x 3 to 213 x 192 rays: from
//! the default placements a frame has about 20 k points, most of them on the table (the rest of the image looks
//! past the table's edge or at table closer than the 0.5 m minimum range, and gives no depth). At 0.6 m a pixel
//! then spans about 3.7 mm.
//!
//! **Scene.** The table is a finite axis-aligned slab whose top is the plane z = 0 ([`Table`]); objects are
//! [`SceneObject`] meshes at poses `t_world_object`. Rays are moved into each object's frame (the meshes are never
//! rebuilt) and cast with parry through [`TriangleMesh::cast_ray`]; a bounding sphere per object culls most rays.
//! The nearest hit within the camera's range wins; a ray that hits nothing gives no point, as a real sensor reports
//! no depth there.
//!
//! **Noise.** [`DepthNoise`]: the measured range is the true range plus Gaussian noise of standard deviation
//! `sigma` along the ray, and each valid pixel is dropped with probability `dropout`. The noise is drawn with
//! `rand_chacha` in pixel order after the (parallel) ray casting, so the same scene, camera and seed give the same
//! cloud bit for bit, whatever the thread count. Different frames of one scene should use different seeds, as a
//! real sensor's noise is independent from frame to frame (`frame_seed`).
//!
//! **Two sensors.** `SensorRig::two_sided` places two cameras on the two sides of the workspace (at y = ±0.45 m,
//! 0.40 m above the table, 0.10 m beyond the workspace centre, looking at the workspace centre), as the paper's two
//! Azure devices on the sides of the workspace; the robots stand at negative x and do not block them.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tristar_percept::camera::{Camera, PinholeIntrinsics};
use tristar_percept::depth::DepthImage;
use tristar_percept::{PerceptError, PointCloud, TriangleMesh};

use crate::world::SceneObject;

/// Why a sensor could not be built or could not render.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// A parameter is out of its range.
    #[error("sensor parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected.
        message: String,
    },
    /// A point-cloud operation failed.
    #[error(transparent)]
    Percept(#[from] PerceptError),
}

fn invalid(name: &'static str, message: impl Into<String>) -> SensorError {
    SensorError::InvalidParameter { name, message: message.into() }
}

/// The table: a finite axis-aligned slab in the world frame, its top at `max.z` (0 in the world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Lower corner of the slab, m.
    pub min: Point3<f64>,
    /// Upper corner of the slab (the top face is `z = max.z`), m.
    pub max: Point3<f64>,
}

impl Default for Table {
    /// A 1.2 m x 1.2 m table top, 4 cm thick, top at z = 0, reaching 0.75 m behind the workspace centre (under the
    /// robots) and 0.45 m beyond it.
    fn default() -> Self {
        Self { min: Point3::new(-0.75, -0.6, -0.04), max: Point3::new(0.45, 0.6, 0.0) }
    }
}

impl Table {
    /// The entry distance of the ray `origin + t * dir` (unit `dir`) into the slab, when `0 < t <= max_t`.
    pub fn cast_ray(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_t: f64) -> Option<f64> {
        let (mut t0, mut t1) = (0.0_f64, max_t);
        for k in 0..3 {
            if dir[k].abs() < 1e-15 {
                if origin[k] < self.min[k] || origin[k] > self.max[k] {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / dir[k];
            let (mut a, mut b) = ((self.min[k] - origin[k]) * inv, (self.max[k] - origin[k]) * inv);
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
        (t0 > 0.0).then_some(t0)
    }
}

/// An object placed in a scene.
#[derive(Debug, Clone)]
pub struct PlacedObject {
    /// The object (mesh in its own frame and sidecar); shared, since meshes are large.
    pub object: Arc<SceneObject>,
    /// Pose of the object's frame in the world frame.
    pub t_world_object: Isometry3<f64>,
}

impl PlacedObject {
    /// The object's name (from its sidecar).
    pub fn name(&self) -> &str {
        &self.object.spec.name
    }
}

/// What the sensors see: the table and the objects at their poses (world frame).
///
/// A minimal scene for rendering and perception; the rest of the world (robots, grasps) is not rendered.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// The table slab; `None` renders objects floating in empty space.
    pub table: Option<Table>,
    /// The objects.
    pub objects: Vec<PlacedObject>,
}

impl Scene {
    /// A scene with the default table and no object.
    pub fn with_table() -> Self {
        Self { table: Some(Table::default()), objects: Vec::new() }
    }

    /// Adds an object at `t_world_object`; returns its index.
    pub fn add(&mut self, object: Arc<SceneObject>, t_world_object: Isometry3<f64>) -> usize {
        self.objects.push(PlacedObject { object, t_world_object });
        self.objects.len() - 1
    }

    /// The index of the first object named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name() == name)
    }

    /// The same scene without object `index` (the background of that object). An index out of range gives the
    /// whole scene.
    pub fn without(&self, index: usize) -> Scene {
        let mut s = self.clone();
        if index < s.objects.len() {
            s.objects.remove(index);
        }
        s
    }
}

/// The pose of an object resting on the table top (z = 0) in its mesh frame's upright orientation, turned by `yaw`
/// about the world z axis, its frame's origin over `(x, y)` (the shipped meshes are centred on their bounding box):
/// the mesh's lowest vertex touches the table.
pub fn resting_pose(mesh: &TriangleMesh, x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
    let (lo, _) = mesh.bounds();
    Isometry3::from_parts(
        nalgebra::Translation3::new(x, y, -lo.z),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// Pinhole intrinsics of a depth camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    /// Image width, pixels (rays per row).
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, rad.
    pub fov_x: f64,
    /// Vertical field of view, rad.
    pub fov_y: f64,
    /// Nearest measurable range, m (closer hits give no point).
    pub min_range: f64,
    /// Farthest measurable range, m.
    pub max_range: f64,
}

impl CameraIntrinsics {
    /// The Azure Kinect's NFOV unbinned depth mode (640 x 576, 75° x 65°, 0.5-3.86 m) with its pixels decimated
    /// `decimation x decimation` (1 = full resolution). `decimation` 0 is taken as 1.
    pub fn azure_kinect_nfov(decimation: u32) -> Self {
        let d = decimation.max(1);
        Self {
            width: 640 / d,
            height: 576 / d,
            fov_x: 75f64.to_radians(),
            fov_y: 65f64.to_radians(),
            min_range: 0.5,
            max_range: 3.86,
        }
    }

    /// Checks the ranges of every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        if self.width == 0 || self.height == 0 {
            return Err(invalid("width/height", "must be at least 1 pixel"));
        }
        for (name, fov) in [("fov_x", self.fov_x), ("fov_y", self.fov_y)] {
            if !(fov.is_finite() && fov > 0.0 && fov < std::f64::consts::PI) {
                return Err(invalid(name, format!("must be in (0, pi) rad, got {fov}")));
            }
        }
        if !(self.min_range.is_finite() && self.min_range >= 0.0 && self.max_range.is_finite())
            || self.max_range <= self.min_range
        {
            return Err(invalid(
                "min_range/max_range",
                format!("need 0 <= min_range < max_range, got {} and {}", self.min_range, self.max_range),
            ));
        }
        Ok(())
    }

    /// The same camera as pinhole intrinsics, as a real sensor's calibration gives them: focal lengths from the
    /// fields of view, the principal point at the image centre (pixel centres at whole numbers), no distortion.
    pub fn pinhole(&self) -> PinholeIntrinsics {
        PinholeIntrinsics {
            width: self.width,
            height: self.height,
            fx: 0.5 * self.width as f64 / (0.5 * self.fov_x).tan(),
            fy: 0.5 * self.height as f64 / (0.5 * self.fov_y).tan(),
            cx: 0.5 * self.width as f64 - 0.5,
            cy: 0.5 * self.height as f64 - 0.5,
            distortion: None,
        }
    }

    /// The unit ray direction of pixel `(u, v)` (column, row) through its centre, camera frame.
    pub fn ray(&self, u: u32, v: u32) -> Vector3<f64> {
        let fx = 0.5 * self.width as f64 / (0.5 * self.fov_x).tan();
        let fy = 0.5 * self.height as f64 / (0.5 * self.fov_y).tan();
        let x = (u as f64 + 0.5 - 0.5 * self.width as f64) / fx;
        let y = (v as f64 + 0.5 - 0.5 * self.height as f64) / fy;
        Vector3::new(x, y, 1.0).normalize()
    }
}

impl Default for CameraIntrinsics {
    /// [`CameraIntrinsics::azure_kinect_nfov`] decimated 3 x 3: 213 x 192 rays.
    fn default() -> Self {
        Self::azure_kinect_nfov(3)
    }
}

/// The depth-noise model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DepthNoise {
    /// Standard deviation of the Gaussian range error along the ray, m (0 = exact depth).
    pub sigma: f64,
    /// Probability that a valid pixel gives no point, in [0, 1).
    pub dropout: f64,
}

impl DepthNoise {
    /// Exact depth, no dropout.
    pub const NONE: DepthNoise = DepthNoise { sigma: 0.0, dropout: 0.0 };

    /// Gaussian range noise of `sigma` metres, no dropout.
    pub fn gaussian(sigma: f64) -> Self {
        Self { sigma, dropout: 0.0 }
    }

    /// Checks the ranges of the fields.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(invalid("sigma", format!("must be finite and >= 0 m, got {}", self.sigma)));
        }
        if !(self.dropout.is_finite() && (0.0..1.0).contains(&self.dropout)) {
            return Err(invalid("dropout", format!("must be in [0, 1), got {}", self.dropout)));
        }
        Ok(())
    }
}

/// A simulated depth camera: intrinsics and pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthCamera {
    /// A name for reports ("left", "right").
    pub name: String,
    /// Resolution, field of view and range.
    pub intrinsics: CameraIntrinsics,
    /// Pose of the camera's optical frame (z forward, x right, y down) in the world frame.
    pub t_world_camera: Isometry3<f64>,
}

impl DepthCamera {
    /// A camera at `eye` looking at `target` with the image's "up" toward world +z. Fails when the eye and target
    /// coincide, when the view is vertical (up is then undefined), or on invalid intrinsics.
    pub fn look_at(
        name: impl Into<String>,
        eye: Point3<f64>,
        target: Point3<f64>,
        intrinsics: CameraIntrinsics,
    ) -> Result<Self, SensorError> {
        intrinsics.validate()?;
        let z = (target - eye).try_normalize(1e-9).ok_or_else(|| invalid("target", "coincides with the eye"))?;
        let down = -Vector3::z();
        let y = (down - z * z.dot(&down))
            .try_normalize(1e-6)
            .ok_or_else(|| invalid("target", "the view direction is vertical; image up is undefined"))?;
        let x = y.cross(&z);
        let r = Rotation3::from_basis_unchecked(&[x, y, z]);
        Ok(Self {
            name: name.into(),
            intrinsics,
            t_world_camera: Isometry3::from_parts(eye.coords.into(), UnitQuaternion::from_rotation_matrix(&r)),
        })
    }

    /// The camera as a real one is described: [`CameraIntrinsics::pinhole`] and the pose.
    pub fn calibration(&self) -> Camera {
        Camera::new(self.intrinsics.pinhole(), self.t_world_camera)
    }

    /// `frame` (taken by this camera) as the depth image a real sensor gives: per pixel the depth along the optical
    /// axis, `NaN` where nothing was measured. Written with [`tristar_percept::depth::write_depth_png`] and
    /// [`DepthCamera::calibration`], it reads back as a real camera's view does.
    pub fn depth_image(&self, frame: &DepthFrame) -> Result<DepthImage, SensorError> {
        let k = &self.intrinsics;
        if frame.camera != self.name {
            return Err(invalid("frame", format!("taken by `{}`, not by `{}`", frame.camera, self.name)));
        }
        let mut depth = vec![f32::NAN; k.width as usize * k.height as usize];
        for ([u, v], p) in frame.pixels.iter().zip(&frame.points_camera) {
            let cell = depth
                .get_mut(*v as usize * k.width as usize + *u as usize)
                .filter(|_| *u < k.width && *v < k.height)
                .ok_or_else(|| invalid("frame", format!("pixel ({u}, {v}) is outside {} x {}", k.width, k.height)))?;
            *cell = p.z as f32;
        }
        Ok(DepthImage::new(k.width, k.height, depth)?)
    }

    /// Renders `scene` with `noise`, seeded by `seed`. Pixels are visited row by row; the frame keeps, for each
    /// pixel that measured a depth, its point in the camera frame.
    pub fn capture(&self, scene: &Scene, noise: &DepthNoise, seed: u64) -> Result<DepthFrame, SensorError> {
        self.capture_in(scene, noise, seed, None)
    }

    /// As [`DepthCamera::capture`], keeping only the pixels whose ray passes within `radius` of `centre` (world
    /// frame): a region of interest, as a camera's crop of its own image. The pixels kept measure what they would
    /// in a whole frame; the noise is drawn over the kept pixels only, in pixel order.
    pub fn capture_region(
        &self,
        scene: &Scene,
        noise: &DepthNoise,
        seed: u64,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Result<DepthFrame, SensorError> {
        if !(radius.is_finite() && radius > 0.0 && centre.coords.iter().all(|c| c.is_finite())) {
            return Err(invalid("region", format!("needs a finite centre and a radius > 0 m, got {radius}")));
        }
        self.capture_in(scene, noise, seed, Some((*centre, radius)))
    }

    fn capture_in(
        &self,
        scene: &Scene,
        noise: &DepthNoise,
        seed: u64,
        region: Option<(Point3<f64>, f64)>,
    ) -> Result<DepthFrame, SensorError> {
        self.intrinsics.validate()?;
        noise.validate()?;
        let k = self.intrinsics;
        let t_world_camera = self.t_world_camera;
        let eye = Point3::from(t_world_camera.translation.vector);
        // per object: the camera eye in the object frame, and a world bounding sphere for culling
        let objects: Vec<(&TriangleMesh, Isometry3<f64>, Point3<f64>, f64)> = scene
            .objects
            .iter()
            .map(|o| {
                let (lo, hi) = o.object.mesh.bounds();
                let centre = nalgebra::center(&lo, &hi);
                let radius = 0.5 * (hi - lo).norm() + 1e-6;
                (&o.object.mesh, o.t_world_object.inverse(), o.t_world_object * centre, radius)
            })
            .collect();
        let n = (k.width as usize) * (k.height as usize);
        let ranges: Vec<Option<f64>> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let (u, v) = ((i % k.width as usize) as u32, (i / k.width as usize) as u32);
                let d_cam = k.ray(u, v);
                let d = t_world_camera.rotation * d_cam;
                if let Some((c, r)) = &region {
                    let oc = c - eye;
                    let along = oc.dot(&d);
                    if along + r < 0.0 || (oc - d * along).norm_squared() > r * r {
                        return None;
                    }
                }
                let mut best = k.max_range;
                let mut hit = false;
                if let Some(t) = scene.table.as_ref().and_then(|tb| tb.cast_ray(&eye, &d, best)) {
                    best = t;
                    hit = true;
                }
                for (mesh, t_object_world, c, r) in &objects {
                    // ray-sphere cull: the closest approach of the ray to the sphere centre
                    let oc = c - eye;
                    let along = oc.dot(&d);
                    if along + r < 0.0 || along - r > best || (oc - d * along).norm_squared() > r * r {
                        continue;
                    }
                    let o = t_object_world * eye;
                    let dl = t_object_world.rotation * d;
                    if let Some(h) = mesh.cast_ray(&o, &dl, best)
                        && h.distance > 0.0
                        && h.distance < best
                    {
                        best = h.distance;
                        hit = true;
                    }
                }
                (hit && best >= k.min_range).then_some(best)
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut points_camera = Vec::new();
        let mut pixels = Vec::new();
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = *r else { continue };
            let drop = noise.dropout > 0.0 && rng.random::<f64>() < noise.dropout;
            let e = if noise.sigma > 0.0 { noise.sigma * standard_normal(&mut rng) } else { 0.0 };
            let r = r + e;
            if drop || r < k.min_range || r > k.max_range {
                continue;
            }
            let (u, v) = ((i % k.width as usize) as u32, (i / k.width as usize) as u32);
            points_camera.push(Point3::from(k.ray(u, v) * r));
            pixels.push([u, v]);
        }
        Ok(DepthFrame { camera: self.name.clone(), t_world_camera, points_camera, pixels })
    }
}

/// A standard normal deviate (Box-Muller, one of the pair).
fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // in (0, 1]
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A seed for frame `frame` of sensor `sensor` derived from a run seed (SplitMix64 mixing), so that every frame
/// has its own independent noise.
pub(crate) fn frame_seed(seed: u64, sensor: usize, frame: u64) -> u64 {
    let mut z = seed ^ (sensor as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ frame.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One rendered depth frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthFrame {
    /// The camera's name.
    pub camera: String,
    /// The camera's pose when the frame was taken.
    pub t_world_camera: Isometry3<f64>,
    /// The measured points, camera frame, in pixel order.
    pub points_camera: Vec<Point3<f64>>,
    /// The pixel `[u, v]` (column, row) of each point.
    pub pixels: Vec<[u32; 2]>,
}

impl DepthFrame {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points_camera.len()
    }

    /// True when no pixel measured a depth.
    pub fn is_empty(&self) -> bool {
        self.points_camera.is_empty()
    }

    /// The points in the camera frame.
    pub fn cloud_camera(&self) -> Result<PointCloud, SensorError> {
        Ok(PointCloud::new(self.points_camera.clone())?)
    }

    /// The points in the world frame.
    pub fn cloud_world(&self) -> Result<PointCloud, SensorError> {
        Ok(PointCloud::new(self.points_camera.iter().map(|p| self.t_world_camera * p).collect())?)
    }
}

/// The depth cameras watching the workspace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorRig {
    /// The cameras.
    pub cameras: Vec<DepthCamera>,
}

impl SensorRig {
    /// Two cameras on the two sides of the workspace: eyes at (0.10, ±0.45, 0.40) m looking at (0, 0, 0.02) m,
    /// about 0.61 m away (beyond the Azure Kinect's 0.5 m minimum range), 40° down.
    pub(crate) fn two_sided(intrinsics: CameraIntrinsics) -> Result<Self, SensorError> {
        let target = Point3::new(0.0, 0.0, 0.02);
        Ok(Self {
            cameras: vec![
                DepthCamera::look_at("left", Point3::new(0.10, 0.45, 0.40), target, intrinsics)?,
                DepthCamera::look_at("right", Point3::new(0.10, -0.45, 0.40), target, intrinsics)?,
            ],
        })
    }

    /// Every camera's frame of `scene`; camera `i` uses `frame_seed``(seed, i, frame)`.
    pub fn capture(
        &self,
        scene: &Scene,
        noise: &DepthNoise,
        seed: u64,
        frame: u64,
    ) -> Result<Vec<DepthFrame>, SensorError> {
        self.cameras.iter().enumerate().map(|(i, c)| c.capture(scene, noise, frame_seed(seed, i, frame))).collect()
    }
}

impl Default for SensorRig {
    /// `SensorRig::two_sided` with the default intrinsics.
    fn default() -> Self {
        Self::two_sided(CameraIntrinsics::default()).expect("the default intrinsics and placements are valid")
    }
}
