//! `cargo xtask gen-base-skill`: writes `fixtures/bad/skills/base.ron`, the skill learned from
//! `fixtures/bad/demos/control/` (every `*.ron` in file-name order), which `fixtures/bad/generate.py` edits into the
//! bad skills. Run it after changing the control set or the skill format, then run `generate.py`.

use std::path::Path;

use anyhow::Context;
use tristar_skill::{Demonstration, LearnParams, Skill};

pub fn run(bad: &Path) -> anyhow::Result<()> {
    let dir = bad.join("demos/control");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .with_context(|| dir.display().to_string())?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .with_context(|| dir.display().to_string())?;
    files.retain(|p| p.extension().is_some_and(|e| e == "ron"));
    files.sort();
    let demos = files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).with_context(|| f.display().to_string())?;
            Demonstration::from_ron(&text).with_context(|| f.display().to_string())
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let skill = Skill::learn(&demos, None, &LearnParams::default()).context("learning the control set")?;
    let out = bad.join("skills/base.ron");
    std::fs::create_dir_all(bad.join("skills"))?;
    std::fs::write(&out, skill.to_ron()?).with_context(|| out.display().to_string())?;
    println!("{}: learned from {} demonstrations", out.display(), demos.len());
    Ok(())
}
