//! Bounding boxes: axis-aligned, and oriented minimum-volume boxes; the 24 proper axis orderings of a box.
//!
//! The oriented box improves on the TRI-STAR reference code (original-implementation.md 5.2: PCA start, per-plane
//! 2-D PCA unless OpenCV's rectangle is >5 % smaller, at most 11 rounds). Here every refinement step is the *exact*
//! 2-D minimum-area rectangle (rotating calipers over the convex hull of the projected points), tried about each of
//! the three current axes, keeping the smallest volume, until the volume stops shrinking; it starts both from the
//! PCA axes and from the world axes and keeps the better box. The result is a local optimum that is never worse than
//! the AABB or the PCA box.

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::error::{PerceptError, Result};
use crate::sampling::stride_subset;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3<f64>,
    /// Upper corner.
    pub max: Point3<f64>,
}

impl Aabb {
    /// The bounds of a non-empty point set.
    pub fn from_points(points: &[Point3<f64>]) -> Result<Self> {
        let first = points.first().ok_or(PerceptError::Empty { what: "point set" })?;
        let (mut min, mut max) = (*first, *first);
        for p in points {
            min = min.inf(p);
            max = max.sup(p);
        }
        Ok(Self { min, max })
    }
    /// Full extents.
    pub fn extents(&self) -> Vector3<f64> {
        self.max - self.min
    }
    /// Centre.
    pub fn center(&self) -> Point3<f64> {
        nalgebra::center(&self.min, &self.max)
    }
    /// True when `p` is inside (inclusive).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.min[a] && p[a] <= self.max[a])
    }
}

/// An oriented box: `t_world_box` places the box frame (origin at the centre, axes along the box edges) in the
/// frame of the points. Axes are ordered by extent, longest first, and form a right-handed frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Obb {
    /// Pose of the box frame in the points' frame.
    pub t_world_box: Isometry3<f64>,
    /// Half extents along the box axes, descending.
    pub half_extents: Vector3<f64>,
}

impl Obb {
    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        8.0 * self.half_extents.x * self.half_extents.y * self.half_extents.z
    }
    /// Centre.
    pub fn center(&self) -> Point3<f64> {
        Point3::from(self.t_world_box.translation.vector)
    }
    /// The box axes as columns (unit, right-handed).
    pub fn axes(&self) -> Matrix3<f64> {
        self.t_world_box.rotation.to_rotation_matrix().into_inner()
    }
    /// True when `p` is inside, with tolerance `tol` metres.
    pub fn contains(&self, p: &Point3<f64>, tol: f64) -> bool {
        let l = self.t_world_box.inverse_transform_point(p);
        (0..3).all(|a| l[a].abs() <= self.half_extents[a] + tol)
    }
    /// The 8 corners.
    pub fn corners(&self) -> [Point3<f64>; 8] {
        let h = self.half_extents;
        std::array::from_fn(|i| {
            let l = Point3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            );
            self.t_world_box * l
        })
    }
    /// The box pose under each of the 24 proper axis orderings: `t_world_box * R` for every `R` of
    /// [`proper_axis_orderings`]. The first is the box's own pose.
    pub fn orderings(&self) -> Vec<Isometry3<f64>> {
        proper_axis_orderings()
            .into_iter()
            .map(|r| {
                self.t_world_box
                    * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_rotation_matrix(&r))
            })
            .collect()
    }
}

pub use tristar_geom::so3::proper_axis_orderings;

