//! The objects on a table, as a robot with calibrated depth cameras finds them: from one or more views (world-frame
//! clouds, [`crate::depth::DepthImage::back_project`]), remove the table, cluster what stands on it, and for each
//! cluster either register one of the known meshes to it (its pose, fitness and the turns the view cannot tell
//! apart) or keep it as an unknown object's partial cloud ([`find_objects`]).
//!
//! 1. Each view is cropped to the workspace box. The table is the dominant plane of all views' points together
//!    (RANSAC, [`super::segment_plane`]); its normal is taken pointing up (world +z).
//! 2. A point is on the table when it is within [`ObjectsParams::table_clearance`] of the plane or below it; with a
//!    view's background (the same camera looking at the empty table), also when it has a background point within
//!    the background distance ([`super::subtract_background`]). Statistical outliers are dropped per view.
//! 3. The points left, of all views, are clustered ([`crate::filter::euclidean_clusters`], points closer than
//!    [`ObjectsParams::cluster_tolerance`] are one object); clusters of fewer than
//!    [`ObjectsParams::min_cluster_points`] are noise.
//! 4. Every (cluster, known mesh) pair whose sizes agree (the cluster's [`SeenObject::diameter`] is at most the
//!    mesh's box diagonal plus twice [`ObjectsParams::size_margin`]) is registered ([`super::estimate_pose_multi_start`], each view's share of the
//!    cluster as its view). Fitness alone is one-sided (it counts the seen points the mesh explains, and a board
//!    explains the top of a block), so a pair also needs the posed mesh to stay where the object is: its
//!    *containment*, the share of its surface above the table inside the cluster's box grown by the size margin,
//!    must reach [`ObjectsParams::min_containment`]. Pairs are then matched greedily by fitness, each mesh to at most
//!    one cluster and each cluster to at most one mesh, a pair needing [`ObjectsParams::min_fitness`].
//! 5. A matched object reports the turns about the vertical that fit as well ([`super::equivalent_turns`]).
//!
//! The registration assumes the project's world frame: z up and the table top at z = 0 (the upright starts put
//! the mesh's lowest point on it). The table plane found is reported: a plane tilted or offset from z = 0 means the
//! calibration's world frame is not the table frame, and [`SceneObjects::table_frame_error`] says by how much.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::estimate::{ObjectView, PoseEstimationConfig, equivalent_turns, estimate_pose_multi_start};
use super::{segment_plane, subtract_background};
use crate::bbox::Aabb;
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::filter::{crop_box, euclidean_clusters, remove_statistical_outliers};
use crate::mesh::TriangleMesh;
use crate::sampling::sample_uniform;

/// The version of the scene file format written by this build.
pub const SCENE_VERSION: u32 = 1;

/// One camera's view: its points in the world frame, and optionally its view of the empty table.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct View {
    /// The measured points, world frame.
    pub cloud: PointCloud,
    /// The same camera's points of the scene without the objects, world frame.
    pub background: Option<PointCloud>,
}

/// A mesh the robot knows by name.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownObject {
    /// Its name in the report.
    pub name: String,
    /// Its mesh, in its own frame.
    pub mesh: TriangleMesh,
}

/// Settings of [`find_objects`]. Pose estimation's own settings (fitness distance, plane distance, workspace,
/// outlier removal, seed) are in [`ObjectsParams::estimation`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectsParams {
    /// Workspace, table plane (distance, hypotheses), background distance, outliers, fitness distance, seed, and the
    /// registration's multi-start.
    pub estimation: PoseEstimationConfig,
    /// Points this close to the table plane (or below it) are table, m. Default 6 mm: three standard deviations of
    /// a 2 mm depth noise.
    pub table_clearance: f64,
    /// Points closer than this belong to one object, m. Default 1 cm.
    pub cluster_tolerance: f64,
    /// A cluster of fewer points is noise. Default 40.
    pub min_cluster_points: usize,
    /// A known mesh is matched to a cluster only at this fitness or more. Default 0.7.
    pub min_fitness: f64,
    /// A cluster is compared with a mesh only when its diameter is at most the mesh's box diagonal plus twice this,
    /// m; and the cluster's box is grown by it for the containment. Default 1 cm.
    pub size_margin: f64,
    /// A known mesh is matched only when this share of its posed surface above the table lies in the cluster's
    /// grown box (module docs, step 4). Default 0.85.
    pub min_containment: f64,
    /// Steps of the ambiguity check about the vertical, rad (default 15°); its fitness tolerance is
    /// `ambiguity_tolerance` (default 0.02).
    pub ambiguity_step: f64,
    /// See `ambiguity_step`.
    pub ambiguity_tolerance: f64,
}

