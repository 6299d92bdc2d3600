//! The bad-input catalogue (`fixtures/bad/manifest.ron`) through the `tristar` binary: every entry, in every format
//! (demonstration sets, skills, task configurations, meshes, URDFs, robot placements, scenarios), runs its `cli`
//! line and must exit with the manifest's code (2 bad input, 1 a valid request that cannot be met, 0 works anyway),
//! print the library's message fragment on stderr, never panic, and leave nothing behind when it fails: the
//! command's `{out}` path (a file or, for `transfer --out-dir` and `simulate --out`, a folder) is in a fresh
//! folder of its own, which must still be empty afterwards (no output, no temporary file). An entry that works
//! anyway must have written its output. The library side is `crates/tristar-sim/tests/bad_inputs.rs`.
//!
//! The binary runs directly (not through cargo), two entries at a time.

use std::path::Path;
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

#[path = "../../../fixtures/bad/manifest.rs"]
mod manifest;
use manifest::{Entry, Expect, Format, bad_dir, manifest};

/// Runs one entry in its own scratch folder; `Err` with what went wrong.
fn check(e: &Entry, scratch: &Path) -> Result<String, String> {
    std::fs::create_dir_all(scratch).map_err(|err| format!("scratch folder: {err}"))?;
    let out = scratch.join("out");
    let words: Vec<&str> = e.cli.split_whitespace().collect();
    if words.first() != Some(&"tristar") || words.len() < 2 {
        return Err(format!("the cli line `{}` does not start with `tristar COMMAND`", e.cli));
    }
    let args: Vec<String> =
        words[1..].iter().map(|w| w.replace("{file}", &e.file).replace("{out}", &out.display().to_string())).collect();
    let run = Command::new(env!("CARGO_BIN_EXE_tristar"))
        .args(&args)
        .current_dir(bad_dir())
        .output()
        .map_err(|err| format!("the binary does not run: {err}"))?;
    let code = run.status.code();
    let stderr = String::from_utf8_lossy(&run.stderr);
    if stderr.contains("panicked") || code == Some(101) || code.is_none() {
        return Err(format!("panicked or was killed ({:?}): {stderr}", run.status));
    }
    let code = code.unwrap_or(-1);
    let mut problems = Vec::new();
    if code != e.cli_exit {
        problems.push(format!("exited {code}, expected {}; stderr: {stderr}", e.cli_exit));
    }
    if let Expect::Error { message, .. } = &e.expect
        && e.cli_gap.is_none()
        && !stderr.contains(message.as_str())
    {
        problems.push(format!("stderr does not contain {message:?}: {stderr}"));
    }
    let left: Vec<String> = std::fs::read_dir(scratch)
        .map_err(|err| format!("scratch folder: {err}"))?
        .filter_map(|d| d.ok().map(|d| d.file_name().to_string_lossy().into_owned()))
        .collect();
    if e.cli.contains("{out}") {
        if code != 0 && !left.is_empty() {
            problems.push(format!("a failed run left {left:?} behind"));
        }
        if code == 0 && !out.exists() {
            problems.push("exit 0 but no output was written".to_string());
        }
    }
    if problems.is_empty() {
        Ok(match &e.expect {
            _ if e.cli_gap.is_some() => {
                format!("NOT DETECTED by the CLI, as the manifest records ({})", e.cli_gap.as_deref().unwrap_or(""))
            }
            Expect::WorksAnyway { why } => format!("works anyway ({why})"),
            Expect::Undetected { why } => format!("NOT DETECTED, as the manifest records ({why})"),
            Expect::Error { .. } => format!("exit {code}: {}", stderr.lines().next().unwrap_or_default()),
        })
    } else {
        Err(problems.join("; "))
    }
}

#[test]
fn every_catalogue_entry_exits_as_the_manifest_says() {
    let manifest = manifest();
    let scratch = std::env::temp_dir().join(format!("tristar-bad-inputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(e) = manifest.entries.get(i) else { break };
                    let r = check(e, &scratch.join(i.to_string()));
                    results.lock().expect("no panic while holding the lock").push((i, r));
                }
            });
        }
    });
    std::fs::remove_dir_all(&scratch).ok();
    let mut results = results.into_inner().expect("the workers finished");
    results.sort_by_key(|(i, _)| *i);
    let mut failures = Vec::new();
    for (i, r) in &results {
        let e = &manifest.entries[*i];
        match r {
            Ok(note) => eprintln!("{} ({}): {note}", e.file, e.what),
            Err(why) => failures.push(format!("{} ({}): `{}`: {why}", e.file, e.what, e.cli)),
        }
    }
    assert_eq!(results.len(), manifest.entries.len(), "every entry ran");
    let mut formats: Vec<&str> = manifest.entries.iter().map(|e| e.format.name()).collect();
    formats.sort();
    formats.dedup();
    let mut all = Format::NAMES;
    all.sort();
    assert_eq!(formats, all, "every format the project reads is in the catalogue");
    assert!(
        failures.is_empty(),
        "{} of {} catalogue entries failed through the CLI:\n{}",
        failures.len(),
        results.len(),
        failures.join("\n")
    );
}
