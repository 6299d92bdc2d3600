//! The object physics of the kinematic world: contacts between sampled meshes, quasi-static planar pushing, and
//! objects that rest on the table or are carried.
//!
//! Nothing is attached to the tool by decree (DESIGN.md, "Two rules keep the scores honest"). A pushed object moves
//! only as far as the tool's mesh drives it, a scooped object is carried only while the tool supports it.
//!
//! # Contacts
//! Each body is its mesh plus a fixed set of surface samples ([`Body`]: every vertex and an area-weighted uniform
//! sample about `spacing` apart, seeded, so the same mesh gives the same samples). A contact is a sample of one body
//! that lies inside (or within a margin of) the other body's closed mesh; its normal is the other body's outward
//! normal at the closest surface point ([`touches`]). Bounding spheres and boxes skip far samples, so a query costs
//! a handful of closest-point and inside tests near the contact and nothing elsewhere.
//!
//! # Quasi-static planar pushing (`PushedObject::step`)
//! The object slides on the table (z, roll and pitch kept; only x, y and yaw change), it is never pulled, and the
//! table carries every vertical load. After each executed tool pose, the tool–object penetration is resolved:
//!
//! 1. collect the penetrating samples both ways (tool samples inside the object, pushing it along the inward normal
//!    of the object's surface; object samples inside the tool, pushing it along the tool's outward normal);
//! 2. drop contacts whose push direction is within about 17° of vertical (`|n_xy| < 0.3`: a tool pressing down
//!    or lifting does not slide the object);
//! 3. the push is the depth-weighted mean of the horizontal push directions `d`, the contact point `r` their
//!    depth-weighted centroid, and the distance `s` the largest horizontal distance any contact needs to clear its
//!    penetration, measured along `d`;
//! 4. the object answers as a body on an ellipsoidal limit surface with a frictionless point contact (Goyal, Lynch):
//!    with `τ = (r − o) × d` (z component, `o` the object's centre) and the limit-surface radius `c`, it translates
//!    `λ d` and turns `λ τ / c²` about `o`, where `λ = s / (1 + τ² / c²)`, so that the contact point advances exactly
//!    `s` along `d`. A push through the centre translates the object; an offset push turns it as well.
//! 5. repeat (at most [`MAX_RESOLVE_ITERATIONS`] times) until no contact needs more than [`RESOLVE_TOLERANCE`].
//!
//! `c` is the mean planar distance of the object's lowest samples (its bottom fifth) from its centre: `2R/3` for a
//! disc of radius R under uniform pressure, the classical `m_max / f_max` of the limit surface.
//!
//! All of it is deterministic: fixed samples, fixed iteration order, no randomness at run time.

use std::cell::RefCell;
use std::collections::HashMap;

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use tristar_geom::Pose;
use tristar_percept::TriangleMesh;

/// Resolution stops when no contact needs to move the object further than this (m).
pub const RESOLVE_TOLERANCE: f64 = 2e-5;

/// At most this many resolution passes per executed pose.
pub const MAX_RESOLVE_ITERATIONS: usize = 12;

/// Contacts whose push direction has a horizontal part below this are carried by the table, not pushed.
pub(crate) const MIN_HORIZONTAL_NORMAL: f64 = 0.3;

/// Edge of the cells of a body's lazy distance grid (m).
const GRID_CELL: f64 = 0.006;

/// A closed mesh with a fixed set of surface samples and its bounds, in its own frame.
///
/// It also keeps a lazily filled grid of signed distances at cell centres: a query point whose cell centre is
/// outside and further from the surface than the cell's half-diagonal plus the query's margin is outside and beyond
/// the margin too (the ball about the centre does not reach the surface), so it is skipped without a mesh query.
/// The grid changes no result, only the cost.
#[derive(Debug, Clone)]
pub struct Body<'a> {
    mesh: &'a TriangleMesh,
    samples: Vec<Point3<f64>>,
    lo: Point3<f64>,
    hi: Point3<f64>,
    centre: Point3<f64>,
    radius: f64,
    grid: RefCell<HashMap<[i64; 3], f64>>,
    /// The samples, for the region queries of [`touches`].
    tree: std::sync::Arc<tristar_percept::kdtree::KdTree>,
}

