//! The ply reader (`tristar_percept::io::read_mesh` / `read_cloud`) on arbitrary bytes.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::mesh("ply", data));
