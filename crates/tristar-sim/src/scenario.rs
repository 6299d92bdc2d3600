//! Star 1 scenarios: learn each task from the teacher's demonstrations, apply the skill to new trials with varied
//! tool grasps, execute on a simulated arm and score the outcome, against the paper's baseline (paper 3.1).
//!
//! One trial, TRI-STAR:
//! 1. the manipulandum is placed at a new start pose and given a goal; the tool is held with a grasp that differs
//!    from the demonstrations' (a roll about the handle and a slide along it, as the paper's Figure 6);
//! 2. perception gives the start pose the planner sees: the truth, or two simulated depth sensors with depth noise,
//!    table removal, background subtraction and mesh registration ([`crate::perception`]);
//! 3. the skill makes one candidate tool trajectory per contact pose ([`tristar_skill::Skill::apply`]);
//! 4. the robot keeps the candidates whose functional component it can execute in full, picks the one with the
//!    least joint motion and executes as much of the rest as it can, or aborts ([`tristar_robot::plan_execution`]);
//! 5. the executed joint trajectory goes through forward kinematics and the grasp to the tool poses the evaluator
//!    scores ([`crate::evaluate`]).
//!
//! The baseline (paper 3.1): a random demonstration's end-effector path replayed at the new configuration (its tool
//! keyframes, re-anchored on the new start pose, turned into end-effector poses with the *demonstrations'* grasp), so
//! a different grasp or goal breaks it.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tristar_geom::{InterpolationStep, Pose, interpolate};
use tristar_robot::{ExecutionOptions, IkSolver, Placements, Robot, plan_execution, shipped_models_dir};
use tristar_skill::{
    ApplyParams, Component, Demonstration, LearnParams, ObjectGeometry, Skill, TaskConfig, ToolTrajectory,
};

use crate::Task;
use crate::evaluate::{Outcome, Target, Trial, evaluate};
use crate::teacher::{
    SCREW_LEAD, TeacherParams, demo_seed, demonstrate, letter_frame, resting_pose, screw_drive, screw_pose,
    source_objects,
};
use crate::world::{SceneObject, WorldError};

/// The two methods of the paper's Star 1 experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The learned skill.
    TriStar,
    /// A random demonstration's end-effector path replayed.
    Baseline,
}

/// Settings of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioParams {
    /// Trials per task and method. Default 10, as in the paper.
    pub trials: usize,
    /// Seed of the trial configurations.
    pub seed: u64,
    /// The arm, by name in `models/robots/placements.ron`. Default `"ur5e"`.
    pub robot: String,
    /// Depth noise of the two simulated sensors (m, standard deviation along each ray); 0 is perfect perception.
    pub perception_noise: f64,
    /// Stirring: circles asked for. Default 1: a whole number, because the winding of a part circle about the
    /// container's axis depends on where the circle's centre lies, and one because a UR5e's last joint has two
    /// turns of range in all (see the teacher).
    pub circles: f64,
    /// The step at which a range of contact angles is sampled into candidates (rad). The paper and the library
    /// default sample every 1°; the scenarios default to 5°, which keeps a knocking or stirring trial (a full turn
    /// of contact angles) at 72 candidates instead of 360 and changes no outcome we could measure.
    pub range_step: f64,
}

impl Default for ScenarioParams {
    fn default() -> Self {
        Self {
            trials: 10,
            seed: 2021,
            robot: "ur5e".to_string(),
            perception_noise: 0.0,
            circles: 1.0,
            range_step: 5f64.to_radians(),
        }
    }
}

/// Why a scenario could not run (a trial that aborts is a result, not an error).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Objects or demonstrations could not be loaded or made.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The teacher failed.
    #[error(transparent)]
    Teacher(#[from] crate::teacher::TeacherError),
    /// The robot model could not be loaded.
    #[error("robot: {0}")]
    Robot(String),
    /// Learning failed.
    #[error("learning {task}: {source}")]
    Learn {
        /// The task.
        task: Task,
        /// Why.
        #[source]
        source: tristar_skill::LearnError,
    },
    /// Sampling an object's surface failed.
    #[error(transparent)]
    Percept(#[from] tristar_percept::PerceptError),
}

/// What one trial gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The task.
    pub task: Task,
    /// The method.
    pub method: Method,
    /// The trial's index.
    pub index: usize,
    /// Candidate trajectories offered to the robot.
    pub candidates: usize,
    /// Why the robot aborted or the skill failed, if it did.
    pub aborted: Option<String>,
    /// Components the robot could execute only in part.
    pub cut: Vec<String>,
    /// The measured outcome (an aborted trial scores as a failure with no figures).
    pub outcome: Option<Outcome>,
}

