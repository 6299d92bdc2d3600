//! The shape diameter function (Shapira, Shamir, Cohen-Or 2008), per face, as CGAL 5.5's `sdf_values` computes it
//! (`Surface_mesh_segmentation/internal/SDF_calculation.h`, `Filters.h`): rays cast from each face's centroid in a
//! cone about the inward normal, the distances to the first surface they hit averaged robustly, then CGAL's
//! post-processing (missing values filled, one bilateral filter pass, linear normalisation to [0, 1]).
//!
//! What is CGAL's, step by step (see docs/decisions.md, "Star 2"):
//! - **Rays**: CGAL's default Vogel disk sampler (non-uniform): sample i of n sits at radius i/n and angle
//!   i·(3 − √5)·π on the unit disk, weight 1. The ray direction is cos(θ/2)·n + sin(θ/2)·(x·b₁ + y·b₂), with n the
//!   inward unit normal, θ the cone angle and b₁, b₂ CGAL's base vectors of the plane through the centroid with
//!   normal n (`Construct_base_vector_3`), so every ray points the same way CGAL's does.
//! - **Hits**: each ray is a segment as long as the bounding-box diagonal; the closest hit other than the face
//!   itself counts when the ray meets that face from its inner side (CGAL's "acute" test), otherwise the ray is
//!   dropped.
//! - **Robust mean**: the median of the accepted distances, the median absolute deviation (MAD) about it, and the
//!   weighted mean of the distances within 1.5 MAD of the median (CGAL's `CGAL_NUMBER_OF_MAD`).
//! - **Post-processing**: a face without an accepted ray takes the mean of its edge neighbours that have a value
//!   (faces in file order, filled values count for later faces), else the smallest value; then one pass of
//!   bilateral filtering over the faces within w edge steps, w = ⌊√(faces / 2000)⌋ + 1, spatial weight a Gaussian
//!   of the step count (σ = w/2), range weight a Gaussian of the value difference (σ = 1.5 × the window's RMS
//!   deviation from the face's value; a window with no deviation keeps its value); then min–max normalisation.

use std::io::Write;
use std::path::Path;

use nalgebra::{Point3, Vector3};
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
    /// CGAL's post-processing (bilateral filter) before normalisation. Default true (CGAL's `postprocess`).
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
    /// The robust mean ray length per face, m, before smoothing (faces no ray succeeded from filled as CGAL
    /// does: their edge neighbours' mean, else the smallest value).
    pub raw: Vec<f64>,
    /// After smoothing, linearly normalised to [0, 1]: what CGAL's `sdf_values` returns with post-processing.
    pub normalized: Vec<f64>,
    /// The range of the smoothed values, m, that `normalized` maps onto [0, 1] (CGAL's return value).
    pub range: (f64, f64),
}

/// CGAL's Vogel disk samples (the non-uniform default): (x, y, weight).
fn vogel_disk(n: usize) -> Vec<(f64, f64, f64)> {
    let golden = 3.0 - 5f64.sqrt();
    (0..n)
        .map(|i| {
            let q = i as f64 * golden * std::f64::consts::PI;
            let r = i as f64 / n as f64;
            (r * q.cos(), r * q.sin(), 1.0)
        })
        .collect()
}

/// CGAL's first base vector of the plane with normal `n` (`Construct_base_vector_3`, index 1): an axis when a
/// normal component is exactly zero, else the smallest component dropped.
fn base1(n: &Vector3<f64>) -> Vector3<f64> {
    let (a, b, c) = (n.x, n.y, n.z);
    if a == 0.0 {
        return Vector3::x();
    }
    if b == 0.0 {
        return Vector3::y();
    }
    if c == 0.0 {
        return Vector3::z();
    }
    let (fa, fb, fc) = (a.abs(), b.abs(), c.abs());
    if fa <= fb && fa <= fc {
        Vector3::new(0.0, -c, b)
    } else if fb <= fa && fb <= fc {
        Vector3::new(-c, 0.0, a)
    } else {
        Vector3::new(-b, a, 0.0)
    }
}

