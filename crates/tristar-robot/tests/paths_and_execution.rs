//! Cartesian paths, collision checks and the paper's execution rules.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_geom::{Component, ToolTrajectory};
use tristar_robot::*;

fn ur5e() -> Chain {
    Chain::from_urdf_file(shipped_models_dir().join("ur5e.urdf"), "base_link", "tool0").unwrap()
}

fn down_at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn line(a: &Pose, b: &Pose) -> Vec<Pose> {
    let mut v = vec![*a];
    v.extend(interpolate(a, b, 1e-3, 1f64.to_radians()));
    v
}

const HOME: [f64; 6] = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];

#[test]
fn interpolation_respects_the_step() {
    let a = down_at(0.4, 0.0, 0.3);
    let b = Pose::from_parts(Translation3::new(0.45, 0.02, 0.2), UnitQuaternion::from_euler_angles(3.0, 0.2, 0.5));
    let p = interpolate(&a, &b, 1e-3, 1f64.to_radians());
    assert_eq!(p.last().unwrap(), &b);
    let mut prev = a;
    for q in &p {
        assert!((q.translation.vector - prev.translation.vector).norm() <= 1e-3 + 1e-12);
        assert!(q.rotation.angle_to(&prev.rotation) <= 1f64.to_radians() + 1e-9);
        prev = *q;
    }
}

#[test]
fn a_straight_line_stays_on_one_branch() {
    let chain = ur5e();
    let solver = IkSolver::new(chain.clone());
    let poses = line(&down_at(0.45, 0.1, 0.35), &down_at(0.45, -0.1, 0.15));
    let start = solver.solve(&poses[0], &HOME).unwrap();
    let path = plan_path(&solver, None, &poses, &start.q, &PathOptions::default());
    assert!(path.is_complete(), "{:?}", path.failure);
    assert_eq!(path.q.len(), poses.len());
    let mut prev = &start.q;
    for (q, pose) in path.q.iter().zip(&poses) {
        let t = chain.fk(q).unwrap();
        assert!((t.translation.vector - pose.translation.vector).norm() < 1e-6);
        assert!(t.rotation.angle_to(&pose.rotation) < 1e-6);
        // 1 mm steps far from singularities: small joint steps, the same branch throughout
        assert!(q.iter().zip(prev).all(|(a, b)| (a - b).abs() < 0.02), "jump {q:?} after {prev:?}");
        assert!(chain.within_limits(q, 0.0));
        prev = q;
    }
    assert!(path.joint_motion(&start.q) > 0.1);
}

#[test]
fn the_first_unreachable_waypoint_is_reported() {
    let chain = ur5e();
    let solver = IkSolver::with_options(chain, IkOptions { max_restarts: 2, ..IkOptions::default() });
    // outward along x until out of reach (about 0.9 m from the shoulder)
    let poses = line(&down_at(0.6, 0.1, 0.3), &down_at(1.1, 0.1, 0.3));
    let start = solver.solve(&poses[0], &HOME).unwrap();
    let path = plan_path(&solver, None, &poses, &start.q, &PathOptions::default());
    let f = path.failure.expect("the end is out of reach");
    assert_eq!(path.q.len(), f.index);
    assert!(matches!(f.reason, FailureReason::Unreachable { .. }), "{:?}", f.reason);
    let x = poses[f.index].translation.x;
    assert!(x > 0.8 && x < 1.0, "failed at x = {x}");
    // the waypoint before it was reachable, the failing one is not (on any branch)
    assert!(solver.solve(&poses[f.index - 1], &HOME).is_ok());
    assert!(solver.solve(&poses[f.index], &HOME).is_err());
}

