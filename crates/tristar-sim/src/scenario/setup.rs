//! A task's learned skill and the objects and grasp one scenario runs it with.

use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_skill::{Demonstration, LearnParams, ObjectGeometry, Skill};

use super::arm::{ToolLine, kept_tool_line};
use super::{Arm, ScenarioError};
use crate::Task;
use crate::teacher::source_objects;
use crate::world::SceneObject;
use tristar_robot::{IkOptions, IkSolver};

/// Surface samples of an object for contact areas and alignment (per object, seeded).
pub(crate) const GEOMETRY_SAMPLES: usize = 3000;

/// The learned skill of a task: the source objects, the demonstrations and the skill.
pub struct TaskSetup {
    /// The task.
    pub task: Task,
    /// The source tool.
    pub tool: SceneObject,
    /// The source manipulandum.
    pub manipulandum: SceneObject,
    /// The committed demonstrations (`fixtures/demos/<task>/`).
    pub demonstrations: Vec<Demonstration>,
    /// The skill learned from them.
    pub skill: Skill,
    /// The grasp the demonstrations were shown with.
    pub training_grasp: Pose,
}

/// The `fixtures/demos/` directory of this source tree.
pub fn shipped_demos_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/demos")
}

/// Reads every `*.ron` demonstration of `dir`, in file-name order.
pub fn read_demonstrations(task: Task, dir: &Path) -> Result<Vec<Demonstration>, ScenarioError> {
    let fail = |message: String| ScenarioError::Demonstrations { task, message };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| fail(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|e| fail(format!("{}: {e}", p.display())))?;
            Demonstration::from_ron(&text).map_err(|e| fail(format!("{}: {e}", p.display())))
        })
        .collect()
}

impl TaskSetup {
    /// Loads the source objects and the committed demonstrations and learns the skill.
    pub fn learn(task: Task) -> Result<Self, ScenarioError> {
        let demonstrations = read_demonstrations(task, &shipped_demos_dir().join(task.name()))?;
        Self::learn_from(task, demonstrations)
    }

    /// Learns the skill from the given demonstrations of `task` with its source objects.
    pub fn learn_from(task: Task, demonstrations: Vec<Demonstration>) -> Result<Self, ScenarioError> {
        let (tool_name, man_name) = source_objects(task);
        let tool = SceneObject::shipped(tool_name)?;
        let manipulandum = SceneObject::shipped(man_name)?;
        let geometry =
            ObjectGeometry { tool_points: sample(&tool, 11)?, manipulandum_points: sample(&manipulandum, 12)? };
        let skill = Skill::learn(&demonstrations, Some(&geometry), &LearnParams::default())
            .map_err(|source| ScenarioError::Learn { task, source })?;
        let training_grasp = training_grasp(&tool, &demonstrations, &Pose::identity());
        Ok(Self { task, tool, manipulandum, demonstrations, skill, training_grasp })
    }
}

/// An object's surface, sampled uniformly ([`GEOMETRY_SAMPLES`] points, seeded), in its own frame.
pub(crate) fn sample(object: &SceneObject, seed: u64) -> Result<Vec<nalgebra::Point3<f64>>, ScenarioError> {
    Ok(tristar_percept::sampling::sample_uniform(&object.mesh, GEOMETRY_SAMPLES, seed)?.points().to_vec())
}

/// The 24 candidate grasps of `tool`: the gripper closes on the tool's `handle` feature `depth` out along the
/// flange's z axis, with the tool's axes along the flange's axes, turned in quarter turns (24 orientations, in a
/// fixed order).
fn candidate_grasps(tool: &SceneObject, depth: f64) -> Vec<Pose> {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    tristar_percept::bbox::proper_axis_orderings()
        .into_iter()
        .map(|r| {
            let q = UnitQuaternion::from_rotation_matrix(&r);
            Pose::from_parts(Translation3::from(Vector3::new(0.0, 0.0, depth) - q * handle.coords), q)
        })
        .collect()
}

/// How far out along the flange's z axis the demonstrations' gripper held the tool (m): the UR5e's flange with a
/// parallel gripper.
pub const TRAINING_GRASP_DEPTH: f64 = 0.15;

/// The demonstrated tool poses of the tool held (`keyframe · t_srctool_tool`), in the world.
fn demonstrated_poses<'a>(
    demonstrations: &'a [Demonstration],
    t_srctool_tool: &'a Pose,
) -> impl Iterator<Item = Pose> + 'a {
    demonstrations.iter().flat_map(|d| d.keyframes.iter()).map(move |k| k * t_srctool_tool)
}

