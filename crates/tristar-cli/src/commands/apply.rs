//! `tristar apply`: a skill applied to a task configuration (paper 2.2.2): the candidate tool trajectories, one per
//! contact pose, and with an arm the joint trajectory the execution rules choose (paper 2.4).
//!
//! Formats (`--format`, or from the extension of `-o`):
//! * `text` (default on a terminal): a summary;
//! * `csv`: without an arm, `candidate,waypoint,component,x,y,z,qx,qy,qz,qw` (every tool pose `t_world_tool` of
//!   every candidate); with an arm, `step,component,waypoint,<joint names>,x,y,z,qx,qy,qz,qw` (the executed joint
//!   trajectory, and the tool pose it gives by forward kinematics and the grasp; `waypoint` is the index into the
//!   chosen candidate's trajectory, empty for poses interpolated between two);
//! * `json`: `{"task", "category", "candidates": [{"index", "contact_angle", "t_tool_man", "touch_offset",
//!   "waypoints": [{"component", "pose"}]}], "execution": {...}}` with `execution` only with an arm: `robot`,
//!   `joint_names`, `grasp`, `start_joints`, `candidate`, `joint_motion`, `cuts`, `reports` and `trajectory`
//!   (`[{"component", "waypoint", "joints", "tool_pose"}]`). Poses are `[x, y, z, qx, qy, qz, qw]`.
//! * `joint-trajectory` (with an arm): the executed joint trajectory as a `trajectory_msgs/JointTrajectory`
//!   (`header.frame_id` the base link, `joint_names`, `points` of `positions`, `velocities`, `accelerations` and
//!   `time_from_start` `{sec, nanosec}`), timed by `tristar_robot::time_parameterise` within each joint's URDF
//!   velocity limit and an acceleration limit (`--max-acceleration`, or per joint from a MoveIt
//!   `joint_limits.yaml`, `--joint-limits`), each scaled by `--velocity-scale` / `--acceleration-scale`; YAML
//!   when `-o` ends in `.yaml` or `.yml` (what `ros2 topic pub` and a MoveIt or UR driver take), else JSON.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::ValueEnum;
use serde_json::{Value, json};
use tristar_geom::Pose;
use tristar_robot::ExecutionPlan;
use tristar_skill::{ApplyParams, Candidate, Component, Skill, Substitution, TaskConfig};

use super::files::{emit, read_config, read_skill};
use tristar_robot::Arm;

use super::robot::{RobotArgs, execute, hold, load_arm};
use super::{Exit, Failure, bad, finish, pose_values};

/// Output format of `apply` and `transfer`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DataFormat {
    /// A human-readable summary.
    Text,
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON document.
    Json,
    /// With an arm: the executed joint trajectory timed within the joints' limits, as a ROS
    /// `trajectory_msgs/JointTrajectory` (YAML when -o ends in .yaml or .yml, else JSON).
    JointTrajectory,
}

/// Arguments of `tristar apply`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar apply knocking.ron --config fixtures/configs/knocking.ron --format json -o candidates.json
  tristar apply knocking.ron --config fixtures/configs/knocking.ron --robot-name ur5e --format csv -o joints.csv
  tristar apply pushing.ron --config fixtures/configs/pushing.ron --robot models/robots/ur5e.urdf \\
      --base base_link --tip tool0 --base-pose -0.45,0,0,0,0,0,1 --grasp 0,0,0.15,1,0,0,0 --format json

