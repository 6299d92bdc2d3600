//! Demonstration and task-configuration RON (`Demonstration::from_ron`, `TaskConfig::from_ron`), round-tripped
//! when they parse.
#![no_main]

use tristar_skill::{Demonstration, TaskConfig};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(d) = Demonstration::from_ron(text) {
        let again = Demonstration::from_ron(&d.to_ron().expect("a read demonstration can be written"));
        // NaN != NaN, so compare the texts
        assert_eq!(again.map(|a| a.to_ron().ok()), Ok(d.to_ron().ok()));
    }
    if let Ok(c) = TaskConfig::from_ron(text) {
        let _ = c.to_ron().expect("a read configuration can be written");
    }
});