/// Convex hull of 2-D points (Andrew's monotone chain), counter-clockwise, no collinear points.
pub fn convex_hull_2d(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let mut p: Vec<Point2<f64>> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| (a - o).perp(&(b - o));
    let mut h: Vec<Point2<f64>> = Vec::with_capacity(2 * p.len());
    for q in p.iter() {
        while h.len() >= 2 && cross(&h[h.len() - 2], &h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(*q);
    }
    let lower = h.len() + 1;
    for q in p.iter().rev().skip(1) {
        while h.len() >= lower && cross(&h[h.len() - 2], &h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(*q);
    }
    h.pop();
    h
}

/// Exact minimum-area enclosing rectangle of 2-D points: one side is collinear with a convex-hull edge (Freeman &
/// Shapira), so every hull edge direction is tried. Returns (unit direction of the first side, area).
pub fn min_area_rectangle(points: &[Point2<f64>]) -> Option<(Vector2<f64>, f64)> {
    let h = convex_hull_2d(points);
    if h.len() < 3 {
        return None;
    }
    let mut best: Option<(Vector2<f64>, f64)> = None;
    for i in 0..h.len() {
        let e = h[(i + 1) % h.len()] - h[i];
        let Some(u) = e.try_normalize(0.0) else { continue };
        let v = Vector2::new(-u.y, u.x);
        let (mut a0, mut a1, mut b0, mut b1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for q in &h {
            let a = q.coords.dot(&u);
            let b = q.coords.dot(&v);
            a0 = a0.min(a);
            a1 = a1.max(a);
            b0 = b0.min(b);
            b1 = b1.max(b);
        }
        let area = (a1 - a0) * (b1 - b0);
        if best.is_none_or(|(_, ba)| area < ba) {
            best = Some((u, area));
        }
    }
    best
}

fn extents_in(points: &[Point3<f64>], r: &Matrix3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        let l = r.transpose() * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    (lo, hi)
}

fn fit_box(points: &[Point3<f64>], axes: &Matrix3<f64>) -> (Obb, f64) {
    // orthonormal, right-handed frame from the candidate axes (Gram-Schmidt)
    let c0 = axes.column(0).normalize();
    let c1 = (axes.column(1) - c0 * c0.dot(&axes.column(1))).normalize();
    let c2 = c0.cross(&c1);
    let r0 = Matrix3::from_columns(&[c0, c1, c2]);
    let (lo, hi) = extents_in(points, &r0);
    let half = (hi - lo) / 2.0;
    // order axes by extent, descending, right-handed
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| half[b].total_cmp(&half[a]).then(a.cmp(&b)));
    let a0 = r0.column(idx[0]).into_owned();
    let a1 = r0.column(idx[1]).into_owned();
    let r = Matrix3::from_columns(&[a0, a1, a0.cross(&a1)]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    // extents and centre in the exact stored frame
    let rm = rot.to_rotation_matrix().into_inner();
    let (lo, hi) = extents_in(points, &rm);
    let obb = Obb {
        t_world_box: Isometry3::from_parts(Translation3::from(rm * ((hi + lo) / 2.0)), rot),
        half_extents: (hi - lo) / 2.0,
    };
    let v = obb.volume();
    (obb, v)
}

fn refine(points: &[Point3<f64>], start: Matrix3<f64>) -> (Obb, f64) {
    let mut axes = start;
    let (mut best, mut best_v) = fit_box(points, &axes);
    for _ in 0..50 {
        let mut improved = false;
        let mut cand_axes = axes;
        for k in 0..3 {
            let a = axes.column(k).into_owned();
            let b = axes.column((k + 1) % 3).into_owned();
            let c = a.cross(&b);
            let proj: Vec<Point2<f64>> =
                points.iter().map(|p| Point2::new(p.coords.dot(&b), p.coords.dot(&c))).collect();
            let Some((u, _)) = min_area_rectangle(&proj) else { continue };
            let nb = b * u.x + c * u.y;
            let nc = a.cross(&nb);
            let m = Matrix3::from_columns(&[a, nb, nc]);
            let (obb, v) = fit_box(points, &m);
            if v < best_v * (1.0 - 1e-9) {
                best = obb;
                best_v = v;
                cand_axes = m;
                improved = true;
            }
        }
        axes = cand_axes;
        if !improved {
            break;
        }
    }
    (best, best_v)
}

/// The PCA box: axes from the eigenvectors of the point covariance.
pub fn pca_obb(points: &[Point3<f64>]) -> Result<Obb> {
    if points.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "oriented bounding box", needed: 3, got: points.len() });
    }
    crate::cloud::check_finite_points("point", points)?;
    Ok(fit_box(points, &pca_axes(points)).0)
}

fn pca_axes(points: &[Point3<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut c = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        c += d * d.transpose();
    }
    let e = nalgebra::SymmetricEigen::new(c / n);
    let mut v = e.eigenvectors;
    if v.determinant() < 0.0 {
        v.set_column(2, &(-v.column(2)));
    }
    v
}

/// An (approximately) minimum-volume oriented box; see the module docs for the method. Needs 3 or more finite
/// points. Flat or collinear sets give zero extents along the missing directions.
pub fn min_volume_obb(points: &[Point3<f64>]) -> Result<Obb> {
    if points.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "oriented bounding box", needed: 3, got: points.len() });
    }
    crate::cloud::check_finite_points("point", points)?;
    let (a, va) = refine(points, pca_axes(points));
    let (b, vb) = refine(points, Matrix3::identity());
    Ok(if vb < va * (1.0 - 1e-9) { b } else { a })
}

