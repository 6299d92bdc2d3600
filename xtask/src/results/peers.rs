//! The side by sides with the peers, rendered from the JSON files of `bench/peers/results/` (written by the
//! scripts of `bench/peers/`; bench/peers/README.md says how to run them).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use serde::Deserialize;
use serde::de::DeserializeOwned;

/// Reads `dir/name`, or says which script writes it when it is not there.
fn read<T: DeserializeOwned>(dir: &Path, name: &str) -> anyhow::Result<Option<T>> {
    let path = dir.join(name);
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            Ok(Some(serde_json::from_str(&text).with_context(|| format!("{}: not the expected JSON", path.display()))?))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| path.display().to_string()),
    }
}

/// A duration in ms, with as many decimals as it needs.
fn ms(v: f64) -> String {
    match v {
        v if v < 100.0 => format!("{v:.2}"),
        v if v < 1000.0 => format!("{v:.1}"),
        v => format!("{v:.0}"),
    }
}

/// 200000 as 200,000.
fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

pub fn section(dir: &Path) -> anyhow::Result<String> {
    let mut out = String::from(
        "\n## Side by side with the peers\n\n\
         Measured with the scripts of `bench/peers/` (bench/peers/README.md), which write the files this section is \
         rendered from (`bench/peers/results/`). These are timings of one machine at one time, stated with it; \
         compare only figures taken together.\n",
    );
    out.push_str(&match read::<IcpSideBySide>(dir, "icp_side_by_side.json")? {
        Some(r) => icp_side_by_side(&r),
        None => "\n### Registration against small_gicp\n\nNot measured: run `bench/peers/side_by_side.py`.\n".into(),
    });
    out.push_str(&match read::<BenchIcp>(dir, "results_icp.json")? {
        Some(r) => bench_icp(&r),
        None => "\n### The peers' own registration run\n\nNot measured: run `bench/peers/bench_icp.py`.\n".into(),
    });
    out.push_str(&match read::<CgalSideBySide>(dir, "cgal_side_by_side.json")? {
        Some(r) => cgal_side_by_side(&r),
        None => "\n### Segmentation against CGAL\n\nNot measured: run `bench/peers/cgal_side_by_side.py`.\n".into(),
    });
    Ok(out)
}

#[derive(Deserialize)]
struct Machine {
    cpu: String,
    cores: u32,
}

#[derive(Deserialize)]
struct Run {
    start: String,
    end: Option<String>,
    load_before: f64,
    load_after: Option<f64>,
}

/// `start – end, load a–b` of a list of runs.
fn when(runs: &[Run]) -> String {
    let start = runs.first().map_or("?", |r| r.start.as_str());
    let end = runs.last().and_then(|r| r.end.as_deref()).unwrap_or(start);
    let loads = runs.iter().flat_map(|r| [Some(r.load_before), r.load_after]).flatten();
    let (lo, hi) = loads.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), l| (lo.min(l), hi.max(l)));
    format!("{start} to {end}, 1-minute load average {lo:.2}–{hi:.2}")
}

#[derive(Deserialize)]
struct IcpSideBySide {
    machine: Machine,
    small_gicp: String,
    tristar_build: String,
    #[serde(default)]
    note: Option<String>,
    runs: Vec<Run>,
    rows: Vec<IcpRow>,
}

#[derive(Deserialize)]
struct IcpRow {
    n: u64,
    operation: String,
    target_ratio: Option<f64>,
    tristar: IcpFigure,
    small_gicp: IcpFigure,
}

#[derive(Deserialize)]
struct IcpFigure {
    ms: f64,
    iterations: Option<u32>,
    rotation_error_deg: Option<f64>,
    translation_error_mm: Option<f64>,
}

impl IcpFigure {
    fn accuracy(&self) -> Option<String> {
        Some(format!("{:.3} / {:.2} / {}", self.rotation_error_deg?, self.translation_error_mm?, self.iterations?))
    }
}

