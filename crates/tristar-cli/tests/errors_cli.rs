//! Error paths of the commands: bad input exits 2 and names the file or flag, a request the arm cannot carry out
//! exits 1 with the reason, and no output file is left behind (or overwritten) on error.

mod common;

use std::path::Path;

use common::{run_in, scratch};

/// Runs `tristar args` in `dir` and checks that it exits with `code` and that stderr names every one of `needles`
/// (the file, the flag, the reason); returns stderr.
#[track_caller]
fn exits(dir: &Path, args: &[&str], code: i32, needles: &[&str]) -> String {
    let (c, out, e) = run_in(dir, args);
    assert_eq!(c, code, "`tristar {}`: stdout {out}\nstderr {e}", args.join(" "));
    for n in needles {
        assert!(e.contains(n), "`tristar {}`: stderr does not name {n:?}: {e}", args.join(" "));
    }
    e
}

/// Bad input: exit 2, and stderr names every one of `needles`.
#[track_caller]
fn bad(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    exits(dir, args, 2, needles)
}

/// Learns the knocking skill (with meshes) and pushing (without) into `dir`.
fn skills(dir: &Path) {
    let (c, _, e) = run_in(
        dir,
        &[
            "learn",
            "models/demos/knocking",
            "-o",
            "knocking.ron",
            "--tool",
            "models/objects/gavel.obj",
            "--manipulandum",
            "models/objects/gavel_target.obj",
        ],
    );
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = run_in(dir, &["learn", "models/demos/pushing", "-o", "pushing.ron"]);
    assert_eq!(c, 0, "{e}");
}

/// The knocking configuration moved `dx` metres along x.
fn moved_config(dir: &Path, name: &str, dx: f64) {
    let text = std::fs::read_to_string(dir.join("fixtures/configs/knocking.ron")).unwrap();
    let config = tristar_skill::TaskConfig::from_ron(&text).unwrap();
    let mut c = config.clone();
    c.t_world_man_start.translation.vector.x += dx;
    c.t_world_man_goal = c.t_world_man_start;
    std::fs::write(dir.join(name), c.to_ron().unwrap()).unwrap();
}

