//! What every evaluator shares: the arm's protective stop at the table, the executed path's timing, and the trial's
//! motion played in the rigid-body world ([`crate::rigid`]) for the tasks whose outcome is what the bodies do.
//!
//! # The table holds the tool up
//! The held tool is a solid and so is the table: no point of the tool goes below the table top. Where the executed
//! path asks the tool into the table by up to [`TABLE_STOP_DEPTH`], the tool rides on the top instead (the pose is
//! raised until its lowest point is on it: the give of the tool in the gripper's pads); where it asks for more, the
//! arm meets the table and halts (a protective stop, as a UR arm or a force-limited controller does), and the path is
//! executed up to the last pose before that one. The outcome reports `table_stop` (1 when the arm stopped) and
//! `table_penetration_mm`, the deepest the path asked the tool into the table (0 when it never reached the top).
//!
//! # Timing
//! The executed poses are timed at the nominal speeds of the trial records ([`NOMINAL_SPEED`] for the tool's
//! origin, [`NOMINAL_ANGULAR_SPEED`] for its turn, whichever takes longer), so the physics moves the tool exactly as
//! fast as the record says it moved.

use super::{EvalError, Trial};
use crate::rigid::{Body, Material, RigidError, RigidWorld, TIME_STEP};
#[cfg(doc)]
use crate::scenario::{NOMINAL_ANGULAR_SPEED, NOMINAL_SPEED};
use tristar_geom::Pose;
use tristar_percept::TriangleMesh;

/// How far the path may ask a point of the held tool below the table top before the arm halts, m: the give of a tool
/// held in a parallel gripper's soft pads, within which the tool rides up on the table instead.
pub const TABLE_STOP_DEPTH: f64 = 0.005;

/// The time a simulated trial runs on after the motion with the tool held still, s: a scooped object has a second to
/// fall out or settle in, a pushed one to stop sliding.
pub const HOLD_TIME: f64 = 1.0;

/// Two bodies touch when this close, m.
pub const CONTACT_TOLERANCE: f64 = 0.001;

/// The tool crushed the manipulandum when it moved faster than this (m/s): the kinematic tool wedged it and the
/// contact solver shot it out. Nothing in a tabletop trial moves that fast by itself (a fall from 45 cm reaches
/// 3 m/s).
pub const CRUSH_SPEED: f64 = 3.0;

/// ... or when the tool went further than this (m) into it while it lay on the table: the kinematic tool pressed it
/// against the table, where nothing could push it out, and went through it (the solver's slack is a tenth of a
/// millimetre; away from the table, overlaps of a few millimetres are the convex decompositions' rounding of a
/// cup's inside). A real arm stops on the force long before either; the trial fails (`crushed`).
pub const CRUSH_OVERLAP: f64 = 0.002;

/// Friction of the tool's surface against the manipulandum and of the table top (wood and hard plastic).
pub const TOOL_FRICTION: f64 = 0.5;

/// The executed path as the table lets it be: each pose raised until the tool's lowest point is on the table top,
/// up to the first pose asking the tool more than [`TABLE_STOP_DEPTH`] into it (left out with all after it, at least
/// one pose kept); whether the arm stopped; and how far below the top the full path asked the tool (m, 0 when never).
pub(crate) fn on_table(tool: &TriangleMesh, executed: &[Pose]) -> (Vec<Pose>, bool, f64) {
    let lowest = |t: &Pose| {
        let r = t.rotation.to_rotation_matrix();
        let row = r.matrix().row(2);
        tool.vertices().iter().map(|v| row.dot(&v.coords.transpose())).fold(f64::INFINITY, f64::min)
            + t.translation.vector.z
    };
    let depths: Vec<f64> = executed.iter().map(|t| (-lowest(t)).max(0.0)).collect();
    let deepest = depths.iter().copied().fold(0.0, f64::max);
    let stop = depths.iter().position(|d| *d > TABLE_STOP_DEPTH);
    let kept = stop.unwrap_or(executed.len()).max(1);
    let raised = executed[..kept]
        .iter()
        .zip(&depths)
        .map(|(t, d)| Pose::from_parts((t.translation.vector + nalgebra::Vector3::z() * *d).into(), t.rotation))
        .collect();
    (raised, stop.is_some(), deepest)
}

