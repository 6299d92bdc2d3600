//! The per-arm grasp rule (scenario::arm_grasp): computed from the arm's model alone, it reduces to the
//! demonstrations' grasp on the UR5e, and on the 5-joint youBot it picks a grasp that reaches more of the
//! demonstrated tool poses than that one.

use tristar_geom::Pose;
use tristar_sim::Task;
use tristar_sim::scenario::{Arm, TaskSetup, arm_grasp, arm_grasp_over, grasp_score, hold_tool, kept_tool_line};

fn poses(setup: &TaskSetup) -> Vec<Pose> {
    setup.demonstrations.iter().flat_map(|d| d.keyframes.iter().copied()).collect()
}

#[test]
fn the_ur5e_holds_the_tool_as_the_demonstrations_did() {
    let arm = Arm::shipped("ur5e").unwrap();
    for task in [Task::Pushing, Task::Writing] {
        let setup = TaskSetup::learn(task).unwrap();
        let g = arm_grasp(&arm, &setup.tool, &setup.demonstrations, &Pose::identity());
        assert!(
            g.translation.vector.relative_eq(&setup.training_grasp.translation.vector, 1e-12, 1e-12)
                && g.rotation.angle_to(&setup.training_grasp.rotation) < 1e-12,
            "{task:?}: {g:?} vs {:?}",
            setup.training_grasp
        );
        let s = grasp_score(&arm, &g, &poses(&setup), &kept_tool_line(&setup.tool));
        assert_eq!(s.reached, poses(&setup).len(), "{task:?}: the UR5e reaches every demonstrated pose");
    }
}

#[test]
fn the_youbot_chooses_a_grasp_it_can_use() {
    let arm = Arm::shipped("youbot_arm").unwrap();
    let setup = TaskSetup::learn(Task::Writing).unwrap();
    let p = poses(&setup);
    let line = kept_tool_line(&setup.tool);
    let g = arm_grasp(&arm, &setup.tool, &setup.demonstrations, &Pose::identity());
    let chosen = grasp_score(&arm, &g, &p, &line);
    // the demonstrations' grasp, moved to the youBot's own grasp depth (the tcp is already the grasp point)
    let mut training = setup.training_grasp;
    training.translation.vector.z -= 0.15 - arm.grasp_depth;
    let theirs = grasp_score(&arm, &training, &p, &line);
    assert!(chosen.reached >= theirs.reached, "{chosen:?} vs {theirs:?}");
    assert!(chosen.reached > 0, "{chosen:?}");
}

#[test]
fn a_fixed_arm_stands_where_it_is_and_holds_the_tool_as_arm_grasp_does() {
    let arm = Arm::shipped("ur5e").unwrap();
    assert!(arm.stations.is_empty());
    let setup = TaskSetup::learn(Task::Pushing).unwrap();
    let held = hold_tool(&arm, &setup.tool, &poses(&setup));
    assert_eq!(held.arm.robot.t_world_base, arm.robot.t_world_base);
    assert_eq!(held.arm.q_home, arm.q_home);
    assert!(held.alternatives.is_empty());
    let g = arm_grasp(&arm, &setup.tool, &setup.demonstrations, &Pose::identity());
    assert!(held.t_ee_tool.translation.vector == g.translation.vector && held.t_ee_tool.rotation == g.rotation);
}

#[test]
fn the_youbot_drives_to_a_station_that_reaches_the_stirring() {
    let arm = Arm::shipped("youbot_arm").unwrap();
    assert!(!arm.stations.is_empty(), "the youBot's placement lists stations");
    let setup = TaskSetup::learn(Task::Stirring).unwrap();
    // every 4th demonstrated keyframe keeps the test quick; the scenarios use them all
    let p: Vec<Pose> = poses(&setup).into_iter().step_by(4).collect();
    let held = hold_tool(&arm, &setup.tool, &p);
    // from its shared base the long stirrer held low is almost out of reach (a few poses at best)
    let (at_home, _) = arm_grasp_over(&arm, &setup.tool, &p);
    assert!(held.score.reached > 2 * at_home.reached.max(1), "{:?} vs {at_home:?}", held.score);
    assert!(held.arm.robot.t_world_base != arm.robot.t_world_base);
    assert!(arm.stations.contains(&held.arm.robot.t_world_base));
    // the home configuration belongs to the new base; the alternatives are the other stations, each once
    assert!(held.alternatives.len() <= arm.stations.len());
    for (alt, _) in &held.alternatives {
        assert!(alt.robot.t_world_base != held.arm.robot.t_world_base);
    }
}
