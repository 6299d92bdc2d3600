//! Diagnoses the Star 2 alignments of the scenarios: for each task and substitute pair, where the three-step
//! alignment puts the substitute's features in the source's frame (next to the source's own), the step chosen,
//! and step 1's scores of all 24 box orientations.
//! `cargo run --release -p tristar-sim --example star2_probe -- [TASK] [PAIR]`.

use nalgebra::Point3;
use tristar_percept::KdTree;
use tristar_percept::bbox::proper_axis_orderings;
use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, TaskRun, TaskSetup};
use tristar_sim::world::SceneObject;
use tristar_skill::alignment::fast_obb;

fn features(o: &SceneObject) -> Vec<(String, Point3<f64>)> {
    o.spec.features.iter().map(|f| (f.name.clone(), f.point)).collect()
}

fn mean_nn(from: &[Point3<f64>], to: &KdTree) -> f64 {
    from.iter().map(|p| to.nearest(p).distance_squared.max(0.0).sqrt()).sum::<f64>() / from.len() as f64
}

fn stride(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    if points.len() <= n {
        return points.to_vec();
    }
    (0..n).map(|i| points[i * points.len() / n]).collect()
}

fn orientation_scores(src: &[Point3<f64>], sub: &[Point3<f64>]) {
    let (a, b) = (fast_obb(src).expect("box"), fast_obb(sub).expect("box"));
    println!("    src box half {:.4?}, sub box half {:.4?}", a.half_extents.as_slice(), b.half_extents.as_slice());
    let mut rows = Vec::new();
    for (i, r) in proper_axis_orderings().into_iter().enumerate() {
        let t_sub_box = b.t_world_box
            * nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::identity(),
                nalgebra::UnitQuaternion::from_rotation_matrix(&r),
            );
        let h = (r.matrix().transpose() * b.half_extents).abs();
        let scale = a.half_extents.zip_map(&h, |x, y| if y > 1e-12 { x / y } else { 1.0 });
        let map =
            |p: &Point3<f64>| a.t_world_box * Point3::from((t_sub_box.inverse() * p).coords.component_mul(&scale));
        let score = |n: usize| {
            let s = stride(src, n);
            let m: Vec<Point3<f64>> = stride(sub, n).iter().map(map).collect();
            let (ts, tm) = (KdTree::new(&s).unwrap(), KdTree::new(&m).unwrap());
            0.5 * (mean_nn(&m, &ts) + mean_nn(&s, &tm))
        };
        rows.push((score(100), score(500), score(3000), i));
    }
    rows.sort_by(|x, y| x.2.total_cmp(&y.2));
    for (s100, s500, s3000, i) in rows.iter().take(6) {
        println!(
            "    orientation {i:2}: 100 pts {:.3} mm, 500 pts {:.3} mm, all {:.3} mm",
            s100 * 1e3,
            s500 * 1e3,
            s3000 * 1e3
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let tasks: Vec<Task> = match args.first() {
        Some(n) => Task::ALL.into_iter().filter(|t| t.name() == n).collect(),
        None => vec![Task::Knocking, Task::Stirring, Task::Pushing, Task::Scooping, Task::Cutting],
    };
    let pairs: Vec<u8> = args.get(1).map(|p| vec![p.parse().expect("pair")]).unwrap_or(vec![1, 2, 3]);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios");
    let scenarios = Scenario::all_in(&dir).expect("scenarios");
    for task in tasks {
        let setup = TaskSetup::learn(task).expect("learns");
        for &pair in &pairs {
            let Some(sc) = scenarios.iter().find(|s| s.name == format!("star2_pair{pair}")) else { continue };
            let run = TaskRun::prepare(sc, &setup).expect("prepares");
            let sub = run.substitution.as_ref().expect("substitutes");
            println!("== {task} pair {pair}: {} / {}", run.tool.spec.name, run.manipulandum.spec.name);
            for (label, plan, src_obj, sub_obj) in [
                ("tool", Some(&sub.plan.tool), &setup.tool, &run.tool),
                ("manipulandum", sub.plan.manipulandum.as_ref(), &setup.manipulandum, &run.manipulandum),
            ] {
                let Some(plan) = plan else {
                    println!("  {label}: identity (Infinite-Goal)");
                    continue;
                };
                let r = plan.t_src_sub.rotation.scaled_axis();
                println!(
                    "  {label}: chosen {:?}, t_src_sub t {:.4?} r {:.3?}; global sim {:.2} mm ({} pts), local {}",
                    plan.chosen,
                    plan.t_src_sub.translation.vector.as_slice(),
                    r.as_slice(),
                    plan.global.similarity * 1e3,
                    plan.global.contact.len(),
                    match &plan.local {
                        Ok(l) => format!("sim {:.2} mm ({} pts)", l.similarity * 1e3, l.contact.len()),
                        Err(e) => e.clone(),
                    }
                );
                for (name, p) in features(src_obj) {
                    println!("    src {name:>14}: {:.4?}", p.coords.as_slice());
                }
                for (name, p) in features(sub_obj) {
                    println!(
                        "    sub {name:>14}: {:.4?} (in the source frame)",
                        (plan.t_src_sub * p).coords.as_slice()
                    );
                }
            }
            let g = setup.skill.geometry.as_ref().expect("geometry");
            println!("  tool orientations:");
            orientation_scores(&g.tool_points, &sub.tool_points);
        }
    }
}