/// How much a grasp keeps the flange's z axis pointing down over the demonstrated poses (mean of −z·ẑ, in
/// [−1, 1]): the way a person mounting the tool on a wrist that points down would hold it.
fn flange_down(t_ee_tool: &Pose, poses: &[Pose]) -> f64 {
    let t_tool_ee = t_ee_tool.inverse();
    if poses.is_empty() {
        return 0.0;
    }
    poses.iter().map(|p| -(p * t_tool_ee).rotation.transform_vector(&Vector3::z()).z).sum::<f64>() / poses.len() as f64
}

/// The grasp of a tool, chosen from the demonstrated tool poses the way a person mounting the tool would: of the
/// 24 candidate grasps (the handle along one of the flange's axes, [`TRAINING_GRASP_DEPTH`] out, see
/// `candidate_grasps`), the one that keeps
/// the flange's z axis pointing down the most over all demonstrated keyframes. Ties go to the first in a fixed
/// order. This is the grasp the demonstrations were shown with; it knows no arm (see [`arm_grasp`]).
///
/// `t_srctool_tool` is where `tool` sits in the demonstrated (source) tool's frame: the identity for the source
/// tool itself, the three-step alignment's mapping for a substitute, whose demonstrated poses are then
/// `keyframe · t_srctool_tool`.
pub fn training_grasp(tool: &SceneObject, demonstrations: &[Demonstration], t_srctool_tool: &Pose) -> Pose {
    let poses: Vec<Pose> = demonstrated_poses(demonstrations, t_srctool_tool).collect();
    let mut best: Option<(f64, Pose)> = None;
    for t_ee_tool in candidate_grasps(tool, TRAINING_GRASP_DEPTH) {
        let score = flange_down(&t_ee_tool, &poses);
        if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
            best = Some((score, t_ee_tool));
        }
    }
    best.map(|(_, p)| p).unwrap_or_else(Pose::identity)
}

/// How one candidate grasp suits an arm over the demonstrated tool poses (see [`arm_grasp`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspScore {
    /// Demonstrated poses the arm reaches with this grasp (in full, or for an arm with fewer than 6 joints with
    /// position and the kept tool axis), clear of the table and of itself when the arm has a collision model.
    pub reached: usize,
    /// Mean orientation residual over the reached poses (rad): zero for an arm that reaches the full poses, the
    /// roll about the kept axis left for one with fewer than 6 joints.
    pub orientation_error: f64,
    /// [`training_grasp`]'s measure: how much the flange points down (mean −z·ẑ).
    pub flange_down: f64,
}

impl GraspScore {
    /// Whether `self` is a better grasp than `other`: more poses reached; then (beyond 1 degree) a smaller
    /// orientation residual; then (beyond 1e-9) the flange pointing down more.
    pub fn better_than(&self, other: &GraspScore) -> bool {
        if self.reached != other.reached {
            return self.reached > other.reached;
        }
        if (self.orientation_error - other.orientation_error).abs() > 1f64.to_radians() {
            return self.orientation_error < other.orientation_error;
        }
        self.flange_down > other.flange_down + 1e-9
    }
}

/// The score of grasp `t_ee_tool` for `arm` over the demonstrated tool poses `poses` (world frame), keeping
/// the line `kept` (tool frame, [`kept_tool_line`]) on an arm with fewer than 6 joints.
pub fn grasp_score(arm: &Arm, t_ee_tool: &Pose, poses: &[Pose], kept: &ToolLine) -> GraspScore {
    grasp_score_reaching(arm, t_ee_tool, poses, kept, 0).expect("a grasp always reaches at least 0 poses")
}