/// The side by side's operations in table order, with their names.
const OPERATIONS: [(&str, &str); 6] = [
    ("eplane", "point-to-plane ICP, element-wise (`icp_point_to_plane_elementwise` = small_gicp's PLANE_ICP)"),
    ("plane", "point-to-plane ICP, projected (`icp_point_to_plane`, Open3D's objective; against PLANE_ICP)"),
    ("gicp", "GICP"),
    ("p2p", "point-to-point ICP"),
    ("nn", "k-d tree build + 1-NN of every target point"),
    ("normals", "normals + covariances, k = 20"),
];

fn icp_side_by_side(r: &IcpSideBySide) -> String {
    let mut out = format!(
        "\n### Registration against small_gicp\n\n`bench/peers/side_by_side.py`: CPU time of the computing thread, \
         tristar (`cargo xtask icp-probe`, {}) against small_gicp {} (`sgprobe.py`), on the inputs of \
         `make_clouds.py` (the hammer, source N points, target 90 % of them moved 15° and 39 mm with 1 mm noise), \
         interleaved small_gicp, tristar, small_gicp; the small_gicp figure is the faster of its two runs. Each \
         figure is the mean over batches of at least 300 ms after a warm-up, best of 3. Settings as the peers': one \
         thread, 5 cm correspondence bound, 30 iterations, small_gicp's convergence test (0.1°, 1 mm), identity \
         start, target k-d tree built inside the timed region. *time*: the ratio against issue 3's target; \
         *accuracy*: tristar's rotation and translation errors no worse than small_gicp's at the printed \
         precision. {} ({} cores), {}.{}\n\n\
         | N | operation | tristar ms | small_gicp ms | ratio | target | time | tristar rot ° / trans mm / iters | \
         small_gicp | accuracy |\n|---:|---|---:|---:|---:|---:|---|---|---|---|\n",
        r.tristar_build,
        r.small_gicp,
        r.machine.cpu,
        r.machine.cores,
        when(&r.runs),
        r.note.as_ref().map_or(String::new(), |n| format!(" {n}."))
    );
    let mut rows: Vec<&IcpRow> = r.rows.iter().collect();
    let order = |op: &str| OPERATIONS.iter().position(|(o, _)| *o == op).unwrap_or(OPERATIONS.len());
    rows.sort_by_key(|row| (row.n, order(&row.operation)));
    for row in rows {
        let name = OPERATIONS.iter().find(|(o, _)| *o == row.operation).map_or(row.operation.as_str(), |(_, n)| n);
        let ratio = row.tristar.ms / row.small_gicp.ms;
        let (target, time) = match row.target_ratio {
            Some(t) => (format!("≤ {t}"), if ratio <= t { "met" } else { "**missed**" }),
            None => ("–".to_string(), "–"),
        };
        let (ours, theirs) = (row.tristar.accuracy(), row.small_gicp.accuracy());
        let accuracy = match (&row.tristar, &row.small_gicp) {
            (
                IcpFigure { rotation_error_deg: Some(ro), translation_error_mm: Some(to), .. },
                IcpFigure { rotation_error_deg: Some(rs), translation_error_mm: Some(ts), .. },
            ) => {
                // At the printed precision: 3 decimals of a degree, 2 of a millimetre.
                let at = |v: f64, digits: i32| (v * 10f64.powi(digits)).round();
                let no_worse = at(*ro, 3) <= at(*rs, 3) && at(*to, 2) <= at(*ts, 2);
                if no_worse { "no worse" } else { "worse" }
            }
            _ => "–",
        };
        writeln!(
            out,
            "| {} | {name} | {} | {} | {ratio:.3} | {target} | {time} | {} | {} | {accuracy} |",
            thousands(row.n),
            ms(row.tristar.ms),
            ms(row.small_gicp.ms),
            ours.unwrap_or_else(|| "–".into()),
            theirs.unwrap_or_else(|| "–".into()),
        )
        .expect("writing to a String");
    }
    out
}