#[test]
fn a_joint_jump_is_reported() {
    let chain = ur5e();
    let solver = IkSolver::new(chain);
    let a = down_at(0.45, 0.1, 0.3);
    // the same point with the tool turned 90 degrees about its axis, without interpolation
    let b = Pose::from_parts(a.translation, a.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.5));
    let start = solver.solve(&a, &HOME).unwrap();
    let path = plan_path(&solver, None, &[a, b], &start.q, &PathOptions::default());
    let f = path.failure.unwrap();
    assert_eq!(f.index, 1);
    match f.reason {
        FailureReason::JointStep { joint, step, max } => {
            assert_eq!(joint, 5, "wrist 3 turns");
            assert!((step - 1.5).abs() < 1e-6 && max == 0.25);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn collisions_with_the_table_and_between_links() {
    let chain = ur5e();
    let table = CollisionOptions { t_base_table: Some(Pose::identity()), ..CollisionOptions::default() };
    let model = CollisionModel::new(&chain, &table);
    assert!(model.pair_count() > 5);
    let up = [0.0, -std::f64::consts::FRAC_PI_2, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    assert_eq!(model.check(&chain, &[0.0; 6]).unwrap(), None);
    assert_eq!(model.check(&chain, &up).unwrap(), None);
    assert_eq!(model.check(&chain, &HOME).unwrap(), None);
    // folded elbow: the wrist comes back onto the upper arm / shoulder
    let folded = [0.0, -1.0, 3.1, 0.0, 0.0, 0.0];
    assert!(
        matches!(model.check(&chain, &folded).unwrap(), Some(Contact::Links { .. })),
        "{:?}",
        model.check(&chain, &folded)
    );
    // the arm lowered through the table top
    let down = [0.0, 0.6, 0.0, 0.0, 0.0, 0.0];
    match model.check(&chain, &down).unwrap() {
        Some(Contact::Table { depth, .. }) => assert!(depth > 0.0),
        other => panic!("{other:?}"),
    }
    // a path down into the table stops at the first pose whose wrist reaches it
    let solver = IkSolver::new(chain.clone());
    let poses = line(&down_at(0.45, 0.1, 0.15), &down_at(0.45, 0.1, -0.05));
    let start = solver.solve(&poses[0], &HOME).unwrap();
    let path = plan_path(&solver, Some(&model), &poses, &start.q, &PathOptions::default());
    let f = path.failure.unwrap();
    assert!(matches!(f.reason, FailureReason::Collision(Contact::Table { .. })), "{:?}", f.reason);
    // tool0 is the flange face: the wrist-3 capsule (0.04 m radius, reaching 0.035 m behind the flange) touches
    // the table top when tool0 is 0.035 m - 0.04 m ... i.e. before tool0 itself reaches z = 0
    let z = poses[f.index].translation.z;
    assert!(z > 0.0 && z < 0.1, "stopped at z = {z}");
    // segment distance: parallel, crossing and degenerate cases
    use nalgebra::Point3;
    let d = collision::segment_distance(
        &Point3::new(0.0, 0.0, 0.0),
        &Point3::new(1.0, 0.0, 0.0),
        &Point3::new(0.0, 1.0, 0.0),
        &Point3::new(1.0, 1.0, 0.0),
    );
    assert!((d - 1.0).abs() < 1e-12);
    let d = collision::segment_distance(
        &Point3::new(-1.0, 0.0, 0.0),
        &Point3::new(1.0, 0.0, 0.0),
        &Point3::new(0.0, -1.0, 0.5),
        &Point3::new(0.0, 1.0, 0.5),
    );
    assert!((d - 0.5).abs() < 1e-12);
    let d = collision::segment_distance(
        &Point3::new(0.0, 0.0, 0.0),
        &Point3::new(0.0, 0.0, 0.0),
        &Point3::new(3.0, 4.0, 0.0),
        &Point3::new(3.0, 4.0, 0.0),
    );
    assert!((d - 5.0).abs() < 1e-12);
}

/// A tool trajectory in the world: preparation from `prep_from` down to above `at`, contact straight down, a
/// functional stroke along +y, finishing straight up. Poses of the tool (z down).
fn stroke(prep_from: [f64; 3], at: [f64; 3], yaw: f64) -> ToolTrajectory {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let p = |x: f64, y: f64, z: f64| Pose::from_parts(Translation3::new(x, y, z), rot);
    let [x, y, z] = at;
    ToolTrajectory::from_components(
        &[p(prep_from[0], prep_from[1], prep_from[2]), p(x, y, z + 0.05)],
        &[p(x, y, z + 0.01), p(x, y, z)],
        &[p(x, y, z), p(x, y + 0.05, z), p(x, y + 0.1, z)],
        &[p(x, y + 0.1, z + 0.05), p(x, y + 0.1, z + 0.1)],
    )
    .unwrap()
}

fn ur5e_robot() -> Robot {
    let dir = shipped_models_dir();
    let placements = Placements::from_file(dir.join("placements.ron")).unwrap();
    let (chain, t_table_base) = placements.load_chain("ur5e", &dir).unwrap();
    let collision = CollisionModel::new(
        &chain,
        &CollisionOptions { t_base_table: Some(t_table_base.inverse()), ..CollisionOptions::default() },
    );
    Robot { name: "ur5e".into(), solver: IkSolver::new(chain), collision: Some(collision), t_world_base: t_table_base }
}

#[test]
fn the_viable_candidate_with_least_joint_motion_is_chosen() {
    let robot = ur5e_robot();
    let grasp = Pose::translation(0.0, 0.0, 0.12); // the tool 12 cm out of the flange
    let q_now = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];
    let candidates = vec![
        stroke([0.0, -0.1, 0.3], [2.0, 0.0, 0.05], 0.0), // functional out of reach
        stroke([0.0, -0.1, 0.3], [0.0, -0.05, 0.05], std::f64::consts::PI), // reachable, tool turned half a turn
        stroke([0.0, -0.1, 0.3], [0.0, -0.05, 0.05], 0.0), // reachable
    ];
    let plan = plan_execution(&robot, &candidates, &grasp, &q_now, &ExecutionOptions::default()).unwrap();
    assert_eq!(plan.reports.len(), 3);
    assert!(!plan.reports[0].viable);
    let (w, why) = plan.reports[0].failure.clone().unwrap();
    assert_eq!(w, candidates[0].range(Component::Functional).start);
    assert!(matches!(why, FailureReason::Unreachable { .. }), "{why:?}");
    // Each reachable candidate planned alone gives its least motion; the joint plan must pick the smaller, and
    // the branch and bound may leave the other unplanned (pruned), never wrongly viable or failed.
    let alone = |c: usize| {
        plan_execution(&robot, &candidates[c..=c], &grasp, &q_now, &ExecutionOptions::default()).unwrap().joint_motion
    };
    let (m1, m2) = (alone(1), alone(2));
    assert_eq!(plan.candidate, if m1 < m2 { 1 } else { 2 });
    assert!((plan.joint_motion - m1.min(m2)).abs() < 1e-12);
    let other = &plan.reports[if m1 < m2 { 2 } else { 1 }];
    assert!(other.pruned || (other.viable && other.joint_motion.unwrap() >= plan.joint_motion), "{other:?}");
    assert!(other.failure.is_none());
    assert!(!plan.reports[plan.candidate].pruned && plan.reports[plan.candidate].viable);
    assert!(plan.cuts.is_empty(), "{:?}", plan.cuts);
    // the measure: sum of absolute joint changes from the current configuration
    let mut prev = q_now.to_vec();
    let mut total = 0.0;
    for w in &plan.waypoints {
        total += w.q.iter().zip(&prev).map(|(a, b)| (a - b).abs()).sum::<f64>();
        prev = w.q.clone();
    }
    assert!((total - plan.joint_motion).abs() < 1e-9);
    // every original tool waypoint is executed, in order, and the tool lands where it should
    let idx: Vec<usize> = plan.waypoints.iter().filter_map(|w| w.waypoint).collect();
    assert_eq!(idx, (0..candidates[plan.candidate].len()).collect::<Vec<_>>());
    let chain = robot.solver.chain();
    for w in plan.waypoints.iter().filter(|w| w.waypoint.is_some()) {
        let t_world_tool = robot.t_world_base * chain.fk(&w.q).unwrap() * grasp;
        let want = candidates[plan.candidate].waypoints()[w.waypoint.unwrap()].t_world_tool;
        assert!((t_world_tool.translation.vector - want.translation.vector).norm() < 1e-6);
    }
    // interpolation keeps the steps at 1 mm
    for pair in plan.waypoints.windows(2) {
        let d = (pair[1].t_base_ee.translation.vector - pair[0].t_base_ee.translation.vector).norm();
        assert!(d <= 1e-3 + 1e-9);
    }
}

#[test]
fn unreachable_preparation_is_cut_and_reported() {
    let robot = ur5e_robot();
    let grasp = Pose::translation(0.0, 0.0, 0.12);
    let q_now = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];
    // the preparation starts 1.5 m away: out of reach; the rest is fine
    let c = stroke([1.2, 0.0, 0.3], [0.0, -0.05, 0.05], 0.0);
    let plan = plan_execution(&robot, std::slice::from_ref(&c), &grasp, &q_now, &ExecutionOptions::default()).unwrap();
    assert_eq!(plan.cuts.len(), 1, "{:?}", plan.cuts);
    let cut = &plan.cuts[0];
    assert_eq!(cut.component, Component::Preparation);
    assert_eq!((cut.waypoints_cut, cut.waypoints_total), (1, 2));
    assert_eq!(plan.waypoints_cut(), 1);
    assert_eq!(cut.first_failing_waypoint, 0);
    assert!(matches!(cut.reason, FailureReason::Unreachable { .. }), "{:?}", cut.reason);
    // execution starts inside the preparation (interpolated poses), the functional part runs in full
    assert_eq!(plan.waypoints[0].component, Component::Preparation);
    let f = c.range(Component::Functional);
    let done: Vec<usize> = plan.waypoints.iter().filter_map(|w| w.waypoint).collect();
    assert!(f.clone().all(|i| done.contains(&i)));
    assert!(!done.contains(&0));
}

#[test]
fn a_plan_that_cuts_less_beats_one_that_moves_less() {
    let robot = ur5e_robot();
    let grasp = Pose::translation(0.0, 0.0, 0.12);
    let q_now = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];
    // the same stroke twice: once with a preparation that rises from under the table (cut where the arm meets the
    // table, so it starts near the functional component), once with a long one from above and aside (runs in
    // full, and moves more)
    let candidates =
        vec![stroke([0.0, -0.05, -0.2], [0.0, -0.05, 0.05], 0.0), stroke([-0.3, 0.4, 0.45], [0.0, -0.05, 0.05], 0.0)];
    let alone =
        |c: usize| plan_execution(&robot, &candidates[c..=c], &grasp, &q_now, &ExecutionOptions::default()).unwrap();
    let (cut, full) = (alone(0), alone(1));
    assert!(!cut.cuts.is_empty() && full.cuts.is_empty(), "{:?} / {:?}", cut.cuts, full.cuts);
    assert!(cut.joint_motion < full.joint_motion, "{} vs {}", cut.joint_motion, full.joint_motion);
    let plan = plan_execution(&robot, &candidates, &grasp, &q_now, &ExecutionOptions::default()).unwrap();
    assert_eq!(plan.candidate, 1);
    assert!(plan.cuts.is_empty(), "{:?}", plan.cuts);
    assert!((plan.joint_motion - full.joint_motion).abs() < 1e-12);
}

