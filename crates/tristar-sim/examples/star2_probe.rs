//! Diagnoses the Star 2 alignments of the scenarios: for each task and substitute pair, where the three-step
//! alignment puts the substitute's features in the source's frame (next to the source's own), the step chosen,
//! and step 1's scores of all 24 box orientations.
//! `cargo run --release -p tristar-sim --example star2_probe -- [TASK] [PAIR]`.

use nalgebra::Point3;
use tristar_percept::KdTree;
use tristar_percept::bbox::min_volume_obb_of_subset;
use tristar_percept::bbox::proper_axis_orderings;
use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, TaskRun, TaskSetup};
use tristar_sim::world::SceneObject;
use tristar_skill::alignment::BOX_POINTS;

fn features(o: &SceneObject) -> Vec<(String, Point3<f64>)> {
    o.spec.features.iter().map(|f| (f.name.clone(), f.point)).collect()
}

fn mean_nn(from: &[Point3<f64>], to: &KdTree) -> f64 {
    from.iter().map(|p| to.nearest(p).distance_squared.max(0.0).sqrt()).sum::<f64>() / from.len() as f64
}

fn stride_v(v: &[nalgebra::Vector3<f64>], n: usize) -> Vec<nalgebra::Vector3<f64>> {
    if v.len() <= n {
        return v.to_vec();
    }
    (0..n).map(|i| v[i * v.len() / n]).collect()
}

fn stride(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    if points.len() <= n {
        return points.to_vec();
    }
    (0..n).map(|i| points[i * points.len() / n]).collect()
}

/// The contact area an orientation gives (substitute points within 3 mm of a source contact point, the
/// alignment's rule without its widening), its size and its symmetric mean distance to the source's (mm).
fn contact_of(src_contact: &[Point3<f64>], mapped: &[Point3<f64>], own: &[Point3<f64>]) -> (usize, f64, Point3<f64>) {
    let tree = KdTree::new(src_contact).unwrap();
    let idx: Vec<usize> = (0..mapped.len()).filter(|&i| tree.nearest_within(&mapped[i], 0.003).is_some()).collect();
    let area: Vec<Point3<f64>> = idx.iter().map(|&i| mapped[i]).collect();
    if area.len() < 2 {
        return (area.len(), f64::INFINITY, Point3::origin());
    }
    let ta = KdTree::new(&area).unwrap();
    // the area's centroid in the substitute's own frame
    let c = Point3::from(idx.iter().map(|&i| own[i].coords).sum::<nalgebra::Vector3<f64>>() / idx.len() as f64);
    (area.len(), 0.5 * (mean_nn(src_contact, &ta) + mean_nn(&area, &tree)) * 1e3, c)
}

/// Share of nearest-neighbour pairs (both ways) whose outward normals point more than 90° apart.
fn normal_disagreement(
    a: &[Point3<f64>],
    na: &[nalgebra::Vector3<f64>],
    b: &[Point3<f64>],
    nb: &[nalgebra::Vector3<f64>],
) -> f64 {
    let (ta, tb) = (KdTree::new(a).unwrap(), KdTree::new(b).unwrap());
    let mut bad = 0;
    for (p, n) in a.iter().zip(na) {
        if n.dot(&nb[tb.nearest(p).index]) < 0.0 {
            bad += 1;
        }
    }
    for (p, n) in b.iter().zip(nb) {
        if n.dot(&na[ta.nearest(p).index]) < 0.0 {
            bad += 1;
        }
    }
    bad as f64 / (a.len() + b.len()) as f64
}

