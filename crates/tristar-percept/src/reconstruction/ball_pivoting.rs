//! Ball-pivoting surface reconstruction (Bernardini et al. 1999), as MeshLab's filter that the paper used.
//!
//! A ball of radius ρ is laid on three points (a *seed* triangle whose ball holds no other point and lies on the
//! side the point normals point to), then rolled about each edge of the front until it touches a new point; the
//! edge and that point make a new triangle. Edges where the ball finds nothing, or only a point that would make the
//! surface non-manifold, stay on the boundary. With several radii (ascending) every later radius first retries the
//! boundary left by the smaller ones, then seeds where no triangle reached, so a larger ball bridges gaps the
//! smaller one fell through.
//!
//! Conventions: the input cloud must carry outward-oriented normals; faces come out counter-clockwise seen from the
//! side the normals point to. Every directed edge is used at most once, so the result is edge-manifold and
//! consistently oriented (it may have boundaries: see `holes`). Deterministic: points and candidates are visited
//! in index order, ties broken by index.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Point3, Vector3};

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;

/// The output of [`ball_pivoting`]: faces over the input points (unused points stay as unreferenced vertices).
#[derive(Debug, Clone, PartialEq)]
pub struct PivotedSurface {
    /// The faces, indices into the input cloud's points.
    pub faces: Vec<[u32; 3]>,
    /// Faces made with each radius, in the order given.
    pub faces_per_radius: Vec<usize>,
    /// Points that no face uses.
    pub unused_points: usize,
}

struct State<'a> {
    p: &'a [Point3<f64>],
    n: &'a [Vector3<f64>],
    tree: KdTree,
    faces: Vec<[u32; 3]>,
    centres: Vec<Point3<f64>>,
    /// directed edge -> the face that owns it
    edges: HashMap<(u32, u32), u32>,
    used: Vec<bool>,
    /// boundary (one-sided) edges incident to each vertex
    open: Vec<u32>,
    scratch: Vec<usize>,
}

/// The centre of the ball of radius `rho` through `a, b, c` on the side of the triangle's winding normal, or `None`
/// when the triangle is degenerate or its circumradius exceeds `rho`.
pub fn ball_centre(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>, rho: f64) -> Option<Point3<f64>> {
    let (ab, ac) = (b - a, c - a);
    let w = ab.cross(&ac);
    let w2 = w.norm_squared();
    let scale = ab.norm_squared().max(ac.norm_squared());
    if w2 <= 1e-20 * scale * scale || !w2.is_finite() {
        return None;
    }
    // circumcentre relative to a
    let cc = (w.cross(&ab) * ac.norm_squared() + ac.cross(&w) * ab.norm_squared()) / (2.0 * w2);
    let h2 = rho * rho - cc.norm_squared();
    if h2 < 0.0 {
        return None;
    }
    Some(a + cc + w / w2.sqrt() * h2.sqrt())
}

