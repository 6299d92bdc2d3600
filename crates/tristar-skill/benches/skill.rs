//! Learning from 20 demonstrations and applying to one configuration (issue 5's targets: 5 ms and 1 ms).

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use common::*;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use tristar_skill::{ApplyParams, LearnParams, Skill, TaskConfig};

fn bench(c: &mut Criterion) {
    let params = LearnParams::default();
    let (knock, _) = knocking(20, 1, None, 1.0);
    let push = pushing(20, 3, 1.0);
    let (screw, _) = screw_driving(20, 5, 1.0);
    let (write, _) = writing(20, 6, None, 1.0);
    for (name, demos) in [("knocking", &knock), ("pushing", &push), ("screw-driving", &screw), ("writing", &write)] {
        c.bench_function(&format!("learn 20 demos: {name}"), |b| {
            b.iter(|| Skill::learn(black_box(demos), None, &params).unwrap())
        });
    }
    let geometry = pushing_geometry(PUCK_RADIUS);
    c.bench_function("learn 20 demos: pushing + contact areas", |b| {
        b.iter(|| Skill::learn(black_box(&push), Some(&geometry), &params).unwrap())
    });

    let apply = ApplyParams::default();
    let skill = Skill::learn(&screw, None, &params).unwrap();
    let start = trans(0.45, 0.25, 0.03);
    let config = TaskConfig::new(start, start * screw_motion(2.5 * std::f64::consts::TAU));
    c.bench_function("apply: screw-driving, 2 candidates, 2.5 turns", |b| {
        b.iter(|| skill.apply(black_box(&config), &apply).unwrap())
    });
    let skill = Skill::learn(&push, Some(&geometry), &params).unwrap();
    let config = TaskConfig::new(start, nalgebra::Translation3::from(Vector3::new(0.2, 0.0, 0.0)) * start);
    c.bench_function("apply: pushing 20 cm, 1 candidate, touch adjustment", |b| {
        b.iter(|| skill.apply(black_box(&config), &apply).unwrap())
    });
    let skill = Skill::learn(&knock, None, &params).unwrap();
    let config = TaskConfig::at(start);
    c.bench_function("apply: knocking, a range of ~110 candidates", |b| {
        b.iter(|| skill.apply(black_box(&config), &apply).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
