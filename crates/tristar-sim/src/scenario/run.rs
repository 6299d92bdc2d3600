//! Running trials, conditions and whole scenarios.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use rayon::prelude::*;
use tristar_geom::Pose;
use tristar_geom::tool_trajectory::ToolLine;
use tristar_percept::segmentation::segment_labels;
use tristar_robot::{Arm, HeldPlan, HeldTool, hold_tool, plan_execution, training_grasp};
use tristar_skill::alignment::{AlignmentObject, ThreeStepAlignment};
use tristar_skill::substitute::{SubstituteObjects, SubstitutionPlan, plan_substitution, random_substitution};
use tristar_skill::{ApplyParams, Candidate, ToolTrajectory};

use super::arm::{demonstrated_poses, tool_model};
use super::record::{
    JointWaypoint, LetterTarget, ObjectRecord, PoseJson, RECORD_VERSION, RobotRecord, TimedPose, TrialRecord,
    nominal_times,
};
use super::setup::sample;
use super::trials::extent_xy;
use super::{
    Method, Objects, Scenario, ScenarioError, ScenarioParams, TaskSetup, ToolModels, TrialResult, TrialSetup,
    arm_from_spec, baseline, trials,
};
use crate::evaluate::{Target, Trial, evaluate};
use crate::teacher::demo_seed;
use crate::world::SceneObject;
use crate::{Shipped, Task};

/// A task as one scenario runs it: the learned skill, the tool held and the manipulandum acted on, and for
/// substitutes the three-step alignment's plan.
pub struct TaskRun<'a> {
    /// The learned skill, with its source objects and demonstrations.
    pub setup: &'a TaskSetup,
    /// The tool held (the truth: what the evaluators score with).
    pub tool: SceneObject,
    /// The tool as the planner knows it: the true model, or its scan with `tool_models: scanned`. The grasp choice,
    /// the touch adjustment and the execution plan (the held tool's collision points and kept line) use this one.
    pub planner_tool: SceneObject,
    /// The manipulandum.
    pub manipulandum: SceneObject,
    /// The grasp of the held tool that the demonstrations imply ([`training_grasp`]); trials vary it.
    pub training_grasp: Pose,
    /// For substitute objects (Star 2): the alignment's plan and the substitutes' surfaces.
    pub substitution: Option<Substitutes>,
    /// How the arm holds the tool for this task, once `TaskRun::held_by` chose it ([`hold_tool`]): trials run
    /// on its arm (at the base pose it stands at) instead of the one passed to them.
    pub held: Option<HeldTool>,
}

/// The substitutes of a Star 2 task run.
pub struct Substitutes {
    /// The three-step alignment's mappings and contact areas.
    pub plan: SubstitutionPlan,
    /// The substitute tool's sampled surface, in its frame (the baseline draws its random contact from it).
    pub tool_points: Vec<nalgebra::Point3<f64>>,
    /// The substitute manipulandum's sampled surface, in its frame.
    pub manipulandum_points: Vec<nalgebra::Point3<f64>>,
    /// The segment of each of `tool_points` ([`tristar_percept::segmentation::segment_labels`]); `None` when the tools were not segmented.
    pub tool_segments: Option<Vec<usize>>,
    /// The segment of each of the skill's source tool points (`skill.geometry.tool_points`).
    pub source_tool_segments: Option<Vec<usize>>,
}

impl<'a> TaskRun<'a> {
    /// The task with its source objects (Star 1 and Star 3).
    pub fn source(setup: &'a TaskSetup) -> Self {
        Self {
            setup,
            tool: setup.tool.clone(),
            planner_tool: setup.tool.clone(),
            manipulandum: setup.manipulandum.clone(),
            training_grasp: setup.training_grasp,
            substitution: None,
            held: None,
        }
    }

    /// The task with the objects `scenario` names; substitutes are aligned with the source objects here (once per
    /// scenario and task: the alignment works on the object models, not on a trial's sensor data).
    ///
    /// The tools are segmented by the paper's sweep ([`tristar_percept::segmentation::segment_labels`]), so that each tool's action part is the
    /// segment holding its contact area (paper 2.3.1).
    pub fn prepare(scenario: &Scenario, setup: &'a TaskSetup) -> Result<Self, ScenarioError> {
        Self::prepare_with(scenario, setup, true)
    }

