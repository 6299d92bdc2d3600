//! Simulated tool scanning (paper 2.1.3): the tool held in the gripper, the wrist turned through a series of views
//! in front of a depth sensor, each view cleaned, the views merged, the wrist axis refined, a second scan with the
//! tool regrasped registered onto the first, and the merged cloud turned into a mesh; then the mesh is measured
//! against the tool's true mesh.
//!
//! **Set-up.** The end effector is held at `t_world_ee0`, 0.55 m above the table, its z axis (the wrist's
//! axis) horizontal along world +x. The tool is held with its handle axis (the tool's z) along the wrist axis, so
//! turning the wrist shows the tool all round. The gripper is boxes in the end-effector frame that the sensor sees
//! too: the wrist link, the palm (to z = 0.11 m) and two fingers closing along the end-effector's y on the 45 mm
//! of the tool beyond the palm. **Scan a** holds the tool by its handle end; **scan b** holds it by the other end
//! (turned end for end and rolled 90° about the handle), so what the fingers and the palm hid in one scan is in
//! view in the other.
//!
//! **Sensor.** One Azure-Kinect-like depth camera ([`crate::sensor::DepthCamera`]) looks at the tool's centre from
//! the side, 25° towards the tool's far end and 20° from above, far enough that every point of the tool is beyond
//! the 0.5 m minimum range. Only the window of pixels that can see the tool is cast (the NFOV pixel pitch,
//! decimated by [`ScanParams::decimation`]), with Gaussian depth noise. The table is in the scene.
//!
//! **Calibration error.** A real wrist does not turn exactly about the axis its kinematic model says. The views are
//! rendered turning about a *true* axis tilted by [`ScanParams::axis_tilt_deg`] and shifted by
//! [`ScanParams::axis_offset_mm`] (in seeded directions) from the *reported* one, and the pipeline only knows the
//! reported poses; the bounding-box refinement of `tristar_percept::scanning` has to recover the truth.
//!
//! **Pipeline** (tristar-percept): `clean_view` (crop to a box around the end effector, drop the gripper boxes grown
//! by a margin, statistical outliers, normals towards the camera) → `axis_from_poses` → `refine_rotation_axis`
//! (SQP) → `merge_with_axis` → voxel thinning → `register_scans` (FPFH + RANSAC + ICP) → `reconstruct`
//! (Poisson-disk 5,000, ball pivoting, Taubin, hole filling, minimum-box frame).
//!
//! **Measure.** The final mesh is brought into the tool's frame through the known grasp of scan a (the simulation
//! knows it; a real set-up would not need to) and compared with the true mesh: Chamfer (symmetric mean surface
//! distance) and Hausdorff distance, mm (`tristar_percept::distance`).

mod cache;
pub mod study;

pub use cache::scan_object_cached;
pub(crate) use cache::scanned_model;

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tristar_percept::bbox::{Aabb, Obb};
use tristar_percept::distance::surface_distance;
use tristar_percept::filter::voxel_down_sample;
use tristar_percept::reconstruction::{ReconstructParams, reconstruct};
use tristar_percept::registration::{GlobalParams, pose_error};
use tristar_percept::scanning::{
    AxisRefineParams, RotationAxis, ScanView, ViewCleaning, axis_from_poses, clean_view, merge_with_axis,
    refine_rotation_axis, register_scans,
};
use tristar_percept::{PerceptError, PointCloud, TriangleMesh};

use crate::Shipped;
use crate::Task;
use crate::sensor::{CameraIntrinsics, DepthCamera, DepthNoise, Scene, SensorError, Table, frame_seed};
use crate::world::{ObjectError, SceneObject};
use tristar_skill::object::{Kind, ObjectSpec, Role, SPEC_VERSION};

/// Why a scan failed.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
    /// The tool could not be loaded.
    #[error(transparent)]
    World(#[from] ObjectError),
    /// The sensor could not render.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// A step of the perception pipeline failed.
    #[error("scanning `{tool}`: {step}: {source}")]
    Percept {
        /// The tool.
        tool: String,
        /// The step.
        step: &'static str,
        /// Why.
        #[source]
        source: PerceptError,
    },
    /// A parameter is out of range.
    #[error("scan parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected.
        message: String,
    },
    /// The objects directory could not be listed.
    #[error("{0}")]
    Listing(String),
}

