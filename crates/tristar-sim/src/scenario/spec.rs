//! Scenario files (`fixtures/scenarios/*.ron`): what a scenario runs, in a form a user keeps and edits.
//!
//! ```ron
//! (
//!     version: 1,
//!     name: "star2_pair1",
//!     study: star2,
//!     description: "Star 2 (paper 3.2): the first substitute pair of each task",
//!     tasks: [knocking, stirring, pushing, scooping, cutting],
//!     objects: substitute(pair: 1),
//!     robot: shipped("ur5e"),
//!     perception: [perfect, sensors(noise: 0.002)],
//!     methods: [tri_star, baseline],
//!     trials: 10,
//!     seed: 2021,
//! )
//! ```
//!
//! Every field but `version`, `name`, `tasks`, `trials` and `seed` has a default (source objects, the UR5e,
//! perfect perception, both methods, one stirring circle, contact ranges sampled every 5°, the true tool models,
//! the default scan settings). Unknown fields are refused, so a misspelt field is an error rather than a silent
//! default. The golden values of a scenario live in `fixtures/golden/<name>.ron`.
//!
//! Two fields concern tool scanning (paper 2.1.3): `study: scan` makes a scan scenario (every tool of
//! `scan.tools`, or every shipped tool, scanned and measured against its true mesh; `tasks: []`), and
//! `tool_models: scanned` runs a Star 2 scenario with the substitute tool known to the planner only by its scan:
//!
//! ```ron
//! (
//!     version: 1,
//!     name: "scan_tools",
//!     study: scan,
//!     tasks: [],
//!     trials: 1,
//!     seed: 2021,
//!     scan: (views: 24, noise: 0.001),
//! )
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::Shipped;
use crate::Task;
use crate::scanning::study::ScanSettings;
use crate::scenario::Method;
use crate::world::{ObjectError, SceneObject};
use tristar_skill::object::{Kind, Role};

/// The format version of scenario files this build reads.
pub const SCENARIO_VERSION: u32 = 1;

/// Which of the paper's experiments a scenario reproduces (it names the report section and the table's shape).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Study {
    /// Star 1 (paper 3.1): the source tool and manipulandum, new configurations and grasps.
    Star1,
    /// Star 2 (paper 3.2): substitute tools and manipulanda.
    Star2,
    /// Star 3 (paper 3.3): other arms.
    Star3,
    /// Tool scanning and reconstruction (paper 2.1.3): every tool of [`ScanSettings::tools`] scanned in the
    /// simulation and measured against its true mesh. A scan scenario has no tasks (`tasks: []`); its `trials` are
    /// the scans of each tool (seeds `seed`, `seed + 1`, ...). Run by [`crate::scanning::study`].
    Scan,
    /// Not in the paper (issue 9): Star 1's tasks under growing depth noise and grasp perception error.
    Noise,
}

/// Which model of the held tool the planner knows (Star 2): the true mesh, or the mesh the simulated scan made of
/// it (`crate::scanning::scanned_model`). The evaluators always score with the true mesh (the physical tool).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolModels {
    /// The tool's true mesh from `models/objects/`.
    #[default]
    True,
    /// The substitute tool scanned with the scenario's [`ScanSettings`] and seed (cached within a run): its
    /// alignment, contact areas and the baseline's random contacts come from the scanned mesh.
    Scanned,
}

/// The tool and manipulandum of every task of a scenario.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Objects {
    /// The objects the demonstrations were taught with.
    #[default]
    Source,
    /// The task's substitute pair (1, 2 or 3) of `models/objects/` (Star 2).
    Substitute {
        /// 1-based pair number.
        pair: u8,
    },
    /// Objects named explicitly (a scenario of one task, or objects of a user's own).
    Named {
        /// The tool's name in `models/objects/`.
        tool: String,
        /// The manipulandum's name in `models/objects/`.
        manipulandum: String,
    },
    /// Objects by their mesh files, anywhere (relative paths are relative to the scenario file's directory), each
    /// with its sidecar beside it (`<stem>.ron`: role, task and features; docs/formats.md).
    Files {
        /// The tool's mesh (OBJ, PLY or STL, in metres).
        tool: PathBuf,
        /// The manipulandum's mesh.
        manipulandum: PathBuf,
    },
}

impl Objects {
    /// A short name for reports: `"source"`, `"pair 1"`, or the named tool and manipulandum.
    pub fn label(&self) -> String {
        match self {
            Objects::Source => "source".to_string(),
            Objects::Substitute { pair } => format!("pair {pair}"),
            Objects::Named { tool, manipulandum } => format!("{tool} / {manipulandum}"),
            Objects::Files { tool, manipulandum } => {
                let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                format!("{} / {}", stem(tool), stem(manipulandum))
            }
        }
    }
}

