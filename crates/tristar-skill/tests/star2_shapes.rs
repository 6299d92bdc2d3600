//! Star 2 on the shipped objects' shapes: the three-step alignment maps knives, sticks, containers, cups, ladles and
//! spoons onto their sources by shape and contact area.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_percept::registration::pose_error;
use tristar_percept::{sampling, shapes};
use tristar_skill::alignment::{AlignmentObject, NearTieRefinement, ObjectRole, ThreeStepAlignment};
use tristar_skill::{
    ApplyParams, Component, ContactAreas, LearnParams, ObjectGeometry, Skill, Substitution, TaskConfig,
};

mod common;

use common::star2::{centroid, hammer_points, knocking_skill, striking_face};

fn project_points(name: &str, n: usize, seed: u64) -> Vec<Point3<f64>> {
    let path = format!("{}/../../models/objects/{name}.obj", env!("CARGO_MANIFEST_DIR"));
    let mesh = tristar_percept::io::read_mesh(path).unwrap();
    sampling::sample_poisson_disk(&mesh, n, seed).unwrap().points().to_vec()
}

#[test]
fn knives_map_edge_onto_edge_by_shape() {
    // The project's knives have their handles in line with the spine and the blade hanging below them towards the
    // edge (models/objects, the catalogue's `knife_solid`), as real butcher's knives and cleavers do. With no prior
    // at all (no anchors), shape alone must then map the butcher knife's edge (x = -25 mm, the contact area) onto
    // each substitute's edge, not its spine: a blade of constant thickness is otherwise symmetric edge for spine.
    let src = project_points("butcher_knife", 3000, 1);
    let contact: Vec<usize> =
        (0..src.len()).filter(|&i| src[i].x < -0.0235 && (-0.023..=0.122).contains(&src[i].z)).collect();
    let t = Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.3), UnitQuaternion::from_euler_angles(0.3, 0.8, -1.9));
    // (name, the edge's x in its own frame, its z range)
    for (name, edge_x, z) in [("cleaver", -0.040009, (-0.018, 0.107)), ("plastic_knife", -0.0109922, (0.007, 0.072))] {
        let own = project_points(name, 3000, 2);
        let sub: Vec<Point3<f64>> = own.iter().map(|p| t * p).collect();
        let r = ThreeStepAlignment::default()
            .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
            .unwrap();
        let c = centroid(&own, &r.contact);
        // The blade's own -x (its edge's outward direction) turned onto the source's -x.
        let edge_normal = (r.t_src_sub * t).rotation * -Vector3::x();
        eprintln!(
            "{name}: {:?}, {} points, centre {:.1?} mm, edge normal {:.3?}",
            r.chosen,
            r.contact.len(),
            (c.coords * 1e3).as_slice(),
            edge_normal.as_slice()
        );
        assert!((c.x - edge_x).abs() < 0.003, "{name}: the area's centre {c} is not on the edge (x = {edge_x})");
        assert!(c.z > z.0 - 0.01 && c.z < z.1 + 0.01, "{name}: {c}");
        assert!(edge_normal.x < -0.99, "{name}: {edge_normal}");
    }
}

#[test]
fn a_thin_stick_is_held_along_the_stroke_not_across_it() {
    // The spatula (the blade's end is the contact area) and a chopstick, each grasped at its handle. Scaled per
    // axis, the chopstick also fits the spatula's box laid across it (its 12 mm thickness stretched to the 25 cm
    // length): the scaled mapping then lands its handle near the spatula's, but the rigid mapping the robot
    // executes lays it across the stroke. The anchor's direction from the contact area rules that out.
    let src = project_points("spatula", 3000, 1);
    let top = src.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].z > top - 0.003).collect();
    let own = project_points("chopstick", 3000, 2);
    let t = Isometry3::from_parts(Translation3::new(0.0, 0.1, 0.0), UnitQuaternion::from_euler_angles(1.2, 0.3, 0.5));
    let sub: Vec<Point3<f64>> = own.iter().map(|p| t * p).collect();
    let r = ThreeStepAlignment::default()
        .align(
            &AlignmentObject::new(&src).with_anchor(Point3::new(0.0, 0.0, -0.057)),
            &contact,
            &AlignmentObject::new(&sub).with_anchor(t * Point3::new(0.0, 0.0, -0.0255)),
            ObjectRole::Tool,
        )
        .unwrap();
    let axis = (r.t_src_sub * t).rotation * Vector3::z();
    let c = centroid(&own, &r.contact);
    eprintln!(
        "{:?}, {} points, centre {:.1?} mm, axis {:.3?}",
        r.chosen,
        r.contact.len(),
        (c.coords * 1e3).as_slice(),
        axis.as_slice()
    );
    assert!(axis.z > 0.99, "the chopstick's axis maps to {axis}");
    assert!(c.z > 0.09, "the contact area is not at the chopstick's tip: {c}");
}