    /// [`TaskRun::prepare`], with the tools segmented (`segmented`) or each taken as one segment (the action part
    /// is then the whole tool; for comparisons).
    pub(crate) fn prepare_with(
        scenario: &Scenario,
        setup: &'a TaskSetup,
        segmented: bool,
    ) -> Result<Self, ScenarioError> {
        let task = setup.task;
        if scenario.objects == Objects::Source {
            return Ok(Self::source(setup));
        }
        let (tool, manipulandum) = scenario.objects_for(&setup.shipped, task)?;
        let same = |a: &SceneObject, b: &SceneObject| a.spec.name == b.spec.name && a.mesh_file == b.mesh_file;
        if same(&tool, &setup.tool) && same(&manipulandum, &setup.manipulandum) {
            return Ok(Self::source(setup));
        }
        // With `tool_models: scanned` the planner knows the substitute tool only by its scan; the trials still
        // execute and score with the true tool.
        let scanned;
        let tool_model = match scenario.tool_models {
            ToolModels::True => &tool,
            ToolModels::Scanned => {
                scanned = crate::scanning::scanned_model(&tool, &scenario.scan.params(scenario.seed))?;
                &scanned
            }
        };
        let tool_points = sample(tool_model, 21)?;
        let man_points = sample(&manipulandum, 22)?;
        // Both tools segmented on the models the planner knows (a scanned tool by its scan); the source tool's
        // labels are those of the skill's own samples of it.
        let (tool_labels, source_labels) = if segmented {
            let g = setup.skill.geometry.as_ref().ok_or(ScenarioError::Substitute {
                task,
                source: tristar_skill::substitute::SubstituteError::MissingGeometry("geometry"),
            })?;
            (
                Some(segment_labels(&tool_model.mesh, &tool_points)?),
                Some(segment_labels(&setup.tool.mesh, &g.tool_points)?),
            )
        } else {
            (None, None)
        };
        // The robot knows where it holds each tool (at its handle) and that the manipulanda rest upright on the
        // table: the alignment uses both (see ThreeStepAlignment::manipulandum_up, AlignmentObject::anchor).
        let handle = |o: &SceneObject| o.spec.feature("handle").map(|f| f.point);
        let tool_object =
            AlignmentObject { points: &tool_points, segments: tool_labels.as_deref(), anchor: handle(&tool) };
        let objects = SubstituteObjects {
            tool: tool_object,
            manipulandum: AlignmentObject::new(&man_points),
            source_tool_segments: source_labels.as_deref(),
            source_tool_anchor: handle(&setup.tool),
        };
        let params = ThreeStepAlignment { manipulandum_up: Some(Vector3::z()), ..ThreeStepAlignment::default() };
        let plan = plan_substitution(&setup.skill, &objects, &params)
            .map_err(|source| ScenarioError::Substitute { task, source })?;
        let poses = demonstrated_poses(&setup.demonstrations, &plan.substitution.t_srctool_subtool);
        let kept = kept_line(setup, Some(&plan.substitution.t_srctool_subtool));
        let training_grasp = training_grasp(&super::arm::tool_model(tool_model, kept), &poses);
        let planner_tool = tool_model.clone();
        Ok(Self {
            setup,
            tool,
            planner_tool,
            manipulandum,
            training_grasp,
            substitution: Some(Substitutes {
                plan,
                tool_points,
                manipulandum_points: man_points,
                tool_segments: tool_labels,
                source_tool_segments: source_labels,
            }),
            held: None,
        })
    }

    /// The run with the base pose and the grasp `arm` chooses for the held tool over the demonstrated tool poses
    /// ([`hold_tool`]; the grasp is [`tristar_robot::best_grasp`]'s): the skills are tool poses, and each arm holds the
    /// tool in its own gripper, standing where it reaches the task.
    pub(crate) fn held_by(mut self, arm: &Arm) -> Self {
        let t_srctool_tool =
            self.substitution.as_ref().map_or_else(Pose::identity, |s| s.plan.substitution.t_srctool_subtool);
        let poses = demonstrated_poses(&self.setup.demonstrations, &t_srctool_tool);
        let held = hold_tool(arm, &tool_model(&self.planner_tool, self.kept_line()), &poses);
        self.training_grasp = held.t_ee_tool;
        self.held = Some(held);
        self
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.setup.task
    }

