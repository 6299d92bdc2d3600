//! The per-arm grasp rule (scenario::arm_grasp): computed from the arm's model alone, it reduces to the
//! demonstrations' grasp on the UR5e, and on the 5-joint youBot it picks a grasp that reaches more of the
//! demonstrated tool poses than that one.

use tristar_geom::Pose;
use tristar_sim::Task;
use tristar_sim::scenario::{Arm, TaskSetup, arm_grasp, grasp_score, kept_tool_axis};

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
        let s = grasp_score(&arm, &g, &poses(&setup), &kept_tool_axis(&setup.tool));
        assert_eq!(s.reached, poses(&setup).len(), "{task:?}: the UR5e reaches every demonstrated pose");
    }
}

#[test]
fn the_youbot_chooses_a_grasp_it_can_use() {
    let arm = Arm::shipped("youbot_arm").unwrap();
    let setup = TaskSetup::learn(Task::Writing).unwrap();
    let p = poses(&setup);
    let axis = kept_tool_axis(&setup.tool);
    let g = arm_grasp(&arm, &setup.tool, &setup.demonstrations, &Pose::identity());
    let chosen = grasp_score(&arm, &g, &p, &axis);
    // the demonstrations' grasp, moved to the youBot's own grasp depth (the tcp is already the grasp point)
    let mut training = setup.training_grasp;
    training.translation.vector.z -= 0.15 - arm.grasp_depth;
    let theirs = grasp_score(&arm, &training, &p, &axis);
    assert!(chosen.reached >= theirs.reached, "{chosen:?} vs {theirs:?}");
    assert!(chosen.reached > 0, "{chosen:?}");
}