#[test]
fn a_stir_in_a_smaller_container_keeps_its_axis() {
    // The generator's stirring skill: the working point (the tool frame's origin) circles 4 cm off the bowl's axis.
    // With a container half the size (functional scale 0.5), it must circle 2 cm off the *same* axis. Scaling the
    // screw's v alone (the authors' code) would turn it about a point 2 cm off the axis instead: its distance
    // from the axis would run from 0 to 4 cm.
    let skill = Skill::learn(&common::stirring(20, 5, 0.0), None, &LearnParams::default()).unwrap();
    let t_world_man = Pose::translation(0.5, 0.1, 0.0);
    let config = TaskConfig { circles: Some(1.0), ..TaskConfig::at(t_world_man) };
    let half = Substitution { functional_scale: 0.5, ..Substitution::identity() };
    let cands = skill.substitute(&half, &config, &ApplyParams::default()).unwrap();
    assert!(!cands.is_empty());
    for c in cands.iter().take(5) {
        let f = c.trajectory.component(Component::Functional);
        let radii: Vec<f64> = f
            .iter()
            .map(|w| (w.t_world_tool.translation.vector - t_world_man.translation.vector).xy().norm())
            .collect();
        let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
        assert!(lo > 0.019 && hi < 0.021, "radius from {lo} to {hi}");
        // It starts where the trajectory before it ends: the whole candidate moved, not the circle alone.
        let all = c.trajectory.waypoints();
        let i = all.iter().position(|w| w.component == Component::Functional).unwrap();
        assert!(i > 0);
        let gap = (all[i - 1].t_world_tool.translation.vector - all[i].t_world_tool.translation.vector).norm();
        assert!(gap < 0.003, "{gap}");
        // t_tool_man relates the shifted tool to the manipulandum.
        let (_, et) = pose_error(&(f[0].t_world_tool * c.t_tool_man), &t_world_man);
        assert!(et < 1e-9, "{et}");
    }
}

