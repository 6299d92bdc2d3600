//! The seven task evaluators on hand-built executed trajectories with the shipped objects: a correct trial that
//! scores well and wrong ones that score badly, for each task.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_sim::Task;
use tristar_sim::evaluate::{EvalError, Outcome, Target, Trial, evaluate};
use tristar_sim::world::SceneObject;

fn object(name: &str) -> SceneObject {
    shipped().object(name).expect("shipped object loads")
}

fn rot(axis: Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
}

/// The tool pose with rotation `r` that puts the tool-frame point `p_tool` at the world point `p_world`.
fn place(r: UnitQuaternion<f64>, p_tool: &Point3<f64>, p_world: &Point3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(p_world.coords - r * p_tool.coords), r)
}

/// A straight line of tool poses (rotation `r`) moving the tool point `p_tool` from `a` to `b`, 1 mm apart.
fn line(r: UnitQuaternion<f64>, p_tool: &Point3<f64>, a: Point3<f64>, b: Point3<f64>) -> Vec<Pose> {
    let n = ((b - a).norm() / 1e-3).ceil().max(1.0) as usize;
    (0..=n).map(|k| place(r, p_tool, &(a + (b - a) * (k as f64 / n as f64)))).collect()
}

fn feature_point(o: &SceneObject, name: &str) -> Point3<f64> {
    o.spec.feature(name).expect("feature").point
}

/// The pose of an object resting on the table (z = 0) at (x, y) with yaw.
fn on_table(o: &SceneObject, x: f64, y: f64, yaw: f64) -> Pose {
    let (lo, _) = o.mesh.bounds();
    Pose::from_parts(Translation3::new(x, y, -lo.z), rot(Vector3::z(), yaw))
}

fn run(task: Task, tool: &SceneObject, man: &SceneObject, start: Pose, executed: &[Pose], target: &Target) -> Outcome {
    let trial = Trial { task, tool, manipulandum: man, t_world_man_start: start, executed, target };
    evaluate(&trial).expect("evaluates")
}

fn m(o: &Outcome, name: &str) -> f64 {
    o.metric(name).unwrap_or_else(|| panic!("no figure {name} in {:?}", o.metrics))
}

// ---------------------------------------------------------------------------------------------------------------
// Knocking

/// The gavel's strike face (normal +x in the tool frame) turned to face down.
fn gavel_down() -> UnitQuaternion<f64> {
    rot(Vector3::y(), FRAC_PI_2)
}

fn knock(offset_x: f64, r: UnitQuaternion<f64>, contact_tool: Point3<f64>, direction: Vector3<f64>) -> Outcome {
    let gavel = object("gavel");
    let block = object("gavel_target");
    let start = on_table(&block, 0.0, 0.0, 0.0);
    let top = start * feature_point(&block, "target");
    let hit = top + Vector3::new(offset_x, 0.0, 0.0);
    let path = line(r, &contact_tool, hit - direction.normalize() * 0.05, hit + direction.normalize() * 0.003);
    run(Task::Knocking, &gavel, &block, start, &path, &Target::Knock)
}

#[test]
fn knocking_a_straight_blow_on_the_target_succeeds() {
    let gavel = object("gavel");
    let o = knock(0.0, gavel_down(), feature_point(&gavel, "strike_face"), -Vector3::z());
    assert!(o.success, "{:?}", o.metrics);
    assert_eq!(m(&o, "contact"), 1.0);
    assert!(m(&o, "contact_error_mm") < 3.0, "{:?}", o.metrics);
    assert!(m(&o, "strike_face_error_mm") < 3.0, "{:?}", o.metrics);
    assert!(m(&o, "strike_direction_error_deg") < 1.0, "{:?}", o.metrics);
}

