//! The trials of a task: new configurations, goals, grasps, and what perception makes of them.

use nalgebra::{Translation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tristar_geom::Pose;
use tristar_skill::TaskConfig;

use tristar_robot::varied_grasp;

use super::arm::tool_model;
use super::{ScenarioParams, TaskRun};
use crate::Task;
use crate::evaluate::Target;
use crate::evaluate::screw_driving::SCREW_LEAD;
use crate::teacher::{demo_seed, letter_frame, resting_pose, screw_drive, screw_pose};
use crate::world::SceneObject;

/// One trial's configuration: the truth the evaluator measures against and what the planner is told.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The manipulandum's true start pose.
    pub t_world_man_start: Pose,
    /// What the planner is given (the perceived start, the goal, the task's parameters).
    pub config: TaskConfig,
    /// The grasp the tool is actually held with.
    pub t_ee_tool: Pose,
    /// The grasp the planner believes (`t_ee_tool` unless the condition has a grasp perception error,
    /// [`crate::scenario::GraspError`]).
    pub t_ee_tool_believed: Pose,
    /// What the evaluator measures against.
    pub target: Target,
    /// Why perception found no pose, when it did not (the trial then aborts).
    pub perception_failed: Option<String>,
}

/// The trials of a task in a scenario (its held tool and manipulandum): new start poses, goals and parameters, and grasps, from `seed`.
pub fn trials(run: &TaskRun, params: &ScenarioParams) -> Vec<TrialSetup> {
    let task = run.task();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed ^ (0x51ed_u64 << 20) ^ demo_seed(task));
    let man = &run.manipulandum;
    // A manipulandum that a half turn about its axis leaves unchanged (a slotted screw head, judged on the mesh as
    // the writing board is) is perceived only modulo that turn: the skill counts the goal's turn modulo it.
    let symmetry = crate::evaluate::writing::half_turn_symmetric(&man.mesh).then_some(2);
    // the grasp errors come from their own stream, so that the configurations do not depend on them
    let mut grasp_rng = ChaCha8Rng::seed_from_u64(params.seed ^ (0x9a5b_u64 << 24) ^ demo_seed(task));
    (0..params.trials)
        .map(|_| {
            let believed_offset = grasp_offset(&params.grasp_error, &mut grasp_rng);
            let (x, y, yaw) =
                (rng.random_range(-0.07..0.07), rng.random_range(-0.07..0.07), rng.random_range(-3.1..3.1));
            let roll = rng.random_range(10f64..30.0).to_radians() * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let slide = rng.random_range(-0.015..0.015);
            let t_ee_tool = varied_grasp(&run.training_grasp, &tool_model(&run.tool, run.kept_line()), roll, slide);
            let start =
                if task == Task::ScrewDriving { screw_pose(man, x, y, yaw) } else { resting_pose(man, x, y, yaw) };
            let (goal, target) = match task {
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
                    // 1 to 1.8 turns (1.5 to 2.7 mm), so that a skill driving a fixed turn fails most (the tolerance
                    // is a third of a turn); a UR5e's last joint has two turns of range, so more would need a regrasp
                    let turns: f64 = rng.random_range(1.0..1.8);
                    let axis = start.rotation * Vector3::z();
                    let slot =
                        start * man.spec.feature("slot").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
                    let turn = screw_drive(&slot, &axis, turns * std::f64::consts::TAU);
                    (turn * start, Target::Screw { depth: SCREW_LEAD * turns })
                }
            };
            let perception_seed: u64 = rng.random();
            // The goal is where the user wants the object, in the world; only the start is perceived (below).
            let mut config = TaskConfig::new(start, goal);
            // (read by Finite-Goal skills only)
            config.symmetry = symmetry;
            if let Target::Stir { circles } = target {
                config.circles = Some(circles);
            }
            if let Target::Write { scale, rotation, .. } = target {
                config.scale = Some(scale);
                config.rotation = Some(rotation);
            }
            (
                TrialSetup {
                    t_world_man_start: start,
                    config,
                    t_ee_tool,
                    t_ee_tool_believed: t_ee_tool * believed_offset,
                    target,
                    perception_failed: None,
                },
                perception_seed,
            )
        })
        .collect::<Vec<_>>()
        // Perception is the costly part and independent per trial: in parallel, in trial order.
        .into_par_iter()
        .map(|(mut trial, seed)| {
            match perceive(man, &trial.t_world_man_start, params.perception_noise, params.sensors, seed) {
                Ok(p) => {
                    // A push asks for a place, not an orientation (Infinite-Goal: every orientation there is a
                    // goal, and the evaluator judges the position): the goal takes the orientation the object is
                    // perceived in. Otherwise a body of revolution (a can, a puck), whose perceived yaw is
                    // arbitrary, gets a goal turned from its start by that yaw, and the skill pushes along the
                    // screw of that turn: a 12 cm push then overshot by 3.5 cm.
                    if matches!(trial.target, Target::Push { .. }) {
                        trial.config.t_world_man_goal.rotation = p.rotation;
                    }
                    trial.config.t_world_man_start = p;
                }
                Err(e) => trial.perception_failed = Some(e),
            }
            trial
        })
        .collect()
}

