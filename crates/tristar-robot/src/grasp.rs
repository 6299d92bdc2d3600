//! How an arm holds a tool (paper 2.4): the skills are tool poses, and each robot of the paper held the tool in
//! its own gripper, so the grasp `t_ee_tool` is the arm's free choice. The rules here are computed from the arm's
//! model and the tool's geometry alone, with no per-robot code:
//!
//! - [`training_grasp`]: the grasp a person mounting the tool on a wrist that points down would choose, over the
//!   demonstrated tool poses; it knows no arm.
//! - [`best_grasp`]: the grasp with which a given arm reaches the most of a task's tool poses ([`GraspScore`]).
//! - [`varied_grasp`]: a grasp rolled about and slid along the handle (the paper's test grasps, Figure 6).

use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use tristar_geom::so3::proper_axis_orderings;
use tristar_geom::{Pose, ToolLine};

use crate::arm::Arm;
use crate::ik::{IkOptions, IkSolver};

/// What the grasp choice and the execution rules know of a tool, in the tool's frame: its surface points (checked
/// against the table while it is held), the line of its handle (where a gripper closes, and along which a grasp
/// slides), and the line an arm with fewer than 6 joints keeps when it cannot reach a tool pose in full.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolModel {
    /// Points of the tool's surface (its mesh's vertices), tool frame.
    pub points: Vec<Point3<f64>>,
    /// The handle's line: the gripper closes on its point; its direction is the axis a grasp rolls about.
    pub handle: ToolLine,
    /// The line kept by an arm with fewer than 6 joints (the tool may turn about it).
    pub kept: ToolLine,
}

/// How far out along the flange's z axis the demonstrations' gripper held the tool (m): the UR5e's flange with a
/// parallel gripper.
pub const TRAINING_GRASP_DEPTH: f64 = 0.15;

/// The 24 candidate grasps of `tool`: the gripper closes on the handle's point `depth` out along the flange's z
/// axis, with the tool's axes along the flange's axes, turned in quarter turns (24 orientations, in a fixed order).
pub fn candidate_grasps(tool: &ToolModel, depth: f64) -> Vec<Pose> {
    let handle = tool.handle.point;
    proper_axis_orderings()
        .into_iter()
        .map(|r| {
            let q = UnitQuaternion::from_rotation_matrix(&r);
            Pose::from_parts(Translation3::from(Vector3::new(0.0, 0.0, depth) - q * handle.coords), q)
        })
        .collect()
}

/// How much a grasp keeps the flange's z axis pointing down over the tool poses (mean of −z·ẑ, in [−1, 1]): the
/// way a person mounting the tool on a wrist that points down would hold it.
fn flange_down(t_ee_tool: &Pose, poses: &[Pose]) -> f64 {
    let t_tool_ee = t_ee_tool.inverse();
    if poses.is_empty() {
        return 0.0;
    }
    poses.iter().map(|p| -(p * t_tool_ee).rotation.transform_vector(&Vector3::z()).z).sum::<f64>() / poses.len() as f64
}

/// The grasp of a tool, chosen from the demonstrated tool poses `poses` (world frame) the way a person mounting the
/// tool would: of the 24 [`candidate_grasps`] at [`TRAINING_GRASP_DEPTH`], the one that keeps the flange's z axis
/// pointing down the most over all of them. Ties go to the first in a fixed order. This is the grasp the
/// demonstrations were shown with; it knows no arm (see [`best_grasp`]).
pub fn training_grasp(tool: &ToolModel, poses: &[Pose]) -> Pose {
    let mut best: Option<(f64, Pose)> = None;
    for t_ee_tool in candidate_grasps(tool, TRAINING_GRASP_DEPTH) {
        let score = flange_down(&t_ee_tool, poses);
        if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
            best = Some((score, t_ee_tool));
        }
    }
    best.map(|(_, p)| p).unwrap_or_else(Pose::identity)
}

/// How one candidate grasp suits an arm over a task's tool poses (see [`best_grasp`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspScore {
    /// Tool poses the arm reaches with this grasp (in full, or for an arm with fewer than 6 joints with position
    /// and the kept tool line), clear of the table and of itself when the arm has a collision model.
    pub reached: usize,
    /// Mean orientation residual over the reached poses (rad): zero for an arm that reaches the full poses, the
    /// roll about the kept line left for one with fewer than 6 joints.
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

/// The score of grasp `t_ee_tool` for `arm` over the tool poses `poses` (world frame), keeping the line `kept`
/// (tool frame) on an arm with fewer than 6 joints.
pub fn grasp_score(arm: &Arm, t_ee_tool: &Pose, poses: &[Pose], kept: &ToolLine) -> GraspScore {
    let mut score = GraspScore { reached: 0, orientation_error: 0.0, flange_down: 0.0 };
    if let Some(s) = grasp_score_reaching(arm, t_ee_tool, poses, kept, 0) {
        score = s;
    }
    score
}

/// [`grasp_score`], or `None` as soon as the grasp provably reaches fewer than `at_least` of the poses (the poses
/// not tried yet could not make up for the ones missed). [`best_grasp`] passes the best grasp's count so far: a
/// grasp that reaches fewer poses can never be better ([`GraspScore::better_than`] counts poses first), so
/// stopping early changes no choice, and an unreachable pose is the costly case of the IK (every restart runs).
fn grasp_score_reaching(
    arm: &Arm,
    t_ee_tool: &Pose,
    poses: &[Pose],
    kept: &ToolLine,
    at_least: usize,
) -> Option<GraspScore> {
    let chain = arm.robot.solver.chain();
    // a few restarts suffice to tell reachable from not; the scoring must stay cheap (24 grasps x every pose)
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

/// The grasp `arm` holds `tool` with for a task whose tool poses (world frame) are `poses`, and its score: of the
/// 24 [`candidate_grasps`] at the arm's own grasp depth ([`Arm::grasp_depth`]), the one with which the arm reaches
/// the most poses (the full pose; for an arm with fewer than 6 joints, the tool's kept line), then the least
/// orientation residual over them (which only an arm with fewer than 6 joints has: it prefers the grasp whose free
/// roll lands nearest the demonstrated one), then, as the person mounting the tool would, the flange pointing
/// down the most. An arm that reaches every pose with every grasp (the UR5e) so holds the tool with
/// [`training_grasp`].
pub fn best_grasp(arm: &Arm, tool: &ToolModel, poses: &[Pose]) -> (GraspScore, Pose) {
    let mut best: Option<(GraspScore, Pose)> = None;
    for t_ee_tool in candidate_grasps(tool, arm.grasp_depth) {
        let at_least = best.as_ref().map_or(0, |(s, _)| s.reached);
        let Some(score) = grasp_score_reaching(arm, &t_ee_tool, poses, &tool.kept, at_least) else { continue };
        if best.as_ref().is_none_or(|(s, _)| score.better_than(s)) {
            best = Some((score, t_ee_tool));
        }
    }
    best.unwrap_or((GraspScore { reached: 0, orientation_error: 0.0, flange_down: 0.0 }, Pose::identity()))
}

/// A test grasp: `grasp` rolled about the tool's handle by `roll` (rad) and slid along it by `slide` (m; paper
/// Figure 6).
pub fn varied_grasp(grasp: &Pose, tool: &ToolModel, roll: f64, slide: f64) -> Pose {
    let handle = tool.handle.point;
    let axis = tool.handle.direction;
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), roll);
    let t_tool_moved = Pose::from_parts(Translation3::from(handle.coords - q * handle.coords + axis * slide), q);
    grasp * t_tool_moved
}
