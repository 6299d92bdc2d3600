//! The per-arm grasp rule (tristar_robot::best_grasp) on the shipped tasks: computed from the arm's model alone, it reduces to the
//! demonstrations' grasp on the UR5e, and on the 5-joint youBot it picks a grasp that reaches more of the
//! demonstrated tool poses than that one.

use tristar_geom::Pose;
use tristar_robot::{best_grasp, grasp_score, hold_tool};
use tristar_sim::Task;
use tristar_sim::scenario::{TaskSetup, demonstrated_poses, shipped_arm, tool_model};

/// The source tool as the planner knows it, with the skill's kept line.
fn model(setup: &TaskSetup) -> tristar_robot::ToolModel {
    tool_model(&setup.tool, setup.skill.kept_tool_line(&setup.tool.spec.handle_line()))
}

fn poses(setup: &TaskSetup) -> Vec<Pose> {
    setup.demonstrations.iter().flat_map(|d| d.keyframes.iter().copied()).collect()
}

#[test]
fn the_ur5e_holds_the_tool_as_the_demonstrations_did() {
    let arm = shipped_arm(&shipped(), "ur5e").unwrap();
    for task in [Task::Pushing, Task::Writing] {
        let setup = TaskSetup::learn(&shipped(), task).unwrap();
        let g = best_grasp(&arm, &model(&setup), &demonstrated_poses(&setup.demonstrations, &Pose::identity())).1;
        assert!(
            g.translation.vector.relative_eq(&setup.training_grasp.translation.vector, 1e-12, 1e-12)
                && g.rotation.angle_to(&setup.training_grasp.rotation) < 1e-12,
            "{task:?}: {g:?} vs {:?}",
            setup.training_grasp
        );
        let s = grasp_score(&arm, &g, &poses(&setup), &model(&setup).kept);
        assert_eq!(s.reached, poses(&setup).len(), "{task:?}: the UR5e reaches every demonstrated pose");
    }
}

#[test]
fn the_youbot_chooses_a_grasp_it_can_use() {
    let arm = shipped_arm(&shipped(), "youbot_arm").unwrap();
    let setup = TaskSetup::learn(&shipped(), Task::Writing).unwrap();
    let p = poses(&setup);
    let line = model(&setup).kept;
    let g = best_grasp(&arm, &model(&setup), &demonstrated_poses(&setup.demonstrations, &Pose::identity())).1;
    let chosen = grasp_score(&arm, &g, &p, &line);
    // the demonstrations' grasp, moved to the youBot's own grasp depth (the tcp is already the grasp point)
    let mut training = setup.training_grasp;
    training.translation.vector.z -= 0.15 - arm.grasp_depth;
    let theirs = grasp_score(&arm, &training, &p, &line);
    assert!(chosen.reached >= theirs.reached, "{chosen:?} vs {theirs:?}");
    assert!(chosen.reached > 0, "{chosen:?}");
}

#[test]
fn a_fixed_arm_stands_where_it_is_and_holds_the_tool_as_best_grasp_does() {
    let arm = shipped_arm(&shipped(), "ur5e").unwrap();
    assert!(arm.stations.is_empty());
    let setup = TaskSetup::learn(&shipped(), Task::Pushing).unwrap();
    let held = hold_tool(&arm, &model(&setup), &poses(&setup));
    assert_eq!(held.arm.robot.t_world_base, arm.robot.t_world_base);
    assert_eq!(held.arm.q_home, arm.q_home);
    assert!(held.alternatives.is_empty());
    let g = best_grasp(&arm, &model(&setup), &demonstrated_poses(&setup.demonstrations, &Pose::identity())).1;
    assert!(held.t_ee_tool.translation.vector == g.translation.vector && held.t_ee_tool.rotation == g.rotation);
}

#[test]
fn the_youbot_drives_to_a_station_that_reaches_the_stirring() {
    let arm = shipped_arm(&shipped(), "youbot_arm").unwrap();
    assert!(!arm.stations.is_empty(), "the youBot's placement lists stations");
    let setup = TaskSetup::learn(&shipped(), Task::Stirring).unwrap();
    // every 4th demonstrated keyframe keeps the test quick; the scenarios use them all
    let p: Vec<Pose> = poses(&setup).into_iter().step_by(4).collect();
    let held = hold_tool(&arm, &model(&setup), &p);
    // the arm leaves its shared base only for a station that reaches strictly more of the poses (the stirrer
    // now keeps only the vertical through its tip, so its shaft may lean toward the arm: the shared base reaches
    // some of them too), and the chosen one reaches most of them
    let (at_home, _) = best_grasp(&arm, &model(&setup), &p);
    assert!(held.score.reached >= at_home.reached, "{:?} vs {at_home:?}", held.score);
    if held.arm.robot.t_world_base != arm.robot.t_world_base {
        assert!(held.score.reached > at_home.reached, "{:?} vs {at_home:?}", held.score);
        assert!(arm.stations.contains(&held.arm.robot.t_world_base));
    }
    assert!(2 * held.score.reached > p.len(), "{:?} of {}", held.score, p.len());
    // the alternatives are the other stations, each once
    assert!(held.alternatives.len() <= arm.stations.len());
    for (alt, _) in &held.alternatives {
        assert!(alt.robot.t_world_base != held.arm.robot.t_world_base);
    }
}

#[test]
fn each_skill_keeps_the_line_its_task_does_not_depend_on() {
    // read off the skill alone; the features the evaluators score are the check
    let line = |task: Task| {
        let setup = TaskSetup::learn(&shipped(), task).unwrap();
        (setup.skill.kept_tool_line(&setup.tool.spec.handle_line()), setup.tool)
    };
    let off_line = |l: &tristar_geom::ToolLine, p: &nalgebra::Point3<f64>| (p - l.point).cross(&l.direction).norm();
    let angle = |a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>| a.angle(b).to_degrees();
    // the gavel's knock: along the strike face's normal, through the face
    let (l, gavel) = line(Task::Knocking);
    let face = gavel.spec.feature("strike_face").unwrap();
    assert!(angle(&l.direction, &-face.direction.unwrap()).min(angle(&l.direction, &face.direction.unwrap())) < 5.0);
    assert!(off_line(&l, &face.point) < 0.005, "{l:?}");
    // the knife's cut: across the edge (the stroke), through the edge
    let (l, knife) = line(Task::Cutting);
    let (a, b) = (knife.spec.feature("edge_start").unwrap().point, knife.spec.feature("edge_end").unwrap().point);
    assert!(l.direction.dot(&(b - a).normalize()).abs() < 0.1, "{l:?}");
    assert!(off_line(&l, &nalgebra::center(&a, &b)) < 0.03, "{l:?}");
    // the plunger's push (Infinite-Goal: no functional screw) and the brush's letter (several): the handle's axis
    for task in [Task::Pushing, Task::Writing] {
        let (l, tool) = line(task);
        assert_eq!(l, tool.spec.handle_line(), "{task:?}");
    }
    // the spatula's stir: through its tip
    let (l, spatula) = line(Task::Stirring);
    assert!((l.point - spatula.spec.feature("tip").unwrap().point).norm() < 0.02, "{l:?}");
    assert!(!l.in_world);
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
