//! What a trial record keeps of the grasp: the one the tool was held at and the one the robot believed and planned
//! with, which differ by the trial's grasp perception error.

use std::path::PathBuf;

use tristar_sim::Task;
use tristar_sim::scenario::{GraspError, Perception, Scenario, run_scenarios};

#[test]
fn a_record_keeps_the_believed_grasp_beside_the_true_one() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios/noise_sweep.ron");
    let mut s = Scenario::from_file(&path).unwrap();
    s.tasks = vec![Task::Knocking];
    s.trials = 1;
    s.perception =
        vec![Perception::Sensors { noise: 0.0, grasp_error: GraspError { translation: 0.003, rotation_deg: 3.0 } }];
    let results = run_scenarios(&shipped(), &[s], &|_| {}).unwrap();
    let trial = &results[0].conditions[0].trials[0];
    let held = trial.record.t_ee_tool.to_pose();
    let believed = trial.record.t_ee_tool_believed.as_ref().expect("the believed grasp is recorded").to_pose();
    // The belief is the true grasp moved by exactly the error: 3 mm and 3°.
    let delta = held.inverse() * believed;
    assert!((delta.translation.vector.norm() - 0.003).abs() < 1e-9, "{delta}");
    assert!((delta.rotation.angle().to_degrees() - 3.0).abs() < 1e-6, "{delta}");
    // Old records without it still read.
    let mut json: serde_json::Value = serde_json::to_value(&trial.record).unwrap();
    json.as_object_mut().unwrap().remove("t_ee_tool_believed");
    let old: tristar_sim::scenario::TrialRecord = serde_json::from_value(json).unwrap();
    assert!(old.t_ee_tool_believed.is_none());
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