#[test]
fn knocking_off_the_target_or_with_the_side_or_glancing_fails() {
    let gavel = object("gavel");
    let face = feature_point(&gavel, "strike_face");
    // 25 mm off the target's centre, the whole face still on the block.
    let o = knock(0.025, gavel_down(), face, -Vector3::z());
    assert!(!o.success);
    assert!((m(&o, "contact_error_mm") - 25.0).abs() < 3.0, "{:?}", o.metrics);
    // With the side of the head: handle horizontal, the head's side (tool −y) facing down.
    let side = face - Vector3::new(0.055, 0.022, 0.0);
    let o = knock(0.0, rot(Vector3::x(), FRAC_PI_2), side, -Vector3::z());
    assert!(!o.success);
    assert!(m(&o, "contact_error_mm") < 5.0, "{:?}", o.metrics);
    assert!(m(&o, "strike_face_error_mm") > 40.0, "{:?}", o.metrics);
    // A glancing blow: the face down, but the motion 50° off the normal.
    let o = knock(0.0, gavel_down(), face, Vector3::new(50f64.to_radians().tan(), 0.0, -1.0));
    assert!(!o.success);
    assert!((m(&o, "strike_direction_error_deg") - 50.0).abs() < 3.0, "{:?}", o.metrics);
    // Never touching: 2 cm beside the block.
    let gavel_obj = object("gavel");
    let block = object("gavel_target");
    let start = on_table(&block, 0.0, 0.0, 0.0);
    let r = gavel_down();
    let path = line(r, &face, Point3::new(0.09, 0.0, 0.1), Point3::new(0.09, 0.0, 0.03));
    let o = run(Task::Knocking, &gavel_obj, &block, start, &path, &Target::Knock);
    assert!(!o.success);
    assert_eq!(m(&o, "contact"), 0.0);
    assert!(o.metric("contact_error_mm").is_none());
}

#[test]
fn malformed_trials_are_typed_errors() {
    let gavel = object("gavel");
    let block = object("gavel_target");
    let puck = object("puck");
    let start = on_table(&block, 0.0, 0.0, 0.0);
    let trial = |man: &SceneObject, executed: &[Pose], target: &Target| {
        evaluate(&Trial {
            task: Task::Knocking,
            tool: &gavel,
            manipulandum: man,
            t_world_man_start: start,
            executed,
            target,
        })
        .map(|_| ())
    };
    let poses = [Pose::identity()];
    assert!(matches!(trial(&block, &[], &Target::Knock), Err(EvalError::EmptyTrajectory { .. })));
    match trial(&puck, &poses, &Target::Knock) {
        Err(EvalError::MissingFeature { object, feature, .. }) => {
            assert_eq!(object, "puck");
            assert_eq!(feature, "target");
        }
        other => panic!("expected a missing feature, got {other:?}"),
    }
    assert!(matches!(trial(&block, &poses, &Target::Scoop), Err(EvalError::WrongTarget { .. })));
    let nan = [Pose::translation(f64::NAN, 0.0, 0.0)];
    assert!(matches!(trial(&block, &nan, &Target::Knock), Err(EvalError::NonFinitePose { index: 0, .. })));
}

// ---------------------------------------------------------------------------------------------------------------
// Pushing

/// The plunger lying along world x (its tip, the bell's face, towards `dir_sign` x), the bell (radius 38 mm) 1 mm
/// above the table, its face against the puck's side.
fn plunger_push(from_x: f64, to_x: f64, facing: f64, goal_x: f64) -> Outcome {
    plunger_push_at(from_x, to_x, facing, goal_x, 0.039)
}

/// As [`plunger_push`], the bell's centre at height `z`.
fn plunger_push_at(from_x: f64, to_x: f64, facing: f64, goal_x: f64, z: f64) -> Outcome {
    let plunger = object("plunger");
    let puck = object("puck");
    let start = on_table(&puck, 0.0, 0.0, 0.0);
    let r = rot(Vector3::y(), facing * FRAC_PI_2);
    let tip = feature_point(&plunger, "tip");
    let path = line(r, &tip, Point3::new(from_x, 0.0, z), Point3::new(to_x, 0.0, z));
    let goal = on_table(&puck, goal_x, 0.0, 0.0);
    run(Task::Pushing, &plunger, &puck, start, &path, &Target::Push { t_world_man_goal: goal })
}

#[test]
fn pushing_the_puck_to_its_goal_succeeds() {
    // The bell's face starts 2 cm short of the puck (radius 38 mm) and pushes it 10 cm along +x.
    let o = plunger_push(-0.058, 0.062, 1.0, 0.10);
    assert!(o.success, "{:?}", o.metrics);
    assert!(m(&o, "translation_error_cm") < 0.15, "{:?}", o.metrics);
    assert!((m(&o, "pushed_distance_cm") - 10.0).abs() < 0.15, "{:?}", o.metrics);
    assert!(m(&o, "max_overlap_mm") < 0.5, "{:?}", o.metrics);
    assert_eq!(m(&o, "table_stop"), 0.0);
}