impl<'a> Body<'a> {
    /// The mesh's vertices plus an area-weighted uniform sample about `spacing` apart (at least 200, at most
    /// 12 000 points), seeded by `seed`.
    ///
    /// Errors: the sampler's (a mesh without area, a non-positive spacing).
    pub fn new(mesh: &'a TriangleMesh, spacing: f64, seed: u64) -> Result<Self, tristar_percept::PerceptError> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(tristar_percept::PerceptError::InvalidParameter {
                name: "spacing",
                message: format!("must be positive, got {spacing}"),
            });
        }
        let n = ((mesh.area() / (spacing * spacing)).ceil() as usize).clamp(200, 12_000);
        let cloud = tristar_percept::sampling::sample_uniform(mesh, n, seed)?;
        let mut samples = mesh.vertices().to_vec();
        samples.extend_from_slice(cloud.points());
        let (lo, hi) = mesh.bounds();
        let centre = nalgebra::center(&lo, &hi);
        let radius = 0.5 * (hi - lo).norm();
        let tree = std::sync::Arc::new(tristar_percept::kdtree::KdTree::new(&samples)?);
        Ok(Self { mesh, samples, lo, hi, centre, radius, grid: RefCell::new(HashMap::new()), tree })
    }

    /// Whether `p` (body frame) is certainly outside the body and further than `margin` from it, by the grid.
    fn certainly_beyond(&self, p: &Point3<f64>, margin: f64) -> bool {
        let key = [0, 1, 2].map(|i| (p[i] / GRID_CELL).floor() as i64);
        let mut grid = self.grid.borrow_mut();
        let sd = *grid.entry(key).or_insert_with(|| {
            let c = Point3::from(Vector3::from(key.map(|k| (k as f64 + 0.5) * GRID_CELL)));
            self.mesh.signed_distance(&c)
        });
        sd > 0.5 * 3f64.sqrt() * GRID_CELL + margin
    }

    /// The mesh.
    pub fn mesh(&self) -> &'a TriangleMesh {
        self.mesh
    }

    /// The surface samples, in the body's frame.
    pub fn samples(&self) -> &[Point3<f64>] {
        &self.samples
    }

    /// The centre and radius of a sphere that holds the mesh.
    pub(crate) fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        (self.centre, self.radius)
    }

    /// Whether `p` (body frame) is inside the bounding box grown by `margin`.
    pub(crate) fn near_box(&self, p: &Point3<f64>, margin: f64) -> bool {
        (0..3).all(|i| p[i] >= self.lo[i] - margin && p[i] <= self.hi[i] + margin)
    }
}

/// A sample of one body found inside or near another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// The sample, in the frame of the body it touches.
    pub point: Point3<f64>,
    /// Its closest point on the touched body's surface.
    pub surface: Point3<f64>,
    /// Signed distance to the touched body: negative inside (a penetration), m.
    pub signed_distance: f64,
    /// The touched body's outward surface normal at `surface` (unit), in its frame.
    pub normal: Vector3<f64>,
    /// Index of the sample in the touching body.
    pub sample: usize,
}

