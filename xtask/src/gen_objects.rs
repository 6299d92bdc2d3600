//! `cargo xtask gen-objects`: writes every object of the catalogue as `<name>.obj` plus `<name>.ron`.
//!
//! The output depends only on the catalogue's recipes, so regenerating gives identical bytes; the test
//! `committed_objects_are_current` in tristar-sim checks that the committed files match.

use std::path::Path;

use anyhow::Context;

pub fn run(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for model in tristar_sim::objects::catalogue() {
        let name = &model.spec.name;
        let start = std::time::Instant::now();
        let built = model.build().with_context(|| format!("building {name}"))?;
        let obj = dir.join(format!("{name}.obj"));
        tristar_percept::io::write_obj(&obj, &built.mesh).with_context(|| format!("writing {}", obj.display()))?;
        let ron = dir.join(format!("{name}.ron"));
        let text = tristar_sim::objects::catalogue::spec_to_ron(&built.spec)?;
        std::fs::write(&ron, text).with_context(|| format!("writing {}", ron.display()))?;
        println!(
            "{name:>22}: {:>6} faces, {:>6} vertices, {:.1} s",
            built.mesh.faces().len(),
            built.mesh.vertices().len(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
