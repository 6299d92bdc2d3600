//! Mesh simplification by quadric-error edge collapse (Garland and Heckbert, 1997).
//!
//! Each vertex carries the quadric of the planes of its faces; collapsing an edge (u, v) to one point costs the
//! summed quadric at that point. Edges are collapsed cheapest first until the face budget is met or the next
//! collapse would move the surface by more than the error bound. A collapse is refused when it would change the
//! topology (the link condition: u and v share exactly the two vertices opposite their edge), flip or crush a face,
//! or leave a vertex with fewer than three faces. The input must be closed and edge-manifold, as
//! [`super::polygonize`] makes it; the output is too. Ties are broken by vertex index, so the result is deterministic.

use std::cmp::Ordering;
use std::collections::{BTreeSet, BinaryHeap};

use nalgebra::{Matrix3, Matrix4, Point3, Vector3, Vector4};

use super::polygonize::RawMesh;

/// When to stop simplifying.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SimplifyLimits {
    /// Stop once the mesh has at most this many faces.
    pub target_faces: usize,
    /// Never collapse an edge whose new point lies farther than this from the planes of the faces it replaces (m).
    pub max_error: f64,
}

struct Candidate {
    cost: f64,
    u: u32,
    v: u32,
    stamp: (u32, u32),
    position: Point3<f64>,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    /// Reversed, so that the max-heap pops the cheapest collapse; ties by vertex indices.
    fn cmp(&self, other: &Self) -> Ordering {
        other.cost.total_cmp(&self.cost).then_with(|| (other.u, other.v).cmp(&(self.u, self.v)))
    }
}

/// Simplifies a closed mesh in place of a copy; returns the simplified mesh with unused vertices removed.
pub(crate) fn simplify(mesh: &RawMesh, limits: &SimplifyLimits) -> RawMesh {
    let mut s = State::new(mesh);
    let mut heap = BinaryHeap::new();
    for (u, v) in s.edges() {
        if let Some(c) = s.candidate(u, v) {
            heap.push(c);
        }
    }
    let max_cost = limits.max_error * limits.max_error;
    while s.face_count > limits.target_faces {
        let Some(c) = heap.pop() else { break };
        if c.cost > max_cost {
            break;
        }
        if !s.alive[c.u as usize] || !s.alive[c.v as usize] || c.stamp != (s.stamp[c.u as usize], s.stamp[c.v as usize])
        {
            continue;
        }
        if !s.collapse(c.u, c.v, c.position) {
            continue;
        }
        let keep = c.v;
        let ring: BTreeSet<u32> = s.neighbours(keep);
        for w in ring {
            if let Some(c) = s.candidate(keep.min(w), keep.max(w)) {
                heap.push(c);
            }
        }
    }
    s.into_mesh()
}

struct State {
    positions: Vec<Point3<f64>>,
    quadric: Vec<Matrix4<f64>>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vertex_faces: Vec<Vec<u32>>,
    alive: Vec<bool>,
    stamp: Vec<u32>,
    face_count: usize,
}

impl State {
    fn new(mesh: &RawMesh) -> Self {
        let n = mesh.vertices.len();
        let mut quadric = vec![Matrix4::zeros(); n];
        let mut vertex_faces = vec![Vec::new(); n];
        for (fi, f) in mesh.faces.iter().enumerate() {
            let [a, b, c] = f.map(|v| mesh.vertices[v as usize]);
            let normal = (b - a).cross(&(c - a));
            let area2 = normal.norm();
            if area2 > 0.0 {
                let nrm = normal / area2;
                let plane = Vector4::new(nrm.x, nrm.y, nrm.z, -nrm.dot(&a.coords));
                // Area-weighted plane quadric.
                let q = plane * plane.transpose() * (0.5 * area2);
                for &v in f {
                    quadric[v as usize] += q;
                }
            }
            for &v in f {
                vertex_faces[v as usize].push(fi as u32);
            }
        }
        // Normalise by the vertex's face area so costs are squared distances.
        for (v, q) in quadric.iter_mut().enumerate() {
            let area: f64 = vertex_faces[v]
                .iter()
                .map(|&f| {
                    let [a, b, c] = mesh.faces[f as usize].map(|x| mesh.vertices[x as usize]);
                    0.5 * (b - a).cross(&(c - a)).norm()
                })
                .sum();
            if area > 0.0 {
                *q /= area;
            }
        }
        Self {
            positions: mesh.vertices.clone(),
            quadric,
            faces: mesh.faces.clone(),
            face_alive: vec![true; mesh.faces.len()],
            vertex_faces,
            alive: vec![true; n],
            stamp: vec![0; n],
            face_count: mesh.faces.len(),
        }
    }

