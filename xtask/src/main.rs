//! `cargo xtask`: the project's chores as a Rust program, so nothing needs a shell script.
//!
//! - `cargo xtask scenarios`: the end-to-end regression scenarios against `fixtures/golden/`.
//! - `cargo xtask gen-demos`: regenerate the teacher's demonstrations in `fixtures/demos/`.
//! - `cargo xtask gen-objects`: regenerate the object meshes and sidecars of `models/objects/`.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod gen_demos;
mod gen_objects;
mod scenarios;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("scenarios") => {
            report(scenarios::Options::parse(&args[1..]).and_then(|o| scenarios::run(&project_root(), &o)))
        }
        Some("gen-demos") => report(gen_demos::run(&project_root().join("fixtures/demos"))),
        Some("gen-objects") => report(gen_objects::run(&project_root().join("models/objects"))),
        Some("help") | Some("--help") | Some("-h") | None => {
            print_help();
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("xtask: unknown task `{other}`\n");
            print_help();
            ExitCode::from(2)
        }
    }
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\n\
         tasks:\n  \
         scenarios    the scenario matrix (Star 1-3, tool scanning) against fixtures/golden/ [--update-golden] [--trials N] [--task NAME]\n  \
         gen-demos    regenerate fixtures/demos/ (20 teacher demonstrations per task)\n  \
         gen-objects  regenerate models/objects/ (meshes and RON sidecars) from the catalogue in tristar-sim"
    );
}

/// The workspace root: the parent of this crate's directory.
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

fn report(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e:#}");
            ExitCode::FAILURE
        }
    }
}
