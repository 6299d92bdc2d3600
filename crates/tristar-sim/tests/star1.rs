//! A reduced Star 1 regression: one trial of three tasks end to end (learn from the committed demonstrations, apply
//! at a new configuration with another grasp, plan and execute on the UR5e, score), TRI-STAR against the baseline.
//! The full matrix is `cargo xtask scenarios`.

use tristar_sim::Task;
use tristar_sim::scenario::{Method, ScenarioParams, TaskRun, TaskSetup, run_trial, shipped_arm, trials};

fn one(task: Task, method: Method) -> tristar_sim::scenario::TrialResult {
    let arm = shipped_arm(&shipped(), "ur5e").expect("the shipped UR5e loads and reaches its home pose");
    let setup = TaskSetup::learn(&shipped(), task).expect("the task learns from the committed demonstrations");
    let params = ScenarioParams { trials: 1, ..ScenarioParams::default() };
    let run = TaskRun::source(&setup);
    let trial = &trials(&run, &params)[0];
    run_trial(&run, &arm, trial, 0, method, &params).result
}

#[test]
fn pushing_reaches_the_goal_and_the_replay_does_not() {
    let ours = one(Task::Pushing, Method::TriStar);
    let o = ours.outcome.as_ref().unwrap_or_else(|| panic!("aborted: {:?}", ours.aborted));
    assert!(o.success, "{o:?}");
    assert!(o.metric("translation_error_cm").expect("pushed") < 0.5, "{o:?}");
    let base = one(Task::Pushing, Method::Baseline);
    let b = base.outcome.as_ref().expect("the replay executes");
    assert!(b.metric("translation_error_cm").unwrap_or(f64::INFINITY) > 1.0, "{b:?}");
}

#[test]
fn writing_traces_the_letter_at_the_asked_scale_and_rotation() {
    let ours = one(Task::Writing, Method::TriStar);
    let o = ours.outcome.as_ref().unwrap_or_else(|| panic!("aborted: {:?}", ours.aborted));
    assert!(o.success, "{o:?}");
    assert!(o.metric("mean_deviation_mm").expect("on the board") < 1.0, "{o:?}");
    let base = one(Task::Writing, Method::Baseline);
    assert!(!base.outcome.as_ref().expect("the replay executes").success);
}

#[test]
fn screw_driving_seats_the_blade_and_drives_to_depth() {
    let ours = one(Task::ScrewDriving, Method::TriStar);
    let o = ours.outcome.as_ref().unwrap_or_else(|| panic!("aborted: {:?}", ours.aborted));
    assert!(o.success, "{o:?}");
    assert!(o.metric("depth_error_mm").expect("seated") < 1.0, "{o:?}");
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
