//! Closed triangle meshes from solids: marching tetrahedra over a regular grid.
//!
//! Each grid cube is cut into the six tetrahedra of the Kuhn (Freudenthal) triangulation, which fit together across
//! neighbouring cubes, and each tetrahedron that the surface crosses gives one or two triangles. Vertices sit on grid
//! edges and are shared through the edge's key, so the mesh is closed and every edge has exactly two faces. Each
//! vertex is moved onto the surface by a few regula-falsi steps of the solid's distance, and kept away from grid
//! corners (a 1% margin), so no triangle degenerates. Faces are wound counter-clockwise seen from outside. The grid,
//! the traversal order and the arithmetic are fixed, so the same solid and cell size give the same mesh, bit for bit.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use super::solid::Solid;

/// Corners of the unit cube, indexed by bits (x, y, z).
const CORNER: [[usize; 3]; 8] =
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]];

/// The six tetrahedra of the Kuhn triangulation of a cube: the paths from corner 0 to corner 7 that step one axis at
/// a time, in each of the six axis orders.
const TETS: [[usize; 4]; 6] = [
    [0, 1, 3, 7], // x, y, z
    [0, 1, 5, 7], // x, z, y
    [0, 2, 3, 7], // y, x, z
    [0, 2, 6, 7], // y, z, x
    [0, 4, 5, 7], // z, x, y
    [0, 4, 6, 7], // z, y, x
];

/// Keeps edge vertices this fraction of an edge away from its ends.
const MARGIN: f64 = 0.01;

/// A closed mesh as vertices and counter-clockwise faces.
pub struct RawMesh {
    /// Vertex positions, m.
    pub vertices: Vec<Point3<f64>>,
    /// Faces: indices into `vertices`, counter-clockwise seen from outside.
    pub faces: Vec<[u32; 3]>,
}

/// Polygonises `solid` on a grid of `cell` metres. `None` when the solid is empty or `cell` is not positive.
pub(crate) fn polygonize(solid: &Solid, cell: f64) -> Option<RawMesh> {
    if !(cell.is_finite() && cell > 0.0) {
        return None;
    }
    let (lo, hi) = solid.bounds();
    if !(lo.coords.iter().chain(hi.coords.iter()).all(|x| x.is_finite())) || (hi - lo).min() < 0.0 {
        return None;
    }
    let origin = lo - Vector3::repeat(2.0 * cell);
    let n: [usize; 3] = std::array::from_fn(|a| ((hi[a] - lo[a]) / cell).ceil() as usize + 5);
    let index = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
    let point = |i: usize, j: usize, k: usize| origin + Vector3::new(i as f64, j as f64, k as f64) * cell;

    // Distances at the grid points; an exact zero is nudged outside so that every edge is either crossed or not.
    let mut value = vec![0.0; n[0] * n[1] * n[2]];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let d = solid.distance(&point(i, j, k));
                value[index(i, j, k)] = if d == 0.0 { f64::MIN_POSITIVE } else { d };
            }
        }
    }

    let mut mesh = Builder { solid, vertices: Vec::new(), faces: Vec::new(), edge_vertex: HashMap::new() };
    for k in 0..n[2] - 1 {
        for j in 0..n[1] - 1 {
            for i in 0..n[0] - 1 {
                let corner_id: [usize; 8] =
                    std::array::from_fn(|c| index(i + CORNER[c][0], j + CORNER[c][1], k + CORNER[c][2]));
                let inside_count = corner_id.iter().filter(|&&g| value[g] < 0.0).count();
                if inside_count == 0 || inside_count == 8 {
                    continue;
                }
                for tet in &TETS {
                    let corners: [Corner; 4] = tet.map(|c| {
                        let id = corner_id[c];
                        Corner {
                            id,
                            point: point(i + CORNER[c][0], j + CORNER[c][1], k + CORNER[c][2]),
                            value: value[id],
                        }
                    });
                    mesh.tetrahedron(&corners);
                }
            }
        }
    }
    (!mesh.faces.is_empty()).then_some(RawMesh { vertices: mesh.vertices, faces: mesh.faces })
}

/// A grid point: its index, position and distance value.
#[derive(Clone, Copy)]
struct Corner {
    id: usize,
    point: Point3<f64>,
    value: f64,
}

struct Builder<'a> {
    solid: &'a Solid,
    vertices: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
    edge_vertex: HashMap<(usize, usize), u32>,
}

