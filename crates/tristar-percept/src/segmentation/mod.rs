//! Mesh segmentation by the shape diameter function (paper 2.3.1, as CGAL's `Surface_mesh_segmentation`): the SDF
//! per face ([`sdf`]), a Gaussian mixture of k clusters on its log-normalised values ([`gmm`]), a graph cut with
//! smoothness λ over the face adjacency ([`graphcut`], alpha-expansion on a max-flow of our own), then connected
//! segments. [`sweep`] runs the paper's 49 settings (k = 2..8, λ = 0.1..0.7), fuses segments under 5 % of the
//! surface into a neighbour, and picks the segmentation by the paper's rule.
//!
//! ```
//! use nalgebra::{Point3, Vector3};
//! use tristar_percept::segmentation::{SegmentParams, segment, voxel::voxel_boxes_mesh};
//!
//! // A 6 cm cube with a 1 cm thick, 12 cm long rod on top: two parts of very different thickness.
//! let mesh = voxel_boxes_mesh(
//!     &[(Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)), (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12))],
//!     0.005,
//! )?;
//! let s = segment(&mesh, 2, 0.3, &SegmentParams::default())?;
//! // Two segments: the rod and the cube.
//! let label_at = |z: f64| {
//!     let f = (0..mesh.faces().len()).find(|&f| mesh.triangle(f).iter().all(|v| (v.z - z).abs() < 1e-9)).unwrap();
//!     s.labels[f]
//! };
//! assert_eq!(s.count, 2);
//! assert_ne!(label_at(0.15), label_at(-0.03));
//! # Ok::<(), tristar_percept::PerceptError>(())
//! ```
//!
//! Energy of the cut (CGAL 5.5's): a face's cost for a cluster is −ln max(p, 5·10⁻⁶) of its posterior
//! probability; an edge between two faces of different labels costs 100 λ · w, w = −ln(max(φ/π, 5·10⁻⁶)) for the
//! angle φ between the face normals (convex edges count φ × 0.08, so cuts run along concave creases).

pub mod bk;
mod cached;
pub mod gmm;
pub mod graph;
pub mod graphcut;
pub mod sdf;
pub mod voxel;

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Point3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use cached::{segment_labels, tool_segmentation};
pub use gmm::{Gmm, GmmParams, fit_gmm};
pub use graph::{FaceEdge, FaceGraph};
pub use sdf::{
    SdfComparison, SdfParams, SdfValues, compare_sdf, log_normalize, read_sdf_values, sdf_values, write_sdf_values,
};

use crate::error::{PerceptError, Result};
use crate::mesh::TriangleMesh;

/// Parameters of one segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentParams {
    /// The SDF.
    pub sdf: SdfParams,
    /// The Gaussian mixture.
    pub gmm: GmmParams,
    /// Segments under this share of the surface area are fused into a neighbour. Default 0.05 (the code's
    /// `remove_similar_segm`); 0 keeps every segment.
    pub min_segment_share: f64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self { sdf: SdfParams::default(), gmm: GmmParams::default(), min_segment_share: 0.05 }
    }
}

/// A segmentation: a segment label per face, 0..count, numbered in the order of their first face.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Segmentation {
    /// Label of each face.
    pub labels: Vec<usize>,
    /// Number of segments.
    pub count: usize,
}

/// Convex edges' angle factor (CGAL's `CGAL_CONVEX_FACTOR`).
const CONVEX_FACTOR: f64 = 0.08;
/// λ's scale in the graph cut (CGAL's `CGAL_SMOOTHING_LAMBDA_MULTIPLIER`).
const LAMBDA_MULTIPLIER: f64 = 100.0;
/// Floor of probabilities and angle terms before the logarithm (CGAL's epsilon).
const LOG_FLOOR: f64 = 5e-6;

/// The pairwise links of the graph cut, before λ (CGAL's `calculate_and_log_normalize_dihedral_angles`):
/// −ln(max(φ/π, ε)) for the angle φ between the face normals, φ × 0.08 on convex edges, so cuts run along
/// concave creases. Edge length does not enter (as in CGAL).
fn edge_weights(graph: &FaceGraph) -> Vec<(usize, usize, f64)> {
    graph
        .edges
        .iter()
        .map(|e| {
            let a = e.angle / std::f64::consts::PI;
            let a = if e.convex { a * CONVEX_FACTOR } else { a };
            (e.a, e.b, -a.max(LOG_FLOOR).ln())
        })
        .collect()
}

