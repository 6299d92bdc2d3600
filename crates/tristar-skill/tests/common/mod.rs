//! A deterministic generator of synthetic demonstrations with a known generating skill, for the tests.
//!
//! World: z up, tables at z = 0. Every tool frame here has its origin at the tool's working point and its z axis
//! along the tool's working direction. Hand noise: 1 mm (σ per axis) on positions and 0.3° (σ per axis, about
//! 0.5° in all) on orientations of every keyframe and of every perceived manipulandum pose.

#![allow(dead_code)]

pub mod star2;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tristar_geom::Pose;
use tristar_skill::{Demonstration, ObjectGeometry};

pub const POS_NOISE: f64 = 1e-3;
pub const ROT_NOISE_DEG: f64 = 0.3;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn trans(x: f64, y: f64, z: f64) -> Pose {
    Pose::translation(x, y, z)
}

pub fn rot(axis: Vector3<f64>, angle: f64) -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle),
    )
}

pub fn rx(a: f64) -> Pose {
    rot(Vector3::x(), a)
}
pub fn ry(a: f64) -> Pose {
    rot(Vector3::y(), a)
}
pub fn rz(a: f64) -> Pose {
    rot(Vector3::z(), a)
}

fn gauss(r: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u1: f64 = r.random::<f64>().max(1e-300);
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// The pose with hand noise: a small rotation and translation in its own frame.
pub fn noisy(r: &mut ChaCha8Rng, t: &Pose, scale: f64) -> Pose {
    let s = ROT_NOISE_DEG.to_radians() * scale;
    let w = Vector3::new(gauss(r) * s, gauss(r) * s, gauss(r) * s);
    let p = Vector3::new(gauss(r), gauss(r), gauss(r)) * POS_NOISE * scale;
    t * Pose::from_parts(Translation3::from(p), UnitQuaternion::from_scaled_axis(w))
}

/// A random pose on the table: x in [0.4, 0.7], y in [−0.3, 0.3], any yaw.
pub fn on_table(r: &mut ChaCha8Rng) -> Pose {
    trans(r.random_range(0.4..0.7), r.random_range(-0.3..0.3), 0.0) * rz(r.random_range(-PI..PI))
}

fn demo(task: &str, start: Pose, goal: Pose, keyframes: Vec<Pose>, r: &mut ChaCha8Rng, noise: f64) -> Demonstration {
    let start_seen = noisy(r, &start, noise);
    let goal_seen = noisy(r, &goal, noise);
    let kf = keyframes.iter().map(|k| noisy(r, k, noise)).collect();
    Demonstration::new(task, format!("{task}-tool"), format!("{task}-man"), start_seen, goal_seen, kf)
}

// ---------------------------------------------------------------------------------------------------------------
// Knocking (Non-Pose-Based): a gavel taps the top of a 5 cm block from headings in [−60°, 60°] about its vertical.

pub const KNOCK_STRIKE: f64 = 0.05;
pub const KNOCK_LIFT: f64 = 0.08;

/// The gavel's pose over the block at heading `alpha` (the functional start): 5 cm above the top, face down.
pub fn knock_hover(alpha: f64) -> Pose {
    rz(alpha) * trans(0.01, 0.0, 0.10) * rx(PI)
}

/// The preparation start in the functional-start frame.
pub fn knock_prep() -> Pose {
    trans(0.05, -0.10, -0.20) * rx(20f64.to_radians())
}

/// `n` knocking demonstrations; the one at `bad` (if any) holds the gavel tilted 25° off the class.
pub fn knocking(n: usize, seed: u64, bad: Option<usize>, noise: f64) -> (Vec<Demonstration>, Vec<f64>) {
    let mut r = rng(seed);
    let mut alphas = Vec::new();
    let demos = (0..n)
        .map(|i| {
            let man = on_table(&mut r);
            let alpha = r.random_range(-60f64..60.0).to_radians();
            alphas.push(alpha);
            let tilt = if Some(i) == bad { ry(25f64.to_radians()) } else { Pose::identity() };
            let hover = man * knock_hover(alpha) * tilt;
            let prep = hover * knock_prep();
            let prep_mid = hover
                * tristar_geom::ScrewMotion::between_body(&Pose::identity(), &knock_prep()).unwrap().exp_fraction(0.5);
            let strike = hover * trans(0.0, 0.0, KNOCK_STRIKE);
            let mut kf = vec![prep];
            if i % 3 == 1 {
                kf.push(prep_mid);
            }
            kf.push(hover);
            if i % 2 == 0 {
                kf.push(hover * trans(0.0, 0.0, KNOCK_STRIKE / 2.0));
            }
            kf.push(strike);
            kf.push(strike * trans(0.0, 0.0, -KNOCK_LIFT));
            demo("knocking", man, man, kf, &mut r, noise)
        })
        .collect();
    (demos, alphas)
}

// ---------------------------------------------------------------------------------------------------------------
// Stirring (Non-Pose-Based): a spatula 4 cm off the axis of a bowl stirs 2 circles, starting at headings in
// [−90°, 90°].

pub const STIR_RADIUS: f64 = 0.04;
pub const STIR_DEPTH: f64 = 0.02;

pub fn stir_start(alpha: f64) -> Pose {
    rz(alpha) * trans(STIR_RADIUS, 0.0, STIR_DEPTH) * rx(PI)
}

pub fn stirring(n: usize, seed: u64, noise: f64) -> Vec<Demonstration> {
    let mut r = rng(seed);
    (0..n)
        .map(|i| {
            let man = on_table(&mut r);
            let alpha = r.random_range(-90f64..90.0).to_radians();
            let start = man * stir_start(alpha);
            let steps = if i % 2 == 0 { 8 } else { 6 };
            let mut kf = vec![start * trans(0.0, 0.0, -0.15)];
            if i % 3 == 0 {
                kf.push(start * trans(0.0, 0.0, -0.07));
            }
            for k in 0..=2 * steps {
                kf.push(man * rz(TAU * k as f64 / steps as f64) * stir_start(alpha));
            }
            kf.push(start * trans(0.0, 0.0, -0.15));
            demo("stirring", man, man, kf, &mut r, noise)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------------------------
// Pushing (Infinite-Goal): a plunger pushes a puck (radius 3 cm) 10–25 cm in any direction. In the goal-based frame
// (x along the push, z down) the tool's working point is on the puck's back, 1 cm up, with the tool frame equal to
// the goal-based frame turned 30° about its y axis (the handle slopes).

pub const PUCK_RADIUS: f64 = 0.03;

pub fn push_contact() -> Pose {
    trans(-PUCK_RADIUS, 0.0, -0.01) * ry(30f64.to_radians())
}

/// The goal-based frame of a pure translation `d` (horizontal) from `start`.
pub fn push_frame(start: &Pose, d: &Vector3<f64>) -> Pose {
    let x = d.normalize();
    let z = -Vector3::z();
    let y = z.cross(&x);
    let m = nalgebra::Matrix3::from_columns(&[x, y, z]);
    Pose::from_parts(
        Translation3::from(start.translation.vector),
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m)),
    )
}

pub fn pushing(n: usize, seed: u64, noise: f64) -> Vec<Demonstration> {
    let mut r = rng(seed);
    (0..n)
        .map(|i| {
            let man = on_table(&mut r);
            let beta: f64 = r.random_range(-PI..PI);
            let len: f64 = r.random_range(0.10..0.25);
            let d = Vector3::new(beta.cos(), beta.sin(), 0.0) * len;
            let goal = Translation3::from(d) * man;
            let frame = push_frame(&man, &d);
            let contact = frame * push_contact();
            let approach = frame * trans(-0.04, 0.0, 0.0) * push_contact();
            let end = Translation3::from(d) * contact;
            let mut kf = vec![approach * trans(-0.05, 0.08, -0.12) * rz(0.4), approach];
            if i % 2 == 0 {
                kf.push(contact);
            }
            if i % 3 == 0 {
                kf.push(Translation3::from(d * 0.5) * contact);
            }
            kf.push(end);
            kf.push(Translation3::new(0.0, 0.0, 0.10) * end);
            demo("pushing", man, goal, kf, &mut r, noise)
        })
        .collect()
}

/// Plunger head (a disk of radius 1 cm facing the tool's +x in the goal-based frame) and a puck (side and top).
pub fn pushing_geometry(puck_radius: f64) -> ObjectGeometry {
    let c = push_contact();
    // The disk lies in the goal-based frame's plane x = −radius; express it in the tool frame.
    let mut tool_points = Vec::new();
    for i in 0..=10 {
        for j in 0..=10 {
            let (y, z) = (-0.01 + 0.002 * i as f64, -0.01 + 0.002 * j as f64);
            if y * y + z * z <= 1e-4 + 1e-12 {
                tool_points.push(c.inverse() * Point3::new(-PUCK_RADIUS, y, -0.01 + z));
            }
        }
    }
    // A handle back and up from the head.
    for k in 1..=40 {
        tool_points.push(c.inverse() * Point3::new(-PUCK_RADIUS - 0.003 * k as f64, 0.0, -0.01 - 0.003 * k as f64));
    }
    let mut man = Vec::new();
    for a in 0..180 {
        let t = TAU * a as f64 / 180.0;
        for h in 0..=10 {
            man.push(Point3::new(puck_radius * t.cos(), puck_radius * t.sin(), 0.002 * h as f64));
        }
    }
    ObjectGeometry { tool_points, manipulandum_points: man }
}

// ---------------------------------------------------------------------------------------------------------------
// Screw-driving (Finite-Goal): a flat screwdriver drives a slotted screw (3 mm per turn) by 1.2–3.8 turns, with its
// blade in the slot at 0 or 180°. The screw's frame: origin at the head's top centre, z up.

pub const SCREW_PITCH: f64 = 0.003 / TAU; // m per rad

/// The screw's motion, in its own frame, when driven by `theta` (clockwise from above, into the board).
pub fn screw_motion(theta: f64) -> Pose {
    let axis = tristar_geom::ScrewAxis::rotation(&Point3::origin(), &-Vector3::z(), SCREW_PITCH).unwrap();
    tristar_geom::ScrewMotion::new(axis, theta).exp()
}

/// The screwdriver's pose in the screw frame at contact: tip 1 mm into the slot, shaft down, blade at `slot`.
pub fn screw_contact(slot: f64) -> Pose {
    trans(0.0, 0.0, -0.001) * rx(PI) * rz(slot)
}

pub fn screw_driving(n: usize, seed: u64, noise: f64) -> (Vec<Demonstration>, Vec<f64>) {
    let mut r = rng(seed);
    let mut turns = Vec::new();
    let demos = (0..n)
        .map(|i| {
            let man = on_table(&mut r) * trans(0.0, 0.0, 0.03);
            let t = r.random_range(1..4) as f64 + r.random_range(0.2..0.8);
            turns.push(t);
            let theta = t * TAU;
            let slot = if i % 2 == 0 { 0.0 } else { PI };
            let contact = man * screw_contact(slot);
            let mut kf = vec![contact * trans(0.05, 0.05, -0.20) * rx(0.3), contact * trans(0.0, 0.0, -0.03), contact];
            let step = if i % 2 == 0 { FRAC_PI_2 } else { TAU / 3.0 };
            let mut phi = step;
            while phi < theta {
                kf.push(man * screw_motion(phi) * screw_contact(slot));
                phi += step;
            }
            let end = man * screw_motion(theta) * screw_contact(slot);
            kf.push(end);
            kf.push(end * trans(0.0, 0.0, -0.10));
            demo("screw-driving", man, man * screw_motion(theta), kf, &mut r, noise)
        })
        .collect();
    (demos, turns)
}

// ---------------------------------------------------------------------------------------------------------------
// Scooping (Finite-Goal): a cup (its frame: origin at the opening's centre, z out of the opening) slides in along the
// table with its opening facing the object, turns the opening up about its own y axis through the origin, and lifts
// the object 8-12 cm. The object's frame: its centre, 2 cm above the table; the heading frame `h` of a demonstration
// is the object's position at the approach's heading.

pub const SCOOP_SLIDE: f64 = 0.08;
pub const SCOOP_HEIGHT: f64 = 0.01;

/// The cup upright at the functional start, in the heading frame: 1 cm above the object's centre.
pub fn scoop_upright() -> Pose {
    trans(0.0, 0.0, SCOOP_HEIGHT)
}

pub fn scooping(n: usize, seed: u64, noise: f64) -> Vec<Demonstration> {
    let mut r = rng(seed);
    (0..n)
        .map(|_| {
            let man = on_table(&mut r) * trans(0.0, 0.0, 0.02);
            let h = trans(man.translation.x, man.translation.y, man.translation.z) * rz(r.random_range(-PI..PI));
            let lift = r.random_range(0.08..0.12);
            let facing = |x: f64, z: f64| h * trans(x, 0.0, z) * ry(FRAC_PI_2);
            let kf = vec![
                facing(-0.15, 0.10),
                facing(-SCOOP_SLIDE, SCOOP_HEIGHT),
                facing(0.0, SCOOP_HEIGHT),
                h * scoop_upright() * ry(FRAC_PI_2 / 2.0),
                h * scoop_upright(),
                h * trans(0.0, 0.0, SCOOP_HEIGHT + lift),
                h * trans(-0.03, 0.0, SCOOP_HEIGHT + lift + 0.01),
            ];
            demo("scooping", man, trans(0.0, 0.0, lift) * man, kf, &mut r, noise)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------------------------
// Writing (Non-Pose-Based): a pen writes an "R" on a board (frame: z up, the letter in its xy plane), anywhere
// within ±5 cm, always upright: stem up 4 cm, a clockwise half circle of radius 1 cm from the top, a straight leg to
// (1.5 cm, 0). The pen rotates with the bowl. The one at `bad` wiggles its leg (an extra segment).

/// The pen's pose in the letter frame at parameter `u` of segment `seg` (0: stem, 1: bowl, 2: leg), for a letter
/// written at `scale`.
pub fn letter_pose(seg: usize, u: f64, scale: f64) -> Pose {
    let down = rx(PI);
    match seg {
        0 => trans(0.0, 0.04 * u * scale, 0.0) * down,
        1 => {
            let c = Vector3::new(0.0, 0.03, 0.0) * scale;
            Translation3::from(c) * rz(-PI * u) * Translation3::from(-c) * trans(0.0, 0.04 * scale, 0.0) * down
        }
        _ => {
            let p = Vector3::new(0.0, 0.02, 0.0).lerp(&Vector3::new(0.015, 0.0, 0.0), u) * scale;
            Translation3::from(p) * rz(-PI) * down
        }
    }
}

pub fn writing(n: usize, seed: u64, bad: Option<usize>, noise: f64) -> (Vec<Demonstration>, Vec<Pose>) {
    let mut r = rng(seed);
    let mut letters = Vec::new();
    let demos = (0..n)
        .map(|i| {
            let board = on_table(&mut r) * trans(0.0, 0.0, 0.01);
            let letter = board * trans(r.random_range(-0.05..0.05), r.random_range(-0.05..0.05), 0.0);
            letters.push(letter);
            let start = letter * letter_pose(0, 0.0, 1.0);
            let mut kf = vec![start * trans(0.0, 0.0, -0.10)];
            if i % 2 == 1 {
                kf.push(letter * letter_pose(0, 0.5, 1.0));
            } else {
                kf.push(start);
            }
            if i % 2 == 1 {
                kf.insert(1, start);
            }
            kf.push(letter * letter_pose(0, 1.0, 1.0));
            let bowl_steps = if i % 3 == 0 { 4 } else { 6 };
            for k in 1..=bowl_steps {
                kf.push(letter * letter_pose(1, k as f64 / bowl_steps as f64, 1.0));
            }
            if Some(i) == bad {
                kf.push(letter * trans(0.012, 0.006, 0.0) * rz(-PI) * rx(PI));
            }
            let end = letter * letter_pose(2, 1.0, 1.0);
            kf.push(end);
            kf.push(end * trans(0.0, 0.0, -0.10));
            demo("writing", board, board, kf, &mut r, noise)
        })
        .collect();
    (demos, letters)
}

/// A spatula (blade 3 cm up from its tip, handle to 25 cm, the tool's z pointing down to the tip) and a
/// hemispherical bowl of radius 8 cm standing on its frame's origin.
pub fn stirring_geometry() -> ObjectGeometry {
    let mut tool_points = Vec::new();
    for k in 0..=30 {
        for x in [-0.01, 0.0, 0.01] {
            tool_points.push(Point3::new(x, 0.0, -0.001 * k as f64));
        }
    }
    for k in 1..=55 {
        tool_points.push(Point3::new(0.0, 0.0, -0.03 - 0.004 * k as f64));
    }
    let mut manipulandum_points = Vec::new();
    for i in 0..=30 {
        let polar = std::f64::consts::FRAC_PI_2 * i as f64 / 30.0;
        for j in 0..72 {
            let az = TAU * j as f64 / 72.0;
            let r = 0.08 * polar.sin();
            manipulandum_points.push(Point3::new(r * az.cos(), r * az.sin(), 0.08 - 0.08 * polar.cos()));
        }
    }
    ObjectGeometry { tool_points, manipulandum_points }
}
