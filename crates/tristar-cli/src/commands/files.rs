//! Reading the user's files with errors that name them, and writing outputs atomically (a temporary file beside the
//! target, renamed over it once complete), so that an error never leaves a partial output behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use tristar_percept::TriangleMesh;
use tristar_skill::{Skill, TaskConfig};

use super::{Failure, bad};

/// Reads a text file; `what` says what it should be ("skill", "task configuration").
pub fn read_text(path: &Path, what: &str) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|e| bad(format!("{}: cannot read the {what}: {e}", path.display())))
}

/// Reads a skill file (RON, as `tristar learn` writes it).
pub fn read_skill(path: &Path) -> Result<Skill, Failure> {
    let text = read_text(path, "skill")?;
    let skill = Skill::from_ron(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    Ok(skill)
}

/// Reads a task configuration file (RON, a `TaskConfig`; see the crate README).
pub fn read_config(path: &Path) -> Result<TaskConfig, Failure> {
    let text = read_text(path, "task configuration")?;
    TaskConfig::from_ron(&text).map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Reads a mesh (OBJ, PLY or STL); `flag` names the option it came from.
pub fn read_mesh(path: &Path, flag: &str) -> Result<TriangleMesh, Failure> {
    tristar_percept::io::read_mesh(path).map_err(|e| {
        let m = e.to_string();
        let p = path.display().to_string();
        if m.contains(&p) { bad(format!("{flag}: {m}")) } else { bad(format!("{flag} {p}: {m}")) }
    })
}

/// The temporary file an output is written to before the rename: hidden, beside the target (same file system).
fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically; `flag` names the option in errors.
pub fn write_atomic(path: &Path, bytes: &[u8], flag: &str) -> Result<(), Failure> {
    write_atomic_with(path, flag, |tmp| {
        let mut f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        f.write_all(bytes).and_then(|_| f.sync_all()).map_err(|e| e.to_string())
    })
}

/// Runs `write` on a temporary path beside `path`, then renames it over `path`; on any error the temporary file is
/// removed and nothing is left at `path`.
pub fn write_atomic_with(
    path: &Path,
    flag: &str,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), Failure> {
    let tmp = temp_path(path);
    let fail = |m: String| {
        let _ = std::fs::remove_file(&tmp);
        bad(format!("{flag} {}: cannot write: {m}", path.display()))
    };
    write(&tmp).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| fail(e.to_string()))
}

/// Where a command's data goes: a file (atomically) or stdout.
pub fn emit(out: Option<&Path>, text: &str) -> Result<(), Failure> {
    match out {
        Some(p) => write_atomic(p, text.as_bytes(), "-o"),
        None => {
            // A closed pipe (`| head`) ends the output quietly.
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(bad(format!("stdout: {e}"))),
                _ => Ok(()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("tristar-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.txt");
        let r = write_atomic_with(&target, "-o", |tmp| {
            std::fs::write(tmp, b"half").unwrap();
            Err("disk full".into())
        });
        assert!(matches!(r, Err(Failure::Bad(m)) if m.contains("out.txt") && m.contains("disk full")));
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the temporary file was removed");
        write_atomic(&target, b"whole", "-o").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
