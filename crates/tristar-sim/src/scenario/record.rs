//! The record every trial leaves (`target/tristar-report/trials/*.json`, documented in `docs/formats.md`): enough
//! for another simulator or a robot stack to replay exactly what tristar executed.
//!
//! Poses are written as a position (m) and a unit quaternion `[x, y, z, w]`; times are seconds from the trial's
//! start at a stated nominal speed: the executed path is timed so that no step moves the tool's origin faster than
//! [`NOMINAL_SPEED`], turns the tool faster than [`NOMINAL_ANGULAR_SPEED`], or moves any joint faster than
//! [`NOMINAL_ANGULAR_SPEED`] (rad/s, or m/s for a prismatic joint). The joint trajectory starts at the arm's home
//! configuration (component `"approach"`), as the arm did.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use super::{Method, ScenarioResult};
use crate::Task;
use crate::evaluate::Outcome;

/// The format version of trial records.
pub const RECORD_VERSION: u32 = 1;

/// Nominal speed of the tool's origin (m/s).
pub const NOMINAL_SPEED: f64 = 0.05;

/// Nominal angular speed of the tool and of every joint (rad/s).
pub const NOMINAL_ANGULAR_SPEED: f64 = 0.5;

/// A pose for files other programs read: position (m) and unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseJson {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation as a unit quaternion, `[x, y, z, w]`.
    pub quaternion_xyzw: [f64; 4],
}

impl From<&Pose> for PoseJson {
    fn from(p: &Pose) -> Self {
        let t = p.translation.vector;
        let q = p.rotation.coords;
        Self { position: [t.x, t.y, t.z], quaternion_xyzw: [q.x, q.y, q.z, q.w] }
    }
}

impl PoseJson {
    /// The pose (the quaternion normalised).
    pub fn to_pose(&self) -> Pose {
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.quaternion_xyzw;
        Pose::from_parts(
            nalgebra::Translation3::new(x, y, z),
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz)),
        )
    }
}

/// The arm of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    /// Its name.
    pub name: String,
    /// The URDF file (relative to the folder that holds the models folder when it lies inside it, else absolute).
    pub urdf: String,
    /// The chain's base link.
    pub base_link: String,
    /// The chain's tip link (the flange the grasp is relative to).
    pub tip_link: String,
    /// The base link's pose in the world (table) frame.
    pub t_world_base: PoseJson,
    /// The chain's moving joints, base to tip, in the order of every `q`.
    pub joint_names: Vec<String>,
}

/// An object of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    /// Its name (the file stem of its mesh and sidecar).
    pub id: String,
    /// `"tool"` or `"manipulandum"`.
    pub role: String,
    /// The mesh file (relative to the folder that holds the models folder when it lies inside it, else absolute).
    pub mesh: String,
    /// Where it started in the world (the manipulandum; the tool is held at `t_ee_tool`).
    pub t_world_start: Option<PoseJson>,
    /// Where it was asked to go (the manipulandum of a Finite-Goal or Infinite-Goal task).
    pub t_world_goal: Option<PoseJson>,
}

/// One executed configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointWaypoint {
    /// Time from the trial's start (s).
    pub time: f64,
    /// Joint values, in `robot.joint_names` order (rad or m).
    pub q: Vec<f64>,
    /// The trajectory component it belongs to: `approach`, `preparation`, `contact`, `functional`, `finishing`.
    pub component: String,
}

/// One tool pose of the executed trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimedPose {
    /// Time from the trial's start (s).
    pub time: f64,
    /// The tool's pose in the world, `t_world_tool`.
    pub pose: PoseJson,
}

/// The letter a writing trial was asked for (the reference the writing evaluator measures against).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LetterTarget {
    /// The letter's frame on the board at scale 1 and rotation 0, `t_world_letter` (x to the right, y up the
    /// letter, z out of the board; the stem's foot at the origin).
    pub t_world_letter: PoseJson,
    /// Scale relative to the 60 mm letter of [`crate::letter`].
    pub scale: f64,
    /// Rotation about the letter frame's z (rad).
    pub rotation: f64,
}

