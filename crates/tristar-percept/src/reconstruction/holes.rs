//! Hole filling: every boundary loop is closed by a patch of concentric rings, whose new vertices are then placed by
//! sparse linear fairing (solved with faer's sparse Cholesky).
//!
//! **Patch.** A loop of n vertices with centroid c gets K − 1 inner rings of n vertices each (ring k starts at
//! `b_i + (c − b_i) k / K`) and the centre c, joined by quads split in two and a central fan, with K chosen so
//! that the ring spacing matches the loop's mean edge length. A loop of three vertices gets a single triangle.
//! Patches own the reverses of the loop's boundary edges, so the result stays consistently oriented.
//!
//! **Fairing.** The patch's vertices are the unknowns; the rest of the mesh is fixed. [`Fairing::Membrane`] makes
//! the umbrella Laplacian vanish at every patch vertex (a harmonic, soap-film patch); [`Fairing::Curvature`]
//! minimises the sum of squared umbrella Laplacians over the patch vertices *and* the loop's vertices, whose normal
//! equations are the discrete bi-Laplacian Δ²x = 0 at the patch vertices (a thin-plate patch that continues the
//! surrounding curvature, so a cut-open sphere closes round). Both are sparse symmetric positive-definite systems
//! `AᵀA x_U = −AᵀA_F x_F`, one per coordinate, factorised once.

use std::collections::BTreeMap;

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use nalgebra::{Point3, Vector3};

use super::topology::{boundary_loops, vertex_rings};
use crate::error::{PerceptError, Result};

/// How the patch vertices are placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Fairing {
    /// Laplacian = 0 at the patch vertices (flat-ish, minimal-surface-like patches).
    Membrane,
    /// Bi-Laplacian = 0 (thin-plate patches that continue the surrounding curvature).
    Curvature,
}

/// Hole-filling settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HoleParams {
    /// Loops with more boundary edges than this are left open; `None` fills every hole. MeshLab's default is 30;
    /// the scan pipeline fills every hole, since the tool models must be closed.
    pub max_boundary_edges: Option<usize>,
    /// The fairing.
    pub fairing: Fairing,
}

impl Default for HoleParams {
    fn default() -> Self {
        Self { max_boundary_edges: None, fairing: Fairing::Curvature }
    }
}

/// A mesh with its holes filled.
#[derive(Debug, Clone, PartialEq)]
pub struct FilledMesh {
    /// The vertices: the input's, then the patches' new ones.
    pub vertices: Vec<Point3<f64>>,
    /// The faces: the input's, then the patches'.
    pub faces: Vec<[u32; 3]>,
    /// Holes closed.
    pub filled: usize,
    /// Holes left open (over the size limit, or fewer than 3 vertices).
    pub left_open: usize,
    /// The largest hole closed, in boundary edges.
    pub largest_filled: usize,
}

/// Fills the holes of the mesh `(vertices, faces)`; see the module docs.
pub fn fill_holes(vertices: &[Point3<f64>], faces: &[[u32; 3]], params: &HoleParams) -> Result<FilledMesh> {
    if let Some((fi, &i)) =
        faces.iter().enumerate().find_map(|(fi, f)| f.iter().find(|&&i| i as usize >= vertices.len()).map(|i| (fi, i)))
    {
        return Err(PerceptError::FaceIndex { face: fi, index: i as usize, vertex_count: vertices.len() });
    }
    let loops = boundary_loops(faces);
    let mut v = vertices.to_vec();
    let mut f = faces.to_vec();
    let n_fixed = v.len();
    let (mut filled, mut left_open, mut largest) = (0, 0, 0);
    for lp in &loops {
        let n = lp.len();
        if n < 3 || params.max_boundary_edges.is_some_and(|m| n > m) {
            left_open += 1;
            continue;
        }
        filled += 1;
        largest = largest.max(n);
        if n == 3 {
            f.push([lp[2], lp[1], lp[0]]);
            continue;
        }
        let b: Vec<Point3<f64>> = lp.iter().map(|&i| v[i as usize]).collect();
        let c = Point3::from(b.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64);
        let edge = (0..n).map(|i| (b[(i + 1) % n] - b[i]).norm()).sum::<f64>() / n as f64;
        let radius = b.iter().map(|p| (p - c).norm()).sum::<f64>() / n as f64;
        let k_rings = if edge > 0.0 { ((radius / edge).round() as usize).clamp(1, 64) } else { 1 };
        let mut outer: Vec<u32> = lp.clone();
        for k in 1..k_rings {
            let t = k as f64 / k_rings as f64;
            let inner: Vec<u32> = (0..n)
                .map(|i| {
                    v.push(b[i] + (c - b[i]) * t);
                    (v.len() - 1) as u32
                })
                .collect();
            for i in 0..n {
                let j = (i + 1) % n;
                f.push([outer[j], outer[i], inner[i]]);
                f.push([outer[j], inner[i], inner[j]]);
            }
            outer = inner;
        }
        v.push(c);
        let centre = (v.len() - 1) as u32;
        for i in 0..n {
            f.push([outer[(i + 1) % n], outer[i], centre]);
        }
    }
    if v.len() > n_fixed {
        fair(&mut v, &f, n_fixed, &loops, params)?;
    }
    Ok(FilledMesh { vertices: v, faces: f, filled, left_open, largest_filled: largest })
}

