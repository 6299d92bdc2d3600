//! SDF side by side with CGAL: `cargo run --release --example sdfprobe -- MESH [CGAL_VALUES] [--threads N]
//! [--sdf-out FILE]`. CGAL_VALUES is `cgal_sdf --sdf-out`'s file (one [0, 1] value per face) or a two-column
//! file (raw value in metres, then the [0, 1] value). Prints the time (best of 3) and the comparison.

use tristar_percept::segmentation::{FaceGraph, SdfParams, compare_sdf, sdf_values, write_sdf_values};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut threads = 0;
    let mut out = None;
    let mut pos = Vec::new();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--threads" => {
                threads = args[i + 1].parse()?;
                i += 1;
            }
            "--sdf-out" => {
                out = Some(args[i + 1].clone());
                i += 1;
            }
            a => pos.push(a.to_string()),
        }
        i += 1;
    }
    let mesh = tristar_percept::io::read_mesh(&pos[0])?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut s = None;
    for _ in 0..3 {
        let c0 = cpu_seconds();
        let t = std::time::Instant::now();
        let r = pool.install(|| {
            let g = FaceGraph::new(&mesh);
            sdf_values(&mesh, &g, &SdfParams::default())
        })?;
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        best_cpu = best_cpu.min((cpu_seconds() - c0) * 1e3);
        s = Some(r);
    }
    let s = s.expect("three runs");
    pool.install(|| {
        let t = std::time::Instant::now();
        let g = FaceGraph::new(&mesh);
        let tg = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        let _ = sdf_values(&mesh, &g, &SdfParams { smooth: false, ..SdfParams::default() });
        let tr = t.elapsed().as_secs_f64() * 1e3;
        println!("  graph {tg:.1} ms, rays {tr:.1} ms");
    });
    println!(
        "{}: {} faces, SDF {best:.1} ms wall, {best_cpu:.0} ms CPU (graph included, {} threads), range {:.3}–{:.3} mm",
        pos[0],
        mesh.faces().len(),
        pool.current_num_threads(),
        s.range.0 * 1e3,
        s.range.1 * 1e3
    );
    if let Some(o) = out {
        write_sdf_values(&o, &s.normalized)?;
    }
    if let Some(c) = pos.get(1) {
        let text = std::fs::read_to_string(c)?;
        let mut rows: Vec<Vec<f64>> =
            text.lines().map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect()).collect();
        if rows[0].len() == 5 {
            // Centroid, raw, [0, 1]: match the faces by centroid (CGAL's reader may reorder them).
            let key =
                |x: f64, y: f64, z: f64| [(x * 1e7).round() as i64, (y * 1e7).round() as i64, (z * 1e7).round() as i64];
            let map: std::collections::HashMap<[i64; 3], Vec<f64>> =
                rows.iter().map(|r| (key(r[0], r[1], r[2]), vec![r[3], r[4]])).collect();
            rows = (0..mesh.faces().len())
                .map(|f| {
                    let [a, b, c] = mesh.triangle(f);
                    let m = (a.coords + b.coords + c.coords) / 3.0;
                    map.get(&key(m.x, m.y, m.z)).cloned().unwrap_or_else(|| panic!("face {f} not in CGAL's file"))
                })
                .collect();
        }
        let post: Vec<f64> = rows.iter().map(|r| *r.last().unwrap()).collect();
        let cmp = compare_sdf(&s.normalized, &post)?;
        println!("[0,1] values vs CGAL: {cmp:?}");
        if rows[0].len() == 2 {
            let raw: Vec<f64> = rows.iter().map(|r| r[0]).collect();
            let cr = compare_sdf(&s.raw, &raw)?;
            println!("raw values vs CGAL: {cr:?}");
            let mut worst: Vec<usize> = (0..raw.len()).collect();
            worst.sort_by(|&a, &b| {
                ((s.raw[b] - raw[b]).abs() / raw[b]).total_cmp(&((s.raw[a] - raw[a]).abs() / raw[a]))
            });
            for &f in worst.iter().take(8) {
                let [a, b, c] = mesh.triangle(f);
                let ctr = (a.coords + b.coords + c.coords) / 3.0 * 1e3;
                println!(
                    "  face {f}: ours raw {:.3} mm, CGAL {:.3} mm; post {:.3} vs {:.3}; centroid {:.2?} normal {:.2?}",
                    s.raw[f] * 1e3,
                    raw[f] * 1e3,
                    s.normalized[f],
                    post[f],
                    ctr.as_slice(),
                    mesh.face_normal(f).as_slice()
                );
            }
        }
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