/// The samples of `a`, posed in `b`'s frame by `t_b_a`, that are inside `b` or within `margin` (m) of its surface,
/// in the (deterministic) order of a region query of `a`'s samples.
pub fn touches(a: &Body, b: &Body, t_b_a: &Pose, margin: f64) -> Vec<Touch> {
    let (ca, ra) = a.bounding_sphere();
    let (cb, rb) = b.bounding_sphere();
    if ((t_b_a * ca) - cb).norm() > ra + rb + margin {
        return Vec::new();
    }
    // Only `a`'s samples that can lie in `b`'s box grown by `margin`: those within the box's circumscribed
    // sphere, grown by the margin's diagonal (a region query instead of a pass over every sample; same result).
    let mut near = Vec::new();
    a.tree.within_unsorted_into(&(t_b_a.inverse() * cb), rb + margin * 3f64.sqrt(), &mut near);
    let mut out = Vec::new();
    for i in near {
        let s = &a.samples[i];
        let p = t_b_a * s;
        if !b.near_box(&p, margin) || b.certainly_beyond(&p, margin) {
            continue;
        }
        let (cp, inside) = b.mesh.closest_point_and_inside(&p);
        if !inside && cp.distance > margin {
            continue;
        }
        let sd = if inside { -cp.distance } else { cp.distance };
        let normal = if cp.distance > 1e-6 {
            let v = if inside { cp.point - p } else { p - cp.point };
            v / cp.distance
        } else {
            b.mesh.face_normal(cp.face)
        };
        out.push(Touch { point: p, surface: cp.point, signed_distance: sd, normal, sample: i });
    }
    out
}

/// The smallest signed distance (m) of `a`'s samples, posed in `b`'s frame by `t_b_a`, to `b`, looking only at
/// samples within `horizon` of `b`'s bounding box; `None` when no sample is that close.
pub fn clearance(a: &Body, b: &Body, t_b_a: &Pose, horizon: f64) -> Option<f64> {
    touches(a, b, t_b_a, horizon).iter().map(|t| t.signed_distance).reduce(f64::min)
}

/// An object that slides on the table, pushed quasi-statically by the tool's mesh.
#[derive(Debug, Clone)]
pub(crate) struct PushedObject<'a> {
    body: Body<'a>,
    t_world_man: Pose,
    c: f64,
}

/// What one resolution did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PushReport {
    /// Planar distance the object's centre moved, m.
    pub moved: f64,
    /// Yaw it turned, rad.
    pub turned: f64,
    /// The largest horizontal penetration left after resolving (m); non-zero only when the iterations ran out.
    pub residual: f64,
    /// The deepest penetration seen before resolving, any direction (m, positive).
    pub deepest: f64,
}