CONFIG.ron is a task configuration (version 1): t_world_man_start and t_world_man_goal, each
(rotation: (qx, qy, qz, qw), translation: (x, y, z)) in metres in the world (table) frame, and the optional task
parameters circles (stirring), scale and rotation (writing, rad). Examples in fixtures/configs/.
Exit codes: 0 done (a trajectory cut short is reported on stderr), 1 no candidate's functional component can be
executed by the arm (each candidate's reason is printed), 2 bad input.")]
pub struct Args {
    /// The skill (RON, from `tristar learn`).
    #[arg(value_name = "SKILL.ron")]
    pub skill: PathBuf,
    /// The task configuration (RON).
    #[arg(long, value_name = "CONFIG.ron")]
    pub config: PathBuf,
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Step between the contact angles of a range class (degrees). The paper: 1.
    #[arg(long, default_value_t = 1.0, value_name = "DEG")]
    pub range_step: f64,
    /// A substitution from `tristar substitute --save`: the candidates are of the substitute tool acting on the
    /// substitute manipulandum, whose poses CONFIG.ron then gives (paper 2.3.2). Needs --grasp with an arm.
    #[arg(long, value_name = "FILE.ron")]
    pub substitution: Option<PathBuf>,
    /// Output format. Default: from the extension of -o (.csv, .json), else text.
    #[arg(long, value_enum)]
    pub format: Option<DataFormat>,
    /// Write the output here (atomically) instead of stdout; a summary goes to stdout.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// joint-trajectory: every joint's acceleration limit, rad/s² (URDF has none); a --joint-limits entry wins.
    /// Default 1.4, UR's default joint acceleration for `movej`.
    #[arg(long, value_name = "RAD_S2", default_value_t = 1.4)]
    pub max_acceleration: f64,
    /// joint-trajectory: a MoveIt `joint_limits.yaml` (`joint_limits: {NAME: {has_velocity_limits, max_velocity,
    /// has_acceleration_limits, max_acceleration}}`), overriding the URDF's velocities and --max-acceleration.
    #[arg(long, value_name = "FILE.yaml")]
    pub joint_limits: Option<PathBuf>,
    /// joint-trajectory: the share of the velocity limits to use, in (0, 1].
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub velocity_scale: f64,
    /// joint-trajectory: the share of the acceleration limits to use, in (0, 1].
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub acceleration_scale: f64,
}

/// One joint's entry of a MoveIt `joint_limits.yaml`.
#[derive(Debug, Default, serde::Deserialize)]
struct MoveItLimit {
    #[serde(default)]
    has_velocity_limits: bool,
    max_velocity: Option<f64>,
    #[serde(default)]
    has_acceleration_limits: bool,
    max_acceleration: Option<f64>,
}

#[derive(Debug, serde::Deserialize)]
struct MoveItLimits {
    joint_limits: std::collections::BTreeMap<String, MoveItLimit>,
}

/// The limits the joint trajectory is timed within (see the module docs).
fn joint_limits(args: &Args, arm: &Arm) -> Result<tristar_robot::JointLimits, Failure> {
    for (flag, s) in [("--velocity-scale", args.velocity_scale), ("--acceleration-scale", args.acceleration_scale)] {
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            return Err(bad(format!("{flag}: expected a share in (0, 1], got {s}")));
        }
    }
    if !(args.max_acceleration.is_finite() && args.max_acceleration > 0.0) {
        return Err(bad(format!("--max-acceleration: expected a value > 0 rad/s², got {}", args.max_acceleration)));
    }
    let moveit = match &args.joint_limits {
        Some(p) => {
            let text = super::files::read_text(p, "joint limits")?;
            let l: MoveItLimits =
                serde_yaml_ng::from_str(&text).map_err(|e| bad(format!("--joint-limits {}: {e}", p.display())))?;
            l.joint_limits
        }
        None => Default::default(),
    };
    let mut velocity = Vec::new();
    let mut acceleration = Vec::new();
    for joint in arm.chain().joints() {
        let entry = moveit.get(&joint.name);
        let v = entry.filter(|e| e.has_velocity_limits).and_then(|e| e.max_velocity).unwrap_or(joint.velocity);
        let a = entry
            .filter(|e| e.has_acceleration_limits)
            .and_then(|e| e.max_acceleration)
            .unwrap_or(args.max_acceleration);
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!(
                "joint `{}` has no velocity limit in the URDF; give it in --joint-limits",
                joint.name
            )));
        }
        if !(a.is_finite() && a > 0.0) {
            return Err(bad(format!("--joint-limits: joint `{}` has max_acceleration {a}", joint.name)));
        }
        velocity.push(v * args.velocity_scale);
        acceleration.push(a * args.acceleration_scale);
    }
    Ok(tristar_robot::JointLimits { velocity, acceleration })
}

