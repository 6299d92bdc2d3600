//! Star 2: the three-step alignment recovers known mappings, and substitute trajectories map poses as paper 2.3.2.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_percept::registration::pose_error;
use tristar_percept::{sampling, shapes};
use tristar_skill::alignment::{AlignmentObject, AlignmentStep, ObjectRole, ThreeStepAlignment};
use tristar_skill::substitute::{SubstituteObjects, plan_substitution, random_substitution};
use tristar_skill::{ApplyParams, Component, ContactAreas, ObjectGeometry, Substitution, TaskConfig};

mod common;

use common::star2::{centroid, hammer_points, knocking_skill, striking_face};

#[test]
fn a_rotated_copy_is_recovered() {
    let src = hammer_points(3000, 1);
    let contact = striking_face(&src);
    assert!(contact.len() > 20);
    let params = ThreeStepAlignment::default();
    for (k, (rx, ry, rz)) in [(0.7, -0.4, 1.9), (2.5, 0.3, -2.0), (-1.2, 1.1, 0.2)].into_iter().enumerate() {
        let t_sub_src = Isometry3::from_parts(
            Translation3::new(0.1 * k as f64, -0.2, 0.05),
            UnitQuaternion::from_euler_angles(rx, ry, rz),
        );
        let sub: Vec<Point3<f64>> = hammer_points(3000, 10 + k as u64).iter().map(|p| t_sub_src * p).collect();
        let r =
            params.align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool).unwrap();
        let truth = t_sub_src.inverse();
        for cand in [Some(&r.global), r.local.as_ref().ok()].into_iter().flatten() {
            let (er, _) = pose_error(&cand.t_src_sub, &truth);
            eprintln!(
                "pose {k} {:?}: rotation error {:.3} deg, similarity {:.2} mm",
                cand.step,
                er.to_degrees(),
                cand.similarity * 1e3
            );
        }
        let (er, et) = pose_error(&r.t_src_sub, &truth);
        assert!(er.to_degrees() < 2.0 && et < 3e-3, "pose {k}: {} deg, {} mm", er.to_degrees(), et * 1e3);
        // The substitute's contact area is its striking face.
        assert!(r.contact.iter().all(|&i| (truth * sub[i]).x > 0.096), "pose {k}");
        assert!(r.contact.len() as f64 > 0.7 * contact.len() as f64);
    }
}

#[test]
fn the_peers_pair_scaled_per_axis_and_turned() {
    // The substitute of bench/peers/bench_alignment.py: the hammer scaled per axis by (1.3, 0.8, 1.1), turned
    // 70° about (0.6, −0.3, 0.74), 5,000 points each. The hammer has no symmetry, so the rotation is determined;
    // the peers' Open3D pipeline came out 6° off in step 1 and 91° off in step 2 on it.
    let src = hammer_points(5000, 1);
    let contact = striking_face(&src);
    let scale = Vector3::new(1.3, 0.8, 1.1);
    let r_sub = UnitQuaternion::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(0.6, -0.3, 0.74)),
        70f64.to_radians(),
    );
    let t_sub = Isometry3::from_parts(Translation3::new(0.05, 0.02, -0.03), r_sub);
    let sub: Vec<Point3<f64>> =
        hammer_points(5000, 2).iter().map(|p| t_sub * Point3::from(p.coords.component_mul(&scale))).collect();
    let r = ThreeStepAlignment::default()
        .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
        .unwrap();
    let err = |q: &UnitQuaternion<f64>| (q * r_sub).angle().to_degrees();
    eprintln!(
        "peers' pair: chosen {:?}, rotation error {:.3}° (step 1 {:.3}°, step 2 {:?}°)",
        r.chosen,
        err(&r.t_src_sub.rotation),
        err(&r.global.t_src_sub.rotation),
        r.local.as_ref().map(|l| err(&l.t_src_sub.rotation))
    );
    assert!(err(&r.t_src_sub.rotation) < 2.0);
    // Step 1 finds the per-axis scale, the inverse of the substitute's (in the source box's axis order).
    let mut got: Vec<f64> = r.global.mapping.scale.iter().copied().collect();
    let mut want: Vec<f64> = scale.iter().map(|s| 1.0 / s).collect();
    got.sort_by(f64::total_cmp);
    want.sort_by(f64::total_cmp);
    assert!(got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 0.02), "{got:?} vs {want:?}");
    // The area is the substitute's striking face (x = 0.13 in its own scaled frame, and a rim of 3 mm × 1.3).
    assert!(r.contact.iter().all(|&i| (t_sub.inverse() * sub[i]).x > 0.125));
    assert!(r.contact.len() as f64 > 0.7 * contact.len() as f64);
}

