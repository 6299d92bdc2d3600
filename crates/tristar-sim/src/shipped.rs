//! Where the simulation finds what ships with tristar: the models folder.
//!
//! The models folder holds `robots/` (`placements.ron` and the URDFs it names), `objects/` (the meshes, each with
//! its sidecar `<name>.ron`) and `demos/` (the teacher's demonstrations, `demos/<task>/demo_NN.ron`). Every
//! function of this crate that reads a shipped file takes a [`Shipped`] from its caller; nothing here reads a path
//! fixed at build time except [`Shipped::source_tree`], for tests and `cargo xtask`. The `tristar` binary finds
//! the folder in one documented order: `--models DIR`, then `$TRISTAR_MODELS`, then the source tree's.

use std::path::{Path, PathBuf};

use crate::world::{ObjectError, SceneObject};

/// The models folder: robots, objects and demonstrations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shipped {
    root: PathBuf,
}

impl Shipped {
    /// The models folder at `root`, unchecked.
    pub fn at(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The `models/` folder of the source tree this crate was built from, if it still exists (tests, xtask).
    pub fn source_tree() -> Option<Self> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
        root.is_dir().then(|| Self::at(root))
    }

    /// Whether the folder holds `robots/` and `objects/`.
    pub fn is_models(&self) -> bool {
        self.robots_dir().is_dir() && self.objects_dir().is_dir()
    }

    /// The folder itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `robots/`: `placements.ron` and the URDFs.
    pub fn robots_dir(&self) -> PathBuf {
        self.root.join("robots")
    }

    /// `robots/placements.ron`.
    pub fn placements_file(&self) -> PathBuf {
        self.robots_dir().join("placements.ron")
    }

    /// `objects/`: the meshes and their sidecars.
    pub fn objects_dir(&self) -> PathBuf {
        self.root.join("objects")
    }

    /// `demos/`: the teacher's demonstrations, a folder per task.
    pub fn demos_dir(&self) -> PathBuf {
        self.root.join("demos")
    }

    /// Loads the object `objects/<name>.obj` with its sidecar.
    pub fn object(&self, name: &str) -> Result<SceneObject, ObjectError> {
        SceneObject::load(self.objects_dir(), name)
    }

    /// A path for a record: relative to the folder that holds the models folder (the repository root for the
    /// source tree) when it lies inside it, else as given.
    pub fn record_path(&self, path: &Path) -> String {
        let base = self.root.join("..");
        let (Ok(p), Ok(r)) = (path.canonicalize(), base.canonicalize()) else {
            return path.display().to_string();
        };
        p.strip_prefix(&r).map_or_else(|_| p.display().to_string(), |rel| rel.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_source_tree_is_a_models_folder_and_records_name_paths_from_its_parent() {
        let shipped = Shipped::source_tree().unwrap();
        assert!(shipped.is_models());
        assert!(!Shipped::at(shipped.objects_dir()).is_models());
        assert_eq!(shipped.record_path(&shipped.objects_dir().join("gavel.obj")), "models/objects/gavel.obj");
        assert_eq!(shipped.record_path(Path::new("no/such/file.obj")), "no/such/file.obj");
    }
}
