//! The tools' segmentations for the three-step alignment (paper 2.3.1): the paper's sweep
//! ([`super::sweep`], k = 2..8 × λ = 0.1..0.7, the segment count by the paper's rule), so that a tool's action
//! part is the segment that holds its contact area rather than the whole tool.
//!
//! A sweep takes up to a second or two per mesh and is deterministic for the mesh, so its result is kept in
//! memory for the rest of the process, keyed by the mesh itself (vertices and faces compared exactly; nothing is
//! written to disk, so nothing can go stale between builds). Callers that share a tool (every Star 2 scenario
//! aligns onto the same source tools) segment it once.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, OnceLock};

use super::{Segmentation, SweepParams, label_points, sweep};
use crate::{PerceptError, TriangleMesh};
use nalgebra::Point3;

/// Kept sweeps: per hash of the mesh, the meshes with that hash and their chosen segmentations.
type Kept = HashMap<u64, Vec<(TriangleMesh, Arc<Segmentation>)>>;

fn kept() -> &'static Mutex<Kept> {
    static KEPT: OnceLock<Mutex<Kept>> = OnceLock::new();
    KEPT.get_or_init(Default::default)
}

fn mesh_hash(mesh: &TriangleMesh) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    mesh.vertices().len().hash(&mut h);
    for v in mesh.vertices() {
        for x in v.coords.iter() {
            x.to_bits().hash(&mut h);
        }
    }
    mesh.faces().hash(&mut h);
    h.finish()
}

/// The paper's segmentation of `mesh`: the chosen run of the default sweep ([`SweepParams::default`]), computed
/// once per process for each distinct mesh.
///
/// The lock is not held while the sweep runs: the sweep runs on rayon's pool, whose threads may pick up another
/// caller's work while they wait, and a lock held across that could be asked for again on the same thread. Two
/// callers of the same new mesh may then both compute it; the sweep is deterministic, so either result is the
/// same and the first one kept is returned to both.
pub fn tool_segmentation(mesh: &TriangleMesh) -> Result<Arc<Segmentation>, PerceptError> {
    let key = mesh_hash(mesh);
    let lookup = |kept: &Kept| kept.get(&key).and_then(|v| v.iter().find(|(m, _)| m == mesh).map(|(_, s)| s.clone()));
    if let Some(s) = lookup(&kept().lock().unwrap_or_else(std::sync::PoisonError::into_inner)) {
        return Ok(s);
    }
    let computed = Arc::new(sweep(mesh, &SweepParams::default(), None)?.segmentation().clone());
    let mut held = kept().lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(s) = lookup(&held) {
        return Ok(s);
    }
    held.entry(key).or_default().push((mesh.clone(), computed.clone()));
    Ok(computed)
}

/// The segment of each of `points` (samples of `mesh`, in its frame) under [`tool_segmentation`]: the label of
/// the face closest to it.
pub fn segment_labels(mesh: &TriangleMesh, points: &[Point3<f64>]) -> Result<Vec<usize>, PerceptError> {
    label_points(mesh, &*tool_segmentation(mesh)?, points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segmentation::voxel::voxel_cube_and_rod;

    /// A 6 cm cube with a 1 cm rod on top: two parts of very different thickness.
    fn cube_and_rod() -> TriangleMesh {
        voxel_cube_and_rod().unwrap()
    }

    #[test]
    fn a_mesh_is_swept_once_and_its_points_take_their_part_s_label() {
        let mesh = cube_and_rod();
        let a = tool_segmentation(&mesh).unwrap();
        // The same mesh (an equal copy) gets the kept result, not a new sweep.
        let b = tool_segmentation(&mesh.clone()).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(a.count, 2, "the rod and the cube");
        let labels = segment_labels(
            &mesh,
            &[Point3::new(0.0, 0.0, 0.14), Point3::new(0.0, 0.0, -0.03), Point3::new(0.03, 0.0, 0.0)],
        )
        .unwrap();
        assert_ne!(labels[0], labels[1], "a point on the rod's top and one under the cube");
        assert_eq!(labels[1], labels[2], "two points on the cube");
        // Another mesh is another entry.
        let moved = mesh.transformed(&nalgebra::Isometry3::translation(0.1, 0.0, 0.0)).unwrap();
        assert!(!Arc::ptr_eq(&a, &tool_segmentation(&moved).unwrap()));
    }
}