impl<'a> PushedObject<'a> {
    /// The object `mesh` resting at `t_world_man`, sampled about `spacing` apart.
    ///
    /// Errors: the sampler's.
    pub fn new(mesh: &'a TriangleMesh, t_world_man: Pose, spacing: f64) -> Result<Self, tristar_percept::PerceptError> {
        let body = Body::new(mesh, spacing, 0x7075_7368)?;
        // Limit-surface radius: mean planar distance of the lowest fifth of the samples (in the world's vertical)
        // from the centre.
        let world: Vec<Point3<f64>> = body.samples.iter().map(|p| t_world_man * p).collect();
        let (zlo, zhi) = world.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.z), b.max(p.z)));
        let cut = zlo + 0.2 * (zhi - zlo);
        let o = t_world_man.translation.vector;
        let low: Vec<f64> =
            world.iter().filter(|p| p.z <= cut).map(|p| Vector2::new(p.x - o.x, p.y - o.y).norm()).collect();
        let c = if low.is_empty() { 0.5 * body.radius } else { low.iter().sum::<f64>() / low.len() as f64 };
        Ok(Self { body, t_world_man, c: c.max(1e-3) })
    }

    /// The object's pose now.
    pub fn pose(&self) -> Pose {
        self.t_world_man
    }

    /// Puts the object at a pose (after it fell, or was carried).
    pub(crate) fn set_pose(&mut self, t_world_man: Pose) {
        self.t_world_man = t_world_man;
    }

    /// The object's body (mesh and samples, in its frame).
    pub fn body(&self) -> &Body<'a> {
        &self.body
    }

    /// Resolves the penetration of `tool` at `t_world_tool` into the object by sliding the object on the table.
    pub fn step(&mut self, tool: &Body, t_world_tool: &Pose) -> PushReport {
        let mut report = PushReport::default();
        let start = self.t_world_man;
        for iteration in 0..MAX_RESOLVE_ITERATIONS {
            let t_man_tool = self.t_world_man.inverse() * t_world_tool;
            // (push direction in world, depth, contact point in world)
            let mut contacts: Vec<(Vector3<f64>, f64, Point3<f64>)> = Vec::new();
            for t in touches(tool, &self.body, &t_man_tool, 0.0) {
                if t.signed_distance < 0.0 {
                    contacts.push((self.t_world_man * (-t.normal), -t.signed_distance, self.t_world_man * t.point));
                }
            }
            let t_tool_man = t_man_tool.inverse();
            for t in touches(&self.body, tool, &t_tool_man, 0.0) {
                if t.signed_distance < 0.0 {
                    contacts.push((t_world_tool * t.normal, -t.signed_distance, t_world_tool * t.point));
                }
            }
            if iteration == 0 {
                report.deepest = contacts.iter().map(|c| c.1).fold(0.0, f64::max);
            }
            let mut sum_d = Vector2::zeros();
            let mut sum_r = Vector2::zeros();
            let mut sum_w = 0.0;
            let mut needs: Vec<(Vector2<f64>, f64)> = Vec::new();
            for (u, depth, p) in &contacts {
                let h = Vector2::new(u.x, u.y);
                let hn = h.norm();
                if hn < MIN_HORIZONTAL_NORMAL {
                    continue;
                }
                let dir = h / hn;
                sum_d += dir * *depth;
                sum_r += Vector2::new(p.x, p.y) * *depth;
                sum_w += *depth;
                needs.push((dir, depth / hn));
            }
            let Some(d) = sum_d.try_normalize(1e-12) else {
                report.residual = 0.0;
                break;
            };
            let s = needs.iter().map(|(dir, need)| need * dir.dot(&d)).fold(0.0, f64::max);
            if s <= RESOLVE_TOLERANCE {
                report.residual = s;
                break;
            }
            report.residual = s;
            let r = sum_r / sum_w;
            let o = Vector2::new(self.t_world_man.translation.vector.x, self.t_world_man.translation.vector.y);
            let arm = r - o;
            let tau = arm.x * d.y - arm.y * d.x;
            let c2 = self.c * self.c;
            let lambda = s / (1.0 + tau * tau / c2);
            let yaw = lambda * tau / c2;
            self.t_world_man = planar_motion(&self.t_world_man, &(d * lambda), yaw);
            report.turned += yaw;
        }
        let a = start.translation.vector;
        let b = self.t_world_man.translation.vector;
        report.moved = Vector2::new(b.x - a.x, b.y - a.y).norm();
        report
    }
}

/// `t_world_man` translated by `shift` on the table and turned by `yaw` about its own (vertical) centre line.
pub(crate) fn planar_motion(t_world_man: &Pose, shift: &Vector2<f64>, yaw: f64) -> Pose {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let t = t_world_man.translation.vector + Vector3::new(shift.x, shift.y, 0.0);
    Pose::from_parts(Translation3::from(t), rot * t_world_man.rotation)
}

/// The heading (rad) of a pose about the world's vertical: the yaw of its rotation relative to `reference`,
/// measured as the turn of the reference's most horizontal axis.
pub(crate) fn yaw_relative(t_world_a: &Pose, reference: &Pose) -> f64 {
    let rel = t_world_a.rotation * reference.rotation.inverse();
    // The horizontal axis (x or y of the world) that stays most horizontal.
    let candidates = [Vector3::x(), Vector3::y()];
    let mut best = 0.0;
    let mut best_h = -1.0;
    for a in candidates {
        let b = rel * a;
        let h = (b.x * b.x + b.y * b.y).sqrt();
        if h > best_h {
            best_h = h;
            best = tristar_geom::angle::wrap(b.y.atan2(b.x) - a.y.atan2(a.x));
        }
    }
    best
}