fn orientation_scores(
    src: &[Point3<f64>],
    sub: &[Point3<f64>],
    src_contact: &[Point3<f64>],
    face: Option<Point3<f64>>,
    normals: (&[nalgebra::Vector3<f64>], &[nalgebra::Vector3<f64>]),
) {
    let box_of = |p: &[Point3<f64>]| min_volume_obb_of_subset(p, BOX_POINTS).expect("box");
    let (a, b) = (box_of(src), box_of(sub));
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
        let mapped: Vec<Point3<f64>> = sub.iter().map(map).collect();
        let (n, sim, c) = contact_of(src_contact, &mapped, sub);
        let f = face.map_or(f64::NAN, |f| (f - c).norm() * 1e3);
        // normals under the scaled mapping: R_src S^-1 R_sub n
        let r_sub = t_sub_box.inverse().rotation;
        let mapped_n: Vec<nalgebra::Vector3<f64>> =
            normals.1.iter().map(|n| a.t_world_box.rotation * (r_sub * n).component_div(&scale).normalize()).collect();
        let nd = normal_disagreement(src, normals.0, &mapped, &mapped_n);
        rows.push((score(100), score(500), score(3000), i, n, sim, f, nd));
    }
    rows.sort_by(|x, y| x.2.total_cmp(&y.2));
    for (s100, s500, s3000, i, n, sim, f, nd) in rows.iter().take(8) {
        println!(
            "    orientation {i:2}: 100 pts {:.3} mm, 500 pts {:.3} mm, all {:.3} mm; contact {n} pts, sim {sim:.2} mm, strike face {f:.1} mm off its centroid; normals disagree {:.1} %",
            s100 * 1e3,
            s500 * 1e3,
            s3000 * 1e3,
            nd * 100.0
        );
    }
}

