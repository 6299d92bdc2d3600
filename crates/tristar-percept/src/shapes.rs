//! Small procedural meshes for tests, examples and benchmarks: boxes and a hammer-like tool.

use nalgebra::{Point3, Vector3};

use crate::error::Result;
use crate::mesh::TriangleMesh;

const BOX_FACES: [[u32; 3]; 12] = [
    [0, 2, 1],
    [1, 2, 3],
    [4, 5, 6],
    [5, 7, 6],
    [0, 1, 4],
    [1, 5, 4],
    [2, 6, 3],
    [3, 6, 7],
    [0, 4, 2],
    [2, 4, 6],
    [1, 3, 5],
    [3, 7, 5],
];

fn box_parts(center: &Point3<f64>, extents: &Vector3<f64>, base: u32) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let h = extents / 2.0;
    let v = (0..8)
        .map(|i| {
            center
                + Vector3::new(
                    if i & 1 == 0 { -h.x } else { h.x },
                    if i & 2 == 0 { -h.y } else { h.y },
                    if i & 4 == 0 { -h.z } else { h.z },
                )
        })
        .collect();
    let f = BOX_FACES.iter().map(|f| [f[0] + base, f[1] + base, f[2] + base]).collect();
    (v, f)
}

/// A closed axis-aligned box (12 triangles, outward normals) centred at the origin with full `extents`, m.
pub fn box_mesh(extents: &Vector3<f64>) -> Result<TriangleMesh> {
    boxes_mesh(&[(Point3::origin(), *extents)])
}

/// Several closed boxes `(centre, full extents)` in one mesh (overlaps are not merged).
pub fn boxes_mesh(boxes: &[(Point3<f64>, Vector3<f64>)]) -> Result<TriangleMesh> {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (c, e) in boxes {
        let (bv, bf) = box_parts(c, e, v.len() as u32);
        v.extend(bv);
        f.extend(bf);
    }
    TriangleMesh::new(v, f)
}

/// A hammer-like tool in metres, like the peers' `hammer.ply`: a 25 × 35 × 280 mm handle along z, a
/// 120 × 35 × 40 mm head set off-centre on top, and a 20 × 30 × 30 mm striking block on the head's +x end. It has
/// no symmetry, so a registration against it has one right answer.
pub fn hammer_mesh() -> Result<TriangleMesh> {
    boxes_mesh(&[
        (Point3::new(0.0, 0.0, -0.06), Vector3::new(0.025, 0.035, 0.28)),
        (Point3::new(0.02, 0.0, 0.1), Vector3::new(0.12, 0.035, 0.04)),
        (Point3::new(0.09, 0.0, 0.1), Vector3::new(0.02, 0.03, 0.03)),
    ])
}
