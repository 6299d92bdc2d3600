//! Star 1 end to end on synthetic demonstrations with a known generating skill (tests/common): the learned
//! category, template and contact class match the generator, and applying the skill at start and goal poses never
//! demonstrated gives functional components that start and end where the goal demands.

mod common;

use std::f64::consts::{PI, TAU};

use common::*;
use nalgebra::Vector3;
use tristar_geom::{Pose, ScrewMotion, angle, pose};
use tristar_skill::{ApplyParams, Component, ContactAngles, LearnParams, Skill, TaskCategory, TaskConfig};

const MM: f64 = 1e-3;

fn deg(x: f64) -> f64 {
    x.to_radians()
}

/// Asserts two poses agree within `angle_tol` (rad) and `dist_tol` (m).
#[track_caller]
fn assert_near(a: &Pose, b: &Pose, angle_tol: f64, dist_tol: f64, what: &str) {
    let (angle, dist) = pose::distance(a, b);
    assert!(
        angle <= angle_tol && dist <= dist_tol,
        "{what}: {:.3}° and {:.3} mm apart (allowed {:.3}° and {:.3} mm)",
        angle.to_degrees(),
        dist / MM,
        angle_tol.to_degrees(),
        dist_tol / MM
    );
}

fn functional_ends(c: &tristar_skill::Candidate) -> (Pose, Pose) {
    let f = c.trajectory.component(Component::Functional);
    (f[0].t_world_tool, f[f.len() - 1].t_world_tool)
}

#[test]
fn knocking_is_non_pose_based_with_a_range_of_headings() {
    let (demos, alphas) = knocking(20, 1, Some(7), 1.0);
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::NonPoseBased);
    // One functional segment: the 5 cm strike along the tool's z axis.
    assert_eq!(skill.template.functional.len(), 1);
    let strike = skill.template.functional[0];
    assert!(strike.axis.is_translation());
    assert!(strike.axis.v().angle(&Vector3::z()) < deg(1.0), "{:?}", strike.axis);
    assert!((strike.theta - KNOCK_STRIKE).abs() < 1.0 * MM, "{}", strike.theta);
    assert_near(&skill.template.t_funcstart_prepstart, &knock_prep(), deg(0.5), 2.0 * MM, "preparation start");
    assert_near(&skill.template.t_funcstart_prepend, &Pose::identity(), 1e-12, 1e-12, "preparation end");
    assert_near(&skill.template.t_funcend_finend, &trans(0.0, 0.0, -KNOCK_LIFT), deg(0.5), 2.0 * MM, "finishing end");
    // The tilted demonstration is excluded from the contact class, and only it.
    assert_eq!(skill.report.contact_from.len(), 19);
    assert!(!skill.report.contact_from.contains(&7));
    assert!(skill.report.excluded.iter().any(|e| e.index == 7 && e.stage == "contact pose"));
    // The class: a range about the block's vertical, as wide as the demonstrated headings.
    let ContactAngles::Range(arc) = skill.contact.angles else { panic!("expected a range: {:?}", skill.contact) };
    let kept: Vec<f64> = (0..20).filter(|&i| i != 7).map(|i| alphas[i]).collect();
    let spread =
        kept.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - kept.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!((arc.width - spread).abs() < deg(2.0), "{} vs {}", arc.width.to_degrees(), spread.to_degrees());
    assert!(skill.contact.ks_p_value.unwrap() >= 0.01);
    // The axis is the block's vertical, seen from the tool (whose z points down): ±z in the tool frame.
    assert!(skill.contact.axis.omega().z.abs() > deg(88.0).sin(), "{:?}", skill.contact.axis);

    // Apply at a new block pose: every candidate strikes from a heading inside the demonstrated range.
    let t_world_man = trans(0.3, -0.4, 0.1) * rz(2.5);
    let candidates = skill.apply(&TaskConfig::at(t_world_man), &ApplyParams::default()).unwrap();
    assert_eq!(candidates.len(), (arc.width.to_degrees()).ceil() as usize + 1);
    let alpha0 = alphas[0];
    let mut worst = (0.0f64, 0.0f64);
    for c in &candidates {
        // The class angle θ is the heading difference to demonstration 0: the generator's heading is α₀ − θ
        // (the sign follows the class axis' direction).
        let sign = -skill.contact.axis.omega().z.signum();
        let alpha = alpha0 - sign * c.contact_angle;
        let truth_start = t_world_man * knock_hover(alpha);
        let truth_end = truth_start * trans(0.0, 0.0, KNOCK_STRIKE);
        let (start, end) = functional_ends(c);
        for (a, b) in [(start, truth_start), (end, truth_end)] {
            let (ang, dist) = pose::distance(&a, &b);
            worst = (worst.0.max(ang), worst.1.max(dist));
        }
        // Preparation at 1 mm / 1°.
        let prep = c.trajectory.component(Component::Preparation);
        for w in prep.windows(2) {
            let (ang, dist) = pose::distance(&w[0].t_world_tool, &w[1].t_world_tool);
            assert!(ang <= deg(1.0) + 1e-9 && dist <= 1.0 * MM + 1e-6);
        }
        assert!(c.trajectory.component(Component::Contact).is_empty());
    }
    assert!(worst.0 < deg(1.5) && worst.1 < 3.0 * MM, "worst {:.2}° {:.2} mm", worst.0.to_degrees(), worst.1 / MM);
}

