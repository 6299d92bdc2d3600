//! The demonstration teacher: keyframe demonstrations of the seven tasks, as kinesthetic teaching gives them
//! (paper 2.2.1: "Twenty simulated training samples per task ... kinematic teaching of keyframe demonstrations").
//!
//! For each demonstration the teacher places the source manipulandum at a random pose in the workspace, chooses a
//! contact pose within the task's class (a knock or a cut from any heading, a push from the side facing the goal, a
//! screwdriver in the slot either way round), and records the tool's keyframes `t_world_tool`: the start of the
//! preparation, optional intermediate keyframes along each motion (so keyframe counts vary and the learner must merge
//! them), the functional motion, and the finishing. Every keyframe carries hand noise, and the manipulandum's start
//! and goal are "perceived" with a little noise of their own. Everything is drawn from one seeded stream, so the same
//! seed gives the same demonstrations, bit for bit.
//!
//! The teacher is the only part of the simulation that knows the task's intent; learning sees only the recorded
//! demonstrations, and the evaluators never see the teacher.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tristar_geom::{Pose, se3};
use tristar_skill::Demonstration;

use crate::Task;
use crate::evaluate::screw_driving::SCREW_LEAD;
use crate::letter;
use crate::world::{ObjectError, SceneObject};
use tristar_skill::object::{Feature, ObjectSpec};

/// How the teacher demonstrates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TeacherParams {
    /// Demonstrations per task. Default 20, as in the paper.
    pub demonstrations: usize,
    /// Hand noise of each keyframe's position (m, standard deviation per axis). Default 1 mm.
    pub hand_position_noise: f64,
    /// Hand noise of each keyframe's orientation (rad, standard deviation per axis). Default 0.5°.
    pub hand_orientation_noise: f64,
    /// Perception noise of the manipulandum's start and goal poses (m per axis). Default 0.5 mm.
    pub perception_position_noise: f64,
    /// Perception noise of their orientation (rad per axis). Default 0.25°.
    pub perception_orientation_noise: f64,
    /// Half the side of the square of the table (centred on the origin) where manipulanda are placed (m).
    /// Default 0.06.
    pub workspace_half_side: f64,
}

impl Default for TeacherParams {
    fn default() -> Self {
        Self {
            demonstrations: 20,
            hand_position_noise: 1e-3,
            hand_orientation_noise: 0.5f64.to_radians(),
            perception_position_noise: 0.5e-3,
            perception_orientation_noise: 0.25f64.to_radians(),
            workspace_half_side: 0.06,
        }
    }
}

/// Why demonstrations could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TeacherError {
    /// A source object could not be loaded.
    #[error(transparent)]
    World(#[from] ObjectError),
    /// A source object lacks a feature the task's demonstration needs.
    #[error("object `{object}` has no feature `{feature}`, which demonstrating {task} needs")]
    MissingFeature {
        /// The object.
        object: String,
        /// The feature.
        feature: &'static str,
        /// The task.
        task: Task,
    },
}

/// The source tool and manipulandum of each task, by name in `models/objects/`.
pub(crate) fn source_objects(task: Task) -> (&'static str, &'static str) {
    match task {
        Task::Knocking => ("gavel", "gavel_target"),
        Task::Stirring => ("spatula", "large_bowl"),
        Task::Pushing => ("plunger", "puck"),
        Task::Scooping => ("scooper", "duck"),
        Task::Cutting => ("butcher_knife", "square_putty"),
        Task::Writing => ("writing_brush", "writing_board"),
        Task::ScrewDriving => ("flat_screwdriver", "slotted_screw"),
    }
}

/// The seed of the committed demonstrations of `task` (`models/demos/<task>/`).
pub fn demo_seed(task: Task) -> u64 {
    0x7215_7a40 + Task::ALL.iter().position(|&t| t == task).expect("ALL holds every task") as u64
}