/// The executed joint trajectory timed within `limits`, as a `trajectory_msgs/JointTrajectory`.
fn joint_trajectory(e: &Executed, limits: &tristar_robot::JointLimits) -> Result<Value, Failure> {
    let path: Vec<Vec<f64>> = e.plan.waypoints.iter().map(|w| w.q.clone()).collect();
    let timed = tristar_robot::time_parameterise(&path, limits).map_err(|err| bad(format!("timing: {err}")))?;
    let stamp = |t: f64| {
        let sec = t.floor();
        let nanosec = ((t - sec) * 1e9).round().min(999_999_999.0);
        json!({ "sec": sec as i64, "nanosec": nanosec as u32 })
    };
    let points: Vec<Value> = (0..timed.times.len())
        .map(|k| {
            json!({
                "positions": timed.positions[k],
                "velocities": timed.velocities[k],
                "accelerations": timed.accelerations[k],
                "effort": [],
                "time_from_start": stamp(timed.times[k]),
            })
        })
        .collect();
    Ok(json!({
        "header": { "stamp": { "sec": 0, "nanosec": 0 }, "frame_id": e.arm.chain().base_link() },
        "joint_names": e.arm.joint_names(),
        "points": points,
    }))
}

/// The format asked for, or the one the output file's extension implies.
pub fn resolve_format(format: Option<DataFormat>, output: Option<&Path>) -> Result<DataFormat, Failure> {
    if let Some(f) = format {
        return Ok(f);
    }
    match output.and_then(|p| p.extension()).map(|e| e.to_string_lossy().to_lowercase()) {
        None => Ok(DataFormat::Text),
        Some(e) if e == "csv" => Ok(DataFormat::Csv),
        Some(e) if e == "json" => Ok(DataFormat::Json),
        Some(e) if e == "txt" => Ok(DataFormat::Text),
        Some(e) if e == "yaml" || e == "yml" => Ok(DataFormat::JointTrajectory),
        Some(e) => Err(bad(format!("-o: cannot tell the format from the extension `.{e}`; give --format"))),
    }
}

/// A skill's candidates for a configuration (with a substitution: of the substitute objects).
pub fn candidates(
    skill: &Skill,
    config: &TaskConfig,
    range_step_deg: f64,
    substitution: Option<&Substitution>,
    path: &Path,
) -> Result<Vec<Candidate>, Failure> {
    if !(range_step_deg.is_finite() && range_step_deg > 0.0) {
        return Err(bad(format!("--range-step: expected a step > 0 degrees, got {range_step_deg}")));
    }
    let params = ApplyParams { range_step: range_step_deg.to_radians(), ..ApplyParams::default() };
    match substitution {
        None => skill.apply(config, &params).map_err(|e| bad(format!("{}: {e}", path.display()))),
        Some(s) => skill.substitute(s, config, &params).map_err(|e| bad(format!("{}: {e}", path.display()))),
    }
}

/// Reads a substitution (RON, from `tristar substitute --save`).
pub fn read_substitution(path: &Path) -> Result<Substitution, Failure> {
    let text = super::files::read_text(path, "substitution")?;
    ron::from_str(&text).map_err(|e| bad(format!("{}: not a valid substitution: {e}", path.display())))
}

fn pose7(t: &Pose) -> [f64; 7] {
    let (p, q) = pose_values(t);
    [p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
}

fn row(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(",")
}

/// What an execution gave, with what is needed to print it.
pub struct Executed<'a> {
    /// The arm.
    pub arm: &'a Arm,
    /// The grasp used.
    pub t_ee_tool: Pose,
    /// The plan.
    pub plan: ExecutionPlan,
}