impl Default for ObjectsParams {
    fn default() -> Self {
        Self {
            estimation: PoseEstimationConfig::default(),
            table_clearance: 0.006,
            cluster_tolerance: 0.01,
            min_cluster_points: 40,
            min_fitness: 0.7,
            size_margin: 0.01,
            min_containment: 0.85,
            ambiguity_step: 15f64.to_radians(),
            ambiguity_tolerance: 0.02,
        }
    }
}

impl ObjectsParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        self.estimation.validate()?;
        for (name, v) in [
            ("table_clearance", self.table_clearance),
            ("cluster_tolerance", self.cluster_tolerance),
            ("size_margin", self.size_margin),
            ("ambiguity_step", self.ambiguity_step),
            ("ambiguity_tolerance", self.ambiguity_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PerceptError::InvalidParameter {
                    name,
                    message: format!("must be finite and >= 0, got {v}"),
                });
            }
        }
        for (name, v) in [("min_fitness", self.min_fitness), ("min_containment", self.min_containment)] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(PerceptError::InvalidParameter { name, message: format!("must be in [0, 1], got {v}") });
            }
        }
        Ok(())
    }
}

/// The table plane found, `normal · p + offset = 0` with the normal up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TablePlane {
    /// Unit normal, pointing up.
    pub normal: Vector3<f64>,
    /// Offset, m (0 for the table top at z = 0).
    pub offset: f64,
    /// Points of all views on it.
    pub inliers: usize,
}

/// A known mesh's pose in a cluster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KnownPose {
    /// The mesh's name.
    pub name: String,
    /// Its pose, world frame.
    pub t_world_object: Isometry3<f64>,
    /// Share of the cluster's points within the fitness distance of the posed mesh.
    pub fitness: f64,
    /// Their RMS distance, m.
    pub inlier_rmse: f64,
    /// Share of the posed mesh's surface above the table inside the cluster's grown box (module docs, step 4).
    pub containment: f64,
    /// Turns about the vertical, degrees, that fit the points as well (module docs, step 5): the poses this view
    /// cannot tell apart. Empty when the pose is pinned down.
    pub equivalent_turns_deg: Vec<f64>,
}

/// One object standing on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeenObject {
    /// Its points, of every view.
    pub points: usize,
    /// Its points per view, in the order the views were given.
    pub points_per_view: Vec<usize>,
    /// The centroid of its points, world frame.
    pub centroid: Point3<f64>,
    /// The box of its points, world frame, from the 1st to the 99th percentile on each axis (a few noisy points
    /// that join an object at its foot do not grow it).
    pub bounds: Aabb,
    /// Its size: the largest distance between two of its points, m (of 500 spread over it, the 1 % farthest from
    /// their centroid left out).
    pub diameter: f64,
    /// The known mesh registered to it, when one matched.
    pub known: Option<KnownPose>,
    /// Its points, world frame (not kept in the scene file: write them with [`crate::io::write_ply_cloud`]).
    #[serde(skip)]
    pub cloud: PointCloud,
}

/// What [`find_objects`] found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneObjects {
    /// Format version ([`SCENE_VERSION`]).
    pub version: u32,
    /// The table.
    pub table: TablePlane,
    /// The objects, largest first.
    pub objects: Vec<SeenObject>,
    /// The known meshes that matched no cluster.
    pub not_found: Vec<String>,
}