#[test]
fn a_body_of_revolution_leaves_the_roll_to_the_contact_areas() {
    // The plunger turns into itself about its stick, so its box's axes about the stick are arbitrary and shape
    // cannot say how a flat pusher should be rolled. Its contact area here is a strip of its face (as the
    // demonstrations touch a puck's rim with it: 24 mm wide, off the axis), laid along a direction at 37° in the
    // face plane that neither box axis knows. Each flat substitute must lay its widest contact direction along that
    // strip (the rake's bar, the turner's blade, the knife's blade height) and keep its end face on the face.
    // The scenario's sampling: uniform, 3,000 points, and the grasp points (handles) as anchors.
    let uniform = |name: &str, seed: u64| {
        let path = format!("{}/../../models/objects/{name}.obj", env!("CARGO_MANIFEST_DIR"));
        let mesh = tristar_percept::io::read_mesh(path).unwrap();
        sampling::sample_uniform(&mesh, 3000, seed).unwrap().points().to_vec()
    };
    let src = uniform("plunger", 11);
    let beta = 127f64.to_radians();
    let across = Vector3::new(beta.cos(), beta.sin(), 0.0);
    let along = Vector3::z().cross(&across);
    let contact: Vec<usize> =
        (0..src.len()).filter(|&i| src[i].z > 0.1595 && (0.0065..0.03).contains(&src[i].coords.dot(&across))).collect();
    assert!(contact.len() > 30, "{}", contact.len());
    let source = AlignmentObject::new(&src).with_anchor(Point3::new(0.0, 0.0, -0.052));
    let t = Isometry3::from_parts(Translation3::new(0.2, 0.1, -0.1), UnitQuaternion::from_euler_angles(-0.4, 0.9, 2.2));
    // (name, its handle, its widest direction across the stick)
    for (name, handle) in [
        ("rake", Point3::new(0.0, 0.0, -0.041)),
        ("turner", Point3::new(0.0, 0.0, -0.062)),
        ("butcher_knife_pusher", Point3::new(0.013, 0.0, -0.093)),
    ] {
        let own = uniform(name, 21);
        let sub: Vec<Point3<f64>> = own.iter().map(|p| t * p).collect();
        let r = ThreeStepAlignment::default()
            .align(&source, &contact, &AlignmentObject::new(&sub).with_anchor(t * handle), ObjectRole::Tool)
            .unwrap();
        let roll = r.free_roll.expect("the plunger is a body of revolution");
        let rot = (r.t_src_sub * t).rotation;
        let (w, n) = (rot * Vector3::x(), rot * Vector3::z());
        let lo = r.contact.iter().fold(Vector3::repeat(1.0), |l, &i| l.inf(&own[i].coords));
        let hi = r.contact.iter().fold(Vector3::repeat(-1.0), |l, &i| l.sup(&own[i].coords));
        eprintln!(
            "{name}: {:?}, roll {:.1}° about {:.3?} (symmetry {:.2}), widest {:.3?}, end normal {:.3?}, contact {} \
             points from {:.4?} to {:.4?}",
            r.chosen,
            roll.angle.to_degrees(),
            roll.axis.as_slice(),
            roll.symmetry_ratio,
            w.as_slice(),
            n.as_slice(),
            r.contact.len(),
            lo.as_slice(),
            hi.as_slice()
        );
        assert!(roll.axis.z.abs() > 0.999, "{name}: axis {}", roll.axis);
        assert!(w.dot(&along).abs() > 5f64.to_radians().cos(), "{name}: widest direction {w}, strip {along}");
        assert!(n.z > 5f64.to_radians().cos(), "{name}: end face normal {n}");
    }
    // A tool without such a symmetry keeps the box orientation: no free roll.
    let gavel = project_points("gavel", 3000, 3);
    let face: Vec<usize> =
        (0..gavel.len()).filter(|&i| gavel[i].x > gavel.iter().map(|p| p.x).fold(f64::MIN, f64::max) - 5e-4).collect();
    let r = ThreeStepAlignment::default()
        .align(
            &AlignmentObject::new(&gavel),
            &face,
            &AlignmentObject::new(&project_points("gavel", 3000, 4)),
            ObjectRole::Tool,
        )
        .unwrap();
    assert!(r.free_roll.is_none(), "{:?}", r.free_roll);
}

