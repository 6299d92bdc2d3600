//! Stirring: the tool's contact area circles inside the container, below the rim, without passing through the
//! wall.
//!
//! The container stands still at its start pose. Its axis passes through the `floor` feature along the floor's
//! direction; the `floor` feature's size is the inner radius at the floor, the `rim` feature's point and size give
//! the rim's height and inner radius, and the inner wall is taken as straight between the two (the shipped bowls,
//! mug and pot are so built). The tool's `tip` feature is its contact area. Poses are subdivided so that the tool
//! moves at most 1.5 mm between them.
//!
//! Figures:
//! - `circles`: the winding of the tip about the container's axis, counted only between consecutive poses at which
//!   the tip is inside the container below the rim (height above the floor in \[−1 mm, rim\], distance from the
//!   axis within the inner radius at that height) and at least 1 mm off the axis; signed winding, so stirring back
//!   and forth does not add up;
//! - `circles_asked`;
//! - `min_wall_clearance_mm`: the smallest signed distance between the tool's and the container's meshes over the
//!   trial (both ways sampled, see [`crate::contact`]), negative when the tool entered the container's solid;
//!   capped at [`CLEARANCE_HORIZON`] (10 mm) when the tool never came closer;
//! - `floor_swept_pct`: share of the floor (a grid of 4 mm cells inside the floor's inner radius) passed over by
//!   the tool's surface at most 10 mm above the floor;
//! - `inside_share_pct`: share of the poses with the tip inside below the rim.
//!
//! Success: `circles >= circles_asked − 0.05` (18° of slack: the way in and the way out also carry the tip some
//! degrees round the axis, either way, and the start and end are discretised) and
//! `min_wall_clearance_mm >= −1`. The 1 mm allows a tool that scrapes the wall or floor, as stirring does, within
//! the meshes' accuracy (the polygonised container is accurate to about 0.75 mm); more means it went into the wall.
//! It is kept small because the walls are thin: a sample can be at most half the wall's thickness (2.5 mm for the
//! mug) inside it.

use std::f64::consts::TAU;

use nalgebra::Vector3;

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, checked_trajectory, metrics};
use crate::contact::{Body, touches};
use crate::evaluate::for_each_substep;

/// Clearances beyond this are not measured (m).
pub const CLEARANCE_HORIZON: f64 = 0.01;
/// A signed clearance below minus this (m) is a pass through the wall.
pub(crate) const PENETRATION_TOLERANCE: f64 = 0.001;
/// Slack on the circles (fraction of a circle).
pub(crate) const CIRCLE_SLACK: f64 = 0.05;
/// Floor grid cell (m).
const CELL: f64 = 0.004;
/// The tool sweeps the floor with the part of its surface at most this high above it (m).
const SWEEP_HEIGHT: f64 = 0.01;
/// Sample spacing of the meshes (m).
const SPACING: f64 = 0.003;

