//! Runs every `tristar ...` command of docs/tutorial.md, in order, in a scratch folder: each must exit with 0 and
//! print what its `# expect:` comment says; then the files the tutorial says it writes are read back and checked.

mod common;

use std::collections::BTreeSet;

use common::{repo, run_in, scratch};

/// One command of the tutorial: its arguments (after `tristar`), what stdout must contain, and its line.
struct Step {
    args: Vec<String>,
    expect: Vec<String>,
    line: usize,
}

/// The `tristar` commands in the fenced code blocks of `text`, with `\` continuations joined.
fn steps(text: &str) -> Vec<Step> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut expect = Vec::new();
    let mut pending: Option<(String, usize)> = None;
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with("```") {
            in_block = !in_block;
            expect.clear();
            continue;
        }
        if !in_block {
            continue;
        }
        if let Some((mut cmd, at)) = pending.take() {
            cmd.push(' ');
            cmd.push_str(line.trim_end_matches('\\'));
            if line.ends_with('\\') {
                pending = Some((cmd, at));
            } else {
                out.push(finish(&cmd, std::mem::take(&mut expect), at));
            }
            continue;
        }
        if let Some(e) = line.strip_prefix("# expect:") {
            expect.push(e.trim().to_string());
        } else if let Some(rest) = line.strip_prefix("tristar ") {
            if line.ends_with('\\') {
                pending = Some((rest.trim_end_matches('\\').to_string(), n + 1));
            } else {
                out.push(finish(rest, std::mem::take(&mut expect), n + 1));
            }
        }
    }
    out
}

fn finish(cmd: &str, expect: Vec<String>, line: usize) -> Step {
    assert!(!cmd.contains('"') && !cmd.contains('\''), "tutorial line {line}: quoting is not supported here");
    let cmd = cmd.split(" #").next().unwrap_or(cmd);
    Step { args: cmd.split_whitespace().map(String::from).collect(), expect, line }
}

