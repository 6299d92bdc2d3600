//! The examples of docs/formats.md parse with the real types: every fenced block whose info string is
//! `ron <kind>` or `json <kind>` is read as that kind's type (blocks marked `abridged` are skipped).

use std::path::Path;

use tristar_robot::Placements;
use tristar_sim::report::{GOLDEN_VERSION, Golden};
use tristar_sim::scanning::study::{SCAN_GOLDEN_VERSION, ScanGolden};
use tristar_sim::scenario::{Objects, RobotSpec, Scenario, Study, TrialRecord};
use tristar_skill::object::ObjectSpec;
use tristar_skill::{Demonstration, TaskConfig};

/// (kind, text) of every tagged block.
fn blocks(doc: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut current: Option<(String, String)> = None;
    for line in doc.lines() {
        if let Some((kind, text)) = &mut current {
            if line.trim_start() == "```" {
                out.push((kind.clone(), std::mem::take(text)));
                current = None;
            } else {
                text.push_str(line);
                text.push('\n');
            }
        } else if let Some(info) = line.trim_start().strip_prefix("```") {
            let mut words = info.split_whitespace();
            let (lang, kind) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
            current = Some((format!("{lang} {kind}"), String::new()));
        }
    }
    out
}

#[test]
fn every_example_of_docs_formats_md_parses() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/formats.md");
    let doc = std::fs::read_to_string(&path).expect("docs/formats.md exists");
    let mut seen = Vec::new();
    for (kind, text) in blocks(&doc) {
        match kind.as_str() {
            "ron scenario" => {
                let s = Scenario::from_ron_str(&text, Path::new("formats.md")).unwrap();
                assert_eq!(s.study, Study::Star2);
                assert_eq!(s.objects, Objects::Substitute { pair: 1 });
                assert!(matches!(s.robot, RobotSpec::Urdf { .. }));
                assert_eq!(s.perception[1].noise(), 0.002);
            }
            "ron scan_scenario" => {
                let s = Scenario::from_ron_str(&text, Path::new("formats.md")).unwrap();
                assert_eq!(s.study, Study::Scan);
                assert_eq!(s.scan.tools, ["gavel", "mallet"]);
            }
            "ron scan_golden" => {
                let g: ScanGolden = ron::from_str(&text).unwrap();
                assert_eq!(g.version, SCAN_GOLDEN_VERSION, "the documented scan golden version is the current one");
                assert_eq!(g.tools[0].chamfer_mm, (0.99, 0.0));
            }
            "ron golden" => {
                let g: Golden = ron::from_str(&text).unwrap();
                assert_eq!(g.version, GOLDEN_VERSION, "the documented golden version is the current one");
                assert_eq!(g.cells[0].metrics["translation_error_cm"], (0.08, 0.07));
            }
            "json record" => {
                let r: TrialRecord = serde_json::from_str(&text).unwrap();
                assert_eq!(r.robot.joint_names.len(), r.joint_trajectory[0].q.len());
                assert_eq!(r.joint_trajectory.len(), r.tool_trajectory.len());
                assert!(r.letter.is_some());
                // What the code writes has the same fields as the documented example.
                let back: serde_json::Value = serde_json::to_value(&r).unwrap();
                let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
                let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
                assert_eq!(keys(&back), keys(&doc));
            }
            "ron demonstration" => {
                let d = Demonstration::from_ron(&text).unwrap();
                assert_eq!(d.keyframes.len(), 3);
            }
            "ron config" => {
                let c = TaskConfig::from_ron(&text).unwrap();
                assert_eq!(c.scale, Some(1.2));
            }
            "ron sidecar" => {
                let s: ObjectSpec = ron::from_str(&text).unwrap();
                assert!(s.feature("tip").is_some());
            }
            "ron placements" => {
                let p = Placements::from_ron_str(&text, "formats.md").unwrap();
                assert_eq!(p.robots[0].name, "ur5e");
            }
            "ron camera" => {
                let c: tristar_percept::camera::Camera = ron::from_str(&text).unwrap();
                assert_eq!(c.version, tristar_percept::camera::CAMERA_VERSION);
                c.validate().unwrap();
            }
            "ron abridged" => continue,
            other if other.starts_with("ron ") || other.starts_with("json ") => {
                panic!("docs/formats.md: a block tagged `{other}` that this test does not know")
            }
            _ => continue,
        }
        seen.push(kind);
    }
    for kind in [
        "ron scenario",
        "ron golden",
        "ron scan_scenario",
        "ron scan_golden",
        "json record",
        "ron demonstration",
        "ron config",
        "ron sidecar",
        "ron placements",
        "ron camera",
    ] {
        assert!(seen.iter().any(|k| k == kind), "no `{kind}` example in docs/formats.md");
    }
}
