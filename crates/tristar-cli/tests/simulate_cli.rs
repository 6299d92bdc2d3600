//! `tristar simulate`: its exit codes on bad input (2) and on an arm that cannot work at the table (1). The run
//! that succeeds is in the tutorial (tests/tutorial.rs).

mod common;

use common::{run_in, scratch};

const SCENARIO: &str = "fixtures/tutorial/pushing_one_trial.ron";

#[test]
fn bad_input_exits_2_and_names_what_is_wrong() {
    let dir = scratch("simulate-bad");
    let (code, _, err) = run_in(&dir, &["simulate", "no_such_scenario.ron"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no_such_scenario.ron"), "{err}");

    let (code, _, err) = run_in(&dir, &["simulate", SCENARIO, "--trials", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--trials"), "{err}");

    let urdf = ["--robot", "models/robots/ur5e.urdf", "--base", "base_link", "--tip", "no_such_link"];
    let (code, _, err) = run_in(&dir, &[&["simulate", SCENARIO][..], &urdf].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no_such_link"), "{err}");

    let bad_pose =
        ["--robot", "models/robots/ur5e.urdf", "--base", "base_link", "--tip", "tool0", "--base-pose", "1,2,3"];
    let (code, _, err) = run_in(&dir, &[&["simulate", SCENARIO][..], &bad_pose].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--base-pose") && err.contains("7 numbers x,y,z,qx,qy,qz,qw"), "{err}");
    assert!(!dir.join("tristar-simulate").exists(), "nothing is written on bad input");
}

#[test]
fn an_arm_standing_out_of_reach_exits_1() {
    let dir = scratch("simulate-far");
    let far =
        ["--robot", "models/robots/ur5e.urdf", "--base", "base_link", "--tip", "tool0", "--base-pose", "5,0,0,0,0,0,1"];
    let (code, _, err) = run_in(&dir, &[&["simulate", SCENARIO][..], &far].concat());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not executable") && err.contains("home"), "{err}");
}
