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
