//! Triangle meshes, and the one adapter module to parry3d-f64 (ray casting, closest points, inside tests).
//!
//! parry's types never leave this module: every public signature uses nalgebra.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::{CompositeShapeRef, TriMesh, TriMeshFlags};
use serde::{Deserialize, Serialize};

use crate::cloud::{PointCloud, check_finite_points};
use crate::error::{PerceptError, Result};

#[inline]
fn pv(p: &Point3<f64>) -> PVec {
    PVec::new(p.x, p.y, p.z)
}

#[inline]
fn np(v: PVec) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// A triangle mesh in metres, counter-clockwise faces seen from outside (outward normals).
///
/// Construction validates the input (finite vertices, face indices in range, positive total area) and builds a
/// parry `TriMesh` with oriented pseudo-normals, so inside tests and signed distances work on closed meshes.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "MeshData", into = "MeshData")]
pub struct TriangleMesh {
    vertices: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
    shape: TriMesh,
}

#[derive(Serialize, Deserialize)]
struct MeshData {
    vertices: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
}

impl TryFrom<MeshData> for TriangleMesh {
    type Error = PerceptError;
    fn try_from(d: MeshData) -> Result<Self> {
        TriangleMesh::new(d.vertices, d.faces)
    }
}

impl From<TriangleMesh> for MeshData {
    fn from(m: TriangleMesh) -> Self {
        MeshData { vertices: m.vertices, faces: m.faces }
    }
}

impl std::fmt::Debug for TriangleMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriangleMesh")
            .field("vertices", &self.vertices.len())
            .field("faces", &self.faces.len())
            .finish()
    }
}

impl PartialEq for TriangleMesh {
    fn eq(&self, other: &Self) -> bool {
        self.vertices == other.vertices && self.faces == other.faces
    }
}

/// Where a ray hit a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance along the (unit) ray direction, m.
    pub distance: f64,
    /// The hit point.
    pub point: Point3<f64>,
    /// The surface normal at the hit (unit).
    pub normal: Vector3<f64>,
    /// The face that was hit, when known.
    pub face: Option<usize>,
}

/// The closest point of a mesh to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// The closest point on the surface.
    pub point: Point3<f64>,
    /// The face it lies on.
    pub face: usize,
    /// Unsigned distance, m.
    pub distance: f64,
}

impl TriangleMesh {
    /// Builds a mesh. Errors: [`PerceptError::Empty`] (no vertex or face), [`PerceptError::NonFinite`],
    /// [`PerceptError::FaceIndex`], [`PerceptError::ZeroArea`].
    pub fn new(vertices: Vec<Point3<f64>>, faces: Vec<[u32; 3]>) -> Result<Self> {
        if vertices.is_empty() {
            return Err(PerceptError::Empty { what: "mesh vertex list" });
        }
        if faces.is_empty() {
            return Err(PerceptError::Empty { what: "mesh face list" });
        }
        check_finite_points("vertex", &vertices)?;
        for (fi, f) in faces.iter().enumerate() {
            for &i in f {
                if i as usize >= vertices.len() {
                    return Err(PerceptError::FaceIndex { face: fi, index: i as usize, vertex_count: vertices.len() });
                }
            }
        }
        let area: f64 = faces.iter().map(|f| tri_area(&vertices, f)).sum();
        let scale = vertices.iter().fold(0.0f64, |m, v| m.max(v.coords.amax()));
        if area.partial_cmp(&(1e-14 * scale * scale).max(f64::MIN_POSITIVE)) != Some(std::cmp::Ordering::Greater) {
            return Err(PerceptError::ZeroArea { faces: faces.len() });
        }
        let shape = TriMesh::with_flags(vertices.iter().map(pv).collect(), faces.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| PerceptError::InvalidParameter { name: "mesh", message: format!("{e:?}") })?;
        Ok(Self { vertices, faces, shape })
    }

    /// The vertices.
    pub fn vertices(&self) -> &[Point3<f64>] {
        &self.vertices
    }

    /// The faces (vertex indices, counter-clockwise from outside).
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The corners of face `i`.
    pub fn triangle(&self, i: usize) -> [Point3<f64>; 3] {
        let f = self.faces[i];
        [self.vertices[f[0] as usize], self.vertices[f[1] as usize], self.vertices[f[2] as usize]]
    }

