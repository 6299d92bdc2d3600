//! The goal-based task taxonomy (paper 2.1.1, 2.2.1): Non-Pose-Based, Finite-Goal and Infinite-Goal tasks, inferred
//! from the manipulandum's start and goal poses alone.

use serde::{Deserialize, Serialize};
use tristar_geom::{AxisTolerance, Pose, ScrewAxis, ScrewMotion, pose};

use crate::Demonstration;
use crate::stats::dbscan;
use crate::trajectory::{v_agree, vector_angle};

/// Where a task sits in the goal-based taxonomy (paper Figure 1B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TaskCategory {
    /// The manipulandum's pose does not change (knocking, stirring, cutting, writing): zero screw axes.
    NonPoseBased,
    /// The manipulandum moves, and one screw axis in its own frame describes every goal (screw-driving,
    /// scooping).
    FiniteGoal,
    /// The manipulandum moves along infinitely many screw axes in its own frame (pushing).
    InfiniteGoal,
}

impl TaskCategory {
    /// Finite-Goal or Infinite-Goal: the manipulandum's pose changes.
    pub fn is_pose_based(self) -> bool {
        self != TaskCategory::NonPoseBased
    }
}

/// Thresholds of the taxonomy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaxonomyParams {
    /// A manipulandum whose origin moved less than this from start to goal did not move (m). Default 0.03, the
    /// authors' code's `same_pose` threshold, which absorbs perception noise.
    pub still_translation: f64,
    /// ... and whose rotation changed less than this (rad). Default 5°.
    pub still_rotation: f64,
    /// When two goal screws (in the manipulandum frame) count as the same axis. Default: 5° between ω parts,
    /// 20° between the moment parts of v, 5° between translation directions.
    pub goal_tolerance: AxisTolerance,
    /// DBSCAN's minimum cluster size for the goal screws. Default 2.
    pub min_cluster: usize,
}

impl Default for TaxonomyParams {
    fn default() -> Self {
        Self {
            still_translation: 0.03,
            still_rotation: 5f64.to_radians(),
            goal_tolerance: AxisTolerance::default(),
            min_cluster: 2,
        }
    }
}

/// What the taxonomy found, with the evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Categorization {
    /// The category.
    pub category: TaskCategory,
    /// Per demonstration, whether its manipulandum moved.
    pub moved: Vec<bool>,
    /// Per demonstration, the DBSCAN cluster of its goal screw (`None`: noise, or the task is Non-Pose-Based).
    pub goal_cluster: Vec<Option<usize>>,
    /// Finite-Goal only: the demonstrations whose goal screw is not in the single cluster (they show another goal).
    pub outliers: Vec<usize>,
}

/// The goal of a demonstration in its manipulandum's start frame: t_manstart_mangoal = t_world_man_start⁻¹ ·
/// t_world_man_goal.
pub fn goal_in_manipulandum_frame(t_world_man_start: &Pose, t_world_man_goal: &Pose) -> Pose {
    t_world_man_start.inverse() * t_world_man_goal
}

/// Whether the manipulandum moved between its start and goal poses.
pub fn moved(t_world_man_start: &Pose, t_world_man_goal: &Pose, params: &TaxonomyParams) -> bool {
    let (angle, dist) = pose::distance(t_world_man_start, t_world_man_goal);
    angle >= params.still_rotation || dist >= params.still_translation
}

/// Whether two goal screws lie on the same line: ω parts (or translation directions) within tolerance once
/// aligned in sign, and the moment parts of v (v minus its pitch component along ω) within tolerance (by angle,
/// or closer than `zero_norm`).
///
/// The pitch part is left out on purpose: a goal of several turns (a screw driven 3.7 turns) has a logarithm
/// that wraps its angle into [0, π], which changes v's pitch part but not the line.
pub fn same_goal_line(a: &ScrewAxis, b: &ScrewAxis, tol: &AxisTolerance) -> bool {
    match (a.is_translation(), b.is_translation()) {
        (true, true) => a.direction_angle(b) <= tol.translation_angle,
        (false, false) => {
            let sign = if a.omega().dot(b.omega()) < 0.0 { -1.0 } else { 1.0 };
            let (wa, wb) = (*a.omega(), b.omega() * sign);
            let ma = a.v() - wa * wa.dot(a.v());
            let mb = (b.v() - b.omega() * b.omega().dot(b.v())) * sign;
            vector_angle(&wa, &wb) <= tol.omega_angle && v_agree(&ma, &mb, tol)
        }
        _ => false,
    }
}

