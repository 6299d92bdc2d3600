//! Per-call cost of the hot verbs: so(3)/se(3) exp and log, the adjoint, screw motions between poses, and
//! interpolation at 1° / 1 mm.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{Translation3, Vector3, Vector6};
use std::hint::black_box;
use tristar_geom::{InterpolationStep, Pose, ScrewMotion, interpolate, se3, so3};

/// A fixed, seed-free set of inputs: angles spread over (0, π), including small ones.
fn twists() -> Vec<Vector6<f64>> {
    (0..64)
        .map(|i| {
            let a = i as f64 * 0.37;
            let w =
                Vector3::new(a.sin(), (1.3 * a).cos(), (0.7 * a).sin()).normalize() * (0.05 + (i % 30) as f64 * 0.1);
            se3::twist(&w, &Vector3::new(0.1 * a.cos(), -0.2, 0.05 * a.sin()))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let xis = twists();
    let poses: Vec<Pose> = xis.iter().map(se3::exp).collect();
    let mut i = 0usize;
    let mut next = || {
        i = (i + 1) % xis.len();
        i
    };

    c.bench_function("so3_exp", |b| b.iter(|| so3::exp(black_box(&se3::angular(&xis[next()])))));
    c.bench_function("so3_log", |b| b.iter(|| so3::log(black_box(&poses[next()].rotation))));
    c.bench_function("se3_exp", |b| b.iter(|| se3::exp(black_box(&xis[next()]))));
    c.bench_function("se3_log", |b| b.iter(|| se3::log(black_box(&poses[next()]))));
    c.bench_function("se3_adjoint", |b| b.iter(|| se3::adjoint(black_box(&poses[next()]))));
    c.bench_function("screw_motion_between_body", |b| {
        b.iter(|| {
            let k = next();
            ScrewMotion::between_body(black_box(&poses[k]), black_box(&poses[(k + 1) % poses.len()]))
        })
    });

    // A 30° turn with a 60 mm move: about 61 poses at 1 mm.
    let a = Pose::from_parts(Translation3::new(0.4, 0.1, 0.2), so3::exp(&Vector3::new(0.1, 0.2, 0.3)));
    let b = a * se3::exp(&se3::twist(&(Vector3::z() * 30f64.to_radians()), &Vector3::new(0.06, 0.0, 0.0)));
    let step = InterpolationStep::default();
    let n = interpolate(&a, &b, &step).expect("valid step").len();
    c.bench_function(&format!("interpolate_{n}_poses"), |bch| {
        bch.iter_batched(|| (a, b), |(a, b)| interpolate(black_box(&a), black_box(&b), &step), BatchSize::SmallInput)
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