#[test]
fn a_scaled_copy_maps_face_onto_face() {
    let src = hammer_points(3000, 2);
    let contact = striking_face(&src);
    let s = 1.5;
    let t_sub_src =
        Isometry3::from_parts(Translation3::new(0.3, 0.0, -0.1), UnitQuaternion::from_euler_angles(0.2, 1.3, -0.6));
    let sub: Vec<Point3<f64>> =
        hammer_points(3000, 20).iter().map(|p| t_sub_src * Point3::from(p.coords * s)).collect();
    let r = ThreeStepAlignment::default()
        .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
        .unwrap();
    let (er, _) = pose_error(
        &Isometry3::from_parts(Translation3::identity(), r.t_src_sub.rotation),
        &Isometry3::from_parts(Translation3::identity(), t_sub_src.rotation.inverse()),
    );
    assert!(er.to_degrees() < 2.0, "{} deg", er.to_degrees());
    // The substitute's area is its (larger) striking face, x = 0.15 in its own frame, and the rigid mapping puts
    // its centre on the source face's centre.
    assert!(r.contact.iter().all(|&i| (t_sub_src.inverse() * sub[i]).x > 0.145)); // the face and a 3 mm rim (4.5 mm scaled)
    let c_src = centroid(&src, &contact);
    let c_sub = r.t_src_sub * centroid(&sub, &r.contact);
    assert!((c_src - c_sub).norm() < 1e-9);
    // The per-axis scale of step 1 is the copy's scale.
    assert!((r.global.mapping.scale - Vector3::repeat(1.0 / s)).amax() < 0.02, "{}", r.global.mapping.scale);
}

#[test]
fn two_boxes_map_end_face_onto_end_face() {
    let src_mesh = shapes::box_mesh(&Vector3::new(0.2, 0.05, 0.03)).unwrap();
    let sub_mesh = shapes::box_mesh(&Vector3::new(0.03, 0.3, 0.04)).unwrap(); // long along y
    let src = sampling::sample_poisson_disk(&src_mesh, 3000, 3).unwrap().points().to_vec();
    let sub = sampling::sample_poisson_disk(&sub_mesh, 3000, 4).unwrap().points().to_vec();
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].x > 0.0999).collect();
    let r = ThreeStepAlignment::default()
        .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
        .unwrap();
    // The long axis (y) of the substitute goes onto the source's (x), and the area is one end face of it.
    assert!((r.t_src_sub.rotation * Vector3::y()).x.abs() > (2f64).to_radians().cos());
    let ends: Vec<f64> = r.contact.iter().map(|&i| sub[i].y).collect();
    assert!(ends.iter().all(|y| y.abs() > 0.145) && (ends.iter().all(|y| *y > 0.0) || ends.iter().all(|y| *y < 0.0)));
    // Mapped, that face is the source's +x face.
    let c = r.t_src_sub * centroid(&sub, &r.contact);
    assert!((c - centroid(&src, &contact)).norm() < 1e-9);
    assert!((r.t_src_sub.rotation * Vector3::new(0.0, ends[0].signum(), 0.0)).x > 0.999);
}