/// The arm a scenario runs on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotSpec {
    /// A robot of `models/robots/placements.ron`, by name.
    Shipped(String),
    /// Any serial arm described by a URDF file.
    Urdf {
        /// The URDF file (relative paths are relative to the scenario file's directory).
        path: PathBuf,
        /// The chain's base link.
        base_link: String,
        /// The chain's tip link (the tool flange).
        tip_link: String,
        /// The base link's pose in the table frame: position (m) and roll, pitch, yaw (rad).
        t_world_base: tristar_robot::PoseRecord,
    },
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec::Shipped("ur5e".to_string())
    }
}

impl RobotSpec {
    /// A short name for tables: the shipped name or the URDF's file stem.
    pub fn label(&self) -> String {
        match self {
            RobotSpec::Shipped(name) => name.clone(),
            RobotSpec::Urdf { path, .. } => {
                path.file_stem().map_or_else(|| "urdf".to_string(), |s| s.to_string_lossy().into_owned())
            }
        }
    }
}

/// How the planner learns the manipulandum's start pose (and how well it knows the tool's grasp).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Perception {
    /// The true pose.
    Perfect,
    /// The two simulated depth sensors with this depth noise, table removal, background subtraction and
    /// registration of the mesh ([`crate::perception`]). `noise: 0.0` runs the same pipeline on exact depths.
    Sensors {
        /// Standard deviation of the depth noise along each ray (m).
        noise: f64,
        /// The error of the planner's belief about the tool's pose in the gripper ([`GraspError`]); default none.
        #[serde(default, skip_serializing_if = "GraspError::is_zero")]
        grasp_error: GraspError,
    },
}

/// An error in the perceived grasp: the planner believes the tool sits in the gripper at `t_ee_tool · Δ`, where Δ
/// translates by exactly `translation` along a random direction and turns by exactly `rotation_deg` about a
/// random axis through the tool frame's origin (seeded per trial); the tool is held, and executed, at the true
/// `t_ee_tool`. It stands for the error of estimating the tool's pose in the hand (scanning it in the gripper,
/// or a slip).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspError {
    /// Translation error (m).
    #[serde(default)]
    pub translation: f64,
    /// Rotation error (degrees).
    #[serde(default)]
    pub rotation_deg: f64,
}

impl GraspError {
    /// No error.
    pub const NONE: GraspError = GraspError { translation: 0.0, rotation_deg: 0.0 };

    /// Whether both parts are zero.
    pub(crate) fn is_zero(&self) -> bool {
        self.translation == 0.0 && self.rotation_deg == 0.0
    }
}

impl Perception {
    /// Sensors with depth noise `noise` (m) and no grasp error.
    pub fn sensors(noise: f64) -> Self {
        Perception::Sensors { noise, grasp_error: GraspError::NONE }
    }

    /// The condition's name in tables and golden files: `"perfect"`, `"noise 2 mm"`, `"noise 0 mm, grasp 1 mm
    /// 1°"`.
    pub fn label(&self) -> String {
        match self {
            Perception::Perfect => "perfect".to_string(),
            Perception::Sensors { noise, grasp_error } if grasp_error.is_zero() => {
                format!("noise {} mm", fmt_mm(*noise))
            }
            Perception::Sensors { noise, grasp_error } => format!(
                "noise {} mm, grasp {} mm {}°",
                fmt_mm(*noise),
                fmt_mm(grasp_error.translation),
                fmt_num(grasp_error.rotation_deg)
            ),
        }
    }

    /// The depth noise (m); 0 for perfect perception.
    pub fn noise(&self) -> f64 {
        match self {
            Perception::Perfect => 0.0,
            Perception::Sensors { noise, .. } => *noise,
        }
    }

    /// The grasp perception error; none for perfect perception.
    pub fn grasp_error(&self) -> GraspError {
        match self {
            Perception::Perfect => GraspError::NONE,
            Perception::Sensors { grasp_error, .. } => *grasp_error,
        }
    }

    /// Whether the sensors run (any `sensors(..)` condition, even at zero noise).
    pub(crate) fn uses_sensors(&self) -> bool {
        matches!(self, Perception::Sensors { .. })
    }
}

fn fmt_mm(m: f64) -> String {
    fmt_num(m * 1e3)
}

fn fmt_num(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { format!("{x}") }
}

fn default_perception() -> Vec<Perception> {
    vec![Perception::Perfect]
}

fn default_methods() -> Vec<Method> {
    vec![Method::TriStar, Method::Baseline]
}

fn default_circles() -> f64 {
    1.0
}