#[test]
fn stirring_repeats_the_circle_the_requested_number_of_times() {
    let demos = stirring(20, 2, 1.0);
    let geometry = stirring_geometry();
    let skill = Skill::learn(&demos, Some(&geometry), &LearnParams::default()).unwrap();
    // The contact area: the spatula's blade near its tip, and the bowl's floor under the stirring circle.
    let areas = skill.contact_areas.as_ref().unwrap();
    assert!(!areas.tool.is_empty() && areas.tool.iter().all(|&i| geometry.tool_points[i].z > -0.015), "{areas:?}");
    assert!(!areas.manipulandum.is_empty());
    assert!(areas.manipulandum.iter().all(|&i| {
        let p = geometry.manipulandum_points[i];
        let r = (p.x * p.x + p.y * p.y).sqrt();
        (r - STIR_RADIUS).abs() < 0.025 && p.z < 0.03
    }));
    assert_eq!(skill.category, TaskCategory::NonPoseBased);
    assert_eq!(skill.template.functional.len(), 1);
    let circle = skill.template.functional[0];
    assert!(!circle.axis.is_translation());
    assert!((circle.theta.abs() - 2.0 * TAU).abs() < deg(3.0), "{}", circle.theta.to_degrees());
    // The circle's axis is the bowl's axis: at the stirring radius from the tool's origin.
    let point = circle.axis.point().unwrap();
    let radial = (point.coords - circle.axis.omega() * circle.axis.omega().dot(&point.coords)).norm();
    assert!((radial - STIR_RADIUS).abs() < 1.5 * MM, "{}", radial);
    assert!(matches!(skill.contact.angles, ContactAngles::Range(_)), "{:?}", skill.contact.angles);

    let bowl = trans(0.55, 0.15, 0.02) * rz(-1.0);
    let mut config = TaskConfig::at(bowl);
    config.circles = Some(3.0);
    let candidates = skill.apply(&config, &ApplyParams::default()).unwrap();
    assert!(candidates.len() > 100);
    let mut worst_radius = 0.0f64;
    for c in candidates.iter().step_by(17) {
        let f = c.trajectory.component(Component::Functional);
        assert!(f.len() >= 3 * 360, "{}", f.len());
        let (start, end) = functional_ends(c);
        // Whole circles end where they started.
        assert_near(&start, &end, deg(0.5), 1.0 * MM, "3 circles");
        for w in f {
            let p = bowl.inverse() * nalgebra::Point3::from(w.t_world_tool.translation.vector);
            worst_radius = worst_radius.max(((p.x * p.x + p.y * p.y).sqrt() - STIR_RADIUS).abs());
            assert!((p.z - STIR_DEPTH).abs() < 3.0 * MM, "depth {}", p.z);
        }
        // The total turn is 3 circles: the sum of the step angles.
        let turned: f64 = f
            .windows(2)
            .map(|w| ScrewMotion::between_body(&w[0].t_world_tool, &w[1].t_world_tool).map_or(0.0, |m| m.theta))
            .sum();
        assert!((turned - 3.0 * TAU).abs() < deg(2.0), "{}", turned.to_degrees());
    }
    assert!(worst_radius < 2.0 * MM, "radius error {:.2} mm", worst_radius / MM);
}

