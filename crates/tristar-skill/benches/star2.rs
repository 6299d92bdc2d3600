//! Star 2: the three-step alignment of one source/substitute pair with 5,000-point samples (issue 7: ≤ 20 ms).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use tristar_percept::{sampling, shapes};
use tristar_skill::alignment::{AlignmentObject, ObjectRole, ThreeStepAlignment};

fn bench(c: &mut Criterion) {
    let mesh = shapes::hammer_mesh().expect("the hammer mesh is valid");
    let src = sampling::sample_poisson_disk(&mesh, 5000, 1).expect("sampling works").points().to_vec();
    let t_sub_src =
        Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.05), UnitQuaternion::from_euler_angles(0.7, -0.4, 1.9));
    let sub: Vec<Point3<f64>> = sampling::sample_poisson_disk(&mesh, 5000, 2)
        .expect("sampling works")
        .points()
        .iter()
        .map(|p| t_sub_src * Point3::from(p.coords * 1.2))
        .collect();
    // The source contact area: the striking face of the head (x > 9 cm).
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].x > 0.099).collect();
    let params = ThreeStepAlignment::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool of one thread");
    c.bench_function("three-step alignment, 5,000 points, 1 thread", |b| {
        b.iter(|| {
            pool.install(|| {
                params
                    .align(
                        &AlignmentObject::new(black_box(&src)),
                        &contact,
                        &AlignmentObject::new(&sub),
                        ObjectRole::Tool,
                    )
                    .expect("the hammer aligns")
            })
        })
    });
}

fn parts(c: &mut Criterion) {
    use tristar_percept::registration::{GlobalParams, register_global};
    let mesh = shapes::hammer_mesh().expect("the hammer mesh is valid");
    let src = sampling::sample_poisson_disk(&mesh, 5000, 1).expect("sampling works");
    let sub = sampling::sample_poisson_disk(&mesh, 5000, 2).expect("sampling works");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool of one thread");
    c.bench_function("part: min-volume OBB of 5,000 points", |b| {
        b.iter(|| pool.install(|| tristar_percept::bbox::min_volume_obb(black_box(src.points())).expect("a box")))
    });
    let gp = GlobalParams::for_voxel(0.32 / 50.0, 0);
    c.bench_function("part: register_global 5,000 points, 6.4 mm voxel", |b| {
        b.iter(|| pool.install(|| register_global(black_box(&sub), &src, &gp).expect("registers")))
    });
}

criterion_group!(benches, bench, parts);
criterion_main!(benches);