    /// The line an arm with fewer than 6 joints keeps on the held tool: the skill's
    /// ([`tristar_skill::Skill::kept_tool_line`]), carried onto a substitute by the alignment's mapping.
    pub fn kept_line(&self) -> ToolLine {
        kept_line(self.setup, self.substitution.as_ref().map(|s| &s.plan.substitution.t_srctool_subtool))
    }
}

/// The skill's kept line in the frame of the tool held at `t_srctool_tool` in the source tool's frame (the source
/// tool itself for `None`).
fn kept_line(setup: &TaskSetup, t_srctool_tool: Option<&Pose>) -> ToolLine {
    let line = setup.skill.kept_tool_line(&setup.tool.spec.handle_line());
    let Some(t) = t_srctool_tool else { return line };
    let t_tool_srctool = t.inverse();
    ToolLine { point: t_tool_srctool * line.point, direction: t_tool_srctool.rotation * line.direction, ..line }
}

/// A trial's result and its record.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRun {
    /// The scored result.
    pub result: TrialResult,
    /// Everything it did, for replay.
    pub record: TrialRecord,
}

/// The candidates of one trial, by method and objects.
fn candidates_of(
    run: &TaskRun,
    trial: &TrialSetup,
    index: usize,
    method: Method,
    params: &ScenarioParams,
) -> Result<Vec<(ToolTrajectory, Option<Pose>)>, String> {
    let apply = ApplyParams { range_step: params.range_step, ..ApplyParams::default() };
    let skill = &run.setup.skill;
    let keep = |c: Vec<Candidate>| c.into_iter().map(|c| (c.trajectory, Some(c.t_tool_man))).collect();
    // The touch adjustment measures the tool-object gap on the models the robot holds (those a real system
    // registers to its sensor data; the tool's scan when it knows the tool only by it), not on point samples.
    let meshes = tristar_skill::ContactMeshes { tool: &run.planner_tool.mesh, manipulandum: &run.manipulandum.mesh };
    match (method, &run.substitution) {
        (Method::TriStar, None) => skill
            .apply_with_meshes(&trial.config, &apply, Some(meshes))
            .map(keep)
            .map_err(|e| format!("the skill could not be applied: {e}")),
        (Method::TriStar, Some(sub)) => skill
            .substitute_with_meshes(&sub.plan.substitution, &trial.config, &apply, Some(meshes))
            .map(keep)
            .map_err(|e| format!("the skill could not be applied to the substitutes: {e}")),
        (Method::Baseline, None) => baseline(run, trial, index)
            .map(|t| vec![(t, None)])
            .ok_or_else(|| "the replayed demonstration has too few keyframes".to_string()),
        (Method::Baseline, Some(sub)) => {
            let seed = params.seed ^ 0xba5e_0002 ^ (index as u64) << 8 ^ demo_seed(run.task());
            let random = random_substitution(skill, &sub.tool_points, &sub.manipulandum_points, seed)
                .map_err(|e| format!("no random substitution: {e}"))?;
            // The functional rescale as TRI-STAR's: it is the skill's, not the mapping's.
            let random = tristar_skill::Substitution { support: sub.plan.substitution.support, ..random };
            skill
                .substitute(&random, &trial.config, &apply)
                .map(keep)
                .map_err(|e| format!("the randomly substituted skill could not be applied: {e}"))
        }
    }
}

