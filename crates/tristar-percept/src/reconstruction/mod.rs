//! Mesh reconstruction from a merged scan, as the paper's MeshLab post-processing (2.1.3): Poisson-disk sampling
//! (5,000 points), ball pivoting, Taubin smoothing, hole filling, then centring and realigning on the minimum
//! bounding box.
//!
//! | step | module | what |
//! | --- | --- | --- |
//! | sampling | [`crate::sampling::sample_poisson_disk_cloud`] | weighted sample elimination down to `samples` points |
//! | meshing | [`ball_pivoting()`] | Bernardini's ball pivoting, several radii from the point spacing |
//! | smoothing | [`smoothing`] | Taubin λ\|μ (λ = 0.5, μ = −0.53, 10 steps) |
//! | holes | [`holes`] | ring patches, bi-Laplacian fairing solved with faer's sparse Cholesky |
//! | frame | [`crate::bbox::min_volume_obb`] | the mesh expressed in its minimum-volume box (centred, axes along the box) |
//!
//! [`reconstruct`] runs the chain; each step is public on its own. [`topology`] has the edge bookkeeping
//! (boundary loops, closedness) the steps share.

pub mod ball_pivoting;
pub mod holes;
pub mod smoothing;
pub mod topology;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::bbox::min_volume_obb;
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::mesh::TriangleMesh;
use crate::sampling::sample_poisson_disk_cloud;

pub use ball_pivoting::{PivotedSurface, ball_pivoting, radii_from_spacing};
pub use holes::{Fairing, FilledMesh, HoleParams, fill_holes};
pub use smoothing::{TaubinParams, laplacian_smooth, taubin_smooth};

/// Settings of [`reconstruct`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReconstructParams {
    /// Poisson-disk sample count (the paper: 5,000).
    pub samples: usize,
    /// Ball radii as multiples of the sample's mean nearest-neighbour spacing, ascending.
    pub radius_factors: Vec<f64>,
    /// Taubin smoothing; `None` skips it.
    pub taubin: Option<TaubinParams>,
    /// Hole filling; `None` skips it.
    pub holes: Option<HoleParams>,
}

impl Default for ReconstructParams {
    fn default() -> Self {
        Self {
            samples: 5000,
            radius_factors: vec![1.2, 2.0, 3.5],
            taubin: Some(TaubinParams::default()),
            holes: Some(HoleParams::default()),
        }
    }
}

/// A reconstructed mesh and what happened on the way.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// The mesh in its minimum-bounding-box frame (centred on the box, axes along its edges, longest first).
    pub mesh: TriangleMesh,
    /// The pose of the mesh's (box) frame in the input cloud's frame: `p_cloud = t_cloud_mesh * p_mesh`.
    pub t_cloud_mesh: Isometry3<f64>,
    /// Points after Poisson-disk sampling.
    pub sampled_points: usize,
    /// The ball radii used, m.
    pub radii: Vec<f64>,
    /// Faces ball pivoting made.
    pub pivoted_faces: usize,
    /// Sample points no face used.
    pub unused_points: usize,
    /// Boundary edges before hole filling.
    pub boundary_edges: usize,
    /// Holes filled / left open.
    pub holes_filled: usize,
    /// Holes left open.
    pub holes_left_open: usize,
    /// True when the final mesh is closed and consistently oriented.
    pub closed: bool,
}

