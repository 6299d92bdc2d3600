//! Bad input gives typed errors that name the demonstration, the field and what was expected.

mod common;

use common::*;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use tristar_geom::{GeomError, Pose};
use tristar_skill::{
    ApplyError, ApplyParams, Demonstration, FormatError, IdField, LearnError, LearnParams, PoseField, Skill,
    TaskCategory, TaskConfig,
};

fn learn(demos: &[Demonstration]) -> Result<Skill, LearnError> {
    Skill::learn(demos, None, &LearnParams::default())
}

#[test]
fn fewer_than_two_demonstrations() {
    let (demos, _) = knocking(1, 1, None, 1.0);
    assert_eq!(learn(&demos).unwrap_err(), LearnError::TooFewDemonstrations { found: 1 });
    assert_eq!(learn(&[]).unwrap_err(), LearnError::TooFewDemonstrations { found: 0 });
}

#[test]
fn mismatched_ids() {
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[2].tool = "hammer".into();
    let err = learn(&demos).unwrap_err();
    assert_eq!(
        err,
        LearnError::Mismatch {
            index: 2,
            field: IdField::Tool,
            found: "hammer".into(),
            expected: "knocking-tool".into()
        }
    );
    assert!(err.to_string().contains("demonstration 2: tool is `hammer`"), "{err}");
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[3].task = "stirring".into();
    assert!(matches!(learn(&demos).unwrap_err(), LearnError::Mismatch { index: 3, field: IdField::Task, .. }));
}

#[test]
fn nan_and_non_orthonormal_poses() {
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[3].keyframes[2].translation.vector.y = f64::NAN;
    let err = learn(&demos).unwrap_err();
    assert_eq!(
        err,
        LearnError::InvalidPose {
            index: 3,
            field: PoseField::Keyframe(2),
            source: GeomError::NonFinite { what: "translation" }
        }
    );
    assert!(err.to_string().contains("demonstration 3, keyframes[2] (t_world_tool)"), "{err}");

    let (mut demos, _) = knocking(4, 1, None, 1.0);
    let skewed = UnitQuaternion::new_unchecked(Quaternion::new(1.0, 0.2, 0.0, 0.0));
    demos[1].t_world_man_goal = Pose::from_parts(Translation3::new(0.5, 0.0, 0.0), skewed);
    let err = learn(&demos).unwrap_err();
    assert!(
        matches!(
            err,
            LearnError::InvalidPose {
                index: 1,
                field: PoseField::ManipulandumGoal,
                source: GeomError::NotARotation { .. }
            }
        ),
        "{err:?}"
    );
}

#[test]
fn empty_and_motionless_keyframes() {
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[1].keyframes.clear();
    assert_eq!(learn(&demos).unwrap_err(), LearnError::NoKeyframes { index: 1 });
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[2].keyframes = vec![trans(0.1, 0.2, 0.3); 5];
    assert_eq!(learn(&demos).unwrap_err(), LearnError::NoMotion { index: 2, keyframes: 5 });
}

#[test]
fn keyframes_in_the_wrong_unit_or_frame() {
    // Millimetres read as metres: one keyframe of a demonstration 1000 times too far out.
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    let start = demos[2].t_world_man_start.translation.vector;
    let k = &mut demos[2].keyframes[1].translation.vector;
    *k = start + (*k - start) * 1000.0;
    let err = learn(&demos).unwrap_err();
    assert!(
        matches!(err, LearnError::TooFarFromManipulandum { index: 2, field: PoseField::Keyframe(1), limit, .. } if limit == 5.0),
        "{err:?}"
    );
    assert!(err.to_string().contains("are the positions in metres"), "{err}");
    // A goal 14.6 km from the start (what fuzzing found: it ran `apply` out of memory before its budget existed).
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[0].t_world_man_goal.translation.vector.x += 14_600.0;
    assert!(matches!(
        learn(&demos).unwrap_err(),
        LearnError::TooFarFromManipulandum { index: 0, field: PoseField::ManipulandumGoal, .. }
    ));
    // The whole demonstration set moved 1 km away in the world frame is still learned: the limit is relative.
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    let far = Pose::from_parts(Translation3::new(1000.0, -800.0, 3.0), UnitQuaternion::identity());
    for d in &mut demos {
        d.t_world_man_start = far * d.t_world_man_start;
        d.t_world_man_goal = far * d.t_world_man_goal;
        d.keyframes.iter_mut().for_each(|t| *t = far * *t);
    }
    assert!(learn(&demos).is_ok());
}

