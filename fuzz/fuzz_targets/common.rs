//! Helpers shared by the fuzz targets.

use std::path::PathBuf;

/// A per-process scratch file with the given extension: the mesh readers take paths (they name the file in their
/// errors), so the fuzz input is written to a file first. /dev/shm keeps that in memory when it exists.
#[allow(dead_code)]
pub fn scratch(ext: &str, data: &[u8]) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let path = dir.join(format!("tristar-fuzz-{}.{ext}", std::process::id()));
    std::fs::write(&path, data).expect("the scratch file can be written");
    path
}

/// Runs a mesh reader on `data` and checks the invariants of what it returns.
#[allow(dead_code)]
pub fn mesh(ext: &str, data: &[u8]) {
    let path = scratch(ext, data);
    if let Ok(mesh) = tristar_percept::io::read_mesh(&path) {
        let n = mesh.vertices().len();
        assert!(n > 0 && !mesh.faces().is_empty());
        assert!(mesh.vertices().iter().all(|v| v.coords.iter().all(|x| x.is_finite())));
        assert!(mesh.faces().iter().all(|f| f.iter().all(|&i| (i as usize) < n)));
        // what a user does next with a mesh: sample it
        if let Ok(cloud) = tristar_percept::sampling::sample_uniform(&mesh, 32, 1) {
            assert!(cloud.points().iter().all(|p| p.coords.iter().all(|x| x.is_finite())));
        }
    }
    if let Ok(cloud) = tristar_percept::io::read_cloud(&path) {
        assert!(!cloud.points().is_empty());
        assert!(cloud.points().iter().all(|p| p.coords.iter().all(|x| x.is_finite())));
    }
}

/// Checks that every candidate's tool poses are finite.
#[allow(dead_code)]
pub fn assert_finite_candidates(candidates: &[tristar_skill::Candidate]) {
    for c in candidates {
        let finite =
            c.trajectory.waypoints().iter().all(|w| w.t_world_tool.translation.vector.iter().all(|x| x.is_finite()));
        assert!(finite, "a finite trajectory from validated input");
    }
}