/// The learned skill of a task and what its trials need.
pub struct TaskSetup {
    /// The task.
    pub task: Task,
    /// The source tool.
    pub tool: SceneObject,
    /// The source manipulandum.
    pub manipulandum: SceneObject,
    /// The committed demonstrations (regenerated from the teacher's seed).
    pub demonstrations: Vec<Demonstration>,
    /// The skill learned from them.
    pub skill: Skill,
    /// The grasp the demonstrations were shown with.
    pub training_grasp: Pose,
}

impl TaskSetup {
    /// Loads the source objects, makes the demonstrations and learns the skill.
    pub fn learn(task: Task) -> Result<Self, ScenarioError> {
        let (tool_name, man_name) = source_objects(task);
        let tool = SceneObject::shipped(tool_name)?;
        let manipulandum = SceneObject::shipped(man_name)?;
        let demonstrations = demonstrate(task, &TeacherParams::default(), demo_seed(task))?;
        let geometry = ObjectGeometry {
            tool_points: tristar_percept::sampling::sample_uniform(&tool.mesh, 3000, 11)?.points().to_vec(),
            manipulandum_points: tristar_percept::sampling::sample_uniform(&manipulandum.mesh, 3000, 12)?
                .points()
                .to_vec(),
        };
        let skill = Skill::learn(&demonstrations, Some(&geometry), &LearnParams::default())
            .map_err(|source| ScenarioError::Learn { task, source })?;
        let training_grasp = training_grasp(&tool, &demonstrations);
        Ok(Self { task, tool, manipulandum, demonstrations, skill, training_grasp })
    }
}

/// The grasp of the demonstrations, chosen from the demonstrated tool poses the way a person mounting the tool would:
/// the gripper closes on the tool's `handle` feature 0.15 m out along the flange's z axis, with the handle along one
/// of the flange's axes and turned in quarter turns about it (24 orientations), and of these the one that keeps the
/// flange's z axis pointing down the most over all demonstrated keyframes (a UR-type wrist is far from its
/// singularities and joint limits that way). Ties go to the first in a fixed order.
pub fn training_grasp(tool: &SceneObject, demonstrations: &[Demonstration]) -> Pose {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    let mut best: Option<(f64, Pose)> = None;
    for r in tristar_percept::bbox::proper_axis_orderings() {
        let q = UnitQuaternion::from_rotation_matrix(&r);
        let t_ee_tool = Pose::from_parts(Translation3::from(Vector3::new(0.0, 0.0, 0.15) - q * handle.coords), q);
        let t_tool_ee = t_ee_tool.inverse();
        let (mut sum, mut n) = (0.0, 0usize);
        for d in demonstrations {
            for k in &d.keyframes {
                sum += -(k * t_tool_ee).rotation.transform_vector(&Vector3::z()).z;
                n += 1;
            }
        }
        let score = if n == 0 { 0.0 } else { sum / n as f64 };
        if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
            best = Some((score, t_ee_tool));
        }
    }
    best.map(|(_, p)| p).unwrap_or_else(Pose::identity)
}

/// A test grasp: the training grasp rolled about the handle by `roll` and slid along it by `slide` (paper Figure 6).
pub fn varied_grasp(training: &Pose, tool: &SceneObject, roll: f64, slide: f64) -> Pose {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    let axis = tool.spec.feature("handle").and_then(|f| f.direction).unwrap_or_else(Vector3::z);
    let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), roll);
    let t_tool_moved = Pose::from_parts(Translation3::from(handle.coords - q * handle.coords + axis * slide), q);
    training * t_tool_moved
}

/// One trial's configuration: the truth the evaluator measures against and what the planner is told.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The manipulandum's true start pose.
    pub t_world_man_start: Pose,
    /// What the planner is given (the perceived start, the goal, the task's parameters).
    pub config: TaskConfig,
    /// The grasp the tool is actually held with.
    pub t_ee_tool: Pose,
    /// What the evaluator measures against.
    pub target: Target,
    /// Why perception found no pose, when it did not (the trial then aborts).
    pub perception_failed: Option<String>,
}