#[test]
fn pushing_is_infinite_goal_and_reaches_new_goals() {
    let demos = pushing(20, 3, 1.0);
    let skill = Skill::learn(&demos, Some(&pushing_geometry(PUCK_RADIUS)), &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::InfiniteGoal);
    assert!(skill.template.functional.is_empty());
    let ContactAngles::Discrete(angles) = &skill.contact.angles else { panic!("{:?}", skill.contact.angles) };
    assert_eq!(angles.len(), 1);
    // The contact pose in the goal-based frame is the generator's.
    assert_near(&skill.contact.pose(angles[0]).inverse(), &push_contact(), deg(1.0), 2.0 * MM, "contact pose");
    let areas = skill.contact_areas.as_ref().unwrap();
    assert!(!areas.tool.is_empty() && !areas.manipulandum.is_empty());
    assert!(areas.contact_distance < 3.0 * MM, "{}", areas.contact_distance);

    // New configurations: a push across the table, and one backwards along y.
    for (start, d) in [
        (trans(0.5, 0.1, 0.0) * rz(0.3), Vector3::new(-0.3, 0.05, 0.0)),
        (trans(0.7, -0.2, 0.0) * rz(-2.0), Vector3::new(0.0, -0.18, 0.0)),
    ] {
        let goal = nalgebra::Translation3::from(d) * start;
        let candidates = skill.apply(&TaskConfig::new(start, goal), &ApplyParams::default()).unwrap();
        assert_eq!(candidates.len(), 1);
        let c = &candidates[0];
        let truth_start = push_frame(&start, &d) * push_contact();
        let truth_end = nalgebra::Translation3::from(d) * truth_start;
        let (s, e) = functional_ends(c);
        // The touch adjustment moved the tool by at most the hand noise.
        assert!(c.touch_offset.unwrap().abs() < 3.0 * MM, "{:?}", c.touch_offset);
        assert_near(&s, &truth_start, deg(1.0), 3.0 * MM, "push start");
        assert_near(&e, &truth_end, deg(1.0), 3.0 * MM, "push end");
        // The goal demands exactly the manipulandum's motion: the end is the start moved as the puck moves.
        assert_near(&e, &(nalgebra::Translation3::from(d) * s), 1e-9, 1e-9, "goal-implied end");
        // A straight push, sampled every millimetre.
        let f = c.trajectory.component(Component::Functional);
        assert_eq!(f.len(), (d.norm() / MM).ceil() as usize + 1);
    }
}

#[test]
fn touch_adjustment_follows_a_larger_manipulandum() {
    let demos = pushing(12, 4, 1.0);
    let mut skill = Skill::learn(&demos, Some(&pushing_geometry(PUCK_RADIUS)), &LearnParams::default()).unwrap();
    // The same skill facing a puck 5 mm larger in radius: the tool must stop 5 mm earlier.
    skill.geometry.as_mut().unwrap().manipulandum_points = pushing_geometry(PUCK_RADIUS + 0.005).manipulandum_points;
    let start = trans(0.5, 0.0, 0.0);
    let d = Vector3::new(0.2, 0.0, 0.0);
    let config = TaskConfig::new(start, nalgebra::Translation3::from(d) * start);
    let adjusted = &skill.apply(&config, &ApplyParams::default()).unwrap()[0];
    skill.geometry.as_mut().unwrap().manipulandum_points = pushing_geometry(PUCK_RADIUS).manipulandum_points;
    let same = &skill.apply(&config, &ApplyParams::default()).unwrap()[0];
    let (big, small) = (adjusted.touch_offset.unwrap(), same.touch_offset.unwrap());
    assert!((big - small + 0.005).abs() < 1.0 * MM, "offsets {big} and {small}");
    let (a, _) = functional_ends(adjusted);
    let (p, _) = functional_ends(same);
    let back = p.translation.vector - a.translation.vector;
    assert!((back - Vector3::x() * 0.005).norm() < 1.0 * MM, "{back:?}");
}

