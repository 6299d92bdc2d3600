//! Benchmarks against the peers (small_gicp, Open3D) on the inputs of `bench/peers/make_clouds.py`.
//!
//! Reads `source_N.ply`, `target_N.ply` and `ground_truth.json` from `$PEERS_DATA` (default `target/peers`, where
//! `bench/peers/make_clouds.py` writes them) when present; otherwise generates an equivalent seeded hammer input (so `cargo bench` always runs). Everything
//! runs in a 1-thread rayon pool (`$PERCEPT_BENCH_THREADS` to change), as the peers' single-thread columns. Sizes: `$PERCEPT_BENCH_SIZES`
//! (default `5000,50000,200000`). Same settings as the peers: 5 cm correspondence bound, 30 iterations, small_gicp's
//! convergence test, identity start, target k-d tree built inside the timed region, k = 20 normals outside it.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Matrix4, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_percept::normals::estimate_normals_covariances;
use tristar_percept::registration::{
    IcpParams, gicp, icp_point_to_plane, icp_point_to_plane_elementwise, icp_point_to_point, pose_error,
};
use tristar_percept::{KdTree, PointCloud, io, sampling, shapes};

struct Input {
    n: usize,
    source: PointCloud,
    target: PointCloud,
    truth: Isometry3<f64>,
    from_peers: bool,
}

fn peers_dir() -> PathBuf {
    std::env::var_os("PEERS_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/peers")))
}