/// [`min_volume_obb`] of many points, fast: the box's axes from an even subset of at most `n` of them
/// ([`stride_subset`]; the box search is the costly part), its centre and extents then measured on all the points
/// along those axes, longest first. The same as [`min_volume_obb`] for at most `n` points.
pub fn min_volume_obb_of_subset(points: &[Point3<f64>], n: usize) -> Result<Obb> {
    let sub = stride_subset(points, n);
    let obb = min_volume_obb(&sub)?;
    if sub.len() == points.len() {
        return Ok(obb);
    }
    let r = obb.t_world_box.rotation;
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for p in points {
        let l = r.inverse() * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    let half = (hi - lo) / 2.0;
    let centre = r * ((hi + lo) / 2.0);
    // The subset's order of the axes holds unless the full extents swap two of them; re-sort then.
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| half[b].total_cmp(&half[a]).then(a.cmp(&b)));
    let m = r.to_rotation_matrix().into_inner();
    let (a0, a1) = (m.column(idx[0]).into_owned(), m.column(idx[1]).into_owned());
    let rm = Matrix3::from_columns(&[a0, a1, a0.cross(&a1)]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rm));
    Ok(Obb {
        t_world_box: Isometry3::from_parts(Translation3::from(centre), rot),
        half_extents: Vector3::new(half[idx[0]], half[idx[1]], half[idx[2]]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sample_uniform;
    use crate::shapes::{box_mesh, hammer_mesh};
    use proptest::prelude::*;

    #[test]
    fn twenty_four_distinct_proper_rotations() {
        let r = proper_axis_orderings();
        assert_eq!(r.len(), 24);
        assert_eq!(r[0], Rotation3::identity());
        for (i, a) in r.iter().enumerate() {
            let m = a.matrix();
            assert!((m.determinant() - 1.0).abs() < 1e-12);
            assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-12);
            for b in &r[i + 1..] {
                assert!((a.matrix() - b.matrix()).norm() > 0.5);
            }
        }
    }

    #[test]
    fn min_rectangle_of_rotated_rectangle() {
        let th: f64 = 0.4;
        let (u, v) = (Vector2::new(th.cos(), th.sin()), Vector2::new(-th.sin(), th.cos()));
        let pts: Vec<Point2<f64>> = (0..200)
            .map(|i| {
                let a = (i % 20) as f64 / 19.0 * 3.0;
                let b = (i / 20) as f64 / 9.0;
                Point2::from(u * a + v * b)
            })
            .collect();
        let (dir, area) = min_area_rectangle(&pts).unwrap();
        assert!((area - 3.0).abs() < 1e-9);
        assert!(dir.dot(&u).abs() > 1.0 - 1e-9 || dir.dot(&v).abs() > 1.0 - 1e-9);
    }

    #[test]
    fn rotated_box_is_recovered_exactly() {
        let m = box_mesh(&Vector3::new(0.3, 0.1, 0.05)).unwrap();
        let t =
            Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::from_euler_angles(0.5, -0.3, 1.2));
        let pts: Vec<Point3<f64>> = m.vertices().iter().map(|v| t * v).collect();
        let mut dense = sample_uniform(&m, 2000, 1).unwrap().transformed(&t).points().to_vec();
        dense.extend(pts);
        let obb = min_volume_obb(&dense).unwrap();
        assert!((obb.volume() - 0.3 * 0.1 * 0.05).abs() < 1e-9, "{}", obb.volume());
        assert!((obb.half_extents - Vector3::new(0.15, 0.05, 0.025)).norm() < 1e-9);
        assert!((obb.center() - Point3::new(1.0, 2.0, 3.0)).norm() < 1e-9);
        let x = obb.axes().column(0).into_owned();
        assert!(x.dot(&(t.rotation * Vector3::x())).abs() > 1.0 - 1e-9);
    }

    #[test]
    fn hammer_obb_beats_pca_and_aabb() {
        let c = sample_uniform(&hammer_mesh().unwrap(), 3000, 2).unwrap();
        let t = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(0.3, 0.8, -0.4));
        let pts = c.transformed(&t).points().to_vec();
        let obb = min_volume_obb(&pts).unwrap();
        let pca = pca_obb(&pts).unwrap();
        let aabb = Aabb::from_points(&pts).unwrap();
        let va = aabb.extents().iter().product::<f64>();
        assert!(obb.volume() <= pca.volume() * (1.0 + 1e-12));
        assert!(obb.volume() < va);
        // the hammer's own box: 0.14 x 0.035 x 0.32 (head + striker along x, handle + head along z)
        let truth = 0.32 * 0.14 * 0.035;
        assert!(obb.volume() < truth * 1.02, "{} vs {}", obb.volume(), truth);
        assert_eq!(obb.orderings().len(), 24);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn obb_contains_all_points(pts in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -0.2f64..0.2), 4..60),
                                   ax in -3.0f64..3.0, ay in -3.0f64..3.0, az in -3.0f64..3.0) {
            let r = UnitQuaternion::from_euler_angles(ax, ay, az);
            let p: Vec<Point3<f64>> = pts.iter().map(|&(x, y, z)| r * Point3::new(x, y, z)).collect();
            let obb = min_volume_obb(&p).unwrap();
            for q in &p {
                prop_assert!(obb.contains(q, 1e-9));
            }
            let m = obb.axes();
            prop_assert!((m.determinant() - 1.0).abs() < 1e-9);
            prop_assert!(obb.half_extents.x >= obb.half_extents.y - 1e-12 && obb.half_extents.y >= obb.half_extents.z - 1e-12);
            let aabb = Aabb::from_points(&p).unwrap();
            prop_assert!(obb.volume() <= aabb.extents().iter().product::<f64>() * (1.0 + 1e-9));
        }
    }
}
