//! Skill RON (`Skill::from_ron`), then applying whatever skill comes out to a task configuration: a skill file is
//! outside input, so neither reading nor applying it may panic or run away.
#![no_main]

use tristar_geom::Pose;
use tristar_skill::{ApplyParams, Skill, TaskConfig};

mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(skill) = Skill::from_ron(text) else { return };
    let start = Pose::translation(0.5, 0.0, 0.0);
    let goal = Pose::translation(0.6, 0.1, 0.0);
    if let Ok(cands) = skill.apply(&TaskConfig::new(start, goal), &ApplyParams::default()) {
        common::assert_finite_candidates(&cands);
    }
});
