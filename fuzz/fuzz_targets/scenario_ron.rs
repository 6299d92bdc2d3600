//! Scenario RON (`Scenario::from_ron_str`, what `tristar simulate` and `cargo xtask scenarios` read): whatever it
//! accepts is written back (`ron`) and read again to the same text, so a scenario a user edits and saves keeps its
//! meaning. (Running the scenario is the scenario tests'; the fuzzed file's paths are not opened.)
#![no_main]

use std::path::Path;

use tristar_sim::scenario::{Scenario, Study};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(s) = Scenario::from_ron_str(text, Path::new("fuzz.ron")) else { return };
    // A scan study has no tasks (`tasks: []`, its trials are scans); every other study has at least one.
    assert!(s.study == Study::Scan || !s.tasks.is_empty(), "a study without tasks was accepted");
    assert!(s.trials > 0 && s.circles.is_finite() && s.range_step.is_finite());
    let written = ron::to_string(&s).expect("a scenario serialises");
    let again = Scenario::from_ron_str(&written, Path::new("fuzz.ron"))
        .unwrap_or_else(|e| panic!("a written scenario reads back: {e}\n{written}"));
    assert_eq!(ron::to_string(&again).expect("serialises"), written, "the round trip keeps the scenario");
});