fn default_range_step() -> f64 {
    5f64.to_radians()
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Format version ([`SCENARIO_VERSION`]).
    pub version: u32,
    /// The scenario's name: its file stem, and the stem of its golden file.
    pub name: String,
    /// The experiment it reproduces.
    #[serde(default = "default_study")]
    pub study: Study,
    /// One line for people.
    #[serde(default)]
    pub description: String,
    /// The tasks, each learned from its demonstrations in `models/demos/<task>/`.
    pub tasks: Vec<Task>,
    /// The objects.
    #[serde(default)]
    pub objects: Objects,
    /// The arm.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The perception conditions, each a column of results.
    #[serde(default = "default_perception")]
    pub perception: Vec<Perception>,
    /// The methods compared.
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// Trials per task, condition and method (the paper: 10).
    pub trials: usize,
    /// Seed of the trial configurations, grasps and sensor noise.
    pub seed: u64,
    /// Stirring: circles asked for (see [`crate::scenario::ScenarioParams::circles`]).
    #[serde(default = "default_circles")]
    pub circles: f64,
    /// The step at which contact-angle ranges are sampled into candidates (rad).
    #[serde(default = "default_range_step")]
    pub range_step: f64,
    /// The tool model the planner knows (default: the true mesh).
    #[serde(default)]
    pub tool_models: ToolModels,
    /// How tools are scanned: a scan scenario's scans, and the scans behind `tool_models: scanned`.
    #[serde(default)]
    pub scan: ScanSettings,
}

fn default_study() -> Study {
    Study::Star1
}

/// Why a scenario file is unusable.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a scenario.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A field holds an unusable value.
    #[error("{path}: `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An object the scenario names could not be found or loaded.
    #[error(transparent)]
    World(#[from] ObjectError),
}

impl Scenario {
    /// Reads and checks a scenario file; relative URDF and mesh paths are made relative to the file's directory.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SpecError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SpecError::Io { path: path.into(), source })?;
        let mut s = Self::from_ron_str(&text, path)?;
        let Some(dir) = path.parent() else { return Ok(s) };
        let from_dir = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        };
        if let RobotSpec::Urdf { path: urdf, .. } = &mut s.robot {
            from_dir(urdf);
        }
        if let Objects::Files { tool, manipulandum } = &mut s.objects {
            from_dir(tool);
            from_dir(manipulandum);
        }
        Ok(s)
    }

    /// Parses and checks a scenario; `path` names it in errors.
    pub fn from_ron_str(text: &str, path: &Path) -> Result<Self, SpecError> {
        let s: Scenario =
            ron::from_str(text).map_err(|e| SpecError::Parse { path: path.into(), message: e.to_string() })?;
        let invalid = |field, message: String| SpecError::Invalid { path: path.into(), field, message };
        if s.version != SCENARIO_VERSION {
            return Err(invalid(
                "version",
                format!("{} is not supported (this build reads {SCENARIO_VERSION})", s.version),
            ));
        }
        if s.name.is_empty() || !s.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return Err(invalid("name", format!("`{}`: use letters, digits, `_` and `-` (it names files)", s.name)));
        }
        match (s.study, s.tasks.is_empty()) {
            (Study::Scan, false) => {
                return Err(invalid("tasks", "a scan scenario has no tasks: write `tasks: []`".to_string()));
            }
            (Study::Star1 | Study::Star2 | Study::Star3, true) => {
                return Err(invalid("tasks", "at least one task".to_string()));
            }
            _ => {}
        }
        if s.tool_models == ToolModels::Scanned && s.objects == Objects::Source {
            return Err(invalid(
                "tool_models",
                "`scanned` replaces a substitute tool's model by its scan: give `objects: substitute(...)` or \
                 `named(...)`"
                    .to_string(),
            ));
        }
        if let Err(message) = s.scan.validate() {
            return Err(invalid("scan", message));
        }
        if s.trials == 0 {
            return Err(invalid("trials", "at least one trial".to_string()));
        }
        if s.perception.is_empty() || s.methods.is_empty() {
            return Err(invalid("perception/methods", "at least one of each".to_string()));
        }
        for p in &s.perception {
            if !(p.noise().is_finite() && p.noise() >= 0.0) {
                return Err(invalid("perception", format!("noise must be a finite number ≥ 0, got {}", p.noise())));
            }
            let g = p.grasp_error();
            if !(g.translation.is_finite()
                && g.translation >= 0.0
                && g.rotation_deg.is_finite()
                && g.rotation_deg >= 0.0)
            {
                return Err(invalid(
                    "perception",
                    format!(
                        "grasp_error must be finite and ≥ 0, got translation {} m, rotation {}°",
                        g.translation, g.rotation_deg
                    ),
                ));
            }
        }
        if !(s.circles.is_finite() && s.circles > 0.0) {
            return Err(invalid("circles", format!("must be a finite number > 0, got {}", s.circles)));
        }
        if !(s.range_step.is_finite() && s.range_step > 0.0) {
            return Err(invalid("range_step", format!("must be a finite angle > 0 (rad), got {}", s.range_step)));
        }
        if let Objects::Substitute { pair } = s.objects
            && !(1..=3).contains(&pair)
        {
            return Err(invalid("objects", format!("substitute pair {pair}: expected 1, 2 or 3")));
        }
        Ok(s)
    }

    /// The objects' label for reports ([`Objects::label`]), with `" (scanned tool)"` when the planner knows the
    /// tool by its scan.
    pub fn objects_label(&self) -> String {
        match self.tool_models {
            ToolModels::True => self.objects.label(),
            ToolModels::Scanned => format!("{} (scanned tool)", self.objects.label()),
        }
    }

    /// Every `*.ron` scenario in `dir`, sorted by name.
    pub fn all_in(dir: impl AsRef<Path>) -> Result<Vec<Self>, SpecError> {
        let dir = dir.as_ref();
        let io = |source| SpecError::Io { path: dir.into(), source };
        let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        paths.sort();
        paths.iter().map(Self::from_file).collect()
    }

    /// The tool and manipulandum of `task` in this scenario, loaded from the `objects/` of `shipped` or from the
    /// files the scenario names.
    pub fn objects_for(&self, shipped: &Shipped, task: Task) -> Result<(SceneObject, SceneObject), SpecError> {
        match &self.objects {
            Objects::Source => {
                let (tool, man) = crate::teacher::source_objects(task);
                Ok((shipped.object(tool)?, shipped.object(man)?))
            }
            Objects::Named { tool, manipulandum } => Ok((shipped.object(tool)?, shipped.object(manipulandum)?)),
            Objects::Files { tool, manipulandum } => {
                Ok((SceneObject::load_file(tool)?, SceneObject::load_file(manipulandum)?))
            }
            Objects::Substitute { pair } => {
                let find = |role: Role| -> Result<SceneObject, SpecError> {
                    let name = substitute_name(shipped, task, role, *pair)?.ok_or_else(|| SpecError::Invalid {
                        path: PathBuf::from(format!("{}.ron", self.name)),
                        field: "objects",
                        message: format!("{task} has no substitute pair {pair} {role:?} in models/objects"),
                    })?;
                    Ok(shipped.object(&name)?)
                };
                Ok((find(Role::Tool)?, find(Role::Manipulandum)?))
            }
        }
    }
}