#[test]
fn a_push_passing_above_the_puck_does_not_move_it_and_one_through_it_carries_it_ahead() {
    // The bell 12 mm above the puck's top (its lowest point at 37.5 mm): nothing moves.
    let o = plunger_push_at(-0.058, 0.062, 1.0, 0.10, 0.0755);
    assert!(!o.success);
    assert!(m(&o, "pushed_distance_cm") < 0.05, "{:?}", o.metrics);
    // Driven 30 cm straight through where the puck rests: the puck is shoved ahead of the bell the whole way,
    // never let through (it ends past the bell's final face at x = 0.242, not behind it).
    let o = plunger_push(-0.058, 0.242, 1.0, 0.10);
    assert!(m(&o, "pushed_distance_cm") > 27.0, "{:?}", o.metrics);
    assert!(m(&o, "max_overlap_mm") < 0.5, "{:?}", o.metrics);
}

#[test]
fn a_puck_pressed_flat_under_the_bell_is_crushed_or_squeezed_out_never_kept_inside() {
    // The bell face down over the puck, lowered to 4 mm above the table (the puck is 25 mm tall): the kinematic
    // tool does not yield and the table does not either, so the bell goes into the puck or shoots it out; the trial
    // is crushed and fails whatever its end pose, unless the puck was squeezed out from under the bell.
    let plunger = object("plunger");
    let puck = object("puck");
    let start = on_table(&puck, 0.0, 0.0, 0.0);
    let r = rot(Vector3::x(), PI);
    let tip = feature_point(&plunger, "tip");
    let path = line(r, &tip, Point3::new(0.0, 0.0, 0.06), Point3::new(0.0, 0.0, 0.004));
    let goal = on_table(&puck, 0.0, 0.0, 0.0);
    let o = run(Task::Pushing, &plunger, &puck, start, &path, &Target::Push { t_world_man_goal: goal });
    let squeezed = m(&o, "pushed_distance_cm") > 3.8 - 0.5;
    assert!(m(&o, "crushed") == 1.0 || squeezed, "{:?}", o.metrics);
    assert!(m(&o, "crushed") == 0.0 || !o.success, "{:?}", o.metrics);
}

#[test]
fn a_tool_driven_into_the_table_stops_the_arm() {
    // The bell's centre at the puck's mid-height puts its lower half 25 mm into the table: the arm halts at the
    // first pose and the puck stays.
    let o = plunger_push_at(-0.058, 0.062, 1.0, 0.10, 0.0125);
    assert_eq!(m(&o, "table_stop"), 1.0);
    assert!((m(&o, "table_penetration_mm") - 25.5).abs() < 0.1, "{:?}", o.metrics);
    assert!(m(&o, "pushed_distance_cm") < 0.05, "{:?}", o.metrics);
    // 3 mm into it: the bell rides on the table top and pushes the puck all the same.
    let o = plunger_push_at(-0.058, 0.062, 1.0, 0.10, 0.035);
    assert_eq!(m(&o, "table_stop"), 0.0);
    assert!(o.success, "{:?}", o.metrics);
}

#[test]
fn pushing_from_the_wrong_side_moves_nothing_or_the_wrong_way() {
    // Behind the puck on the far side, moving away from it: nothing moves, no pulling.
    let o = plunger_push(0.058, 0.178, -1.0, 0.10);
    assert!(!o.success);
    assert!(m(&o, "pushed_distance_cm") < 0.01, "{:?}", o.metrics);
    assert!((m(&o, "translation_error_cm") - 10.0).abs() < 0.01, "{:?}", o.metrics);
    // On the far side facing the puck and pushing: it goes the wrong way.
    let o = plunger_push(0.058, -0.062, -1.0, 0.10);
    assert!(!o.success);
    assert!((m(&o, "translation_error_cm") - 20.0).abs() < 0.2, "{:?}", o.metrics);
    // Stopping 3 cm short.
    let o = plunger_push(-0.058, 0.032, 1.0, 0.10);
    assert!(!o.success);
    assert!((m(&o, "translation_error_cm") - 3.0).abs() < 0.15, "{:?}", o.metrics);
}

// ---------------------------------------------------------------------------------------------------------------
// Writing

/// The brush, tip down, tracing the letter at `trace_scale` and `trace_rotation`, `height` above the board
/// (negative: pressed in), with an approach from above and a lift at the end.
fn write(trace_scale: f64, trace_rotation: f64, height: f64, target_scale: f64, target_rotation: f64) -> Outcome {
    write_turned(trace_scale, trace_rotation, height, target_scale, target_rotation, 0.0)
}