#[test]
fn a_substitute_push_starts_where_the_substitutes_meshes_meet() {
    // The pushing skill of the generator (a 1 cm plunger head on a 3 cm puck), applied with a substitute tool (a
    // 2 × 2 cm flat head on the same contact, as a mesh) and a substitute manipulandum (an 8 cm box, its back face
    // 4 cm behind its centre). On the meshes, the push must start with the head's face exactly on the box's back
    // face, whatever the samples' spacing.
    let demos = common::pushing(20, 3, 1.0);
    let skill =
        Skill::learn(&demos, Some(&common::pushing_geometry(common::PUCK_RADIUS)), &LearnParams::default()).unwrap();
    let c = common::push_contact();
    // The head in the goal-based frame: x from −R − 4 mm to −R (its face), y ±1 cm, z from −2 cm to 0.
    let head = shapes::box_mesh(&Vector3::new(0.004, 0.02, 0.02)).unwrap();
    let t_tool_head = c.inverse() * Translation3::new(-common::PUCK_RADIUS - 0.002, 0.0, -0.01);
    let tool_mesh = head.transformed(&t_tool_head).unwrap();
    let man_mesh = shapes::box_mesh(&Vector3::new(0.08, 0.08, 0.03)).unwrap();
    let tool_points = sampling::sample_uniform(&tool_mesh, 600, 1).unwrap().points().to_vec();
    let man_points = sampling::sample_uniform(&man_mesh, 1500, 2).unwrap().points().to_vec();
    let face: Vec<usize> =
        (0..tool_points.len()).filter(|&i| (t_tool_head.inverse() * tool_points[i]).x > 0.0019).collect();
    let back: Vec<usize> = (0..man_points.len()).filter(|&i| man_points[i].x < -0.0399).collect();
    let substitution = Substitution {
        geometry: Some(ObjectGeometry { tool_points, manipulandum_points: man_points }),
        contact_areas: Some(ContactAreas { tool: face, manipulandum: back, contact_distance: 0.003 }),
        ..Substitution::identity()
    };
    let start = Pose::translation(0.5, 0.1, 0.015);
    let config = TaskConfig::new(start, Translation3::new(0.15, 0.0, 0.0) * start);
    let params = ApplyParams::default();
    let meshes = tristar_skill::ContactMeshes { tool: &tool_mesh, manipulandum: &man_mesh };
    let on_meshes = skill.substitute_with_meshes(&substitution, &config, &params, Some(meshes)).unwrap();
    let on_samples = skill.substitute(&substitution, &config, &params).unwrap();
    // The head's face in the box's frame at the functional start: its largest x, against the box's back at −4 cm.
    let face_x = |cand: &tristar_skill::Candidate| {
        let f = cand.trajectory.component(Component::Functional);
        let t_man_tool = start.inverse() * f[0].t_world_tool;
        tool_mesh.vertices().iter().map(|v| (t_man_tool * v).x).fold(f64::MIN, f64::max)
    };
    let (m, s) = (face_x(&on_meshes[0]), face_x(&on_samples[0]));
    eprintln!("head face at x = {:.3} mm on the meshes, {:.3} mm on the samples", m * 1e3, s * 1e3);
    assert!((m + 0.04).abs() < 1e-4, "the head's face at {m}, the box's back at -0.04");
}

/// A scooper as sampled points: a handle along z (radius 8 mm, 15 cm) and a hemispherical cup of radius `r` above
/// it, opening towards +x. Returns the points and the indices of the cup.
fn scoop_points(r: f64, n: usize) -> (Vec<Point3<f64>>, Vec<usize>) {
    let mut points = Vec::new();
    let mut cup = Vec::new();
    let centre = Vector3::new(0.0, 0.0, 0.15 + 0.85 * r);
    let golden = PI * (3.0 - 5f64.sqrt());
    // The cup: an even (Fibonacci) sampling of the hemisphere x ≤ 0 about its centre.
    for k in 0..n {
        let x = -(k as f64 + 0.5) / n as f64;
        let rho = (1.0 - x * x).sqrt();
        let a = golden * k as f64;
        cup.push(points.len());
        points.push(Point3::from(centre + r * Vector3::new(x, rho * a.cos(), rho * a.sin())));
    }
    for k in 0..n / 2 {
        let z = 0.15 * (k as f64 + 0.5) / (n / 2) as f64;
        let a = golden * k as f64;
        points.push(Point3::new(0.008 * a.cos(), 0.008 * a.sin(), z));
    }
    (points, cup)
}

