//! Constructive solids as signed distance functions: the modeller behind the object generator.
//!
//! A [`Solid`] is a tree of primitives (boxes, cylinders, capsules, spheres, ellipsoids, tori, surfaces of
//! revolution from a profile, prisms extruded from a polygon) combined by union, intersection, difference and rigid
//! placement. Its signed distance is negative inside. `super::polygonize` turns it into a closed triangle mesh.
//! Every solid is plain data (serde), so an object's recipe can be stored beside its mesh.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

/// A solid, in metres, in its own frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Solid {
    /// A sphere of `radius` at the origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// An axis-aligned box centred at the origin with half extents `half`, edges rounded by `rounding` (0 for sharp).
    Box {
        /// Half extents, m.
        half: Vector3<f64>,
        /// Edge radius, m (at most the smallest half extent).
        rounding: f64,
    },
    /// A cylinder along z, centred at the origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half its height, m.
        half_height: f64,
    },
    /// A capsule along z: the points within `radius` of the segment from −`half_length` to +`half_length` on z.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half the length of the core segment, m.
        half_length: f64,
    },
    /// An ellipsoid with semi-axes `radii` along x, y, z (its distance is a close bound, exact on the axes).
    Ellipsoid {
        /// Semi-axes, m.
        radii: Vector3<f64>,
    },
    /// A torus in the xy plane: a circle of radius `minor` swept around a circle of radius `major`.
    Torus {
        /// Radius of the centre circle, m.
        major: f64,
        /// Radius of the tube, m.
        minor: f64,
    },
    /// A surface of revolution about z: the closed polygon `profile` in the (r, z) half-plane (r ≥ 0) revolved.
    Lathe {
        /// Polygon vertices (r, z), m, in order; closed implicitly.
        profile: Vec<Point2<f64>>,
    },
    /// A prism: the closed polygon `polygon` in the xy plane extruded from z = −`half_height` to +`half_height`.
    Prism {
        /// Polygon vertices (x, y), m, in order; closed implicitly.
        polygon: Vec<Point2<f64>>,
        /// Half the extrusion height, m.
        half_height: f64,
    },
    /// The union of solids.
    Union(Vec<Solid>),
    /// The intersection of solids.
    Intersection(Vec<Solid>),
    /// The first solid with the second carved out of it.
    Difference(Box<Solid>, Box<Solid>),
    /// A solid placed by a pose: `t_parent_child` is the child solid's frame in the parent's.
    Placed {
        /// Pose of the child's frame in this solid's frame.
        t_parent_child: Pose,
        /// The child.
        solid: Box<Solid>,
    },
}

impl Solid {
    /// Places this solid at `t_parent_child`.
    pub fn placed(self, t_parent_child: Pose) -> Solid {
        Solid::Placed { t_parent_child, solid: Box::new(self) }
    }

    /// This solid with `other` carved out.
    pub fn minus(self, other: Solid) -> Solid {
        Solid::Difference(Box::new(self), Box::new(other))
    }

    /// The signed distance from `p` to the surface: negative inside, positive outside.
    ///
    /// Exact for primitives and for rigid placement; for unions, intersections and differences it is a bound that
    /// is exact in sign, as usual for CSG distance fields.
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        match self {
            Solid::Sphere { radius } => p.coords.norm() - radius,
            Solid::Box { half, rounding } => {
                let r = rounding.clamp(0.0, half.min());
                let q = p.coords.abs() - (half - Vector3::repeat(r));
                q.sup(&Vector3::zeros()).norm() + q.max().min(0.0) - r
            }
            Solid::Cylinder { radius, half_height } => {
                extrude(Vector2::new(p.x, p.y).norm() - radius, p.z, *half_height)
            }
            Solid::Capsule { radius, half_length } => {
                let z = p.z.clamp(-half_length, *half_length);
                (p - Point3::new(0.0, 0.0, z)).norm() - radius
            }
            Solid::Ellipsoid { radii } => {
                let k0 = p.coords.component_div(radii).norm();
                let k1 = p.coords.component_div(&radii.component_mul(radii)).norm();
                if k1 == 0.0 { -radii.min() } else { k0 * (k0 - 1.0) / k1 }
            }
            Solid::Torus { major, minor } => Vector2::new(Vector2::new(p.x, p.y).norm() - major, p.z).norm() - minor,
            Solid::Lathe { profile } => polygon_distance(profile, &Point2::new(Vector2::new(p.x, p.y).norm(), p.z)),
            Solid::Prism { polygon, half_height } => {
                extrude(polygon_distance(polygon, &Point2::new(p.x, p.y)), p.z, *half_height)
            }
            Solid::Union(parts) => parts.iter().map(|s| s.distance(p)).fold(f64::INFINITY, f64::min),
            Solid::Intersection(parts) => parts.iter().map(|s| s.distance(p)).fold(f64::NEG_INFINITY, f64::max),
            Solid::Difference(a, b) => a.distance(p).max(-b.distance(p)),
            Solid::Placed { t_parent_child, solid } => solid.distance(&t_parent_child.inverse_transform_point(p)),
        }
    }

    /// An axis-aligned box (min, max) that holds the solid.
    pub fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        let cube = |h: Vector3<f64>| (Point3::from(-h), Point3::from(h));
        match self {
            Solid::Sphere { radius } => cube(Vector3::repeat(*radius)),
            Solid::Box { half, .. } => cube(*half),
            Solid::Cylinder { radius, half_height } => cube(Vector3::new(*radius, *radius, *half_height)),
            Solid::Capsule { radius, half_length } => cube(Vector3::new(*radius, *radius, half_length + radius)),
            Solid::Ellipsoid { radii } => cube(*radii),
            Solid::Torus { major, minor } => cube(Vector3::new(major + minor, major + minor, *minor)),
            Solid::Lathe { profile } => {
                let r = profile.iter().fold(0.0f64, |m, q| m.max(q.x.abs()));
                let (z0, z1) =
                    profile.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q.y), b.max(q.y)));
                (Point3::new(-r, -r, z0), Point3::new(r, r, z1))
            }
            Solid::Prism { polygon, half_height } => {
                let init = (
                    Point3::new(f64::INFINITY, f64::INFINITY, -half_height),
                    Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, *half_height),
                );
                polygon.iter().fold(init, |(lo, hi), q| {
                    (Point3::new(lo.x.min(q.x), lo.y.min(q.y), lo.z), Point3::new(hi.x.max(q.x), hi.y.max(q.y), hi.z))
                })
            }
            Solid::Union(parts) => {
                parts.iter().map(Solid::bounds).fold(empty_bounds(), |a, b| (a.0.inf(&b.0), a.1.sup(&b.1)))
            }
            Solid::Intersection(parts) => parts
                .iter()
                .map(Solid::bounds)
                .reduce(|a, b| (a.0.sup(&b.0), a.1.inf(&b.1)))
                .unwrap_or_else(empty_bounds),
            Solid::Difference(a, _) => a.bounds(),
            Solid::Placed { t_parent_child, solid } => {
                let (lo, hi) = solid.bounds();
                let mut out = empty_bounds();
                for i in 0..8 {
                    let c = Point3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    );
                    let q = t_parent_child * c;
                    out = (out.0.inf(&q), out.1.sup(&q));
                }
                out
            }
        }
    }
}