/// Where an object that lost its support comes to rest: straight below its current centre, back in its resting
/// height and tilt (`t_world_rest`), keeping its heading relative to that rest pose.
pub(crate) fn fall_to_table(t_world_man: &Pose, t_world_rest: &Pose) -> Pose {
    let yaw = yaw_relative(t_world_man, t_world_rest);
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * t_world_rest.rotation;
    let p = t_world_man.translation.vector;
    Pose::from_parts(Translation3::new(p.x, p.y, t_world_rest.translation.vector.z), rot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tristar_percept::shapes::box_mesh;

    #[test]
    fn a_push_through_the_centre_translates_and_an_offset_push_turns() {
        let cube = box_mesh(&Vector3::new(0.06, 0.06, 0.06)).expect("box");
        let pusher = box_mesh(&Vector3::new(0.01, 0.02, 0.02)).expect("box");
        let tool = Body::new(&pusher, 0.003, 1).expect("samples");
        let start = Pose::translation(0.0, 0.0, 0.03);
        let mut obj = PushedObject::new(&cube, start, 0.003).expect("samples");
        // The pusher's +x face starts 5 mm short of the cube's -x face and advances 25 mm along +x.
        for k in 0..=25 {
            let x = -0.03 - 0.005 - 0.005 + k as f64 * 1e-3;
            obj.step(&tool, &Pose::translation(x, 0.0, 0.03));
        }
        let p = obj.pose().translation.vector;
        assert!((p.x - 0.02).abs() < 1.0e-3, "pushed to {p}");
        assert!(p.y.abs() < 1e-3 && (p.z - 0.03).abs() < 1e-12);
        assert!(yaw_relative(&obj.pose(), &start).abs() < 0.02);

        let mut obj = PushedObject::new(&cube, start, 0.003).expect("samples");
        for k in 0..=25 {
            let x = -0.03 - 0.01 + k as f64 * 1e-3;
            obj.step(&tool, &Pose::translation(x, 0.02, 0.03));
        }
        // Pushed along +x at y = +2 cm: the cube turns clockwise (negative yaw) as well.
        assert!(yaw_relative(&obj.pose(), &start) < -0.05);
    }

    #[test]
    fn a_tool_moving_away_does_not_pull() {
        let cube = box_mesh(&Vector3::new(0.06, 0.06, 0.06)).expect("box");
        let pusher = box_mesh(&Vector3::new(0.01, 0.02, 0.02)).expect("box");
        let tool = Body::new(&pusher, 0.003, 1).expect("samples");
        let start = Pose::translation(0.0, 0.0, 0.03);
        let mut obj = PushedObject::new(&cube, start, 0.003).expect("samples");
        for k in 0..20 {
            obj.step(&tool, &Pose::translation(-0.036 - k as f64 * 1e-3, 0.0, 0.03));
        }
        assert_eq!(obj.pose(), start);
    }

    #[test]
    fn a_fallen_object_lands_upright_below_keeping_its_heading() {
        let rest = Pose::translation(0.0, 0.0, 0.02);
        let carried = Pose::from_parts(
            Translation3::new(0.1, -0.05, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.4),
        );
        let landed = fall_to_table(&carried, &rest);
        let p = landed.translation.vector;
        assert!((p - Vector3::new(0.1, -0.05, 0.02)).norm() < 1e-12);
        assert!((yaw_relative(&landed, &rest) - 0.7).abs() < 1e-9);
        // Upright again: its z axis is the world's.
        assert!(((landed.rotation * Vector3::z()) - Vector3::z()).norm() < 1e-9);
        assert!((yaw_relative(&planar_motion(&rest, &Vector2::new(0.01, 0.0), -0.3), &rest) + 0.3).abs() < 1e-12);
    }
}
