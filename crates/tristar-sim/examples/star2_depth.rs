//! How deep the substitute tools of Star 2 reach, against the table and against the source tool they stand for:
//! for one task and pair, trial 0 at perfect perception, the lowest point of the substitute tool's mesh along each
//! candidate trajectory (per component) above the table, next to the source tool's at the source pose it stands for
//! (`t_world_subtool · t_srctool_subtool⁻¹`) above the bottom of the source manipulandum it stands for.
//! `cargo run --release -p tristar-sim --example star2_depth -- TASK PAIR`; `-- orient TASK PAIR` lists step 1's 24
//! box orientations of the substitute tool (score, score after a rigid ICP refinement, where the axes go, scale,
//! anchor distance), the numbers behind decisions.md's "Tried and not kept".

use tristar_geom::Pose;
use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, ScenarioParams, Substitutes, TaskRun, TaskSetup, trials};
use tristar_sim::world::SceneObject;
use tristar_skill::{ApplyParams, Component};

fn lowest(o: &SceneObject, t: &Pose) -> f64 {
    o.mesh.vertices().iter().map(|p| (t * p).z).fold(f64::INFINITY, f64::min)
}

const USAGE: &str = "usage: star2_depth [orient] TASK PAIR   (TASK: knocking, stirring, ...; PAIR: 1, 2 or 3)";

/// The Star 2 scenario of `pair` and the learned source skill of `task`.
fn load(task: &str, pair: &str) -> Result<(Scenario, TaskSetup), String> {
    let task = Task::ALL.into_iter().find(|t| t.name() == task).ok_or_else(|| format!("no task {task:?}"))?;
    let pair: u8 = pair.parse().map_err(|e| format!("pair {pair:?}: {e}"))?;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios");
    let scenarios = Scenario::all_in(&dir).map_err(|e| e.to_string())?;
    let sc = scenarios
        .into_iter()
        .find(|s| s.name == format!("star2_pair{pair}"))
        .ok_or_else(|| format!("no scenario star2_pair{pair}"))?;
    let setup = TaskSetup::learn(task).map_err(|e| e.to_string())?;
    Ok((sc, setup))
}