/// Settings of a simulated scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanParams {
    /// Views per scan, evenly over one wrist turn (the authors' code: 24 steps of 15°).
    pub views: usize,
    /// Pixel decimation of the NFOV sensor (1 = full resolution, 1.8 mm per pixel at 0.75 m).
    pub decimation: u32,
    /// Depth noise.
    pub noise: DepthNoise,
    /// Angle between the reported and the true wrist axis, degrees.
    pub axis_tilt_deg: f64,
    /// Distance between the reported and the true wrist axis at the wrist, mm.
    pub axis_offset_mm: f64,
    /// Refine the axis (false: merge with the reported poses).
    pub refine_axis: bool,
    /// The axis refinement.
    pub refine: AxisRefineParams,
    /// Margin around the gripper's boxes when cropping, m.
    pub gripper_margin: f64,
    /// Voxel size the merged scans are thinned to before registration and meshing, m.
    pub merge_voxel: f64,
    /// Voxel size of the scan-to-scan registration's features, m.
    pub registration_voxel: f64,
    /// The mesh post-processing.
    pub reconstruct: ReconstructParams,
    /// Area-uniform samples per surface for the Chamfer and Hausdorff distances.
    pub metric_samples: usize,
    /// Seed of the noise, the calibration error's directions and RANSAC.
    pub seed: u64,
}

impl Default for ScanParams {
    fn default() -> Self {
        Self {
            views: 24,
            decimation: 2,
            noise: DepthNoise::gaussian(0.001),
            axis_tilt_deg: 0.5,
            axis_offset_mm: 2.0,
            refine_axis: true,
            refine: AxisRefineParams::default(),
            gripper_margin: 0.004,
            merge_voxel: 0.0015,
            registration_voxel: 0.005,
            reconstruct: ReconstructParams::default(),
            metric_samples: 20_000,
            seed: 1,
        }
    }
}

impl ScanParams {
    /// Checks the ranges of the fields (a scan checks them first).
    pub fn validate(&self) -> Result<(), ScanError> {
        let bad = |name: &'static str, message: String| Err(ScanError::InvalidParameter { name, message });
        if self.views < 3 {
            return bad("views", format!("need at least 3, got {}", self.views));
        }
        if self.decimation == 0 {
            return bad("decimation", "must be at least 1".into());
        }
        for (name, v) in [
            ("axis_tilt_deg", self.axis_tilt_deg),
            ("axis_offset_mm", self.axis_offset_mm),
            ("gripper_margin", self.gripper_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, format!("must be finite and >= 0, got {v}"));
            }
        }
        for (name, v) in [("merge_voxel", self.merge_voxel), ("registration_voxel", self.registration_voxel)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("must be finite and > 0, got {v}"));
            }
        }
        if self.metric_samples == 0 {
            return bad("metric_samples", "must be at least 1".into());
        }
        self.noise.validate()?;
        Ok(())
    }
}

/// What one scan of one grasp gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspScan {
    /// Points in all views after cleaning.
    pub points: usize,
    /// Angle between the reported and the true axis, degrees.
    pub axis_error_reported_deg: f64,
    /// Distance between them at the tool's centre, mm.
    pub axis_offset_reported_mm: f64,
    /// Angle between the refined and the true axis, degrees.
    pub axis_error_refined_deg: f64,
    /// Distance between them at the tool's centre, mm.
    pub axis_offset_refined_mm: f64,
    /// The refinement's objective at the reported and the refined axis, mm (see `AxisRefinement::cost`).
    pub axis_cost_mm: (f64, f64),
}

/// The result of scanning one tool.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScanReport {
    /// The tool's name.
    pub tool: String,
    /// The reconstructed mesh, in its minimum-bounding-box frame (centred, realigned), as the paper keeps it.
    pub mesh: TriangleMesh,
    /// Pose of the mesh's frame in the tool's true frame (through scan a's known grasp): put the mesh there to
    /// compare it with the true model.
    pub t_tool_mesh: Isometry3<f64>,
    /// Chamfer distance to the true mesh (symmetric mean surface distance), mm.
    pub chamfer_mm: f64,
    /// Hausdorff distance to the true mesh, mm.
    pub hausdorff_mm: f64,
    /// Mean distance from the scanned surface to the true one, mm.
    pub scan_to_true_mm: f64,
    /// Mean distance from the true surface to the scanned one (what is missing shows here), mm.
    pub true_to_scan_mm: f64,
    /// The two scans (a: held by the handle end; b: regrasped by the other end).
    pub scans: [GraspScan; 2],
    /// Error of the scan-b-to-scan-a registration against the truth: rotation (deg), translation (mm).
    pub registration_error: (f64, f64),
    /// The registration's fitness.
    pub registration_fitness: f64,
    /// Points of the merged, thinned cloud that was meshed.
    pub merged_points: usize,
    /// Faces ball pivoting made, holes filled, and whether the final mesh is closed.
    pub pivoted_faces: usize,
    /// Holes the filling closed.
    pub holes_filled: usize,
    /// True when the final mesh is closed and consistently oriented.
    pub closed: bool,
    /// Volume of the scanned mesh over the true one.
    pub volume_ratio: f64,
}