impl SceneObjects {
    /// How far the table plane is from the world's z = 0 plane: (tilt, rad; height at the world origin, m).
    pub fn table_frame_error(&self) -> (f64, f64) {
        (self.table.normal.angle(&Vector3::z()), -self.table.offset / self.table.normal.z.max(1e-9))
    }
}

/// The 1st and 99th percentiles of `cloud`'s points on each axis (the box of all its points when it has fewer than
/// 100).
fn robust_bounds(cloud: &PointCloud) -> (Point3<f64>, Point3<f64>) {
    let n = cloud.len();
    let (k_lo, k_hi) = if n < 100 { (0, n - 1) } else { (n / 100, n - 1 - n / 100) };
    let mut lo = Point3::origin();
    let mut hi = Point3::origin();
    for a in 0..3 {
        let mut v: Vec<f64> = cloud.points().iter().map(|p| p[a]).collect();
        v.sort_by(f64::total_cmp);
        lo[a] = v[k_lo];
        hi[a] = v[k_hi];
    }
    (lo, hi)
}

/// [`SeenObject::diameter`].
fn diameter(cloud: &PointCloud) -> f64 {
    let step = cloud.len().div_ceil(500).max(1);
    let mut pts: Vec<Point3<f64>> = cloud.points().iter().step_by(step).copied().collect();
    let Some(c) = crate::cloud::centroid(pts.iter().copied()) else { return 0.0 };
    pts.sort_by(|a, b| (a - c).norm_squared().total_cmp(&(b - c).norm_squared()));
    pts.truncate(pts.len() - pts.len() / 100);
    pts.iter().flat_map(|a| pts.iter().map(move |b| (a - b).norm())).fold(0.0, f64::max)
}

/// The share of `surface` (a sample of a mesh, its frame) posed at `t_world_object` and higher than the table
/// clearance above the table that lies in `object`'s box grown by the size margin (1 when none of it is above).
fn containment(
    surface: &PointCloud,
    t_world_object: &Isometry3<f64>,
    object: &SeenObject,
    table: &TablePlane,
    params: &ObjectsParams,
) -> f64 {
    let grow = Vector3::repeat(params.size_margin);
    let (lo, hi) = (object.bounds.min - grow, object.bounds.max + grow);
    let (mut above, mut inside) = (0usize, 0usize);
    for p in surface.points() {
        let q = t_world_object * p;
        if table.normal.dot(&q.coords) + table.offset > params.table_clearance {
            above += 1;
            // the box's bottom reaches down to the table: the clearance band was cut from the cluster
            inside += usize::from((0..3).all(|a| q[a] <= hi[a] && (q[a] >= lo[a] || a == 2)));
        }
    }
    if above == 0 { 1.0 } else { inside as f64 / above as f64 }
}