/// The times of the executed poses at the nominal speeds, s from the first.
pub(crate) fn tool_times(executed: &[Pose]) -> Vec<f64> {
    let mut t = 0.0;
    let mut times = Vec::with_capacity(executed.len());
    for (k, b) in executed.iter().enumerate() {
        if k > 0 {
            t += crate::scenario::tool_step_time(&executed[k - 1], b);
        }
        times.push(t);
    }
    times
}

/// A trial's tool and manipulandum in a rigid world, the manipulandum at its start pose and of its sidecar's
/// material, the tool at the first executed pose.
pub(crate) struct Played {
    /// The world, after the motion and the hold.
    pub world: RigidWorld,
    /// The manipulandum's index in it.
    pub object: usize,
    /// The deepest overlap of the tool and the manipulandum seen at any step, m (0 when never).
    pub max_overlap: f64,
    /// Whether at some step the manipulandum touched the tool and not the table: the tool alone held it.
    pub lifted_by_tool: bool,
    /// The manipulandum's top speed, m/s.
    pub max_speed: f64,
    /// The deepest overlap of the tool and the manipulandum while the manipulandum touched the table, m.
    pub max_pinned_overlap: f64,
}

impl Played {
    /// Whether the tool crushed the manipulandum ([`CRUSH_SPEED`], [`CRUSH_OVERLAP`]).
    pub fn crushed(&self) -> bool {
        self.max_speed > CRUSH_SPEED || self.max_pinned_overlap > CRUSH_OVERLAP
    }
}

/// The manipulandum's material: its sidecar's, else [`Material::default`].
pub(crate) fn material(trial: &Trial) -> Material {
    trial.manipulandum.spec.material.unwrap_or_default()
}

/// Builds the world, lets `extras` add loose bodies, plays the trial's executed poses (checked by the caller) at
/// their nominal times and holds the tool still for [`HOLD_TIME`]; `each_step` sees the world after every step.
pub(crate) fn play(
    trial: &Trial,
    extras: impl FnOnce(&mut RigidWorld) -> Result<(), RigidError>,
    mut each_step: impl FnMut(&RigidWorld),
) -> Result<Played, EvalError> {
    let rigid = |object: &str| {
        let object = object.to_string();
        move |source: RigidError| EvalError::Rigid { object: object.clone(), source }
    };
    let material = material(trial);
    let executed = trial.executed;
    let first = executed.first().ok_or(EvalError::EmptyTrajectory { task: trial.task })?;
    let mut world = RigidWorld::new(material.friction, &trial.tool.mesh, first, TOOL_FRICTION)
        .map_err(rigid(&trial.tool.spec.name))?;
    let object = world
        .add_object(&trial.manipulandum.mesh, &trial.t_world_man_start, &material)
        .map_err(rigid(&trial.manipulandum.spec.name))?;
    extras(&mut world).map_err(rigid(&trial.manipulandum.spec.name))?;
    let mut max_overlap: f64 = 0.0;
    let mut lifted_by_tool = false;
    let mut max_speed: f64 = 0.0;
    let mut max_pinned_overlap: f64 = 0.0;
    let mut observe = |world: &RigidWorld| {
        max_speed = max_speed.max(world.speed(object));
        if let Some(gap) = world.gap(Body::Tool, Body::Dynamic(object)) {
            max_overlap = max_overlap.max(-gap);
            let on_table = world.touching(Body::Dynamic(object), Body::Table, CONTACT_TOLERANCE);
            lifted_by_tool |= gap <= CONTACT_TOLERANCE && !on_table;
            if on_table {
                max_pinned_overlap = max_pinned_overlap.max(-gap);
            }
        }
        each_step(world);
    };
    world.follow_timed(executed, &tool_times(executed), &mut observe);
    let hold = (HOLD_TIME / TIME_STEP).round() as usize;
    let here = world.tool_pose();
    for _ in 0..hold {
        world.move_tool(&here);
        observe(&world);
    }
    Ok(Played { world, object, max_overlap, lifted_by_tool, max_speed, max_pinned_overlap })
}
