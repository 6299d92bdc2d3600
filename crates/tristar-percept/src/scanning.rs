//! Scanning a tool held in the gripper (paper 2.1.3): clean each view, merge the views with the known end-effector
//! poses, refine the wrist's rotation axis, and register two scans (regrasped) into one. Pure geometry: the views
//! come from a real or a simulated sensor.
//!
//! **Views.** A [`ScanView`] is one depth frame's points in the world (robot base) frame, with the end-effector pose
//! the robot reported and the wrist angle it commanded. [`clean_view`] keeps the points inside a box around the
//! end effector, drops those in (or within a margin of) the gripper's boxes, removes outliers, and estimates normals
//! turned towards the sensor.
//!
//! **Merging.** Every view is moved back to the first view's pose: with the reported poses
//! ([`merge_with_poses`], `p_ee = t_world_ee_i⁻¹ p_world`), or with a rotation axis ([`merge_with_axis`]): view i
//! was taken after turning by `θ_i − θ_0` about the axis, so `p_world_0 = exp(−[S](θ_i − θ_0)) p_world_i`; the
//! merged cloud is given in the end-effector frame of the first view.
//!
//! **Axis refinement.** The reported poses carry the robot's calibration error, so the paper refines the rotation
//! axis S = (ω, v) by minimising the discrepancy between the bounding boxes of the partial clouds (moved back with
//! S) and the bounding box of the merged cloud: the mean distance between corresponding corners of each view's
//! axis-aligned box and the merged box, averaged over views (the authors' code). Constraints ‖ω‖ = 1 and ω·v = 0
//! (a pure rotation) make it an equality-constrained problem, solved with [`crate::optimize::sqp`] (Han–Powell).
//! On *partial* views that box objective is biased (each view's box is the box of what it saw, which moves with
//! the view even at the true axis), so [`AxisObjective::ViewAlignment`] is also offered, and is the default: the
//! same variables, constraints and solver, minimising the point-to-plane disagreement of neighbouring views.
//!
//! **Two scans.** The gripper hides part of the tool; a second scan with the tool regrasped elsewhere sees it.
//! [`register_scans`] brings scan b onto scan a with FPFH + RANSAC and point-to-plane ICP
//! ([`crate::registration::register_global`]) and returns their union.

use nalgebra::{DVector, Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::bbox::{Aabb, Obb};
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::filter::remove_statistical_outliers;
use crate::kdtree::KdTree;
use crate::normals::{NormalOrientation, with_estimated_normals};
use crate::optimize::{SqpParams, SqpResult, sqp};
use crate::registration::{GlobalParams, RegistrationResult, register_global};

/// One view of a scan.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanView {
    /// The object's points (after [`clean_view`]), world frame, with normals.
    pub cloud: PointCloud,
    /// The end-effector pose the robot reported for this view.
    pub t_world_ee: Isometry3<f64>,
    /// The wrist angle commanded for this view, rad.
    pub angle: f64,
}

/// A rotation axis: a line in space, world frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RotationAxis {
    /// A point on the line.
    pub point: Point3<f64>,
    /// Its direction (unit); turning is right-handed about it.
    pub direction: Unit<Vector3<f64>>,
}

impl RotationAxis {
    /// The motion of turning by `angle` about the axis (a pose in the frame the axis is given in).
    pub fn motion(&self, angle: f64) -> Isometry3<f64> {
        let r = UnitQuaternion::from_axis_angle(&self.direction, angle);
        Isometry3::from_parts(Translation3::from(self.point.coords - r * self.point.coords), r)
    }

    /// The axis moved into another frame by `t_b_a` (axis given in frame a).
    pub fn transformed(&self, t_b_a: &Isometry3<f64>) -> Self {
        Self { point: t_b_a * self.point, direction: Unit::new_unchecked(t_b_a.rotation * self.direction.into_inner()) }
    }

    /// The point of the line closest to the origin.
    pub fn closest_to_origin(&self) -> Point3<f64> {
        let d = self.direction.into_inner();
        self.point - d * d.dot(&self.point.coords)
    }

    /// The angle between the two directions (rad) and the distance between the lines measured at `at` (m): how
    /// far `other` is from `self` where it matters (the object's centre, say).
    pub fn difference(&self, other: &Self, at: &Point3<f64>) -> (f64, f64) {
        let ang = self.direction.angle(&other.direction);
        let foot = |a: &Self| {
            let d = a.direction.into_inner();
            a.point + d * d.dot(&(at - a.point))
        };
        (ang, (foot(self) - foot(other)).norm())
    }