/// Finds the objects on the table in `views` and the poses of the `known` meshes among them (module docs). Errors:
/// no view, a view with nothing in the workspace, no table plane, invalid parameters. A known mesh that fits
/// nothing is not an error: it is listed in [`SceneObjects::not_found`].
pub fn find_objects(views: &[View], known: &[KnownObject], params: &ObjectsParams) -> Result<SceneObjects> {
    params.validate()?;
    if views.is_empty() {
        return Err(PerceptError::Empty { what: "the list of views" });
    }
    let scene = &params.estimation.scene;
    let (lo, hi) = (&scene.workspace.min, &scene.workspace.max);
    let cropped: Vec<PointCloud> = views.iter().map(|v| crop_box(&v.cloud, lo, hi)).collect::<Result<_>>()?;
    let mut all = PointCloud::default();
    cropped.iter().for_each(|c| all.extend(c));
    if all.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "the views inside the workspace", needed: 3, got: all.len() });
    }
    let plane = segment_plane(&all, scene.plane_distance, scene.plane_iterations, scene.seed)?;
    let (normal, offset) =
        if plane.normal.z < 0.0 { (-plane.normal, -plane.offset) } else { (plane.normal, plane.offset) };
    let table = TablePlane { normal, offset, inliers: plane.inliers.len() };
    // per view: what stands on the table, tagged with its view
    let mut standing = PointCloud::default();
    let mut view_of = Vec::new();
    for (i, (c, v)) in cropped.iter().zip(views).enumerate() {
        let keep: Vec<bool> =
            c.points().iter().map(|p| normal.dot(&p.coords) + offset > params.table_clearance).collect();
        let mut above = c.filter_mask(&keep)?;
        if let Some(bg) = &v.background
            && !bg.is_empty()
            && !above.is_empty()
        {
            above = subtract_background(&above, bg, scene.background_distance)?;
        }
        if let Some((k, s)) = scene.outliers
            && above.len() > k
        {
            above = remove_statistical_outliers(&above, k, s)?;
        }
        view_of.extend(std::iter::repeat_n(i, above.len()));
        standing.extend(&above);
    }
    let clusters = euclidean_clusters(&standing, params.cluster_tolerance, params.min_cluster_points, usize::MAX)?;
    let mut objects: Vec<SeenObject> = Vec::with_capacity(clusters.len());
    let mut per_view: Vec<Vec<ObjectView>> = Vec::with_capacity(clusters.len());
    for members in &clusters {
        let cloud = standing.select(members)?;
        let views_here: Vec<ObjectView> = (0..views.len())
            .map(|i| {
                let mine: Vec<usize> = members.iter().copied().filter(|j| view_of[*j] == i).collect();
                standing.select(&mine).map(|cloud| ObjectView { cloud, rays: Vec::new() })
            })
            .collect::<Result<_>>()?;
        let (min, max) = robust_bounds(&cloud);
        objects.push(SeenObject {
            points: cloud.len(),
            points_per_view: views_here.iter().map(|v| v.cloud.len()).collect(),
            centroid: cloud.centroid().unwrap_or(min),
            bounds: Aabb { min, max },
            diameter: diameter(&cloud),
            known: None,
            cloud,
        });
        per_view.push(views_here);
    }
    // every size-compatible (cluster, mesh) pair registered, then matched greedily by fitness
    let mut pairs: Vec<(f64, usize, usize, KnownPose)> = Vec::new();
    for (m, k) in known.iter().enumerate() {
        let surface = sample_uniform(&k.mesh, 2000, scene.seed)?;
        let (a, b) = k.mesh.bounds();
        let reach = (b - a).norm() + 2.0 * params.size_margin;
        for (c, o) in objects.iter().enumerate() {
            if o.diameter > reach {
                continue;
            }
            let Ok(e) = estimate_pose_multi_start(&per_view[c], &k.mesh, &params.estimation) else { continue };
            let containment = containment(&surface, &e.pose.t_world_object, o, &table, params);
            if e.pose.fitness >= params.min_fitness && containment >= params.min_containment {
                let pose = KnownPose {
                    name: k.name.clone(),
                    t_world_object: e.pose.t_world_object,
                    fitness: e.pose.fitness,
                    inlier_rmse: e.pose.inlier_rmse,
                    containment,
                    equivalent_turns_deg: Vec::new(),
                };
                pairs.push((e.pose.fitness, c, m, pose));
            }
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut mesh_used = vec![false; known.len()];
    for (_, c, m, mut pose) in pairs {
        if mesh_used[m] || objects[c].known.is_some() {
            continue;
        }
        pose.equivalent_turns_deg = equivalent_turns(
            &objects[c].cloud,
            &known[m].mesh,
            &pose.t_world_object,
            &params.estimation,
            params.ambiguity_step,
            params.ambiguity_tolerance,
        )?;
        mesh_used[m] = true;
        objects[c].known = Some(pose);
    }
    let not_found = known.iter().zip(&mesh_used).filter(|(_, u)| !**u).map(|(k, _)| k.name.clone()).collect();
    Ok(SceneObjects { version: SCENE_VERSION, table, objects, not_found })
}