/// As [`write`], the trace turned by `board_turn` about the board's vertical centre line (the board itself stays).
fn write_turned(
    trace_scale: f64,
    trace_rotation: f64,
    height: f64,
    target_scale: f64,
    target_rotation: f64,
    board_turn: f64,
) -> Outcome {
    let brush = object("writing_brush");
    let board = object("writing_board");
    let start = on_table(&board, 0.0, 0.0, 0.0);
    let surface = start * feature_point(&board, "surface");
    let t_world_letter = Pose::translation(-0.02, -0.03, surface.z);
    let t_world_trace = start * rot(Vector3::z(), board_turn) * start.inverse() * t_world_letter;
    let r = rot(Vector3::x(), PI);
    let tip = feature_point(&brush, "tip");
    let turn = nalgebra::Rotation2::new(trace_rotation);
    let on = |p: nalgebra::Point2<f64>, h: f64| {
        let q = turn * (p * trace_scale);
        t_world_trace * Point3::new(q.x, q.y, h)
    };
    let pts = tristar_sim::letter::sample(1e-3 / trace_scale);
    let mut path = line(r, &tip, on(pts[0], 0.03), on(pts[0], height));
    path.extend(pts.iter().map(|p| place(r, &tip, &on(*p, height))));
    let last = *pts.last().expect("letter points");
    path.extend(line(r, &tip, on(last, height), on(last, 0.03)));
    let target = Target::Write { t_world_letter, scale: target_scale, rotation: target_rotation };
    run(Task::Writing, &brush, &board, start, &path, &target)
}

#[test]
fn writing_the_letter_at_the_asked_scale_and_rotation_succeeds() {
    let o = write(1.2, 0.3, -0.0005, 1.2, 0.3);
    assert!(o.success, "{:?}", o.metrics);
    assert!(m(&o, "mean_deviation_mm") < 0.2, "{:?}", o.metrics);
    assert!(m(&o, "max_deviation_mm") < 1.0, "{:?}", o.metrics);
    assert!(m(&o, "coverage_pct") > 99.0, "{:?}", o.metrics);
}

#[test]
fn a_letter_upright_on_the_twin_of_a_symmetric_board_succeeds_but_not_a_quarter_turn() {
    // The plain board is unchanged by a half turn: a letter traced in its twin frame is the letter asked for.
    assert!(tristar_sim::evaluate::writing::half_turn_symmetric(&object("writing_board").mesh));
    let o = write_turned(1.2, 0.3, -0.0005, 1.2, 0.3, PI);
    assert!(o.success, "{:?}", o.metrics);
    assert_eq!(m(&o, "symmetric_twin"), 1.0);
    assert_eq!(m(&write(1.2, 0.3, -0.0005, 1.2, 0.3), "symmetric_twin"), 0.0);
    // A quarter turn is no symmetry of a 15 x 10 cm board.
    let o = write_turned(1.2, 0.3, -0.0005, 1.2, 0.3, FRAC_PI_2);
    assert!(!o.success, "{:?}", o.metrics);
    // A board with a 3 cm tab on one short side has no twin.
    let tabbed = tristar_percept::shapes::boxes_mesh(&[
        (Point3::origin(), Vector3::new(0.3, 0.2, 0.02)),
        (Point3::new(0.165, 0.0, 0.0), Vector3::new(0.03, 0.06, 0.02)),
    ])
    .expect("boxes");
    assert!(!tristar_sim::evaluate::writing::half_turn_symmetric(&tabbed));
}

#[test]
fn writing_at_the_wrong_scale_rotation_or_above_the_board_fails() {
    let o = write(1.0, 0.3, -0.0005, 1.2, 0.3);
    assert!(!o.success);
    assert!(m(&o, "mean_deviation_mm") > 2.0, "{:?}", o.metrics);
    assert!(m(&o, "max_deviation_mm") > 8.0, "{:?}", o.metrics);
    let o = write(1.2, 0.0, -0.0005, 1.2, 0.3);
    assert!(!o.success);
    assert!(m(&o, "max_deviation_mm") > 10.0, "{:?}", o.metrics);
    // 1 cm above the board: nothing drawn.
    let o = write(1.2, 0.3, 0.01, 1.2, 0.3);
    assert!(!o.success);
    assert_eq!(m(&o, "coverage_pct"), 0.0);
    assert!(o.metric("mean_deviation_mm").is_none());
}

// ---------------------------------------------------------------------------------------------------------------
// Cutting