/// The graph cut of one (mixture, λ): alpha-expansion from the most probable clusters, then connected segments,
/// then the fusing of small ones.
fn cut(
    graph: &FaceGraph,
    values: &[f64],
    mixture: &Gmm,
    weights: &[(usize, usize, f64)],
    lambda: f64,
    min_share: f64,
) -> Segmentation {
    let k = mixture.means.len();
    let mut data = Vec::with_capacity(values.len() * k);
    let mut init = Vec::with_capacity(values.len());
    for &x in values {
        let p = mixture.probabilities(x);
        let best = (0..k).max_by(|&a, &b| p[a].total_cmp(&p[b]).then(b.cmp(&a))).unwrap_or(0);
        init.push(best);
        data.extend(p.iter().map(|q| -q.max(LOG_FLOOR).ln()));
    }
    let scale = lambda * LAMBDA_MULTIPLIER;
    let links: Vec<(usize, usize, f64)> = weights.iter().map(|&(a, b, w)| (a, b, scale * w)).collect();
    let clusters = graphcut::Potts { k, data: &data, links: &links }.alpha_expansion(init);
    let seg = connected_segments(graph, &clusters);
    fuse_small_segments(graph, seg, min_share)
}

/// Connected segments of a labelling: faces linked by an edge and of the same label share a segment.
pub fn connected_segments(graph: &FaceGraph, labels: &[usize]) -> Segmentation {
    let n = labels.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for e in &graph.edges {
        if labels[e.a] == labels[e.b] {
            let (ra, rb) = (find(&mut parent, e.a), find(&mut parent, e.b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| find(&mut parent, i)).collect();
    relabel(&roots)
}

/// Labels renumbered 0.. in the order of their first face.
fn relabel(raw: &[usize]) -> Segmentation {
    let mut map = std::collections::HashMap::new();
    let labels: Vec<usize> = raw
        .iter()
        .map(|r| {
            let next = map.len();
            *map.entry(*r).or_insert(next)
        })
        .collect();
    Segmentation { labels, count: map.len() }
}

/// Fuses, smallest first, every segment under `min_share` of the area into the neighbouring segment it shares
/// the longest boundary with (ties: the lower label). A segment with no neighbour stays.
pub fn fuse_small_segments(graph: &FaceGraph, seg: Segmentation, min_share: f64) -> Segmentation {
    if min_share <= 0.0 || seg.count <= 1 {
        return seg;
    }
    let total: f64 = graph.areas.iter().sum();
    let mut labels = seg.labels;
    let mut stuck: Vec<usize> = Vec::new();
    loop {
        let mut area = std::collections::HashMap::<usize, f64>::new();
        for (f, &l) in labels.iter().enumerate() {
            *area.entry(l).or_default() += graph.areas[f];
        }
        if area.len() <= 1 {
            break;
        }
        let mut small: Vec<(usize, f64)> =
            area.iter().filter(|(l, a)| **a < min_share * total && !stuck.contains(l)).map(|(l, a)| (*l, *a)).collect();
        small.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let Some(&(s, _)) = small.first() else { break };
        let mut border = std::collections::HashMap::<usize, f64>::new();
        for e in &graph.edges {
            let (la, lb) = (labels[e.a], labels[e.b]);
            if la != lb && (la == s || lb == s) {
                *border.entry(if la == s { lb } else { la }).or_default() += e.length;
            }
        }
        let target = border.into_iter().max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        match target {
            Some((t, _)) => labels.iter_mut().filter(|l| **l == s).for_each(|l| *l = t),
            None => stuck.push(s),
        }
    }
    relabel(&labels)
}

fn check_lambda(lambda: f64) -> Result<()> {
    if lambda.is_finite() && (0.0..=1.0).contains(&lambda) {
        Ok(())
    } else {
        Err(PerceptError::InvalidParameter { name: "lambda", message: format!("must be in [0, 1], got {lambda}") })
    }
}

/// One segmentation with `k` clusters and smoothness `lambda` (in [0, 1]).
pub fn segment(mesh: &TriangleMesh, k: usize, lambda: f64, params: &SegmentParams) -> Result<Segmentation> {
    check_lambda(lambda)?;
    let graph = FaceGraph::new(mesh);
    let sdf = sdf_values(mesh, &graph, &params.sdf)?;
    segment_from_sdf(&graph, &sdf, k, lambda, params)
}

/// One segmentation from SDF values already computed.
pub fn segment_from_sdf(
    graph: &FaceGraph,
    sdf: &SdfValues,
    k: usize,
    lambda: f64,
    params: &SegmentParams,
) -> Result<Segmentation> {
    check_lambda(lambda)?;
    let values = log_normalize(&sdf.normalized);
    let g = fit_gmm(&values, k, &params.gmm)?;
    Ok(cut(graph, &values, &g, &edge_weights(graph), lambda, params.min_segment_share))
}

/// Parameters of the paper's sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepParams {
    /// One segmentation's parameters.
    pub segment: SegmentParams,
    /// Cluster counts, inclusive. Default 2..=8.
    pub k_range: (usize, usize),
    /// λ in tenths, inclusive: λ = l / 10. Default 1..=7 (the paper's 0.1..0.7; the code's float loop lost 0.7).
    pub lambda_tenths: (u32, u32),
    /// One segment is chosen only when it is this many times more frequent than the next count. Default
    /// [`ONE_SEGMENT_FACTOR`] (3, the code's `choose_segments.py`).
    pub one_segment_factor: f64,
}

impl SweepParams {
    /// Refuses ranges the sweep cannot run (k from 1 up, λ tenths within 0..=10, each range non-empty) and a
    /// one-segment factor below 1 or not finite.
    fn check(&self) -> Result<()> {
        let ((k0, k1), (l0, l1)) = (self.k_range, self.lambda_tenths);
        if k0 == 0 || k1 < k0 || l1 < l0 || l1 > 10 {
            return Err(PerceptError::InvalidParameter {
                name: "sweep",
                message: "k range from 1 up, λ tenths within 0..=10, each range non-empty".into(),
            });
        }
        if !(self.one_segment_factor.is_finite() && self.one_segment_factor >= 1.0) {
            return Err(PerceptError::InvalidParameter { name: "one_segment_factor", message: "must be >= 1".into() });
        }
        Ok(())
    }
}

impl Default for SweepParams {
    fn default() -> Self {
        Self {
            segment: SegmentParams::default(),
            k_range: (2, 8),
            lambda_tenths: (1, 7),
            one_segment_factor: ONE_SEGMENT_FACTOR,
        }
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    /// Clusters.
    pub k: usize,
    /// Smoothness.
    pub lambda: f64,
    /// The segmentation, after fusing.
    pub segmentation: Segmentation,
}

/// The sweep's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// The SDF values.
    pub sdf: SdfValues,
    /// Every run, in (k, λ) order.
    pub runs: Vec<SweepRun>,
    /// How many runs gave each segment count: (count, runs), most frequent first (ties: fewer segments first).
    pub histogram: Vec<(usize, usize)>,
    /// The chosen segment count.
    pub chosen_count: usize,
    /// The index into `runs` of the chosen segmentation: the first run, in (k, λ) order, with the chosen count
    /// (the paper picks one at random among them "due to similarity"; the first makes it deterministic).
    pub chosen: usize,
}

impl SweepResult {
    /// The chosen segmentation.
    pub fn segmentation(&self) -> &Segmentation {
        &self.runs[self.chosen].segmentation
    }
}

/// The paper's sweep: the SDF once, a mixture per k, then every (k, λ) graph cut in parallel (rayon; the result
/// does not depend on the thread count). `progress`, when given, is called with (runs done, runs in all) as runs
/// finish.
pub fn sweep(
    mesh: &TriangleMesh,
    params: &SweepParams,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<SweepResult> {
    params.check()?;
    let graph = FaceGraph::new(mesh);
    let sdf = sdf_values(mesh, &graph, &params.segment.sdf)?;
    sweep_from_sdf(&graph, sdf, params, progress)
}

/// The sweep on SDF values already computed (for the mesh `graph` was built from).
pub fn sweep_from_sdf(
    graph: &FaceGraph,
    sdf: SdfValues,
    params: &SweepParams,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<SweepResult> {
    params.check()?;
    let (k0, k1) = params.k_range;
    let (l0, l1) = params.lambda_tenths;
    if sdf.normalized.len() != graph.faces() {
        return Err(PerceptError::LengthMismatch {
            what: "SDF values",
            got: sdf.normalized.len(),
            expected: graph.faces(),
        });
    }
    let values = log_normalize(&sdf.normalized);
    let weights = edge_weights(graph);
    let mixtures: Vec<Gmm> =
        (k0..=k1).into_par_iter().map(|k| fit_gmm(&values, k, &params.segment.gmm)).collect::<Result<_>>()?;
    let jobs: Vec<(usize, u32)> = (k0..=k1).flat_map(|k| (l0..=l1).map(move |l| (k, l))).collect();
    let done = AtomicUsize::new(0);
    let total = jobs.len();
    // The costly runs (more clusters) start first, so that the threads finish together; the runs are then put
    // back in (k, λ) order, and each is computed the same way whatever thread runs it.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| jobs[b].0.cmp(&jobs[a].0).then(a.cmp(&b)));
    let mut indexed: Vec<(usize, SweepRun)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&idx| {
            let (k, l) = jobs[idx];
            let lambda = l as f64 / 10.0;
            let segmentation =
                cut(graph, &values, &mixtures[k - k0], &weights, lambda, params.segment.min_segment_share);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(d, total);
            }
            (idx, SweepRun { k, lambda, segmentation })
        })
        .collect();
    indexed.sort_by_key(|r| r.0);
    let runs: Vec<SweepRun> = indexed.into_iter().map(|r| r.1).collect();
    let histogram = count_histogram(runs.iter().map(|r| r.segmentation.count));
    let chosen_count = choose_count(&histogram, params.one_segment_factor);
    let chosen = runs.iter().position(|r| r.segmentation.count == chosen_count).expect("the count came from a run");
    Ok(SweepResult { sdf, runs, histogram, chosen_count, chosen })
}

/// How many runs gave each segment count: (count, runs), most frequent first, ties to fewer segments (so the rule
/// below prefers the simpler segmentation when two counts are equally frequent).
pub fn count_histogram(counts: impl IntoIterator<Item = usize>) -> Vec<(usize, usize)> {
    let mut histogram: Vec<(usize, usize)> = Vec::new();
    for c in counts {
        match histogram.iter_mut().find(|h| h.0 == c) {
            Some(h) => h.1 += 1,
            None => histogram.push((c, 1)),
        }
    }
    histogram.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    histogram
}

/// The factor of the paper's rule: one segment is chosen only when it has at least this many times the runs of
/// the next most frequent count (the authors' `choose_segments.py`: 3).
pub const ONE_SEGMENT_FACTOR: f64 = 3.0;

/// The paper's rule on a histogram sorted most frequent first: the most frequent count, except that one segment
/// needs `factor` times the runs of the next count.
pub fn choose_count(histogram: &[(usize, usize)], factor: f64) -> usize {
    match histogram {
        [(1, n1), (c2, n2), ..] if (*n1 as f64) < factor * *n2 as f64 => *c2,
        [(c, _), ..] => *c,
        [] => 1,
    }
}

/// The segment of each point: the label of the face closest to it (for point samples of the segmented mesh).
pub fn label_points(mesh: &TriangleMesh, segmentation: &Segmentation, points: &[Point3<f64>]) -> Result<Vec<usize>> {
    if segmentation.labels.len() != mesh.faces().len() {
        return Err(PerceptError::LengthMismatch {
            what: "segment labels",
            got: segmentation.labels.len(),
            expected: mesh.faces().len(),
        });
    }
    Ok(points.par_iter().map(|p| segmentation.labels[mesh.closest_point(p).face]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_count_rule() {
        assert_eq!(choose_count(&[(2, 20), (3, 10), (1, 5)], 3.0), 2);
        // One segment wins only with 3x the next count.
        assert_eq!(choose_count(&[(1, 29), (2, 10)], 3.0), 2);
        assert_eq!(choose_count(&[(1, 30), (2, 10)], 3.0), 1);
        assert_eq!(choose_count(&[(1, 49)], 3.0), 1);
        assert_eq!(choose_count(&[], 3.0), 1);
    }

    #[test]
    fn the_histogram_breaks_ties_towards_fewer_segments() {
        // 3 and 2 segments equally often: 2 comes first and is chosen; the order of the runs does not matter.
        let h = count_histogram([3, 2, 3, 5, 2, 1]);
        assert_eq!(h, vec![(2, 2), (3, 2), (1, 1), (5, 1)]);
        assert_eq!(count_histogram([2, 3, 1, 5, 3, 2]), h);
        assert_eq!(choose_count(&h, ONE_SEGMENT_FACTOR), 2);
        // One segment most frequent but under 3x the next: the next count.
        let h = count_histogram([1, 1, 1, 1, 1, 4, 4]);
        assert_eq!(choose_count(&h, ONE_SEGMENT_FACTOR), 4);
        let h = count_histogram([1, 1, 1, 1, 1, 1, 4, 4]);
        assert_eq!(choose_count(&h, ONE_SEGMENT_FACTOR), 1);
    }

    #[test]
    fn both_sweeps_refuse_the_same_bad_parameters() {
        let bad = [
            SweepParams { k_range: (0, 3), ..SweepParams::default() },
            SweepParams { k_range: (4, 3), ..SweepParams::default() },
            SweepParams { lambda_tenths: (1, 11), ..SweepParams::default() },
            SweepParams { one_segment_factor: f64::NAN, ..SweepParams::default() },
            SweepParams { one_segment_factor: 0.5, ..SweepParams::default() },
        ];
        let mesh =
            voxel::voxel_boxes_mesh(&[(Point3::origin(), nalgebra::Vector3::new(0.02, 0.02, 0.02))], 0.01).unwrap();
        let graph = FaceGraph::new(&mesh);
        let sdf =
            SdfValues { raw: vec![0.01; graph.faces()], normalized: vec![0.5; graph.faces()], range: (0.01, 0.01) };
        for p in &bad {
            assert!(matches!(sweep(&mesh, p, None), Err(PerceptError::InvalidParameter { .. })), "{p:?}");
            assert!(
                matches!(sweep_from_sdf(&graph, sdf.clone(), p, None), Err(PerceptError::InvalidParameter { .. })),
                "{p:?}"
            );
        }
    }
}