/// The paper's post-processing of a merged scan: `cloud` must carry outward-oriented normals (the sampling keeps
/// them, ball pivoting needs them). Errors: too few points, no normals, a failed step.
pub fn reconstruct(cloud: &PointCloud, params: &ReconstructParams) -> Result<Reconstruction> {
    if cloud.normals().is_none() {
        return Err(PerceptError::MissingAttribute { cloud: "scan", what: "normals" });
    }
    let sample = sample_poisson_disk_cloud(cloud, params.samples)?;
    let radii = radii_from_spacing(&sample, &params.radius_factors)?;
    let piv = ball_pivoting(&sample, &radii)?;
    if piv.faces.is_empty() {
        return Err(PerceptError::NoSolution("ball pivoting made no face".into()));
    }
    let (mut v, mut f) = compact(sample.points(), &piv.faces);
    if let Some(t) = &params.taubin {
        v = taubin_smooth(&v, &f, t)?;
    }
    let boundary = topology::boundary_edges(&f).len();
    let (mut filled, mut open) = (0, 0);
    if let Some(h) = &params.holes {
        let out = fill_holes(&v, &f, h)?;
        (v, f, filled, open) = (out.vertices, out.faces, out.filled, out.left_open);
    }
    let closed = topology::is_closed(&f);
    let obb = min_volume_obb(&v)?;
    let t_mesh_cloud = obb.t_world_box.inverse();
    let v: Vec<Point3<f64>> = v.iter().map(|p| t_mesh_cloud * p).collect();
    Ok(Reconstruction {
        mesh: TriangleMesh::new(v, f)?,
        t_cloud_mesh: obb.t_world_box,
        sampled_points: sample.len(),
        radii,
        pivoted_faces: piv.faces.len(),
        unused_points: piv.unused_points,
        boundary_edges: boundary,
        holes_filled: filled,
        holes_left_open: open,
        closed,
    })
}

/// The vertices that `faces` use, renumbered by ascending old index, and the faces over them.
pub fn compact(vertices: &[Point3<f64>], faces: &[[u32; 3]]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut map = vec![u32::MAX; vertices.len()];
    for f in faces {
        for &i in f {
            map[i as usize] = 0;
        }
    }
    let mut v = Vec::new();
    for (i, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = v.len() as u32;
            v.push(vertices[i]);
        }
    }
    let f = faces.iter().map(|t| t.map(|i| map[i as usize])).collect();
    (v, f)
}

/// A [`TriangleMesh`] of the vertices `faces` use (the others dropped).
pub fn mesh_from_parts(vertices: Vec<Point3<f64>>, faces: Vec<[u32; 3]>) -> Result<TriangleMesh> {
    let (v, f) = compact(&vertices, &faces);
    TriangleMesh::new(v, f)
}

/// An icosphere of radius `r`: the icosahedron with every face split in four `subdivisions` times, vertices pushed
/// onto the sphere (12, 42, 162, 642, 2562, 10242, ... vertices). For tests and examples.
pub fn sphere_mesh(r: f64, subdivisions: u32) -> Result<TriangleMesh> {
    crate::error::check_positive("r", r)?;
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3<f64>> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vector3<f64>>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut nf = Vec::with_capacity(f.len() * 4);
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            nf.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    TriangleMesh::new(v.into_iter().map(|x| Point3::from(x * r)).collect(), f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::surface_distance;
    use crate::sampling::sample_uniform;

    #[test]
    fn icosphere_is_closed_and_outward() {
        let s = sphere_mesh(1.0, 2).unwrap();
        assert_eq!(s.vertices().len(), 162);
        assert!(topology::is_closed(s.faces()));
        assert!(s.volume() > 0.9 * 4.0 / 3.0 * std::f64::consts::PI);
    }

    #[test]
    fn the_whole_chain_on_a_dense_noisy_sphere() {
        let r = 0.04;
        let truth = sphere_mesh(r, 5).unwrap();
        let dense = sample_uniform(&truth, 20000, 4).unwrap();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
        let pts: Vec<Point3<f64>> = dense
            .points()
            .iter()
            .map(|p| p + p.coords.normalize() * (0.0005 * (rand::Rng::random::<f64>(&mut rng) * 2.0 - 1.0)))
            .collect();
        let cloud = PointCloud::with_normals(pts, dense.normals().unwrap().to_vec()).unwrap();
        let rec = reconstruct(&cloud, &ReconstructParams { samples: 3000, ..Default::default() }).unwrap();
        assert!(rec.closed);
        assert_eq!(rec.sampled_points, 3000);
        // back in the cloud's frame, the mesh lies on the sphere
        let m = rec.mesh.transformed(&rec.t_cloud_mesh).unwrap();
        let d = surface_distance(&m, &truth, 5000, 1).unwrap();
        assert!(d.chamfer < 0.4e-3 && d.hausdorff < 2e-3, "{d:?}");
    }
}
