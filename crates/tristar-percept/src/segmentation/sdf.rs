//! The shape diameter function (Shapira, Shamir, Cohen-Or 2008), per face, as CGAL's `sdf_values` computes it:
//! rays cast from each face's centroid in a cone about the inward normal, the lengths to the first inner surface
//! they hit averaged robustly, smoothed over the surface, normalised to [0, 1].

use nalgebra::{Rotation3, Unit, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::graph::FaceGraph;
use crate::error::{PerceptError, Result};
use crate::mesh::TriangleMesh;

/// Parameters of the SDF (CGAL's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SdfParams {
    /// The full opening angle of the cone, rad. Default 2π/3.
    pub cone_angle: f64,
    /// Rays per face. Default 25.
    pub rays: usize,
    /// Bilateral smoothing over the face neighbourhood before normalisation. Default true (CGAL's
    /// `postprocess`).
    pub smooth: bool,
}

impl Default for SdfParams {
    fn default() -> Self {
        Self { cone_angle: 2.0 * std::f64::consts::PI / 3.0, rays: 25, smooth: true }
    }
}

/// SDF values per face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdfValues {
    /// The robust mean ray length per face, m, before smoothing (faces no ray succeeded from take their
    /// neighbours' mean).
    pub raw: Vec<f64>,
    /// After smoothing, linearly normalised to [0, 1].
    pub normalized: Vec<f64>,
    /// The range of the smoothed values, m, that `normalized` maps onto [0, 1].
    pub range: (f64, f64),
}

/// Unit ray directions in a cone of full angle `cone` about +z, with weights: a Vogel spiral, uniform in solid
/// angle, each ray weighted by the cosine of its angle to the axis.
fn cone_rays(cone: f64, n: usize) -> Vec<(Vector3<f64>, f64)> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let c0 = (cone / 2.0).cos();
    (0..n)
        .map(|i| {
            let cos_t = 1.0 - (1.0 - c0) * (i as f64 + 0.5) / n as f64;
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let phi = golden * i as f64;
            (Vector3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t), cos_t)
        })
        .collect()
}

/// The robust mean of weighted ray lengths: only those within one standard deviation of the median, weighted.
fn robust_mean(mut v: Vec<(f64, f64)>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2].0 } else { 0.5 * (v[n / 2 - 1].0 + v[n / 2].0) };
    // The deviation about the median (CGAL's `remove_outliers_and_calculate_weighted_mean`).
    let sd = (v.iter().map(|x| (x.0 - median).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (s, w) =
        v.iter().filter(|x| (x.0 - median).abs() <= sd + 1e-15).fold((0.0, 0.0), |(s, w), x| (s + x.0 * x.1, w + x.1));
    if w > 0.0 { Some(s / w) } else { Some(median) }
}

/// The SDF of every face of a closed mesh (outward normals). Errors when no ray of any face hits the inside of
/// the surface (an open or inverted mesh).
pub fn sdf_values(mesh: &TriangleMesh, graph: &FaceGraph, params: &SdfParams) -> Result<SdfValues> {
    if !(params.cone_angle > 0.0 && params.cone_angle < std::f64::consts::PI) || params.rays == 0 {
        return Err(PerceptError::InvalidParameter {
            name: "sdf",
            message: "cone angle in (0, π) and at least one ray".into(),
        });
    }
    let nf = mesh.faces().len();
    if graph.faces() != nf {
        return Err(PerceptError::LengthMismatch { what: "face graph", got: graph.faces(), expected: nf });
    }
    let (lo, hi) = mesh.bounds();
    let diag = (hi - lo).norm();
    let eps = 1e-9 * diag.max(1e-12);
    let rays = cone_rays(params.cone_angle, params.rays);
    let normals: Vec<Vector3<f64>> = (0..nf).map(|i| mesh.face_normal(i)).collect();
    let raw: Vec<Option<f64>> = (0..nf)
        .into_par_iter()
        .map(|f| {
            let n = normals[f];
            if n == Vector3::zeros() {
                return None;
            }
            let axis = Unit::new_unchecked(-n);
            let rot = Rotation3::rotation_between(&Vector3::z(), &axis)
                .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            let origin = graph.centroids[f] - n * eps;
            let mut hits = Vec::with_capacity(rays.len());
            for (d, w) in &rays {
                let dir = rot * d;
                if let Some(h) = mesh.cast_ray(&origin, &dir, 2.0 * diag)
                    && let Some(hf) = h.face
                    && hf != f
                    && normals[hf].dot(&dir) > 0.0
                {
                    hits.push((h.distance, *w));
                }
            }
            robust_mean(hits)
        })
        .collect();
    let raw = fill_missing(graph, raw)?;
    let mut smoothed = raw.clone();
    if params.smooth {
        for _ in 0..SMOOTHING_PASSES {
            smoothed = smooth(graph, &smoothed);
        }
    }
    let (mn, mx) = smoothed.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let span = mx - mn;
    let normalized = smoothed.iter().map(|x| if span > 0.0 { (x - mn) / span } else { 0.5 }).collect();
    Ok(SdfValues { raw, normalized, range: (mn, mx) })
}

/// Passes of the bilateral filter.
const SMOOTHING_PASSES: usize = 3;

/// Faces without a value take the mean of their neighbours that have one, repeated until all have one.
fn fill_missing(graph: &FaceGraph, mut v: Vec<Option<f64>>) -> Result<Vec<f64>> {
    if v.iter().all(|x| x.is_none()) {
        return Err(PerceptError::NoSolution(
            "shape diameter function: no ray hit the inside of the surface (is the mesh closed, normals outward?)"
                .into(),
        ));
    }
    loop {
        let missing: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_none()).collect();
        if missing.is_empty() {
            break;
        }
        let updates: Vec<(usize, f64)> = missing
            .iter()
            .filter_map(|&i| {
                let (s, c) = graph.neighbours(i).filter_map(|j| v[j]).fold((0.0, 0), |(s, c), x| (s + x, c + 1));
                (c > 0).then(|| (i, s / c as f64))
            })
            .collect();
        if updates.is_empty() {
            // A component with no value at all: the global median.
            let mut known: Vec<f64> = v.iter().flatten().copied().collect();
            known.sort_by(f64::total_cmp);
            let m = known[known.len() / 2];
            for i in missing {
                v[i] = Some(m);
            }
            break;
        }
        for (i, x) in updates {
            v[i] = Some(x);
        }
    }
    Ok(v.into_iter().map(|x| x.expect("every face was filled")).collect())
}

