//! Properties: the taxonomy and the learned template do not depend on where the world frame is, and the learned
//! category and segment counts hold across many random demonstration sets.

mod common;

use common::*;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use tristar_geom::Pose;
use tristar_skill::{ContactAngles, Demonstration, LearnParams, Skill, TaskCategory};

fn moved(demos: &[Demonstration], w: &Pose) -> Vec<Demonstration> {
    demos
        .iter()
        .map(|d| Demonstration {
            t_world_man_start: w * d.t_world_man_start,
            t_world_man_goal: w * d.t_world_man_goal,
            keyframes: d.keyframes.iter().map(|k| w * k).collect(),
            ..d.clone()
        })
        .collect()
}

fn world_change() -> impl Strategy<Value = Pose> {
    (prop::array::uniform3(-2.0f64..2.0), prop::array::uniform3(-3.2f64..3.2)).prop_map(|(t, r)| {
        Pose::from_parts(Translation3::new(t[0], t[1], t[2]), UnitQuaternion::from_scaled_axis(Vector3::from(r)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A change of world frame moves every pose of every demonstration alike: the category, the segment counts
    /// and the body-frame template stay. (Gravity is moved with the world, or the Infinite-Goal frame changes.)
    #[test]
    fn learning_is_invariant_under_a_world_change(w in world_change(), seed in 0u64..1000) {
        let (knock, _) = knocking(8, seed, None, 1.0);
        let push = pushing(8, seed, 1.0);
        let (screw, _) = screw_driving(8, seed, 1.0);
        for demos in [knock, push, screw] {
            let params = LearnParams::default();
            let a = Skill::learn(&demos, None, &params).unwrap();
            let moved_params = LearnParams { gravity: w.rotation * params.gravity, ..params };
            let b = Skill::learn(&moved(&demos, &w), None, &moved_params).unwrap();
            prop_assert_eq!(a.category, b.category);
            prop_assert_eq!(a.template.functional.len(), b.template.functional.len());
            for (ma, mb) in a.template.functional.iter().zip(&b.template.functional) {
                prop_assert!((ma.twist() - mb.twist()).norm() < 1e-6);
            }
            let (angle, dist) = tristar_geom::pose::distance(&a.contact.t_tool_man_origin, &b.contact.t_tool_man_origin);
            prop_assert!(angle < 1e-6 && dist < 1e-6);
        }
    }
}

/// Many seeds, every task: the category, the number of functional segments and the kind of contact class.
#[test]
fn every_task_is_learned_across_seeds() {
    let params = LearnParams::default();
    for seed in 100..112 {
        let (knock, _) = knocking(20, seed, None, 1.0);
        let s = Skill::learn(&knock, None, &params).unwrap();
        assert_eq!((s.category, s.template.functional.len()), (TaskCategory::NonPoseBased, 1), "knocking {seed}");
        assert!(matches!(s.contact.angles, ContactAngles::Range(_)), "knocking {seed}: {:?}", s.contact);

        let s = Skill::learn(&stirring(20, seed, 1.0), None, &params).unwrap();
        assert_eq!((s.category, s.template.functional.len()), (TaskCategory::NonPoseBased, 1), "stirring {seed}");
        assert!(matches!(s.contact.angles, ContactAngles::Range(_)), "stirring {seed}: {:?}", s.contact);

        let s = Skill::learn(&pushing(20, seed, 1.0), None, &params).unwrap();
        assert_eq!(s.category, TaskCategory::InfiniteGoal, "pushing {seed}");
        assert!(matches!(&s.contact.angles, ContactAngles::Discrete(a) if a.len() == 1), "pushing {seed}");

        let (screw, _) = screw_driving(20, seed, 1.0);
        let s = Skill::learn(&screw, None, &params).unwrap();
        assert_eq!((s.category, s.template.functional.len()), (TaskCategory::FiniteGoal, 1), "screw {seed}");
        assert!(
            matches!(&s.contact.angles, ContactAngles::Discrete(a) if a.len() == 2),
            "screw {seed}: {:?}",
            s.contact
        );

        let (write, _) = writing(20, seed, None, 1.0);
        let s = Skill::learn(&write, None, &params).unwrap();
        assert_eq!((s.category, s.template.functional.len()), (TaskCategory::NonPoseBased, 3), "writing {seed}");
        assert!(s.report.excluded.len() <= 2, "writing {seed}: {:?}", s.report.excluded);
    }
}

/// Application at new configurations, over many seeds: the worst errors against the generator stay bounded.
#[test]
fn application_errors_across_seeds() {
    use std::f64::consts::{PI, TAU};
    use tristar_geom::pose::distance;
    use tristar_skill::{ApplyParams, Component, TaskConfig};
    let params = LearnParams::default();
    let apply = ApplyParams::default();
    let ends = |c: &tristar_skill::Candidate| {
        let f = c.trajectory.component(Component::Functional);
        (f[0].t_world_tool, f[f.len() - 1].t_world_tool)
    };
    let mut worst = [(0.0f64, 0.0f64); 4];
    let mut note = |k: usize, (a, d): (f64, f64)| worst[k] = (worst[k].0.max(a), worst[k].1.max(d));
    for seed in 200..210 {
        let mut r = rng(seed + 1000);
        // Pushing: start and end against the generator.
        let skill = Skill::learn(&pushing(20, seed, 1.0), None, &params).unwrap();
        let start = on_table(&mut r);
        let d = Vector3::new(0.15, -0.1, 0.0);
        let goal = Translation3::from(d) * start;
        let c = &skill.apply(&tristar_skill::TaskConfig::new(start, goal), &apply).unwrap()[0];
        let truth = push_frame(&start, &d) * push_contact();
        let (s, e) = ends(c);
        note(0, distance(&s, &truth));
        note(0, distance(&e, &(Translation3::from(d) * truth)));
        // Screw-driving: the end against the goal-implied pose.
        let (screw, _) = screw_driving(20, seed, 1.0);
        let skill = Skill::learn(&screw, None, &params).unwrap();
        let man = on_table(&mut r) * trans(0.0, 0.0, 0.03);
        let goal = man * screw_motion(2.7 * TAU);
        for c in skill.apply(&TaskConfig::new(man, goal), &apply).unwrap() {
            let (s, e) = ends(&c);
            note(1, distance(&e, &(goal * man.inverse() * s)));
        }
        // Knocking: every candidate's strike end is 5 cm below its start, straight down the block's vertical.
        let (knock, _) = knocking(20, seed, None, 1.0);
        let skill = Skill::learn(&knock, None, &params).unwrap();
        let block = on_table(&mut r);
        for c in skill.apply(&TaskConfig::at(block), &apply).unwrap().iter().step_by(10) {
            let (s, e) = ends(c);
            let drop = s.translation.vector - e.translation.vector;
            note(2, (drop.angle(&Vector3::z()), (drop.norm() - KNOCK_STRIKE).abs()));
        }
        // Writing at scale 0.8, rotated −20°: the letter's end.
        let (write, letters) = writing(20, seed, None, 1.0);
        let skill = Skill::learn(&write, None, &params).unwrap();
        let board = on_table(&mut r);
        let config = TaskConfig { scale: Some(0.8), rotation: Some(-20f64.to_radians()), ..TaskConfig::at(board) };
        let c = &skill.apply(&config, &apply).unwrap()[0];
        let letter = board * (write[0].t_world_man_start.inverse() * letters[0]);
        let (s, e) = ends(c);
        let tip = |p: &Pose| (letter.inverse() * nalgebra::Point3::from(p.translation.vector)).coords;
        let expected = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -20f64.to_radians())
            * Vector3::new(0.015, 0.0, 0.0)
            * 0.8;
        note(3, (0.0, (tip(&e) - tip(&s) - expected).norm()));
        let _ = PI;
    }
    let names = ["pushing start/end", "screw end vs goal", "knocking strike", "writing letter end"];
    for (n, w) in names.iter().zip(&worst) {
        println!("{n}: worst {:.2}° {:.2} mm", w.0.to_degrees(), w.1 * 1e3);
    }
    assert!(worst[0].0 < 1.5f64.to_radians() && worst[0].1 < 3e-3, "pushing {:?}", worst[0]);
    assert!(worst[1].0 < 1f64.to_radians() && worst[1].1 < 2.5e-3, "screw {:?}", worst[1]);
    assert!(worst[2].0 < 2f64.to_radians() && worst[2].1 < 1e-3, "knocking {:?}", worst[2]);
    assert!(worst[3].1 < 3e-3, "writing {:?}", worst[3]);
}