/// The butcher knife, edge down and along world −x, its `edge_end` sliding from x = `from` to x = `to` with the
/// edge `height` above the table, along the line y = 0; the intended cut runs across the putty along x.
fn slice(from: f64, to: f64, height: f64, yaw: f64) -> Outcome {
    let knife = object("butcher_knife");
    let putty = object("square_putty");
    let start = on_table(&putty, 0.0, 0.0, 0.0);
    let r = rot(Vector3::z(), yaw) * rot(Vector3::y(), -FRAC_PI_2);
    let end = feature_point(&knife, "edge_end");
    let mut path = line(r, &end, Point3::new(from, 0.0, 0.05), Point3::new(from, 0.0, height));
    path.extend(line(r, &end, Point3::new(from, 0.0, height), Point3::new(to, 0.0, height)));
    let target = Target::Cut { start: Point3::new(-0.06, 0.0, 0.0), end: Point3::new(0.06, 0.0, 0.0) };
    run(Task::Cutting, &knife, &putty, start, &path, &target)
}

#[test]
fn cutting_through_the_putty_at_full_depth_succeeds() {
    let o = slice(0.06, -0.06, 0.001, 0.0);
    assert!(o.success, "{:?}", o.metrics);
    assert!(m(&o, "cut_pct") > 99.0, "{:?}", o.metrics);
    assert!((m(&o, "intended_length_mm") - 80.0).abs() < 2.5, "{:?}", o.metrics);
}

#[test]
fn cutting_short_above_the_putty_or_across_the_line_fails() {
    // Stops when the blade's end reaches the putty's middle: about half the cut.
    let o = slice(0.06, 0.0, 0.001, 0.0);
    assert!(!o.success);
    assert!((m(&o, "cut_pct") - 50.0).abs() < 4.0, "{:?}", o.metrics);
    // Slides the whole way 2 cm above the table: no cut at full depth.
    let o = slice(0.06, -0.06, 0.02, 0.0);
    assert!(!o.success);
    assert_eq!(m(&o, "cut_pct"), 0.0);
    assert!((m(&o, "min_edge_height_mm") - 20.0).abs() < 0.5, "{:?}", o.metrics);
    // A chop with the blade across the line (turned 90° about the vertical): a notch, not a cut.
    let knife = object("butcher_knife");
    let putty = object("square_putty");
    let start = on_table(&putty, 0.0, 0.0, 0.0);
    let r = rot(Vector3::z(), FRAC_PI_2) * rot(Vector3::y(), -FRAC_PI_2);
    let end = feature_point(&knife, "edge_end");
    let path = line(r, &end, Point3::new(0.0, -0.07, 0.05), Point3::new(0.0, -0.07, 0.001));
    let target = Target::Cut { start: Point3::new(-0.06, 0.0, 0.0), end: Point3::new(0.06, 0.0, 0.0) };
    let o = run(Task::Cutting, &knife, &putty, start, &path, &target);
    assert!(!o.success);
    assert!(m(&o, "cut_pct") < 1.0, "{:?}", o.metrics);
}

// ---------------------------------------------------------------------------------------------------------------
// Stirring

/// The spatula held upright, blade down, its tip `height` above the bowl's floor, circling `turns` times at
/// `radius` about the bowl's axis (1° steps), after a straight descent from above the bowl to the circle's start.
fn stir(radius: f64, height: f64, turns: f64, asked: f64) -> Outcome {
    stir_with("spatula", "large_bowl", radius, height, turns, asked)
}

fn stir_with(tool: &str, container: &str, radius: f64, height: f64, turns: f64, asked: f64) -> Outcome {
    let spatula = object(tool);
    let bowl = object(container);
    let start = on_table(&bowl, 0.0, 0.0, 0.0);
    let floor = start * feature_point(&bowl, "floor");
    let r = rot(Vector3::x(), PI);
    let tip = feature_point(&spatula, "tip");
    let at = |a: f64| floor + Vector3::new(radius * a.cos(), radius * a.sin(), height);
    let mut path = line(r, &tip, at(0.0) + Vector3::new(0.0, 0.0, 0.15), at(0.0));
    let steps = (turns * 360.0).round() as usize;
    path.extend((1..=steps).map(|k| place(r, &tip, &at((k as f64).to_radians()))));
    path.extend(line(r, &tip, at(turns * TAU), at(turns * TAU) + Vector3::new(0.0, 0.0, 0.15)));
    run(Task::Stirring, &spatula, &bowl, start, &path, &Target::Stir { circles: asked })
}