/// Scores a stir. Errors: an empty or non-finite trajectory, a target other than [`Target::Stir`] or a negative
/// circle count, a tool without `tip`, a container without `floor` and `rim` with their sizes and the floor's
/// direction.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    let Target::Stir { circles: asked } = *trial.target else {
        return Err(super::wrong_target(task, "Stir", trial.target));
    };
    if !(asked.is_finite() && asked >= 0.0) {
        return Err(EvalError::InvalidTarget { task, message: format!("{asked} circles asked") });
    }
    let tip = FeatureRef::get(task, trial.tool, "tip")?.point();
    let floor = FeatureRef::get(task, trial.manipulandum, "floor")?;
    let rim = FeatureRef::get(task, trial.manipulandum, "rim")?;
    let (floor_r, rim_r) = (floor.size()?, rim.size()?);
    // The container's own frame: axis through the floor feature.
    let axis = floor.direction()?;
    let o = floor.point();
    let rim_h = (rim.point() - o).dot(&axis);
    if rim_h <= 0.0 {
        return Err(EvalError::FeatureField {
            task,
            object: trial.manipulandum.spec.name.clone(),
            feature: "rim",
            field: "point (the rim must be above the floor)",
        });
    }
    let u = axis.cross(&Vector3::x()).try_normalize(1e-6).unwrap_or_else(|| axis.cross(&Vector3::y()).normalize());
    let v = axis.cross(&u);
    let inner_radius = |h: f64| floor_r + (rim_r - floor_r) * (h / rim_h).clamp(0.0, 1.0);

    let mesh_err = |object: &str| {
        let object = object.to_string();
        move |source| EvalError::Mesh { object, source }
    };
    let tool = Body::new(&trial.tool.mesh, SPACING, 31).map_err(mesh_err(&trial.tool.spec.name))?;
    let container =
        Body::new(&trial.manipulandum.mesh, SPACING, 32).map_err(mesh_err(&trial.manipulandum.spec.name))?;
    let t_man_world = trial.t_world_man_start.inverse();

    let cells_across = (2.0 * floor_r / CELL).ceil() as usize;
    let cell_centre = |i: usize| -floor_r + (i as f64 + 0.5) * CELL;
    let mut floor_cells = vec![None::<bool>; cells_across * cells_across];
    for i in 0..cells_across {
        for j in 0..cells_across {
            if cell_centre(i).hypot(cell_centre(j)) <= floor_r {
                floor_cells[i * cells_across + j] = Some(false);
            }
        }
    }

    let mut winding = 0.0;
    let mut last_angle: Option<f64> = None;
    let mut clearance = CLEARANCE_HORIZON;
    let (mut poses, mut inside_poses) = (0usize, 0usize);
    let (centre, radius) = tool.bounding_sphere();
    for_each_substep(&centre, radius, executed, |t_world_tool| {
        poses += 1;
        let t_man_tool = t_man_world * t_world_tool;
        // The tip.
        let d = t_man_tool * tip - o;
        let h = d.dot(&axis);
        let (x, y) = (d.dot(&u), d.dot(&v));
        let rho = x.hypot(y);
        let inside = (-1e-3..=rim_h).contains(&h) && rho <= inner_radius(h);
        if inside {
            inside_poses += 1;
        }
        let angle = (inside && rho >= 1e-3).then(|| y.atan2(x));
        if let (Some(a), Some(b)) = (last_angle, angle) {
            winding += tristar_geom::angle::wrap(b - a);
        }
        last_angle = angle;
        // Clearance, both ways.
        let a = touches(&tool, &container, &t_man_tool, CLEARANCE_HORIZON);
        let b = touches(&container, &tool, &t_man_tool.inverse(), CLEARANCE_HORIZON);
        for t in a.iter().chain(b.iter()) {
            clearance = f64::min(clearance, t.signed_distance);
        }
        // The floor swept by the tool's surface.
        for s in tool.samples() {
            let d = t_man_tool * s - o;
            let h = d.dot(&axis);
            if !(-PENETRATION_TOLERANCE..=SWEEP_HEIGHT).contains(&h) {
                continue;
            }
            let (x, y) = (d.dot(&u), d.dot(&v));
            let (i, j) = (((x + floor_r) / CELL).floor(), ((y + floor_r) / CELL).floor());
            if i >= 0.0
                && j >= 0.0
                && (i as usize) < cells_across
                && (j as usize) < cells_across
                && let Some(c) = floor_cells[i as usize * cells_across + j as usize].as_mut()
            {
                *c = true;
            }
        }
    });
    let circles = winding.abs() / TAU;
    let floor_total = floor_cells.iter().flatten().count().max(1);
    let swept = floor_cells.iter().flatten().filter(|c| **c).count();
    let success = circles >= asked - CIRCLE_SLACK && clearance >= -PENETRATION_TOLERANCE;
    Ok(Outcome {
        success,
        metrics: metrics([
            ("circles", circles),
            ("circles_asked", asked),
            ("min_wall_clearance_mm", clearance * MM),
            ("floor_swept_pct", 100.0 * swept as f64 / floor_total as f64),
            ("inside_share_pct", 100.0 * inside_poses as f64 / poses as f64),
        ]),
    })
}
