//! `tristar fk` / `tristar ik`: outputs and exit codes.

use std::path::PathBuf;
use std::process::Command;

fn urdf(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/robots").join(name).display().to_string()
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tristar")).args(args).output().expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn fk_prints_the_tip_pose() {
    let u = urdf("ur5e.urdf");
    let (code, out, _) =
        run(&["fk", "--urdf", &u, "--base", "base", "--tip", "tool0", "--joints", "0,0,0,0,0,0", "--format", "json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let t: Vec<f64> = serde_json::from_value(v["translation"].clone()).unwrap();
    assert!((t[0] + 0.8172).abs() < 1e-9 && (t[1] + 0.2329).abs() < 1e-9 && (t[2] - 0.0628).abs() < 1e-9);
    let q: Vec<f64> = serde_json::from_value(v["quaternion"].clone()).unwrap();
    assert_eq!(q.len(), 4);
}

#[test]
fn ik_round_trips_and_exit_codes() {
    let u = urdf("baxter_left_arm.urdf");
    let base = ["--urdf", u.as_str(), "--base", "base", "--tip", "left_gripper"];
    let mut fk = vec!["fk"];
    fk.extend(base);
    fk.extend(["--joints", "0.3,-0.5,0.2,1.0,-0.4,0.8,0.1", "--format", "json"]);
    let (code, out, _) = run(&fk);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let t: Vec<f64> = serde_json::from_value(v["translation"].clone()).unwrap();
    let q: Vec<f64> = serde_json::from_value(v["quaternion"].clone()).unwrap();
    let pose = format!("{},{},{},{},{},{},{}", t[0], t[1], t[2], q[0], q[1], q[2], q[3]);
    let mut ik = vec!["ik"];
    ik.extend(base);
    ik.extend(["--pose", pose.as_str(), "--format", "json"]);
    let (code, out, _) = run(&ik);
    assert_eq!(code, 0, "{out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["reachable"], true);
    assert!(v["solutions"][0]["position_error"].as_f64().unwrap() < 1e-6);

    // unreachable: exit 1 with the residual
    let mut far = vec!["ik"];
    far.extend(base);
    far.extend(["--pose", "3,0,0,0,0,0,1", "--format", "json"]);
    let (code, out, _) = run(&far);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["position_error"].as_f64().unwrap() > 1.0);

    // bad input: exit 2 naming it
    let mut bad = vec!["ik"];
    bad.extend(base);
    bad.extend(["--pose", "1,2,3"]);
    let (code, _, err) = run(&bad);
    assert_eq!(code, 2);
    assert!(err.contains("--pose") && err.contains("7 numbers"), "{err}");
    let (code, _, err) = run(&["fk", "--urdf", "/no/such.urdf", "--base", "a", "--tip", "b", "--joints", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("/no/such.urdf"), "{err}");
}

#[test]
fn batch_answers_every_line() {
    let u = urdf("ur5e.urdf");
    let dir = std::env::temp_dir().join(format!("tristar-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("q.jsonl");
    std::fs::write(
        &f,
        "{\"pose\": [-0.5, -0.2, 0.4, 1, 0, 0, 0]}\n# comment\n{\"pose\": [-0.5, -0.2, 0.4, 1, 0, 0, 0], \"seed\": [0, -1, 1, -1, 1, 0]}\n",
    )
    .unwrap();
    let (code, out, _) = run(&[
        "ik",
        "--urdf",
        &u,
        "--base",
        "base",
        "--tip",
        "tool0",
        "--batch",
        f.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2);
    for l in lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["solutions"].as_array().unwrap().len(), 8, "all UR branches");
    }
    std::fs::write(&f, "{\"pose\": [1, 2]}\n").unwrap();
    let (code, _, _) = run(&["ik", "--urdf", &u, "--base", "base", "--tip", "tool0", "--batch", f.to_str().unwrap()]);
    assert_eq!(code, 2);
    let _ = std::fs::remove_dir_all(&dir);
}