/// The inward unit normal as CGAL computes it (`normal(p2, p1, p3)`, then scaled by 1/|·|), or `None` for a
/// degenerate face.
fn inward_normal(t: &[Point3<f64>; 3]) -> Option<Vector3<f64>> {
    let n = (t[0] - t[1]).cross(&(t[2] - t[1]));
    let l = n.norm_squared();
    (l > 0.0 && l.is_finite()).then(|| n * (1.0 / l.sqrt()))
}

/// The median of `v` as CGAL takes it (mean of the two middle values for an even count).
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let h = n / 2;
    let (lower, m, _) = v.select_nth_unstable_by(h, f64::total_cmp);
    let mut med = *m;
    if n.is_multiple_of(2) {
        med = 0.5 * (med + lower.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    med
}

/// CGAL's `remove_outliers_and_calculate_sdf_value`: the weighted mean of the (distance, weight) pairs within
/// 1.5 median absolute deviations of the median distance.
fn robust_mean(hits: &[(f64, f64)]) -> Option<f64> {
    match hits.len() {
        0 => return None,
        1 => return Some(hits[0].0),
        _ => {}
    }
    let mut d: Vec<f64> = hits.iter().map(|h| h.0).collect();
    let med = median(&mut d);
    let mut dev: Vec<f64> = hits.iter().map(|h| (h.0 - med).abs()).collect();
    let mad = median(&mut dev);
    let (mut s, mut w) = (0.0, 0.0);
    for &(x, wt) in hits {
        if (x - med).abs() <= mad * MAD_FACTOR {
            s += x * wt;
            w += wt;
        }
    }
    Some(if s == 0.0 { med } else { s / w })
}

/// Rays within this many median absolute deviations of the median count (CGAL's `CGAL_NUMBER_OF_MAD`).
const MAD_FACTOR: f64 = 1.5;

/// The SDF of every face of a closed mesh (outward normals). Errors when no ray of any face hits the inside of
/// the surface (an open or inverted mesh). Runs the faces in parallel (rayon); the result does not depend on the
/// thread count.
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
    let raw = raw_values(mesh, params);
    let raw = fill_missing(graph, raw)?;
    let smoothed = if params.smooth { bilateral(graph, &raw, window_size(nf)) } else { raw.clone() };
    let (mn, mx) = smoothed.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let span = mx - mn;
    let normalized = smoothed.iter().map(|x| if span > 0.0 { (x - mn) / span } else { 0.5 }).collect();
    Ok(SdfValues { raw, normalized, range: (mn, mx) })
}

/// The robust mean ray length of every face (`None` where no ray was accepted).
fn raw_values(mesh: &TriangleMesh, params: &SdfParams) -> Vec<Option<f64>> {
    let nf = mesh.faces().len();
    let (lo, hi) = mesh.bounds();
    let diag = (hi - lo).norm();
    // The ray starts this far along its direction, past the face it leaves (CGAL skips that face instead).
    let eps = 1e-9 * diag.max(1e-300);
    let disk = vogel_disk(params.rays);
    let (cn, sn) = ((params.cone_angle / 2.0).cos(), (params.cone_angle / 2.0).sin());
    let outward: Vec<Vector3<f64>> = (0..nf).map(|i| mesh.face_normal(i)).collect();
    (0..nf)
        .into_par_iter()
        .with_min_len(64)
        .map(|f| {
            let tri = mesh.triangle(f);
            let n = inward_normal(&tri)?;
            let centre = Point3::from((tri[0].coords + tri[1].coords + tri[2].coords) / 3.0);
            let b1 = base1(&n).normalize();
            let b2 = n.cross(&base1(&n)).normalize();
            let mut hits = Vec::with_capacity(disk.len());
            for &(x, y, w) in &disk {
                let dir = n * cn + (b1 * (sn * x) + b2 * (sn * y));
                let Some(d) = dir.try_normalize(0.0) else { continue };
                let origin = centre + d * eps;
                if let Some((hf, t)) = mesh.first_hit(&origin, &d, diag)
                    && hf != f
                    && outward[hf].dot(&d) > 0.0
                {
                    hits.push((t + eps, w));
                }
            }
            robust_mean(&hits)
        })
        .collect()
}

/// CGAL's window of the bilateral filter: ⌊√(faces / 2000)⌋ + 1 edge steps.
pub fn window_size(faces: usize) -> usize {
    (faces as f64 / 2000.0).sqrt() as usize + 1
}