/// Demonstrations of `task` with its source objects from `models/objects/`, drawn from `seed`.
pub fn demonstrate(
    shipped: &crate::Shipped,
    task: Task,
    params: &TeacherParams,
    seed: u64,
) -> Result<Vec<Demonstration>, TeacherError> {
    let (tool, man) = source_objects(task);
    let (tool, man) = (shipped.object(tool)?, shipped.object(man)?);
    demonstrate_with(task, &tool, &man, params, seed)
}

/// Demonstrations of `task` with the given objects (which need the task's features: see [`crate::objects`]).
pub(crate) fn demonstrate_with(
    task: Task,
    tool: &SceneObject,
    man: &SceneObject,
    params: &TeacherParams,
    seed: u64,
) -> Result<Vec<Demonstration>, TeacherError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let teacher = Teacher { task, tool, man, params };
    (0..params.demonstrations).map(|_| teacher.one(&mut rng)).collect()
}

struct Teacher<'a> {
    task: Task,
    tool: &'a SceneObject,
    man: &'a SceneObject,
    params: &'a TeacherParams,
}

/// A demonstration before noise: the keyframes and the manipulandum's true start and goal.
struct Plan {
    keyframes: Vec<Pose>,
    t_world_man_start: Pose,
    t_world_man_goal: Pose,
}