fn read_truth(dir: &std::path::Path) -> Option<Isometry3<f64>> {
    let text = std::fs::read_to_string(dir.join("ground_truth.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let rows = v.get("T_target_source")?.as_array()?;
    let mut m = Matrix4::zeros();
    for (i, r) in rows.iter().enumerate().take(4) {
        for (j, x) in r.as_array()?.iter().enumerate().take(4) {
            m[(i, j)] = x.as_f64()?;
        }
    }
    let rot = nalgebra::Rotation3::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned());
    Some(Isometry3::from_parts(
        nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

fn generated(n: usize) -> Input {
    // Like make_clouds.py: sample the hammer, cut the 10 % with the largest projection on a direction, move by
    // the known pose, add 1 mm noise, shuffle.
    let mesh = shapes::hammer_mesh().expect("the procedural hammer is valid");
    let source = sampling::sample_uniform(&mesh, n, 20240611).expect("n > 0");
    let dir = Vector3::new(0.2, 0.1, -1.0).normalize();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| source.points()[a].coords.dot(&dir).total_cmp(&source.points()[b].coords.dot(&dir)));
    let keep = &order[..n * 9 / 10];
    let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    let truth = Isometry3::from_parts(
        nalgebra::Translation3::new(0.03, -0.02, 0.015),
        nalgebra::UnitQuaternion::from_axis_angle(&axis, 15f64.to_radians()),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let mut pts: Vec<Point3<f64>> = keep
        .iter()
        .map(|&i| {
            let g = |r: &mut ChaCha8Rng| {
                let (u1, u2): (f64, f64) = (r.random::<f64>().max(1e-300), r.random());
                (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos() * 1e-3
            };
            truth * source.points()[i] + Vector3::new(g(&mut rng), g(&mut rng), g(&mut rng))
        })
        .collect();
    for i in (1..pts.len()).rev() {
        let j = rng.random_range(0..=i);
        pts.swap(i, j);
    }
    Input { n, source, target: PointCloud::new(pts).expect("finite"), truth, from_peers: false }
}

fn load(n: usize) -> Input {
    let dir = peers_dir();
    let s = io::read_cloud(dir.join(format!("source_{n}.ply")));
    let t = io::read_cloud(dir.join(format!("target_{n}.ply")));
    match (s, t, read_truth(&dir)) {
        (Ok(source), Ok(target), Some(truth)) => Input { n, source, target, truth, from_peers: true },
        _ => generated(n),
    }
}

fn sizes() -> Vec<usize> {
    std::env::var("PERCEPT_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![5000, 50000, 200000])
}

fn params() -> IcpParams {
    IcpParams::default() // 5 cm, 30 iterations, 0.1° / 1 mm
}

fn report(inp: &Input, name: &str, r: &tristar_percept::registration::RegistrationResult) {
    let (er, et) = pose_error(&r.t_target_source, &inp.truth);
    // fitness at 3 mm, as the peers report it
    let tree = KdTree::new(inp.target.points()).expect("non-empty");
    let (f3, _, _) = tristar_percept::registration::evaluate_registration(&inp.source, &tree, &r.t_target_source, 3e-3);
    println!(
        "ACCURACY n={} peers_input={} {name}: iters={} converged={} rot_err_deg={:.3} trans_err_mm={:.2} fitness@5cm={:.4} fitness@3mm={:.4} rmse_mm={:.2}",
        inp.n,
        inp.from_peers,
        r.iterations,
        r.converged,
        er.to_degrees(),
        et * 1e3,
        r.fitness,
        f3,
        r.inlier_rmse * 1e3
    );
}

fn benches(c: &mut Criterion) {
    let threads = std::env::var("PERCEPT_BENCH_THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    // The global pool (criterion's state cannot move into `ThreadPool::install`); ignore "already built".
    let _ = rayon::ThreadPoolBuilder::new().num_threads(threads).use_current_thread().build_global();
    {
        for n in sizes() {
            let inp = load(n);
            let sample = if n >= 100_000 { 10 } else { 20 };
            let mut g = c.benchmark_group(format!("n{n}"));
            g.sample_size(sample).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));

            // normals + plane-regularised covariances, k = 20 (tree build included, as small_gicp's)
            g.bench_function(BenchmarkId::new("normals_covariances_k20", n), |b| {
                b.iter(|| black_box(estimate_normals_covariances(&inp.target, 20, 1e-3).expect("ok")))
            });
            let src = estimate_normals_covariances(&inp.source, 20, 1e-3).expect("ok");
            let tgt = estimate_normals_covariances(&inp.target, 20, 1e-3).expect("ok");

            // k-d tree on the source, 1-NN of every target point (as loaded, and aligned by the inverse truth)
            let aligned: Vec<Point3<f64>> = inp.target.points().iter().map(|p| inp.truth.inverse() * p).collect();
            g.bench_function(BenchmarkId::new("kdtree_build", n), |b| {
                b.iter(|| black_box(KdTree::new(inp.source.points()).expect("ok")))
            });
            let tree = KdTree::new(inp.source.points()).expect("ok");
            g.bench_function(BenchmarkId::new("nn_as_loaded", n), |b| {
                b.iter(|| black_box(tree.nearest_batch(inp.target.points())))
            });
            g.bench_function(BenchmarkId::new("nn_aligned", n), |b| b.iter(|| black_box(tree.nearest_batch(&aligned))));
            g.bench_function(BenchmarkId::new("kdtree_build_plus_nn_as_loaded", n), |b| {
                b.iter(|| {
                    let t = KdTree::new(inp.source.points()).expect("ok");
                    black_box(t.nearest_batch(inp.target.points()))
                })
            });

            let id = Isometry3::identity();
            let p = params();
            let run_pl = || {
                let tree = KdTree::new(tgt.points()).expect("ok");
                icp_point_to_plane(&src, &tgt, Some(&tree), &id, &p).expect("converges")
            };
            // small_gicp's PLANE_ICP objective (the point-to-plane comparison)
            let run_epl = || {
                let tree = KdTree::new(tgt.points()).expect("ok");
                icp_point_to_plane_elementwise(&src, &tgt, Some(&tree), &id, &p).expect("converges")
            };
            let run_gicp = || {
                let tree = KdTree::new(tgt.points()).expect("ok");
                gicp(&src, &tgt, Some(&tree), &id, &p).expect("converges")
            };
            let run_pt = || {
                let tree = KdTree::new(tgt.points()).expect("ok");
                icp_point_to_point(&src, &tgt, Some(&tree), &id, &p).expect("converges")
            };
            report(&inp, "point_to_plane", &run_pl());
            report(&inp, "point_to_plane_elementwise", &run_epl());
            report(&inp, "gicp", &run_gicp());
            report(&inp, "point_to_point", &run_pt());
            g.bench_function(BenchmarkId::new("icp_point_to_plane", n), |b| b.iter(|| black_box(run_pl())));
            g.bench_function(BenchmarkId::new("icp_point_to_plane_elementwise", n), |b| {
                b.iter(|| black_box(run_epl()))
            });
            g.bench_function(BenchmarkId::new("gicp", n), |b| b.iter(|| black_box(run_gicp())));
            g.bench_function(BenchmarkId::new("icp_point_to_point", n), |b| b.iter(|| black_box(run_pt())));
            g.finish();
        }
    }
}

criterion_group!(percept, benches);
criterion_main!(percept);
