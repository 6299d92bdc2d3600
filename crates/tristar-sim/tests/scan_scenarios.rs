//! Scenario files with the scanning fields: `study: scan`, `tool_models` and `scan` (their defaults keep every
//! older file reading as before), and what a scan scenario refuses.

use std::path::Path;

use tristar_sim::scanning::study::{ScanSettings, scenario_tools};
use tristar_sim::scenario::{Objects, Scenario, SpecError, Study, ToolModels};

fn parse(text: &str) -> Result<Scenario, SpecError> {
    Scenario::from_ron_str(text, Path::new("test.ron"))
}

fn invalid_field(text: &str) -> &'static str {
    match parse(text) {
        Err(SpecError::Invalid { field, .. }) => field,
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn a_file_without_the_new_fields_knows_the_true_tools_and_the_default_scan() {
    let s = parse(
        "(version: 1, name: \"a\", study: star2, tasks: [pushing], objects: substitute(pair: 1), trials: 2, seed: 3)",
    )
    .unwrap();
    assert_eq!(s.tool_models, ToolModels::True);
    assert_eq!(s.scan, ScanSettings::default());
    assert_eq!(s.scan.views, 24);
    assert_eq!(s.objects_label(), "pair 1");
}

#[test]
fn every_shipped_scenario_parses_and_the_scanning_ones_say_what_they_are() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios");
    let all = Scenario::all_in(&dir).unwrap();
    let scan = all.iter().find(|s| s.name == "scan_tools").expect("scan_tools.ron");
    assert_eq!(scan.study, Study::Scan);
    assert!(scan.tasks.is_empty());
    assert_eq!(scenario_tools(&shipped(), scan).unwrap().len(), 22, "every shipped tool");
    let scanned = all.iter().find(|s| s.name == "star2_scanned").expect("star2_scanned.ron");
    assert_eq!(scanned.tool_models, ToolModels::Scanned);
    assert_eq!(scanned.objects_label(), "pair 1 (scanned tool)");
    // its scans are scan_tools' (same settings and seed), so one run scans each tool once
    assert_eq!(scanned.scan.params(scanned.seed), scan.scan.params(scan.seed));
    // the twin it is compared with
    let truth = all.iter().find(|s| s.name == "star2_pair1").unwrap();
    assert_eq!((truth.tool_models, &truth.objects, truth.seed), (ToolModels::True, &scanned.objects, scanned.seed));
    for s in all.iter().filter(|s| s.name != "star2_scanned") {
        assert_eq!(s.tool_models, ToolModels::True, "{}", s.name);
    }
}

#[test]
fn a_scan_scenario_takes_settings_and_names_tools() {
    let s = parse(
        "(version: 1, name: \"scan\", study: scan, tasks: [], trials: 2, seed: 5, \
         scan: (tools: [\"gavel\", \"mallet\"], views: 8, noise: 0.002))",
    )
    .unwrap();
    assert_eq!(s.scan.views, 8);
    assert_eq!(s.scan.decimation, 2, "fields left out keep their defaults");
    let p = s.scan.params(s.seed);
    assert_eq!((p.views, p.noise.sigma, p.seed), (8, 0.002, 5));
    assert_eq!(scenario_tools(&shipped(), &s).unwrap(), ["gavel", "mallet"]);
}

#[test]
fn scanning_fields_refuse_what_they_cannot_run() {
    // a scan scenario has no tasks, and the Star scenarios need one
    assert_eq!(invalid_field("(version: 1, name: \"s\", study: scan, tasks: [knocking], trials: 1, seed: 1)"), "tasks");
    assert_eq!(invalid_field("(version: 1, name: \"s\", study: star2, tasks: [], trials: 1, seed: 1)"), "tasks");
    // scanned models replace a substitute's; the source objects are what the skill was learned with
    assert_eq!(
        invalid_field("(version: 1, name: \"s\", tasks: [knocking], trials: 1, seed: 1, tool_models: scanned)"),
        "tool_models"
    );
    let named = parse(
        "(version: 1, name: \"s\", tasks: [knocking], trials: 1, seed: 1, tool_models: scanned, \
         objects: named(tool: \"mallet\", manipulandum: \"wood_block\"))",
    )
    .unwrap();
    assert_eq!(named.objects, Objects::Named { tool: "mallet".into(), manipulandum: "wood_block".into() });
    // out-of-range scan settings name the field
    for bad in ["views: 2", "decimation: 0", "noise: -0.001", "metric_samples: 0", "tools: [\"../gavel\"]"] {
        let text = format!("(version: 1, name: \"s\", study: scan, tasks: [], trials: 1, seed: 1, scan: ({bad}))");
        assert_eq!(invalid_field(&text), "scan", "{bad}");
    }
    // a misspelt scan field is a parse error, not a silent default
    let text = "(version: 1, name: \"s\", study: scan, tasks: [], trials: 1, seed: 1, scan: (veiws: 8))";
    assert!(matches!(parse(text), Err(SpecError::Parse { .. })));
    let text = "(version: 1, name: \"s\", tasks: [knocking], trials: 1, seed: 1, tool_models: scaned)";
    assert!(matches!(parse(text), Err(SpecError::Parse { .. })));
}