#[test]
fn a_finishing_along_the_functional_line_leaves_no_functional_motion() {
    // A scoop-like Finite-Goal task: slide in, turn the opening up, lift 10 cm, then finish by another 2 cm
    // straight up. The lift and the finishing are one segment, so the functional start the goal implies lies at
    // the end of the turn and nothing of the functional component is left: learning must say so rather than write
    // a skill its own reader refuses (what the teacher's scooping did before its finishing moved back).
    let mut r = rng(7);
    let demos: Vec<Demonstration> = (0..6)
        .map(|_| {
            let man = on_table(&mut r);
            let goal = Translation3::new(0.0, 0.0, 0.10) * man;
            let engulf = man * trans(-0.02, 0.0, 0.04);
            let before = engulf * trans(-0.08, 0.0, 0.0);
            let upright = engulf * ry(-std::f64::consts::FRAC_PI_2);
            let lifted = Translation3::new(0.0, 0.0, 0.10) * upright;
            let finish = Translation3::new(0.0, 0.0, 0.02) * lifted;
            let kf =
                vec![Translation3::new(0.0, 0.05, 0.12) * before * rz(0.3), before, engulf, upright, lifted, finish];
            Demonstration::new("scooping", "scoop", "duck", man, goal, kf)
        })
        .collect();
    let err = learn(&demos).unwrap_err();
    assert!(matches!(err, LearnError::NoFunctionalMotion { category: TaskCategory::FiniteGoal }), "{err:?}");
    assert!(err.to_string().contains("the finishing moves differently"), "{err}");
}

#[test]
fn too_few_keyframes_for_the_category() {
    // A knock with only a preparation (two keyframes): one segment, where preparation and finishing need two.
    let (mut demos, _) = knocking(4, 1, None, 1.0);
    demos[1].keyframes.truncate(2);
    assert_eq!(
        learn(&demos).unwrap_err(),
        LearnError::TooFewSegments { index: 1, found: 1, needed: 2, category: TaskCategory::NonPoseBased }
    );
    // A push without its push: preparation and finishing only.
    let mut demos = pushing(6, 2, 1.0);
    let last = demos[4].keyframes.len() - 1;
    demos[4].keyframes = vec![demos[4].keyframes[0], demos[4].keyframes[1], demos[4].keyframes[last]];
    assert_eq!(
        learn(&demos).unwrap_err(),
        LearnError::TooFewSegments { index: 4, found: 2, needed: 3, category: TaskCategory::InfiniteGoal }
    );
}

#[test]
fn ron_versions() {
    let (demos, _) = knocking(2, 1, None, 1.0);
    let text = demos[0].to_ron().unwrap();
    assert_eq!(Demonstration::from_ron(&text).unwrap(), demos[0]);
    // Written with struct names, as a hand-edited file might be: still read.
    let named = ron::ser::to_string_pretty(&demos[0], ron::ser::PrettyConfig::default().struct_names(true)).unwrap();
    assert!(named.starts_with("Demonstration("), "{}", &named[..40]);
    assert_eq!(Demonstration::from_ron(&named).unwrap(), demos[0]);
    let future = text.replacen("version: 1", "version: 7", 1);
    let err = Demonstration::from_ron(&future).unwrap_err();
    assert_eq!(err, FormatError::UnsupportedVersion { what: "demonstration", found: 7, supported: 1 });
    assert!(err.to_string().contains("format version 7 is not supported"), "{err}");
    let none = text.replacen("version: 1,", "", 1);
    assert_eq!(
        Demonstration::from_ron(&none).unwrap_err(),
        FormatError::MissingVersion { what: "demonstration", supported: 1 }
    );
    assert!(matches!(Demonstration::from_ron("(version: 1, task: 3)"), Err(FormatError::Parse { .. })));
}

#[test]
fn a_skill_file_with_a_bad_pose_is_refused() {
    let (demos, _) = knocking(6, 1, None, 1.0);
    let skill = learn(&demos).unwrap();
    let mut bad = skill.clone();
    bad.contact.t_tool_man_origin.rotation = UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0));
    let err = Skill::from_ron(&bad.to_ron().unwrap()).unwrap_err();
    assert!(matches!(err, FormatError::Invalid { field: "contact.t_tool_man_origin", .. }), "{err:?}");
}

#[test]
fn apply_refuses_what_does_not_fit() {
    let (demos, _) = knocking(8, 1, None, 1.0);
    let knock = learn(&demos).unwrap();
    let mut config = TaskConfig::at(trans(0.5, 0.0, 0.0));
    config.circles = Some(2.0);
    assert!(matches!(
        knock.apply(&config, &ApplyParams::default()),
        Err(ApplyError::InvalidParameter { name: "circles", .. })
    ));
    config.circles = None;
    config.scale = Some(-1.0);
    assert!(matches!(
        knock.apply(&config, &ApplyParams::default()),
        Err(ApplyError::InvalidParameter { name: "scale", .. })
    ));
    let mut config = TaskConfig::at(trans(0.5, 0.0, 0.0));
    config.t_world_man_start.translation.vector.x = f64::INFINITY;
    assert!(matches!(
        knock.apply(&config, &ApplyParams::default()),
        Err(ApplyError::InvalidPose { field: PoseField::ManipulandumStart, .. })
    ));

    let push = learn(&pushing(8, 2, 1.0)).unwrap();
    let still = TaskConfig::at(trans(0.5, 0.0, 0.0));
    assert_eq!(push.apply(&still, &ApplyParams::default()).unwrap_err(), ApplyError::NoMovingDirection);
    let mut scaled = TaskConfig::new(trans(0.5, 0.0, 0.0), trans(0.7, 0.0, 0.0));
    scaled.scale = Some(2.0);
    assert!(matches!(
        push.apply(&scaled, &ApplyParams::default()),
        Err(ApplyError::InvalidParameter { name: "circles/scale/rotation", .. })
    ));
}