#[test]
fn stirring_three_circles_inside_the_bowl_succeeds() {
    let o = stir(0.03, 0.008, 3.0, 3.0);
    assert!(o.success, "{:?}", o.metrics);
    assert!((m(&o, "circles") - 3.0).abs() < 0.01, "{:?}", o.metrics);
    assert!(m(&o, "min_wall_clearance_mm") > 2.0, "{:?}", o.metrics);
    assert!(m(&o, "floor_swept_pct") > 20.0, "{:?}", o.metrics);
}

#[test]
fn stirring_through_the_wall_above_the_rim_or_too_few_circles_fails() {
    // Circling too wide: the blade goes through the wall.
    let o = stir(0.058, 0.008, 3.0, 3.0);
    assert!(!o.success);
    assert!(m(&o, "min_wall_clearance_mm") < -1.0, "{:?}", o.metrics);
    // Circling above the rim: outside the bowl, no circle counts.
    let o = stir(0.03, 0.12, 3.0, 3.0);
    assert!(!o.success);
    assert!(m(&o, "circles") < 0.01, "{:?}", o.metrics);
    // Two circles when three were asked.
    let o = stir(0.03, 0.008, 2.0, 3.0);
    assert!(!o.success);
    assert!((m(&o, "circles") - 2.0).abs() < 0.01, "{:?}", o.metrics);
}

#[test]
fn stirring_a_thin_walled_mug_with_a_chopstick() {
    let o = stir_with("chopstick", "mug", 0.02, 0.01, 2.0, 2.0);
    assert!(o.success, "{:?}", o.metrics);
    assert!(m(&o, "min_wall_clearance_mm") > 5.0, "{:?}", o.metrics);
    // Through the 5 mm wall.
    let o = stir_with("chopstick", "mug", 0.042, 0.01, 2.0, 2.0);
    assert!(!o.success);
    assert!(m(&o, "min_wall_clearance_mm") < -1.0, "{:?}", o.metrics);
}

// ---------------------------------------------------------------------------------------------------------------
// Scooping

/// The scooper's cup held opening up (the handle along −x), its cavity point at `height`, the ball at rest in it
/// (dropped from 1 mm above the cup's floor), held for `hold` poses 1 mm apart along +x, then turned `extra`
/// degrees about the world y axis through the cavity point.
fn hold_ball(height: f64, hold: usize, extra: f64) -> Outcome {
    let scooper = object("scooper");
    let ball = object("ball");
    let c = feature_point(&scooper, "cavity");
    let r = rot(Vector3::y(), -FRAC_PI_2);
    let here = Point3::new(0.0, 0.0, height);
    let floor = 0.037 - 0.02 - 0.001;
    let start = Pose::translation(0.0, 0.0, height - floor);
    let mut path: Vec<Pose> = (0..hold).map(|k| place(r, &c, &(here + Vector3::x() * (k as f64 * 1e-3)))).collect();
    let at = here + Vector3::x() * (hold as f64 * 1e-3);
    let turned = |deg: f64| rot(Vector3::y(), deg.to_radians()) * r;
    path.extend((0..=extra.round() as usize).map(|k| place(turned(k as f64), &c, &at)));
    run(Task::Scooping, &scooper, &ball, start, &path, &Target::Scoop)
}

#[test]
fn an_object_resting_in_the_cup_held_up_rates_one() {
    let o = hold_ball(0.3, 20, 0.0);
    assert!(o.success, "{:?}", o.metrics);
    assert_eq!(m(&o, "rating"), 1.0);
    assert_eq!(m(&o, "held"), 1.0);
    assert!(m(&o, "cavity_offset_mm") < 37.0, "{:?}", o.metrics);
}

#[test]
fn an_object_tipped_out_of_the_cup_or_a_cup_that_misses_rates_low() {
    // Turned upside down: the ball falls out onto the table.
    let o = hold_ball(0.3, 20, 180.0);
    assert!(!o.success, "{:?}", o.metrics);
    assert_eq!(m(&o, "held"), 0.0, "{:?}", o.metrics);
    assert_eq!(m(&o, "rating"), 0.5, "held off the table by the cup before it fell: {:?}", o.metrics);
    assert!(m(&o, "lift_height_mm") < -250.0, "it fell to the table: {:?}", o.metrics);
    // A scoop 20 cm beside the duck: nothing is lifted.
    let scooper = object("scooper");
    let duck = object("duck");
    let start = on_table(&duck, 0.2, 0.0, 0.0);
    let c = feature_point(&scooper, "cavity");
    let r = rot(Vector3::y(), -FRAC_PI_2);
    let path = line(r, &c, Point3::new(-0.1, 0.0, 0.045), Point3::new(0.0, 0.0, 0.15));
    let o = run(Task::Scooping, &scooper, &duck, start, &path, &Target::Scoop);
    assert_eq!(m(&o, "rating"), 0.0, "{:?}", o.metrics);
    assert_eq!(m(&o, "held"), 0.0, "{:?}", o.metrics);
}