/// The name of the shipped object that is `task`'s substitute `pair` in `role`, by the sidecars' fields.
pub(crate) fn substitute_name(
    shipped: &Shipped,
    task: Task,
    role: Role,
    pair: u8,
) -> Result<Option<String>, SpecError> {
    let dir = shipped.objects_dir();
    let io = |source| SpecError::Io { path: dir.clone(), source };
    let mut names: Vec<String> = Vec::new();
    for entry in std::fs::read_dir(&dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.extension().is_none_or(|x| x != "ron") {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(|source| SpecError::Io { path: path.clone(), source })?;
        let Ok(spec) = ron::from_str::<tristar_skill::object::ObjectSpec>(&text) else { continue };
        if spec.task == task && spec.role == role && spec.kind == (Kind::Substitute { pair }) {
            names.push(spec.name);
        }
    }
    names.sort();
    Ok(names.into_iter().next())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(perception: &str) -> Result<Scenario, SpecError> {
        let text = format!("(version: 1, name: \"t\", tasks: [pushing], perception: {perception}, trials: 1, seed: 1)");
        Scenario::from_ron_str(&text, Path::new("t.ron"))
    }

    #[test]
    fn grasp_errors_are_optional_and_labelled() {
        let s = parse("[perfect, sensors(noise: 0.002), sensors(noise: 0.0, grasp_error: (translation: 0.001, rotation_deg: 1.0))]")
            .unwrap();
        let labels: Vec<String> = s.perception.iter().map(Perception::label).collect();
        assert_eq!(labels, ["perfect", "noise 2 mm", "noise 0 mm, grasp 1 mm 1°"]);
        assert_eq!(s.perception[1], Perception::sensors(0.002));
        assert!(s.perception[2].uses_sensors() && !s.perception[0].uses_sensors());
        assert_eq!(s.perception[2].grasp_error(), GraspError { translation: 0.001, rotation_deg: 1.0 });
        // a zero grasp error is not written, so files and golden labels of the plain conditions do not change
        let written = ron::to_string(&Perception::sensors(0.002)).unwrap();
        assert!(!written.contains("grasp"), "{written}");
    }

    #[test]
    fn negative_or_unknown_grasp_errors_are_refused() {
        let e = parse("[sensors(noise: 0.0, grasp_error: (translation: -0.001))]").unwrap_err();
        assert!(e.to_string().contains("grasp_error"), "{e}");
        assert!(parse("[sensors(noise: 0.0, grasp_error: (translation: 0.001, rotation: 1.0))]").is_err());
    }
}