impl Executed<'_> {
    /// `full`, or `partial` when a component was cut short.
    pub fn status(&self) -> &'static str {
        if self.plan.cuts.is_empty() { "full" } else { "partial" }
    }

    /// The CSV of the joint trajectory and its tool poses.
    pub fn csv(&self) -> String {
        let mut s = String::from("step,component,waypoint,");
        s += &self.arm.joint_names().join(",");
        s += ",x,y,z,qx,qy,qz,qw\n";
        for (k, w) in self.plan.waypoints.iter().enumerate() {
            let tool = self.arm.tool_pose(&w.q, &self.t_ee_tool).map(|t| row(&pose7(&t))).unwrap_or_default();
            let wp = w.waypoint.map(|i| i.to_string()).unwrap_or_default();
            let _ = writeln!(s, "{k},{},{wp},{},{tool}", w.component.name(), row(&w.q));
        }
        s
    }

    /// The JSON of the execution.
    pub fn json(&self) -> Value {
        let p = &self.plan;
        json!({
            "robot": self.arm.robot.name,
            "joint_names": self.arm.joint_names(),
            "grasp": pose7(&self.t_ee_tool),
            "base_pose": pose7(&self.arm.robot.t_world_base),
            "start_joints": self.arm.q_home,
            "status": self.status(),
            "candidate": p.candidate,
            "joint_motion": p.joint_motion,
            "cuts": p.cuts.iter().map(|c| json!({
                "component": c.component.name(),
                "waypoints_cut": c.waypoints_cut,
                "waypoints_total": c.waypoints_total,
                "first_failing_waypoint": c.first_failing_waypoint,
                "reason": c.reason.to_string(),
            })).collect::<Vec<_>>(),
            "reports": p.reports.iter().map(|r| json!({
                "candidate": r.candidate,
                "viable": r.viable,
                "joint_motion": r.joint_motion,
                "failure": r.failure.as_ref().map(|(w, why)| json!({"waypoint": w, "reason": why.to_string()})),
            })).collect::<Vec<_>>(),
            "trajectory": p.waypoints.iter().map(|w| json!({
                "component": w.component.name(),
                "waypoint": w.waypoint,
                "joints": w.q,
                "tool_pose": self.arm.tool_pose(&w.q, &self.t_ee_tool).map(|t| pose7(&t).to_vec()),
            })).collect::<Vec<_>>(),
        })
    }

    /// One line per cut, for stderr.
    pub fn cut_lines(&self) -> Vec<String> {
        self.plan
            .cuts
            .iter()
            .map(|c| {
                format!(
                    "{}: {} of {} waypoints cut from waypoint {}: {}",
                    c.component.name(),
                    c.waypoints_cut,
                    c.waypoints_total,
                    c.first_failing_waypoint,
                    c.reason
                )
            })
            .collect()
    }
}