/// The gripper's boxes in the end-effector frame, for fingers whose inner faces are `half_gap` from the axis.
fn gripper_boxes(half_gap: f64) -> Vec<Obb> {
    let b =
        |c: Vector3<f64>, h: Vector3<f64>| Obb { t_world_box: Isometry3::from(Translation3::from(c)), half_extents: h };
    let finger_t = 0.006;
    vec![
        // wrist link
        b(Vector3::new(0.0, 0.0, -0.05), Vector3::new(0.04, 0.04, 0.05)),
        // palm
        b(Vector3::new(0.0, 0.0, 0.055), Vector3::new(0.045, (half_gap + 2.0 * finger_t).max(0.035), 0.055)),
        // fingers, 45 mm long, closing along y
        b(Vector3::new(0.0, half_gap + finger_t, 0.1325), Vector3::new(0.011, finger_t, 0.0225)),
        b(Vector3::new(0.0, -(half_gap + finger_t), 0.1325), Vector3::new(0.011, finger_t, 0.0225)),
    ]
}

const PALM_TOP: f64 = 0.11;
const FINGER_END: f64 = 0.155;

fn boxes_to_mesh(boxes: &[Obb]) -> Result<TriangleMesh, PerceptError> {
    let parts: Vec<(Point3<f64>, Vector3<f64>)> = boxes.iter().map(|b| (b.center(), b.half_extents * 2.0)).collect();
    tristar_percept::shapes::boxes_mesh(&parts)
}

/// The grasp of scan a (`flipped = false`: the handle end between the fingers, the tool's z along the wrist axis)
/// or scan b (end for end and rolled 90°): `t_ee_tool`.
pub(crate) fn scan_grasp(mesh: &TriangleMesh, flipped: bool) -> Isometry3<f64> {
    let r = if flipped {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    } else {
        UnitQuaternion::identity()
    };
    let (lo, hi) = mesh.bounds();
    // the end that goes between the fingers, and the centre of its 45 mm section
    let end_z = if flipped { hi.z } else { lo.z };
    let band: Vec<&Point3<f64>> =
        mesh.vertices().iter().filter(|p| if flipped { p.z > hi.z - 0.045 } else { p.z < lo.z + 0.045 }).collect();
    let (mut bl, mut bh) = (Point3::new(f64::MAX, f64::MAX, 0.0), Point3::new(f64::MIN, f64::MIN, 0.0));
    for p in &band {
        bl = bl.inf(p);
        bh = bh.sup(p);
    }
    let c = if band.is_empty() { Point3::origin() } else { nalgebra::center(&bl, &bh) };
    let anchor = Point3::new(c.x, c.y, end_z);
    // rotated anchor lands on the axis, 2 mm above the palm
    let t = Vector3::new(0.0, 0.0, PALM_TOP + 0.002) - r * anchor.coords;
    Isometry3::from_parts(Translation3::from(t), r)
}

/// Half the width (along the end-effector's y) of the tool where the fingers close, from its vertices.
fn finger_half_gap(mesh: &TriangleMesh, t_ee_tool: &Isometry3<f64>) -> f64 {
    mesh.vertices()
        .iter()
        .map(|p| t_ee_tool * p)
        .filter(|q| q.z > PALM_TOP && q.z < FINGER_END)
        .map(|q| q.y.abs())
        .fold(0.004, f64::max)
        + 0.0005
}

fn unit_perpendicular(axis: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let a = axis.normalize();
    let helper = if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = a.cross(&helper).normalize();
    let v = a.cross(&u);
    u * angle.cos() + v * angle.sin()
}

struct Rig {
    t_world_ee0: Isometry3<f64>,
    reported: RotationAxis,
    truth: RotationAxis,
}