/// Everything one trial did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Format version ([`RECORD_VERSION`]).
    pub version: u32,
    /// The scenario's name.
    pub scenario: String,
    /// The task.
    pub task: Task,
    /// The method.
    pub method: Method,
    /// The perception condition (`"perfect"`, `"noise 2 mm"`).
    pub condition: String,
    /// The trial's index.
    pub index: usize,
    /// The arm.
    pub robot: RobotRecord,
    /// The grasp: the tool's pose in the tip link's frame.
    pub t_ee_tool: PoseJson,
    /// The grasp the robot believed and planned with (differs from `t_ee_tool` by the trial's grasp error); absent
    /// in records written before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_ee_tool_believed: Option<PoseJson>,
    /// The tool and the manipulandum.
    pub objects: Vec<ObjectRecord>,
    /// Writing: the letter asked for; absent for the other tasks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub letter: Option<LetterTarget>,
    /// The manipulandum's start pose as perception gave it to the planner.
    pub perceived_start: PoseJson,
    /// Candidate trajectories offered to the robot.
    pub candidates: usize,
    /// The candidate executed (index into the candidates), if any.
    pub chosen_candidate: Option<usize>,
    /// The chosen candidate's contact pose: the manipulandum in the tool's frame, `t_tool_man` (TRI-STAR only).
    pub chosen_contact: Option<PoseJson>,
    /// The executed joint trajectory, from the home configuration.
    pub joint_trajectory: Vec<JointWaypoint>,
    /// The tool poses it gave (forward kinematics and the grasp), at the same times.
    pub tool_trajectory: Vec<TimedPose>,
    /// Why the trial aborted, if it did.
    pub aborted: Option<String>,
    /// The components executed only in part ("Preparation: 12 of 40 waypoints"); empty when everything ran.
    pub cut: Vec<String>,
    /// The score.
    pub outcome: Option<Outcome>,
}

impl TrialRecord {
    /// The record's file name, `<task>_<condition>_<method>_<NN>.json` (`pushing_noise_2_mm_tristar_03.json`): the
    /// condition's label with every character but ASCII letters and digits made `_`, the method `tristar` or
    /// `baseline`, the trial index in two digits at least. Unique within a scenario's result.
    pub fn file_name(&self) -> String {
        let condition: String =
            self.condition.chars().map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '_' }).collect();
        let method = match self.method {
            Method::TriStar => "tristar",
            Method::Baseline => "baseline",
        };
        format!("{}_{condition}_{method}_{:02}.json", self.task, self.index)
    }
}

/// A trial record that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write the trial record: {source}", path = .path.display())]
pub struct RecordWriteError {
    /// The file (or the folder, when it could not be made).
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// Writes every trial's record of `r` as JSON into `dir` (made if missing), each under
/// [`TrialRecord::file_name`], and returns how many it wrote. This is the one writer of trial records, for
/// `tristar simulate` and `cargo xtask scenarios`, so that a record's file name is defined in one place.
///
/// Each file is written to a hidden temporary file beside it (`.<name>.tmp-<pid>`) and renamed over it once
/// complete, so an error never leaves a half-written record (records written before the error stay). The files are
/// not synced to disk: they are outputs a run makes again.
pub fn write_records(dir: &Path, r: &ScenarioResult) -> Result<usize, RecordWriteError> {
    std::fs::create_dir_all(dir).map_err(|source| RecordWriteError { path: dir.into(), source })?;
    let mut written = 0;
    for rec in r.conditions.iter().flat_map(|c| c.trials.iter().map(|t| &t.record)) {
        let name = rec.file_name();
        let path = dir.join(&name);
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let write = || -> std::io::Result<()> {
            let mut file = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            serde_json::to_writer(&mut file, rec)?;
            file.into_inner().map_err(std::io::IntoInnerError::into_error)?;
            std::fs::rename(&tmp, &path)
        };
        write().map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            RecordWriteError { path, source }
        })?;
        written += 1;
    }
    Ok(written)
}

/// The time the tool takes from `a` to `b` at the nominal speeds: [`NOMINAL_SPEED`] for its origin,
/// [`NOMINAL_ANGULAR_SPEED`] for its turn, whichever takes longer (s).
pub(crate) fn tool_step_time(a: &Pose, b: &Pose) -> f64 {
    let (dp, dr) = ((b.translation.vector - a.translation.vector).norm(), a.rotation.angle_to(&b.rotation));
    (dp / NOMINAL_SPEED).max(dr / NOMINAL_ANGULAR_SPEED)
}