/// A scoop slides its cup along the table under the object (the cup's back, −x, down): a substitute with a bigger
/// cup placed by the contact areas' centroids reaches lower than the source (by up to half the difference of the
/// radii, 8 mm for 4 and 5.6 cm), into the table. Placed by [`Placement::ContactLowest`] its cup's back lies where the
/// source's did, and the centroids still coincide across gravity.
#[test]
fn a_bigger_cup_keeps_the_source_cups_lowest_point() {
    use tristar_skill::alignment::{Placement, lowest_along};
    let (src, src_cup) = scoop_points(0.04, 1500);
    let (sub, _) = scoop_points(0.056, 1500);
    let params = ThreeStepAlignment::default();
    let (s, o) = (AlignmentObject::new(&src), AlignmentObject::new(&sub));
    let down = -Vector3::x();
    let low_src = lowest_along(src_cup.iter().map(|&i| &src[i]), &down).unwrap();
    let reach = |r: &tristar_skill::AlignmentResult| {
        let mapped: Vec<Point3<f64>> = r.contact.iter().map(|&i| r.t_src_sub * sub[i]).collect();
        lowest_along(mapped.iter(), &down).unwrap() - low_src
    };
    let by_centroid = params.align(&s, &src_cup, &o, ObjectRole::Tool).unwrap();
    let kept = params.align_placed(&s, &src_cup, &o, ObjectRole::Tool, &Placement::ContactLowest { down }).unwrap();
    eprintln!(
        "below the source cup: {:.2} mm by centroids, {:.2} mm kept",
        reach(&by_centroid) * 1e3,
        reach(&kept) * 1e3
    );
    assert!(by_centroid.t_src_sub.rotation.angle() < 5f64.to_radians(), "{:?}", by_centroid.t_src_sub);
    assert!(reach(&by_centroid) > 4e-3, "the centroids put the bigger cup lower");
    assert!(reach(&kept).abs() < 5e-4, "{}", reach(&kept));
    // Across gravity the centroids still coincide; the rotation is the same.
    let c = |r: &tristar_skill::AlignmentResult| {
        let m: Vec<Point3<f64>> = r.contact.iter().map(|&i| r.t_src_sub * sub[i]).collect();
        centroid(&m, &(0..m.len()).collect::<Vec<_>>())
    };
    let d = c(&kept) - centroid(&src, &src_cup);
    assert!((d - down * d.dot(&down)).norm() < 1e-9, "{d}");
    assert!(kept.t_src_sub.rotation.angle_to(&by_centroid.t_src_sub.rotation) < 1e-12);
}

/// A manipulandum of a skill that reaches the table: the source it stands for rests on the same table, upright. A
/// lower block whose top (the contact area) is put on the source's top floats the source 1 cm under the table; a
/// mapping tilted by the box's ambiguity lays it on its side. [`Placement::SupportLowest`] keeps the bottoms
/// together and only the turn about the vertical.
#[test]
fn a_lower_manipulandum_stands_on_the_same_table() {
    use tristar_skill::alignment::{Placement, lowest_along};
    let block = |h: f64, n: usize, seed: u64| {
        let m = shapes::box_mesh(&Vector3::new(0.06, 0.05, 2.0 * h)).unwrap();
        let m = m.transformed(&Pose::translation(0.0, 0.0, h)).unwrap(); // standing on z = 0, 2h tall
        sampling::sample_uniform(&m, n, seed).unwrap().points().to_vec()
    };
    let src = block(0.02, 2000, 1);
    let sub = block(0.015, 2000, 2);
    let top: Vec<usize> = (0..src.len()).filter(|&i| src[i].z > 0.0399).collect();
    let params = ThreeStepAlignment { manipulandum_up: Some(Vector3::z()), ..ThreeStepAlignment::default() };
    let (s, o) = (AlignmentObject::new(&src), AlignmentObject::new(&sub));
    let down = -Vector3::z();
    let bottom = |r: &tristar_skill::AlignmentResult| {
        let m: Vec<Point3<f64>> = sub.iter().map(|p| r.t_src_sub * p).collect();
        lowest_along(m.iter(), &down).unwrap() - lowest_along(src.iter(), &down).unwrap()
    };
    let by_centroid = params.align(&s, &top, &o, ObjectRole::Manipulandum).unwrap();
    let kept = params.align_placed(&s, &top, &o, ObjectRole::Manipulandum, &Placement::SupportLowest { down }).unwrap();
    // by the tops: the substitute's bottom 1 cm above the source's (the source it stands for 1 cm under the table)
    assert!(bottom(&by_centroid) < -8e-3, "{}", bottom(&by_centroid));
    assert!(bottom(&kept).abs() < 5e-4, "{}", bottom(&kept));
    let up = kept.t_src_sub.rotation * Vector3::z();
    assert!(up.z > 1.0 - 1e-12, "upright: {up}");
}

#[test]
fn twist_about_keeps_the_turn_about_the_axis() {
    use tristar_geom::so3::twist_about;
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.9);
    let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.6);
    for q in [turn * tilt, tilt * turn] {
        let t = twist_about(&q, &Vector3::z());
        assert!((t * Vector3::z() - Vector3::z()).norm() < 1e-12);
        // the swing (t⁻¹ q) has no turn about z
        let swing = t.inverse() * q;
        assert!(swing.imag().z.abs() < 1e-12, "{swing:?}");
    }
    assert!(twist_about(&turn, &Vector3::z()).angle_to(&turn) < 1e-12);
}