fn candidates_json(skill: &Skill, candidates: &[Candidate]) -> Value {
    json!({
        "task": skill.task,
        "category": format!("{:?}", skill.category),
        "candidates": candidates.iter().enumerate().map(|(i, c)| json!({
            "index": i,
            "contact_angle": c.contact_angle,
            "t_tool_man": pose7(&c.t_tool_man),
            "touch_offset": c.touch_offset,
            "waypoints": c.trajectory.waypoints().iter().map(|w| json!({
                "component": w.component.name(),
                "pose": pose7(&w.t_world_tool),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn candidates_csv(candidates: &[Candidate]) -> String {
    let mut s = String::from("candidate,waypoint,component,x,y,z,qx,qy,qz,qw\n");
    for (i, c) in candidates.iter().enumerate() {
        for (k, w) in c.trajectory.waypoints().iter().enumerate() {
            let _ = writeln!(s, "{i},{k},{},{}", w.component.name(), row(&pose7(&w.t_world_tool)));
        }
    }
    s
}

/// The summary lines of an application (and execution).
pub fn summary(skill: &Skill, candidates: &[Candidate], executed: Option<&Executed>) -> String {
    let mut s = format!("{} ({:?}): {} candidate tool trajectories", skill.task, skill.category, candidates.len());
    if let Some(c) = candidates.first() {
        let f = c.trajectory.component(Component::Functional).len();
        let _ = write!(s, " of {} poses ({} functional) each", c.trajectory.len(), f);
    }
    s.push('\n');
    if let Some(e) = executed {
        let viable = e.plan.reports.iter().filter(|r| r.viable).count();
        let _ = writeln!(
            s,
            "{}: {viable} of {} candidates executable; candidate {} chosen, {} joint configurations, joint motion \
             {:.3} rad, executed {}",
            e.arm.robot.name,
            e.plan.reports.len(),
            e.plan.candidate,
            e.plan.waypoints.len(),
            e.plan.joint_motion,
            if e.plan.cuts.is_empty() { "in full" } else { "in part" }
        );
    }
    s
}

fn apply(args: &Args) -> Result<Exit, Failure> {
    let format = resolve_format(args.format, args.output.as_deref())?;
    let skill = read_skill(&args.skill)?;
    let config = read_config(&args.config)?;
    let arm = load_arm(&args.robot)?;
    if arm.is_none() && (args.robot.grasp.is_some() || args.robot.start_joints.is_some()) {
        return Err(bad("--grasp and --start-joints need an arm: give --robot-name or --robot"));
    }
    let substitution = args.substitution.as_deref().map(read_substitution).transpose()?;
    if substitution.is_some() && arm.is_some() && args.robot.grasp.is_none() {
        return Err(bad("--substitution with an arm needs --grasp (the default grasp is the source tool's)"));
    }
    let candidates = candidates(&skill, &config, args.range_step, substitution.as_ref(), &args.config)?;
    let held = match &arm {
        Some(arm) => {
            let mut h = hold(&args.robot, arm, &skill, &candidates)?;
            // The tool model `hold` found is the skill's source tool; the substitute held here is known to the
            // candidates only through the mapping, not by its mesh, so it is not checked against the table.
            if substitution.is_some() {
                h.options.held_tool_points.clear();
            }
            Some(h)
        }
        None => None,
    };
    let trajectories: Vec<_> = candidates.iter().map(|c| c.trajectory.clone()).collect();
    let planned = held.as_ref().map(|h| execute(h, &trajectories)).transpose()?;
    let executed =
        planned.as_ref().map(|(arm, t_ee_tool, plan)| Executed { arm, t_ee_tool: *t_ee_tool, plan: plan.clone() });
    if let Some(e) = &executed {
        for l in e.cut_lines() {
            eprintln!("tristar: cut short: {l}");
        }
    }
    let summary = summary(&skill, &candidates, executed.as_ref());
    let data = match format {
        DataFormat::Text => summary.clone(),
        DataFormat::Csv => match &executed {
            Some(e) => e.csv(),
            None => candidates_csv(&candidates),
        },
        DataFormat::Json => {
            let mut v = candidates_json(&skill, &candidates);
            if let Some(e) = &executed {
                v["execution"] = e.json();
            }
            format!("{v}\n")
        }
        DataFormat::JointTrajectory => {
            let e = executed.as_ref().ok_or_else(|| {
                bad("--format joint-trajectory needs an arm: give --robot-name NAME or --robot URDF --base LINK --tip LINK")
            })?;
            let message = joint_trajectory(e, &joint_limits(args, e.arm)?)?;
            let yaml = args.output.as_deref().and_then(Path::extension).is_some_and(|x| x == "yaml" || x == "yml");
            if yaml {
                serde_yaml_ng::to_string(&message).map_err(|err| bad(format!("-o: {err}")))?
            } else {
                format!("{message}\n")
            }
        }
    };
    emit(args.output.as_deref(), &data)?;
    if let Some(o) = &args.output {
        print!("{summary}");
        println!("wrote {}", o.display());
    }
    Ok(Exit::Success)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(apply(args))
}
