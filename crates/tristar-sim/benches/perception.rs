//! Speed of the simulated sensors and of sensor-based pose estimation (criterion; no timing is asserted).

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use tristar_sim::perception::{PerceptionConfig, PerceptionMode, estimate_pose_with};
use tristar_sim::sensor::{DepthNoise, Scene, SensorRig, resting_pose};

fn scene(name: &str) -> Scene {
    let obj = Arc::new(shipped().object(name).expect("shipped object"));
    let mut scene = Scene::with_table();
    let t = resting_pose(&obj.mesh, 0.02, -0.03, 0.7);
    scene.add(obj, t);
    scene
}

fn bench(c: &mut Criterion) {
    let rig = SensorRig::default();
    let duck = scene("duck");
    c.bench_function("capture one default frame (213 x 192, duck on the table)", |b| {
        b.iter(|| rig.cameras[0].capture(&duck, &DepthNoise::gaussian(0.002), 1).expect("capture"))
    });
    let config = PerceptionConfig::default();
    let mut g = c.benchmark_group("estimate_pose, two sensors, 2 mm noise");
    g.sample_size(10);
    for name in ["duck", "gavel_target", "large_bowl"] {
        let s = scene(name);
        g.bench_function(name, |b| {
            b.iter(|| estimate_pose_with(&s, 0, PerceptionMode::sensors(0.002), &config, 3).expect("estimate"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
