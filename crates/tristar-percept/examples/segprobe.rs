//! Segmentation probe: `cargo run --release --example segprobe -- MESH|cube-rod|hammer [--threads N] [--obj OUT]`.
//! Prints the SDF and sweep times and the sweep's segment counts per (k, λ).

use nalgebra::{Point3, Vector3};
use tristar_percept::segmentation::voxel::voxel_boxes_mesh;
use tristar_percept::segmentation::{SweepParams, sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut threads = 0;
    let mut obj = None;
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--threads" => threads = args[i + 1].parse()?,
            "--obj" => obj = Some(args[i + 1].clone()),
            _ => {}
        }
        i += 2;
    }
    let mesh = match args[0].as_str() {
        "cube-rod" => voxel_boxes_mesh(
            &[
                (Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)),
                (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12)),
            ],
            0.005,
        )?,
        "hammer" => voxel_boxes_mesh(
            &[
                (Point3::new(0.0, 0.0, -0.05), Vector3::new(0.015, 0.015, 0.25)),
                (Point3::new(0.02, 0.0, 0.095), Vector3::new(0.12, 0.04, 0.04)),
            ],
            0.005,
        )?,
        p => tristar_percept::io::read_mesh(p)?,
    };
    if let Some(o) = obj {
        tristar_percept::io::write_obj(&o, &mesh)?;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let t = std::time::Instant::now();
    let r = pool.install(|| sweep(&mesh, &SweepParams::default(), None))?;
    println!(
        "{} faces, sweep {:.1} ms (SDF included, {} threads), histogram {:?}, chosen {} (run {})",
        mesh.faces().len(),
        t.elapsed().as_secs_f64() * 1e3,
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
