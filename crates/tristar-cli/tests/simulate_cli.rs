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

/// A Star 2 scenario whose substitute meshes live outside the repository, named by their files (the scenario's
/// `objects: files(...)`, relative to the scenario file), each with its sidecar beside it: one pushing trial runs
/// and writes its record.
#[test]
fn a_scenario_names_its_own_meshes_by_file() {
    let dir = scratch("simulate-files");
    let own = dir.join("my_objects");
    std::fs::create_dir_all(&own).unwrap();
    let models = common::repo().join("models/objects");
    for (shipped, mine) in [("butcher_knife_pusher", "my_pusher"), ("octopus", "my_toy")] {
        std::fs::copy(models.join(format!("{shipped}.obj")), own.join(format!("{mine}.obj"))).unwrap();
        let sidecar = std::fs::read_to_string(models.join(format!("{shipped}.ron"))).unwrap();
        let renamed = sidecar.replace(&format!("name: \"{shipped}\""), &format!("name: \"{mine}\""));
        assert_ne!(renamed, sidecar, "the sidecar names its object");
        std::fs::write(own.join(format!("{mine}.ron")), renamed).unwrap();
    }
    let scenario = r#"(
        version: 1,
        name: "my_pusher",
        study: star2,
        tasks: [pushing],
        objects: files(tool: "my_objects/my_pusher.obj", manipulandum: "my_objects/my_toy.obj"),
        perception: [perfect],
        methods: [tri_star],
        trials: 1,
        seed: 7,
    )"#;
    std::fs::write(dir.join("mine.ron"), scenario).unwrap();
    // the models folder (source objects, demonstrations, arms) given by path, a copy outside the source tree
    copy_dir(&common::repo().join("models"), &dir.join("my_models"));
    let (code, out, err) = run_in(&dir, &["simulate", "mine.ron", "--out", "sim", "--models", "my_models"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("| pushing | TriStar | perfect | 100% |"), "{out}");
    let record = dir
        .join("sim/my_pusher")
        .read_dir()
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
        .expect("a trial record");
    let record = std::fs::read_to_string(record).unwrap();
    // paths in a record are relative to the folder that holds the models folder
    assert!(record.contains("\"mesh\":\"my_objects/my_pusher.obj\""), "{record}");
    assert!(record.contains("\"urdf\":\"my_models/robots/"), "{record}");
    // a folder that is not a models folder is bad input, named
    let (code, _, err) = run_in(&dir, &["simulate", "mine.ron", "--out", "sim3", "--models", "my_objects"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("my_objects: not a models folder"), "{err}");
    // a mesh that is not there is bad input, named
    std::fs::write(dir.join("missing.ron"), scenario.replace("my_toy.obj", "nothing.obj")).unwrap();
    let (code, _, err) = run_in(&dir, &["simulate", "missing.ron", "--out", "sim2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nothing"), "{err}");
}

/// Copies the folder `from` into `to`, recursively.
fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() { copy_dir(&path, &target) } else { std::fs::copy(&path, &target).map(|_| ()).unwrap() }
    }
}
