//! IK statistics on seeded random reachable targets: success, descents, iterations, time per solve.
//! `cargo run --release --example ik_stats`
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_robot::{Chain, IkOptions, IkSolver, shipped_models_dir};

fn main() {
    let dir = shipped_models_dir();
    let cases = [
        ("ur5e (numerical)", Chain::from_urdf_file(dir.join("ur5e.urdf"), "base", "tool0").expect("model"), false),
        (
            "baxter_left_arm",
            Chain::from_urdf_file(dir.join("baxter_left_arm.urdf"), "base", "left_gripper").expect("model"),
            true,
        ),
        ("youbot_arm", Chain::from_urdf_file(dir.join("youbot_arm.urdf"), "arm_link_0", "tcp").expect("model"), true),
    ];
    for (name, chain, analytic) in cases {
        let solver =
            IkSolver::with_options(chain.clone(), IkOptions { use_analytic: analytic, ..IkOptions::default() });
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let targets: Vec<_> = (0..1000)
            .map(|_| {
                let q: Vec<f64> =
                    chain.joints().iter().map(|j| rng.random_range(j.lower.max(-3.0)..j.upper.min(3.0))).collect();
                chain.fk(&q).expect("sizes")
            })
            .collect();
        let seed: Vec<f64> = chain.joints().iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect();
        let (mut ok, mut attempts, mut iters, mut worst) = (0, 0, 0, 0usize);
        let t = Instant::now();
        for target in &targets {
            if let Ok(s) = solver.solve(target, &seed) {
                ok += (s.position_error < 1e-6 && s.orientation_error < 1e-6) as usize;
                attempts += s.attempts;
                iters += s.iterations;
                worst = worst.max(s.attempts);
            }
        }
        let us = t.elapsed().as_secs_f64() * 1e6 / targets.len() as f64;
        println!(
            "{name}: {:.1} % full pose, {:.2} descents and {:.1} iterations per solve (worst {worst} descents), {us:.1} us per solve",
            ok as f64 / 10.0,
            attempts as f64 / 1000.0,
            iters as f64 / 1000.0
        );
    }
}