    /// Area of face `i`, m².
    pub fn face_area(&self, i: usize) -> f64 {
        tri_area(&self.vertices, &self.faces[i])
    }

    /// Total surface area, m².
    pub fn area(&self) -> f64 {
        (0..self.faces.len()).map(|i| self.face_area(i)).sum()
    }

    /// Unit normal of face `i` (zero for a degenerate face).
    pub fn face_normal(&self, i: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(&(c - a)).try_normalize(0.0).unwrap_or_else(Vector3::zeros)
    }

    /// Area-weighted vertex normals (unit; zero for an isolated vertex).
    pub fn vertex_normals(&self) -> Vec<Vector3<f64>> {
        let mut n = vec![Vector3::zeros(); self.vertices.len()];
        for f in &self.faces {
            let (a, b, c) = (self.vertices[f[0] as usize], self.vertices[f[1] as usize], self.vertices[f[2] as usize]);
            let w = (b - a).cross(&(c - a));
            for &i in f {
                n[i as usize] += w;
            }
        }
        n.into_iter().map(|v| v.try_normalize(0.0).unwrap_or_else(Vector3::zeros)).collect()
    }

    /// The mesh moved by `t_b_a` (mesh given in frame a comes back in frame b).
    pub fn transformed(&self, t_b_a: &Isometry3<f64>) -> Result<Self> {
        Self::new(self.vertices.iter().map(|v| t_b_a * v).collect(), self.faces.clone())
    }

    /// The mesh scaled about the origin by a positive per-axis factor.
    pub fn scaled(&self, s: &Vector3<f64>) -> Result<Self> {
        Self::new(self.vertices.iter().map(|v| Point3::from(v.coords.component_mul(s))).collect(), self.faces.clone())
    }

