//! The simulated world: the table frame and the objects in it.
//!
//! The world frame is the table frame of `models/robots/placements.ron`: origin on the table top at the centre of
//! the task workspace, z up, x pointing away from the robots. The table top is the plane z = 0.

use std::path::{Path, PathBuf};

use tristar_percept::TriangleMesh;

use crate::objects::{ObjectSpec, catalogue::SPEC_VERSION};

/// Why an object could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The mesh file could not be read.
    #[error("object `{name}`: {source}")]
    Mesh {
        /// The object.
        name: String,
        /// Why.
        #[source]
        source: tristar_percept::PerceptError,
    },
    /// The sidecar could not be read or parsed.
    #[error("object `{name}`: {path}: {message}")]
    Sidecar {
        /// The object.
        name: String,
        /// The sidecar file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// An object of the world: its mesh and sidecar, in the object's own frame.
#[derive(Debug, Clone)]
pub struct SceneObject {
    /// The closed mesh, in the object's frame (centred on its bounding box).
    pub mesh: TriangleMesh,
    /// Name, role, task, kind and the features the evaluators measure.
    pub spec: ObjectSpec,
}

impl SceneObject {
    /// Loads `<dir>/<name>.obj` and its sidecar `<dir>/<name>.ron`.
    pub fn load(dir: impl AsRef<Path>, name: &str) -> Result<Self, WorldError> {
        let dir = dir.as_ref();
        let mesh = tristar_percept::io::read_mesh(dir.join(format!("{name}.obj")))
            .map_err(|source| WorldError::Mesh { name: name.to_string(), source })?;
        let path = dir.join(format!("{name}.ron"));
        let sidecar = |message: String| WorldError::Sidecar { name: name.to_string(), path: path.clone(), message };
        let text = std::fs::read_to_string(&path).map_err(|e| sidecar(e.to_string()))?;
        let spec: ObjectSpec = ron::from_str(&text).map_err(|e| sidecar(e.to_string()))?;
        if spec.version != SPEC_VERSION {
            return Err(sidecar(format!(
                "format version {} is not supported (this build reads {SPEC_VERSION})",
                spec.version
            )));
        }
        if spec.name != name {
            return Err(sidecar(format!("names the object `{}`", spec.name)));
        }
        Ok(Self { mesh, spec })
    }

    /// Loads a shipped object from `models/objects/`.
    pub fn shipped(name: &str) -> Result<Self, WorldError> {
        Self::load(shipped_objects_dir(), name)
    }
}

/// The `models/objects/` directory of this source tree.
pub fn shipped_objects_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/objects")
}