/// The trials of a task: new start poses, goals and parameters, and grasps, from `seed`.
pub fn trials(setup: &TaskSetup, params: &ScenarioParams) -> Vec<TrialSetup> {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed ^ (0x51ed_u64 << 20) ^ demo_seed(setup.task));
    let man = &setup.manipulandum;
    (0..params.trials)
        .map(|_| {
            let (x, y, yaw) =
                (rng.random_range(-0.07..0.07), rng.random_range(-0.07..0.07), rng.random_range(-3.1..3.1));
            let roll = rng.random_range(10f64..30.0).to_radians() * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let slide = rng.random_range(-0.015..0.015);
            let t_ee_tool = varied_grasp(&setup.training_grasp, &setup.tool, roll, slide);
            let start = if setup.task == Task::ScrewDriving {
                screw_pose(man, x, y, yaw)
            } else {
                resting_pose(man, x, y, yaw)
            };
            let (goal, target) = match setup.task {
                Task::Knocking => (start, Target::Knock),
                Task::Stirring => (start, Target::Stir { circles: params.circles }),
                Task::Pushing => {
                    let a: f64 = rng.random_range(-3.1..3.1);
                    let d = rng.random_range(0.08..0.14);
                    let goal = Pose::from_parts(
                        Translation3::from(start.translation.vector + Vector3::new(a.cos(), a.sin(), 0.0) * d),
                        start.rotation,
                    );
                    (goal, Target::Push { t_world_man_goal: goal })
                }
                Task::Scooping => {
                    let goal = Pose::from_parts(
                        Translation3::from(start.translation.vector + Vector3::z() * rng.random_range(0.08..0.12)),
                        start.rotation,
                    );
                    (goal, Target::Scoop)
                }
                Task::Cutting => {
                    let c = start.translation.vector;
                    let half = 0.5 * extent_xy(man);
                    (
                        start,
                        Target::Cut { start: (c - Vector3::x() * half).into(), end: (c + Vector3::x() * half).into() },
                    )
                }
                Task::Writing => {
                    let t_world_letter = letter_frame(man, &start).unwrap_or(start);
                    let (scale, rotation) = (rng.random_range(0.8..1.4), rng.random_range(-30f64..30.0).to_radians());
                    (start, Target::Write { t_world_letter, scale, rotation })
                }
                Task::ScrewDriving => {
                    let turns: f64 = rng.random_range(0.5..1.5);
                    let axis = start.rotation * Vector3::z();
                    let slot =
                        start * man.spec.feature("slot").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
                    let turn = screw_drive(&slot, &axis, turns * std::f64::consts::TAU);
                    (turn * start, Target::Screw { depth: SCREW_LEAD * turns })
                }
            };
            let perception_seed: u64 = rng.random();
            let (perceived, perception_failed) = match perceive(man, &start, params.perception_noise, perception_seed) {
                Ok(p) => (p, None),
                Err(e) => (start, Some(e)),
            };
            // The goal is where the user wants the object, in the world; only the start is perceived.
            let mut config = TaskConfig::new(perceived, goal);
            if let Target::Stir { circles } = target {
                config.circles = Some(circles);
            }
            if let Target::Write { scale, rotation, .. } = target {
                config.scale = Some(scale);
                config.rotation = Some(rotation);
            }
            TrialSetup { t_world_man_start: start, config, t_ee_tool, target, perception_failed }
        })
        .collect()
}

fn extent_xy(object: &SceneObject) -> f64 {
    let (lo, hi) = object.mesh.bounds();
    (hi.x - lo.x).max(hi.y - lo.y)
}

/// The manipulandum's start pose as the planner sees it: the truth for perfect perception (`noise` 0), else the two
/// simulated depth sensors with `noise` metres of depth noise, table removal, background subtraction and
/// registration of the mesh ([`crate::perception`]). A small object that the default resolution barely sees is
/// looked at again at twice the resolution (a closer look, as a person would take).
fn perceive(man: &SceneObject, t_world_man: &Pose, noise: f64, seed: u64) -> Result<Pose, String> {
    if noise <= 0.0 {
        return Ok(*t_world_man);
    }
    let mut scene = crate::sensor::Scene::with_table();
    let index = scene.add(std::sync::Arc::new(man.clone()), *t_world_man);
    let mode = crate::perception::PerceptionMode::sensors(noise);
    match crate::perception::estimate_pose(&scene, index, mode, seed) {
        Ok(e) => Ok(e.t_world_object),
        Err(crate::perception::PerceptionError::NotSeen { .. }) => {
            let closer = crate::perception::PerceptionConfig::with_intrinsics(
                crate::sensor::CameraIntrinsics::azure_kinect_nfov(2),
            )
            .map_err(|e| e.to_string())?;
            crate::perception::estimate_pose_with(&scene, index, mode, &closer, seed)
                .map(|e| e.t_world_object)
                .map_err(|e| format!("perception: {e}"))
        }
        Err(e) => Err(format!("perception: {e}")),
    }
}