/// Runs one trial with one method: candidates, execution rules, execution, score, and the record.
pub fn run_trial(
    run: &TaskRun,
    arm: &Arm,
    trial: &TrialSetup,
    index: usize,
    method: Method,
    params: &ScenarioParams,
) -> TrialRun {
    let held_arm = run.held.as_ref().map(|h| &h.arm);
    let arm = held_arm.unwrap_or(arm);
    let task = run.task();
    let mut result = TrialResult { task, method, index, candidates: 0, aborted: None, cut: vec![], outcome: None };
    let mut record = empty_record(run, arm, trial, index, method);
    let done = |result: TrialResult, mut record: TrialRecord| {
        record.aborted.clone_from(&result.aborted);
        record.cut.clone_from(&result.cut);
        record.outcome.clone_from(&result.outcome);
        record.candidates = result.candidates;
        TrialRun { result, record }
    };
    if let Some(why) = &trial.perception_failed {
        result.aborted = Some(why.clone());
        return done(result, record);
    }
    let candidates = match candidates_of(run, trial, index, method, params) {
        Ok(c) => c,
        Err(why) => {
            result.aborted = Some(why);
            return done(result, record);
        }
    };
    result.candidates = candidates.len();
    let trajectories: Vec<ToolTrajectory> = candidates.iter().map(|(t, _)| t.clone()).collect();
    // The robot plans with the grasp it believes and holds the tool at the true one: at its own base and grasp, or
    // (a mobile base whose plan does not run in full there) at the first station where it does, else the one that
    // cuts least (HeldTool::plan).
    let believed = &trial.t_ee_tool_believed;
    let tool = tool_model(&run.planner_tool, run.kept_line());
    let planned = match &run.held {
        Some(held) => held.plan(&tool, &trajectories, believed, None),
        None => plan_execution(&arm.robot, &trajectories, believed, &arm.q_home, &arm.execution_options(&tool))
            .map(|plan| HeldPlan { arm: arm.clone(), t_ee_tool: *believed, plan }),
    };
    let (arm, t_ee_tool_believed, t_ee_tool, plan) = match planned.map(|HeldPlan { arm, t_ee_tool, plan }| {
        // the true grasp at the station planned for: the same error the belief has at the trial's grasp
        (arm, t_ee_tool, t_ee_tool * believed.inverse() * trial.t_ee_tool, plan)
    }) {
        Ok(p) => p,
        Err(e) => {
            result.aborted = Some(e.to_string());
            return done(result, record);
        }
    };
    let arm = &arm;
    record.robot.t_world_base = PoseJson::from(&arm.robot.t_world_base);
    record.t_ee_tool = PoseJson::from(&t_ee_tool);
    record.t_ee_tool_believed = Some(PoseJson::from(&t_ee_tool_believed));
    result.cut = plan
        .cuts
        .iter()
        .map(|c| format!("{:?}: {} of {} waypoints", c.component, c.waypoints_cut, c.waypoints_total))
        .collect();
    let joints: Vec<Vec<f64>> = std::iter::once(arm.q_home.clone()).chain(plan.joint_trajectory()).collect();
    let tools = arm.tool_poses(&joints, &t_ee_tool);
    let times = nominal_times(&joints, &tools);
    record.chosen_candidate = Some(plan.candidate);
    record.chosen_contact = candidates[plan.candidate].1.as_ref().map(PoseJson::from);
    let components = std::iter::once("approach").chain(plan.waypoints.iter().map(|w| w.component.name()));
    record.joint_trajectory = joints
        .iter()
        .zip(&times)
        .zip(components)
        .map(|((q, &time), c)| JointWaypoint { time, q: q.clone(), component: c.to_string() })
        .collect();
    record.tool_trajectory =
        tools.iter().zip(&times).map(|(p, &time)| TimedPose { time, pose: PoseJson::from(p) }).collect();
    // What is scored: the executed path, from the first executed waypoint (the free move from home is a motion
    // planner's business, as in the paper).
    let executed = &tools[1.min(tools.len())..];
    let target = match trial.target {
        Target::Cut { .. } => cut_across(run, trial, executed).unwrap_or_else(|| trial.target.clone()),
        _ => trial.target.clone(),
    };
    let eval = Trial {
        task,
        tool: &run.tool,
        manipulandum: &run.manipulandum,
        t_world_man_start: trial.t_world_man_start,
        executed,
        target: &target,
    };
    match evaluate(&eval) {
        Ok(o) => result.outcome = Some(o),
        Err(e) => result.aborted = Some(format!("evaluation failed: {e}")),
    }
    done(result, record)
}