/// CGAL's `check_missing_sdf_values`: in face order, a face without a value takes the mean of its edge
/// neighbours that have one (values filled earlier count); faces left without take the smallest original value.
fn fill_missing(graph: &FaceGraph, mut v: Vec<Option<f64>>) -> Result<Vec<f64>> {
    let min = v.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    if !min.is_finite() {
        return Err(PerceptError::NoSolution(
            "shape diameter function: no ray hit the inside of the surface (is the mesh closed, normals outward?)"
                .into(),
        ));
    }
    for f in 0..v.len() {
        if v[f].is_some() {
            continue;
        }
        let (s, c) = graph.neighbours(f).filter_map(|j| v[j]).fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
        if c > 0 {
            v[f] = Some(s / c as f64);
        }
    }
    Ok(v.into_iter().map(|x| x.unwrap_or(min)).collect())
}

/// One pass of CGAL's `Bilateral_filtering` with `Neighbor_selector_by_edge`: each face's window is the faces
/// within `window` edge steps (breadth first, each at its step count).
fn bilateral(graph: &FaceGraph, v: &[f64], window: usize) -> Vec<f64> {
    let nf = v.len();
    let spatial = window as f64 / 2.0;
    (0..nf)
        .into_par_iter()
        .with_min_len(256)
        .map_init(
            || (vec![u32::MAX; nf], Vec::<(usize, usize)>::new()),
            |(mark, ring), f| {
                // Breadth-first gather; `mark` holds the face that last visited, so it never needs clearing.
                ring.clear();
                ring.push((f, 0));
                mark[f] = f as u32;
                let mut head = 0;
                while head < ring.len() {
                    let (g, level) = ring[head];
                    head += 1;
                    if level >= window {
                        continue;
                    }
                    for h in graph.neighbours(g) {
                        if mark[h] != f as u32 {
                            mark[h] = f as u32;
                            ring.push((h, level + 1));
                        }
                    }
                }
                let x = v[f];
                let dev = (ring.iter().map(|&(g, _)| (v[g] - x).powi(2)).sum::<f64>() / ring.len() as f64).sqrt();
                if dev == 0.0 {
                    return x;
                }
                let range = 1.5 * dev;
                let (mut s, mut w) = (0.0, 0.0);
                for &(g, level) in ring.iter() {
                    let wt = gaussian(level as f64, spatial) * gaussian(v[g] - x, range);
                    s += v[g] * wt;
                    w += wt;
                }
                s / w
            },
        )
        .collect()
}

fn gaussian(x: f64, sd: f64) -> f64 {
    (-0.5 * (x / sd).powi(2)).exp()
}

/// CGAL's log-normalisation of [0, 1] SDF values before clustering: `ln(1 + α x) / ln(1 + α)`, α = 5, which
/// spreads the thin end of the range.
pub fn log_normalize(values: &[f64]) -> Vec<f64> {
    const ALPHA: f64 = 5.0;
    values.iter().map(|&x| (1.0 + ALPHA * x.clamp(0.0, 1.0)).ln() / (1.0 + ALPHA).ln()).collect()
}

/// Writes one value per face, one per line, with 17 significant digits: the format of `cgal_sdf --sdf-out`
/// (`bench/peers/cgal_sdf.cpp`), so the two can be compared line by line (what `tristar segment --sdf-out`
/// writes).
pub fn write_sdf_values(path: impl AsRef<Path>, values: &[f64]) -> Result<()> {
    let path = path.as_ref();
    let io = |source| PerceptError::Io { path: path.to_path_buf(), source };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    for x in values {
        writeln!(w, "{x:.16e}").map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Reads values written by [`write_sdf_values`] or by CGAL's `cgal_sdf --sdf-out` (one number per line, blank
/// lines skipped). Errors name the file and the line.
pub fn read_sdf_values(path: impl AsRef<Path>) -> Result<Vec<f64>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| PerceptError::Io { path: path.to_path_buf(), source })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.split_whitespace().next();
        let Some(t) = t else { continue };
        let x: f64 = t.parse().ok().filter(|x: &f64| x.is_finite()).ok_or_else(|| PerceptError::Parse {
            path: path.to_path_buf(),
            location: format!("line {}", i + 1),
            message: format!("expected a finite number, got {t:?}"),
        })?;
        out.push(x);
    }
    Ok(out)
}

