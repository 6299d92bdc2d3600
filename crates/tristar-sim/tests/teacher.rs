//! The teacher's demonstrations: deterministic, varied, and learnable into the right task category.

use tristar_sim::Task;
use tristar_sim::teacher::{TeacherParams, demonstrate};
use tristar_skill::{LearnParams, Skill, TaskCategory};

fn expected(task: Task) -> TaskCategory {
    match task {
        Task::Pushing => TaskCategory::InfiniteGoal,
        Task::Scooping | Task::ScrewDriving => TaskCategory::FiniteGoal,
        _ => TaskCategory::NonPoseBased,
    }
}

#[test]
fn demonstrations_are_learnable_into_the_right_category() {
    for task in Task::ALL {
        let demos = demonstrate(&shipped(), task, &TeacherParams::default(), 7).expect("the source objects load");
        assert_eq!(demos.len(), 20);
        let counts: std::collections::BTreeSet<usize> = demos.iter().map(|d| d.keyframes.len()).collect();
        assert!(counts.len() > 1, "{task}: every demonstration has {counts:?} keyframes");
        let skill = Skill::learn(&demos, None, &LearnParams::default()).unwrap_or_else(|e| panic!("{task}: {e}"));
        eprintln!(
            "{task}: {:?}, {} functional segments, contact {:?}, excluded {:?}",
            skill.category,
            skill.template.functional.len(),
            skill.contact.angles,
            skill.report.excluded
        );
        assert_eq!(skill.category, expected(task), "{task}");
        assert!(skill.report.excluded.len() <= 5, "{task}: {} demonstrations excluded", skill.report.excluded.len());
    }
}

#[test]
fn the_same_seed_gives_the_same_demonstrations() {
    let a = demonstrate(&shipped(), Task::Writing, &TeacherParams::default(), 3).unwrap();
    let b = demonstrate(&shipped(), Task::Writing, &TeacherParams::default(), 3).unwrap();
    let c = demonstrate(&shipped(), Task::Writing, &TeacherParams::default(), 4).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// The committed fixtures are what the teacher makes today (`cargo xtask gen-demos` rewrites them).
#[test]
fn committed_demonstrations_are_current() {
    use tristar_sim::teacher::demo_seed;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/demos");
    for task in Task::ALL {
        let demos = demonstrate(&shipped(), task, &TeacherParams::default(), demo_seed(task)).unwrap();
        for (i, d) in demos.iter().enumerate() {
            let path = root.join(task.name()).join(format!("demo_{i:02}.ron"));
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(text, d.to_ron().unwrap(), "{} is stale: run `cargo xtask gen-demos`", path.display());
        }
    }
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