#[test]
fn no_viable_candidate_aborts_with_reasons() {
    let robot = ur5e_robot();
    let grasp = Pose::translation(0.0, 0.0, 0.12);
    let q_now = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];
    let candidates =
        vec![stroke([0.0, -0.1, 0.3], [2.0, 0.0, 0.05], 0.0), stroke([0.0, -0.1, 0.3], [0.0, 0.0, -0.3], 0.0)];
    match plan_execution(&robot, &candidates, &grasp, &q_now, &ExecutionOptions::default()) {
        Err(ExecutionError::NoViableCandidate { reports }) => {
            assert_eq!(reports.len(), 2);
            assert!(reports.iter().all(|r| !r.viable && r.failure.is_some()));
            // the second one: below the table top, the arm would have to go through the table
            let (_, why) = reports[1].failure.clone().unwrap();
            assert!(matches!(why, FailureReason::Collision(_) | FailureReason::Unreachable { .. }), "{why:?}");
            let msg = ExecutionError::NoViableCandidate { reports }.to_string();
            assert!(msg.contains("candidate 0") && msg.contains("candidate 1"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        plan_execution(&robot, &[], &grasp, &q_now, &ExecutionOptions::default()),
        Err(ExecutionError::NoCandidates)
    ));
    assert!(matches!(
        plan_execution(&robot, &candidates, &grasp, &q_now[..3], &ExecutionOptions::default()),
        Err(ExecutionError::BadInput(_))
    ));
}

#[test]
fn youbot_executes_with_position_and_axis() {
    let dir = shipped_models_dir();
    let placements = Placements::from_file(dir.join("placements.ron")).unwrap();
    let (chain, t_table_base) = placements.load_chain("youbot_arm", &dir).unwrap();
    let robot = Robot {
        name: "youbot".into(),
        solver: IkSolver::new(chain.clone()),
        collision: None,
        t_world_base: t_table_base,
    };
    let grasp = Pose::translation(0.0, 0.0, 0.05);
    let candy = [2.967060, 1.134464, -2.548181, 1.788962, 2.923426];
    let c = stroke([0.0, -0.05, 0.25], [0.0, -0.05, 0.1], 0.0);
    let plan = plan_execution(&robot, std::slice::from_ref(&c), &grasp, &candy, &ExecutionOptions::default()).unwrap();
    for w in plan.waypoints.iter().filter(|w| w.component == Component::Functional) {
        let t = chain.fk(&w.q).unwrap();
        assert!((t.translation.vector - w.t_base_ee.translation.vector).norm() < 1e-6);
        let za = t.rotation * Vector3::z();
        let zb = w.t_base_ee.rotation * Vector3::z();
        assert!(za.dot(&zb) > 1.0 - 1e-9, "tool axis kept");
        assert!((w.orientation_error - t.rotation.angle_to(&w.t_base_ee.rotation)).abs() < 1e-9);
    }
}

/// A stroke along +x at height `z` (preparation and contact from above, finishing up) with the tool pointing
/// down at heading `yaw`.
fn radial_stroke(x: f64, z: f64, yaw: f64) -> ToolTrajectory {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let p = |x: f64, z: f64| Pose::from_parts(Translation3::new(x, 0.0, z), rot);
    ToolTrajectory::from_components(
        &[p(x, z + 0.08), p(x, z + 0.05)],
        &[p(x, z + 0.01), p(x, z)],
        &[p(x, z), p(x + 0.03, z), p(x + 0.06, z)],
        &[p(x + 0.06, z + 0.05)],
    )
    .unwrap()
}

#[test]
fn a_candidate_run_as_planned_comes_before_an_adjusted_one() {
    let dir = shipped_models_dir();
    let placements = Placements::from_file(dir.join("placements.ron")).unwrap();
    let (chain, _) = placements.load_chain("youbot_arm", &dir).unwrap();
    // the arm's base at the table top 0.4 m behind the strokes, which run in its vertical plane (y = 0)
    let t_world_base = Pose::translation(-0.4, 0.0, 0.0);
    let robot = Robot { name: "youbot".into(), solver: IkSolver::new(chain), collision: None, t_world_base };
    // the tool held across the gripper (its z axis along the tcp's x axis), which keeps its axis at any heading
    let grasp = Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
    );
    let opts = ExecutionOptions { kept_tool_axis: Some(Vector3::z()), ..ExecutionOptions::default() };
    let max_residual = |p: &tristar_robot::ExecutionPlan| {
        p.waypoints
            .iter()
            .filter(|w| w.component == Component::Functional)
            .map(|w| w.orientation_error)
            .fold(0.0, f64::max)
    };
    // heading along the stroke: the flange points along it, in the arm's plane, so the full pose is reachable
    let planned = radial_stroke(-0.02, 0.15, std::f64::consts::PI);
    // turned 20 degrees about the vertical, a little nearer: the arm keeps the tool axis and rolls about it
    let adjusted = radial_stroke(-0.05, 0.15, std::f64::consts::PI + 20f64.to_radians());
    let home =
        robot.solver.solve(&(t_world_base.inverse() * Pose::translation(0.0, 0.0, 0.3)), &[2.9, 1.1, -2.5, 1.8, 2.9]);
    let q0 = home.map(|s| s.q).unwrap_or(vec![2.967060, 1.134464, -2.548181, 1.788962, 2.923426]);
    let a = plan_execution(&robot, std::slice::from_ref(&adjusted), &grasp, &q0, &opts).unwrap();
    assert!(max_residual(&a) > opts.adjustment_tolerance, "{}", max_residual(&a));
    // start where the adjusted candidate's execution starts, so it needs the least motion
    let q_now = a.waypoints[0].q.clone();
    let a = plan_execution(&robot, std::slice::from_ref(&adjusted), &grasp, &q_now, &opts).unwrap();
    let p = plan_execution(&robot, std::slice::from_ref(&planned), &grasp, &q_now, &opts).unwrap();
    assert!(max_residual(&p) <= opts.adjustment_tolerance, "{}", max_residual(&p));
    assert!(a.joint_motion < p.joint_motion, "{} vs {}", a.joint_motion, p.joint_motion);
    let both = [adjusted.clone(), planned.clone()];
    let plan = plan_execution(&robot, &both, &grasp, &q_now, &opts).unwrap();
    assert_eq!(plan.candidate, 1, "the candidate run as planned wins despite more motion");
    assert!((plan.joint_motion - p.joint_motion).abs() < 1e-9);
    assert!(plan.reports.iter().all(|r| r.viable), "{:?}", plan.reports);
    // with every residual counted as planned, least motion decides again
    let lax = ExecutionOptions { adjustment_tolerance: std::f64::consts::PI, ..opts };
    let plan = plan_execution(&robot, &both, &grasp, &q_now, &lax).unwrap();
    assert_eq!(plan.candidate, 0);
    assert!((plan.joint_motion - a.joint_motion).abs() < 1e-9);
}

