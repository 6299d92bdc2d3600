//! A mobile base chooses its station per trial (tristar_robot::HeldTool::plan): the youBot pushes in every direction
//! of the Star 3 trials because it can stand beside the table and at its far side, and a trial that runs in full
//! where the task placed the arm never moves.

use tristar_geom::Pose;
use tristar_robot::{hold_tool, plan_execution};
use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, ScenarioParams, TaskRun, TaskSetup, shipped_arm, tool_model, trials};
use tristar_skill::{ApplyParams, ContactMeshes};

#[test]
fn the_youbot_pushes_in_every_direction_from_a_station_of_its_own_trial() {
    let arm = shipped_arm(&shipped(), "youbot_arm").unwrap();
    let setup = TaskSetup::learn(&shipped(), Task::Pushing).unwrap();
    // every 4th demonstrated keyframe keeps the test quick (the scenarios use them all); the per-trial choice then
    // goes through every station that reaches any of them
    let poses: Vec<Pose> = setup.demonstrations.iter().flat_map(|d| d.keyframes.iter().copied()).step_by(4).collect();
    let mut run = TaskRun::source(&setup);
    let tool = tool_model(&run.tool, run.kept_line());
    let held = hold_tool(&arm, &tool, &poses);
    run.training_grasp = held.t_ee_tool;
    let scenario =
        Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenarios/star3_youbot.ron")).unwrap();
    let params = ScenarioParams::of(&scenario, &scenario.perception[0]);
    let apply = ApplyParams { range_step: params.range_step, ..ApplyParams::default() };
    let meshes = ContactMeshes { tool: &run.tool.mesh, manipulandum: &run.manipulandum.mesh };
    let options = held.arm.execution_options(&tool);
    let (mut away, mut moved) = (0, 0);
    for (i, trial) in trials(&run, &params).iter().enumerate() {
        let candidates: Vec<_> = setup
            .skill
            .apply_with_meshes(&trial.config, &apply, Some(meshes))
            .unwrap()
            .into_iter()
            .map(|c| c.trajectory)
            .collect();
        let believed = &trial.t_ee_tool_believed;
        // before, 5 of these 10 trials aborted: the pushes away from the arm (+x) and to its side left the reach
        // of a 5-joint arm standing behind the table, from every station there
        let p = held
            .plan(&tool, &candidates, believed, None)
            .unwrap_or_else(|e| panic!("trial {i} aborted at every station: {e}"));
        let push = trial.config.t_world_man_goal.translation.vector - trial.config.t_world_man_start.translation.vector;
        away += usize::from(push.x > 0.03);
        let here = plan_execution(&held.arm.robot, &candidates, believed, &held.arm.q_home, &options);
        let cut_here = here.as_ref().ok().map(|h| h.waypoints_cut());
        if p.arm.robot.t_world_base != held.arm.robot.t_world_base {
            moved += 1;
            // the base moves only when the chosen station does not run everything, and only to do better
            assert_ne!(cut_here, Some(0), "trial {i} ran in full where the task placed the arm, yet it moved");
            if let Some(c) = cut_here {
                assert!(
                    p.waypoints_cut() < c,
                    "trial {i}: {} waypoints cut after moving, {c} before",
                    p.waypoints_cut()
                );
            }
            assert!(held.alternatives.iter().any(|(a, _)| a.robot.t_world_base == p.arm.robot.t_world_base));
        } else {
            assert_eq!(Some(p.waypoints_cut()), cut_here, "trial {i}");
        }
    }
    assert!(away >= 2, "the trials push away from the arm's side of the table ({away})");
    assert!(moved >= 1, "some trial needs another station than the task's");
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
