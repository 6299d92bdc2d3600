//! Robot placements RON (`Placements::from_ron_str`, the format of `models/robots/placements.ron`): whatever it
//! accepts names each robot once, with a finite base pose. (Loading the chains is the `urdf` target's; the fuzzed
//! file's URDF paths are not opened.)
#![no_main]

use tristar_robot::Placements;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(p) = Placements::from_ron_str(text, "fuzz") else { return };
    for r in &p.robots {
        let found = p.robot(&r.name).expect("a robot of the file is found by its name");
        assert!(std::ptr::eq(found, r), "robot names are unique");
        let t = r.t_table_base.to_pose();
        assert!(t.translation.vector.iter().chain(t.rotation.coords.iter()).all(|x| x.is_finite()));
    }
});
