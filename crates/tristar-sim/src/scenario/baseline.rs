//! The paper's Star 1 and Star 3 baseline: a demonstration's end-effector path replayed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_geom::{InterpolationStep, Pose, interpolate};
use tristar_skill::ToolTrajectory;

use super::{TaskRun, TrialSetup};
use crate::teacher::demo_seed;

/// The paper's Star 1 baseline: a random demonstration's tool keyframes, re-anchored on the perceived start pose,
/// executed as the end-effector path they had with the demonstrations' grasp (so the tool actually held with another
/// grasp follows another path), interpolated at 1° / 1 mm. The first segment is its preparation, the last its
/// finishing, the rest functional.
pub fn baseline(run: &TaskRun, trial: &TrialSetup, index: usize) -> Option<ToolTrajectory> {
    let setup = run.setup;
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
        .map(|k| t_world_man * demo.t_world_man_start.inverse() * k * t_train_tool_ee * trial.t_ee_tool_believed)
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