/// A skill whose motion reaches the support (a cut pressed down to the table): the Non-Pose-Based rescale scales
/// the functional translation across gravity only, so a manipulandum twice as wide keeps the 5 cm stroke down (the
/// paper's full rescale doubles it: 5 cm further into the table).
#[test]
fn the_rescale_keeps_the_motion_towards_the_support() {
    let skill = knocking_skill();
    let at = TaskConfig::at(Pose::translation(0.6, 0.2, 0.0));
    // The hover is turned a half turn about x: gravity (world −z) is +z in the tool's frame.
    let sub = Substitution { functional_scale: 2.0, support: Some(Vector3::z()), ..Substitution::identity() };
    let c = skill.substitute(&sub, &at, &ApplyParams::default()).unwrap();
    let f = c[0].trajectory.component(Component::Functional);
    let d = f[f.len() - 1].t_world_tool.translation.vector - f[0].t_world_tool.translation.vector;
    assert!((d - Vector3::new(0.0, 0.0, -0.05)).norm() < 1e-9, "{d}");
    // Gravity across the stroke (a support beside it): the stroke is scaled in full, as the paper's.
    let across = Substitution { support: Some(Vector3::x()), ..sub.clone() };
    let c = skill.substitute(&across, &at, &ApplyParams::default()).unwrap();
    let f = c[0].trajectory.component(Component::Functional);
    let d = f[f.len() - 1].t_world_tool.translation.vector - f[0].t_world_tool.translation.vector;
    assert!((d.norm() - 0.10).abs() < 1e-9, "{d}");
    let bad = Substitution { support: Some(Vector3::zeros()), ..sub };
    assert!(skill.substitute(&bad, &at, &ApplyParams::default()).is_err());
}

/// A project mesh (models/objects) sampled uniformly, as the scenarios sample the tools (3,000 points, seeded).
fn project_uniform(name: &str, seed: u64) -> Vec<Point3<f64>> {
    let path = format!("{}/../../models/objects/{name}.obj", env!("CARGO_MANIFEST_DIR"));
    let mesh = tristar_percept::io::read_mesh(path).unwrap();
    sampling::sample_uniform(&mesh, 3000, seed).unwrap().points().to_vec()
}

#[test]
fn a_ladle_goes_in_opening_first_like_the_scooper() {
    // The scooper and the ladle (models/objects) are both a handle with a cup at its end, opening towards +x. Their
    // minimum-volume boxes are tilted against each other by 10-20°, and unrefined, the box orientation that turns
    // the ladle back to front (opening -x) scores 9.5 mm against 13.8 mm for the right one. Step 1's near-tie
    // refinement (ThreeStepAlignment::near_tie) must turn the ladle's opening onto the scooper's.
    let src = project_uniform("scooper", 11);
    // The scooper's cup, as the demonstrations touched it (the scenarios' learned area spans z = 36-111 mm).
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].z > 0.0358).collect();
    let own = project_uniform("ladle", 21);
    let t = Isometry3::from_parts(Translation3::new(0.2, 0.1, -0.3), UnitQuaternion::from_euler_angles(-0.4, 1.1, 2.3));
    let sub: Vec<Point3<f64>> = own.iter().map(|p| t * p).collect();
    let source = AlignmentObject::new(&src).with_anchor(Point3::new(0.0155, 0.0, -0.052));
    let substitute = AlignmentObject::new(&sub).with_anchor(t * Point3::new(0.01146, 0.0, -0.04776));
    let opening = |params: &ThreeStepAlignment| {
        let r = params.align(&source, &contact, &substitute, ObjectRole::Tool).unwrap();
        ((r.t_src_sub * t).rotation * Vector3::x(), r)
    };
    let (unrefined, _) = opening(&ThreeStepAlignment { near_tie: None, ..ThreeStepAlignment::default() });
    let (refined, r) = opening(&ThreeStepAlignment::default());
    eprintln!(
        "the ladle's opening in the scooper's frame: unrefined {:.2?}, refined {:.2?}; near ties {:?}",
        unrefined.as_slice(),
        refined.as_slice(),
        r.near_ties.iter().map(|n| (n.orientation, n.score * 1e3, n.refined_score * 1e3, n.chosen)).collect::<Vec<_>>()
    );
    // What the refinement fixes: without it the ladle goes in back to front.
    assert!(unrefined.x < -0.8, "unrefined: {unrefined}");
    assert!(refined.x > 30f64.to_radians().cos(), "refined: {refined}");
    assert!(r.near_ties.iter().any(|n| n.chosen), "{:?}", r.near_ties);
}