impl State<'_> {
    fn add_face(&mut self, f: [u32; 3], centre: Point3<f64>) -> u32 {
        let id = self.faces.len() as u32;
        for k in 0..3 {
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if self.edges.contains_key(&(v, u)) {
                self.open[u as usize] -= 1;
                self.open[v as usize] -= 1;
            } else {
                self.open[u as usize] += 1;
                self.open[v as usize] += 1;
            }
            self.edges.insert((u, v), id);
            self.used[u as usize] = true;
        }
        self.faces.push(f);
        self.centres.push(centre);
        id
    }

    /// True when no point of `cand` other than the three given lies strictly inside the ball.
    fn empty_ball(&self, centre: &Point3<f64>, rho: f64, cand: &[usize], skip: [usize; 3]) -> bool {
        let r2 = (rho * (1.0 - 1e-7)).powi(2);
        cand.iter().all(|&i| skip.contains(&i) || (self.p[i] - centre).norm_squared() >= r2)
    }

    fn normals_agree(&self, f: [u32; 3]) -> bool {
        let [a, b, c] = f.map(|i| self.p[i as usize]);
        let w = (b - a).cross(&(c - a));
        f.iter().all(|&i| self.n[i as usize].dot(&w) > 0.0)
    }

    /// Tries to pivot the ball of face `fid` about its edge `a → b`; adds the new face and returns true on success.
    fn pivot(&mut self, a: u32, b: u32, rho: f64) -> bool {
        let Some(&fid) = self.edges.get(&(a, b)) else { return false };
        if self.edges.contains_key(&(b, a)) {
            return true; // closed meanwhile
        }
        let f = self.faces[fid as usize];
        let c = f.iter().copied().find(|&v| v != a && v != b).expect("a face has a third vertex");
        let (pa, pb) = (self.p[a as usize], self.p[b as usize]);
        let m = nalgebra::center(&pa, &pb);
        let e = (pb - pa).normalize();
        let c0 = match ball_centre(&self.p[f[0] as usize], &self.p[f[1] as usize], &self.p[f[2] as usize], rho) {
            Some(c0) => c0,
            None => return false,
        };
        let mut u0 = c0 - m;
        u0 -= e * e.dot(&u0);
        let mut cand = std::mem::take(&mut self.scratch);
        self.tree.within_unsorted_into(&m, 2.0 * rho, &mut cand);
        cand.sort_unstable();
        let mut options: Vec<(f64, u32, Point3<f64>)> = Vec::new();
        for &x in &cand {
            let x = x as u32;
            if x == a || x == b || x == c {
                continue;
            }
            let px = self.p[x as usize];
            let Some(cx) = ball_centre(&pb, &pa, &px, rho) else { continue };
            let mut ux = cx - m;
            ux -= e * e.dot(&ux);
            let mut ang = e.dot(&u0.cross(&ux)).atan2(u0.dot(&ux));
            if ang < 0.0 {
                ang += std::f64::consts::TAU;
            }
            options.push((ang, x, cx));
        }
        options.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
        let mut done = false;
        for &(_, x, cx) in &options {
            if !self.empty_ball(&cx, rho, &cand, [a as usize, b as usize, x as usize]) {
                continue;
            }
            // the first point the ball touches decides; accept it only if the surface stays manifold
            let nf = [b, a, x];
            let ok = self.normals_agree(nf)
                && (!self.used[x as usize] || self.open[x as usize] > 0)
                && !self.edges.contains_key(&(a, x))
                && !self.edges.contains_key(&(x, b));
            if ok {
                self.add_face(nf, cx);
                done = true;
            }
            break;
        }
        self.scratch = cand;
        done
    }

    /// Looks for a seed triangle at point `i`; adds it and returns its three edges.
    fn seed(&mut self, i: usize, rho: f64) -> Option<[(u32, u32); 3]> {
        let mut cand = std::mem::take(&mut self.scratch);
        self.tree.within_unsorted_into(&self.p[i], 2.0 * rho, &mut cand);
        cand.sort_unstable_by(|&x, &y| {
            (self.p[x] - self.p[i]).norm_squared().total_cmp(&(self.p[y] - self.p[i]).norm_squared()).then(x.cmp(&y))
        });
        let mut found = None;
        'outer: for (jj, &j) in cand.iter().enumerate() {
            if j == i || self.used[j] {
                continue;
            }
            for &k in &cand[jj + 1..] {
                if k == i || self.used[k] {
                    continue;
                }
                let (pi, pj, pk) = (self.p[i], self.p[j], self.p[k]);
                let w = (pj - pi).cross(&(pk - pi));
                let nsum = self.n[i] + self.n[j] + self.n[k];
                let f =
                    if w.dot(&nsum) >= 0.0 { [i as u32, j as u32, k as u32] } else { [i as u32, k as u32, j as u32] };
                if !self.normals_agree(f) {
                    continue;
                }
                let Some(centre) =
                    ball_centre(&self.p[f[0] as usize], &self.p[f[1] as usize], &self.p[f[2] as usize], rho)
                else {
                    continue;
                };
                if self.empty_ball(&centre, rho, &cand, [i, j, k]) {
                    found = Some((f, centre));
                    break 'outer;
                }
            }
        }
        self.scratch = cand;
        let (f, centre) = found?;
        self.add_face(f, centre);
        Some([(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
    }

    fn expand(&mut self, front: &mut VecDeque<(u32, u32)>, rho: f64, boundary: &mut Vec<(u32, u32)>) {
        while let Some((a, b)) = front.pop_front() {
            if self.edges.contains_key(&(b, a)) {
                continue;
            }
            let before = self.faces.len();
            if self.pivot(a, b, rho) && self.faces.len() > before {
                let [_, _, x] = self.faces[before];
                for e in [(a, x), (x, b)] {
                    if !self.edges.contains_key(&(e.1, e.0)) {
                        front.push_back(e);
                    }
                }
            } else if !self.edges.contains_key(&(b, a)) {
                boundary.push((a, b));
            }
        }
    }
}

/// Ball-pivoting reconstruction of `cloud` (which must have outward normals) with the given radii, in metres,
/// used in ascending order. Errors: no normals, fewer than 3 points, a radius that is not positive.
pub fn ball_pivoting(cloud: &PointCloud, radii: &[f64]) -> Result<PivotedSurface> {
    let normals = cloud.normals().ok_or(PerceptError::MissingAttribute { cloud: "input", what: "normals" })?;
    if cloud.len() < 3 {
        return Err(PerceptError::TooFewPoints { what: "ball pivoting", needed: 3, got: cloud.len() });
    }
    if radii.is_empty() {
        return Err(PerceptError::InvalidParameter { name: "radii", message: "need at least one radius".into() });
    }
    for &r in radii {
        crate::error::check_positive("radii", r)?;
    }
    let mut radii = radii.to_vec();
    radii.sort_by(f64::total_cmp);
    let pts = cloud.points();
    let mut st = State {
        p: pts,
        n: normals,
        tree: KdTree::new(pts)?,
        faces: Vec::new(),
        centres: Vec::new(),
        edges: HashMap::new(),
        used: vec![false; pts.len()],
        open: vec![0; pts.len()],
        scratch: Vec::new(),
    };
    let mut boundary: Vec<(u32, u32)> = Vec::new();
    let mut per_radius = Vec::with_capacity(radii.len());
    for &rho in &radii {
        let start = st.faces.len();
        // retry the boundary the smaller balls left
        let mut front: VecDeque<(u32, u32)> = std::mem::take(&mut boundary).into_iter().collect();
        st.expand(&mut front, rho, &mut boundary);
        // then seed wherever no face reached yet
        for i in 0..pts.len() {
            if st.used[i] {
                continue;
            }
            if let Some(edges) = st.seed(i, rho) {
                let mut front: VecDeque<(u32, u32)> = edges.into_iter().collect();
                st.expand(&mut front, rho, &mut boundary);
            }
        }
        per_radius.push(st.faces.len() - start);
    }
    let unused_points = st.used.iter().filter(|u| !**u).count();
    Ok(PivotedSurface { faces: st.faces, faces_per_radius: per_radius, unused_points })
}

/// Radii for [`ball_pivoting`] from the cloud's spacing: `factors` times the mean distance of each point to its
/// nearest neighbour (MeshLab's "auto" radius is of this kind).
pub fn radii_from_spacing(cloud: &PointCloud, factors: &[f64]) -> Result<Vec<f64>> {
    if cloud.len() < 2 {
        return Err(PerceptError::TooFewPoints { what: "point spacing", needed: 2, got: cloud.len() });
    }
    let tree = KdTree::new(cloud.points())?;
    let s: f64 =
        cloud.points().iter().map(|p| tree.knn(p, 2)[1].distance_squared.sqrt()).sum::<f64>() / cloud.len() as f64;
    Ok(factors.iter().map(|f| f * s).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reconstruction::topology::{boundary_edges, is_closed};
    use crate::reconstruction::{mesh_from_parts, sphere_mesh};
    use crate::sampling::sample_poisson_disk;
    use crate::shapes::box_mesh;

    #[test]
    fn ball_centre_is_equidistant_and_on_the_normal_side() {
        let (a, b, c) = (Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0));
        let o = ball_centre(&a, &b, &c, 1.0).unwrap();
        for p in [a, b, c] {
            assert!(((o - p).norm() - 1.0).abs() < 1e-12);
        }
        assert!(o.z > 0.0);
        assert!(ball_centre(&a, &b, &c, 0.5).is_none()); // circumradius 0.707
        assert!(ball_centre(&a, &c, &b, 1.0).unwrap().z < 0.0);
    }

    #[test]
    fn sampled_sphere_gives_a_closed_mesh_of_the_right_area_and_volume() {
        let r = 0.05;
        let truth = sphere_mesh(r, 4).unwrap();
        let mut cloud = sample_poisson_disk(&truth, 2000, 3).unwrap();
        // exact radial normals
        let n: Vec<Vector3<f64>> = cloud.points().iter().map(|p| p.coords.normalize()).collect();
        cloud.set_normals(n).unwrap();
        let radii = radii_from_spacing(&cloud, &[1.5, 2.5]).unwrap();
        let s = ball_pivoting(&cloud, &radii).unwrap();
        let holes = boundary_edges(&s.faces).len();
        assert!(holes <= 12, "{holes} boundary edges");
        let m = mesh_from_parts(cloud.points().to_vec(), s.faces.clone()).unwrap();
        let area = 4.0 * std::f64::consts::PI * r * r;
        let vol = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        // an inscribed polyhedron with ~3.9 mm edges: area and volume a little below the sphere's
        assert!((m.area() / area - 1.0).abs() < 0.03, "area ratio {}", m.area() / area);
        assert!((m.volume() / vol - 1.0).abs() < 0.03, "volume ratio {}", m.volume() / vol);
        if holes == 0 {
            assert!(is_closed(&s.faces));
        }
    }

    #[test]
    fn sampled_box_gives_the_box_area_and_volume() {
        let size = Vector3::new(0.08, 0.06, 0.04);
        let truth = box_mesh(&size).unwrap();
        let mut cloud = sample_poisson_disk(&truth, 2500, 5).unwrap();
        let n = cloud.normals().unwrap().to_vec();
        cloud.set_normals(n).unwrap();
        let radii = radii_from_spacing(&cloud, &[1.5, 2.5, 4.0]).unwrap();
        let s = ball_pivoting(&cloud, &radii).unwrap();
        let m = mesh_from_parts(cloud.points().to_vec(), s.faces.clone()).unwrap();
        let holes = boundary_edges(&s.faces).len();
        assert!(holes < 60, "{holes} boundary edges");
        // the ball rounds the box's edges off by about one radius
        assert!((m.area() / truth.area() - 1.0).abs() < 0.05, "area ratio {}", m.area() / truth.area());
        assert!((m.volume() / truth.volume() - 1.0).abs() < 0.06, "volume ratio {}", m.volume() / truth.volume());
    }

    #[test]
    fn missing_normals_is_an_error() {
        let c = PointCloud::from_slice(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        assert!(matches!(ball_pivoting(&c, &[1.0]), Err(PerceptError::MissingAttribute { .. })));
    }
}
