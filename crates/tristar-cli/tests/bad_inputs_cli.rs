//! The bad-input catalogue (`fixtures/bad/manifest.ron`) through the `tristar` binary: every entry whose command
//! this build has runs with its file, and must exit with the manifest's code (2 for bad input, 1 for a valid
//! request that cannot be met, 0 for "works anyway"), print the library's message fragment on stderr, never panic,
//! and leave no output file behind when it fails. The library side is `crates/tristar-sim/tests/bad_inputs.rs`.
//!
//! A new subcommand joins the test by adding its name to [`IMPLEMENTED`]. A command that writes a file names it
//! `{out}` in the manifest; the test points it at a fresh temporary path and checks that the path does not exist
//! after a failure.

use std::path::PathBuf;
use std::process::Command;

use serde::Deserialize;

/// The subcommands of this build that the manifest's `cli` lines may name.
const IMPLEMENTED: &[&str] = &["fk", "ik"];

#[derive(Debug, Deserialize)]
struct Manifest {
    entries: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
struct Entry {
    file: String,
    #[allow(dead_code)]
    format: ron::Value,
    what: String,
    expect: Expect,
    cli: String,
    cli_exit: i32,
}

#[derive(Debug, Deserialize)]
enum Expect {
    Error {
        #[allow(dead_code)]
        kind: String,
        message: String,
    },
    WorksAnyway {
        #[allow(dead_code)]
        why: String,
    },
    Undetected {
        #[allow(dead_code)]
        why: String,
    },
}

fn bad_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bad")
}

#[test]
fn every_catalogue_entry_with_a_cli_command_exits_as_the_manifest_says() {
    let text = std::fs::read_to_string(bad_dir().join("manifest.ron")).expect("the manifest exists");
    let manifest: Manifest = ron::from_str(&text).expect("the manifest parses");
    let scratch = std::env::temp_dir().join(format!("tristar-bad-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("a scratch directory");
    let mut ran = 0;
    let mut failures = Vec::new();
    for (i, e) in manifest.entries.iter().enumerate() {
        let words: Vec<&str> = e.cli.split_whitespace().collect();
        assert_eq!(words.first(), Some(&"tristar"), "{}: the cli line starts with `tristar`", e.file);
        if !IMPLEMENTED.contains(&words[1]) {
            continue;
        }
        let out = scratch.join(format!("out-{i}"));
        let args: Vec<String> = words[1..]
            .iter()
            .map(|w| w.replace("{file}", &e.file).replace("{out}", &out.display().to_string()))
            .collect();
        let run = Command::new(env!("CARGO_BIN_EXE_tristar"))
            .args(&args)
            .current_dir(bad_dir())
            .output()
            .expect("the binary runs");
        ran += 1;
        let code = run.status.code().unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&run.stderr);
        if stderr.contains("panicked") || code == 101 {
            failures.push(format!("{} ({}): panicked: {stderr}", e.file, e.what));
            continue;
        }
        if code != e.cli_exit {
            failures.push(format!("{}: `{}` exited {code}, expected {}; stderr: {stderr}", e.file, e.cli, e.cli_exit));
        }
        if let Expect::Error { message, .. } = &e.expect
            && !stderr.contains(message.as_str())
        {
            failures.push(format!("{}: stderr does not contain {message:?}: {stderr}", e.file));
        }
        if code != 0 && out.exists() {
            failures.push(format!("{}: a failed run left its output file {}", e.file, out.display()));
        }
    }
    std::fs::remove_dir_all(&scratch).ok();
    assert!(ran >= 20, "the URDF entries at least ran through the CLI, got {ran}");
    assert!(failures.is_empty(), "{} of {ran} CLI runs failed:\n{}", failures.len(), failures.join("\n"));
}
