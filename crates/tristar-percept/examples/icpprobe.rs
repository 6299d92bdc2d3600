//! CPU-time probe of the peer comparison (not part of the API): the same calls as `benches/peers/sgprobe.py`
//! makes on small_gicp, on the files of `shared/peers/make_clouds.py`.
//!
//! `cargo run --release -p tristar-percept --example icpprobe -- [--only OP,OP] 5000 50000 200000`
//! (OP: normals, nn, plane, eplane, gicp, p2p; eplane is the element-wise point-to-plane ICP).
//! `ICPPROBE_EPS_SCALE=F` multiplies both convergence tolerances by F (where the registrations stop, README).
//!
//! Timing: CPU time of this thread, which is the rayon pool's only worker, so other processes' load hardly
//! matters. The kernel updates `/proc/thread-self/schedstat` only at scheduler ticks and switches (a few ms), so a
//! single short call is quantised; each figure is therefore the mean over as many calls as fill at least
//! [`BATCH_MS`] of CPU time, and the best of [`BATCHES`] such batches is reported. `sgprobe.py` uses the same rule.

use nalgebra::Isometry3;
use tristar_percept::normals::estimate_normals_covariances;
use tristar_percept::registration::{
    IcpParams, RegistrationResult, evaluate_registration, gicp, icp_point_to_plane, icp_point_to_plane_elementwise,
    icp_point_to_point, pose_error,
};
use tristar_percept::{KdTree, PointCloud, io};

/// Minimum CPU time per batch, ms.
const BATCH_MS: f64 = 300.0;
/// Batches per figure (best kept).
const BATCHES: usize = 3;

/// CPU time of this thread so far, ms.
fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("Linux schedstat");
    s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()).expect("schedstat field") / 1e6
}

/// Best batch mean of `f`'s CPU time, ms, and its last output.
fn time<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = f(); // warm-up
    let mut best = f64::INFINITY;
    for _ in 0..BATCHES {
        let t0 = cpu_ms();
        let mut reps = 0usize;
        while reps < 1 || cpu_ms() - t0 < BATCH_MS {
            out = std::hint::black_box(f());
            reps += 1;
        }
        best = best.min((cpu_ms() - t0) / reps as f64);
    }
    (best, out)
}

fn truth() -> Isometry3<f64> {
    let text = std::fs::read_to_string("/tmp/peersdata/ground_truth.json").expect("ground_truth.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let m = nalgebra::Matrix3::from_fn(|i, j| v["T_target_source"][i][j].as_f64().expect("number"));
    let t = |i: usize| v["T_target_source"][i][3].as_f64().expect("number");
    Isometry3::from_parts(nalgebra::Translation3::new(t(0), t(1), t(2)), nalgebra::UnitQuaternion::from_matrix(&m))
}

fn report(name: &str, ms: f64, r: &RegistrationResult, s: &PointCloud, t: &PointCloud, truth: &Isometry3<f64>) {
    let (er, et) = pose_error(&r.t_target_source, truth);
    let tt = KdTree::new(t.points()).expect("target");
    let (f3, _, _) = evaluate_registration(s, &tt, &r.t_target_source, 3e-3);
    println!(
        "  {name}: {ms:.2} ms iters {} rot {:.3} deg trans {:.2} mm fit@3mm {:.4} rmse {:.2} mm",
        r.iterations,
        er.to_degrees(),
        et * 1e3,
        f3,
        r.inlier_rmse * 1e3
    );
}

fn main() {
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build_global();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(str::to_owned).collect());
    let run = |op: &str| only.as_ref().is_none_or(|o| o.iter().any(|x| x == op));
    let truth = truth();
    for n in args.iter().filter_map(|s| s.parse::<usize>().ok()) {
        let s = io::read_cloud(format!("/tmp/peersdata/source_{n}.ply")).expect("source");
        let t = io::read_cloud(format!("/tmp/peersdata/target_{n}.ply")).expect("target");
        println!("n={n}");
        if run("normals") {
            let (ms, _) = time(|| estimate_normals_covariances(&t, 20, 1e-3).expect("normals"));
            println!("  normals+covs k=20 (target): {ms:.2} ms");
        }
        if run("nn") {
            let (ms, nn) = time(|| {
                let tree = KdTree::new(s.points()).expect("source");
                tree.nearest_batch(t.points())
            });
            println!("  build+nn: {ms:.2} ms ({} queries)", nn.len());
            if run("phases") {
                let (b, tree) = time(|| KdTree::new(s.points()).expect("source"));
                let (q, _) = time(|| tree.nearest_batch(t.points()));
                let (m, _) = time(|| tristar_percept::kdtree::morton_order(t.points()));
                println!("  phases: build {b:.2} ms, batch {q:.2} ms (of which Morton order {m:.2} ms)");
            }
        }
        let s = estimate_normals_covariances(&s, 20, 1e-3).expect("normals");
        let t = estimate_normals_covariances(&t, 20, 1e-3).expect("normals");
        let mut p = IcpParams::default();
        if let Some(f) = std::env::var("ICPPROBE_EPS_SCALE").ok().and_then(|v| v.parse::<f64>().ok()) {
            p.convergence.rotation_eps *= f;
            p.convergence.translation_eps *= f;
        }
        let id = Isometry3::identity();
        if run("plane") {
            let (ms, r) = time(|| icp_point_to_plane(&s, &t, None, &id, &p).expect("plane"));
            report("plane", ms, &r, &s, &t, &truth);
        }
        if run("eplane") {
            let (ms, r) = time(|| icp_point_to_plane_elementwise(&s, &t, None, &id, &p).expect("eplane"));
            report("eplane", ms, &r, &s, &t, &truth);
        }
        if run("gicp") {
            let (ms, r) = time(|| gicp(&s, &t, None, &id, &p).expect("gicp"));
            report("gicp", ms, &r, &s, &t, &truth);
        }
        if run("p2p") {
            let (ms, r) = time(|| icp_point_to_point(&s, &t, None, &id, &p).expect("p2p"));
            report("p2p", ms, &r, &s, &t, &truth);
        }
    }
}