/// [`grasp_score`], or `None` as soon as the grasp provably reaches fewer than `at_least` of the poses (the poses
/// not tried yet could not make up for the ones missed). [`arm_grasp_over`] passes the best grasp's count so far:
/// a grasp that reaches fewer poses can never be better ([`GraspScore::better_than`] counts poses first), so
/// stopping early changes no choice, and an unreachable pose is the costly case of the IK (every restart runs).
fn grasp_score_reaching(
    arm: &Arm,
    t_ee_tool: &Pose,
    poses: &[Pose],
    kept: &ToolLine,
    at_least: usize,
) -> Option<GraspScore> {
    let chain = arm.robot.solver.chain();
    // a few restarts suffice to tell reachable from not; the scoring must stay cheap (24 grasps x every keyframe)
    let mut opts = IkOptions { max_restarts: 40, ..arm.robot.solver.options().clone() };
    if chain.dof() < 6 {
        if !kept.in_world {
            opts.tool_axis = t_ee_tool.rotation * kept.direction;
        }
        opts.tool_point = (t_ee_tool * kept.point).coords;
    }
    let solver = IkSolver::with_options(chain.clone(), opts);
    let t_base_world = arm.robot.t_world_base.inverse();
    let t_tool_ee = t_ee_tool.inverse();
    let (mut reached, mut error) = (0usize, 0.0);
    let world_axis = kept.in_world.then(|| t_base_world.rotation * kept.direction);
    // reached means reached clear of the table and of the arm itself: of the IK solutions, the first found when it
    // is clear, else any clear one (a grasp that holds a low tool end-on puts the wrist into the table)
    let clear = |q: &[f64]| arm.robot.collision.as_ref().is_none_or(|m| matches!(m.check(chain, q), Ok(None)));
    for (k, p) in poses.iter().enumerate() {
        if reached + (poses.len() - k) < at_least {
            return None;
        }
        let t_base_ee = t_base_world * p * t_tool_ee;
        let axis = world_axis.as_ref().map(|u| t_base_ee.rotation.inverse_transform_vector(u));
        let solved = match &axis {
            Some(a) => solver.solve_with_axis(&t_base_ee, &arm.q_home, a),
            None => solver.solve(&t_base_ee, &arm.q_home),
        };
        let solved = match solved {
            Ok(s) if clear(&s.q) => Some(s),
            Ok(_) => match &axis {
                Some(a) => solver.solve_all_with_axis(&t_base_ee, &arm.q_home, a),
                None => solver.solve_all(&t_base_ee, &arm.q_home),
            }
            .ok()
            .and_then(|all| all.into_iter().find(|s| clear(&s.q))),
            Err(_) => None,
        };
        if let Some(s) = solved {
            reached += 1;
            error += s.orientation_error;
        }
    }
    if reached < at_least {
        return None;
    }
    let orientation_error = if reached == 0 { 0.0 } else { error / reached as f64 };
    Some(GraspScore { reached, orientation_error, flange_down: flange_down(t_ee_tool, poses) })
}

/// The grasp `arm` holds `tool` with: the skills are tool poses, and each robot of the paper held the tool in its
/// own gripper, so the grasp is the arm's free choice. The rule is general, computed from the arm's model alone
/// (no per-robot code): of the 24 candidate grasps of [`training_grasp`] (at the arm's own grasp depth, from its
/// placement), the one with which the arm reaches the
/// most demonstrated tool poses (the full pose; for an arm with fewer than 6 joints, the tool's
/// [`kept_tool_line`]), then the least orientation residual over them (which only an arm with fewer than 6
/// joints has: it prefers the grasp whose free roll lands nearest the demonstrated one), then, as the person
/// mounting the tool would, the flange pointing down the most. An arm that reaches every demonstrated pose with
/// every grasp (the UR5e) so holds the tool with [`training_grasp`].
pub fn arm_grasp(arm: &Arm, tool: &SceneObject, demonstrations: &[Demonstration], t_srctool_tool: &Pose) -> Pose {
    let poses: Vec<Pose> = demonstrated_poses(demonstrations, t_srctool_tool).collect();
    arm_grasp_over(arm, tool, &poses).1
}

/// [`arm_grasp`]'s rule over given tool poses (world frame), with the chosen grasp's score.
pub fn arm_grasp_over(arm: &Arm, tool: &SceneObject, poses: &[Pose]) -> (GraspScore, Pose) {
    let kept = kept_tool_line(tool);
    let mut best: Option<(GraspScore, Pose)> = None;
    for t_ee_tool in candidate_grasps(tool, arm.grasp_depth) {
        let at_least = best.as_ref().map_or(0, |(s, _)| s.reached);
        let Some(score) = grasp_score_reaching(arm, &t_ee_tool, poses, &kept, at_least) else { continue };
        if best.as_ref().is_none_or(|(s, _)| score.better_than(s)) {
            best = Some((score, t_ee_tool));
        }
    }
    best.unwrap_or((GraspScore { reached: 0, orientation_error: 0.0, flange_down: 0.0 }, Pose::identity()))
}

/// A test grasp: the training grasp rolled about the handle by `roll` and slid along it by `slide` (paper Figure 6).
pub fn varied_grasp(training: &Pose, tool: &SceneObject, roll: f64, slide: f64) -> Pose {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    let axis = tool.spec.feature("handle").and_then(|f| f.direction).unwrap_or_else(Vector3::z);
    let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), roll);
    let t_tool_moved = Pose::from_parts(Translation3::from(handle.coords - q * handle.coords + axis * slide), q);
    training * t_tool_moved
}