fn empty_bounds() -> (Point3<f64>, Point3<f64>) {
    (Point3::from(Vector3::repeat(f64::INFINITY)), Point3::from(Vector3::repeat(f64::NEG_INFINITY)))
}

/// The distance of an extrusion: a 2-D distance `d` in the section, extruded over |z| ≤ h.
fn extrude(d: f64, z: f64, h: f64) -> f64 {
    let w = Vector2::new(d, z.abs() - h);
    w.x.max(w.y).min(0.0) + w.sup(&Vector2::zeros()).norm()
}

/// The signed distance from `p` to a closed polygon (negative inside), by the even-odd rule.
fn polygon_distance(poly: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    if poly.is_empty() {
        return f64::INFINITY;
    }
    let mut d = (p - poly[0]).norm_squared();
    let mut sign = 1.0;
    let n = poly.len();
    for i in 0..n {
        let (vi, vj) = (poly[i], poly[(i + n - 1) % n]);
        let e = vj - vi;
        let w = p - vi;
        let len2 = e.norm_squared();
        let t = if len2 > 0.0 { (w.dot(&e) / len2).clamp(0.0, 1.0) } else { 0.0 };
        d = d.min((w - e * t).norm_squared());
        let c = (p.y >= vi.y, p.y < vj.y, e.x * w.y > e.y * w.x);
        if (c.0 && c.1 && c.2) || (!c.0 && !c.1 && !c.2) {
            sign = -sign;
        }
    }
    sign * d.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn primitive_distances() {
        let p = Point3::new(0.3, 0.0, 0.0);
        assert_relative_eq!(Solid::Sphere { radius: 0.1 }.distance(&p), 0.2, epsilon = 1e-15);
        let b = Solid::Box { half: Vector3::new(0.1, 0.2, 0.3), rounding: 0.0 };
        assert_relative_eq!(b.distance(&p), 0.2, epsilon = 1e-15);
        assert_relative_eq!(b.distance(&Point3::origin()), -0.1, epsilon = 1e-15);
        let c = Solid::Cylinder { radius: 0.1, half_height: 0.5 };
        assert_relative_eq!(c.distance(&Point3::new(0.0, 0.0, 0.7)), 0.2, epsilon = 1e-15);
        let square = vec![Point2::new(0.0, -0.1), Point2::new(0.1, -0.1), Point2::new(0.1, 0.1), Point2::new(0.0, 0.1)];
        // A square profile revolved is a cylinder of radius 0.1 and height 0.2.
        let lathe = Solid::Lathe { profile: square };
        assert_relative_eq!(lathe.distance(&Point3::new(0.0, 0.25, 0.0)), 0.15, epsilon = 1e-15);
        assert_relative_eq!(lathe.distance(&Point3::new(0.0, 0.05, 0.0)), -0.05, epsilon = 1e-15);
    }

    #[test]
    fn csg_and_placement() {
        let s = Solid::Sphere { radius: 0.1 }.placed(Pose::translation(1.0, 0.0, 0.0));
        assert_relative_eq!(s.distance(&Point3::new(1.0, 0.0, 0.0)), -0.1, epsilon = 1e-15);
        let (lo, hi) = s.bounds();
        assert_relative_eq!(lo, Point3::new(0.9, -0.1, -0.1), epsilon = 1e-15);
        assert_relative_eq!(hi, Point3::new(1.1, 0.1, 0.1), epsilon = 1e-15);
        let hollow = Solid::Sphere { radius: 0.2 }.minus(Solid::Sphere { radius: 0.1 });
        assert!(hollow.distance(&Point3::origin()) > 0.0);
        assert!(hollow.distance(&Point3::new(0.15, 0.0, 0.0)) < 0.0);
    }
}