/// An arm at its base pose around the table, with its IK solver and a home configuration above the workspace.
pub struct Arm {
    /// The robot of tristar-robot.
    pub robot: Robot,
    /// Where every trial starts: the flange 0.3 m above the workspace centre, pointing down.
    pub q_home: Vec<f64>,
}

impl Arm {
    /// Loads a shipped arm by its name in `models/robots/placements.ron`.
    pub fn shipped(name: &str) -> Result<Self, ScenarioError> {
        let dir = shipped_models_dir();
        let placements =
            Placements::from_file(dir.join("placements.ron")).map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let (chain, t_world_base) =
            placements.load_chain(name, &dir).map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let solver = IkSolver::new(chain);
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let t_world_home = Pose::from_parts(Translation3::new(0.0, 0.0, 0.3), down);
        let seed = vec![0.0; solver.chain().dof()];
        let q_home = solver
            .solve(&(t_world_base.inverse() * t_world_home), &seed)
            .map_err(|e| ScenarioError::Robot(format!("{name} cannot reach its home pose: {e}")))?
            .q;
        Ok(Self { robot: Robot { name: name.to_string(), solver, collision: None, t_world_base }, q_home })
    }

    /// The tool poses `t_world_tool` of an executed joint trajectory held with `t_ee_tool`.
    pub fn tool_poses(&self, joints: &[Vec<f64>], t_ee_tool: &Pose) -> Vec<Pose> {
        let chain = self.robot.solver.chain();
        joints
            .iter()
            .filter_map(|q| chain.fk(q).ok())
            .map(|t_base_ee| self.robot.t_world_base * t_base_ee * t_ee_tool)
            .collect()
    }
}

/// Runs one trial with one method.
pub fn run_trial(
    setup: &TaskSetup,
    arm: &Arm,
    trial: &TrialSetup,
    index: usize,
    method: Method,
    params: &ScenarioParams,
) -> TrialResult {
    let mut result =
        TrialResult { task: setup.task, method, index, candidates: 0, aborted: None, cut: vec![], outcome: None };
    if let Some(why) = &trial.perception_failed {
        result.aborted = Some(why.clone());
        return result;
    }
    let candidates: Vec<ToolTrajectory> = match method {
        Method::TriStar => match setup
            .skill
            .apply(&trial.config, &ApplyParams { range_step: params.range_step, ..ApplyParams::default() })
        {
            Ok(c) => c.into_iter().map(|c| c.trajectory).collect(),
            Err(e) => {
                result.aborted = Some(format!("the skill could not be applied: {e}"));
                return result;
            }
        },
        Method::Baseline => match baseline(setup, trial, index) {
            Some(t) => vec![t],
            None => {
                result.aborted = Some("the replayed demonstration has too few keyframes".to_string());
                return result;
            }
        },
    };
    result.candidates = candidates.len();
    let plan =
        match plan_execution(&arm.robot, &candidates, &trial.t_ee_tool, &arm.q_home, &ExecutionOptions::default()) {
            Ok(p) => p,
            Err(e) => {
                result.aborted = Some(e.to_string());
                return result;
            }
        };
    result.cut = plan
        .cuts
        .iter()
        .map(|c| format!("{:?}: {} of {} waypoints", c.component, c.waypoints_cut, c.waypoints_total))
        .collect();
    let executed = arm.tool_poses(&plan.joint_trajectory(), &trial.t_ee_tool);
    let target = match trial.target {
        Target::Cut { .. } => cut_across(setup, trial, &executed).unwrap_or_else(|| trial.target.clone()),
        _ => trial.target.clone(),
    };
    let eval = Trial {
        task: setup.task,
        tool: &setup.tool,
        manipulandum: &setup.manipulandum,
        t_world_man_start: trial.t_world_man_start,
        executed: &executed,
        target: &target,
    };
    match evaluate(&eval) {
        Ok(o) => result.outcome = Some(o),
        Err(e) => result.aborted = Some(format!("evaluation failed: {e}")),
    }
    result
}