    /// The screw axis S = (ω, v) with ω the direction and v = −ω × q (pitch 0).
    pub fn screw(&self) -> (Vector3<f64>, Vector3<f64>) {
        let w = self.direction.into_inner();
        (w, -w.cross(&self.point.coords))
    }

    /// The axis of a screw (ω, v) with ω ≠ 0 (normalised here): direction ω/‖ω‖ through ω × v / ‖ω‖².
    pub fn from_screw(w: &Vector3<f64>, v: &Vector3<f64>) -> Option<Self> {
        let n2 = w.norm_squared();
        if n2.is_nan() || n2 <= 1e-24 || !n2.is_finite() {
            return None;
        }
        Some(Self { point: Point3::from(w.cross(v) / n2), direction: Unit::new_normalize(*w) })
    }
}

/// How [`clean_view`] isolates the tool.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewCleaning {
    /// Keep only points inside this box, end-effector frame (the region the tool can occupy).
    pub keep: Aabb,
    /// The gripper's parts, end-effector frame; points inside any of them grown by `gripper_margin` are dropped.
    pub gripper: Vec<Obb>,
    /// Margin around the gripper's boxes, m.
    pub gripper_margin: f64,
    /// Statistical outlier removal (k, std ratio); `None` skips it.
    pub outliers: Option<(usize, f64)>,
    /// Neighbours for the normals.
    pub normal_k: usize,
}

/// The tool's points of one raw frame: crop to `params.keep` and drop the gripper (both in the end-effector frame,
/// reported pose `t_world_ee`), remove outliers, estimate normals turned to `sensor_origin` (world frame). Returns
/// the cloud in the world frame; an empty result is [`PerceptError::Empty`].
pub fn clean_view(
    raw_world: &PointCloud,
    t_world_ee: &Isometry3<f64>,
    sensor_origin: &Point3<f64>,
    params: &ViewCleaning,
) -> Result<PointCloud> {
    let t_ee_world = t_world_ee.inverse();
    let keep: Vec<bool> = raw_world
        .points()
        .iter()
        .map(|p| {
            let q = t_ee_world * p;
            params.keep.contains(&q) && !params.gripper.iter().any(|b| b.contains(&q, params.gripper_margin))
        })
        .collect();
    let mut c = raw_world.filter_mask(&keep)?;
    if c.is_empty() {
        return Err(PerceptError::Empty { what: "view after cropping" });
    }
    if let Some((k, s)) = params.outliers
        && c.len() > k
    {
        c = remove_statistical_outliers(&c, k, s)?;
    }
    if c.len() <= params.normal_k {
        return Err(PerceptError::TooFewPoints {
            what: "view after cleaning",
            needed: params.normal_k + 1,
            got: c.len(),
        });
    }
    with_estimated_normals(&c, params.normal_k, NormalOrientation::TowardsViewpoint(*sensor_origin))
}

fn check_views(views: &[ScanView]) -> Result<()> {
    if views.len() < 2 {
        return Err(PerceptError::TooFewPoints { what: "scan views", needed: 2, got: views.len() });
    }
    Ok(())
}

/// The views merged with the reported end-effector poses, in the end-effector frame (the same for every view,
/// since the tool is held rigidly).
pub fn merge_with_poses(views: &[ScanView]) -> Result<PointCloud> {
    check_views(views)?;
    let mut out = views[0].cloud.transformed(&views[0].t_world_ee.inverse());
    for v in &views[1..] {
        out.extend(&v.cloud.transformed(&v.t_world_ee.inverse()));
    }
    Ok(out)
}

/// The views merged with the rotation `axis` (world frame): view i is turned back by `θ_i − θ_0` onto the first
/// view's pose, and the result is given in the first view's end-effector frame.
pub fn merge_with_axis(views: &[ScanView], axis: &RotationAxis) -> Result<PointCloud> {
    check_views(views)?;
    let t_ee0_world = views[0].t_world_ee.inverse();
    let mut out = PointCloud::default();
    for (i, v) in views.iter().enumerate() {
        let t = t_ee0_world * axis.motion(-(v.angle - views[0].angle));
        let c = v.cloud.transformed(&t);
        if i == 0 {
            out = c;
        } else {
            out.extend(&c);
        }
    }
    Ok(out)
}