#[test]
fn segments_pick_the_action_part() {
    // Segment 0 = handle (z < 0.08), segment 1 = head: the contact on the striking face lies in the head, so the
    // head is the action part of both tools; without segments the whole tool is.
    let src = hammer_points(2000, 5);
    let seg: Vec<usize> = src.iter().map(|p| usize::from(p.z > 0.08)).collect();
    let contact = striking_face(&src);
    let t_sub_src = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(0.0, 0.0, 2.0));
    let sub: Vec<Point3<f64>> = hammer_points(2000, 6).iter().map(|p| t_sub_src * p).collect();
    let sub_seg: Vec<usize> = hammer_points(2000, 6).iter().map(|p| usize::from(p.z > 0.08)).collect();
    let params = ThreeStepAlignment::default();
    let r = params
        .align(
            &AlignmentObject::with_segments(&src, &seg),
            &contact,
            &AlignmentObject::with_segments(&sub, &sub_seg),
            ObjectRole::Tool,
        )
        .unwrap();
    assert_eq!(r.source_action_part, (0..src.len()).filter(|&i| seg[i] == 1).collect::<Vec<_>>());
    assert_eq!(r.substitute_action_part, (0..sub.len()).filter(|&i| sub_seg[i] == 1).collect::<Vec<_>>());
    let (er, _) = pose_error(&r.t_src_sub, &t_sub_src.inverse());
    assert!(er.to_degrees() < 2.0);
    // A manipulandum's action part is its contact area.
    let m = params
        .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Manipulandum)
        .unwrap();
    assert_eq!(m.source_action_part, contact);
    assert_eq!(m.substitute_action_part, m.global.contact);
    let _ = AlignmentStep::Global;
}

#[test]
fn bad_inputs_are_typed_errors() {
    let src = hammer_points(500, 7);
    let p = ThreeStepAlignment::default();
    let obj = AlignmentObject::new(&src);
    assert!(p.align(&obj, &[0, 1, 2], &obj, ObjectRole::Tool).is_err()); // 3 contact points: too few
    assert!(p.align(&obj, &[10_000; 8], &obj, ObjectRole::Tool).is_err());
    let mut nan = src.clone();
    nan[3].x = f64::NAN;
    let contact = striking_face(&src);
    assert!(p.align(&obj, &contact, &AlignmentObject::new(&nan), ObjectRole::Tool).is_err());
    let short = vec![0usize; 3];
    assert!(p.align(&obj, &contact, &AlignmentObject::with_segments(&src, &short), ObjectRole::Tool).is_err());
}

/// A knocking skill from the crate's example: the tool comes down 10 cm above the block and strikes 5 cm.

#[test]
fn substitute_trajectories_map_every_pose() {
    let skill = knocking_skill();
    let before = skill.clone();
    let t_srctool_subtool =
        Pose::from_parts(Translation3::new(0.01, 0.0, -0.03), UnitQuaternion::from_euler_angles(0.0, 0.0, PI / 2.0));
    let t_srcman_subman = Pose::translation(0.0, 0.0, 0.02); // the substitute block's frame is 2 cm higher
    let sub = Substitution { t_srctool_subtool, t_srcman_subman, functional_scale: 1.0, ..Substitution::identity() };
    let t_world_subman = Pose::translation(0.6, 0.2, 0.02);
    let cands = skill.substitute(&sub, &TaskConfig::at(t_world_subman), &ApplyParams::default()).unwrap();
    // By hand: the equivalent source block is at (0.6, 0.2, 0.0); the source tool hovers 10 cm above it, z down.
    let src = skill.apply(&TaskConfig::at(Pose::translation(0.6, 0.2, 0.0)), &ApplyParams::default()).unwrap();
    assert_eq!(cands.len(), src.len());
    for (c, s) in cands.iter().zip(&src) {
        assert_eq!(c.trajectory.len(), s.trajectory.len());
        for (a, b) in c.trajectory.waypoints().iter().zip(s.trajectory.waypoints()) {
            let (er, et) = pose_error(&a.t_world_tool, &(b.t_world_tool * t_srctool_subtool));
            assert!(er < 1e-12 && et < 1e-12);
            assert_eq!(a.component, b.component);
        }
    }
    // The functional start of the substitute tool, computed by hand: source tool at (0.6, 0.2, 0.1) rotated π about
    // x, then the offset (0.01, 0, −0.03) in its frame = (0.01, 0, +0.03) in the world, turned a quarter about z.
    let f0 = cands[0].trajectory.component(Component::Functional)[0].t_world_tool;
    assert!((f0.translation.vector - Vector3::new(0.61, 0.2, 0.13)).norm() < 1e-9, "{}", f0.translation.vector);
    let expected_rot =
        UnitQuaternion::from_euler_angles(PI, 0.0, 0.0) * UnitQuaternion::from_euler_angles(0.0, 0.0, PI / 2.0);
    assert!(f0.rotation.angle_to(&expected_rot) < 1e-9);
    // t_tool_man now relates the two substitutes: subtool → subman.
    let t_world_subtool0 = f0;
    assert!(pose_error(&(t_world_subtool0 * cands[0].t_tool_man), &t_world_subman).1 < 1e-9);

    // Non-Pose-Based: a manipulandum twice as long doubles the 5 cm strike, and the stored skill is untouched.
    let twice = Substitution { functional_scale: 2.0, ..sub.clone() };
    for _ in 0..2 {
        let c = skill.substitute(&twice, &TaskConfig::at(t_world_subman), &ApplyParams::default()).unwrap();
        let f = c[0].trajectory.component(Component::Functional);
        assert_eq!(f.len(), 101);
        let d = (f[100].t_world_tool.translation.vector - f[0].t_world_tool.translation.vector).norm();
        assert!((d - 0.10).abs() < 1e-9, "{d}");
    }
    assert_eq!(skill, before);
    // A bad scale is a typed error.
    let bad = Substitution { functional_scale: f64::NAN, ..sub };
    assert!(skill.substitute(&bad, &TaskConfig::at(t_world_subman), &ApplyParams::default()).is_err());
}