/// `bench_icp.py`'s `results_icp.json`.
#[derive(Deserialize)]
struct BenchIcp {
    versions: std::collections::BTreeMap<String, String>,
    cpu: String,
    cores: u32,
    loadavg_start: Vec<f64>,
    loadavg_end: Vec<f64>,
    params: BenchIcpParams,
    results: std::collections::BTreeMap<String, BenchIcpThreads>,
}

#[derive(Deserialize)]
struct BenchIcpParams {
    reps: u32,
}

#[derive(Deserialize)]
struct BenchIcpThreads {
    threads: u32,
    sizes: std::collections::BTreeMap<String, BenchIcpSize>,
}

#[derive(Deserialize)]
struct BenchIcpSize {
    source_points: u64,
    target_points: u64,
    preprocess: std::collections::BTreeMap<String, Timing>,
    registration: std::collections::BTreeMap<String, Registration>,
    nn: std::collections::BTreeMap<String, Timing>,
}

#[derive(Deserialize)]
struct Timing {
    median_ms: f64,
}

#[derive(Deserialize)]
struct Registration {
    median_ms: f64,
    min_ms: f64,
    iterations: Option<u32>,
    rot_err_deg: f64,
    trans_err_mm: f64,
    fitness_3mm: f64,
}

fn bench_icp(r: &BenchIcp) -> String {
    let versions: Vec<String> = r.versions.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let mut out = format!(
        "\n### The peers' own registration run\n\n`bench/peers/bench_icp.py` (Open3D and small_gicp through Python, \
         wall time, median of {} after a warm-up; the same inputs and settings as above, Open3D's own convergence \
         test): {}; {} ({} cores), load average {:.2} at the start, {:.2} at the end.\n",
        r.params.reps,
        versions.join(", "),
        r.cpu,
        r.cores,
        r.loadavg_start.first().copied().unwrap_or(f64::NAN),
        r.loadavg_end.first().copied().unwrap_or(f64::NAN),
    );
    fn sizes(t: &BenchIcpThreads) -> Vec<(u64, &BenchIcpSize)> {
        let mut s: Vec<(u64, &BenchIcpSize)> = t.sizes.iter().filter_map(|(k, v)| Some((k.parse().ok()?, v))).collect();
        s.sort_by_key(|(n, _)| *n);
        s
    }
    for t in r.results.values() {
        write!(
            out,
            "\n{} thread(s), registration:\n\n| N src / tgt | method | median ms | min ms | iterations | rot err ° | \
             trans err mm | fitness@3mm |\n|---|---|---:|---:|---:|---:|---:|---:|\n",
            t.threads
        )
        .expect("writing to a String");
        for (_, s) in sizes(t) {
            for (method, g) in &s.registration {
                writeln!(
                    out,
                    "| {} / {} | {method} | {} | {} | {} | {:.3} | {:.2} | {:.3} |",
                    thousands(s.source_points),
                    thousands(s.target_points),
                    ms(g.median_ms),
                    ms(g.min_ms),
                    g.iterations.map_or("–".to_string(), |i| i.to_string()),
                    g.rot_err_deg,
                    g.trans_err_mm,
                    g.fitness_3mm
                )
                .expect("writing to a String");
            }
        }
        let columns: Vec<(u64, &BenchIcpSize)> = sizes(t);
        let header: Vec<String> = columns.iter().map(|(n, _)| format!("N = {}", thousands(*n))).collect();
        write!(
            out,
            "\n{} thread(s), preprocessing and nearest-neighbour search (median ms; the tree on the source, the \
             query every target point):\n\n| operation | {} |\n|---|{}\n",
            t.threads,
            header.join(" | "),
            "---:|".repeat(columns.len())
        )
        .expect("writing to a String");
        let Some((_, first)) = columns.first() else { continue };
        for name in first.preprocess.keys().chain(first.nn.keys()) {
            let cells: Vec<String> = columns
                .iter()
                .map(|(_, s)| {
                    s.preprocess.get(name).or_else(|| s.nn.get(name)).map_or("–".into(), |v| ms(v.median_ms))
                })
                .collect();
            writeln!(out, "| {name} | {} |", cells.join(" | ")).expect("writing to a String");
        }
    }
    out
}