/// The rotation axis the reported poses imply: the mean of the screw axes of `t_world_ee_i t_world_ee_0⁻¹`
/// (world frame), weighted by their turned angle. Views that turned less than 1° do not count.
pub fn axis_from_poses(views: &[ScanView]) -> Result<RotationAxis> {
    check_views(views)?;
    let t0_inv = views[0].t_world_ee.inverse();
    let (mut w_sum, mut p_sum, mut wt) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    let mut reference: Option<Vector3<f64>> = None;
    for v in &views[1..] {
        let rel = v.t_world_ee * t0_inv;
        let Some((axis, angle)) = rel.rotation.axis_angle() else { continue };
        if angle < 1f64.to_radians() || angle > std::f64::consts::PI - 1e-3 {
            continue;
        }
        // the axis of a rotation about a line: solve (I − R) q = t in the plane orthogonal to the axis
        let mut d = axis.into_inner();
        let rm = rel.rotation.to_rotation_matrix().into_inner();
        let m = nalgebra::Matrix3::identity() - rm + d * d.transpose();
        let Some(q) = m.try_inverse().map(|mi| mi * rel.translation.vector) else { continue };
        match reference {
            None => reference = Some(d),
            Some(r) if r.dot(&d) < 0.0 => d = -d,
            _ => {}
        }
        let weight = angle.sin().abs().max(1e-3);
        w_sum += d * weight;
        p_sum += q * weight;
        wt += weight;
    }
    if wt <= 0.0 {
        return Err(PerceptError::NoSolution("the reported poses do not turn about an axis".into()));
    }
    let dir = Unit::new_normalize(w_sum);
    let axis = RotationAxis { point: Point3::from(p_sum / wt), direction: dir };
    // keep the direction the angles increase along
    let sign: f64 = views
        .iter()
        .skip(1)
        .map(|v| (v.angle - views[0].angle).signum() * (v.t_world_ee * t0_inv).rotation.scaled_axis().dot(&dir))
        .sum();
    Ok(if sign < 0.0 { RotationAxis { point: axis.point, direction: -axis.direction } } else { axis })
}

/// The paper's objective: the mean distance between the corners of each view's box (the view moved back with
/// `axis`) and the corners of the merged box, averaged over views, m. `stride` thins every view's points (every
/// `stride`-th point) for speed.
pub fn bbox_discrepancy(views: &[ScanView], axis: &RotationAxis, stride: usize) -> f64 {
    let stride = stride.max(1);
    let mut boxes: Vec<(Point3<f64>, Point3<f64>)> = Vec::with_capacity(views.len());
    for v in views {
        let t = axis.motion(-(v.angle - views[0].angle));
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in v.cloud.points().iter().step_by(stride) {
            let q = t * p;
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        if lo.x.is_finite() {
            boxes.push((lo, hi));
        }
    }
    if boxes.is_empty() {
        return 0.0;
    }
    let (glo, ghi) = boxes.iter().fold((boxes[0].0, boxes[0].1), |(a, b), (l, h)| (a.inf(l), b.sup(h)));
    let corners = |lo: Point3<f64>, hi: Point3<f64>| {
        (0..8).map(move |k| {
            Point3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            )
        })
    };
    let total: f64 = boxes
        .iter()
        .map(|(lo, hi)| corners(*lo, *hi).zip(corners(glo, ghi)).map(|(a, b)| (a - b).norm()).sum::<f64>() / 8.0)
        .sum();
    total / boxes.len() as f64
}

/// What [`refine_rotation_axis`] minimises.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum AxisObjective {
    /// The paper's: [`bbox_discrepancy`] over every `stride`-th point of each view.
    BoundingBoxes {
        /// Point stride.
        stride: usize,
    },
    /// Neighbouring views made to agree: every view's points, turned on by the angle to each of its next
    /// `neighbours` views, should lie on that view's surface (mean squared point-to-plane distance). Solved ICP-like:
    /// correspondences (nearest points within `max_distance`) are fixed for an SQP run, then found again, for
    /// `rounds` rounds.
    ViewAlignment {
        /// Points sampled (evenly) from each view.
        points_per_view: usize,
        /// How many following views each view is compared with.
        neighbours: usize,
        /// Correspondences farther than this are dropped, m.
        max_distance: f64,
        /// Correspondence rounds.
        rounds: usize,
    },
}

/// Settings of [`refine_rotation_axis`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisRefineParams {
    /// The objective.
    pub objective: AxisObjective,
    /// The SQP settings (per round for [`AxisObjective::ViewAlignment`]).
    pub sqp: SqpParams,
}

