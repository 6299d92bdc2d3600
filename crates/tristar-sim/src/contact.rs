//! Contacts between sampled meshes, for the evaluators that measure geometry rather than motion: where a knock
//! first lands, how deep a stirring tool sits in its container, where a blade's edge runs, where a screwdriver's tip
//! sits. What moves is decided by the rigid-body world ([`crate::rigid`]).
//!
//! # Contacts
//! Each body is its mesh plus a fixed set of surface samples ([`Body`]: every vertex and an area-weighted uniform
//! sample about `spacing` apart, seeded, so the same mesh gives the same samples). A contact is a sample of one body
//! that lies inside (or within a margin of) the other body's closed mesh; its normal is the other body's outward
//! normal at the closest surface point ([`touches`]). Bounding spheres and boxes skip far samples, so a query costs
//! a handful of closest-point and inside tests near the contact and nothing elsewhere.
//!
//! All of it is deterministic: fixed samples, fixed iteration order, no randomness at run time.

use std::cell::RefCell;
use std::collections::HashMap;

use nalgebra::{Point3, Vector3};
use tristar_geom::Pose;
use tristar_percept::TriangleMesh;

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
