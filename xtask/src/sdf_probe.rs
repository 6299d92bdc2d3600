//! `cargo xtask sdf-probe`: the shape diameter function of a mesh side by side with CGAL's. Times the SDF (best of
//! 3, face graph included) and, given CGAL's values, compares them face by face (`compare_sdf`): a file of
//! `cgal_sdf MESH 1 --sdf-out FILE` (one [0, 1] value per face, face order) or of `cgal_sdf_raw MESH FILE`
//! (per face the centroid, the raw value in metres and the [0, 1] value; faces matched by centroid, since CGAL's
//! reader may reorder them), both built from `bench/peers/`. With the raw values, the eight faces that differ most.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use tristar_percept::TriangleMesh;
use tristar_percept::segmentation::{FaceGraph, SdfParams, SdfValues, compare_sdf, sdf_values, write_sdf_values};

use crate::args::{Args, usage};
use crate::timing::{best_of, process_cpu_ms};

pub const USAGE: &str = "cargo xtask sdf-probe MESH [CGAL_VALUES] [--threads N] [--sdf-out FILE]\n  \
    CGAL_VALUES: the file of `cgal_sdf --sdf-out` or of `cgal_sdf_raw` (bench/peers); \
    --sdf-out writes ours in the `--sdf-out` format; --threads 0 (the default) uses every core";

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let mut a = Args::new(args);
    let threads = a.value::<usize>("--threads", "a number of threads")?.unwrap_or(0);
    let out = a.value::<PathBuf>("--sdf-out", "a file")?;
    let positional = a.finish()?;
    let (mesh_path, cgal) = match positional.as_slice() {
        [mesh] => (mesh, None),
        [mesh, cgal] => (mesh, Some(cgal)),
        _ => usage!("expected MESH and optionally CGAL_VALUES, got {} arguments", positional.len()),
    };
    let mesh = tristar_percept::io::read_mesh(mesh_path)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let timed = pool.install(|| {
        best_of(3, process_cpu_ms, || Ok(sdf_values(&mesh, &FaceGraph::new(&mesh), &SdfParams::default())?))
    })?;
    let (graph, rays) = pool.install(|| -> anyhow::Result<_> {
        let t = std::time::Instant::now();
        let g = FaceGraph::new(&mesh);
        let graph_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        sdf_values(&mesh, &g, &SdfParams { smooth: false, ..SdfParams::default() })?;
        Ok((graph_ms, t.elapsed().as_secs_f64() * 1e3))
    })?;
    let s = timed.output;
    println!("  graph {graph:.1} ms, rays {rays:.1} ms");
    println!(
        "{mesh_path}: {} faces, SDF {:.1} ms wall, {:.0} ms CPU (graph included, {} threads), range {:.3}–{:.3} mm",
        mesh.faces().len(),
        timed.wall_ms,
        timed.cpu_ms,
        pool.current_num_threads(),
        s.range.0 * 1e3,
        s.range.1 * 1e3
    );
    if let Some(o) = out {
        write_sdf_values(&o, &s.normalized)?;
    }
    if let Some(c) = cgal {
        compare(&mesh, &s, Path::new(c))?;
    }
    Ok(())
}

/// Per face of `mesh`, CGAL's values in `path`: `[value]` or `[raw, value]`.
fn read_cgal(mesh: &TriangleMesh, path: &Path) -> anyhow::Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    let rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            l.split_whitespace()
                .map(|t| {
                    t.parse::<f64>().with_context(|| format!("{}:{}: `{t}` is not a number", path.display(), i + 1))
                })
                .collect::<anyhow::Result<Vec<f64>>>()
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    match rows.first().map(Vec::len) {
        Some(1) => Ok(rows),
        Some(5) => {
            // Centroid, raw, [0, 1]: the faces matched by centroid.
            let key = |x: f64, y: f64, z: f64| [x, y, z].map(|c| (c * 1e7).round() as i64);
            let by_centroid: HashMap<[i64; 3], Vec<f64>> =
                rows.iter().map(|r| (key(r[0], r[1], r[2]), vec![r[3], r[4]])).collect();
            (0..mesh.faces().len())
                .map(|f| {
                    let [a, b, c] = mesh.triangle(f);
                    let m = (a.coords + b.coords + c.coords) / 3.0;
                    by_centroid
                        .get(&key(m.x, m.y, m.z))
                        .cloned()
                        .with_context(|| format!("face {f} is not in {}", path.display()))
                })
                .collect()
        }
        _ => bail!("{}: expected one value a line or five (centroid, raw, value)", path.display()),
    }
}

fn compare(mesh: &TriangleMesh, s: &SdfValues, path: &Path) -> anyhow::Result<()> {
    let rows = read_cgal(mesh, path)?;
    if rows.len() != s.normalized.len() {
        bail!("{}: {} values for {} faces", path.display(), rows.len(), s.normalized.len());
    }
    let post: Vec<f64> = rows.iter().filter_map(|r| r.last().copied()).collect();
    println!("[0,1] values vs CGAL: {:?}", compare_sdf(&s.normalized, &post)?);
    if rows[0].len() == 2 {
        let raw: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        println!("raw values vs CGAL: {:?}", compare_sdf(&s.raw, &raw)?);
        let relative = |f: usize| (s.raw[f] - raw[f]).abs() / raw[f];
        let mut worst: Vec<usize> = (0..raw.len()).collect();
        worst.sort_by(|&a, &b| relative(b).total_cmp(&relative(a)));
        for &f in worst.iter().take(8) {
            let [a, b, c] = mesh.triangle(f);
            let centroid = (a.coords + b.coords + c.coords) / 3.0 * 1e3;
            println!(
                "  face {f}: ours raw {:.3} mm, CGAL {:.3} mm; post {:.3} vs {:.3}; centroid {:.2?} normal {:.2?}",
                s.raw[f] * 1e3,
                raw[f] * 1e3,
                s.normalized[f],
                post[f],
                centroid.as_slice(),
                mesh.face_normal(f).as_slice()
            );
        }
    }
    Ok(())
}
