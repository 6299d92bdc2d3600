//! Kinematics benchmarks, side by side with pinocchio (bench/peers/README.md).
//!
//! Inputs: if `$PEERS_DATA` (default `target/peers`) holds `kin_q_fk.csv` and `kin_ik.csv` from
//! `bench/peers/bench_kin.py`, the exact same configurations and 1000 IK problems are used; otherwise equivalent
//! seeded inputs are generated here (q ~ U(-π, π), targets = FK of random configurations, random starts).
//! Success rates are printed once before timing (they are not timings).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_geom::Pose;
use tristar_robot::{Chain, IkOptions, IkSolver, JacobianFrame};

struct IkProblem {
    target: Pose,
    start: Vec<f64>,
}

fn peers_dir() -> PathBuf {
    std::env::var_os("PEERS_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/peers")))
}

fn read_csv(path: &std::path::Path) -> Option<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).ok()?;
    let rows: Option<Vec<Vec<f64>>> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split(',').map(|c| c.trim().parse::<f64>().ok()).collect())
        .collect();
    rows
}

fn pose12(r: &[f64]) -> Pose {
    let m = Matrix3::new(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Pose::from_parts(Translation3::new(r[9], r[10], r[11]), rot)
}

fn ur5e() -> Chain {
    Chain::from_urdf_file(shipped_models_dir().join("ur5e.urdf"), "base", "tool0").expect("shipped UR5e model")
}

fn random_q(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)).collect()
}

fn fk_inputs(chain: &Chain) -> (Vec<[f64; 6]>, &'static str) {
    if let Some(rows) = read_csv(&peers_dir().join("kin_q_fk.csv"))
        && rows.iter().all(|r| r.len() == 6)
    {
        // check against the peers' expected poses
        if let Some(exp) = read_csv(&peers_dir().join("kin_fk_expected.csv")) {
            let mut err: f64 = 0.0;
            for (q, e) in rows.iter().zip(&exp) {
                let (r, p) = chain.fk_matrix(q).expect("6 joints");
                let want = pose12(e);
                err = err.max((p - want.translation.vector).amax());
                let wr = want.rotation.to_rotation_matrix();
                err = err.max((r - wr.matrix()).amax());
            }
            eprintln!("FK vs peers' kin_fk_expected.csv ({} poses): max abs difference {err:.2e}", exp.len());
        }
        return (rows.iter().map(|r| std::array::from_fn(|i| r[i])).collect(), "peers' kin_q_fk.csv");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(20240612);
    (
        (0..100_000)
            .map(|_| std::array::from_fn(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)))
            .collect(),
        "generated",
    )
}

fn ik_inputs(chain: &Chain) -> (Vec<IkProblem>, &'static str) {
    if let Some(rows) = read_csv(&peers_dir().join("kin_ik.csv"))
        && rows.iter().all(|r| r.len() == 24)
    {
        let probs = rows.iter().map(|r| IkProblem { target: pose12(&r[6..18]), start: r[18..24].to_vec() }).collect();
        return (probs, "peers' kin_ik.csv");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(20240613);
    let probs = (0..1000)
        .map(|_| {
            let q = random_q(&mut rng, 6);
            IkProblem { target: chain.fk(&q).expect("6 joints"), start: random_q(&mut rng, 6) }
        })
        .collect();
    (probs, "generated")
}

fn baxter_inputs(chain: &Chain) -> Vec<IkProblem> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..1000)
        .map(|_| {
            let q: Vec<f64> = chain.joints().iter().map(|j| rng.random_range(j.lower..j.upper)).collect();
            IkProblem { target: chain.fk(&q).expect("7 joints"), start: vec![0.0; 7] }
        })
        .collect()
}

fn success(solver: &IkSolver, probs: &[IkProblem], from_start: bool) -> f64 {
    let n = solver.chain().dof();
    let ok = probs
        .iter()
        .filter(|p| {
            let seed = if from_start { p.start.clone() } else { vec![0.0; n] };
            matches!(solver.solve(&p.target, &seed), Ok(s) if s.position_error < 1e-6 && s.orientation_error < 1e-6)
        })
        .count();
    ok as f64 / probs.len() as f64
}