fn rig(params: &ScanParams, scan: u64) -> Rig {
    // the end effector: origin 0.55 m up, z (wrist axis) along world +x, x up
    let r = Rotation3::from_basis_unchecked(&[Vector3::z(), -Vector3::y(), Vector3::x()]);
    let t_world_ee0 =
        Isometry3::from_parts(Translation3::new(0.05, 0.0, 0.55), UnitQuaternion::from_rotation_matrix(&r));
    let origin = Point3::from(t_world_ee0.translation.vector);
    let dir = Vector3::x();
    let reported = RotationAxis { point: origin, direction: Unit::new_normalize(dir) };
    let mut rng = ChaCha8Rng::seed_from_u64(frame_seed(params.seed, 7, scan));
    let tilt_about = unit_perpendicular(&dir, rng.random::<f64>() * std::f64::consts::TAU);
    let shift = unit_perpendicular(&dir, rng.random::<f64>() * std::f64::consts::TAU);
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(tilt_about), params.axis_tilt_deg.to_radians());
    let truth = RotationAxis {
        point: origin + shift * (params.axis_offset_mm * 1e-3),
        direction: Unit::new_normalize(q * dir),
    };
    Rig { t_world_ee0, reported, truth }
}

/// The depth camera for a tool whose centre is at `target` and whose scene fits a sphere of `radius` about it:
/// only the window of the NFOV image that can see that sphere, at the sensor's pixel pitch over `decimation`.
fn scan_camera(target: &Point3<f64>, radius: f64, decimation: u32) -> Result<DepthCamera, SensorError> {
    let nfov = CameraIntrinsics::azure_kinect_nfov(1);
    let fx = 0.5 * nfov.width as f64 / (0.5 * nfov.fov_x).tan();
    let dist = nfov.min_range + radius + 0.02;
    let (b, g) = (25f64.to_radians(), 20f64.to_radians());
    let dir = Vector3::new(b.sin(), -b.cos() * g.cos(), b.cos() * g.sin()).normalize();
    let eye = target + dir * dist;
    let half_tan = radius / (dist * dist - radius * radius).sqrt();
    let px = ((2.0 * half_tan * fx / decimation as f64).ceil() as u32).max(8);
    let intr = CameraIntrinsics {
        width: px,
        height: px,
        fov_x: 2.0 * half_tan.atan(),
        fov_y: 2.0 * half_tan.atan(),
        min_range: nfov.min_range,
        max_range: nfov.max_range,
    };
    DepthCamera::look_at("scanner", eye, *target, intr)
}

fn gripper_object(boxes: &[Obb]) -> Result<SceneObject, PerceptError> {
    Ok(SceneObject {
        mesh: boxes_to_mesh(boxes)?,
        spec: ObjectSpec {
            version: SPEC_VERSION,
            name: "gripper".into(),
            role: Role::Tool,
            task: Task::Knocking,
            kind: Kind::Source,
            units: "m".into(),
            description: "the scanning gripper: wrist, palm and two fingers".into(),
            features: Vec::new(),
            material: None,
        },
        mesh_file: None,
    })
}

/// The wrist angle of the first view (the scan starts at 0).
fn views_angle0(_params: &ScanParams) -> f64 {
    0.0
}

pub(crate) struct OneScan {
    /// merged cloud, end-effector frame of the first view
    pub(crate) cloud: PointCloud,
    pub(crate) summary: GraspScan,
}

/// The steps of a scan, for progress reports: `2 · views` rendered and cleaned views (scan a, then b), then the
/// registration, the reconstruction and the measurement.
pub fn scan_steps(params: &ScanParams) -> usize {
    2 * params.views + 3
}