/// How close two per-face value lists are (ours against CGAL's, say), on the [0, 1] values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SdfComparison {
    /// Faces compared.
    pub faces: usize,
    /// Median over faces of |a − b| / |b| (b the reference; faces with b = 0 use |a − b|).
    pub median_relative: f64,
    /// Share of faces with |a − b| ≤ 5 % of |b|.
    pub within_5_percent: f64,
    /// Share of faces with |a − b| ≤ 0.05 (5 % of the [0, 1] range).
    pub within_abs: f64,
    /// Mean |a − b|.
    pub mean_abs: f64,
    /// Pearson correlation.
    pub correlation: f64,
}

/// Compares per-face values `a` against reference values `b` (same length).
pub fn compare_sdf(a: &[f64], b: &[f64]) -> Result<SdfComparison> {
    if a.len() != b.len() {
        return Err(PerceptError::LengthMismatch { what: "SDF values", got: a.len(), expected: b.len() });
    }
    if a.is_empty() {
        return Err(PerceptError::Empty { what: "SDF values" });
    }
    let n = a.len() as f64;
    let mut rel: Vec<f64> =
        a.iter().zip(b).map(|(x, y)| if *y != 0.0 { (x - y).abs() / y.abs() } else { (x - y).abs() }).collect();
    let within_5 = rel.iter().filter(|r| **r <= 0.05).count() as f64 / n;
    let median_relative = median(&mut rel);
    let abs: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect();
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    Ok(SdfComparison {
        faces: a.len(),
        median_relative,
        within_5_percent: within_5,
        within_abs: abs.iter().filter(|x| **x <= 0.05).count() as f64 / n,
        mean_abs: abs.iter().sum::<f64>() / n,
        correlation: if va > 0.0 && vb > 0.0 { cov / (va * vb).sqrt() } else { 0.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vogel_rays_stay_in_the_cone() {
        let d = vogel_disk(25);
        assert_eq!(d.len(), 25);
        assert_eq!(d[0], (0.0, 0.0, 1.0));
        for (x, y, w) in &d {
            assert!(x.hypot(*y) < 1.0 && *w == 1.0);
        }
    }

    #[test]
    fn base_vectors_as_cgal() {
        assert_eq!(base1(&Vector3::new(0.0, 0.0, 1.0)), Vector3::x());
        assert_eq!(base1(&Vector3::new(1.0, 0.0, 0.0)), Vector3::y());
        assert_eq!(base1(&Vector3::new(1.0, 1.0, 0.0)), Vector3::z());
        assert_eq!(base1(&Vector3::new(0.3, 2.0, 1.0)), Vector3::new(0.0, -1.0, 2.0));
        for n in [Vector3::new(0.3, 2.0, 1.0), Vector3::new(-2.0, 0.1, 1.0), Vector3::new(1.0, 2.0, -0.5)] {
            assert!(base1(&n).dot(&n).abs() < 1e-12);
        }
    }

    #[test]
    fn robust_mean_drops_outliers() {
        let v = vec![(1.0, 1.0), (1.1, 1.0), (0.9, 1.0), (1.0, 1.0), (9.0, 1.0)];
        // median 1.0, MAD 0.1: 9.0 is out.
        let m = robust_mean(&v).unwrap();
        assert!((m - 1.0).abs() < 1e-12, "{m}");
        // Even count: the median is the mean of the middle two.
        assert!((robust_mean(&[(1.0, 1.0), (3.0, 1.0)]).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_window_grows_with_the_face_count() {
        assert_eq!(window_size(590), 1);
        assert_eq!(window_size(4840), 2);
        assert_eq!(window_size(20_992), 4);
    }

    #[test]
    fn values_round_trip_through_a_file() {
        let dir = std::env::temp_dir().join(format!("tristar-sdf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("v.txt");
        let v = vec![0.0, 1.0 / 3.0, 1.0, 1e-300, std::f64::consts::PI];
        write_sdf_values(&p, &v).unwrap();
        assert_eq!(read_sdf_values(&p).unwrap(), v);
        std::fs::write(&p, "0.5\nnan\n").unwrap();
        let e = read_sdf_values(&p).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