impl AxisRefineParams {
    /// The paper's bounding-box objective over every second point.
    pub fn bounding_boxes() -> Self {
        Self {
            objective: AxisObjective::BoundingBoxes { stride: 2 },
            sqp: SqpParams { max_iterations: 60, step_tol: 1e-7, constraint_tol: 1e-9, fd_step: 1e-6 },
        }
    }

    /// Neighbouring-view alignment: 200 points per view, the next 2 views, 5 mm, 4 rounds of up to 30 SQP iterations.
    pub fn view_alignment() -> Self {
        Self {
            objective: AxisObjective::ViewAlignment {
                points_per_view: 200,
                neighbours: 2,
                max_distance: 0.005,
                rounds: 4,
            },
            sqp: SqpParams { max_iterations: 30, step_tol: 1e-8, constraint_tol: 1e-10, fd_step: 1e-6 },
        }
    }
}

impl Default for AxisRefineParams {
    /// [`AxisRefineParams::view_alignment`]: on partial views the paper's box objective is biased (see
    /// `docs/decisions.md`).
    fn default() -> Self {
        Self::view_alignment()
    }
}

/// The outcome of [`refine_rotation_axis`].
#[derive(Debug, Clone, PartialEq)]
pub struct AxisRefinement {
    /// The refined axis (world frame).
    pub axis: RotationAxis,
    /// The objective at the initial axis, m.
    pub initial_cost: f64,
    /// The objective at the refined axis, m.
    pub cost: f64,
    /// The optimiser's report.
    pub sqp: SqpResult,
}

/// Refines the rotation axis from `initial` by minimising `params.objective` (the paper's box discrepancy, or the
/// agreement of neighbouring views) over S = (ω, v) subject to ‖ω‖² = 1 and ω·v = 0 (SQP). The objective is
/// evaluated in a frame centred on the first view's points, so that ω and v have comparable scales. Never returns
/// an axis worse than `initial` by the objective. `cost` and `initial_cost` are in metres (box: mean corner
/// distance; views: RMS point-to-plane distance).
pub fn refine_rotation_axis(
    views: &[ScanView],
    initial: &RotationAxis,
    params: &AxisRefineParams,
) -> Result<AxisRefinement> {
    check_views(views)?;
    let centre = views[0].cloud.centroid().ok_or(PerceptError::Empty { what: "first view" })?;
    // a frame at the first view's centroid: p_c = p_world − centre
    let t_c_world = Isometry3::from(Translation3::from(-centre.coords));
    let local: Vec<ScanView> =
        views.iter().map(|v| ScanView { cloud: v.cloud.transformed(&t_c_world), ..v.clone() }).collect();
    let init_c = initial.transformed(&t_c_world);
    let (w0, v0) = init_c.screw();
    let x0 = DVector::from_iterator(6, w0.iter().chain(v0.iter()).copied());
    let axis_of =
        |x: &DVector<f64>| RotationAxis::from_screw(&Vector3::new(x[0], x[1], x[2]), &Vector3::new(x[3], x[4], x[5]));
    let c = |x: &DVector<f64>| {
        let w = Vector3::new(x[0], x[1], x[2]);
        let v = Vector3::new(x[3], x[4], x[5]);
        DVector::from_vec(vec![w.norm_squared() - 1.0, w.dot(&v)])
    };
    let (best, initial_cost, cost, res) = match params.objective {
        AxisObjective::BoundingBoxes { stride } => {
            let f = |x: &DVector<f64>| axis_of(x).map_or(f64::INFINITY, |a| bbox_discrepancy(&local, &a, stride));
            let initial_cost = f(&x0);
            let res = sqp(&f, &c, &x0, &params.sqp)?;
            let best = if res.f < initial_cost { res.x.clone() } else { x0.clone() };
            let cost = f(&best);
            (best, initial_cost, cost, res)
        }
        AxisObjective::ViewAlignment { points_per_view, neighbours, max_distance, rounds } => {
            let trees: Vec<KdTree> = local.iter().map(|v| KdTree::new(v.cloud.points())).collect::<Result<_>>()?;
            let samples: Vec<Vec<Point3<f64>>> = local
                .iter()
                .map(|v| {
                    let step = (v.cloud.len() / points_per_view.max(1)).max(1);
                    v.cloud.points().iter().step_by(step).copied().collect()
                })
                .collect();
            let n = local.len();
            let pairs: Vec<(usize, usize)> =
                (0..n).flat_map(|i| (1..=neighbours.min(n - 1)).map(move |k| (i, (i + k) % n))).collect();
            // correspondences under an axis, per view pair: (angle from view i to view j, [(point of view i,
            // nearest point of view j, its normal)])
            type Pairs = Vec<(f64, Vec<(Point3<f64>, Point3<f64>, Vector3<f64>)>)>;
            let correspond = |axis: &RotationAxis| -> Pairs {
                pairs
                    .iter()
                    .map(|&(i, j)| {
                        let d = local[j].angle - local[i].angle;
                        let m = axis.motion(d);
                        let normals = local[j].cloud.normals();
                        let cs = samples[i]
                            .iter()
                            .filter_map(|p| {
                                let nb = trees[j].nearest_within(&(m * p), max_distance)?;
                                let nq = normals.map_or_else(Vector3::zeros, |ns| ns[nb.index]);
                                Some((*p, local[j].cloud.points()[nb.index], nq))
                            })
                            .collect();
                        (d, cs)
                    })
                    .collect()
            };
            let score = |x: &DVector<f64>, cs: &Pairs| {
                let Some(a) = axis_of(x) else { return f64::INFINITY };
                let (mut sum, mut count) = (0.0, 0usize);
                for (d, list) in cs {
                    let m = a.motion(*d);
                    sum += list.iter().map(|(p, q, nq)| nq.dot(&(m * p - q)).powi(2)).sum::<f64>();
                    count += list.len();
                }
                if count == 0 { 0.0 } else { sum / count as f64 }
            };
            // the objective reported: the RMS point-to-plane distance with correspondences found at that axis
            let measure = |x: &DVector<f64>| axis_of(x).map_or(f64::INFINITY, |a| score(x, &correspond(&a)).sqrt());
            let initial_cost = measure(&x0);
            let mut x = x0.clone();
            let mut last = None;
            for _ in 0..rounds.max(1) {
                let Some(a) = axis_of(&x) else { break };
                let cs = correspond(&a);
                if cs.iter().map(|c| c.1.len()).sum::<usize>() < 10 {
                    break;
                }
                let f = |y: &DVector<f64>| score(y, &cs);
                let r = sqp(&f, &c, &x, &params.sqp)?;
                let moved = (&r.x - &x).norm();
                x = r.x.clone();
                last = Some(r);
                if moved < 1e-7 {
                    break;
                }
            }
            let res = last.ok_or_else(|| PerceptError::NoSolution("too few correspondences between views".into()))?;
            let cost = measure(&x);
            if cost < initial_cost {
                (x, initial_cost, cost, res)
            } else {
                (x0.clone(), initial_cost, initial_cost, res)
            }
        }
    };
    let refined = axis_of(&best).unwrap_or(init_c);
    let back = t_c_world.inverse();
    Ok(AxisRefinement { axis: refined.transformed(&back), initial_cost, cost, sqp: res })
}