impl Builder<'_> {
    /// The vertex where the surface crosses the grid edge between two corners, made once per edge.
    fn vertex(&mut self, a: &Corner, b: &Corner) -> u32 {
        let key = if a.id < b.id { (a.id, b.id) } else { (b.id, a.id) };
        if let Some(&v) = self.edge_vertex.get(&key) {
            return v;
        }
        // Always solve from the lower id, so an edge's vertex does not depend on which tetrahedron made it.
        let (a, b) = if a.id < b.id { (a, b) } else { (b, a) };
        let p = crossing(self.solid, a, b);
        self.vertices.push(p);
        let v = (self.vertices.len() - 1) as u32;
        self.edge_vertex.insert(key, v);
        v
    }

    fn tetrahedron(&mut self, c: &[Corner; 4]) {
        let inside: Vec<usize> = (0..4).filter(|&v| c[v].value < 0.0).collect();
        let outside: Vec<usize> = (0..4).filter(|&v| c[v].value >= 0.0).collect();
        let polygon: Vec<u32> = match (inside.len(), outside.len()) {
            (1, 3) => outside.iter().map(|&o| self.vertex(&c[inside[0]], &c[o])).collect(),
            (3, 1) => inside.iter().map(|&v| self.vertex(&c[v], &c[outside[0]])).collect(),
            (2, 2) => {
                let (a, b, x, y) = (inside[0], inside[1], outside[0], outside[1]);
                vec![
                    self.vertex(&c[a], &c[x]),
                    self.vertex(&c[a], &c[y]),
                    self.vertex(&c[b], &c[y]),
                    self.vertex(&c[b], &c[x]),
                ]
            }
            _ => return,
        };
        // Wind the faces so that their normals point from the inside corners to the outside ones.
        let centroid = |set: &[usize]| set.iter().map(|&v| c[v].point.coords).sum::<Vector3<f64>>() / set.len() as f64;
        let outward = centroid(&outside) - centroid(&inside);
        for t in 1..polygon.len() - 1 {
            let tri = [polygon[0], polygon[t], polygon[t + 1]];
            let [pa, pb, pc] = tri.map(|v| self.vertices[v as usize]);
            let normal = (pb - pa).cross(&(pc - pa));
            self.faces.push(if normal.dot(&outward) < 0.0 { [tri[0], tri[2], tri[1]] } else { tri });
        }
    }
}

/// Where the surface crosses the segment from `a` to `b` (values of opposite sign): linear interpolation refined by
/// regula falsi on the solid's distance, kept [`MARGIN`] away from the ends.
fn crossing(solid: &Solid, a: &Corner, b: &Corner) -> Point3<f64> {
    let (mut t0, mut f0, mut t1, mut f1) = (0.0, a.value, 1.0, b.value);
    let at = |t: f64| a.point + (b.point - a.point) * t;
    let mut t = f0 / (f0 - f1);
    for _ in 0..4 {
        let f = solid.distance(&at(t));
        if f == 0.0 {
            break;
        }
        if (f < 0.0) == (f0 < 0.0) {
            (t0, f0) = (t, f);
        } else {
            (t1, f1) = (t, f);
        }
        t = t0 + (t1 - t0) * f0 / (f0 - f1);
    }
    at(t.clamp(MARGIN, 1.0 - MARGIN))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::collections::HashMap;

    /// Every directed edge appears once and its reverse once: closed, consistently wound, manifold at edges.
    pub(crate) fn assert_closed(m: &RawMesh) {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for f in &m.faces {
            for e in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                *directed.entry(e).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            assert_eq!(count, 1, "edge {a}-{b} used {count} times in one direction");
            assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite");
        }
    }

    pub(crate) fn volume(m: &RawMesh) -> f64 {
        m.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| m.vertices[v as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn sphere_is_closed_with_the_right_volume() {
        let m = polygonize(&Solid::Sphere { radius: 0.05 }, 0.004).unwrap();
        assert_closed(&m);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.05f64.powi(3);
        assert_relative_eq!(volume(&m), exact, max_relative = 0.01);
        for v in &m.vertices {
            assert!((v.coords.norm() - 0.05).abs() < 1e-4, "vertex off the surface by {}", v.coords.norm() - 0.05);
        }
    }

    #[test]
    fn a_box_with_a_hole_is_closed() {
        let s = Solid::Box { half: Vector3::new(0.05, 0.04, 0.03), rounding: 0.005 }
            .minus(Solid::Cylinder { radius: 0.015, half_height: 0.1 });
        let m = polygonize(&s, 0.003).unwrap();
        assert_closed(&m);
        let exact = 0.1 * 0.08 * 0.06 - std::f64::consts::PI * 0.015f64.powi(2) * 0.06;
        // Rounded edges remove a little volume.
        assert!(volume(&m) < exact && volume(&m) > 0.95 * exact, "{} vs {exact}", volume(&m));
    }

    #[test]
    fn same_input_same_mesh() {
        let s = Solid::Torus { major: 0.05, minor: 0.01 };
        let (a, b) = (polygonize(&s, 0.003).unwrap(), polygonize(&s, 0.003).unwrap());
        assert_eq!(a.vertices, b.vertices);
        assert_eq!(a.faces, b.faces);
    }

    #[test]
    fn empty_and_bad_cells() {
        assert!(polygonize(&Solid::Sphere { radius: 0.05 }, 0.0).is_none());
        assert!(polygonize(&Solid::Intersection(vec![]), 0.01).is_none());
    }
}