#[test]
fn learn_names_the_bad_file_and_writes_nothing() {
    let dir = scratch("learn-errors");
    bad(&dir, &["learn", "no/such/folder", "-o", "s.ron"], &["no/such/folder"]);

    let demos = dir.join("demos");
    std::fs::create_dir(&demos).unwrap();
    for i in 0..5 {
        let f = format!("demo_{i:02}.ron");
        std::fs::copy(dir.join("models/demos/knocking").join(&f), demos.join(&f)).unwrap();
    }
    std::fs::write(demos.join("demo_99.ron"), "(version: 1, task: \"knocking\", tool: 3)").unwrap();
    bad(&dir, &["learn", "demos", "-o", "s.ron"], &["demo_99.ron"]);
    assert!(!dir.join("s.ron").exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3, "no temporary file is left: fixtures, models, demos");

    bad(
        &dir,
        &["learn", "models/demos/knocking", "-o", "s.ron", "--tool", "missing.obj", "--manipulandum", "x.obj"],
        &["--tool", "missing.obj"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn apply_and_transfer_exit_codes() {
    let dir = scratch("apply-errors");
    skills(&dir);
    // A bad configuration: named, exit 2.
    std::fs::write(dir.join("bad.ron"), "(version: 7, t_world_man_start: ())").unwrap();
    bad(&dir, &["apply", "knocking.ron", "--config", "bad.ron"], &["bad.ron", "version 7"]);
    bad(&dir, &["apply", "missing_skill.ron", "--config", "fixtures/configs/knocking.ron"], &["missing_skill.ron"]);
    // A skill file that is not one.
    bad(&dir, &["apply", "bad.ron", "--config", "fixtures/configs/knocking.ron"], &["bad.ron"]);
    bad(
        &dir,
        &["apply", "knocking.ron", "--config", "fixtures/configs/knocking.ron", "--robot-name", "r2d2"],
        &["--robot-name", "ur5e"],
    );
    bad(
        &dir,
        &[
            "apply",
            "knocking.ron",
            "--config",
            "fixtures/configs/knocking.ron",
            "--robot-name",
            "ur5e",
            "--grasp",
            "0,0,x",
        ],
        &["--grasp"],
    );

    // The block 3 m away: no candidate is executable on the UR5e: exit 1 with the reason, and the existing output
    // file is left as it was.
    moved_config(&dir, "far.ron", 3.0);
    std::fs::write(dir.join("out.csv"), "before").unwrap();
    let far = ["apply", "knocking.ron", "--config", "far.ron", "--robot-name", "ur5e", "--range-step", "30"];
    let (c, out, e) = run_in(&dir, &[&far[..], &["-o", "out.csv"]].concat());
    assert_eq!(c, 1, "{out}{e}");
    assert!(e.contains("ur5e aborts") && e.contains("unreachable"), "{e}");
    assert_eq!(std::fs::read_to_string(dir.join("out.csv")).unwrap(), "before");
    // Without an arm the same configuration is fine: the skill applies anywhere.
    let (c, out, _) = run_in(&dir, &["apply", "knocking.ron", "--config", "far.ron", "--range-step", "30"]);
    assert_eq!(c, 0);
    assert!(out.contains("candidate tool trajectories"), "{out}");

    // transfer: one configuration executes, the other aborts: exit 1, both reported.
    let (c, out, e) = run_in(
        &dir,
        &[
            "transfer",
            "knocking.ron",
            "--robot-name",
            "ur5e",
            "--config",
            "fixtures/configs/knocking.ron",
            "--config",
            "far.ron",
            "--range-step",
            "30",
            "--format",
            "json",
        ],
    );
    assert_eq!(c, 1, "{out}{e}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let status: Vec<&str> = v["configs"].as_array().unwrap().iter().map(|c| c["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["full", "aborted"]);
    assert_eq!(v["joint_names"].as_array().unwrap().len(), 6);
    // A bad file among them is reported before anything is planned.
    bad(
        &dir,
        &["transfer", "knocking.ron", "--robot-name", "ur5e", "--config", "far.ron", "--config", "bad.ron"],
        &["bad.ron"],
    );
    // A configuration the task cannot take (circles for knocking) is found before any trajectory is written.
    bad(
        &dir,
        &[
            "transfer",
            "knocking.ron",
            "--robot-name",
            "ur5e",
            "--config",
            "fixtures/configs/knocking.ron",
            "--config",
            "fixtures/configs/stirring.ron",
            "--out-dir",
            "out",
            "--range-step",
            "30",
        ],
        &["stirring.ron", "circles"],
    );
    assert!(std::fs::read_dir(dir.join("out")).map(|d| d.count() == 0).unwrap_or(true), "no trajectory was written");
    bad(&dir, &["transfer", "knocking.ron", "--config", "far.ron"], &["--robot-name"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_urdf_arm_runs_the_same_path_as_a_shipped_one() {
    let dir = scratch("urdf-arm");
    skills(&dir);
    let common = ["apply", "pushing.ron", "--config", "fixtures/configs/pushing.ron", "--format", "json"];
    let grasp = ["--grasp", "0,0,0.15,0,0,0,1"];
    let urdf = [
        "--robot",
        "models/robots/ur5e.urdf",
        "--base",
        "base_link",
        "--tip",
        "tool0",
        "--base-pose",
        "-0.45,0,0,0,0,0,1",
    ];
    let (c1, a, e) = run_in(&dir, &[&common[..], &urdf, &grasp].concat());
    assert_eq!(c1, 0, "{e}");
    let (c2, b, e) = run_in(&dir, &[&common[..], &["--robot-name", "ur5e"], &grasp].concat());
    assert_eq!(c2, 0, "{e}");
    let (a, b): (serde_json::Value, serde_json::Value) =
        (serde_json::from_str(&a).unwrap(), serde_json::from_str(&b).unwrap());
    // The same chain at the same base pose: the same joint trajectory (the name differs: the URDF's robot name).
    assert_eq!(a["execution"]["trajectory"], b["execution"]["trajectory"]);
    assert_eq!(a["execution"]["robot"], "ur5e");
    // One base-pose format for every command, x,y,z,qx,qy,qz,qw: six numbers (x,y,z,roll,pitch,yaw) are refused by
    // apply, transfer and simulate alike, naming the format.
    let urdf6 = [&urdf[..7], &["-0.45,0,0,0,0,0"]].concat();
    let six = ["--base-pose", "got 6", "roll, pitch, yaw are not read"];
    bad(&dir, &[&common[..], &urdf6, &grasp].concat(), &six);
    bad(&dir, &[&["transfer", "pushing.ron", "--config", "fixtures/configs/pushing.ron"][..], &urdf6].concat(), &six);
    bad(&dir, &[&["simulate", "fixtures/tutorial/pushing_one_trial.ron"][..], &urdf6].concat(), &six);
    // --robot without --base is a usage error (clap's exit code 2).
    bad(&dir, &[&common[..], &["--robot", "models/robots/ur5e.urdf"]].concat(), &["--base"]);
    // A bad URDF is named.
    std::fs::write(dir.join("broken.urdf"), "<robot name=\"x\"><link name=\"a\"/>").unwrap();
    bad(
        &dir,
        &[&common[..], &["--robot", "broken.urdf", "--base", "a", "--tip", "b"], &grasp].concat(),
        &["broken.urdf"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn substitute_and_segment_errors() {
    let dir = scratch("substitute-errors");
    skills(&dir);
    bad(
        &dir,
        &[
            "substitute",
            "--skill",
            "pushing.ron",
            "--tool",
            "models/objects/rake.obj",
            "--manipulandum",
            "models/objects/dice.obj",
        ],
        &["pushing.ron", "geometry"],
    );
    bad(
        &dir,
        &[
            "substitute",
            "--skill",
            "knocking.ron",
            "--tool",
            "nothing.obj",
            "--manipulandum",
            "models/objects/dice.obj",
        ],
        &["--tool", "nothing.obj"],
    );
    bad(
        &dir,
        &[
            "substitute",
            "--skill",
            "knocking.ron",
            "--tool",
            "models/objects/mallet.obj",
            "--manipulandum",
            "models/objects/wood_block.obj",
            "--segment",
            "3",
        ],
        &["--segment"],
    );

    std::fs::write(dir.join("junk.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    bad(&dir, &["segment", "junk.obj", "--k", "2", "--lambda", "0.3", "-o", "junk.ply"], &["junk.obj"]);
    assert!(!dir.join("junk.ply").exists());
    bad(&dir, &["segment", "models/objects/gavel.obj", "--k", "2", "--lambda", "1.5"], &["--lambda"]);
    bad(&dir, &["segment", "models/objects/gavel.obj"], &["--sweep"]);
    bad(&dir, &["segment", "models/objects/gavel.obj", "--sweep", "--k-range", "4,2"], &["--k-range"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn negative_numbers_read_as_values() {
    let dir = scratch("negative");
    let (c, out, e) = run_in(
        &dir,
        &[
            "fk",
            "--urdf",
            "models/robots/ur5e.urdf",
            "--base",
            "base",
            "--tip",
            "tool0",
            "--joints",
            "-1.57,0,1.2,-0.5,-1.5,-3",
        ],
    );
    assert_eq!(c, 0, "{e}");
    assert_eq!(out.split_whitespace().count(), 7);
    bad(
        &dir,
        &["fk", "--urdf", "models/robots/ur5e.urdf", "--base", "base", "--tip", "tool0", "--joints", "-1.57,zero,1.2"],
        &["--joints", "item 2"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The arms stand at the table with their collision model: a plan that would drive the arm through the table top
/// is refused (exit 1) with the link named, for a shipped arm and for a URDF arm whose collision geometry is meshes
/// only (its links' skeletons are checked), and nothing is written.
#[test]
fn a_plan_through_the_table_is_refused_with_the_link_named() {
    let dir = scratch("through-the-table");
    skills(&dir);
    // Holding the pusher upside down (the grasp turned half a turn about x) puts the flange 4 cm above the table
    // at the stroke, facing up: every IK branch has the forearm or upper arm under the table top.
    let upside_down = ["--grasp", "0,0,0.15,1,0,0,0"];
    let common = ["apply", "pushing.ron", "--config", "fixtures/configs/pushing.ron", "-o", "out.csv"];
    let e = exits(&dir, &[&common[..], &["--robot-name", "ur5e"], &upside_down].concat(), 1, &["into the table"]);
    assert!(
        ["upper_arm_link", "forearm_link", "wrist_1_link"].iter().any(|l| e.contains(&format!("link `{l}`"))),
        "{e}"
    );
    assert!(!dir.join("out.csv").exists(), "no trajectory was written");
    // the same arm from a URDF whose collision shapes are meshes only
    let text = std::fs::read_to_string(dir.join("models/robots/ur5e.urdf")).unwrap();
    let mut bare = String::new();
    let mut rest = text.as_str();
    while let Some(a) = rest.find("<collision>") {
        bare.push_str(&rest[..a]);
        rest = &rest[rest[a..].find("</collision>").unwrap() + a + "</collision>".len()..];
        bare.push_str(r#"<collision><geometry><mesh filename="package://ur/link.stl"/></geometry></collision>"#);
    }
    bare.push_str(rest);
    std::fs::write(dir.join("bare.urdf"), bare).unwrap();
    let urdf = ["--robot", "bare.urdf", "--base", "base_link", "--tip", "tool0", "--base-pose", "-0.45,0,0,0,0,0,1"];
    let e = exits(&dir, &[&common[..], &urdf, &upside_down].concat(), 1, &["into the table", "link `"]);
    assert!(!dir.join("out.csv").exists(), "{e}");
    // held the right way up, both arms run the stroke
    let upright = ["--grasp", "0,0,0.15,0,0,0,1"];
    for arm in [&["--robot-name", "ur5e"][..], &urdf] {
        let (c, out, e) = run_in(&dir, &[&common[..], arm, &upright].concat());
        assert_eq!(c, 0, "{out}\n{e}");
        assert!(out.contains("1 of 1 candidates executable"), "{out}");
        std::fs::remove_file(dir.join("out.csv")).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}