/// Exits with the usage line and `message`.
fn refuse(message: &str) -> ! {
    eprintln!("star2_depth: {message}\n{USAGE}");
    std::process::exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (orient, rest) = match args.first().map(String::as_str) {
        Some("orient") => (true, &args[1..]),
        _ => (false, &args[..]),
    };
    let [task, pair] = rest else { refuse("expected TASK PAIR") };
    let (sc, setup) = load(task, pair).unwrap_or_else(|e| refuse(&e));
    let run = TaskRun::prepare(&sc, &setup).unwrap_or_else(|e| refuse(&e.to_string()));
    let Some(sub) = run.substitution.as_ref() else { refuse(&format!("{} substitutes nothing for {task}", sc.name)) };
    if orient {
        return orientations(&setup, &run, sub);
    }
    let s = &sub.plan.substitution;
    let params = ScenarioParams::of(&sc, &sc.perception[0]);
    let trial = &trials(&run, &params)[0];
    let table = lowest(&run.manipulandum, &trial.t_world_man_start);
    let src_man = trial.t_world_man_start * s.t_srcman_subman.inverse();
    let src_table = lowest(&setup.manipulandum, &src_man);
    println!(
        "table z {table:.4}; the source manipulandum it stands for has its bottom {:+.1} mm from it",
        (src_table - table) * 1e3
    );
    println!("support: {:?}", sub.plan.support);
    let tilt = |t: &Pose| (t.rotation * nalgebra::Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees();
    println!(
        "tool mapping {:.4?} turned {:.1} deg; manipulandum mapping {:.4?}, tilt {:.1} deg",
        s.t_srctool_subtool.translation.vector.as_slice(),
        s.t_srctool_subtool.rotation.angle().to_degrees(),
        s.t_srcman_subman.translation.vector.as_slice(),
        tilt(&s.t_srcman_subman)
    );
    let apply = ApplyParams { range_step: params.range_step, ..ApplyParams::default() };
    let candidates = setup.skill.substitute(s, &trial.config, &apply).expect("candidates");
    println!("{} candidates", candidates.len());
    for (k, c) in candidates.iter().enumerate().step_by(8) {
        let mut rows: Vec<(Component, f64, f64, usize)> = Vec::new();
        for (i, w) in c.trajectory.waypoints().iter().enumerate() {
            let d_sub = lowest(&run.tool, &w.t_world_tool) - table;
            let d_src = lowest(&setup.tool, &(w.t_world_tool * s.t_srctool_subtool.inverse())) - src_table;
            match rows.last_mut() {
                Some(r) if r.0 == w.component => {
                    if d_sub < r.1 {
                        *r = (r.0, d_sub, d_src, i);
                    }
                }
                _ => rows.push((w.component, d_sub, d_src, i)),
            }
        }
        let cells: Vec<String> = rows
            .iter()
            .map(|(c, a, b, i)| format!("{c:?} @{i}: sub {:+.1} / src {:+.1} mm", a * 1e3, b * 1e3))
            .collect();
        println!("  candidate {k:2}: {}", cells.join("; "));
    }
}

/// `orient TASK PAIR`: step 1's 24 orientations of the substitute tool: where each turns the substitute's x and z
/// axes, its scale, score, and whether its anchor passes.
fn orientations(setup: &TaskSetup, run: &TaskRun, sub: &Substitutes) {
    use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
    use tristar_percept::KdTree;
    use tristar_percept::bbox::min_volume_obb_of_subset;
    use tristar_percept::bbox::proper_axis_orderings;
    use tristar_skill::alignment::BOX_POINTS;
    let g = setup.skill.geometry.as_ref().expect("geometry");
    let src = &g.tool_points;
    let subp = &sub.tool_points;
    let box_of = |p: &[Point3<f64>]| min_volume_obb_of_subset(p, BOX_POINTS).expect("box");
    let (a, b) = (box_of(src), box_of(subp));
    let handle = |o: &SceneObject| o.spec.feature("handle").map(|f| f.point);
    let (ha, hb) = (handle(&setup.tool), handle(&run.tool));
    let stride = |p: &[Point3<f64>], n: usize| -> Vec<Point3<f64>> { (0..n).map(|i| p[i * p.len() / n]).collect() };
    let mean_nn = |from: &[Point3<f64>], to: &KdTree| {
        from.iter().map(|p| to.nearest(p).distance_squared.max(0.0).sqrt()).sum::<f64>() / from.len() as f64
    };
    for (i, r) in proper_axis_orderings().into_iter().enumerate() {
        let t_sub_box =
            b.t_world_box * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_rotation_matrix(&r));
        let h = (r.matrix().transpose() * b.half_extents).abs();
        let scale = a.half_extents.zip_map(&h, |x, y| if y > 1e-12 { x / y } else { 1.0 });
        let map =
            |p: &Point3<f64>| a.t_world_box * Point3::from((t_sub_box.inverse() * p).coords.component_mul(&scale));
        let rot = a.t_world_box.rotation * t_sub_box.inverse().rotation;
        let s = stride(src, 500);
        let m: Vec<Point3<f64>> = stride(subp, 500).iter().map(map).collect();
        let (ts, tm) = (KdTree::new(&s).unwrap(), KdTree::new(&m).unwrap());
        let score = 0.5 * (mean_nn(&m, &ts) + mean_nn(&s, &tm));
        let refined = {
            use tristar_percept::PointCloud;
            use tristar_percept::registration::{IcpParams, icp_point_to_point};
            let (sc, tc) = (PointCloud::new(m.clone()).unwrap(), PointCloud::new(s.clone()).unwrap());
            let p = IcpParams { max_correspondence_distance: 0.02, max_iterations: 30, ..Default::default() };
            let reg = icp_point_to_point(&sc, &tc, None, &Isometry3::identity(), &p).unwrap();
            let m2: Vec<Point3<f64>> = m.iter().map(|q| reg.t_target_source * q).collect();
            let tm2 = KdTree::new(&m2).unwrap();
            (0.5 * (mean_nn(&m2, &ts) + mean_nn(&s, &tm2)), reg.t_target_source.rotation.angle().to_degrees())
        };
        let anchor = match (ha, hb) {
            (Some(x), Some(y)) => (map(&y) - x).norm() / (2.0 * a.half_extents.norm()),
            _ => f64::NAN,
        };
        println!(
            "  {i:2}: score {:.2} mm, refined {:.2} mm (turned {:.1} deg), x -> {:+.2?}, z -> {:+.2?}, scale {:.2?}, anchor {:.2} diag",
            score * 1e3,
            refined.0 * 1e3,
            refined.1,
            (rot * Vector3::x()).as_slice(),
            (rot * Vector3::z()).as_slice(),
            scale.as_slice(),
            anchor
        );
    }
}