#[test]
fn scanned_tool_models_change_what_the_planner_aligns_and_not_what_is_scored() {
    use tristar_sim::Task;
    use tristar_sim::scenario::{TaskRun, TaskSetup};
    let text = |models: &str| {
        format!(
            "(version: 1, name: \"s\", study: star2, tasks: [pushing], objects: substitute(pair: 1), trials: 1, \
             seed: 2021, tool_models: {models}, scan: (views: 8, metric_samples: 2000))"
        )
    };
    let setup = TaskSetup::learn(&shipped(), Task::Pushing).unwrap();
    let truth = TaskRun::prepare(&parse(&text("true")).unwrap(), &setup).unwrap();
    let scanned = TaskRun::prepare(&parse(&text("scanned")).unwrap(), &setup).unwrap();
    // the trials hold and score the true substitute tool either way
    assert_eq!(scanned.tool.spec.name, "butcher_knife_pusher");
    assert_eq!(scanned.tool.mesh, truth.tool.mesh);
    // the alignment saw the scan: other samples, lying on the true tool within scanning error (so placed in the
    // tool's frame, not left in the scan's box frame)
    let (s, t) = (scanned.substitution.as_ref().unwrap(), truth.substitution.as_ref().unwrap());
    assert_ne!(s.tool_points, t.tool_points);
    let d: Vec<f64> = s.tool_points.iter().map(|p| truth.tool.mesh.signed_distance(p).abs()).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    assert!(mean < 0.002, "scanned samples {:.2} mm from the true tool on average", mean * 1e3);
    // the manipulandum is not scanned
    assert_eq!(s.manipulandum_points, t.manipulandum_points);
    // every planner-side use of the tool (grasp, touch, execution plan) gets the scan, never the true mesh
    assert_eq!(truth.planner_tool.mesh, truth.tool.mesh);
    assert_ne!(scanned.planner_tool.mesh, scanned.tool.mesh);
    assert!(scanned.planner_tool.mesh_file.is_none(), "a scan is a mesh made in memory");
    assert_eq!(scanned.planner_tool.spec, scanned.tool.spec, "the robot knows the tool's handle either way");
    assert_ne!(scanned.training_grasp, truth.training_grasp, "the grasp is chosen on the scan");

    // A planner-side function given truth the condition withholds would change the plan: the same trial planned
    // again with the true tool's mesh, the true grasp and the manipulandum's true start all changed (the scan, the
    // believed grasp and the perceived start kept) gives the same joint trajectory, bit for bit; only the score and
    // the executed path (the true grasp) may move.
    use tristar_sim::scenario::{Method, ScenarioParams, arm_from_spec, run_trial, trials};
    let scenario = parse(&text("scanned")).unwrap();
    let params = ScenarioParams::of(&scenario, &scenario.perception[0]);
    let arm = arm_from_spec(&shipped(), &scenario.robot).unwrap();
    let mut trial = trials(&scanned, &params).remove(0);
    let planned = run_trial(&scanned, &arm, &trial, 0, Method::TriStar, &params).record;
    assert!(!planned.joint_trajectory.is_empty(), "the trial ran: {:?}", planned.aborted);
    let mut withheld = scanned;
    withheld.tool.mesh = withheld.tool.mesh.scaled(&nalgebra::Vector3::new(1.1, 0.9, 1.05)).unwrap();
    let turn = nalgebra::UnitQuaternion::from_euler_angles(0.03, -0.02, 0.05);
    trial.t_ee_tool *= tristar_geom::Pose::from_parts(nalgebra::Translation3::new(0.002, 0.0, -0.003), turn);
    trial.t_world_man_start = tristar_geom::Pose::translation(0.004, -0.003, 0.0) * trial.t_world_man_start;
    let again = run_trial(&withheld, &arm, &trial, 0, Method::TriStar, &params).record;
    let q = |r: &tristar_sim::scenario::TrialRecord| r.joint_trajectory.iter().map(|w| w.q.clone()).collect::<Vec<_>>();
    assert_eq!(q(&again), q(&planned), "the plan read the true tool, grasp or start");
    assert_eq!(again.chosen_candidate, planned.chosen_candidate);
    assert_ne!(again.tool_trajectory, planned.tool_trajectory, "the arm executes with the true grasp");
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
