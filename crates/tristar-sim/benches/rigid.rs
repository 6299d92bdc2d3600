//! Speed of the rigid-body judge (criterion; no timing is asserted): one pushing and one scooping trial scored by
//! `evaluate`, each the teacher's first demonstration of its task replayed as the executed path (the keyframes
//! joined by screw motions, 1 mm apart), so the world, the motion at the records' nominal speeds and the hold of a
//! second are a trial's. The convex decompositions are made on the first iteration and cached after it, as in a
//! scenario run; building a world from cached shapes is timed apart.

use criterion::{Criterion, criterion_group, criterion_main};
use tristar_geom::Pose;
use tristar_geom::interpolation::{InterpolationStep, interpolate};
use tristar_sim::Task;
use tristar_sim::evaluate::{Target, Trial, evaluate};
use tristar_sim::rigid::{Material, RigidWorld};
use tristar_skill::Demonstration;

/// The keyframes joined by screw motions, poses at most 1 mm and 1° apart.
fn dense(keyframes: &[Pose]) -> Vec<Pose> {
    let mut out = vec![keyframes[0]];
    for w in keyframes.windows(2) {
        let segment = interpolate(&w[0], &w[1], &InterpolationStep::default()).expect("a finite step");
        out.extend_from_slice(&segment[1..]);
    }
    out
}

fn demo(shipped: &tristar_sim::Shipped, task: Task) -> Demonstration {
    let path = shipped.demos_dir().join(task.name()).join("demo_00.ron");
    Demonstration::from_ron(&std::fs::read_to_string(path).expect("the demonstration")).expect("it parses")
}

fn bench(c: &mut Criterion) {
    let shipped = tristar_sim::Shipped::source_tree().expect("the source tree's models folder");
    let mut g = c.benchmark_group("rigid");
    g.sample_size(10);
    for (task, tool, man) in [(Task::Pushing, "plunger", "puck"), (Task::Scooping, "scooper", "duck")] {
        let d = demo(&shipped, task);
        let (tool, manipulandum) = (shipped.object(tool).expect("tool"), shipped.object(man).expect("object"));
        let executed = dense(&d.keyframes);
        let target = match task {
            Task::Pushing => Target::Push { t_world_man_goal: d.t_world_man_goal },
            _ => Target::Scoop,
        };
        let trial = Trial {
            task,
            tool: &tool,
            manipulandum: &manipulandum,
            t_world_man_start: d.t_world_man_start,
            executed: &executed,
            target: &target,
        };
        let name = format!("{} trial: the first demonstration replayed ({} poses)", task.name(), executed.len());
        g.bench_function(name, |b| b.iter(|| evaluate(&trial).expect("scored")));
    }
    let puck = shipped.object("puck").expect("the shipped puck");
    let plunger = shipped.object("plunger").expect("the shipped plunger");
    g.bench_function("building a world from cached decompositions", |b| {
        b.iter(|| {
            let mut w = RigidWorld::new(0.5, &plunger.mesh, &Pose::translation(0.0, 0.0, 0.3), 0.5).expect("world");
            w.add_object(&puck.mesh, &Pose::translation(0.0, 0.0, 0.0125), &Material::default()).expect("object");
            w
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