    /// Volume enclosed by the surface (signed: positive for a closed mesh with outward normals), m³.
    pub fn volume(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| {
                let (a, b, c) =
                    (self.vertices[f[0] as usize], self.vertices[f[1] as usize], self.vertices[f[2] as usize]);
                a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
            })
            .sum()
    }

    /// The vertices as a point cloud, with vertex normals.
    pub fn vertex_cloud(&self) -> PointCloud {
        PointCloud::from_parts_unchecked(self.vertices.clone(), Some(self.vertex_normals()), None)
    }

    /// The closest point on the surface.
    pub fn closest_point(&self, p: &Point3<f64>) -> ClosestPoint {
        let (proj, (face, _)) = self.shape.project_local_point_and_get_location(pv(p), false);
        let point = np(proj.point);
        ClosestPoint { point, face: face as usize, distance: (point - p).norm() }
    }

    /// True when `p` is inside the closed surface (uses oriented pseudo-normals; meaningless for open meshes).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        self.shape.contains_local_point(pv(p))
    }

    /// [`Self::closest_point`] and [`Self::contains`] from one projection (the inside test reads the oriented
    /// pseudo-normal at the closest point, as `contains` does), at the cost of one query instead of two.
    pub fn closest_point_and_inside(&self, p: &Point3<f64>) -> (ClosestPoint, bool) {
        let (proj, (face, _)) = self.shape.project_local_point_and_get_location(pv(p), false);
        let point = np(proj.point);
        (ClosestPoint { point, face: face as usize, distance: (point - p).norm() }, proj.is_inside)
    }

    /// Signed distance: negative inside, positive outside, m.
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        let (cp, inside) = self.closest_point_and_inside(p);
        if inside { -cp.distance } else { cp.distance }
    }

    /// How far `other`, placed at `t_self_other` (the pose of its frame in this mesh's), can move along
    /// `direction` (unit, this mesh's frame) before its surface touches this one's: the time of impact of the
    /// translation, exact for every pair of features (vertex, edge, face), so a flat face against a cylinder's side
    /// or an edge across an edge is met where it touches, which vertices alone miss. `None` when they do not meet
    /// within `max_distance`; `Some(0.0)` when they already touch or cross (m). The surfaces are cast, not the
    /// solids: a mesh wholly inside the other meets its surface from within ([`Self::contains`] tells).
    pub fn translation_to_touch(
        &self,
        t_self_other: &Isometry3<f64>,
        other: &TriangleMesh,
        direction: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<f64> {
        use parry3d_f64::math::{Pose, Rot3};
        let t = t_self_other.translation.vector;
        let q = t_self_other.rotation;
        let pose = Pose::from_parts(PVec::new(t.x, t.y, t.z), Rot3::from_xyzw(q.i, q.j, q.k, q.w));
        let options = parry3d_f64::query::ShapeCastOptions {
            stop_at_penetration: true,
            ..parry3d_f64::query::ShapeCastOptions::with_max_time_of_impact(max_distance)
        };
        let v = PVec::new(direction.x, direction.y, direction.z);
        parry3d_f64::query::cast_shapes(&Pose::identity(), PVec::ZERO, &self.shape, &pose, v, &other.shape, options)
            .ok()
            .flatten()
            .map(|hit| hit.time_of_impact)
    }

    /// The first hit of the ray `origin + t * direction` (direction need not be unit; `distance` is in metres
    /// along the unit direction) with `t <= max_distance`, front or back faces. `None` on a miss or a zero
    /// direction.
    pub fn cast_ray(&self, origin: &Point3<f64>, direction: &Vector3<f64>, max_distance: f64) -> Option<RayHit> {
        let d = direction.try_normalize(0.0)?;
        let ray = Ray::new(pv(origin), PVec::new(d.x, d.y, d.z));
        let hit = self.shape.cast_local_ray_and_get_normal(&ray, max_distance, false)?;
        let n = Vector3::new(hit.normal.x, hit.normal.y, hit.normal.z);
        // The triangle's index is the hit's sub-shape; its `feature` is the triangle's own (front or back side).
        let face = (hit.subshape as usize) < self.faces.len();
        let face = face.then_some(hit.subshape as usize);
        Some(RayHit { distance: hit.time_of_impact, point: origin + d * hit.time_of_impact, normal: n, face })
    }

    /// The first face the ray `origin + t * direction` (`direction` unit) meets with `t <= max_distance`, front or
    /// back, and its `t`: the cheaper query for many rays (no normal, no hit point).
    pub fn first_hit(&self, origin: &Point3<f64>, direction: &Vector3<f64>, max_distance: f64) -> Option<(usize, f64)> {
        let ray = Ray::new(pv(origin), PVec::new(direction.x, direction.y, direction.z));
        let (face, t) = CompositeShapeRef(&self.shape).cast_local_ray(&ray, max_distance, false)?;
        Some((face as usize, t))
    }

    /// Axis-aligned bounds `(min, max)` of the vertices.
    pub fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = self.vertices[0];
        let mut hi = self.vertices[0];
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }
}

