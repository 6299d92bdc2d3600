//! `cargo xtask icp-probe`: tristar's side of the registration side by side with small_gicp
//! (`bench/peers/side_by_side.py`): the same calls as `bench/peers/sgprobe.py` makes on small_gicp, on the inputs of
//! `bench/peers/make_clouds.py`, timed the same way (thread CPU time, [`crate::timing::best_batch`]) on a one-thread
//! pool that runs on this thread. Its output lines are what `side_by_side.py` parses.
//!
//! For figures worth comparing, build it in release (`cargo run --release -p xtask -- icp-probe ...`; the side by
//! side builds it with `-C target-cpu=native`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion};
use tristar_percept::normals::estimate_normals_covariances;
use tristar_percept::registration::{
    IcpParams, RegistrationResult, evaluate_registration, gicp, icp_point_to_plane, icp_point_to_plane_elementwise,
    icp_point_to_point, pose_error,
};
use tristar_percept::{KdTree, PointCloud, io};

use crate::args::{Args, usage};
use crate::timing::best_batch;

pub const USAGE: &str = "cargo xtask icp-probe [--data DIR] [--only OP,OP...] [--eps-scale F] N [N...]\n  \
    N: input sizes (source_N.ply, target_N.ply in DIR, default $PEERS_DATA or target/peers); \
    OP: normals, nn, plane, eplane, gicp, p2p (default all); \
    --eps-scale multiplies both convergence tolerances by F";

const OPERATIONS: [&str; 6] = ["normals", "nn", "plane", "eplane", "gicp", "p2p"];

/// Where the peers' inputs are: `$PEERS_DATA`, else `target/peers` (what `bench/peers/make_clouds.py` writes).
pub fn peers_data(root: &Path) -> PathBuf {
    std::env::var_os("PEERS_DATA").map_or_else(|| root.join("target/peers"), PathBuf::from)
}

pub fn run(root: &Path, args: &[String]) -> anyhow::Result<()> {
    let mut a = Args::new(args);
    let data = a.value::<PathBuf>("--data", "a directory")?.unwrap_or_else(|| peers_data(root));
    let only = a.list("--only", "operation names")?;
    let eps_scale = a.value::<f64>("--eps-scale", "a number")?;
    let mut sizes = Vec::new();
    for s in a.finish()? {
        match s.parse::<usize>() {
            Ok(n) => sizes.push(n),
            Err(_) => usage!("an input size is a number, got `{s}`"),
        }
    }
    if sizes.is_empty() {
        usage!("no input size given");
    }
    if let Some(bad) = only.iter().find(|o| !OPERATIONS.contains(&o.as_str())) {
        usage!("unknown operation `{bad}` (expected one of {OPERATIONS:?})");
    }
    let wanted = |op: &str| only.is_empty() || only.iter().any(|o| o == op);
    let truth = ground_truth(&data.join("ground_truth.json"))?;
    let mut params = IcpParams::default();
    if let Some(f) = eps_scale {
        params.convergence.rotation_eps *= f;
        params.convergence.translation_eps *= f;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build()?;
    pool.install(|| {
        for n in sizes {
            let read = |side: &str| {
                let path = data.join(format!("{side}_{n}.ply"));
                io::read_cloud(&path)
                    .with_context(|| format!("{} (bench/peers/make_clouds.py writes it)", path.display()))
            };
            let (s, t) = (read("source")?, read("target")?);
            println!("n={n}");
            probe(&s, &t, &truth, &params, &wanted)?;
        }
        Ok(())
    })
}

/// One size: the wanted operations, one line each.
fn probe(
    s: &PointCloud,
    t: &PointCloud,
    truth: &Isometry3<f64>,
    params: &IcpParams,
    wanted: &dyn Fn(&str) -> bool,
) -> anyhow::Result<()> {
    if wanted("normals") {
        let (ms, r) = best_batch(|| estimate_normals_covariances(t, 20, 1e-3))?;
        r?;
        println!("  normals+covs k=20 (target): {ms:.2} ms");
    }
    if wanted("nn") {
        let (ms, nn) = best_batch(|| KdTree::new(s.points()).map(|tree| tree.nearest_batch(t.points())))?;
        println!("  build+nn: {ms:.2} ms ({} queries)", nn?.len());
    }
    let s = estimate_normals_covariances(s, 20, 1e-3)?;
    let t = estimate_normals_covariances(t, 20, 1e-3)?;
    let id = Isometry3::identity();
    type Registration = fn(
        &PointCloud,
        &PointCloud,
        Option<&KdTree>,
        &Isometry3<f64>,
        &IcpParams,
    ) -> Result<RegistrationResult, tristar_percept::PerceptError>;
    let registrations: [(&str, Registration); 4] = [
        ("plane", icp_point_to_plane),
        ("eplane", icp_point_to_plane_elementwise),
        ("gicp", gicp),
        ("p2p", icp_point_to_point),
    ];
    for (name, register) in registrations {
        if wanted(name) {
            let (ms, r) = best_batch(|| register(&s, &t, None, &id, params))?;
            report(name, ms, &r?, &s, &t, truth)?;
        }
    }
    Ok(())
}

fn report(
    name: &str,
    ms: f64,
    r: &RegistrationResult,
    s: &PointCloud,
    t: &PointCloud,
    truth: &Isometry3<f64>,
) -> anyhow::Result<()> {
    let (rot, trans) = pose_error(&r.t_target_source, truth);
    let (fit3, _, _) = evaluate_registration(s, &KdTree::new(t.points())?, &r.t_target_source, 3e-3);
    println!(
        "  {name}: {ms:.2} ms iters {} rot {:.3} deg trans {:.2} mm fit@3mm {fit3:.4} rmse {:.2} mm",
        r.iterations,
        rot.to_degrees(),
        trans * 1e3,
        r.inlier_rmse * 1e3
    );
    Ok(())
}

/// `T_target_source` of `make_clouds.py`'s `ground_truth.json`.
fn ground_truth(path: &Path) -> anyhow::Result<Isometry3<f64>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{} (bench/peers/make_clouds.py writes it)", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let at = |i: usize, j: usize| {
        v["T_target_source"][i][j]
            .as_f64()
            .with_context(|| format!("{}: T_target_source[{i}][{j}] is not a number", path.display()))
    };
    let mut m = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            m[(i, j)] = at(i, j)?;
        }
    }
    Ok(Isometry3::from_parts(Translation3::new(at(0, 3)?, at(1, 3)?, at(2, 3)?), UnitQuaternion::from_matrix(&m)))
}