/// Replays a pushing trial record: the object's pose at each component's start and where the tool first touched.
fn replay(path: &str) {
    use tristar_sim::evaluate::pushing::MAX_STEP;
    use tristar_sim::physics::{Body, PushedObject};
    let rec: tristar_sim::scenario::TrialRecord =
        serde_json::from_str(&std::fs::read_to_string(path).expect("record")).expect("json");
    let tool = tristar_sim::world::shipped_object(&rec.objects[0].id).expect("tool");
    let man = tristar_sim::world::shipped_object(&rec.objects[1].id).expect("man");
    let start = rec.objects[1].t_world_start.as_ref().expect("start").to_pose();
    let goal = rec.objects[1].t_world_goal.as_ref().map(|g| g.to_pose()).unwrap_or(start);
    let body = Body::new(&tool.mesh, 0.002, 21).expect("body");
    let mut object = PushedObject::new(&man.mesh, start, 0.002).expect("object");
    let d = goal.translation.vector - start.translation.vector;
    println!(
        "start {:.4?} goal {:.4?} push {:.4} m",
        start.translation.vector.as_slice(),
        goal.translation.vector.as_slice(),
        d.norm()
    );
    let tip = tool.spec.feature("tip").map(|f| f.point).unwrap_or_else(Point3::origin);
    let mut prev = String::new();
    let mut touched = false;
    let poses: Vec<_> = rec.tool_trajectory.iter().map(|t| t.pose.to_pose()).collect();
    for (i, (w, p)) in rec.joint_trajectory.iter().zip(&poses).enumerate().skip(1) {
        let steps = if i > 1 {
            ((poses[i - 1].translation.vector - p.translation.vector).norm() / MAX_STEP).ceil().max(1.0) as usize
        } else {
            1
        };
        for k in 1..=steps {
            let q = if i > 1 { poses[i - 1].lerp_slerp(p, k as f64 / steps as f64) } else { *p };
            let r = object.step(&body, &q);
            if r.moved > 0.0 && !touched {
                touched = true;
                let o = object.pose().translation.vector;
                let t = q * tip;
                println!(
                    "  first touch at waypoint {i} ({}): tool tip {:.4?}, object centre {:.4?}",
                    w.component,
                    t.coords.as_slice(),
                    o.as_slice()
                );
            }
        }
        if w.component != prev {
            let o = object.pose();
            println!(
                "  {i:4} {:>12}: object at {:.4?}, yaw {:.2}°, tool tip {:.4?}",
                w.component,
                o.translation.vector.as_slice(),
                o.rotation.euler_angles().2.to_degrees(),
                (p * tip).coords.as_slice()
            );
            prev = w.component.clone();
        }
    }
    let o = object.pose().translation.vector;
    println!(
        "  end: object at {:.4?}, error {:.2} cm",
        o.as_slice(),
        ((o - goal.translation.vector).xy()).norm() * 100.0
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("replay") {
        return replay(&args[1]);
    }
    let tasks: Vec<Task> = match args.first() {
        Some(n) => Task::ALL.into_iter().filter(|t| t.name() == n).collect(),
        None => vec![Task::Knocking, Task::Stirring, Task::Pushing, Task::Scooping, Task::Cutting],
    };
    let pairs: Vec<u8> = args.get(1).map(|p| vec![p.parse().expect("pair")]).unwrap_or(vec![1, 2, 3]);
    // `noseg` as third argument: the tools taken as one segment each (the action part is the whole tool).
    let segmented = args.get(2).map(String::as_str) != Some("noseg");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios");
    let scenarios = Scenario::all_in(&dir).expect("scenarios");
    for task in tasks {
        let setup = TaskSetup::learn(task).expect("learns");
        for &pair in &pairs {
            let Some(sc) = scenarios.iter().find(|s| s.name == format!("star2_pair{pair}")) else { continue };
            let run = TaskRun::prepare_with(sc, &setup, segmented).expect("prepares");
            let sub = run.substitution.as_ref().expect("substitutes");
            println!("== {task} pair {pair}: {} / {}", run.tool.spec.name, run.manipulandum.spec.name);
            let sizes = |labels: &Option<Vec<usize>>| match labels {
                None => "not segmented".to_string(),
                Some(l) => {
                    let n = l.iter().max().map_or(0, |m| m + 1);
                    let counts: Vec<usize> = (0..n).map(|s| l.iter().filter(|&&x| x == s).count()).collect();
                    format!("{n} segments, points per segment {counts:?}")
                }
            };
            let per_segment = |labels: &Option<Vec<usize>>, contact: &[usize]| match labels {
                None => String::new(),
                Some(l) => {
                    let n = l.iter().max().map_or(0, |m| m + 1);
                    let c: Vec<usize> = (0..n).map(|s| contact.iter().filter(|&&i| l[i] == s).count()).collect();
                    format!("; contact points per segment {c:?}")
                }
            };
            let src_areas = setup.skill.contact_areas.as_ref().expect("areas");
            println!(
                "  source tool: {}{}",
                sizes(&sub.source_tool_segments),
                per_segment(&sub.source_tool_segments, &src_areas.tool)
            );
            println!(
                "  substitute tool (global step's contact): {}",
                per_segment(&sub.tool_segments, &sub.plan.tool.global.contact)
            );
            println!("  substitute tool: {}", sizes(&sub.tool_segments));
            println!(
                "  action parts: source {} pts, substitute {} pts",
                sub.plan.tool.source_action_part.len(),
                sub.plan.tool.substitute_action_part.len()
            );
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
                // Step 1's near ties, refined (ThreeStepAlignment::near_tie): scores and where each puts the
                // substitute's features (scaled mapping).
                for t in &plan.near_ties {
                    let f: Vec<String> = sub_obj
                        .spec
                        .features
                        .iter()
                        .map(|f| {
                            let d = f.direction.map_or(String::new(), |d| {
                                format!(" dir {:.2?}", (t.refined.rotation() * d).as_slice())
                            });
                            format!("{} {:.4?}{d}", f.name, t.refined.apply(&f.point).coords.as_slice())
                        })
                        .collect();
                    println!(
                        "    near tie {:2}: {:.2} mm, refined {:.2} mm (turned {:.1}°){}{}{}{}",
                        t.orientation,
                        t.score * 1e3,
                        t.refined_score * 1e3,
                        t.turn.to_degrees(),
                        if t.admissible { "" } else { ", not admissible" },
                        t.contact_similarity.map_or(String::new(), |s| format!(", contact sim {:.2} mm", s * 1e3)),
                        if t.chosen { ", chosen" } else { "" },
                        format!(
                            "{}{}{}",
                            t.box_executed_fit.map_or(String::new(), |x| format!(", box fit {:.2} mm", x * 1e3)),
                            t.executed_fit.map_or(String::new(), |x| format!(", refined fit {:.2} mm", x * 1e3)),
                            if t.box_chosen { ", box chosen" } else { "" }
                        ) + "; "
                            + &f.join(", ")
                    );
                }
                for f in &sub_obj.spec.features {
                    println!(
                        "    sub {:>14}: {:.4?} (in the source frame){}",
                        f.name,
                        (plan.t_src_sub * f.point).coords.as_slice(),
                        f.direction.map_or(String::new(), |d| format!(
                            ", direction {:.2?}",
                            (plan.t_src_sub.rotation * d).as_slice()
                        ))
                    );
                }
            }
            let g = setup.skill.geometry.as_ref().expect("geometry");
            let a = setup.skill.contact_areas.as_ref().expect("areas");
            let stats = |pts: Vec<Point3<f64>>| {
                let n = pts.len() as f64;
                let c = pts.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / n;
                let lo = pts.iter().fold(nalgebra::Vector3::repeat(f64::INFINITY), |l, p| l.inf(&p.coords));
                let hi = pts.iter().fold(nalgebra::Vector3::repeat(f64::NEG_INFINITY), |l, p| l.sup(&p.coords));
                format!(
                    "{} pts, centroid {:.4?}, from {:.4?} to {:.4?}",
                    pts.len(),
                    c.as_slice(),
                    lo.as_slice(),
                    hi.as_slice()
                )
            };
            println!("  src tool contact: {}", stats(a.tool.iter().map(|&i| g.tool_points[i]).collect()));
            let t = &sub.plan.tool;
            println!(
                "  sub tool contact (own frame): {}",
                stats(t.contact.iter().map(|&i| sub.tool_points[i]).collect())
            );
            println!(
                "  sub tool contact (src frame): {}",
                stats(t.contact.iter().map(|&i| t.t_src_sub * sub.tool_points[i]).collect())
            );
            println!("  tool orientations:");
            let src_contact: Vec<Point3<f64>> = a.tool.iter().map(|&i| g.tool_points[i]).collect();
            let face = run.tool.spec.feature("strike_face").or(run.tool.spec.feature("tip")).map(|f| f.point);
            let nrm = |o: &SceneObject, seed| {
                tristar_percept::sampling::sample_uniform(&o.mesh, 3000, seed).unwrap().normals().unwrap().to_vec()
            };
            let (n_src, n_sub) = (nrm(&setup.tool, 11), nrm(&run.tool, 21));
            orientation_scores(&g.tool_points, &sub.tool_points, &src_contact, face, (&n_src, &n_sub));
            // The near ties by surface normals too: the symmetric mean distance to the nearest point whose outward
            // normal agrees (within 90°), the mapped normals as R_src S⁻¹ R_sub n.
            let k = 500;
            let (sa, sna) = (stride(&g.tool_points, k), stride_v(&n_src, k));
            let (sb, snb) = (stride(&sub.tool_points, k), stride_v(&n_sub, k));
            for t in &sub.plan.tool.near_ties {
                let m = &t.refined;
                let mb: Vec<Point3<f64>> = sb.iter().map(|p| m.apply(p)).collect();
                let r_fs = m.t_frame_sub.rotation;
                let mnb: Vec<nalgebra::Vector3<f64>> = snb
                    .iter()
                    .map(|n| (m.t_src_frame.rotation * (r_fs * n).component_div(&m.scale)).normalize())
                    .collect();
                let one = |a: &[Point3<f64>],
                           na: &[nalgebra::Vector3<f64>],
                           b: &[Point3<f64>],
                           nb: &[nalgebra::Vector3<f64>]| {
                    let mut sum = 0.0;
                    let mut bad = 0usize;
                    for (p, n) in a.iter().zip(na) {
                        let (mut best, mut best_any, mut any_i) = (f64::INFINITY, f64::INFINITY, 0);
                        for (j, (q, nq)) in b.iter().zip(nb).enumerate() {
                            let d = (p - q).norm();
                            if d < best_any {
                                best_any = d;
                                any_i = j;
                            }
                            if n.dot(nq) > 0.0 && d < best {
                                best = d;
                            }
                        }
                        sum += best;
                        if n.dot(&nb[any_i]) < 0.0 {
                            bad += 1;
                        }
                    }
                    (sum / a.len() as f64, bad)
                };
                let (d1, b1) = one(&sa, &sna, &mb, &mnb);
                let (d2, b2) = one(&mb, &mnb, &sa, &sna);
                let mapped_all: Vec<Point3<f64>> = sub.tool_points.iter().map(|p| m.apply(p)).collect();
                let (n_c, sim_c, _) = contact_of(&src_contact, &mapped_all, &sub.tool_points);
                println!(
                    "    near tie {:2} by normals: oriented chamfer {:.2} mm (plain refined {:.2}), nearest pairs disagreeing {:.1} %; contact {n_c} pts, sim {sim_c:.2} mm{}",
                    t.orientation,
                    0.5 * (d1 + d2) * 1e3,
                    t.refined_score * 1e3,
                    100.0 * (b1 + b2) as f64 / (sa.len() + mb.len()) as f64,
                    if t.chosen { ", chosen" } else { "" }
                );
            }
        }
    }
}