fn empty_record(run: &TaskRun, arm: &Arm, trial: &TrialSetup, index: usize, method: Method) -> TrialRecord {
    let chain = arm.robot.solver.chain();
    let shipped = &run.setup.shipped;
    let mesh = |o: &SceneObject| {
        let file = o.mesh_file.clone().unwrap_or_else(|| shipped.objects_dir().join(format!("{}.obj", o.spec.name)));
        shipped.record_path(&file)
    };
    let goal = (trial.config.t_world_man_goal != trial.t_world_man_start)
        .then(|| PoseJson::from(&trial.config.t_world_man_goal));
    TrialRecord {
        version: RECORD_VERSION,
        scenario: String::new(),
        task: run.task(),
        method,
        condition: String::new(),
        index,
        robot: RobotRecord {
            name: arm.robot.name.clone(),
            urdf: shipped.record_path(&arm.urdf),
            base_link: chain.base_link().to_string(),
            tip_link: chain.tip_link().to_string(),
            t_world_base: PoseJson::from(&arm.robot.t_world_base),
            joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
        },
        t_ee_tool: PoseJson::from(&trial.t_ee_tool),
        t_ee_tool_believed: Some(PoseJson::from(&trial.t_ee_tool_believed)),
        objects: vec![
            ObjectRecord {
                id: run.tool.spec.name.clone(),
                role: "tool".to_string(),
                mesh: mesh(&run.tool),
                t_world_start: None,
                t_world_goal: None,
            },
            ObjectRecord {
                id: run.manipulandum.spec.name.clone(),
                role: "manipulandum".to_string(),
                mesh: mesh(&run.manipulandum),
                t_world_start: Some(PoseJson::from(&trial.t_world_man_start)),
                t_world_goal: goal,
            },
        ],
        letter: match trial.target {
            Target::Write { t_world_letter, scale, rotation } => {
                Some(LetterTarget { t_world_letter: PoseJson::from(&t_world_letter), scale, rotation })
            }
            _ => None,
        },
        perceived_start: PoseJson::from(&trial.config.t_world_man_start),
        candidates: 0,
        chosen_candidate: None,
        chosen_contact: None,
        joint_trajectory: Vec::new(),
        tool_trajectory: Vec::new(),
        aborted: None,
        cut: Vec::new(),
        outcome: None,
    }
}

/// The intended cut of a trial: across the putty, along the direction the blade's edge (of a blade with two, the
/// one that went deeper) had where it went deepest, through the point below the edge's middle there when that lies
/// within [`CUT_PLACEMENT`] of the putty's centre (else through the centre). Cutting is Non-Pose-Based, so any heading halves the putty; the robot chooses one
/// among the candidates, and what is scored is whether the cut it made went all the way across at full depth, near
/// the middle. The line is read from the executed trajectory (what a person watching would see), never from the
/// plan. `None` when the tool has no edge or nothing was executed.
fn cut_across(run: &TaskRun, trial: &TrialSetup, executed: &[Pose]) -> Option<Target> {
    let spec = &run.tool.spec;
    let mut edges = vec![(spec.feature("edge_start")?.point, spec.feature("edge_end")?.point)];
    if let (Some(a), Some(b)) = (spec.feature("edge_back_start"), spec.feature("edge_back_end")) {
        edges.push((a.point, b.point)); // a blade symmetric side for side cuts with either edge
    }
    let height = |p: &Pose, (a, b): &(nalgebra::Point3<f64>, nalgebra::Point3<f64>)| (p * nalgebra::center(a, b)).z;
    let (deepest, (a, b)) = executed
        .iter()
        .flat_map(|p| edges.iter().map(move |e| (p, *e)))
        .min_by(|x, y| height(x.0, &x.1).total_cmp(&height(y.0, &y.1)))?;
    let d = deepest * b - deepest * a;
    let d = Vector3::new(d.x, d.y, 0.0).try_normalize(1e-9)?;
    let centre = trial.t_world_man_start.translation.vector;
    let mid = deepest * nalgebra::center(&a, &b);
    let offset = Vector3::new(mid.x - centre.x, mid.y - centre.y, 0.0);
    let across = offset - d * offset.dot(&d);
    let c = if across.norm() <= CUT_PLACEMENT { centre + across } else { centre };
    let half = extent_xy(&run.manipulandum);
    Some(Target::Cut { start: (c - d * half).into(), end: (c + d * half).into() })
}

/// How far from the putty's centre a cut may run and still count as the intended one (m).
pub(crate) const CUT_PLACEMENT: f64 = 0.01;

fn run_condition_with(
    run: &TaskRun,
    arm: &Arm,
    params: &ScenarioParams,
    methods: &[Method],
    on_trial: &(dyn Fn(&TrialResult) + Sync),
) -> Vec<TrialRun> {
    let trials = trials(run, params);
    let jobs: Vec<(Method, usize)> = methods.iter().flat_map(|&m| (0..trials.len()).map(move |i| (m, i))).collect();
    jobs.into_par_iter()
        .map(|(m, i)| {
            let r = run_trial(run, arm, &trials[i], i, m, params);
            on_trial(&r.result);
            r
        })
        .collect()
}

