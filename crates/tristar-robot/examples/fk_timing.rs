//! Best-case timing of FK and Jacobian on a noisy, shared machine: the minimum over many short rounds of 1000
//! calls each (a quiet moment of the machine), next to the criterion means. `cargo run --release --example fk_timing`
use std::hint::black_box;
use std::time::Instant;

use nalgebra::Matrix6xX;
use tristar_robot::{Chain, JacobianFrame, shipped_models_dir};

fn min_round(qs: &[[f64; 6]], rounds: usize, mut f: impl FnMut(&[f64; 6])) -> f64 {
    let mut best = f64::MAX;
    for _ in 0..rounds {
        let t = Instant::now();
        for q in qs {
            f(black_box(q));
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / qs.len() as f64);
    }
    best
}

fn main() {
    let chain = Chain::from_urdf_file(shipped_models_dir().join("ur5e.urdf"), "base", "tool0").expect("model");
    let qs: Vec<[f64; 6]> =
        (0..1000).map(|k| std::array::from_fn(|i| ((k * 7 + i * 13) % 628) as f64 / 100.0 - 3.0)).collect();
    let mut j = Matrix6xX::zeros(6);
    let fk = min_round(&qs, 500, |q| {
        black_box(chain.fk(q).expect("6 joints"));
    });
    let fkm = min_round(&qs, 500, |q| {
        black_box(chain.fk_matrix(q).expect("6 joints"));
    });
    let jac = min_round(&qs, 500, |q| {
        black_box(chain.jacobian_into(q, JacobianFrame::WorldAligned, &mut j).expect("sizes"));
    });
    println!(
        "UR5e best of 500 rounds x 1000 calls: fk (Pose) {fk:.1} ns, fk_matrix {fkm:.1} ns, jacobian (world aligned) {jac:.1} ns"
    );
}