#[test]
fn every_tutorial_command_runs() {
    let text = std::fs::read_to_string(repo().join("docs/tutorial.md")).expect("docs/tutorial.md");
    let steps = steps(&text);
    let commands: BTreeSet<&str> = steps.iter().map(|s| s.args[0].as_str()).collect();
    for c in ["learn", "apply", "transfer", "substitute", "scan", "segment", "simulate", "fk", "ik", "perceive"] {
        assert!(commands.contains(c), "the tutorial runs no `tristar {c}`");
    }
    let dir = scratch("tutorial");
    for s in &steps {
        let args: Vec<&str> = s.args.iter().map(String::as_str).collect();
        let started = std::time::Instant::now();
        let (code, out, err) = run_in(&dir, &args);
        assert_eq!(
            code,
            0,
            "docs/tutorial.md line {}: tristar {}\nstdout: {out}\nstderr: {err}",
            s.line,
            args.join(" ")
        );
        for e in &s.expect {
            assert!(out.contains(e.as_str()), "docs/tutorial.md line {}: stdout lacks `{e}`:\n{out}", s.line);
        }
        eprintln!("line {}: tristar {} ({:.1} s)", s.line, args[0], started.elapsed().as_secs_f64());
    }

    // What the tutorial says the commands wrote.
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    let skill = tristar_skill::Skill::from_ron(&read("knocking.ron")).expect("a skill");
    assert_eq!(skill.category, tristar_skill::TaskCategory::NonPoseBased);
    assert!(skill.contact_areas.as_ref().is_some_and(|a| !a.tool.is_empty() && !a.manipulandum.is_empty()));

    let cands: serde_json::Value = serde_json::from_str(&read("candidates.json")).expect("JSON");
    let list = cands["candidates"].as_array().expect("a candidate list");
    assert_eq!(list.len(), 60);
    for c in list {
        let w = c["waypoints"].as_array().expect("waypoints");
        assert!(w.iter().any(|w| w["component"] == "functional"));
        assert!(w.iter().all(|w| w["pose"].as_array().is_some_and(|p| p.len() == 7)));
    }

    let scanned = tristar_percept::io::read_mesh(dir.join("gavel_scan.obj")).expect("the scanned gavel");
    assert!(scanned.faces().len() > 1000 && scanned.volume() > 0.0);

    let csv = read("knocking_ur5e.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let joints = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint"];
    assert_eq!(&header[..3], &["step", "component", "waypoint"]);
    assert_eq!(&header[3..8], &joints);
    assert_eq!(header.len(), 3 + 6 + 7);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 100 && rows.iter().all(|r| r.len() == header.len()));
    assert!(rows.iter().any(|r| r[1] == "functional"));
    // The tutorial's fk/ik step quotes the first row, rounded.
    let first: Vec<f64> = rows[0][3..9].iter().map(|v| v.parse().unwrap()).collect();
    let quoted = [-0.0951, -1.2486, 1.4595, 1.3715, 1.5883, 1.2351];
    assert!(
        first.iter().zip(quoted).all(|(a, b)| (a - b).abs() < 1e-3),
        "the tutorial quotes {quoted:?} as the first row, which is now {first:?}"
    );

    // The JointTrajectory: the same configurations as the CSV, timed within the UR5e's URDF velocity limits and the
    // default 1.4 rad/s² (velocities by finite differences over each step, accelerations as written), at rest at
    // both ends.
    let jt: serde_json::Value = serde_yaml_ng::from_str(&read("knocking_ur5e.yaml")).expect("YAML");
    let chain = tristar_robot::Chain::from_urdf_file(repo().join("models/robots/ur5e.urdf"), "base_link", "tool0")
        .expect("the UR5e");
    let names: Vec<&str> = jt["joint_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    assert_eq!(names, chain.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>());
    let points = jt["points"].as_array().expect("points");
    assert!(
        points.len() + 2 >= rows.len() && points.len() <= rows.len(),
        "{} points, {} rows",
        points.len(),
        rows.len()
    );
    let numbers =
        |v: &serde_json::Value| -> Vec<f64> { v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let time = |p: &serde_json::Value| {
        p["time_from_start"]["sec"].as_f64().unwrap() + 1e-9 * p["time_from_start"]["nanosec"].as_f64().unwrap()
    };
    for w in points.windows(2) {
        let dt = time(&w[1]) - time(&w[0]);
        assert!(dt > 0.0, "time goes forward");
        for ((a, b), j) in numbers(&w[0]["positions"]).iter().zip(numbers(&w[1]["positions"])).zip(chain.joints()) {
            assert!((b - a).abs() / dt <= j.velocity * (1.0 + 1e-6) + 1e-6, "{}: {} rad/s", j.name, (b - a).abs() / dt);
        }
    }
    for p in points {
        assert!(numbers(&p["accelerations"]).iter().all(|a| a.abs() <= 1.4 * (1.0 + 1e-6)));
        for (v, j) in numbers(&p["velocities"]).iter().zip(chain.joints()) {
            assert!(v.abs() <= j.velocity * (1.0 + 1e-6));
        }
    }
    assert!(
        numbers(&points[0]["velocities"])
            .iter()
            .chain(&numbers(&points[points.len() - 1]["velocities"]))
            .all(|v| *v == 0.0)
    );

    let push: serde_json::Value = serde_json::from_str(&read("pushing_ur5e.json")).expect("JSON");
    let exec = &push["execution"];
    assert_eq!(exec["joint_names"].as_array().map(Vec::len), Some(6));
    assert_eq!(exec["status"], "full");
    assert!(exec["trajectory"].as_array().is_some_and(|t| t.len() > 100));

    let baxter = read("baxter/knocking.csv");
    assert!(
        baxter.lines().next().is_some_and(|h| h.contains("left_s0") && h.contains("left_w2")),
        "{}",
        &baxter[..200]
    );

    let svg = read("mallet.svg");
    assert!(svg.starts_with("<svg") && svg.contains("#d62728") && svg.trim_end().ends_with("</svg>"));
    let sub: tristar_skill::Substitution = ron::from_str(&read("mallet.ron")).expect("a substitution");
    assert!(sub.contact_areas.as_ref().is_some_and(|a| !a.tool.is_empty()));

    // `simulate` wrote one record per trial, which replays: joint names match every configuration, and the tool
    // trajectory has a pose per configuration.
    for f in ["pushing_perfect_tristar_00.json", "pushing_perfect_baseline_00.json"] {
        let rec: tristar_sim::scenario::TrialRecord =
            serde_json::from_str(&read(&format!("trials/pushing_one_trial/{f}"))).expect("a trial record");
        assert_eq!(rec.joint_trajectory.len(), rec.tool_trajectory.len());
        assert!(rec.joint_trajectory.iter().all(|w| w.q.len() == rec.robot.joint_names.len()));
    }
    let urdf_rec: tristar_sim::scenario::TrialRecord =
        serde_json::from_str(&read("ur5e_urdf/pushing_one_trial/pushing_perfect_tristar_00.json")).expect("a record");
    assert_eq!(urdf_rec.robot.name, "ur5e", "the URDF's file stem names the arm");
    assert!(urdf_rec.outcome.is_some_and(|o| o.success));

    // `perceive` found the block where fixtures/configs/knocking.ron puts it (the views were rendered there)
    let scene: tristar_percept::scene::SceneObjects = ron::from_str(&read("scene.ron")).expect("a scene");
    assert_eq!(scene.objects.len(), 2);
    let seen = tristar_skill::TaskConfig::from_ron(&read("seen_knocking.ron")).expect("a task configuration");
    let truth = tristar_skill::TaskConfig::from_ron(&read("fixtures/configs/knocking.ron")).expect("the configuration");
    let off = seen.t_world_man_start.translation.vector - truth.t_world_man_start.translation.vector;
    assert!(off.norm() < 0.005, "the perceived block is {:.1} mm off", off.norm() * 1e3);
    assert!(read("scene.svg").contains("block"));

    let mesh = tristar_percept::io::read_mesh(dir.join("mallet_segments.ply")).expect("the labelled PLY reads back");
    assert_eq!(mesh.faces().len(), 670);
    let ply = read("mallet_segments.ply");
    let body = ply.split("end_header\n").nth(1).expect("a PLY body");
    let labels: BTreeSet<u32> =
        body.lines().skip(mesh.vertices().len()).map(|l| l.split(' ').nth(4).unwrap().parse().unwrap()).collect();
    assert_eq!(labels, (0..2).collect());
    assert_eq!(read("mallet_sdf.txt").lines().count(), 670);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_extractor_joins_continuations_and_keeps_expectations() {
    let md = "text\n```sh\n# expect: a b\ntristar learn x \\\n  -o y\nnot a command\n```\n# expect: z\ntristar fk\n";
    let s = steps(md);
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].args, ["learn", "x", "-o", "y"]);
    assert_eq!(s[0].expect, ["a b"]);
    assert_eq!(s[0].line, 4);
}