pub(crate) fn extent_xy(object: &SceneObject) -> f64 {
    let (lo, hi) = object.mesh.bounds();
    (hi.x - lo.x).max(hi.y - lo.y)
}

/// The manipulandum's start pose as the planner sees it: the truth for perfect perception (`noise` 0 without
/// `sensors`), else the two
/// simulated depth sensors with `noise` metres of depth noise, table removal, background subtraction and
/// registration of the mesh ([`crate::perception`]; a small object that the default resolution barely sees is
/// looked at again at the sensors' native resolution and refined upright, [`crate::perception::CloseLook`]).
fn perceive(man: &SceneObject, t_world_man: &Pose, noise: f64, sensors: bool, seed: u64) -> Result<Pose, String> {
    if noise <= 0.0 && !sensors {
        return Ok(*t_world_man);
    }
    let mut scene = crate::sensor::Scene::with_table();
    let index = scene.add(std::sync::Arc::new(man.clone()), *t_world_man);
    let mode = crate::perception::PerceptionMode::sensors(noise);
    crate::perception::estimate_pose(&scene, index, mode, seed)
        .map(|e| e.t_world_object)
        .map_err(|e| format!("perception: {e}"))
}

/// A grasp perception error drawn from `rng`: a translation of exactly `error.translation` along a uniformly random
/// direction and a rotation of exactly `error.rotation_deg` about a uniformly random axis (through the tool frame's
/// origin). Draws the same number of values whatever the error, so trials stay aligned across conditions.
fn grasp_offset(error: &super::GraspError, rng: &mut ChaCha8Rng) -> Pose {
    let mut direction = || loop {
        let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            break v / n;
        }
    };
    let t = direction() * error.translation;
    let axis = nalgebra::Unit::new_normalize(direction());
    Pose::from_parts(
        Translation3::from(t),
        nalgebra::UnitQuaternion::from_axis_angle(&axis, error.rotation_deg.to_radians()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::GraspError;

    #[test]
    fn grasp_offsets_have_exactly_the_asked_size() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let e = GraspError { translation: 0.003, rotation_deg: 3.0 };
        for _ in 0..50 {
            let d = grasp_offset(&e, &mut rng);
            assert!((d.translation.vector.norm() - 0.003).abs() < 1e-12);
            assert!((d.rotation.angle().to_degrees() - 3.0).abs() < 1e-9);
        }
        let mut a = ChaCha8Rng::seed_from_u64(5);
        let mut b = ChaCha8Rng::seed_from_u64(5);
        assert_eq!(grasp_offset(&GraspError::NONE, &mut a), Pose::identity());
        grasp_offset(&e, &mut b);
        // the same number of draws whatever the size: the streams stay aligned
        assert_eq!(a.random::<u64>(), b.random::<u64>());
    }
}