pub(crate) fn tri_area(v: &[Point3<f64>], f: &[u32; 3]) -> f64 {
    let (a, b, c) = (v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]);
    0.5 * (b - a).cross(&(c - a)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::box_mesh;
    use approx::assert_relative_eq;

    #[test]
    fn box_mesh_measures() {
        let m = box_mesh(&Vector3::new(1.0, 2.0, 3.0)).unwrap();
        assert_relative_eq!(m.area(), 2.0 * (2.0 + 3.0 + 6.0), epsilon = 1e-12);
        assert_relative_eq!(m.volume(), 6.0, epsilon = 1e-12);
        for i in 0..12 {
            let [a, b, c] = m.triangle(i);
            let centre = (a.coords + b.coords + c.coords) / 3.0;
            assert!(m.face_normal(i).dot(&centre) > 0.0, "face {i} points inwards");
        }
    }

    #[test]
    fn inside_outside_and_signed_distance() {
        let m = box_mesh(&Vector3::new(1.0, 1.0, 1.0)).unwrap();
        assert!(m.contains(&Point3::new(0.1, 0.2, -0.3)));
        assert!(!m.contains(&Point3::new(0.6, 0.0, 0.0)));
        assert_relative_eq!(m.signed_distance(&Point3::new(0.0, 0.0, 0.3)), -0.2, epsilon = 1e-12);
        assert_relative_eq!(m.signed_distance(&Point3::new(0.0, 0.0, 0.7)), 0.2, epsilon = 1e-12);
    }

    #[test]
    fn one_projection_agrees_with_closest_point_and_contains() {
        // On the hammer (concave corners, edges and vertices as closest features) over a grid around it.
        let m = crate::shapes::hammer_mesh().unwrap();
        let (lo, hi) = m.bounds();
        let mut inside = 0;
        for i in 0..12 {
            for j in 0..12 {
                for k in 0..12 {
                    let t = Vector3::new(i as f64, j as f64, k as f64) / 11.0;
                    let p = Point3::from(
                        lo.coords - Vector3::repeat(0.01) + (hi - lo + Vector3::repeat(0.02)).component_mul(&t),
                    );
                    let (cp, is_in) = m.closest_point_and_inside(&p);
                    assert_eq!(is_in, m.contains(&p), "at {p}");
                    assert_relative_eq!(cp.distance, m.closest_point(&p).distance, epsilon = 1e-12);
                    inside += usize::from(is_in);
                }
            }
        }
        assert!(inside > 10, "the grid reaches inside the hammer ({inside} points)");
    }

    #[test]
    fn ray_hits_front_face() {
        let m = box_mesh(&Vector3::new(1.0, 1.0, 1.0)).unwrap();
        let h = m.cast_ray(&Point3::new(-2.0, 0.1, 0.1), &Vector3::new(3.0, 0.0, 0.0), 10.0).unwrap();
        assert_relative_eq!(h.distance, 1.5, epsilon = 1e-12);
        assert_relative_eq!(h.normal, Vector3::new(-1.0, 0.0, 0.0), epsilon = 1e-12);
        assert!(m.cast_ray(&Point3::new(-2.0, 0.1, 0.1), &Vector3::new(-1.0, 0.0, 0.0), 10.0).is_none());
    }

    #[test]
    fn a_translation_touches_where_an_edge_meets_a_face() {
        // A 2 cm cube turned 45° about z (its edge 14.1 mm from its axis) moving along +x towards a 10 cm cube whose
        // face is at x = 50 mm, from 100 mm: the edge arrives after 100 - 50 - 14.14 mm, between the face's vertices.
        let wall = box_mesh(&Vector3::new(0.1, 0.1, 0.1)).unwrap();
        let cube = box_mesh(&Vector3::new(0.02, 0.02, 0.02)).unwrap();
        let t = Isometry3::from_parts(
            nalgebra::Translation3::new(-0.1, 0.0, 0.0),
            nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_4),
        );
        let s = wall.translation_to_touch(&t, &cube, &Vector3::x(), 0.2).unwrap();
        assert!((s - (0.05 - 0.01 * std::f64::consts::SQRT_2)).abs() < 1e-6, "{s}");
        // Away from it, or not far enough: no touch; across the face: 0. Surfaces, not solids: the cube wholly inside
        // the wall meets its face from within.
        assert!(wall.translation_to_touch(&t, &cube, &-Vector3::x(), 0.2).is_none());
        assert!(wall.translation_to_touch(&t, &cube, &Vector3::x(), 0.03).is_none());
        let across = Isometry3::translation(0.05, 0.0, 0.0);
        assert_eq!(wall.translation_to_touch(&across, &cube, &Vector3::x(), 0.2), Some(0.0));
        let within = wall.translation_to_touch(&Isometry3::identity(), &cube, &Vector3::x(), 0.2).unwrap();
        assert!((within - 0.04).abs() < 1e-9, "{within}");
    }

    #[test]
    fn bad_meshes_are_typed_errors() {
        let v = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
        assert!(matches!(
            TriangleMesh::new(v.clone(), vec![[0, 1, 3]]),
            Err(PerceptError::FaceIndex { face: 0, index: 3, vertex_count: 3 })
        ));
        let line = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0)];
        assert!(matches!(TriangleMesh::new(line, vec![[0, 1, 2]]), Err(PerceptError::ZeroArea { .. })));
        assert!(matches!(TriangleMesh::new(v.clone(), vec![]), Err(PerceptError::Empty { .. })));
        let mut nan = v;
        nan[2].y = f64::NAN;
        assert!(matches!(TriangleMesh::new(nan, vec![[0, 1, 2]]), Err(PerceptError::NonFinite { index: 2, .. })));
    }
}
