//! Diagnoses the youBot's stations for one task of `star3_youbot` (perfect perception): the per-task ranking
//! (`hold_tool`, with its time), then for each trial the station `HeldTool::plan` runs it from and what it cuts.
//! `cargo run --release -p tristar-sim --example youbot_probe -- [TASK]` (default pushing).
use std::time::Instant;
use tristar_sim::Task;
use tristar_sim::scenario::{Arm, Scenario, ScenarioParams, TaskRun, TaskSetup, trials};
use tristar_skill::{ApplyParams, ContactMeshes};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("pushing");
    let task = Task::ALL.into_iter().find(|t| t.name() == name).unwrap();
    let sc =
        Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenarios/star3_youbot.ron")).unwrap();
    let arm = Arm::from_spec(&sc.robot).unwrap();
    let setup = TaskSetup::learn(task).unwrap();
    let t0 = Instant::now();
    let run = TaskRun::source(&setup).held_by(&arm);
    let held = run.held.as_ref().unwrap();
    println!(
        "hold_tool {:.1} s; chosen base {:?} score {:?}",
        t0.elapsed().as_secs_f64(),
        held.arm.robot.t_world_base.translation.vector.as_slice(),
        held.score
    );
    for (a, _) in &held.alternatives {
        println!(
            "  alt {:?} yaw {:.0}",
            a.robot.t_world_base.translation.vector.as_slice(),
            a.robot.t_world_base.rotation.euler_angles().2.to_degrees()
        );
    }
    let params = ScenarioParams::of(&sc, &sc.perception[0]);
    let ts = trials(&run, &params);
    let apply = ApplyParams { range_step: params.range_step, ..ApplyParams::default() };
    for (i, t) in ts.iter().enumerate() {
        let c: Vec<_> = setup
            .skill
            .apply_with_meshes(
                &t.config,
                &apply,
                Some(ContactMeshes { tool: &run.tool.mesh, manipulandum: &run.manipulandum.mesh }),
            )
            .unwrap()
            .into_iter()
            .map(|c| c.trajectory)
            .collect();
        let t1 = Instant::now();
        match held.plan(&run.tool, &c, &t.t_ee_tool_believed, None) {
            Ok(p) => println!(
                "trial {i}: {:.1} s base {:?} yaw {:.0} cut {} {:?}",
                t1.elapsed().as_secs_f64(),
                p.arm.robot.t_world_base.translation.vector.as_slice(),
                p.arm.robot.t_world_base.rotation.euler_angles().2.to_degrees(),
                p.waypoints_cut(),
                p.plan
                    .cuts
                    .iter()
                    .map(|c| format!("{:?}@{} {}", c.component, c.first_failing_waypoint, c.reason))
                    .collect::<Vec<_>>()
            ),
            Err(e) => println!("trial {i}: {:.1} s aborted {e}", t1.elapsed().as_secs_f64()),
        }
    }
}
