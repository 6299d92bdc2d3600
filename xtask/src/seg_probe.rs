//! `cargo xtask seg-probe`: the paper's segmentation sweep (SDF once, 49 cuts) on a mesh, timed, with the segment
//! count of every (k, λ): tristar's side of `bench/peers/cgal_side_by_side.py`, whose CGAL side prints the same
//! counts. Besides a mesh file, two shapes of the segmentation tests: `cube-rod` (a 6 cm cube with a 10 × 10 ×
//! 120 mm rod) and `mallet` (a 15 mm handle under a 40 mm head), voxelised at 5 mm.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use tristar_percept::TriangleMesh;
use tristar_percept::segmentation::voxel::voxel_boxes_mesh;
use tristar_percept::segmentation::{FaceGraph, SdfParams, SweepParams, sdf_values, sweep_from_sdf};

use crate::args::{Args, usage};
use crate::timing::{best_of, process_cpu_ms};

pub const USAGE: &str = "cargo xtask seg-probe MESH|cube-rod|mallet [--threads N] [--obj OUT]\n  \
    --threads 0 (the default) uses every core; --obj writes the mesh (for CGAL's side)";

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let mut a = Args::new(args);
    let threads = a.value::<usize>("--threads", "a number of threads")?.unwrap_or(0);
    let obj = a.value::<PathBuf>("--obj", "a file")?;
    let positional = a.finish()?;
    let [shape] = positional.as_slice() else { usage!("expected one mesh, got {} arguments", positional.len()) };
    let mesh = mesh(shape)?;
    if let Some(o) = obj {
        tristar_percept::io::write_obj(&o, &mesh)?;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let graph = FaceGraph::new(&mesh);
    let sdf = pool.install(|| best_of(1, process_cpu_ms, || Ok(sdf_values(&mesh, &graph, &SdfParams::default())?)))?;
    let (sdf_wall, sdf_cpu) = (sdf.wall_ms, sdf.cpu_ms);
    let swept = pool.install(|| {
        best_of(1, process_cpu_ms, || Ok(sweep_from_sdf(&graph, sdf.output.clone(), &SweepParams::default(), None)?))
    })?;
    let r = swept.output;
    println!(
        "SDF {sdf_wall:.0} ms wall / {sdf_cpu:.0} ms CPU; sweep (SDF excluded) {:.0} ms wall / {:.0} ms CPU",
        swept.wall_ms, swept.cpu_ms
    );
    println!(
        "{} faces, {} threads, histogram {:?}, chosen {} (run {})",
        mesh.faces().len(),
        pool.current_num_threads(),
        r.histogram,
        r.chosen_count,
        r.chosen
    );
    for k in 2..=8 {
        let counts: Vec<String> =
            r.runs.iter().filter(|run| run.k == k).map(|run| run.segmentation.count.to_string()).collect();
        println!("k={k}: {}", counts.join(" "));
    }
    Ok(())
}

fn mesh(shape: &str) -> anyhow::Result<TriangleMesh> {
    let boxes = match shape {
        "cube-rod" => [
            (Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)),
            (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12)),
        ],
        "mallet" => [
            (Point3::new(0.0, 0.0, -0.05), Vector3::new(0.015, 0.015, 0.25)),
            (Point3::new(0.02, 0.0, 0.095), Vector3::new(0.12, 0.04, 0.04)),
        ],
        path => return Ok(tristar_percept::io::read_mesh(path)?),
    };
    Ok(voxel_boxes_mesh(&boxes, 0.005)?)
}
