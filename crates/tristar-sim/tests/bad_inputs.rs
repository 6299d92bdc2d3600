//! The bad-input catalogue (issue 9): every entry of `fixtures/bad/manifest.ron` through the library.
//!
//! Each entry is read by the library call that reads its format (and, when that succeeds, carried on to the next
//! stage a user would run: learn a demonstration set, apply a skill or a task configuration and plan it on the
//! UR5e, sample and segment a mesh, run FK on a URDF chain). An entry that expects an error must produce exactly
//! that typed variant, with the message fragment in its `Display`; an entry that "works anyway" must come through
//! every stage. No entry may panic (each runs under `catch_unwind`, so one panic does not hide the others).
//! The CLI side of the same manifest is `crates/tristar-cli/tests/bad_inputs_cli.rs`.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Debug;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nalgebra::Matrix6xX;
use tristar_geom::Pose;
use tristar_percept::{io, sampling, segmentation};
use tristar_robot::Arm;
use tristar_robot::{Chain, ExecutionOptions, JacobianFrame, Placements, plan_execution};
use tristar_sim::scenario::{Scenario, arm_from_spec, shipped_arm, tool_model};
use tristar_skill::{ApplyParams, Demonstration, LearnParams, Skill, TaskConfig};

#[path = "../../../fixtures/bad/manifest.rs"]
mod manifest;
use manifest::{Entry, Expect, Format, bad_dir, manifest};

/// What reading an entry came to: `Ok` with a note of what was done, or the error as `Type::Variant` and its
/// message.
type Outcome = Result<String, (String, String)>;

fn typed<E: Debug + std::fmt::Display>(ty: &str) -> impl Fn(E) -> (String, String) + '_ {
    move |e: E| {
        let debug = format!("{e:?}");
        let variant: String = debug.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        (format!("{ty}::{variant}"), e.to_string())
    }
}

fn read_demo_set(dir: &Path) -> Result<Vec<Demonstration>, (String, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("the demonstration directory exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).expect("the demonstration file is readable");
            Demonstration::from_ron(&text).map_err(typed("FormatError"))
        })
        .collect()
}

fn learn_dir(dir: &Path) -> Result<Skill, (String, String)> {
    let demos = read_demo_set(dir)?;
    Skill::learn(&demos, None, &LearnParams::default()).map_err(typed("LearnError"))
}

/// The skill the skill and task entries are applied with: the one learned from `demos/control`.
fn control_skill() -> &'static Skill {
    static SKILL: OnceLock<Skill> = OnceLock::new();
    SKILL.get_or_init(|| learn_dir(&bad_dir().join("demos/control")).expect("the control set learns"))
}

fn read_config(path: &Path) -> Result<TaskConfig, (String, String)> {
    let text = std::fs::read_to_string(path).expect("the configuration file is readable");
    TaskConfig::from_ron(&text).map_err(typed("FormatError"))
}

/// The UR5e at its place at the table as the scenarios and the CLI stand it there
/// ([`shipped_arm`]: link capsules, self-collision and the table top), with the execution options for the
/// control set's tool, the gavel ([`Arm::execution_options`]: the gavel's mesh checked against the table too).
fn ur5e() -> &'static (Arm, ExecutionOptions) {
    static ROBOT: OnceLock<(Arm, ExecutionOptions)> = OnceLock::new();
    ROBOT.get_or_init(|| {
        let arm = shipped_arm(&shipped(), "ur5e").expect("the shipped UR5e");
        assert!(arm.robot.collision.is_some(), "the scenario arm has its collision model");
        let gavel = shipped().object(&control_skill().tool).expect("the control set's tool");
        let options =
            arm.execution_options(&tool_model(&gavel, control_skill().kept_tool_line(&gavel.spec.handle_line())));
        (arm, options)
    })
}

/// Applies `skill` to `config` and plans the candidates on the UR5e holding the tool 12 cm out of the flange.
fn apply_and_plan(skill: &Skill, config: &TaskConfig) -> Outcome {
    let cands = skill.apply(config, &ApplyParams::default()).map_err(typed("ApplyError"))?;
    let trajectories: Vec<_> = cands.into_iter().map(|c| c.trajectory).collect();
    let (arm, options) = ur5e();
    let grasp = Pose::translation(0.0, 0.0, 0.12);
    let plan =
        plan_execution(&arm.robot, &trajectories, &grasp, &arm.q_home, options).map_err(typed("ExecutionError"))?;
    Ok(format!("planned candidate {} of {}, {} waypoints", plan.candidate, trajectories.len(), plan.waypoints.len()))
}