/// Times of consecutive configurations and their tool poses at the nominal speeds (see the module docs).
pub(crate) fn nominal_times(joints: &[Vec<f64>], tools: &[Pose]) -> Vec<f64> {
    let mut t = 0.0;
    let mut out = Vec::with_capacity(joints.len());
    for k in 0..joints.len() {
        if k > 0 {
            let dq = joints[k].iter().zip(&joints[k - 1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let tool = match (tools.get(k - 1), tools.get(k)) {
                (Some(a), Some(b)) => tool_step_time(a, b),
                _ => 0.0,
            };
            t += tool.max(dq / NOMINAL_ANGULAR_SPEED);
        }
        out.push(t);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ConditionResult, Scenario, TrialResult, TrialRun};

    fn record(task: Task, method: Method, condition: &str, index: usize) -> TrialRecord {
        let origin = PoseJson::from(&Pose::identity());
        TrialRecord {
            version: RECORD_VERSION,
            scenario: "records".into(),
            task,
            method,
            condition: condition.into(),
            index,
            robot: RobotRecord {
                name: "ur5e".into(),
                urdf: "models/robots/ur5e.urdf".into(),
                base_link: "base".into(),
                tip_link: "tool0".into(),
                t_world_base: origin,
                joint_names: vec!["j1".into()],
            },
            t_ee_tool: origin,
            t_ee_tool_believed: Some(origin),
            objects: Vec::new(),
            letter: None,
            perceived_start: origin,
            candidates: 1,
            chosen_candidate: Some(0),
            chosen_contact: None,
            joint_trajectory: vec![JointWaypoint { time: 0.0, q: vec![0.25], component: "approach".into() }],
            tool_trajectory: Vec::new(),
            aborted: None,
            cut: Vec::new(),
            outcome: None,
        }
    }

    fn run(record: TrialRecord) -> TrialRun {
        let result = TrialResult {
            task: record.task,
            method: record.method,
            index: record.index,
            candidates: record.candidates,
            aborted: None,
            cut: Vec::new(),
            outcome: None,
        };
        TrialRun { result, record }
    }

    #[test]
    fn file_names_spell_task_condition_method_and_index() {
        assert_eq!(
            record(Task::Pushing, Method::TriStar, "noise 2 mm", 3).file_name(),
            "pushing_noise_2_mm_tristar_03.json"
        );
        assert_eq!(
            record(Task::Knocking, Method::Baseline, "perfect", 12).file_name(),
            "knocking_perfect_baseline_12.json"
        );
    }

    #[test]
    fn write_records_writes_each_record_once_and_leaves_no_temporary_file() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bad/scenarios/control.ron");
        let text = std::fs::read_to_string(&file).expect("the catalogue's control scenario");
        let scenario = Scenario::from_ron_str(&text, &file).expect("a valid scenario");
        let records = [
            record(Task::Pushing, Method::TriStar, "perfect", 0),
            record(Task::Pushing, Method::Baseline, "perfect", 0),
            record(Task::Pushing, Method::TriStar, "noise 2 mm", 0),
        ];
        let result = ScenarioResult {
            scenario,
            conditions: vec![
                ConditionResult {
                    task: Task::Pushing,
                    condition: "perfect".into(),
                    trials: vec![run(records[0].clone()), run(records[1].clone())],
                },
                ConditionResult {
                    task: Task::Pushing,
                    condition: "noise 2 mm".into(),
                    trials: vec![run(records[2].clone())],
                },
            ],
            contact_maps: Vec::new(),
            tool_tips: Default::default(),
        };
        let dir = std::env::temp_dir().join(format!("tristar-records-{}", std::process::id())).join("nested");
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(write_records(&dir, &result).expect("written"), 3);
        let mut names: Vec<String> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        let mut expected: Vec<String> = records.iter().map(TrialRecord::file_name).collect();
        expected.sort();
        assert_eq!(names, expected, "one file per record and nothing else");
        for rec in &records {
            let text = std::fs::read_to_string(dir.join(rec.file_name())).unwrap();
            assert_eq!(&serde_json::from_str::<TrialRecord>(&text).unwrap(), rec);
        }
        // a folder that cannot be made is a typed error naming it
        let blocked = dir.join(expected[0].as_str()).join("sub");
        let e = write_records(&blocked, &result).expect_err("a file where the folder should be");
        assert_eq!(e.path, blocked);
        std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }
}