/// The screw axis of a goal in the manipulandum frame. A goal that turns less than
/// [`TaxonomyParams::still_rotation`] is a pure translation: its rotation is perception noise, and the log of a
/// noisy near-translation is a rotation about a line far away in a random direction, which would scatter goals that
/// are one straight move (a scooped object lifted from any side) over many clusters.
fn goal_axis(t_start_goal: &Pose, params: &TaxonomyParams) -> Option<ScrewAxis> {
    let (angle, _) = pose::distance(&Pose::identity(), t_start_goal);
    if angle < params.still_rotation {
        ScrewAxis::translation(&t_start_goal.translation.vector).ok()
    } else {
        ScrewMotion::log(t_start_goal).map(|m| m.axis)
    }
}

/// Infers the category of a task from its (validated) demonstrations (paper 2.2.1).
///
/// Non-Pose-Based when no demonstration moves its manipulandum ([`TaxonomyParams::still_translation`],
/// [`TaxonomyParams::still_rotation`]). Otherwise the goals in the manipulandum frame are clustered by DBSCAN on
/// their screw axes ([`same_goal_line`]): exactly one cluster holding more than half of the demonstrations is a
/// Finite-Goal task, anything else an Infinite-Goal one. A goal that does not move is its own noise point.
pub fn categorize(demos: &[Demonstration], params: &TaxonomyParams) -> Categorization {
    let moved: Vec<bool> = demos.iter().map(|d| moved(&d.t_world_man_start, &d.t_world_man_goal, params)).collect();
    if !moved.iter().any(|&m| m) {
        return Categorization {
            category: TaskCategory::NonPoseBased,
            moved,
            goal_cluster: vec![None; demos.len()],
            outliers: vec![],
        };
    }
    let axes: Vec<Option<ScrewAxis>> = demos
        .iter()
        .map(|d| goal_axis(&goal_in_manipulandum_frame(&d.t_world_man_start, &d.t_world_man_goal), params))
        .collect();
    let labels = dbscan(demos.len(), params.min_cluster, |i, j| match (&axes[i], &axes[j]) {
        (Some(a), Some(b)) => moved[i] && moved[j] && same_goal_line(a, b, &params.goal_tolerance),
        _ => false,
    });
    let clusters = labels.iter().flatten().max().map_or(0, |m| m + 1);
    let in_first = labels.iter().filter(|l| **l == Some(0)).count();
    let finite = clusters == 1 && 2 * in_first > demos.len();
    let outliers = if finite { (0..demos.len()).filter(|&i| labels[i] != Some(0)).collect() } else { vec![] };
    Categorization {
        category: if finite { TaskCategory::FiniteGoal } else { TaskCategory::InfiniteGoal },
        moved,
        goal_cluster: labels,
        outliers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};
    use std::f64::consts::TAU;

    #[test]
    fn goals_of_many_turns_lie_on_one_line() {
        // A coarse lead screw (2 cm per radian) driven 1.3 and 3.7 turns: the logarithms wrap to opposite ω, and
        // their v parts (pitch parts, d/θ along the axis) no longer match the reversed axis; yet it is one line.
        let axis = ScrewAxis::rotation(&Point3::origin(), &-Vector3::z(), 0.02).unwrap();
        let a = ScrewMotion::log(&ScrewMotion::new(axis, 1.3 * TAU).exp()).unwrap().axis;
        let b = ScrewMotion::log(&ScrewMotion::new(axis, 3.7 * TAU).exp()).unwrap().axis;
        assert!(a.omega().dot(b.omega()) < 0.0, "the logs wrap to opposite ω");
        let tol = AxisTolerance::default();
        assert!(!a.agrees_with(&b, &tol) && !a.agrees_with(&b.reversed(), &tol));
        assert!(same_goal_line(&a, &b, &tol));
        // A parallel line 5 cm away is another goal.
        let c = ScrewAxis::rotation(&Point3::new(0.05, 0.0, 0.0), &-Vector3::z(), 0.0).unwrap();
        assert!(!same_goal_line(&a, &c, &tol));
        let x = ScrewAxis::translation(&Vector3::x()).unwrap();
        assert!(!same_goal_line(&a, &x, &tol) && same_goal_line(&x, &x, &tol));
    }
}
