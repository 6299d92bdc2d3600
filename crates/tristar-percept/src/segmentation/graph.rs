//! Face adjacency of a triangle mesh: which faces share an edge, the edge's length and its dihedral angle.

use std::collections::HashMap;

use nalgebra::Point3;

use crate::mesh::TriangleMesh;

/// One edge shared by two faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceEdge {
    /// The face with the smaller index.
    pub a: usize,
    /// The other face.
    pub b: usize,
    /// Edge length, m.
    pub length: f64,
    /// The angle between the two face normals, rad (0 for a flat edge).
    pub angle: f64,
    /// True when the edge is convex (the neighbour lies behind the face's plane).
    pub convex: bool,
}

/// The dual graph of a mesh: faces as nodes, shared edges as links. Vertices at the same position are welded
/// first, so meshes read with split vertices (OBJ seams) are connected. An edge with more than two faces links
/// every pair of them.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceGraph {
    /// Every shared edge, sorted by (a, b).
    pub edges: Vec<FaceEdge>,
    /// For each face, the indices into `edges` of its edges.
    pub incident: Vec<Vec<usize>>,
    /// Face centroids.
    pub centroids: Vec<Point3<f64>>,
    /// Face areas, m².
    pub areas: Vec<f64>,
}

impl FaceGraph {
    /// Builds the graph.
    pub fn new(mesh: &TriangleMesh) -> Self {
        let mut weld: HashMap<[u64; 3], u32> = HashMap::new();
        let ids: Vec<u32> = mesh
            .vertices()
            .iter()
            .map(|v| {
                let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                let next = weld.len() as u32;
                *weld.entry(key).or_insert(next)
            })
            .collect();
        let nf = mesh.faces().len();
        let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        let mut order: Vec<(u32, u32)> = Vec::new();
        for (fi, f) in mesh.faces().iter().enumerate() {
            for e in 0..3 {
                let (p, q) = (ids[f[e] as usize], ids[f[(e + 1) % 3] as usize]);
                if p == q {
                    continue;
                }
                let key = (p.min(q), p.max(q));
                let list = by_edge.entry(key).or_default();
                if list.is_empty() {
                    order.push(key);
                }
                if !list.contains(&fi) {
                    list.push(fi);
                }
            }
        }
        let normals: Vec<_> = (0..nf).map(|i| mesh.face_normal(i)).collect();
        let centroids: Vec<Point3<f64>> = (0..nf)
            .map(|i| {
                let [a, b, c] = mesh.triangle(i);
                Point3::from((a.coords + b.coords + c.coords) / 3.0)
            })
            .collect();
        // Welded id -> a position.
        let mut pos = vec![Point3::origin(); weld.len()];
        for (k, v) in mesh.vertices().iter().enumerate() {
            pos[ids[k] as usize] = *v;
        }
        let mut edges = Vec::new();
        for key in order {
            let list = &by_edge[&key];
            let length = (pos[key.0 as usize] - pos[key.1 as usize]).norm();
            for x in 0..list.len() {
                for y in x + 1..list.len() {
                    let (a, b) = (list[x].min(list[y]), list[x].max(list[y]));
                    let cos = normals[a].dot(&normals[b]).clamp(-1.0, 1.0);
                    let convex = (centroids[b] - centroids[a]).dot(&normals[a]) <= 1e-12 * length;
                    edges.push(FaceEdge { a, b, length, angle: cos.acos(), convex });
                }
            }
        }
        edges.sort_by_key(|e| (e.a, e.b));
        let mut incident = vec![Vec::new(); nf];
        for (k, e) in edges.iter().enumerate() {
            incident[e.a].push(k);
            incident[e.b].push(k);
        }
        let areas = (0..nf).map(|i| mesh.face_area(i)).collect();
        Self { edges, incident, centroids, areas }
    }

    /// Number of faces.
    pub fn faces(&self) -> usize {
        self.incident.len()
    }

    /// The faces sharing an edge with face `f`.
    pub fn neighbours(&self, f: usize) -> impl Iterator<Item = usize> + '_ {
        self.incident[f].iter().map(move |&k| {
            let e = &self.edges[k];
            if e.a == f { e.b } else { e.a }
        })
    }
}