/// Bilateral smoothing over each face's two-ring: spatial weight a Gaussian of the centroid distance (σ half the
/// ring's radius), range weight a Gaussian of the value difference (σ 1.5 × the ring's deviation).
fn smooth(graph: &FaceGraph, v: &[f64]) -> Vec<f64> {
    (0..v.len())
        .into_par_iter()
        .map(|f| {
            let mut ring: Vec<usize> = vec![f];
            for j in graph.neighbours(f) {
                ring.push(j);
                ring.extend(graph.neighbours(j));
            }
            ring.sort_unstable();
            ring.dedup();
            let c = graph.centroids[f];
            let rmax = ring.iter().map(|&j| (graph.centroids[j] - c).norm()).fold(0.0, f64::max);
            let sd = (ring.iter().map(|&j| (v[j] - v[f]).powi(2)).sum::<f64>() / ring.len() as f64).sqrt();
            let (ss, sr) = (0.5 * rmax, 1.5 * sd);
            let (mut s, mut w) = (0.0, 0.0);
            for &j in &ring {
                let d = (graph.centroids[j] - c).norm();
                let ws = if ss > 0.0 { (-d * d / (2.0 * ss * ss)).exp() } else { 1.0 };
                let dv = v[j] - v[f];
                let wr = if sr > 0.0 { (-dv * dv / (2.0 * sr * sr)).exp() } else { 1.0 };
                s += ws * wr * v[j];
                w += ws * wr;
            }
            s / w
        })
        .collect()
}

/// CGAL's log-normalisation of [0, 1] SDF values before clustering: `ln(1 + α x) / ln(1 + α)`, α = 5, which
/// spreads the thin end of the range.
pub fn log_normalize(values: &[f64]) -> Vec<f64> {
    const ALPHA: f64 = 5.0;
    values.iter().map(|&x| (1.0 + ALPHA * x.clamp(0.0, 1.0)).ln() / (1.0 + ALPHA).ln()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_rays_stay_in_the_cone() {
        let r = cone_rays(2.0 * std::f64::consts::PI / 3.0, 25);
        assert_eq!(r.len(), 25);
        for (d, w) in &r {
            assert!((d.norm() - 1.0).abs() < 1e-12);
            assert!(d.z >= 0.5 - 1e-12 && (*w - d.z).abs() < 1e-15);
        }
    }

    #[test]
    fn robust_mean_drops_outliers() {
        let v = vec![(1.0, 1.0), (1.1, 1.0), (0.9, 1.0), (1.0, 1.0), (9.0, 1.0)];
        let m = robust_mean(v).unwrap();
        assert!((m - 1.0).abs() < 1e-12, "{m}");
    }
}