    fn edges(&self) -> Vec<(u32, u32)> {
        let mut set = BTreeSet::new();
        for f in &self.faces {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                set.insert((a.min(b), a.max(b)));
            }
        }
        set.into_iter().collect()
    }

    fn neighbours(&self, v: u32) -> BTreeSet<u32> {
        let mut out = BTreeSet::new();
        for &f in &self.vertex_faces[v as usize] {
            for &w in &self.faces[f as usize] {
                if w != v {
                    out.insert(w);
                }
            }
        }
        out
    }

    fn candidate(&self, u: u32, v: u32) -> Option<Candidate> {
        let q = self.quadric[u as usize] + self.quadric[v as usize];
        let (pu, pv) = (self.positions[u as usize], self.positions[v as usize]);
        let cost_at = |p: &Point3<f64>| {
            let h = Vector4::new(p.x, p.y, p.z, 1.0);
            (h.transpose() * q * h)[0].max(0.0)
        };
        // The quadric's minimiser when it is well conditioned and near the edge, else the best of the ends and middle.
        let a: Matrix3<f64> = q.fixed_view::<3, 3>(0, 0).into_owned();
        let b: Vector3<f64> = -q.fixed_view::<3, 1>(0, 3).into_owned();
        let mut options = vec![pu, pv, nalgebra::center(&pu, &pv)];
        if a.determinant().abs() > 1e-12 * a.norm().powi(3).max(f64::MIN_POSITIVE)
            && let Some(x) = a.lu().solve(&b)
        {
            let p = Point3::from(x);
            if (p - nalgebra::center(&pu, &pv)).norm() <= (pu - pv).norm() {
                options.push(p);
            }
        }
        let (position, cost) = options
            .into_iter()
            .map(|p| (p, cost_at(&p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("options is not empty");
        Some(Candidate { cost, u, v, stamp: (self.stamp[u as usize], self.stamp[v as usize]), position })
    }

    /// Collapses u into v at `p`, if it keeps the mesh manifold and no face flips. Returns whether it did.
    fn collapse(&mut self, u: u32, v: u32, p: Point3<f64>) -> bool {
        let shared: Vec<u32> =
            self.vertex_faces[u as usize].iter().copied().filter(|&f| self.faces[f as usize].contains(&v)).collect();
        if shared.len() != 2 {
            return false;
        }
        // Link condition: the common neighbours are exactly the two vertices opposite the edge.
        let common: Vec<u32> = self.neighbours(u).intersection(&self.neighbours(v)).copied().collect();
        if common.len() != 2 {
            return false;
        }
        if self.vertex_faces[u as usize].len() + self.vertex_faces[v as usize].len() < 8 {
            // Either end would keep fewer than three faces (a tetrahedron-like spike).
            return false;
        }
        // No surviving face may flip or degenerate.
        for &w in [u, v].iter() {
            for &f in &self.vertex_faces[w as usize] {
                if shared.contains(&f) {
                    continue;
                }
                let old = self.faces[f as usize].map(|x| self.positions[x as usize]);
                let new = self.faces[f as usize].map(|x| if x == u || x == v { p } else { self.positions[x as usize] });
                let n_old = (old[1] - old[0]).cross(&(old[2] - old[0]));
                let n_new = (new[1] - new[0]).cross(&(new[2] - new[0]));
                if n_new.norm() <= 1e-3 * n_old.norm() || n_new.dot(&n_old) <= 0.5 * n_new.norm() * n_old.norm() {
                    return false;
                }
            }
        }
        for &f in &shared {
            self.face_alive[f as usize] = false;
            self.face_count -= 1;
            for &w in &self.faces[f as usize] {
                self.vertex_faces[w as usize].retain(|&g| g != f);
            }
        }
        let moved = std::mem::take(&mut self.vertex_faces[u as usize]);
        for &f in &moved {
            for x in self.faces[f as usize].iter_mut() {
                if *x == u {
                    *x = v;
                }
            }
        }
        self.vertex_faces[v as usize].extend(moved);
        self.vertex_faces[v as usize].sort_unstable();
        self.positions[v as usize] = p;
        self.quadric[v as usize] = self.quadric[v as usize] + self.quadric[u as usize];
        self.alive[u as usize] = false;
        self.stamp[v as usize] += 1;
        self.stamp[u as usize] += 1;
        true
    }

    fn into_mesh(self) -> RawMesh {
        let mut remap = vec![u32::MAX; self.positions.len()];
        let mut vertices = Vec::new();
        let mut faces = Vec::with_capacity(self.face_count);
        for (f, alive) in self.faces.iter().zip(&self.face_alive) {
            if !alive {
                continue;
            }
            faces.push(f.map(|v| {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = vertices.len() as u32;
                    vertices.push(self.positions[v as usize]);
                }
                remap[v as usize]
            }));
        }
        RawMesh { vertices, faces }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::Solid;
    use crate::objects::polygonize::polygonize;
    use crate::objects::polygonize::tests::{assert_closed, volume};
    use approx::assert_relative_eq;

    #[test]
    fn sphere_keeps_its_shape_with_a_tenth_of_the_faces() {
        let dense = polygonize(&Solid::Sphere { radius: 0.05 }, 0.003).unwrap();
        let m = simplify(&dense, &SimplifyLimits { target_faces: dense.faces.len() / 10, max_error: 2e-4 });
        assert!(m.faces.len() <= dense.faces.len() / 5, "{} faces left of {}", m.faces.len(), dense.faces.len());
        assert_closed(&m);
        assert_relative_eq!(volume(&m), volume(&dense), max_relative = 0.01);
        for v in &m.vertices {
            assert!((v.coords.norm() - 0.05).abs() < 5e-4, "vertex {} off the sphere", v.coords.norm() - 0.05);
        }
    }

    #[test]
    fn flat_faces_of_a_box_collapse_to_few_triangles() {
        let dense = polygonize(&Solid::Box { half: Vector3::new(0.04, 0.03, 0.02), rounding: 0.0 }, 0.004).unwrap();
        let m = simplify(&dense, &SimplifyLimits { target_faces: 0, max_error: 1e-4 });
        assert_closed(&m);
        assert!(m.faces.len() < dense.faces.len() / 10, "{} of {}", m.faces.len(), dense.faces.len());
        assert_relative_eq!(volume(&m), 0.08 * 0.06 * 0.04, max_relative = 0.03);
    }
}
