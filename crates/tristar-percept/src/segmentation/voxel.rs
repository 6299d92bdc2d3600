//! Watertight test meshes: the union of axis-aligned boxes on a voxel grid, with shared vertices, so that every
//! edge has exactly two faces (what the segmentation's face adjacency needs; `shapes::boxes_mesh` overlaps
//! separate boxes instead).

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use crate::error::{PerceptError, Result};
use crate::mesh::TriangleMesh;

/// The union of boxes `(centre, full extents)` voxelised at `voxel` metres: a cell is solid when its centre lies in
/// a box, and every face between a solid and an empty cell becomes two triangles (outward normals). Box sides
/// that are multiples of `voxel`, on a common grid, are reproduced exactly; others are rounded to the grid.
pub fn voxel_boxes_mesh(boxes: &[(Point3<f64>, Vector3<f64>)], voxel: f64) -> Result<TriangleMesh> {
    crate::error::check_positive("voxel", voxel)?;
    if boxes.is_empty() {
        return Err(PerceptError::Empty { what: "box list" });
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for (c, e) in boxes {
        lo = lo.inf(&(c.coords - e / 2.0));
        hi = hi.sup(&(c.coords + e / 2.0));
    }
    let dims = (hi - lo) / voxel;
    let n = [dims.x.round() as i64 + 1, dims.y.round() as i64 + 1, dims.z.round() as i64 + 1];
    if n.iter().product::<i64>() > 50_000_000 {
        return Err(PerceptError::InvalidParameter { name: "voxel", message: "more than 5e7 cells".into() });
    }
    let solid = |i: i64, j: i64, k: i64| -> bool {
        if i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2] {
            return false;
        }
        let p = lo + Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * voxel;
        boxes.iter().any(|(c, e)| (0..3).all(|a| (p[a] - c[a]).abs() <= e[a] / 2.0))
    };
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    let mut vertex = |g: [i64; 3], vertices: &mut Vec<Point3<f64>>| -> u32 {
        *index.entry(g).or_insert_with(|| {
            vertices.push(Point3::from(lo + Vector3::new(g[0] as f64, g[1] as f64, g[2] as f64) * voxel));
            (vertices.len() - 1) as u32
        })
    };
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                if !solid(i, j, k) {
                    continue;
                }
                let c = [i, j, k];
                for a in 0..3 {
                    for s in [1i64, -1] {
                        let mut nb = c;
                        nb[a] += s;
                        if solid(nb[0], nb[1], nb[2]) {
                            continue;
                        }
                        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
                        let mut corners = [(0, 0), (1, 0), (1, 1), (0, 1)];
                        if s < 0 {
                            corners.reverse();
                        }
                        let ids: Vec<u32> = corners
                            .iter()
                            .map(|&(du, dv)| {
                                let mut g = c;
                                if s > 0 {
                                    g[a] += 1;
                                }
                                g[u] += du;
                                g[v] += dv;
                                vertex(g, &mut vertices)
                            })
                            .collect();
                        faces.push([ids[0], ids[1], ids[2]]);
                        faces.push([ids[0], ids[2], ids[3]]);
                    }
                }
            }
        }
    }
    TriangleMesh::new(vertices, faces)
}

/// A 6 cm cube with a 1 cm × 1 cm × 12 cm rod standing on its top, voxelised at 5 mm: two parts of very different
/// thickness, the smallest mesh a segmentation must split in two (the crates' tests use it).
pub fn voxel_cube_and_rod() -> Result<TriangleMesh> {
    voxel_boxes_mesh(
        &[
            (Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)),
            (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12)),
        ],
        0.005,
    )
}

/// The hammer of [`crate::shapes::hammer_mesh`] (handle 25 × 35 × 280 mm, head 120 × 35 × 40 mm, striking block),
/// voxelised at `voxel` metres into one watertight surface.
pub fn voxel_hammer(voxel: f64) -> Result<TriangleMesh> {
    voxel_boxes_mesh(
        &[
            (Point3::new(0.0, 0.0, -0.06), Vector3::new(0.025, 0.035, 0.28)),
            (Point3::new(0.02, 0.0, 0.1), Vector3::new(0.12, 0.035, 0.04)),
            (Point3::new(0.09, 0.0, 0.1), Vector3::new(0.02, 0.03, 0.03)),
        ],
        voxel,
    )
}
