//! Learning from arbitrary demonstration sets (`Skill::learn`), then applying the skill: the demonstrations are
//! built from small steps (centimetres, multiples of π/8 about a coordinate axis, sometimes a raw number), so that
//! coincident keyframes, exact half turns, motionless tools and mixed ids all come up often.
//!
//! The skill is applied with steps of 1 cm and 10° (poses and contact-range angles) instead of the default 1 mm and
//! 1°: the steps only scale how many poses and candidates are made, every branch of the application (interpolation,
//! the contact range, the touch search, the pose budget) runs the same. At the default steps an input whose set
//! learns is applied as up to 181 candidates (a contact range at 1°) of thousands of poses each (1 mm), and the
//! target slowed to 330–380 executions a second as its corpus filled with such sets, short of 1,000,000 executions
//! in the time there was; at ten times the steps there are a tenth of the candidates and of the poses of each. The
//! pose budget (fault 13) is still reached, by raw components of kilometres.
#![no_main]

use arbitrary::Arbitrary;
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use tristar_geom::{InterpolationStep, Pose};
use tristar_skill::{ApplyParams, Demonstration, LearnParams, Skill, TaskConfig};

#[derive(Debug, Arbitrary)]
struct Step {
    dx: i8,
    dy: i8,
    dz: i8,
    axis: u8,
    eighths: i8,
    /// now and then a raw quaternion or translation component (NaN, infinity, not unit)
    raw: Option<(u8, f64)>,
}

impl Step {
    fn pose(&self) -> Pose {
        let axis = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][(self.axis % 3) as usize];
        let rot = UnitQuaternion::from_axis_angle(&axis, f64::from(self.eighths) * std::f64::consts::PI / 8.0);
        let mut t = Vector3::new(f64::from(self.dx), f64::from(self.dy), f64::from(self.dz)) * 0.01;
        let mut q = *rot.quaternion();
        if let Some((k, v)) = self.raw {
            match k % 7 {
                0..=2 => t[(k % 3) as usize] = v,
                3 => q.w = v,
                4 => q.i = v,
                5 => q.j = v,
                _ => q.k = v,
            }
        }
        Pose::from_parts(Translation3::from(t), UnitQuaternion::new_unchecked(Quaternion::from(q.coords)))
    }
}

#[derive(Debug, Arbitrary)]
struct Demo {
    ids: u8,
    start: Step,
    goal: Option<Step>,
    first: Step,
    steps: Vec<Step>,
}

#[derive(Debug, Arbitrary)]
struct Input {
    demos: Vec<Demo>,
    config_start: Step,
    config_goal: Step,
}

mod common;

libfuzzer_sys::fuzz_target!(|input: Input| {
    if input.demos.len() > 24 || input.demos.iter().any(|d| d.steps.len() > 12) {
        return;
    }
    let names = ["knocking", "stirring"];
    let demos: Vec<Demonstration> = input
        .demos
        .iter()
        .map(|d| {
            let start = d.start.pose();
            let goal = d.goal.as_ref().map_or(start, |g| start * g.pose());
            let mut k = start * d.first.pose();
            let mut keyframes = vec![k];
            for s in &d.steps {
                k *= s.pose();
                keyframes.push(k);
            }
            // one demonstration in eight is of another task, tool or manipulandum; the rest agree, so that
            // learning gets past the id check
            let odd = d.ids >= 224;
            let id = |bit: u8| names[(odd && (d.ids >> bit) & 1 == 1) as usize];
            Demonstration::new(id(0), id(1), id(2), start, goal, keyframes)
        })
        .collect();
    let Ok(skill) = Skill::learn(&demos, None, &LearnParams::default()) else { return };
    let start = input.config_start.pose();
    let config = TaskConfig::new(start, start * input.config_goal.pose());
    let params = ApplyParams {
        step: InterpolationStep { angular: 10f64.to_radians(), linear: 0.01 },
        range_step: 10f64.to_radians(),
        ..ApplyParams::default()
    };
    if let Ok(cands) = skill.apply(&config, &params) {
        common::assert_finite_candidates(&cands);
    }
});