#[test]
fn a_clear_box_fit_is_not_refined_away() {
    // A hammer and a copy scaled per axis and turned (the peers' kind of pair) have one orientation far ahead of the
    // others: the near-tie rule must leave step 1's mapping as it was without it.
    let src = hammer_points(3000, 3);
    let contact = striking_face(&src);
    let t =
        Isometry3::from_parts(Translation3::new(0.05, -0.02, 0.1), UnitQuaternion::from_euler_angles(0.2, -0.5, 1.2));
    let sub: Vec<Point3<f64>> =
        hammer_points(3000, 4).iter().map(|p| t * Point3::new(1.3 * p.x, 0.8 * p.y, 1.1 * p.z)).collect();
    let run = |params: &ThreeStepAlignment| {
        params.align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool).unwrap()
    };
    let plain = run(&ThreeStepAlignment { near_tie: None, ..ThreeStepAlignment::default() });
    let r = run(&ThreeStepAlignment::default());
    assert!(r.near_ties.iter().all(|n| !n.chosen), "{:?}", r.near_ties);
    assert_eq!(r.global.mapping, plain.global.mapping);
    assert_eq!(r.t_src_sub, plain.t_src_sub);
}

#[test]
fn a_wooden_spoon_knocks_with_the_back_of_its_bowl() {
    // The gavel strikes with the end of its head (+x); the wooden spoon (models/objects) is a flat handle with a
    // shallow bowl whose back faces -y. Step 1 stretches the spoon's 15 mm thickness 7.5 times along the gavel's
    // head, where the concave side, its rim a ring round the face's edge, fits better than the back; as the robot
    // holds it (rigidly), the back is where the gavel's face was. The other face's test (NearTieRefinement's
    // executed fit) must turn the back onto the strike.
    let src = project_uniform("gavel", 11);
    // The head's end, as the demonstrations touched it (the scenarios' learned area: x from 36.7 mm).
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].x > 0.0367).collect();
    let own = project_uniform("wooden_spoon", 21);
    let t = Isometry3::from_parts(Translation3::new(-0.1, 0.3, 0.2), UnitQuaternion::from_euler_angles(0.7, -0.3, 1.9));
    let sub: Vec<Point3<f64>> = own.iter().map(|p| t * p).collect();
    let source = AlignmentObject::new(&src).with_anchor(Point3::new(2.08e-5, 2.67e-5, -0.040921));
    let substitute = AlignmentObject::new(&sub).with_anchor(t * Point3::new(-5.69e-5, 0.0014926, -0.0694785));
    let back = |margin: f64| {
        let nt = NearTieRefinement { executed_margin: margin, ..NearTieRefinement::default() };
        let params = ThreeStepAlignment { near_tie: Some(nt), ..ThreeStepAlignment::default() };
        let r = params.align(&source, &contact, &substitute, ObjectRole::Tool).unwrap();
        ((r.t_src_sub * t).rotation * -Vector3::y(), r)
    };
    // A margin of 0: no other face is ever better (the rule without this test).
    let (shape_only, _) = back(0.0);
    let (with_face, r) = back(NearTieRefinement::default().executed_margin);
    eprintln!(
        "the spoon's back in the gavel's frame: by shape {:.2?}, with the face test {:.2?}; near ties {:?}",
        shape_only.as_slice(),
        with_face.as_slice(),
        r.near_ties
            .iter()
            .map(|n| (n.orientation, n.box_executed_fit, n.executed_fit, n.box_chosen))
            .collect::<Vec<_>>()
    );
    assert!(shape_only.x < -0.8, "by shape: {shape_only}");
    assert!(with_face.x > 30f64.to_radians().cos(), "with the face test: {with_face}");
    assert!(r.near_ties.iter().any(|n| n.box_chosen || n.chosen), "{:?}", r.near_ties);
}