/// Called after each step of a scan with (steps done, steps in all, what was done).
pub(crate) type ScanProgress<'a> = &'a (dyn Fn(usize, usize, &'static str) + Sync);

pub(crate) fn run_scan(
    tool: &Arc<SceneObject>,
    t_ee_tool: &Isometry3<f64>,
    params: &ScanParams,
    scan: u64,
    progress: ScanProgress,
) -> Result<OneScan, ScanError> {
    let name = tool.spec.name.clone();
    let pe = |step: &'static str| {
        let name = name.clone();
        move |source: PerceptError| ScanError::Percept { tool: name.clone(), step, source }
    };
    let rig = rig(params, scan);
    let boxes = gripper_boxes(finger_half_gap(&tool.mesh, t_ee_tool));
    let gripper = Arc::new(gripper_object(&boxes).map_err(pe("gripper model"))?);
    let (lo, hi) = tool.mesh.bounds();
    let centre_tool = nalgebra::center(&lo, &hi);
    let centre_ee = t_ee_tool * centre_tool;
    let target = rig.t_world_ee0 * centre_ee;
    // a sphere about the tool's centre holding the tool and the fingers, whatever the wrist angle
    let radius = 0.5 * (hi - lo).norm().max(2.0 * (centre_ee.z - PALM_TOP + 0.01).abs()) + 0.01;
    let camera = scan_camera(&target, radius, params.decimation)?;
    let eye = Point3::from(camera.t_world_camera.translation.vector);
    let cleaning = ViewCleaning {
        keep: Aabb { min: Point3::new(-0.3, -0.3, 0.0), max: Point3::new(0.3, 0.3, 0.5) },
        gripper: boxes,
        gripper_margin: params.gripper_margin,
        outliers: Some((12, 2.5)),
        normal_k: 12,
    };
    let mut raws = Vec::with_capacity(params.views);
    let mut views = Vec::with_capacity(params.views);
    for i in 0..params.views {
        let angle = i as f64 * std::f64::consts::TAU / params.views as f64;
        let t_world_ee_true = rig.truth.motion(angle) * rig.t_world_ee0;
        let t_world_ee_reported = rig.reported.motion(angle) * rig.t_world_ee0;
        let mut scene = Scene { table: Some(Table::default()), objects: Vec::new() };
        scene.add(tool.clone(), t_world_ee_true * t_ee_tool);
        scene.add(gripper.clone(), t_world_ee_true);
        let frame = camera.capture(&scene, &params.noise, frame_seed(params.seed, scan as usize, i as u64))?;
        let raw = frame.cloud_world()?;
        let cloud = clean_view(&raw, &t_world_ee_reported, &eye, &cleaning).map_err(pe("cleaning a view"))?;
        views.push(ScanView { cloud, t_world_ee: t_world_ee_reported, angle });
        raws.push(raw);
        progress(scan as usize * params.views + i + 1, scan_steps(params), "views");
    }
    let points = views.iter().map(|v| v.cloud.len()).sum();
    let nominal = axis_from_poses(&views).map_err(pe("axis from poses"))?;
    let (axis, cost) = if params.refine_axis {
        // what the reported poses let through of the gripper turns with the tool, so it does not bias the axis
        let r = refine_rotation_axis(&views, &nominal, &params.refine).map_err(pe("axis refinement"))?;
        // clean the frames again where the refined axis puts the gripper
        for (v, raw) in views.iter_mut().zip(&raws) {
            let t_world_ee = r.axis.motion(v.angle - views_angle0(params)) * rig.t_world_ee0;
            v.cloud = clean_view(raw, &t_world_ee, &eye, &cleaning).map_err(pe("cleaning a view"))?;
        }
        (r.axis, (r.initial_cost, r.cost))
    } else {
        let c = tristar_percept::scanning::bbox_discrepancy(&views, &nominal, 2);
        (nominal, (c, c))
    };
    let merged = merge_with_axis(&views, &axis).map_err(pe("merging views"))?;
    let cloud = voxel_down_sample(&merged, params.merge_voxel).map_err(pe("thinning the merged scan"))?;
    let (a_rep, o_rep) = rig.truth.difference(&nominal, &target);
    let (a_ref, o_ref) = rig.truth.difference(&axis, &target);
    Ok(OneScan {
        cloud,
        summary: GraspScan {
            points,
            axis_error_reported_deg: a_rep.to_degrees(),
            axis_offset_reported_mm: o_rep * 1e3,
            axis_error_refined_deg: a_ref.to_degrees(),
            axis_offset_refined_mm: o_ref * 1e3,
            axis_cost_mm: (cost.0 * 1e3, cost.1 * 1e3),
        },
    })
}

/// Scans `tool` (two grasps), reconstructs its mesh and measures it against the true mesh. Deterministic for
/// `params.seed`.
pub(crate) fn scan_object(tool: &SceneObject, params: &ScanParams) -> Result<ScanReport, ScanError> {
    scan_object_with_progress(tool, params, &|_, _, _| {})
}

/// `scan_object`, calling `progress` after each of its [`scan_steps`] steps (from the calling thread).
pub fn scan_object_with_progress(
    tool: &SceneObject,
    params: &ScanParams,
    progress: ScanProgress,
) -> Result<ScanReport, ScanError> {
    params.validate()?;
    let steps = scan_steps(params);
    let name = tool.spec.name.clone();
    let pe = |step: &'static str| {
        let name = name.clone();
        move |source: PerceptError| ScanError::Percept { tool: name.clone(), step, source }
    };
    let tool_arc = Arc::new(tool.clone());
    let grasp_a = scan_grasp(&tool.mesh, false);
    let grasp_b = scan_grasp(&tool.mesh, true);
    let a = run_scan(&tool_arc, &grasp_a, params, 0, progress)?;
    let b = run_scan(&tool_arc, &grasp_b, params, 1, progress)?;
    let merged = register_scans(&a.cloud, &b.cloud, &GlobalParams::for_voxel(params.registration_voxel, params.seed))
        .map_err(pe("registering the two scans"))?;
    progress(steps - 2, steps, "registration");
    let t_a_b_true = grasp_a * grasp_b.inverse();
    let (er, et) = pose_error(&merged.t_a_b, &t_a_b_true);
    let rec = reconstruct(&merged.cloud, &params.reconstruct).map_err(pe("reconstruction"))?;
    progress(steps - 1, steps, "reconstruction");
    let t_tool_mesh = grasp_a.inverse() * rec.t_cloud_mesh;
    let in_tool = rec.mesh.transformed(&t_tool_mesh).map_err(pe("placing the mesh"))?;
    let d =
        surface_distance(&in_tool, &tool.mesh, params.metric_samples, params.seed).map_err(pe("measuring the mesh"))?;
    progress(steps, steps, "measurement");
    Ok(ScanReport {
        tool: name,
        volume_ratio: rec.mesh.volume() / tool.mesh.volume(),
        mesh: rec.mesh,
        t_tool_mesh,
        chamfer_mm: d.chamfer * 1e3,
        hausdorff_mm: d.hausdorff * 1e3,
        scan_to_true_mm: d.mean_a_to_b * 1e3,
        true_to_scan_mm: d.mean_b_to_a * 1e3,
        scans: [a.summary, b.summary],
        registration_error: (er.to_degrees(), et * 1e3),
        registration_fitness: merged.registration.fitness,
        merged_points: merged.cloud.len(),
        pivoted_faces: rec.pivoted_faces,
        holes_filled: rec.holes_filled,
        closed: rec.closed,
    })
}

