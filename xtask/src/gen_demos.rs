//! `cargo xtask gen-demos`: writes the teacher's demonstrations of every task as
//! `models/demos/<task>/demo_NN.ron`.
//!
//! The teacher is seeded per task, so regenerating gives identical files; the test
//! `committed_demonstrations_are_current` in tristar-sim checks that the committed ones match.

use std::path::Path;

use anyhow::Context;
use tristar_sim::Task;
use tristar_sim::teacher::{TeacherParams, demo_seed, demonstrate};

pub fn run(models: &Path) -> anyhow::Result<()> {
    let shipped = tristar_sim::Shipped::at(models);
    let dir = shipped.demos_dir();
    for task in Task::ALL {
        let demos = demonstrate(&shipped, task, &TeacherParams::default(), demo_seed(task))
            .with_context(|| format!("demonstrating {task}"))?;
        let task_dir = dir.join(task.name());
        if task_dir.exists() {
            std::fs::remove_dir_all(&task_dir).with_context(|| format!("clearing {}", task_dir.display()))?;
        }
        std::fs::create_dir_all(&task_dir).with_context(|| format!("creating {}", task_dir.display()))?;
        for (i, d) in demos.iter().enumerate() {
            let path = task_dir.join(format!("demo_{i:02}.ron"));
            std::fs::write(&path, d.to_ron()?).with_context(|| format!("writing {}", path.display()))?;
        }
        println!("{:>14}: {} demonstrations", task.name(), demos.len());
    }
    Ok(())
}