#[test]
fn screw_driving_is_finite_goal_with_two_blade_angles() {
    let (demos, _) = screw_driving(20, 5, 1.0);
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::FiniteGoal);
    assert_eq!(skill.template.functional.len(), 1);
    let helix = skill.template.functional[0];
    // The tool turns about its own z axis (the shaft), 3 mm per turn.
    assert!(helix.axis.omega().angle(&Vector3::z()).min(helix.axis.omega().angle(&-Vector3::z())) < deg(1.0));
    let pitch = helix.axis.pitch().unwrap() * helix.theta.signum() * helix.axis.omega().z.signum();
    assert!((pitch - SCREW_PITCH).abs() < 0.1 * SCREW_PITCH, "pitch {} mm/turn", pitch * TAU / MM);
    let ContactAngles::Discrete(angles) = &skill.contact.angles else { panic!("{:?}", skill.contact.angles) };
    assert_eq!(angles.len(), 2, "{angles:?}");
    assert!(angle::distance(angles[0], 0.0) < deg(1.0) && angle::distance(angles[1], PI) < deg(1.0), "{angles:?}");

    // A new screw, driven 4.4 turns: more than any demonstration showed.
    let screw = trans(0.45, 0.25, 0.03) * rz(0.7);
    let goal = screw * screw_motion(4.4 * TAU);
    let candidates = skill.apply(&TaskConfig::new(screw, goal), &ApplyParams::default()).unwrap();
    assert_eq!(candidates.len(), 2);
    for c in &candidates {
        let (s, e) = functional_ends(c);
        let slot = if angle::distance(c.contact_angle, 0.0) < 1.0 { 0.0 } else { PI };
        // Within the hand noise of the demonstrations' contact pose (demo 0 is the class origin).
        assert_near(&s, &(screw * screw_contact(slot)), deg(1.5), 3.0 * MM, "screw start");
        // The end is where the goal puts the tip: the goal-implied pose, with the same contact pose. The error is the
        // contact pose's offset from the screw axis (the denoised demonstrations, about 0.7 mm here) turned about the
        // tool's own axis instead of the screw's: up to twice that.
        let implied = goal * screw.inverse() * s;
        assert_near(&e, &implied, deg(0.5), 2.0 * MM, "screw end vs goal");
        // 4.4 turns at 1° steps.
        let f = c.trajectory.component(Component::Functional);
        assert!((f.len() as f64 - 4.4 * 360.0).abs() <= 2.0, "{}", f.len());
    }
}

#[test]
fn a_scoop_follows_its_demonstrated_contact_path_slide_then_turn() {
    let demos = scooping(20, 21, 1.0);
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::FiniteGoal);
    // The contact component as demonstrated: the slide in (8 cm along the opening) and the quarter turn.
    let [slide, turn] = skill.template.contact.as_slice() else { panic!("{:?}", skill.template.contact) };
    assert!(slide.axis.is_translation() && (slide.theta.abs() - SCOOP_SLIDE).abs() < 3.0 * MM, "{slide:?}");
    assert!((turn.rotation_angle() - std::f64::consts::FRAC_PI_2).abs() < deg(2.0), "{turn:?}");
    // The preparation's end is the path's start, so the path ends at the functional start.
    let path = skill.template.contact.iter().fold(Pose::identity(), |t, m| t * m.exp());
    assert_near(&(skill.template.t_funcstart_prepend * path), &Pose::identity(), 1e-9, 1e-9, "path end");

    let man = trans(0.5, 0.1, 0.02) * rz(0.4);
    let goal = trans(0.0, 0.0, 0.1) * man;
    let lowest = |skill: &Skill| {
        let candidates = skill.apply(&TaskConfig::new(man, goal), &ApplyParams::default()).unwrap();
        let c = &candidates[0];
        let (s, _) = functional_ends(c);
        let contact = c.trajectory.component(Component::Contact);
        assert!(contact.len() > 80, "{} contact poses", contact.len());
        let low = contact.iter().map(|w| w.t_world_tool.translation.z).fold(f64::INFINITY, f64::min);
        (low, s.translation.z)
    };
    // Followed, the cup's centre never goes below its height at the slide (1 cm above the object's centre).
    let (low, start_z) = lowest(&skill);
    assert!((start_z - (man.translation.z + SCOOP_HEIGHT)).abs() < 3.0 * MM, "functional start at {start_z}");
    assert!(low > start_z - 3.0 * MM, "lowest {low} against {start_z}");
    // Interpolated as one screw (the paper), the same component swings the cup along an arc that dips a fifth of the
    // slide below both ends: through the table under a real object.
    let mut interpolated = skill.clone();
    interpolated.template.contact.clear();
    let (low, _) = lowest(&interpolated);
    assert!(low < start_z - 0.2 * SCOOP_SLIDE + 3.0 * MM, "lowest {low} against {start_z}");
}

#[test]
fn a_screw_demonstration_with_another_goal_axis_is_excluded() {
    let (mut demos, _) = screw_driving(12, 8, 1.0);
    // Demonstration 3's screw was perceived tilted 30° at the goal: its goal screw is off the common axis.
    demos[3].t_world_man_goal *= rx(deg(30.0));
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::FiniteGoal);
    assert_eq!(skill.report.taxonomy.outliers, vec![3]);
    assert!(skill.report.excluded.iter().any(|e| e.index == 3 && e.stage == "taxonomy"));
    assert!(!skill.report.template_from.contains(&3) && !skill.report.contact_from.contains(&3));
    assert_eq!(skill.report.template_from.len(), 11, "{:?}", skill.report.excluded);
}

