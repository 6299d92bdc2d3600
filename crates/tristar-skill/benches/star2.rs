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
    // One thread, the measuring one (as `cargo xtask align-probe`): a pool of its own thread would hand every call to
    // it and wait, which the alignment does not do.
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build().expect("a pool of one thread");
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

fn segmentation(c: &mut Criterion) {
    use tristar_percept::segmentation::{FaceGraph, SdfParams, SweepParams, sdf_values, sweep, voxel::voxel_hammer};
    // The project's hammer voxelised at 2.5 mm: a closed mesh of about 18k faces.
    let mesh = voxel_hammer(0.0025).expect("the voxel hammer is valid");
    let graph = FaceGraph::new(&mesh);
    let mut g = c.benchmark_group(format!("segmentation, {} faces", mesh.faces().len()));
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
        g.bench_function(format!("SDF, {threads} thread(s)"), |b| {
            b.iter(|| pool.install(|| sdf_values(black_box(&mesh), &graph, &SdfParams::default()).expect("SDF")))
        });
        g.bench_function(format!("sweep of 49 (SDF included), {threads} thread(s)"), |b| {
            b.iter(|| pool.install(|| sweep(black_box(&mesh), &SweepParams::default(), None).expect("sweep")))
        });
    }
    g.finish();
}

criterion_group!(benches, bench, segmentation);
criterion_main!(benches);