/// Places vertices `n_fixed..` by the fairing of `params` (the others stay).
fn fair(
    v: &mut [Point3<f64>],
    faces: &[[u32; 3]],
    n_fixed: usize,
    loops: &[Vec<u32>],
    params: &HoleParams,
) -> Result<()> {
    let rings = vertex_rings(v.len(), faces);
    let nu = v.len() - n_fixed;
    let mut rows: Vec<usize> = (n_fixed..v.len()).collect();
    if params.fairing == Fairing::Curvature {
        let mut b: Vec<usize> = loops.iter().flatten().map(|&i| i as usize).collect();
        b.sort_unstable();
        b.dedup();
        // only loops that were filled touch a patch vertex; rows of the others do not involve any unknown
        rows.extend(b.into_iter().filter(|&i| rings[i].iter().any(|&j| j as usize >= n_fixed)));
    }
    // M = A_Uᵀ A_U and rhs = −A_Uᵀ A_F x_F, row by row
    let mut m: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut rhs = vec![Vector3::zeros(); nu];
    for &r in &rows {
        let ring = &rings[r];
        if ring.is_empty() {
            continue;
        }
        let w = 1.0 / ring.len() as f64;
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(ring.len() + 1);
        entries.push((r, 1.0));
        entries.extend(ring.iter().map(|&j| (j as usize, -w)));
        let fixed: Vector3<f64> =
            entries.iter().filter(|(j, _)| *j < n_fixed).fold(Vector3::zeros(), |a, (j, c)| a + v[*j].coords * *c);
        let unknown: Vec<(usize, f64)> =
            entries.iter().filter(|(j, _)| *j >= n_fixed).map(|(j, c)| (j - n_fixed, *c)).collect();
        for &(i, ci) in &unknown {
            rhs[i] -= fixed * ci;
            for &(j, cj) in &unknown {
                if j <= i {
                    *m.entry((i, j)).or_insert(0.0) += ci * cj;
                }
            }
        }
    }
    let trip: Vec<Triplet<usize, usize, f64>> = m.iter().map(|(&(i, j), &x)| Triplet::new(i, j, x)).collect();
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(nu, nu, &trip)
        .map_err(|e| PerceptError::NoSolution(format!("hole fairing: building the sparse system failed: {e:?}")))?;
    let llt = a
        .sp_cholesky(Side::Lower)
        .map_err(|e| PerceptError::NoSolution(format!("hole fairing: the fairing system is singular: {e:?}")))?;
    let mut b = Mat::<f64>::from_fn(nu, 3, |i, k| rhs[i][k]);
    llt.solve_in_place(b.as_mut());
    for i in 0..nu {
        let p = Point3::new(b[(i, 0)], b[(i, 1)], b[(i, 2)]);
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(PerceptError::NoSolution("hole fairing gave a non-finite vertex".into()));
        }
        v[n_fixed + i] = p;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TriangleMesh;
    use crate::reconstruction::sphere_mesh;
    use crate::reconstruction::topology::is_closed;

    fn cut_sphere(r: f64, z_cut: f64) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let s = sphere_mesh(r, 4).unwrap();
        let faces: Vec<[u32; 3]> =
            s.faces().iter().copied().filter(|f| f.iter().all(|&i| s.vertices()[i as usize].z < z_cut)).collect();
        (s.vertices().to_vec(), faces)
    }

    #[test]
    fn curvature_fairing_closes_a_cut_open_sphere_round() {
        let r = 0.05;
        let full = sphere_mesh(r, 4).unwrap();
        let (v, f) = cut_sphere(r, 0.6 * r);
        assert!(!is_closed(&f));
        let out = fill_holes(&v, &f, &HoleParams::default()).unwrap();
        assert_eq!((out.filled, out.left_open), (1, 0));
        assert!(is_closed(&out.faces));
        let m = TriangleMesh::new(out.vertices.clone(), out.faces.clone()).unwrap();
        let dv = m.volume() / full.volume() - 1.0;
        // a flat cap would lose the 10.4 % of the sphere above z = 0.6 r
        // (measured: −2.2 %; the uniform umbrella on rings of equal vertex count flattens the patch a little)
        assert!(dv.abs() < 0.03, "volume off by {:.2} %", dv * 100.0);
        // the patch's top lies near the sphere
        let top = out.vertices[v.len()..].iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!((top - r).abs() < 0.1 * r, "top at {top}");
        let membrane = fill_holes(&v, &f, &HoleParams { fairing: Fairing::Membrane, ..Default::default() }).unwrap();
        let mm = TriangleMesh::new(membrane.vertices, membrane.faces.clone()).unwrap();
        assert!(is_closed(&membrane.faces));
        assert!(mm.volume() < m.volume() - 0.05 * full.volume(), "membrane {} curvature {}", mm.volume(), m.volume());
    }

    #[test]
    fn size_limit_leaves_large_holes_open_and_small_ones_close() {
        let r = 0.05;
        let (v, mut f) = cut_sphere(r, 0.6 * r);
        // a small hole too: drop the faces around the bottom pole vertex
        let pole = v.iter().enumerate().min_by(|a, b| a.1.z.total_cmp(&b.1.z)).unwrap().0 as u32;
        f.retain(|t| !t.contains(&pole));
        let out = fill_holes(&v, &f, &HoleParams { max_boundary_edges: Some(10), ..Default::default() }).unwrap();
        assert_eq!((out.filled, out.left_open), (1, 1));
        assert!(out.largest_filled <= 10);
    }
}
