//! `tristar segment`: a mesh's segmentation by the shape diameter function (paper 2.3.1,
//! `tristar_percept::segmentation`): one run with `--k` and `--lambda`, or the paper's sweep (k = 2..8,
//! λ = 0.1..0.7, the segment count chosen by the paper's rule) with `--sweep`.
//!
//! `-o OUT.ply` writes the mesh as ASCII PLY with a `uint label` property on each face (after `vertex_indices`).
//! `--sdf-out FILE` writes the normalised SDF value of each face, one a line in face order (the format of
//! CGAL's `sdf_values` as `bench/peers/cgal_sdf.cpp --sdf-out` prints it).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use serde_json::json;
use tristar_percept::TriangleMesh;
use tristar_percept::segmentation::{
    FaceGraph, SegmentParams, Segmentation, SweepParams, SweepResult, sdf_values, segment_from_sdf, sweep,
};

use super::files::{read_mesh, write_atomic, write_atomic_with};
use super::{Exit, Failure, bad, finish};

/// Summary format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SummaryFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object.
    Json,
}

/// Arguments of `tristar segment`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar segment models/objects/gavel.obj --k 3 --lambda 0.3 -o gavel_segments.ply
  tristar segment models/objects/spatula.obj --sweep --sdf-out spatula_sdf.txt --format json
  tristar segment models/objects/gavel.obj --sweep --k-range 2,4 --lambda-range 0.2,0.5

The PLY has a `uint label` property per face; segments under 5% of the surface are fused into a neighbour.")]
pub struct Args {
    /// The mesh (OBJ, PLY or STL; closed, consistently oriented).
    #[arg(value_name = "MESH")]
    pub mesh: PathBuf,
    /// Clusters of the Gaussian mixture (one run).
    #[arg(long, value_name = "K", requires = "lambda", conflicts_with = "sweep")]
    pub k: Option<usize>,
    /// Smoothness of the graph cut, in [0, 1] (one run).
    #[arg(long, value_name = "L", requires = "k", conflicts_with = "sweep")]
    pub lambda: Option<f64>,
    /// The paper's sweep over k and λ (49 runs), choosing the most frequent segment count.
    #[arg(long)]
    pub sweep: bool,
    /// The sweep's k range, inclusive: K0,K1. Default 2,8.
    #[arg(long, value_name = "K0,K1", requires = "sweep")]
    pub k_range: Option<String>,
    /// The sweep's λ range, inclusive, in steps of 0.1: L0,L1. Default 0.1,0.7.
    #[arg(long, value_name = "L0,L1", requires = "sweep")]
    pub lambda_range: Option<String>,
    /// Write the segmented mesh as PLY with a per-face `label` property (atomically).
    #[arg(short = 'o', long = "output", value_name = "OUT.ply")]
    pub output: Option<PathBuf>,
    /// Write the normalised SDF value of each face, one a line (atomically).
    #[arg(long, value_name = "FILE")]
    pub sdf_out: Option<PathBuf>,
    /// Summary format.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    pub format: SummaryFormat,
}

/// The mesh as ASCII PLY with a `label` per face.
pub fn write_labelled_ply(path: &std::path::Path, mesh: &TriangleMesh, labels: &[usize]) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = std::io::BufWriter::new(f);
    let mut head = String::from("ply\nformat ascii 1.0\ncomment tristar segment: per-face segment label\n");
    let _ = writeln!(head, "element vertex {}", mesh.vertices().len());
    head += "property double x\nproperty double y\nproperty double z\n";
    let _ = writeln!(head, "element face {}", mesh.faces().len());
    head += "property list uchar uint vertex_indices\nproperty uint label\nend_header\n";
    let io = |e: std::io::Error| e.to_string();
    w.write_all(head.as_bytes()).map_err(io)?;
    for v in mesh.vertices() {
        writeln!(w, "{} {} {}", v.x, v.y, v.z).map_err(io)?;
    }
    for (f, l) in mesh.faces().iter().zip(labels) {
        writeln!(w, "3 {} {} {} {l}", f[0], f[1], f[2]).map_err(io)?;
    }
    w.flush().map_err(io)?;
    w.get_ref().sync_all().map_err(io)
}

fn pair<T: std::str::FromStr>(text: &str, flag: &str) -> Result<(T, T), Failure> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let parse = |s: &str| s.parse::<T>().map_err(|_| bad(format!("{flag}: `{s}` is not a valid number")));
    match parts.as_slice() {
        [a, b] => Ok((parse(a)?, parse(b)?)),
        _ => Err(bad(format!("{flag}: expected two numbers A,B, got `{text}`"))),
    }
}

fn tenths(x: f64, flag: &str) -> Result<u32, Failure> {
    let t = (x * 10.0).round();
    if !(x.is_finite() && (x * 10.0 - t).abs() < 1e-6 && (0.0..=10.0).contains(&t)) {
        return Err(bad(format!("{flag}: λ must be a multiple of 0.1 within [0, 1], got {x}")));
    }
    Ok(t as u32)
}

/// Per segment: faces and share of the surface area.
fn segment_stats(mesh: &TriangleMesh, seg: &Segmentation) -> Vec<(usize, f64)> {
    let mut out = vec![(0usize, 0.0f64); seg.count];
    let total = mesh.area().max(1e-300);
    for (f, &l) in seg.labels.iter().enumerate() {
        if let Some(s) = out.get_mut(l) {
            s.0 += 1;
            s.1 += mesh.face_area(f) / total;
        }
    }
    out
}

