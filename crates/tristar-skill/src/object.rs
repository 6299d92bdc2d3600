//! Objects as tristar knows them: a closed mesh in the object's own frame and its sidecar (`<name>.ron`: what the
//! object is, the task it serves and its named features in metres: a handle's axis, a striking face, a blade's
//! edge). The seven tasks of the paper's experiments (section 3) are named here, since a sidecar names its task.
//!
//! A planner reads the sidecar's handle (where a gripper closes); the simulation's evaluators read the other
//! features. The line a tool held by a 5-joint arm may turn about is the skill's ([`crate::Skill::kept_tool_line`]),
//! never read off the features an evaluator scores.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::ToolLine;
use tristar_percept::TriangleMesh;

/// A task of the paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// Strike a target with a gavel (Non-Pose-Based).
    Knocking,
    /// Stir inside a bowl for a number of circles (Non-Pose-Based).
    Stirring,
    /// Push an object to a goal on the table (Infinite-Goal).
    Pushing,
    /// Scoop a small object into the tool's cavity (Finite-Goal).
    Scooping,
    /// Cut through a block of putty with a blade (Non-Pose-Based).
    Cutting,
    /// Write the letter "R" on a board (Non-Pose-Based).
    Writing,
    /// Drive a slotted screw with a flat screwdriver (Finite-Goal).
    ScrewDriving,
}

impl Task {
    /// All seven, in the paper's order.
    pub const ALL: [Task; 7] = [
        Task::Knocking,
        Task::Stirring,
        Task::Pushing,
        Task::Scooping,
        Task::Cutting,
        Task::Writing,
        Task::ScrewDriving,
    ];

    /// The task's name as written in files and reports (`"screw_driving"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Task::Knocking => "knocking",
            Task::Stirring => "stirring",
            Task::Pushing => "pushing",
            Task::Scooping => "scooping",
            Task::Cutting => "cutting",
            Task::Writing => "writing",
            Task::ScrewDriving => "screw_driving",
        }
    }
}

impl std::fmt::Display for Task {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The version of the sidecar format written by this build.
pub const SPEC_VERSION: u32 = 1;

/// Whether an object is the tool or the object acted on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Held by the robot.
    Tool,
    /// Acted on (the paper's "manipulandum").
    Manipulandum,
}

/// Whether an object is the one the skill was taught with, or a substitute for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Used in the demonstrations.
    Source,
    /// A substitute of Star 2 (pair 1, 2 or 3).
    Substitute {
        /// Which of the task's substitute pairs (1-based).
        pair: u8,
    },
}

/// A named point of an object, with an optional direction and a second direction, in the object's frame (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feature {
    /// What it is: `"strike_face"`, `"edge_start"`, `"slot"`, ...
    pub name: String,
    /// Where it is.
    pub point: Point3<f64>,
    /// Its main direction (a face's outward normal, a tool's axis), unit.
    pub direction: Option<Vector3<f64>>,
    /// A second direction (a slot's or blade's width direction), unit.
    pub secondary: Option<Vector3<f64>>,
    /// A size that goes with it (a radius, a length), m.
    pub size: Option<f64>,
}

/// The sidecar of a generated object: what it is and the features the evaluators use. Written as RON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSpec {
    /// Format version ([`SPEC_VERSION`]).
    pub version: u32,
    /// The object's name, also its file stem.
    pub name: String,
    /// Tool or manipulandum.
    pub role: Role,
    /// The task it is for.
    pub task: Task,
    /// Source or substitute.
    pub kind: Kind,
    /// Length unit of the mesh and the features: always `"m"`.
    pub units: String,
    /// One line for people.
    pub description: String,
    /// Features in the mesh's frame (centred on its bounding box).
    pub features: Vec<Feature>,
    /// What the object is made of, for a rigid-body simulation; `None` (the field left out) for
    /// [`Material::default`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Material>,
}

/// What a rigid object is made of: the values a rigid-body simulation needs besides its shape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// kg/m³. Default 500 (light wood, hard plastic toys).
    pub density: f64,
    /// Coulomb friction coefficient. Default 0.5 (wood or plastic on wood).
    pub friction: f64,
    /// Restitution, in \[0, 1\]. Default 0 (the objects do not bounce).
    pub restitution: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self { density: 500.0, friction: 0.5, restitution: 0.0 }
    }
}

impl ObjectSpec {
    /// The feature of that name.
    pub fn feature(&self, name: &str) -> Option<&Feature> {
        self.features.iter().find(|f| f.name == name)
    }

    /// The `handle` feature's line: where a gripper closes on the tool and along which a grasp slides (its point
    /// and its direction as written; the origin and the frame's z axis when the sidecar names no handle).
    pub fn handle_line(&self) -> ToolLine {
        let handle = self.feature("handle");
        ToolLine::in_tool(
            handle.map(|f| f.point).unwrap_or_else(Point3::origin),
            handle.and_then(|f| f.direction).unwrap_or_else(Vector3::z),
        )
    }
}

/// Why an object could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ObjectError {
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

/// An object: its mesh and sidecar, in the object's own frame.
#[derive(Debug, Clone)]
pub struct SceneObject {
    /// The closed mesh, in the object's frame (centred on its bounding box).
    pub mesh: TriangleMesh,
    /// Name, role, task, kind and the features the evaluators measure.
    pub spec: ObjectSpec,
    /// The mesh file it was loaded from; `None` for a mesh made in memory (a scan's reconstruction).
    pub mesh_file: Option<PathBuf>,
}

impl SceneObject {
    /// Loads `<dir>/<name>.obj` and its sidecar `<dir>/<name>.ron`.
    pub fn load(dir: impl AsRef<Path>, name: &str) -> Result<Self, ObjectError> {
        Self::load_file(dir.as_ref().join(format!("{name}.obj")))
    }

    /// Loads a mesh file (OBJ, PLY or STL, in metres) and its sidecar beside it, `<stem>.ron`, which must name the
    /// object by the file's stem.
    pub fn load_file(mesh: impl AsRef<Path>) -> Result<Self, ObjectError> {
        let mesh_path = mesh.as_ref();
        let name = mesh_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let mesh = tristar_percept::io::read_mesh(mesh_path)
            .map_err(|source| ObjectError::Mesh { name: name.clone(), source })?;
        let path = mesh_path.with_extension("ron");
        let sidecar = |message: String| ObjectError::Sidecar { name: name.clone(), path: path.clone(), message };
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
        Ok(Self { mesh, spec, mesh_file: Some(mesh_path.to_path_buf()) })
    }
}