impl Teacher<'_> {
    fn feature(&self, spec: &ObjectSpec, name: &'static str) -> Result<Feature, TeacherError> {
        spec.feature(name).cloned().ok_or(TeacherError::MissingFeature {
            object: spec.name.clone(),
            feature: name,
            task: self.task,
        })
    }

    fn one(&self, rng: &mut ChaCha8Rng) -> Result<Demonstration, TeacherError> {
        let plan = match self.task {
            Task::Knocking => self.knocking(rng)?,
            Task::Stirring => self.stirring(rng)?,
            Task::Pushing => self.pushing(rng)?,
            Task::Scooping => self.scooping(rng)?,
            Task::Cutting => self.cutting(rng)?,
            Task::Writing => self.writing(rng)?,
            Task::ScrewDriving => self.screw_driving(rng)?,
        };
        let p = self.params;
        let keyframes =
            plan.keyframes.iter().map(|k| noisy(k, p.hand_position_noise, p.hand_orientation_noise, rng)).collect();
        let perceive =
            |t: &Pose, rng: &mut ChaCha8Rng| noisy(t, p.perception_position_noise, p.perception_orientation_noise, rng);
        let start = perceive(&plan.t_world_man_start, rng);
        let goal = if plan.t_world_man_goal == plan.t_world_man_start {
            // A manipulandum that did not move is perceived twice, with independent noise.
            perceive(&plan.t_world_man_start, rng)
        } else {
            perceive(&plan.t_world_man_goal, rng)
        };
        Ok(Demonstration::new(self.task.name(), &self.tool.spec.name, &self.man.spec.name, start, goal, keyframes))
    }

    /// The manipulandum resting on the table at a random place and heading.
    fn place(&self, rng: &mut ChaCha8Rng) -> Pose {
        let h = self.params.workspace_half_side;
        let (x, y) = (rng.random_range(-h..=h), rng.random_range(-h..=h));
        resting_pose(self.man, x, y, rng.random_range(-PI..PI))
    }

    fn knocking(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let target = self.feature(&self.man.spec, "target")?;
        let face = self.feature(&self.tool.spec, "strike_face")?;
        let handle = self.feature(&self.tool.spec, "handle")?;
        let p = t_world_man * target.point;
        let n = t_world_man.rotation * dir(&target);
        // The face looks into the target; the handle lies level, at any heading (the contact class).
        let heading = rng.random_range(-PI..PI);
        let level = Vector3::new(heading.cos(), heading.sin(), 0.0);
        let r = align(&dir(&face), &dir(&handle), &-n, &level);
        // The hand aims 3 mm into the target, as a strike does (the target stops the tool; the keyframe is the intent).
        let strike = place_point(r, &face.point, &(p - n * 0.003));
        let hover = shifted(&strike, &(n * rng.random_range(0.06..0.10)));
        let prep_start = wander(&hover, rng, 0.08, 0.12, 25f64.to_radians());
        let lift = shifted(&strike, &(n * rng.random_range(0.05..0.09)));
        let mut keyframes = vec![prep_start];
        keyframes.extend(along(&prep_start, &hover, rng.random_range(0..=1), rng));
        keyframes.push(hover);
        keyframes.extend(along(&hover, &strike, rng.random_range(0..=1), rng));
        keyframes.push(strike);
        keyframes.push(lift);
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: t_world_man })
    }

    fn stirring(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let floor = self.feature(&self.man.spec, "floor")?;
        let tip = self.feature(&self.tool.spec, "tip")?;
        let floor_radius = floor.size.unwrap_or(0.05);
        let centre = t_world_man * floor.point;
        let up = t_world_man.rotation * dir(&floor);
        // Enter at any heading (the contact class), tip 1.5 cm above the floor, half-way to the wall, the handle
        // leaning outwards by 10°, the blade sweeping face-on.
        let phi = rng.random_range(-PI..PI);
        let radial = t_world_man.rotation * Vector3::new(phi.cos(), phi.sin(), 0.0);
        let tangent = up.cross(&radial);
        let lean = 10f64.to_radians();
        let down = -up * lean.cos() - radial * lean.sin();
        let tip_world = centre + radial * (0.45 * floor_radius) + up * 0.015;
        // The tool's z axis points to the tip; its x axis (the blade's width) along the tangent.
        let r = align(&dir(&tip), &Vector3::x(), &down, &tangent);
        let start = place_point(r, &tip.point, &tip_world);
        let above = shifted(&start, &(up * rng.random_range(0.14..0.2)));
        let prep_start = wander(&above, rng, 0.05, 0.08, 15f64.to_radians());
        // The stir: turns about the container's axis, keyframes every 60-120°.
        // One or one and a half circles: an arm holding the tool rigidly turns its last joint once per circle, and a
        // UR5e's wrist has two turns of range in all.
        let circles = if rng.random_bool(0.5) { 1.0 } else { 1.5 };
        let axis = Unit::new_normalize(up);
        let mut keyframes = vec![prep_start, start];
        let total = circles * TAU;
        let mut angle = 0.0;
        while angle < total - 1e-9 {
            angle = (angle + rng.random_range(60f64..120.0).to_radians()).min(total);
            let turn =
                Pose::from_parts(Translation3::from(centre.coords), UnitQuaternion::from_axis_angle(&axis, angle))
                    * Pose::from_parts(Translation3::from(-centre.coords), UnitQuaternion::identity());
            keyframes.push(turn * start);
        }
        // Lift the tool straight out from where the stir ended. (Before, it moved to above the start: after one and
        // a half circles that crossed the container diametrically and turned the tool half a turn, and the learned
        // finishing, the mean of the two kinds, swept the tip round the axis of a smaller container, Star 2's mug,
        // by 0.4 of a circle either way, which the evaluator counted.)
        let end = *keyframes.last().expect("the stir has keyframes");
        keyframes.push(shifted(&end, &(up * rng.random_range(0.14..0.2))));
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: t_world_man })
    }

    fn pushing(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let tip = self.feature(&self.tool.spec, "tip")?;
        let (lo, hi) = self.man.mesh.bounds();
        let radius = 0.5 * (hi.x - lo.x).max(hi.y - lo.y);
        let top = hi.z - lo.z;
        // Towards a goal 8-14 cm away in any direction, pushing with the face tilted 30° down.
        let alpha = rng.random_range(-PI..PI);
        let u = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
        let distance = rng.random_range(0.08..0.14);
        let pitch = 30f64.to_radians();
        let face_dir = u * pitch.cos() - Vector3::z() * pitch.sin();
        let side = Vector3::z().cross(&u);
        let r = align(&dir(&tip), &Vector3::y(), &face_dir, &side);
        let height = 0.005 + 0.038 * pitch.cos();
        let centre = t_world_man.translation.vector;
        let face_centre = Point3::from(
            Vector3::new(centre.x, centre.y, 0.0) - u * (radius - (height - top) * pitch.tan()) + Vector3::z() * height,
        );
        let contact = place_point(r, &tip.point, &face_centre);
        // The hand puts the face on the puck as it is, not on the ideal cylinder of its bounding box: slide along the
        // push until the face's plane meets the mesh's nearest vertex (the least of a linear function over a
        // polytope is at a vertex, so this is the exact touch of a flat face). The meshed rim lies up to half a
        // millimetre inside the ideal one, and a contact keyframe that starts inside the puck teaches a push that
        // overshoots by as much.
        let gap = self
            .man
            .mesh
            .vertices()
            .iter()
            .map(|v| face_dir.dot(&((t_world_man * v) - face_centre)))
            .fold(f64::INFINITY, f64::min);
        let contact = if gap.is_finite() { shifted(&contact, &(u * (gap / face_dir.dot(&u)))) } else { contact };
        let end = shifted(&contact, &(u * distance));
        let before = shifted(&contact, &(-u * rng.random_range(0.02..0.04)));
        let prep_start =
            wander(&shifted(&before, &(Vector3::z() * 0.1 - u * 0.05)), rng, 0.04, 0.06, 15f64.to_radians());
        let mut keyframes = vec![prep_start, before, contact];
        keyframes.extend(along(&contact, &end, rng.random_range(0..=1), rng));
        keyframes.push(end);
        keyframes.push(shifted(&end, &(Vector3::z() * 0.06 - u * 0.04)));
        let goal = Pose::from_parts(Translation3::from(centre + u * distance), t_world_man.rotation);
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: goal })
    }

    fn scooping(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let cavity = self.feature(&self.tool.spec, "cavity")?;
        let handle = self.feature(&self.tool.spec, "handle")?;
        let inner = cavity.size.unwrap_or(0.035);
        let (lo, hi) = self.man.mesh.bounds();
        let half_length = 0.5 * (hi.x - lo.x).max(hi.y - lo.y);
        // From any heading, the handle rising above the cup (its direction, handle towards cup, pointing down), as
        // a dustpan is used: the opening faces the object, tilted up by SCOOP_TILT, the cup pressed on the table
        // (its lowest point aimed 1 mm into it: the tool rides on the top, see evaluate::bodies), slid along the
        // table until the cavity point is over the object's centre, then turned opening up about the horizontal
        // axis through the cavity point while rising SCOOP_RISE (a turn in place would swing the cup's back into
        // the table), so that the handle trails behind the cup, and lifted.
        let alpha = rng.random_range(-PI..PI);
        let u = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
        let side = Vector3::z().cross(&u);
        let opening = u * SCOOP_TILT.cos() + Vector3::z() * SCOOP_TILT.sin();
        let r = align(&dir(&cavity), &dir(&handle), &opening, &-Vector3::z());
        let centre = t_world_man.translation.vector;
        let on_floor = place_point(r, &cavity.point, &Point3::from(Vector3::new(centre.x, centre.y, 0.0)));
        let lowest = crate::world::lowest_height(&self.tool.mesh, &on_floor);
        let engulf = shifted(&on_floor, &(Vector3::z() * (-lowest - 0.001)));
        // the low rim is `inner` from the cavity point, ahead of it by inner·sin(tilt)
        let before = shifted(&engulf, &(-u * (inner * SCOOP_TILT.sin() + half_length + 0.01)));
        let pivot = engulf * cavity.point;
        let turn = |angle: f64| rotate_about(&pivot, &side, -angle);
        let upright = shifted(&(turn(FRAC_PI_2 - SCOOP_TILT) * engulf), &(Vector3::z() * SCOOP_RISE));
        let lift_height = rng.random_range(0.08..0.12);
        let lifted = shifted(&upright, &(Vector3::z() * lift_height));
        // Finishing: 3 cm back towards where the scoop came from and 1 cm up, the object still in. Not straight up:
        // a finishing move along the lift's own line would be merged with the lift into one segment, and the
        // functional component (the lift, from the contact pose the goal implies) would have no end of its own.
        let finish = shifted(&lifted, &(-u * 0.03 + Vector3::z() * 0.01));
        let prep_start =
            wander(&shifted(&before, &(Vector3::z() * 0.1 - u * 0.05)), rng, 0.04, 0.06, 15f64.to_radians());
        let mut keyframes = vec![prep_start, before, engulf];
        keyframes.extend(along(&engulf, &upright, rng.random_range(0..=1), rng));
        keyframes.push(upright);
        keyframes.push(lifted);
        keyframes.push(finish);
        // The goal is the object when the lift ends (the end of the functional component): where the scoop picked
        // it up, lifted with it. The teacher records it as the start lifted by the lift (where in the cup the
        // object settles differs by millimetres and a tilt), a straight move in the object's frame whatever side
        // it was scooped from (a Finite-Goal task), so that the contact pose the goal implies is the upright pose
        // demonstrated. The finishing move carries it on; the learner relates the goal to the
        // functional end, as the authors' code does.
        let goal = Translation3::from(Vector3::z() * lift_height) * t_world_man;
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: goal })
    }

    fn cutting(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let top = self.feature(&self.man.spec, "top")?;
        let a = self.feature(&self.tool.spec, "edge_start")?;
        let b = self.feature(&self.tool.spec, "edge_end")?;
        let edge_dir = (b.point - a.point).normalize();
        let mid = nalgebra::center(&a.point, &b.point);
        // The edge level, at any heading (the contact class), pressed straight down through the putty to 1 mm
        // above the table.
        let heading = rng.random_range(-PI..PI);
        let level = Vector3::new(heading.cos(), heading.sin(), 0.0);
        let r = align(&dir(&a), &edge_dir, &-Vector3::z(), &level);
        let centre = t_world_man.translation.vector;
        let top_z = (t_world_man * top.point).z;
        let hover = place_point(r, &mid, &Point3::new(centre.x, centre.y, top_z + rng.random_range(0.02..0.04)));
        let through = place_point(r, &mid, &Point3::new(centre.x, centre.y, 0.001));
        let prep_start = wander(&shifted(&hover, &(Vector3::z() * 0.08)), rng, 0.05, 0.05, 15f64.to_radians());
        let mut keyframes = vec![prep_start, hover];
        keyframes.extend(along(&hover, &through, rng.random_range(0..=1), rng));
        keyframes.push(through);
        keyframes.push(shifted(&through, &(Vector3::z() * rng.random_range(0.06..0.1))));
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: t_world_man })
    }

    fn writing(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let t_world_man = self.place(rng);
        let tip = self.feature(&self.tool.spec, "tip")?;
        let t_world_letter = letter_frame(self.man, &t_world_man).ok_or(TeacherError::MissingFeature {
            object: self.man.spec.name.clone(),
            feature: "surface",
            task: self.task,
        })?;
        let normal = t_world_letter.rotation * Vector3::z();
        let letter_x = t_world_letter.rotation * Vector3::x();
        let r = align(&dir(&tip), &Vector3::x(), &-normal, &letter_x);
        let at = |q: nalgebra::Point2<f64>| t_world_letter * Point3::new(q.x, q.y, 0.0);
        let strokes = letter::strokes();
        let touch = place_point(r, &tip.point, &at(strokes[0].at(0.0)));
        let prep_start = wander(&shifted(&touch, &(normal * 0.1)), rng, 0.04, 0.05, 15f64.to_radians());
        let mut keyframes = vec![prep_start];
        keyframes.extend(along(&prep_start, &touch, rng.random_range(0..=1), rng));
        keyframes.push(touch);
        let mut current = touch;
        for s in &strokes {
            match *s {
                letter::Stroke::Line { to, .. } => {
                    current = Pose::from_parts(
                        Translation3::from((at(to).coords) - current.rotation * tip.point.coords),
                        current.rotation,
                    );
                    keyframes.push(current);
                }
                letter::Stroke::Arc { centre, sweep, .. } => {
                    let pivot = at(centre);
                    let steps = rng.random_range(3..=5);
                    let start = current;
                    for k in 1..=steps {
                        current = rotate_about(&pivot, &normal, sweep * k as f64 / steps as f64) * start;
                        keyframes.push(current);
                    }
                }
            }
        }
        keyframes.push(shifted(&current, &(normal * rng.random_range(0.03..0.06))));
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: t_world_man })
    }

    fn screw_driving(&self, rng: &mut ChaCha8Rng) -> Result<Plan, TeacherError> {
        let slot = self.feature(&self.man.spec, "slot")?;
        let tip = self.feature(&self.tool.spec, "tip")?;
        let h = self.params.workspace_half_side;
        let (x, y, yaw) = (rng.random_range(-h..=h), rng.random_range(-h..=h), rng.random_range(-PI..PI));
        let t_world_man = screw_pose(self.man, x, y, yaw);
        let axis = t_world_man.rotation * dir(&slot);
        let slot_dir = t_world_man.rotation * slot.secondary.unwrap_or_else(Vector3::x);
        // The blade in the slot either way round: two contact poses, 180° apart.
        let flip = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let tip_width = tip.secondary.unwrap_or_else(Vector3::x);
        let r = align(&dir(&tip), &tip_width, &-axis, &(slot_dir * flip));
        let slot_world = t_world_man * slot.point;
        let engaged = place_point(r, &tip.point, &slot_world);
        let hover = shifted(&engaged, &(axis * rng.random_range(0.02..0.04)));
        let prep_start = wander(&shifted(&hover, &(axis * 0.08)), rng, 0.04, 0.05, 15f64.to_radians());
        // Drive half a turn to a turn and a half (what a wrist can turn without regrasping), clockwise seen from
        // above, advancing 1.5 mm per turn; keyframes every 90-180°.
        let turns = rng.random_range(0.5..1.5);
        let drive = |angle: f64| screw_drive(&slot_world, &axis, angle);
        let mut keyframes = vec![prep_start, hover, engaged];
        let total = turns * TAU;
        let mut angle = 0.0;
        while angle < total - 1e-9 {
            angle = (angle + rng.random_range(90f64..180.0).to_radians()).min(total);
            keyframes.push(drive(angle) * engaged);
        }
        let end = drive(total) * engaged;
        keyframes.push(shifted(&end, &(axis * rng.random_range(0.04..0.07))));
        Ok(Plan { keyframes, t_world_man_start: t_world_man, t_world_man_goal: drive(total) * t_world_man })
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Geometry helpers

fn dir(f: &Feature) -> Vector3<f64> {
    f.direction.unwrap_or_else(Vector3::z)
}

/// An object resting on the table top at (x, y) with heading `yaw`: its lowest point on z = 0.
pub fn resting_pose(object: &SceneObject, x: f64, y: f64, yaw: f64) -> Pose {
    crate::sensor::resting_pose(&object.mesh, x, y, yaw)
}

/// A screw standing upright in the table (a pre-drilled board) with 12 mm of it above the top.
pub(crate) fn screw_pose(object: &SceneObject, x: f64, y: f64, yaw: f64) -> Pose {
    let (_, hi) = object.mesh.bounds();
    Pose::from_parts(Translation3::new(x, y, 0.012 - hi.z), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
}

/// How far the teacher tilts a scoop's opening up from the table as it slides it under an object (rad).
const SCOOP_TILT: f64 = 10.0 * PI / 180.0;

/// How far the teacher raises a scoop's cavity as it turns the opening up (m).
const SCOOP_RISE: f64 = 0.02;

/// Driving the screw by `angle` (rad, clockwise seen from where `axis` points): the world-frame motion that turns it
/// about the line through `slot` along `axis` and advances it against `axis` by [`SCREW_LEAD`] per turn.
pub(crate) fn screw_drive(slot: &Point3<f64>, axis: &Vector3<f64>, angle: f64) -> Pose {
    let advance = Pose::from_parts(Translation3::from(-axis * SCREW_LEAD * angle / TAU), UnitQuaternion::identity());
    advance * rotate_about(slot, axis, -angle)
}

/// The frame of the letter "R" on a board at `t_world_board`: on its `surface` feature, its x and y along the
/// board's, the letter centred on the feature point.
pub(crate) fn letter_frame(board: &SceneObject, t_world_board: &Pose) -> Option<Pose> {
    let s = board.spec.feature("surface")?;
    let offset = Vector3::new(-0.0175, -0.5 * letter::HEIGHT, 0.0);
    Some(t_world_board * Pose::from_parts(Translation3::from(s.point.coords + offset), UnitQuaternion::identity()))
}

/// The rotation taking the tool-frame directions `a_tool` and `b_tool` to `a_world` and (as near as possible, after
/// `a`) `b_world`.
fn align(
    a_tool: &Vector3<f64>,
    b_tool: &Vector3<f64>,
    a_world: &Vector3<f64>,
    b_world: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let frame = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let x = a.normalize();
        let mut y = b - x * x.dot(b);
        if y.norm() < 1e-9 {
            y = x.cross(&if x.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() });
        }
        let y = y.normalize();
        nalgebra::Rotation3::from_basis_unchecked(&[x, y, x.cross(&y)])
    };
    UnitQuaternion::from_rotation_matrix(&(frame(a_world, b_world) * frame(a_tool, b_tool).inverse()))
}