#[test]
fn plan_and_baseline_on_hammers() {
    // A skill with geometry: the hammer tool's striking face on a box manipulandum.
    let mut skill = knocking_skill();
    let tool = hammer_points(2000, 8);
    let man = sampling::sample_poisson_disk(&shapes::box_mesh(&Vector3::new(0.1, 0.1, 0.05)).unwrap(), 2000, 9)
        .unwrap()
        .points()
        .to_vec();
    let tool_contact = striking_face(&tool);
    let man_contact: Vec<usize> =
        (0..man.len()).filter(|&i| man[i].z > 0.0249 && man[i].x.abs() < 0.02 && man[i].y.abs() < 0.02).collect();
    skill.geometry = Some(ObjectGeometry { tool_points: tool.clone(), manipulandum_points: man.clone() });
    skill.contact_areas = Some(ContactAreas { tool: tool_contact, manipulandum: man_contact, contact_distance: 1e-3 });
    // The substitutes: the hammer 1.2 times larger and turned, a box 1.5 times larger.
    let t = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0));
    let sub_tool: Vec<Point3<f64>> = hammer_points(2000, 11).iter().map(|p| t * Point3::from(p.coords * 1.2)).collect();
    let sub_man: Vec<Point3<f64>> = man.iter().map(|p| Point3::from(p.coords * 1.5)).collect();
    let objects = SubstituteObjects {
        tool: AlignmentObject::new(&sub_tool),
        manipulandum: AlignmentObject::new(&sub_man),
        source_tool_segments: None,
        source_tool_anchor: None,
    };
    let plan = plan_substitution(&skill, &objects, &ThreeStepAlignment::default()).unwrap();
    let (er, _) = pose_error(
        &Isometry3::from_parts(Translation3::identity(), plan.substitution.t_srctool_subtool.rotation),
        &Isometry3::from_parts(Translation3::identity(), t.rotation.inverse()),
    );
    assert!(er.to_degrees() < 2.0, "{}", er.to_degrees());
    assert!((plan.substitution.functional_scale - 1.5).abs() < 0.01);
    let cands = skill
        .substitute(&plan.substitution, &TaskConfig::at(Pose::translation(0.5, 0.0, 0.0)), &ApplyParams::default())
        .unwrap();
    assert!(!cands.is_empty());
    // The baseline: seeded, so the same seed gives the same mapping; two seeds differ.
    let a = random_substitution(&skill, &sub_tool, &sub_man, 1).unwrap();
    let b = random_substitution(&skill, &sub_tool, &sub_man, 1).unwrap();
    let c = random_substitution(&skill, &sub_tool, &sub_man, 2).unwrap();
    assert_eq!(a, b);
    assert!(a.t_srctool_subtool != c.t_srctool_subtool);
}

