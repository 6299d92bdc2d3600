//! Segmentation probe: `cargo run --release --example segprobe -- MESH|cube-rod|hammer [--threads N] [--obj OUT]`.
//! Prints the SDF and sweep times and the sweep's segment counts per (k, λ).

use nalgebra::{Point3, Vector3};
use tristar_percept::segmentation::SweepParams;
use tristar_percept::segmentation::voxel::voxel_boxes_mesh;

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
    let c0 = cpu_seconds();
    let t = std::time::Instant::now();
    let g = tristar_percept::segmentation::FaceGraph::new(&mesh);
    let sdf = pool.install(|| {
        tristar_percept::segmentation::sdf_values(&mesh, &g, &tristar_percept::segmentation::SdfParams::default())
    })?;
    let (t_sdf, c_sdf) = (t.elapsed().as_secs_f64() * 1e3, (cpu_seconds() - c0) * 1e3);
    let c0 = cpu_seconds();
    let t = std::time::Instant::now();
    let r = pool.install(|| tristar_percept::segmentation::sweep_from_sdf(&g, sdf, &SweepParams::default(), None))?;
    let (t_sw, c_sw) = (t.elapsed().as_secs_f64() * 1e3, (cpu_seconds() - c0) * 1e3);
    println!("SDF {t_sdf:.0} ms wall / {c_sdf:.0} ms CPU; sweep (SDF excluded) {t_sw:.0} ms wall / {c_sw:.0} ms CPU");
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

/// CPU time of the whole process (all threads, user + system), s, from /proc/self/stat (10 ms ticks).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let t = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (t(11) + t(12)) / 100.0
}