fn run_entry(e: &Entry) -> Outcome {
    let path = bad_dir().join(&e.file);
    match &e.format {
        Format::DemoSet => {
            let skill = learn_dir(&path)?;
            Ok(format!("learned a {:?} skill", skill.category))
        }
        Format::Skill => {
            let text = std::fs::read_to_string(&path).expect("the skill file is readable");
            let skill = Skill::from_ron(&text).map_err(typed("FormatError"))?;
            let config = read_config(&bad_dir().join("tasks/control.ron")).expect("the control configuration reads");
            apply_and_plan(&skill, &config)
        }
        Format::TaskConfig => {
            let config = read_config(&path)?;
            apply_and_plan(control_skill(), &config)
        }
        Format::Mesh => {
            let mesh = io::read_mesh(&path).map_err(typed("PerceptError"))?;
            let cloud = sampling::sample_uniform(&mesh, 500, 7).map_err(typed("PerceptError"))?;
            assert!(
                cloud.points().iter().all(|p| p.coords.iter().all(|x| x.is_finite())),
                "{}: finite samples",
                e.file
            );
            let seg = segmentation::segment(&mesh, 2, 0.3, &segmentation::SegmentParams::default())
                .map_err(typed("PerceptError"))?;
            assert_eq!(seg.labels.len(), mesh.faces().len());
            Ok(format!("read {} faces, sampled 500 points, {} segment(s)", mesh.faces().len(), seg.count))
        }
        Format::Urdf { base, tip } => {
            let chain = Chain::from_urdf_file(&path, base, tip).map_err(typed("ModelError"))?;
            let q = vec![0.1; chain.dof()];
            let pose = chain.fk(&q).map_err(typed("KinematicsError"))?;
            let mut j = Matrix6xX::zeros(chain.dof());
            chain.jacobian_into(&q, JacobianFrame::WorldAligned, &mut j).map_err(typed("KinematicsError"))?;
            assert!(pose.translation.vector.iter().all(|x| x.is_finite()));
            Ok(format!("a chain of {} joints", chain.dof()))
        }
        Format::Placements => {
            let placements = Placements::from_file(&path).map_err(typed("PlacementError"))?;
            let dir = path.parent().expect("a file has a folder");
            for r in &placements.robots {
                placements.load_chain(&r.name, dir).map_err(typed("PlacementError"))?;
            }
            Ok(format!("{} robot(s) loaded", placements.robots.len()))
        }
        Format::Scenario => {
            // what `tristar simulate` does before it runs a trial: read the file, load the arm and every task's
            // objects (running the trials is the CLI test's part, on the control scenario)
            let s = Scenario::from_file(&path).map_err(typed("SpecError"))?;
            arm_from_spec(&shipped(), &s.robot).map_err(typed("ScenarioError"))?;
            for &task in &s.tasks {
                s.objects_for(&shipped(), task).map_err(typed("SpecError"))?;
            }
            Ok(format!("{} task(s), arm and objects loaded", s.tasks.len()))
        }
    }
}

#[test]
fn every_bad_input_gets_its_typed_error_or_works_anyway() {
    let manifest = manifest();
    assert!(manifest.entries.len() >= 50, "the catalogue holds at least 50 inputs, got {}", manifest.entries.len());
    let mut failures = Vec::new();
    for e in &manifest.entries {
        let got = match catch_unwind(AssertUnwindSafe(|| run_entry(e))) {
            Ok(r) => r,
            Err(p) => {
                let msg =
                    p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
                failures.push(format!("{} ({}): PANIC {msg:?}", e.file, e.what));
                continue;
            }
        };
        match (&e.expect, got) {
            (Expect::Error { kind, message }, Err((k, m))) => {
                eprintln!("{}: {k}: {m}", e.file);
                if &k != kind || !m.contains(message.as_str()) {
                    failures.push(format!("{}: expected {kind} containing {message:?}, got {k}: {m}", e.file));
                }
            }
            (Expect::Error { kind, message }, Ok(note)) => {
                failures.push(format!("{}: expected {kind} ({message:?}) but it worked: {note}", e.file));
            }
            (Expect::WorksAnyway { .. }, Err((k, m))) => {
                failures.push(format!("{}: expected to work anyway, got {k}: {m}", e.file));
            }
            (Expect::Undetected { why }, Ok(note)) => eprintln!("{}: NOT DETECTED ({why}): {note}", e.file),
            (Expect::Undetected { .. }, Err((k, m))) => {
                failures.push(format!("{}: now detected ({k}: {m}): make it an Error entry", e.file));
            }
            (Expect::WorksAnyway { why }, Ok(note)) => {
                assert!(!why.is_empty(), "{}: a works-anyway entry says why", e.file);
                eprintln!("{}: works anyway ({note})", e.file);
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} entries failed:\n{}",
        failures.len(),
        manifest.entries.len(),
        failures.join("\n")
    );
}

/// Every input under fixtures/bad/ is in the manifest and every manifest entry exists, so that the README table
/// (written from the same list by generate.py) says what each file is for.
#[test]
fn the_manifest_covers_every_file() {
    let manifest = manifest();
    let listed: BTreeSet<String> = manifest.entries.iter().map(|e| e.file.clone()).collect();
    assert_eq!(listed.len(), manifest.entries.len(), "no file is listed twice");
    let mut on_disk = BTreeSet::new();
    for top in ["demos", "skills", "tasks", "meshes", "urdf", "placements", "scenarios"] {
        for f in std::fs::read_dir(bad_dir().join(top)).expect("the folder exists") {
            let p = f.expect("an entry").path();
            let rel = format!("{top}/{}", p.file_name().expect("a name").to_string_lossy());
            on_disk.insert(rel);
        }
    }
    let missing: Vec<_> = on_disk.difference(&listed).collect();
    let extra: Vec<_> = listed.difference(&on_disk).collect();
    assert!(missing.is_empty() && extra.is_empty(), "not in the manifest: {missing:?}; not on disk: {extra:?}");
    let readme = std::fs::read_to_string(bad_dir().join("README.md")).expect("the README exists");
    let mut formats: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &manifest.entries {
        assert!(readme.contains(&format!("`{}`", e.file)), "README.md lists {}", e.file);
        *formats.entry(e.format.name()).or_default() += 1;
    }
    assert!(formats.keys().copied().eq(BTreeSet::from(Format::NAMES)), "every format has entries: {formats:?}");
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