/// Scans the shipped tool `name` (`objects/<name>.obj` of `shipped`).
pub fn scan_tool(shipped: &Shipped, name: &str, params: &ScanParams) -> Result<ScanReport, ScanError> {
    scan_object(&shipped.object(name)?, params)
}

/// The names of the objects of `shipped` whose sidecar says `role: tool`, sorted.
pub fn shipped_tool_names(shipped: &Shipped) -> Result<Vec<String>, ScanError> {
    let dir = shipped.objects_dir();
    let entries = std::fs::read_dir(&dir).map_err(|e| ScanError::Listing(format!("{}: {e}", dir.display())))?;
    let mut names = Vec::new();
    for e in entries {
        let path = e.map_err(|e| ScanError::Listing(format!("{}: {e}", dir.display())))?.path();
        if path.extension().is_some_and(|x| x == "ron") {
            let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else { continue };
            let text =
                std::fs::read_to_string(&path).map_err(|e| ScanError::Listing(format!("{}: {e}", path.display())))?;
            let spec: ObjectSpec =
                ron::from_str(&text).map_err(|e| ScanError::Listing(format!("{}: {e}", path.display())))?;
            if spec.role == Role::Tool {
                names.push(stem.to_string());
            }
        }
    }
    names.sort();
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grasps_put_the_tool_beyond_the_palm_along_the_wrist_axis() {
        let tool = crate::Shipped::source_tree().unwrap().object("gavel").unwrap();
        for flipped in [false, true] {
            let g = scan_grasp(&tool.mesh, flipped);
            let lowest = tool.mesh.vertices().iter().map(|p| (g * p).z).fold(f64::MAX, f64::min);
            assert!((lowest - (PALM_TOP + 0.002)).abs() < 1e-9, "{lowest}");
        }
        // scan b holds the other end
        let (a, b) = (scan_grasp(&tool.mesh, false), scan_grasp(&tool.mesh, true));
        let head = Point3::new(0.0, 0.0, 0.1);
        assert!((a * head).z > 0.2 && (b * head).z < 0.15);
    }

    #[test]
    fn the_true_axis_is_off_by_the_asked_tilt_and_offset() {
        let p = ScanParams { axis_tilt_deg: 0.8, axis_offset_mm: 3.0, ..Default::default() };
        let r = rig(&p, 0);
        let at = r.reported.point;
        let (ang, off) = r.reported.difference(&r.truth, &at);
        assert!((ang.to_degrees() - 0.8).abs() < 1e-9);
        assert!((off - 0.003).abs() < 1e-5, "{off}");
    }
}