/// The tool pose with rotation `r` that puts the tool-frame point `p_tool` at `p_world`.
fn place_point(r: UnitQuaternion<f64>, p_tool: &Point3<f64>, p_world: &Point3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(p_world.coords - r * p_tool.coords), r)
}

/// The pose moved by `d` in the world.
fn shifted(t: &Pose, d: &Vector3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(t.translation.vector + d), t.rotation)
}

/// The rotation by `angle` about the line through `pivot` along `axis`, as a world-frame transform.
fn rotate_about(pivot: &Point3<f64>, axis: &Vector3<f64>, angle: f64) -> Pose {
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(*axis), angle);
    Pose::from_parts(Translation3::from(pivot.coords - q * pivot.coords), q)
}

/// A pose near `t`: moved up to `radius` sideways and `lift` up, and turned up to `angle`.
fn wander(t: &Pose, rng: &mut ChaCha8Rng, radius: f64, lift: f64, angle: f64) -> Pose {
    let a = rng.random_range(-PI..PI);
    let d = Vector3::new(a.cos(), a.sin(), 0.0) * rng.random_range(0.0..radius)
        + Vector3::z() * rng.random_range(0.0..lift);
    let w = Vector3::new(gauss(rng), gauss(rng), gauss(rng)).normalize() * rng.random_range(0.0..angle);
    let turned = Pose::from_parts(t.translation, UnitQuaternion::from_scaled_axis(w) * t.rotation);
    shifted(&turned, &d)
}

/// `count` keyframes at random places along the screw motion from `a` to `b`, in order.
fn along(a: &Pose, b: &Pose, count: usize, rng: &mut ChaCha8Rng) -> Vec<Pose> {
    let xi = se3::log(&(a.inverse() * b));
    let mut s: Vec<f64> = (0..count).map(|_| rng.random_range(0.25..0.75)).collect();
    s.sort_by(f64::total_cmp);
    s.into_iter().map(|s| a * se3::exp(&(xi * s))).collect()
}

/// A standard normal draw (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// The pose moved by a small random motion: N(0, σ_t) per axis and a rotation vector N(0, σ_r) per axis.
fn noisy(t: &Pose, sigma_t: f64, sigma_r: f64, rng: &mut ChaCha8Rng) -> Pose {
    let dt = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * sigma_t;
    let dr = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * sigma_r;
    Pose::from_parts(Translation3::from(t.translation.vector + dt), UnitQuaternion::from_scaled_axis(dr) * t.rotation)
}