// ---------------------------------------------------------------------------------------------------------------
// Screw-driving

/// The screwdriver pointing down, its blade turned `roll` from the slot and its tip `offset` beside the axis
/// (along the slot's normal), lowered onto the slot's bottom, then turned `turns` turns while advancing `advance`,
/// then withdrawn.
fn drive(roll: f64, offset: f64, turns: f64, advance: f64, asked: f64) -> Outcome {
    let driver = object("flat_screwdriver");
    let screw = object("slotted_screw");
    let start = on_table(&screw, 0.0, 0.0, 0.0);
    let bottom = start * feature_point(&screw, "slot") + Vector3::new(0.0, offset, 0.0);
    let tip = feature_point(&driver, "tip");
    let r = |a: f64| rot(Vector3::z(), roll + a) * rot(Vector3::x(), PI);
    let mut path = line(r(0.0), &tip, bottom + Vector3::new(0.0, 0.0, 0.05), bottom);
    let steps = 720;
    path.extend((1..=steps).map(|k| {
        let s = k as f64 / steps as f64;
        place(r(-s * turns * TAU), &tip, &(bottom - Vector3::new(0.0, 0.0, advance * s)))
    }));
    let end = bottom - Vector3::new(0.0, 0.0, advance);
    path.extend(line(r(-turns * TAU), &tip, end, end + Vector3::new(0.0, 0.0, 0.05)));
    run(Task::ScrewDriving, &driver, &screw, start, &path, &Target::Screw { depth: asked })
}

#[test]
fn screw_driving_seated_in_the_slot_to_depth_succeeds() {
    let o = drive(0.0, 0.0, 2.0, 0.003, 0.003);
    assert!(o.success, "{:?}", o.metrics);
    assert_eq!(m(&o, "seated"), 1.0);
    assert!(m(&o, "axis_error_deg") < 0.5, "{:?}", o.metrics);
    assert!(m(&o, "roll_error_deg") < 0.5, "{:?}", o.metrics);
    assert!(m(&o, "lateral_offset_mm") < 0.1, "{:?}", o.metrics);
    assert!(m(&o, "depth_error_mm") < 0.1, "{:?}", o.metrics);
    // Roll modulo 180°: the blade turned half a turn fits the slot as well.
    let o = drive(PI, 0.0, 2.0, 0.003, 0.003);
    assert!(o.success, "{:?}", o.metrics);
}

#[test]
fn screw_driving_turned_90_beside_the_slot_or_too_shallow_fails() {
    // Pressed down with the blade across the slot: it never enters it, the screw is not driven.
    let o = drive(FRAC_PI_2, 0.0, 0.0, 0.003, 0.003);
    assert!(!o.success);
    assert_eq!(m(&o, "seated"), 0.0);
    assert!((m(&o, "roll_error_deg") - 90.0).abs() < 0.5, "{:?}", o.metrics);
    assert_eq!(m(&o, "depth_reached_mm"), 0.0);
    // 3 mm beside the axis: on the head, not in the slot.
    let o = drive(0.0, 0.003, 2.0, 0.003, 0.003);
    assert!(!o.success);
    assert!((m(&o, "lateral_offset_mm") - 3.0).abs() < 0.1, "{:?}", o.metrics);
    // Turned while pressing with the blade across the slot, the tip drops into it once aligned (as a real one
    // does) and drives the screw the remaining 1.79 turns (seated from 15° off the slot): 2.69 of the 3 mm,
    // within a third of a turn.
    let o = drive(FRAC_PI_2, 0.0, 2.0, 0.003, 0.003);
    assert!(o.success, "{:?}", o.metrics);
    assert!((m(&o, "depth_reached_mm") - 2.6875).abs() < 0.01, "{:?}", o.metrics);
}