/// Two merged scans registered into one.
#[derive(Debug, Clone)]
pub struct MergedScans {
    /// Scan a and scan b moved onto it, in scan a's frame.
    pub cloud: PointCloud,
    /// Pose of scan b's frame in scan a's frame.
    pub t_a_b: Isometry3<f64>,
    /// The registration's fitness and errors.
    pub registration: RegistrationResult,
}

/// Registers scan `b` onto scan `a` (FPFH + RANSAC, then point-to-plane ICP: [`register_global`] with
/// `params`) and returns their union in `a`'s frame. Both need normals for the union to keep them.
pub fn register_scans(a: &PointCloud, b: &PointCloud, params: &GlobalParams) -> Result<MergedScans> {
    let reg = register_global(b, a, params)?;
    let mut cloud = a.clone();
    cloud.extend(&b.transformed(&reg.t_target_source));
    Ok(MergedScans { cloud, t_a_b: reg.t_target_source, registration: reg })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sample_uniform;
    use crate::shapes::hammer_mesh;

    /// Full (not partial) views of the hammer turned about `truth`, reported as turned about `nominal`.
    fn views_about(truth: &RotationAxis, nominal: &RotationAxis, n: usize) -> Vec<ScanView> {
        let m = hammer_mesh().unwrap();
        let t_world_obj =
            Isometry3::from_parts(Translation3::new(0.4, 0.1, 0.5), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1));
        let obj = sample_uniform(&m, 1500, 1).unwrap().transformed(&t_world_obj);
        let t_world_ee0 = Isometry3::from_parts(Translation3::new(0.4, 0.1, 0.6), UnitQuaternion::identity());
        (0..n)
            .map(|i| {
                let ang = i as f64 * std::f64::consts::TAU / n as f64;
                ScanView {
                    cloud: obj.transformed(&truth.motion(ang)),
                    t_world_ee: nominal.motion(ang) * t_world_ee0,
                    angle: ang,
                }
            })
            .collect()
    }

    #[test]
    fn axis_from_poses_recovers_the_commanded_axis() {
        let ax = RotationAxis {
            point: Point3::new(0.4, 0.1, 0.6),
            direction: Unit::new_normalize(Vector3::new(0.1, 0.2, 1.0)),
        };
        let views = views_about(&ax, &ax, 12);
        let got = axis_from_poses(&views).unwrap();
        let (ang, off) = ax.difference(&got, &Point3::new(0.4, 0.1, 0.5));
        assert!(ang < 1e-9 && off < 1e-9, "{ang} {off}");
        // and merging with it equals merging with the poses
        let a = merge_with_poses(&views).unwrap();
        let b = merge_with_axis(&views, &got).unwrap();
        for (p, q) in a.points().iter().zip(b.points()) {
            assert!((p - q).norm() < 1e-9);
        }
    }

    #[test]
    fn refinement_recovers_a_perturbed_axis() {
        let truth = RotationAxis { point: Point3::new(0.4, 0.1, 0.6), direction: Vector3::z_axis() };
        // the robot reports a wrist axis tilted by 1.5° and 4 mm off
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1.5f64.to_radians());
        let nominal =
            RotationAxis { point: Point3::new(0.404, 0.1, 0.6), direction: Unit::new_normalize(tilt * Vector3::z()) };
        let views = views_about(&truth, &nominal, 12);
        let at = Point3::new(0.4, 0.1, 0.5);
        let (a0, o0) = truth.difference(&nominal, &at);
        let mut p = AxisRefineParams::bounding_boxes();
        p.objective = AxisObjective::BoundingBoxes { stride: 1 };
        let r = refine_rotation_axis(&views, &nominal, &p).unwrap();
        let (a1, o1) = truth.difference(&r.axis, &at);
        assert!(r.cost < 0.1 * r.initial_cost, "cost {} -> {}", r.initial_cost, r.cost);
        assert!(
            a1 < 0.2 * a0 && o1 < 0.5e-3,
            "angle {:.3}° -> {:.3}°, offset {:.2} -> {:.2} mm",
            a0.to_degrees(),
            a1.to_degrees(),
            o0 * 1e3,
            o1 * 1e3
        );
        assert!(r.sqp.constraint_violation < 1e-8);
    }

    #[test]
    fn view_alignment_recovers_a_perturbed_axis_from_partial_views() {
        let truth = RotationAxis { point: Point3::new(0.4, 0.1, 0.6), direction: Vector3::z_axis() };
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.8f64.to_radians());
        let nominal =
            RotationAxis { point: Point3::new(0.403, 0.1, 0.6), direction: Unit::new_normalize(tilt * Vector3::z()) };
        // each view keeps only what a camera on the −y side sees (points whose normal faces it)
        let cam = Point3::new(0.4, -0.6, 0.5);
        let views: Vec<ScanView> = views_about(&truth, &nominal, 24)
            .into_iter()
            .map(|v| {
                let keep: Vec<bool> = v
                    .cloud
                    .points()
                    .iter()
                    .zip(v.cloud.normals().unwrap())
                    .map(|(p, n)| n.dot(&(cam - p)) > 0.0)
                    .collect();
                ScanView { cloud: v.cloud.filter_mask(&keep).unwrap(), ..v }
            })
            .collect();
        let at = Point3::new(0.4, 0.1, 0.5);
        let (a0, o0) = truth.difference(&nominal, &at);
        let r = refine_rotation_axis(&views, &nominal, &AxisRefineParams::view_alignment()).unwrap();
        let (a1, o1) = truth.difference(&r.axis, &at);
        assert!(
            a1 < 0.1 * a0 && o1 < 0.2e-3,
            "angle {:.3}° -> {:.3}°, offset {:.2} -> {:.2} mm",
            a0.to_degrees(),
            a1.to_degrees(),
            o0 * 1e3,
            o1 * 1e3
        );
        // the residual left is the sampling of the surfaces (1,500 points), not the axis
        assert!(r.cost < 0.4 * r.initial_cost, "{} -> {}", r.initial_cost, r.cost);
    }
}