#[test]
fn baxter_executes_a_stroke_in_the_shared_workspace() {
    let dir = shipped_models_dir();
    let placements = Placements::from_file(dir.join("placements.ron")).unwrap();
    let (chain, t_table_base) = placements.load_chain("baxter_left_arm", &dir).unwrap();
    let collision = CollisionModel::new(
        &chain,
        &CollisionOptions { t_base_table: Some(t_table_base.inverse()), ..CollisionOptions::default() },
    );
    let robot = Robot {
        name: "baxter".into(),
        solver: IkSolver::new(chain.clone()),
        collision: Some(collision),
        t_world_base: t_table_base,
    };
    let grasp = Pose::translation(0.0, 0.0, 0.08);
    let q_now = [0.0, -0.6, 0.0, 1.2, 0.0, 0.9, 0.0];
    let c = stroke([0.0, -0.1, 0.3], [0.0, -0.05, 0.05], 0.0);
    let plan = plan_execution(&robot, std::slice::from_ref(&c), &grasp, &q_now, &ExecutionOptions::default()).unwrap();
    assert!(plan.cuts.is_empty(), "{:?}", plan.cuts);
    let mut prev = q_now.to_vec();
    for w in &plan.waypoints {
        assert!(chain.within_limits(&w.q, 0.0));
        let t = chain.fk(&w.q).unwrap();
        assert!((t.translation.vector - w.t_base_ee.translation.vector).norm() < 1e-6);
        assert!(t.rotation.angle_to(&w.t_base_ee.rotation) < 1e-6);
        prev = w.q.clone();
    }
    assert_eq!(prev.len(), 7);
    // 1 mm steps on a 7-DoF arm with the null-space pull: no joint jumps beyond the bound
    for pair in plan.waypoints.windows(2) {
        let step = pair[0].q.iter().zip(&pair[1].q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(step <= ExecutionOptions::default().path.max_joint_step + 1e-12);
    }
}

/// A URDF whose collision geometry is meshes only: its movable links get their skeleton segments, so an arm driven
/// through the table is still caught, naming a link.
#[test]
fn links_without_shapes_get_their_skeleton() {
    let text = std::fs::read_to_string(shipped_models_dir().join("ur5e.urdf")).unwrap();
    let mut bare = String::new();
    let mut rest = text.as_str();
    while let Some(a) = rest.find("<collision>") {
        bare.push_str(&rest[..a]);
        let b = rest[a..].find("</collision>").unwrap() + a + "</collision>".len();
        bare.push_str(r#"<collision><geometry><mesh filename="package://ur/upper_arm.stl"/></geometry></collision>"#);
        rest = &rest[b..];
    }
    bare.push_str(rest);
    let chain = Chain::from_urdf_str(&bare, "bare.urdf", "base_link", "tool0").unwrap();
    assert!(chain.links().iter().all(|l| l.collision.is_empty()), "meshes give no capsules");
    let table = Pose::identity();
    let none = CollisionOptions { t_base_table: Some(table), skeleton_radius: None, ..CollisionOptions::default() };
    assert_eq!(CollisionModel::new(&chain, &none).shape_count(), 0);
    let model = CollisionModel::at_table(&chain, &table);
    // one segment per movable joint, except where the next joint's origin is the joint's own (the UR shoulder pan
    // and lift axes meet; tool0 is wrist 3's frame): a bare point of radius 0 bounds nothing
    assert_eq!(model.shape_count(), 4);
    assert_eq!(model.check(&chain, &HOME).unwrap(), None);
    // the arm lowered through the table top: the upper arm's skeleton is below it
    match model.check(&chain, &[0.0, 0.6, 0.0, 0.0, 0.0, 0.0]).unwrap() {
        Some(Contact::Table { link, depth }) => {
            assert!(depth > 0.05, "{link}: {depth}");
            assert!(chain.link_index(&link).is_some());
        }
        other => panic!("{other:?}"),
    }
    // the shipped model keeps its own shapes: no skeleton is added where a link has one
    let shipped = CollisionModel::at_table(&ur5e(), &table);
    let own: usize = ur5e().links().iter().map(|l| l.collision.len()).sum();
    assert_eq!(shipped.shape_count(), own);
}

/// The held tool is checked against the table top (with its allowance), not against the links.
#[test]
fn the_held_tool_is_checked_against_the_table() {
    let robot = ur5e_robot();
    let grasp = Pose::translation(0.0, 0.0, 0.12);
    let q_now = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];
    // a 10 cm stick along the tool's z axis (pointing down), its tip at the tool frame's origin + 2 cm
    let stick: Vec<nalgebra::Point3<f64>> =
        (0..=10).map(|k| nalgebra::Point3::new(0.0, 0.0, 0.02 - 0.01 * k as f64)).collect();
    let with_stick = |allowance: f64| ExecutionOptions {
        held_tool_points: stick.clone(),
        held_tool_allowance: allowance,
        ..ExecutionOptions::default()
    };
    // the stroke runs with the tool frame 5 cm above the table: the stick's tip 3 cm above it
    let high = [stroke([0.0, -0.1, 0.3], [0.0, -0.05, 0.05], 0.0)];
    assert!(plan_execution(&robot, &high, &grasp, &q_now, &with_stick(0.0)).is_ok());
    // 4 cm lower the tip is 1 cm into the table: refused without an allowance, accepted with 1.5 cm
    let low = [stroke([0.0, -0.1, 0.3], [0.0, -0.05, 0.01], 0.0)];
    assert!(plan_execution(&robot, &low, &grasp, &q_now, &ExecutionOptions::default()).is_ok(), "no tool, no check");
    match plan_execution(&robot, &low, &grasp, &q_now, &with_stick(0.0)) {
        Err(ExecutionError::NoViableCandidate { reports }) => {
            let (_, why) = reports[0].failure.clone().unwrap();
            match why {
                FailureReason::Collision(Contact::HeldToolTable { depth }) => {
                    assert!((depth - 0.01).abs() < 1e-6, "{depth}")
                }
                other => panic!("{other:?}"),
            }
            assert!(why.to_string().contains("the held tool is 10.0 mm into the table"), "{why}");
        }
        other => panic!("{other:?}"),
    }
    assert!(plan_execution(&robot, &low, &grasp, &q_now, &with_stick(0.015)).is_ok());
    // without a table nothing is checked
    let no_table =
        Robot { collision: Some(CollisionModel::new(robot.solver.chain(), &CollisionOptions::default())), ..robot };
    assert!(plan_execution(&no_table, &low, &grasp, &q_now, &with_stick(0.0)).is_ok());
}

/// `at_table` stands the model at the world's z = 0 plane and tolerates a graze of the capsules' end caps.
#[test]
fn at_table_puts_the_table_at_world_z_zero() {
    let chain = ur5e();
    let t_world_base = Pose::translation(-0.45, 0.0, 0.0);
    let model = CollisionModel::at_table(&chain, &t_world_base);
    assert_eq!(model.check(&chain, &HOME).unwrap(), None);
    assert!(matches!(model.check(&chain, &[0.0, 0.6, 0.0, 0.0, 0.0, 0.0]).unwrap(), Some(Contact::Table { .. })));
    // raised 0.5 m on a pedestal the same lowered arm clears the table
    let raised = CollisionModel::at_table(&chain, &Pose::translation(-0.45, 0.0, 0.5));
    assert_eq!(raised.check(&chain, &[0.0, 0.6, 0.0, 0.0, 0.0, 0.0]).unwrap(), None);
    // the folded elbow is a real self-collision, far beyond the allowance
    assert!(
        matches!(model.check(&chain, &[0.0, -1.0, 3.1, 0.0, 0.0, 0.0]).unwrap(), Some(Contact::Links { depth, .. }) if depth > AT_TABLE_LINK_ALLOWANCE)
    );
}

/// The shipped `models/robots` folder of this source tree.
fn shipped_models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/robots")
}