#[test]
fn the_thread_drives_the_screw_by_turns_not_by_pressing() {
    // One turn where three are asked: 1.5 of 4.5 mm.
    let o = drive(0.0, 0.0, 1.0, 0.0015, 0.0045);
    assert!(!o.success);
    assert_eq!(m(&o, "seated"), 1.0);
    assert!((m(&o, "depth_reached_mm") - 1.5).abs() < 0.05, "{:?}", o.metrics);
    // Pressed 3 mm into the slot without turning: the thread holds it.
    let o = drive(0.0, 0.0, 0.0, 0.003, 0.003);
    assert!(!o.success);
    assert_eq!(m(&o, "depth_reached_mm"), 0.0, "{:?}", o.metrics);
    // Turned two turns without following the screw down: the slot sinks away from the tip after a turn and two
    // thirds (1 mm of seat height at 1.5 mm a turn), and the drive stops there.
    let o = drive(0.0, 0.0, 2.0, 0.0, 0.003);
    assert!(!o.success);
    assert!((m(&o, "depth_reached_mm") - 1.0).abs() < 0.1, "{:?}", o.metrics);
    // Three turns counter-clockwise back it out, never above where it started.
    let o = drive(0.0, 0.0, -3.0, -0.0045, 0.0);
    assert_eq!(m(&o, "depth_reached_mm"), 0.0, "{:?}", o.metrics);
}

// ---------------------------------------------------------------------------------------------------------------
// Every evaluator: malformed input is a typed error, and the same trial scores the same.

#[test]
fn every_evaluator_names_the_missing_feature_and_refuses_bad_input() {
    let puck = object("puck");
    let block = object("gavel_target");
    let cases: [(Task, &str, Target, &str); 6] = [
        (Task::Stirring, "spatula", Target::Stir { circles: 1.0 }, "floor"),
        (Task::Scooping, "gavel", Target::Scoop, "cavity"),
        (
            Task::Cutting,
            "gavel",
            Target::Cut { start: Point3::new(-0.1, 0.0, 0.0), end: Point3::new(0.1, 0.0, 0.0) },
            "edge_start",
        ),
        (Task::Writing, "gavel", Target::Write { t_world_letter: Pose::identity(), scale: 1.0, rotation: 0.0 }, "tip"),
        (Task::ScrewDriving, "flat_screwdriver", Target::Screw { depth: 0.003 }, "slot"),
        (Task::Knocking, "spatula", Target::Knock, "strike_face"),
    ];
    let poses = [Pose::translation(0.0, 0.0, 0.5)];
    for (task, tool_name, target, feature) in cases {
        let tool = object(tool_name);
        let trial = |executed: &[Pose], target: &Target| {
            evaluate(&Trial {
                task,
                tool: &tool,
                manipulandum: &puck,
                t_world_man_start: on_table(&puck, 0.0, 0.0, 0.0),
                executed,
                target,
            })
        };
        match trial(&poses, &target) {
            Err(EvalError::MissingFeature { feature: f, .. }) => assert_eq!(f, feature, "{task}"),
            other => panic!("{task}: expected a missing {feature}, got {other:?}"),
        }
        assert!(matches!(trial(&[], &target), Err(EvalError::EmptyTrajectory { .. })), "{task}");
        let other = if matches!(target, Target::Knock) { Target::Scoop } else { Target::Knock };
        let wrong = trial(&poses, &other);
        assert!(
            matches!(wrong, Err(EvalError::WrongTarget { .. }) | Err(EvalError::MissingFeature { .. })),
            "{task}: {wrong:?}"
        );
    }
    // A cut line that misses the putty, and a letter at a negative scale.
    let knife = object("butcher_knife");
    let putty = object("square_putty");
    let target = Target::Cut { start: Point3::new(0.2, 0.2, 0.0), end: Point3::new(0.3, 0.2, 0.0) };
    let r = evaluate(&Trial {
        task: Task::Cutting,
        tool: &knife,
        manipulandum: &putty,
        t_world_man_start: on_table(&putty, 0.0, 0.0, 0.0),
        executed: &poses,
        target: &target,
    });
    assert!(matches!(r, Err(EvalError::InvalidTarget { .. })), "{r:?}");
    let brush = object("writing_brush");
    let target = Target::Write { t_world_letter: Pose::identity(), scale: -1.0, rotation: 0.0 };
    let r = evaluate(&Trial {
        task: Task::Writing,
        tool: &brush,
        manipulandum: &block,
        t_world_man_start: Pose::identity(),
        executed: &poses,
        target: &target,
    });
    assert!(matches!(r, Err(EvalError::InvalidTarget { .. })), "{r:?}");
}

#[test]
fn the_same_trial_scores_the_same() {
    let a = plunger_push(-0.058, 0.062, 1.0, 0.10);
    let b = plunger_push(-0.058, 0.062, 1.0, 0.10);
    assert_eq!(a, b);
    let a = hold_ball(0.3, 20, 180.0);
    let b = hold_ball(0.3, 20, 180.0);
    assert_eq!(a, b);
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