#[test]
fn writing_scales_and_rotates_the_letter() {
    let (demos, letters) = writing(20, 6, Some(4), 1.0);
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    assert_eq!(skill.category, TaskCategory::NonPoseBased);
    // Stem, bowl, leg; the wiggling demonstration is left out.
    assert_eq!(skill.template.functional.len(), 3, "{:?}", skill.template.functional);
    assert!(!skill.report.template_from.contains(&4));
    assert!(skill.report.excluded.iter().any(|e| e.index == 4 && e.stage == "template"));
    let [stem, bowl, leg] = [skill.template.functional[0], skill.template.functional[1], skill.template.functional[2]];
    assert!(stem.axis.is_translation() && leg.axis.is_translation() && !bowl.axis.is_translation());
    assert!((stem.theta - 0.04).abs() < 1.5 * MM);
    assert!((bowl.theta.abs() - PI).abs() < deg(2.0));
    assert!((leg.theta - 0.025).abs() < 1.5 * MM);
    // The class: one contact pose (the letters differ only in where they are written).
    assert!(matches!(&skill.contact.angles, ContactAngles::Discrete(a) if a.len() == 1));

    let board = trans(0.6, 0.0, 0.01) * rz(0.4);
    let mut config = TaskConfig::at(board);
    config.scale = Some(1.5);
    config.rotation = Some(deg(30.0));
    let candidates = skill.apply(&config, &ApplyParams::default()).unwrap();
    assert_eq!(candidates.len(), 1);
    let f = candidates[0].trajectory.component(Component::Functional);
    // Where demonstration 0 wrote its letter, relative to the board.
    let t_board_letter = demos[0].t_world_man_start.inverse() * letters[0];
    let letter = board * t_board_letter;
    let tip = |p: &Pose| (letter.inverse() * nalgebra::Point3::from(p.translation.vector)).coords;
    let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), deg(30.0));
    let start = tip(&f[0].t_world_tool);
    let end = tip(&f[f.len() - 1].t_world_tool) - start;
    let expected_end = turn * Vector3::new(0.015, 0.0, 0.0) * 1.5;
    assert!((end - expected_end).norm() < 3.0 * MM, "letter end {end:?} vs {expected_end:?}");
    // The top of the stem, and the pen stays on the board.
    let top = f
        .iter()
        .map(|w| tip(&w.t_world_tool) - start)
        .max_by(|a, b| (turn.inverse() * a).y.total_cmp(&(turn.inverse() * b).y))
        .unwrap();
    let expected_top = turn * Vector3::new(0.0, 0.04, 0.0) * 1.5;
    assert!((top - expected_top).norm() < 3.0 * MM, "top {top:?} vs {expected_top:?}");
    assert!(f.iter().all(|w| tip(&w.t_world_tool).z.abs() < 2.0 * MM));
    // Sampled every millimetre / degree at most.
    for w in f.windows(2) {
        let (ang, dist) = pose::distance(&w[0].t_world_tool, &w[1].t_world_tool);
        assert!(ang <= deg(1.0) + 1e-9 && dist <= 1.0 * MM + 1e-9, "{ang} {dist}");
    }
}

#[test]
fn skill_round_trips_through_ron() {
    let (demos, _) = screw_driving(6, 7, 1.0);
    let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap();
    let text = skill.to_ron().unwrap();
    let back = Skill::from_ron(&text).unwrap();
    // Screw axes are renormalised when read (tristar-geom), which may change their last bit.
    let axis_error = (back.contact.axis.to_vector() - skill.contact.axis.to_vector()).norm()
        + (back.template.functional[0].axis.to_vector() - skill.template.functional[0].axis.to_vector()).norm();
    assert!(axis_error < 1e-15);
    let mut same = back.clone();
    same.contact.axis = skill.contact.axis;
    same.template.functional = skill.template.functional.clone();
    assert_eq!(same, skill);
    let config =
        TaskConfig { circles: None, scale: Some(2.0), rotation: Some(0.1), ..TaskConfig::at(Pose::identity()) };
    assert_eq!(TaskConfig::from_ron(&config.to_ron().unwrap()).unwrap(), config);
}