/// The trials of one task under one perception condition of a scenario.
#[derive(Debug, Clone)]
pub struct ConditionResult {
    /// The task.
    pub task: Task,
    /// The condition's label (`"perfect"`, `"noise 2 mm"`).
    pub condition: String,
    /// Every trial, in (method, trial) order.
    pub trials: Vec<TrialRun>,
}

/// A trial as it finishes, for progress reports: its scenario, condition and result.
#[derive(Debug, Clone, Copy)]
pub struct FinishedTrial<'a> {
    /// The scenario's name.
    pub scenario: &'a str,
    /// The perception condition's label (`"perfect"`, `"noise 2 mm"`).
    pub condition: &'a str,
    /// The trial's result.
    pub result: &'a TrialResult,
}

/// The results of one scenario.
#[derive(Debug, Clone)]
pub struct ScenarioResult {
    /// The scenario as run.
    pub scenario: Scenario,
    /// Per task and condition, in the scenario's (task, condition) order.
    pub conditions: Vec<ConditionResult>,
    /// With substitute objects (Star 2): per task, the contact areas the three-step alignment mapped, for the
    /// report's Figure 9.
    pub contact_maps: Vec<crate::plot::ContactMap>,
    /// The `tip` feature of each tool its trials held (from the tool's sidecar), by name, in the tool's frame.
    pub tool_tips: BTreeMap<String, nalgebra::Point3<f64>>,
}

/// Runs scenarios on the models of `shipped`: each task is learned once for all of them, then every (scenario, task, condition) and within it
/// every trial runs on rayon's pool. `on_trial` is called as each trial finishes (for progress bars), from any
/// thread. The results come in scenario, task, condition, method and trial order, and are the same for any number
/// of threads.
pub fn run_scenarios(
    shipped: &Shipped,
    scenarios: &[Scenario],
    on_trial: &(dyn Fn(&FinishedTrial) + Sync),
) -> Result<Vec<ScenarioResult>, ScenarioError> {
    let mut tasks: Vec<Task> = scenarios.iter().flat_map(|s| s.tasks.iter().copied()).collect();
    tasks.sort();
    tasks.dedup();
    let learned: BTreeMap<Task, TaskSetup> = tasks
        .par_iter()
        .map(|&t| TaskSetup::learn(shipped, t).map(|s| (t, s)))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .collect();
    let arms: Vec<Arm> = scenarios.iter().map(|s| arm_from_spec(shipped, &s.robot)).collect::<Result<_, _>>()?;
    let runs: Vec<Vec<TaskRun>> = scenarios
        .iter()
        .zip(&arms)
        .map(|(s, arm)| {
            s.tasks
                .par_iter()
                .map(|t| TaskRun::prepare(s, &learned[t]).map(|r| r.held_by(arm)))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, usize, usize)> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(s, sc)| (0..sc.tasks.len()).flat_map(move |t| (0..sc.perception.len()).map(move |p| (s, t, p))))
        .collect();
    let results: Vec<ConditionResult> = jobs
        .par_iter()
        .map(|&(s, t, p)| {
            let sc = &scenarios[s];
            let perception = &sc.perception[p];
            let params = ScenarioParams::of(sc, perception);
            let condition = perception.label();
            let finished = |result: &TrialResult| {
                on_trial(&FinishedTrial { scenario: &sc.name, condition: &condition, result });
            };
            let mut trials = run_condition_with(&runs[s][t], &arms[s], &params, &sc.methods, &finished);
            for r in &mut trials {
                r.record.scenario.clone_from(&sc.name);
                r.record.condition.clone_from(&condition);
            }
            ConditionResult { task: sc.tasks[t], condition, trials }
        })
        .collect();
    let mut results = results.into_iter();
    Ok(scenarios
        .iter()
        .zip(&runs)
        .map(|(sc, runs)| ScenarioResult {
            scenario: sc.clone(),
            conditions: results.by_ref().take(sc.tasks.len() * sc.perception.len()).collect(),
            contact_maps: runs.iter().filter_map(|r| crate::plot::ContactMap::of(r, &sc.objects_label())).collect(),
            tool_tips: runs
                .iter()
                .filter_map(|r| r.tool.spec.feature("tip").map(|f| (r.tool.spec.name.clone(), f.point)))
                .collect(),
        })
        .collect())
}