/// The intended cut of a trial: across the putty, along the direction the blade's edge had where it went deepest,
/// through the point below the edge's middle there when that lies within [`CUT_PLACEMENT`] of the putty's centre
/// (else through the centre). Cutting is Non-Pose-Based, so any heading halves the putty; the robot chooses one
/// among the candidates, and what is scored is whether the cut it made went all the way across at full depth, near
/// the middle. The line is read from the executed trajectory (what a person watching would see), never from the
/// plan. `None` when the tool has no edge or nothing was executed.
fn cut_across(setup: &TaskSetup, trial: &TrialSetup, executed: &[Pose]) -> Option<Target> {
    let a = setup.tool.spec.feature("edge_start")?.point;
    let b = setup.tool.spec.feature("edge_end")?.point;
    let deepest = executed
        .iter()
        .min_by(|p, q| (*p * nalgebra::center(&a, &b)).z.total_cmp(&(*q * nalgebra::center(&a, &b)).z))?;
    let d = deepest * b - deepest * a;
    let d = Vector3::new(d.x, d.y, 0.0).try_normalize(1e-9)?;
    let centre = trial.t_world_man_start.translation.vector;
    let mid = deepest * nalgebra::center(&a, &b);
    let offset = Vector3::new(mid.x - centre.x, mid.y - centre.y, 0.0);
    let across = offset - d * offset.dot(&d);
    let c = if across.norm() <= CUT_PLACEMENT { centre + across } else { centre };
    let half = extent_xy(&setup.manipulandum);
    Some(Target::Cut { start: (c - d * half).into(), end: (c + d * half).into() })
}

/// How far from the putty's centre a cut may run and still count as the intended one (m).
pub const CUT_PLACEMENT: f64 = 0.01;

/// The paper's Star 1 baseline: a random demonstration's tool keyframes, re-anchored on the perceived start pose,
/// executed as the end-effector path they had with the demonstrations' grasp (so the tool actually held with another
/// grasp follows another path), interpolated at 1° / 1 mm. The first segment is its preparation, the last its
/// finishing, the rest functional.
pub fn baseline(setup: &TaskSetup, trial: &TrialSetup, index: usize) -> Option<ToolTrajectory> {
    let mut rng = ChaCha8Rng::seed_from_u64(0xba5e ^ index as u64 ^ demo_seed(setup.task));
    let demo = &setup.demonstrations[rng.random_range(0..setup.demonstrations.len())];
    if demo.keyframes.len() < 3 {
        return None;
    }
    let t_world_man = trial.config.t_world_man_start;
    // End-effector keyframes of the replay, then the tool poses they give with the grasp actually held.
    let t_train_tool_ee = setup.training_grasp.inverse();
    let tool_keyframes: Vec<Pose> = demo
        .keyframes
        .iter()
        .map(|k| t_world_man * demo.t_world_man_start.inverse() * k * t_train_tool_ee * trial.t_ee_tool)
        .collect();
    let step = InterpolationStep::default();
    let segment = |a: &Pose, b: &Pose| interpolate(a, b, &step).unwrap_or_else(|_| vec![*a, *b]);
    let n = tool_keyframes.len();
    let preparation = segment(&tool_keyframes[0], &tool_keyframes[1]);
    let mut functional = vec![tool_keyframes[1]];
    for w in tool_keyframes[1..n - 1].windows(2) {
        functional.extend(segment(&w[0], &w[1]).into_iter().skip(1));
    }
    let finishing: Vec<Pose> = segment(&tool_keyframes[n - 2], &tool_keyframes[n - 1]).into_iter().skip(1).collect();
    ToolTrajectory::from_components(&preparation[..preparation.len() - 1], &[], &functional, &finishing).ok()
}

/// Runs every trial of one task with both methods.
pub fn run_task(task: Task, arm: &Arm, params: &ScenarioParams) -> Result<Vec<TrialResult>, ScenarioError> {
    let setup = TaskSetup::learn(task)?;
    let trials = trials(&setup, params);
    let mut out = Vec::new();
    for method in [Method::TriStar, Method::Baseline] {
        for (i, t) in trials.iter().enumerate() {
            out.push(run_trial(&setup, arm, t, i, method, params));
        }
    }
    Ok(out)
}

/// Component labels of a trajectory, for reports.
pub fn component_name(c: Component) -> &'static str {
    match c {
        Component::Preparation => "preparation",
        Component::Contact => "contact",
        Component::Functional => "functional",
        Component::Finishing => "finishing",
    }
}