fn benches(c: &mut Criterion) {
    let chain = ur5e();
    let (qs, src) = fk_inputs(&chain);
    let (probs, ik_src) = ik_inputs(&chain);
    eprintln!("inputs: FK {} configurations ({src}), IK {} problems ({ik_src})", qs.len(), probs.len());
    let analytic = IkSolver::new(chain.clone());
    let numeric = IkSolver::with_options(chain.clone(), IkOptions { use_analytic: false, ..IkOptions::default() });
    let ur = analytic.analytic().expect("the UR5e is UR-family").clone();
    let baxter = Chain::from_urdf_file(shipped_models_dir().join("baxter_left_arm.urdf"), "base", "left_gripper")
        .expect("shipped Baxter model");
    let baxter_solver = IkSolver::new(baxter.clone());
    let bprobs = baxter_inputs(&baxter);

    // success rates (not timed)
    let mut raw = [[0.0; 6]; 8];
    let mut branches = 0usize;
    let mut analytic_ok = 0usize;
    for p in &probs {
        let n = ur.solve_raw(&p.target, 0.0, &mut raw);
        branches += n;
        analytic_ok += (n > 0) as usize;
    }
    eprintln!(
        "UR5e closed form: {:.1} % of targets solved, {:.2} branches on average",
        100.0 * analytic_ok as f64 / probs.len() as f64,
        branches as f64 / probs.len() as f64
    );
    eprintln!("UR5e IkSolver (closed form, polished, in limits): {:.1} %", 100.0 * success(&analytic, &probs, false));
    eprintln!("UR5e numerical from zero: {:.1} %", 100.0 * success(&numeric, &probs, false));
    eprintln!("UR5e numerical from the random start: {:.1} %", 100.0 * success(&numeric, &probs, true));
    eprintln!(
        "Baxter numerical from zero (1000 random reachable targets): {:.1} %",
        100.0 * success(&baxter_solver, &bprobs, false)
    );

    let mut g = c.benchmark_group("ur5e");
    let mut i = 0usize;
    g.bench_function("fk_tool0_pose", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(chain.fk(black_box(&qs[i])).expect("6 joints"))
        })
    });
    // the portable code path alone: what the FMA/AVX2 path (the crate's only unsafe code) gains
    g.bench_function("fk_tool0_pose_portable", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(chain.fk_portable(black_box(&qs[i])).expect("6 joints"))
        })
    });
    g.bench_function("fk_tool0_matrix", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(chain.fk_matrix(black_box(&qs[i])).expect("6 joints"))
        })
    });
    let mut links = vec![Pose::identity(); chain.links().len()];
    g.bench_function("fk_every_link", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            chain.link_poses_into(black_box(&qs[i]), &mut links).expect("sizes match");
            black_box(&links);
        })
    });
    let mut j = Matrix6xX::zeros(6);
    for (name, frame) in [
        ("jacobian_world_aligned", JacobianFrame::WorldAligned),
        ("jacobian_space", JacobianFrame::Space),
        ("jacobian_body", JacobianFrame::Body),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(chain.jacobian_into(black_box(&qs[i]), frame, &mut j).expect("sizes match"))
            })
        });
    }
    g.bench_function("jacobian_space_portable", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(chain.jacobian_space_portable_into(black_box(&qs[i]), &mut j).expect("sizes match"))
        })
    });
    let mut k = 0usize;
    g.bench_function("ik_closed_form_all_branches_raw", |b| {
        b.iter(|| {
            k = (k + 1) % probs.len();
            black_box(ur.solve_raw(black_box(&probs[k].target), 0.0, &mut raw))
        })
    });
    g.bench_function("ik_solver_closed_form_checked", |b| {
        b.iter(|| {
            k = (k + 1) % probs.len();
            black_box(analytic.solve_all(black_box(&probs[k].target), &probs[k].start).ok())
        })
    });
    let zero = vec![0.0; 6];
    g.bench_function("ik_numerical_from_zero", |b| {
        b.iter(|| {
            k = (k + 1) % probs.len();
            black_box(numeric.solve(black_box(&probs[k].target), &zero).ok())
        })
    });
    g.bench_function("ik_numerical_from_random_start", |b| {
        b.iter(|| {
            k = (k + 1) % probs.len();
            black_box(numeric.solve(black_box(&probs[k].target), &probs[k].start).ok())
        })
    });
    g.finish();

    let mut g = c.benchmark_group("baxter_left_arm");
    let bq: Vec<Vec<f64>> = {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        (0..1000).map(|_| baxter.joints().iter().map(|jt| rng.random_range(jt.lower..jt.upper)).collect()).collect()
    };
    g.bench_function("fk_left_gripper", |b| {
        b.iter(|| {
            i = (i + 1) % bq.len();
            black_box(baxter.fk(black_box(&bq[i])).expect("7 joints"))
        })
    });
    let mut j7 = Matrix6xX::zeros(7);
    g.bench_function("jacobian_world_aligned", |b| {
        b.iter(|| {
            i = (i + 1) % bq.len();
            black_box(baxter.jacobian_into(black_box(&bq[i]), JacobianFrame::WorldAligned, &mut j7).expect("sizes"))
        })
    });
    let zero7 = vec![0.0; 7];
    g.bench_function("ik_numerical_from_zero", |b| {
        b.iter(|| {
            k = (k + 1) % bprobs.len();
            black_box(baxter_solver.solve(black_box(&bprobs[k].target), &zero7).ok())
        })
    });
    g.finish();
}

criterion_group! {
    name = kinematics;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(kinematics);

/// The shipped `models/robots` folder of this source tree.
fn shipped_models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/robots")
}