fn bar_style() -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} ({elapsed})")
        .expect("a valid template")
        .progress_chars("=> ")
}

fn segment_cmd(args: &Args) -> Result<Exit, Failure> {
    if !args.sweep && args.k.is_none() {
        return Err(bad("give --k K --lambda L for one segmentation, or --sweep"));
    }
    let mesh = read_mesh(&args.mesh, "MESH")?;
    let at = |e: tristar_percept::PerceptError| bad(format!("{}: {e}", args.mesh.display()));
    let (segmentation, sdf, sweep_info) = if args.sweep {
        let mut params = SweepParams::default();
        if let Some(t) = &args.k_range {
            params.k_range = pair::<usize>(t, "--k-range")?;
        }
        if let Some(t) = &args.lambda_range {
            let (a, b) = pair::<f64>(t, "--lambda-range")?;
            params.lambda_tenths = (tenths(a, "--lambda-range")?, tenths(b, "--lambda-range")?);
        }
        let (k0, k1) = params.k_range;
        let (l0, l1) = params.lambda_tenths;
        if k0 == 0 || k1 < k0 || l1 < l0 {
            return Err(bad("--k-range / --lambda-range: each range needs A <= B, and k starts at 1"));
        }
        let runs = ((k1 - k0 + 1) * (l1 - l0 + 1) as usize) as u64;
        // One bar: a spinner while the SDF is computed, then the runs as they finish.
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_message(format!("shape diameter function of {} faces, then {runs} runs", mesh.faces().len()));
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        let started = std::sync::atomic::AtomicBool::new(false);
        let cb = |_done: usize, total: usize| {
            if !started.swap(true, std::sync::atomic::Ordering::Relaxed) {
                pb.disable_steady_tick();
                pb.set_length(total as u64);
                pb.set_message("segmentation sweep");
                pb.set_style(bar_style());
            }
            // One call per finished run; runs finish out of order across threads, so count rather than set.
            pb.inc(1);
        };
        let r: SweepResult = sweep(&mesh, &params, Some(&cb)).map_err(at)?;
        pb.finish_and_clear();
        let chosen = &r.runs[r.chosen];
        let info = (r.histogram.clone(), chosen.k, chosen.lambda, r.runs.len());
        (r.segmentation().clone(), r.sdf, Some(info))
    } else {
        let (k, lambda) = (args.k.unwrap_or(2), args.lambda.unwrap_or(0.3));
        if k == 0 {
            return Err(bad("--k: must be at least 1"));
        }
        if !(lambda.is_finite() && (0.0..=1.0).contains(&lambda)) {
            return Err(bad(format!("--lambda: must be within [0, 1], got {lambda}")));
        }
        let params = SegmentParams::default();
        let graph = FaceGraph::new(&mesh);
        let sdf = sdf_values(&mesh, &graph, &params.sdf).map_err(at)?;
        let seg = segment_from_sdf(&graph, &sdf, k, lambda, &params).map_err(at)?;
        (seg, sdf, None)
    };
    if let Some(p) = &args.output {
        write_atomic_with(p, "-o", |tmp| write_labelled_ply(tmp, &mesh, &segmentation.labels))?;
    }
    if let Some(p) = &args.sdf_out {
        let mut s = String::with_capacity(sdf.normalized.len() * 20);
        for v in &sdf.normalized {
            let _ = writeln!(s, "{v:.17e}");
        }
        write_atomic(p, s.as_bytes(), "--sdf-out")?;
    }
    let stats = segment_stats(&mesh, &segmentation);
    match args.format {
        SummaryFormat::Json => {
            let mut v = json!({
                "mesh": args.mesh.display().to_string(),
                "faces": mesh.faces().len(),
                "segments": segmentation.count,
                "segment_faces": stats.iter().map(|s| s.0).collect::<Vec<_>>(),
                "segment_area_share": stats.iter().map(|s| s.1).collect::<Vec<_>>(),
                "sdf_range_m": [sdf.range.0, sdf.range.1],
            });
            if let Some((hist, k, lambda, runs)) = &sweep_info {
                v["sweep"] = json!({ "runs": runs, "histogram": hist, "chosen_k": k, "chosen_lambda": lambda });
            }
            if let Some(p) = &args.output {
                v["output"] = json!(p.display().to_string());
            }
            println!("{v}");
        }
        SummaryFormat::Text => {
            println!(
                "{}: {} faces, {} segments (SDF {:.1}-{:.1} mm)",
                args.mesh.display(),
                mesh.faces().len(),
                segmentation.count,
                sdf.range.0 * 1e3,
                sdf.range.1 * 1e3
            );
            for (i, (faces, share)) in stats.iter().enumerate() {
                println!("  segment {i}: {faces} faces, {:.1}% of the surface", share * 100.0);
            }
            if let Some((hist, k, lambda, runs)) = &sweep_info {
                let h: Vec<String> = hist.iter().map(|(c, n)| format!("{c} segments x{n}")).collect();
                println!(
                    "  sweep of {runs} runs: {}; chosen the first run with that count: k = {k}, λ = {lambda:.1}",
                    h.join(", ")
                );
            }
            if let Some(p) = &args.output {
                println!("wrote {}", p.display());
            }
            if let Some(p) = &args.sdf_out {
                println!("wrote {}", p.display());
            }
        }
    }
    Ok(Exit::Success)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(segment_cmd(args))
}