#[test]
fn the_gavel_maps_onto_the_mallet_and_the_toy_hammer() {
    // The project's objects: the gavel's strike face (its .ron feature) onto a larger mallet of the same shape and a
    // smaller hammer with a box head, each turned. The gavel's head is symmetric end for end, so either end of the
    // substitute's head is right; the substitute's area must sit on a head end, facing the source's strike face.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/objects/");
    let load = |name: &str, seed: u64| {
        let m = tristar_percept::io::read_mesh(format!("{dir}{name}.obj")).unwrap();
        sampling::sample_poisson_disk(&m, 3000, seed).unwrap().points().to_vec()
    };
    let src = load("gavel", 1);
    let face = Point3::new(0.0550208, 0.0, 0.098879);
    let contact: Vec<usize> = (0..src.len()).filter(|&i| (src[i] - face).norm() < 0.008).collect();
    let t = Isometry3::from_parts(Translation3::new(0.2, 0.1, 0.0), UnitQuaternion::from_euler_angles(0.4, -1.1, 2.2));
    for (name, strike) in
        [("mallet", Point3::new(0.0599947, 0.0, 0.1282296)), ("toy_hammer", Point3::new(0.0349912, 0.0, 0.0668981))]
    {
        let sub: Vec<Point3<f64>> = load(name, 2).iter().map(|p| t * p).collect();
        let r = ThreeStepAlignment::default()
            .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
            .unwrap();
        let c = t.inverse() * centroid(&sub, &r.contact);
        let n = (r.t_src_sub * t).rotation * Vector3::x() * c.x.signum();
        eprintln!(
            "{name}: {:?} chosen, {} points, centre {:.1?} mm, face normal · source x = {:.4}",
            r.chosen,
            r.contact.len(),
            (c.coords * 1e3).as_slice(),
            n.x
        );
        assert!(
            (c.x.abs() - strike.x).abs() < 0.006 && (c.z - strike.z).abs() < 0.01 && c.y.abs() < 0.01,
            "{name}: {c}"
        );
        assert!(n.x > (5f64).to_radians().cos(), "{name}: {}", n.x);
    }
}

#[test]
fn a_manipulandum_stays_upright_and_a_tool_keeps_its_handle_in_hand() {
    // A flat box whose top is the contact area, and a tall box as its substitute: with per-axis scaling every box
    // orientation fits a box equally well, so only the upright prior keeps the contact on the substitute's top.
    let flat = sampling::sample_poisson_disk(&shapes::box_mesh(&Vector3::new(0.1, 0.08, 0.04)).unwrap(), 2000, 3)
        .unwrap()
        .points()
        .to_vec();
    let tall = sampling::sample_poisson_disk(&shapes::box_mesh(&Vector3::new(0.05, 0.06, 0.12)).unwrap(), 2000, 4)
        .unwrap()
        .points()
        .to_vec();
    let top: Vec<usize> = (0..flat.len()).filter(|&i| flat[i].z > 0.0199).collect();
    let upright = ThreeStepAlignment { manipulandum_up: Some(Vector3::z()), ..ThreeStepAlignment::default() };
    let r = upright
        .align(&AlignmentObject::new(&flat), &top, &AlignmentObject::new(&tall), ObjectRole::Manipulandum)
        .unwrap();
    let c = centroid(&tall, &r.contact);
    assert!(c.z > 0.055 && c.x.abs() < 0.01 && c.y.abs() < 0.01, "contact centroid {c}");
    assert!((r.t_src_sub.rotation * Vector3::z()).z > 0.7);

    // The hammer and a copy: the anchor (the handle's end, where the gripper holds it) rules out the orientations
    // that would put the substitute's handle where the source's head is.
    let src = hammer_points(2000, 8);
    let face = striking_face(&src);
    let handle = Point3::new(0.0, 0.0, src.iter().map(|p| p.z).fold(f64::INFINITY, f64::min) + 0.02);
    let flipped = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(PI, 0.0, 0.0));
    let sub: Vec<Point3<f64>> = hammer_points(2000, 9).iter().map(|p| flipped * p).collect();
    let r = ThreeStepAlignment::default()
        .align(
            &AlignmentObject::new(&src).with_anchor(handle),
            &face,
            &AlignmentObject::new(&sub).with_anchor(flipped * handle),
            ObjectRole::Tool,
        )
        .unwrap();
    let mapped_handle = r.t_src_sub * (flipped * handle);
    assert!((mapped_handle - handle).norm() < 0.05, "the substitute's handle lands at {mapped_handle}");
}
