//! Numerical robustness of learning (issue 9): coincident keyframes, a functional motion of exactly half a turn,
//! and contact angles that straddle ±π. Each must come out as a skill or a typed error, never a panic, and where a
//! skill comes out it must be the one the demonstrations show.

mod common;

use std::f64::consts::PI;

use common::*;
use proptest::prelude::*;
use tristar_geom::{Pose, angle};
use tristar_skill::contact::learn_contact_class;
use tristar_skill::{ApplyParams, ContactAngles, ContactParams, Demonstration, LearnParams, Skill, TaskConfig};

const CASES: u32 = 48;

fn learn(demos: &[Demonstration]) -> Result<Skill, tristar_skill::LearnError> {
    Skill::learn(demos, None, &LearnParams::default())
}

fn finite_pose(t: &Pose) -> bool {
    t.translation.vector.iter().chain(t.rotation.coords.iter()).all(|x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    /// Repeating keyframes (a user who pressed "record" twice) changes nothing: the same category and the same
    /// functional motion as without the repeats.
    #[test]
    fn coincident_keyframes_change_nothing(seed in 0u64..1000, repeats in proptest::collection::vec((0usize..8, 1usize..4), 1..6)) {
        let (demos, _) = knocking(6, seed, None, 0.0);
        let clean = learn(&demos).expect("clean knocking demonstrations learn");
        let mut doubled = demos.clone();
        for (i, (at, times)) in repeats.iter().enumerate() {
            let d = &mut doubled[i % 6];
            let k = at % d.keyframes.len();
            let pose = d.keyframes[k];
            for _ in 0..*times {
                d.keyframes.insert(k, pose);
            }
        }
        let skill = learn(&doubled).expect("repeated keyframes still learn");
        prop_assert_eq!(skill.category, clean.category);
        prop_assert_eq!(skill.template.functional.len(), clean.template.functional.len());
        for (a, b) in skill.template.functional.iter().zip(&clean.template.functional) {
            prop_assert!((a.theta - b.theta).abs() < 1e-9, "{} vs {}", a.theta, b.theta);
        }
    }

    /// A stir of exactly half a turn, shown in one keyframe step (so the screw between the two keyframes is a
    /// rotation of exactly π, whose axis sign the logarithm must pick) or in two.
    #[test]
    fn a_functional_half_turn(seed in 0u64..1000, n in 3usize..7, split in proptest::bool::ANY) {
        let mut r = rng(seed);
        let demos: Vec<Demonstration> = (0..n)
            .map(|_| {
                let man = on_table(&mut r);
                let alpha = 0.3;
                let start = man * stir_start(alpha);
                let mut kf = vec![start * trans(0.0, 0.0, -0.15), start];
                if split {
                    kf.push(man * rz(PI / 2.0) * stir_start(alpha));
                }
                kf.push(man * rz(PI) * stir_start(alpha));
                kf.push(man * rz(PI) * stir_start(alpha) * trans(0.0, 0.0, -0.15));
                Demonstration::new("stirring", "spatula", "bowl", man, man, kf)
            })
            .collect();
        match learn(&demos) {
            Ok(skill) => {
                let turned: f64 = skill.template.functional.iter().map(|m| m.rotation_angle()).sum();
                prop_assert!((turned - PI).abs() < 1e-6, "the functional component turns π, got {turned}");
                let config = TaskConfig::at(Pose::translation(0.1, 0.2, 0.0));
                let cands = skill.apply(&config, &ApplyParams::default()).expect("the skill applies");
                prop_assert!(!cands.is_empty());
                for c in &cands {
                    prop_assert!(c.trajectory.waypoints().iter().all(|w| finite_pose(&w.t_world_tool)));
                }
            }
            Err(e) => prop_assert!(false, "half-turn demonstrations must learn: {e}"),
        }
    }

    /// Contact poses turned about one axis by angles in two clusters, one of them straddling ±π: the learned angles
    /// are two discrete values, one near 0 and one near ±π (a linear mean of −π + ε and π − ε would give 0).
    #[test]
    fn contact_angles_straddling_pi(
        near_zero in proptest::collection::vec(-0.02f64..0.02, 8..12),
        near_pi in proptest::collection::vec(-0.03f64..0.03, 8..12),
        x in -0.05f64..0.05,
    ) {
        let t0 = trans(x, 0.0, 0.1) * rx(PI);
        let mut frames: Vec<(usize, Pose)> = Vec::new();
        for a in &near_zero {
            frames.push((frames.len(), rz(*a) * t0));
        }
        for a in &near_pi {
            frames.push((frames.len(), rz(angle::wrap(PI + a)) * t0));
        }
        let mut excluded = Vec::new();
        let (class, kept) = learn_contact_class(&frames, &ContactParams::default(), &mut excluded)
            .expect("two clean clusters learn");
        prop_assert_eq!(kept.len(), frames.len(), "{:?}", excluded);
        match &class.angles {
            ContactAngles::Discrete(a) => {
                prop_assert_eq!(a.len(), 2, "{:?}", a);
                let mut d: Vec<f64> = a.iter().map(|x| angle::distance(*x, 0.0)).collect();
                d.sort_by(f64::total_cmp);
                prop_assert!(d[0] < 0.05 && (d[1] - PI).abs() < 0.05, "angles {:?}", a);
            }
            other => prop_assert!(false, "expected two discrete angles, got {:?}", other),
        }
    }

    /// Contact angles spread evenly over an arc through ±π: a range whose middle is near π and that holds every
    /// angle (not the complementary arc through 0).
    #[test]
    fn contact_range_through_pi(width in 1.0f64..2.0, n in 12usize..30, x in -0.05f64..0.05) {
        let t0 = trans(x, 0.0, 0.1) * rx(PI);
        let angles: Vec<f64> =
            (0..n).map(|k| angle::wrap(PI - width / 2.0 + width * k as f64 / (n - 1) as f64)).collect();
        let frames: Vec<(usize, Pose)> = angles.iter().enumerate().map(|(i, a)| (i, rz(*a) * t0)).collect();
        let mut excluded = Vec::new();
        let (class, _) = learn_contact_class(&frames, &ContactParams::default(), &mut excluded).expect("a range learns");
        match &class.angles {
            ContactAngles::Range(arc) => {
                prop_assert!((arc.width - width).abs() < 1e-6, "width {} vs {width}", arc.width);
                // the angles are about the origin (the first pose), so the poses must be reproduced
                for (i, _) in &frames {
                    let reproduced = (0..=360).any(|k| {
                        let th = arc.start + arc.width * k as f64 / 360.0;
                        let (r, t) = tristar_geom::pose::distance(&class.pose(th), &frames[*i].1);
                        r < 0.01 && t < 1e-3
                    });
                    prop_assert!(reproduced, "pose {i} is in the learned range");
                }
            }
            other => prop_assert!(false, "expected a range, got {:?}", other),
        }
    }
}