#[derive(Deserialize)]
struct CgalSideBySide {
    machine: Machine,
    #[serde(default)]
    note: Option<String>,
    runs: Vec<CgalRun>,
}

#[derive(Deserialize)]
struct CgalRun {
    mesh: String,
    repetition: u32,
    start: String,
    load_before: f64,
    cgal: CgalFigures,
    tristar: Vec<TristarSegmentation>,
}

#[derive(Deserialize)]
struct CgalFigures {
    sdf_ms: f64,
    sweep_ms: f64,
    faces: u64,
    cgal: String,
}

#[derive(Deserialize)]
struct TristarSegmentation {
    threads: u32,
    sdf_ms: f64,
    sweep_ms: f64,
}

fn cgal_side_by_side(r: &CgalSideBySide) -> String {
    let version = r.runs.first().map_or("?", |run| run.cgal.cgal.as_str());
    let mut out = format!(
        "\n### Segmentation against CGAL\n\n`bench/peers/cgal_side_by_side.py`: wall time of CGAL {version}'s \
         `sdf_values` and of its sweep of 49 `segmentation_from_sdf_values` calls (k = 2..8 × λ = 0.1..0.7; CGAL's \
         own timers, one thread, its only mode) against `cargo xtask seg-probe` on 1 and 2 threads, back to back on \
         the refined hammers of `make_sdf_meshes.py`. The SDF includes the face graph; the sweep excludes the SDF. \
         The ratio is tristar's time on 2 threads over CGAL's. {} ({} cores).{}\n\n\
         | mesh | faces | run | load | CGAL SDF ms | tristar SDF ms, 1 / 2 threads | ratio | CGAL sweep ms | \
         tristar sweep ms, 1 / 2 threads | ratio |\n|---|---:|---|---:|---:|---:|---:|---:|---:|---:|\n",
        r.machine.cpu,
        r.machine.cores,
        r.note.as_ref().map_or(String::new(), |n| format!(" {n}."))
    );
    for run in &r.runs {
        let on = |threads: u32| run.tristar.iter().find(|t| t.threads == threads);
        // Both probes print whole milliseconds.
        let pair = |f: fn(&TristarSegmentation) -> f64| {
            let one = on(1).map_or("–".to_string(), |t| format!("{:.0}", f(t)));
            let two = on(2).map_or("–".to_string(), |t| format!("{:.0}", f(t)));
            format!("{one} / {two}")
        };
        let ratio = |f: fn(&TristarSegmentation) -> f64, theirs: f64| {
            on(2).map_or("–".to_string(), |t| format!("{:.2}", f(t) / theirs))
        };
        writeln!(
            out,
            "| {} | {} | {} ({}) | {:.2} | {:.0} | {} | {} | {:.0} | {} | {} |",
            run.mesh,
            thousands(run.cgal.faces),
            run.repetition,
            run.start,
            run.load_before,
            run.cgal.sdf_ms,
            pair(|t| t.sdf_ms),
            ratio(|t| t.sdf_ms, run.cgal.sdf_ms),
            run.cgal.sweep_ms,
            pair(|t| t.sweep_ms),
            ratio(|t| t.sweep_ms, run.cgal.sweep_ms),
        )
        .expect("writing to a String");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(thousands(200000), "200,000");
        assert_eq!(thousands(4500), "4,500");
        assert_eq!(thousands(590), "590");
        assert_eq!((ms(8.1), ms(212.0), ms(1367.57)), ("8.10".into(), "212.0".into(), "1368".into()));
    }
}
