//! Laplacian and Taubin smoothing with the umbrella operator (uniform weights), as MeshLab's filters.
//!
//! One Laplacian step moves every vertex by `λ · L(v)`, where `L(v)` is the mean of its neighbours minus the vertex.
//! Repeated, it shrinks a closed surface towards its centroid. Taubin's λ|μ smoothing (Taubin 1995) follows every
//! shrinking step (λ > 0) with an inflating one (μ < −λ), a low-pass filter that removes noise with little
//! shrinkage. MeshLab's defaults are λ = 0.5, μ = −0.53, 10 steps. Vertices on a boundary are moved by the same rule
//! with their boundary neighbours only, so an open rim is smoothed along itself and not pulled inwards.

use nalgebra::Point3;

use super::topology::{boundary_edges, vertex_rings};
use crate::error::{PerceptError, Result};

/// Taubin λ|μ parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaubinParams {
    /// The shrinking factor, in (0, 1). MeshLab: 0.5.
    pub lambda: f64,
    /// The inflating factor, negative with |μ| > λ. MeshLab: −0.53.
    pub mu: f64,
    /// Number of λ|μ pairs. MeshLab: 10.
    pub iterations: usize,
}

impl Default for TaubinParams {
    fn default() -> Self {
        Self { lambda: 0.5, mu: -0.53, iterations: 10 }
    }
}

/// The neighbour lists the umbrella uses: all neighbours for inner vertices, boundary neighbours for boundary ones.
fn umbrella_rings(n: usize, faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut rings = vertex_rings(n, faces);
    let be = boundary_edges(faces);
    if !be.is_empty() {
        let mut brings: Vec<Vec<u32>> = vec![Vec::new(); n];
        for &(a, b) in &be {
            brings[a as usize].push(b);
            brings[b as usize].push(a);
        }
        for (v, br) in brings.into_iter().enumerate() {
            if !br.is_empty() {
                let mut br = br;
                br.sort_unstable();
                br.dedup();
                rings[v] = br;
            }
        }
    }
    rings
}

fn step(v: &[Point3<f64>], rings: &[Vec<u32>], factor: f64) -> Vec<Point3<f64>> {
    v.iter()
        .zip(rings)
        .map(|(p, r)| {
            if r.is_empty() {
                return *p;
            }
            let mean = r.iter().fold(nalgebra::Vector3::zeros(), |a, &j| a + v[j as usize].coords) / r.len() as f64;
            p + (mean - p.coords) * factor
        })
        .collect()
}

fn check(faces: &[[u32; 3]], n: usize) -> Result<()> {
    if let Some((fi, &i)) =
        faces.iter().enumerate().find_map(|(fi, f)| f.iter().find(|&&i| i as usize >= n).map(|i| (fi, i)))
    {
        return Err(PerceptError::FaceIndex { face: fi, index: i as usize, vertex_count: n });
    }
    Ok(())
}

/// `iterations` Laplacian steps of factor `lambda` (umbrella operator); returns the new vertex positions.
pub fn laplacian_smooth(
    vertices: &[Point3<f64>],
    faces: &[[u32; 3]],
    lambda: f64,
    iterations: usize,
) -> Result<Vec<Point3<f64>>> {
    check(faces, vertices.len())?;
    crate::error::check_positive("lambda", lambda)?;
    let rings = umbrella_rings(vertices.len(), faces);
    let mut v = vertices.to_vec();
    for _ in 0..iterations {
        v = step(&v, &rings, lambda);
    }
    Ok(v)
}

/// Taubin λ|μ smoothing; returns the new vertex positions (the faces are unchanged).
pub fn taubin_smooth(vertices: &[Point3<f64>], faces: &[[u32; 3]], params: &TaubinParams) -> Result<Vec<Point3<f64>>> {
    check(faces, vertices.len())?;
    if !(params.lambda > 0.0 && params.lambda < 1.0 && params.mu < -params.lambda && params.mu > -1.0) {
        return Err(PerceptError::InvalidParameter {
            name: "taubin",
            message: format!("need 0 < λ < 1 and -1 < μ < -λ, got λ = {}, μ = {}", params.lambda, params.mu),
        });
    }
    let rings = umbrella_rings(vertices.len(), faces);
    let mut v = vertices.to_vec();
    for _ in 0..params.iterations {
        v = step(&v, &rings, params.lambda);
        v = step(&v, &rings, params.mu);
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TriangleMesh;
    use crate::reconstruction::sphere_mesh;
    use rand::{Rng, SeedableRng};

    #[test]
    fn taubin_shrinks_far_less_than_laplacian_and_still_removes_noise() {
        let r = 0.05;
        let s = sphere_mesh(r, 4).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        // 0.5 mm radial noise
        let noisy: Vec<Point3<f64>> = s
            .vertices()
            .iter()
            .map(|p| p + p.coords.normalize() * (0.0005 * (rng.random::<f64>() * 2.0 - 1.0)))
            .collect();
        let rms = |v: &[Point3<f64>], r0: f64| {
            (v.iter().map(|p| (p.coords.norm() - r0).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let mean_r = |v: &[Point3<f64>]| v.iter().map(|p| p.coords.norm()).sum::<f64>() / v.len() as f64;
        let lap = laplacian_smooth(&noisy, s.faces(), 0.5, 20).unwrap();
        let tau = taubin_smooth(&noisy, s.faces(), &TaubinParams::default()).unwrap();
        let shrink_lap = r - mean_r(&lap);
        let shrink_tau = r - mean_r(&tau);
        let vol = |v: Vec<Point3<f64>>| TriangleMesh::new(v, s.faces().to_vec()).unwrap().volume();
        let v0 = vol(s.vertices().to_vec());
        let (vl, vt) = (vol(lap.clone()), vol(tau.clone()));
        assert!(shrink_lap > 5.0 * shrink_tau.abs(), "laplacian {shrink_lap} vs taubin {shrink_tau}");
        assert!(v0 - vl > 5.0 * (v0 - vt).abs(), "volumes {v0} {vl} {vt}");
        // noise about the (shrunk) mean radius drops by more than half
        assert!(rms(&tau, mean_r(&tau)) < 0.5 * rms(&noisy, mean_r(&noisy)));
    }

    #[test]
    fn bad_parameters_are_errors() {
        let s = sphere_mesh(1.0, 1).unwrap();
        let p = TaubinParams { lambda: 0.5, mu: -0.4, iterations: 1 };
        assert!(taubin_smooth(s.vertices(), s.faces(), &p).is_err());
        assert!(laplacian_smooth(s.vertices(), &[[0, 1, 999]], 0.5, 1).is_err());
    }
}
