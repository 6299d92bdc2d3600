//! Speed of the rigid-body engine on a push the size of a pushing trial's (criterion; no timing is asserted): the
//! shipped plunger sweeping 20 cm into the shipped puck at 0.2 m/s (it pushes it about 10 cm), then 0.5 s to settle,
//! at 240 steps a second; and building that world alone, which is where the time goes (the convex decompositions).

use criterion::{Criterion, criterion_group, criterion_main};
use tristar_geom::Pose;
use tristar_sim::rigid::{Material, RigidWorld};
use tristar_sim::sensor::resting_pose;

fn bench(c: &mut Criterion) {
    let shipped = tristar_sim::Shipped::source_tree().expect("the source tree's models folder");
    let puck = shipped.object("puck").expect("the shipped puck");
    let plunger = shipped.object("plunger").expect("the shipped plunger");
    let t_world_puck = resting_pose(&puck.mesh, 0.0, 0.0, 0.0);
    // the plunger's frame down, its lowest point 1 cm above the table, 15 cm behind the puck
    let start = Pose::translation(-0.15, 0.0, 0.0);
    let path: Vec<Pose> = (1..=20).map(|i| Pose::translation(-0.15 + 0.01 * i as f64, 0.0, 0.0)).collect();
    let lowest = plunger.mesh.vertices().iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
    let lift = Pose::translation(0.0, 0.0, 0.01 - lowest);
    let path: Vec<Pose> = path.iter().map(|t| lift * t).collect();
    let mut g = c.benchmark_group("rigid");
    g.sample_size(10);
    g.bench_function("plunger pushes the puck 20 cm, then settles (1,080 steps)", |b| {
        b.iter(|| {
            let mut w =
                RigidWorld::new(&puck.mesh, &t_world_puck, &Material::default(), &plunger.mesh, &(lift * start))
                    .expect("the world");
            w.follow(&path, 12);
            w.settle(120);
            w.object_pose()
        })
    });
    g.bench_function("building the world (two convex decompositions)", |b| {
        b.iter(|| {
            RigidWorld::new(&puck.mesh, &t_world_puck, &Material::default(), &plunger.mesh, &(lift * start))
                .expect("the world")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
