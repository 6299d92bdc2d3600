//! The shipped models: FK at hand-computed configurations (robots.md) and at configurations cross-checked with
//! pinocchio 4.1.0 loading the same files (an independent URDF parser and FK).

use std::path::PathBuf;

use nalgebra::{UnitQuaternion, Vector3};
use tristar_robot::{Chain, ModelError};

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/robots").join(name)
}

fn close(got: &Vector3<f64>, want: [f64; 3], tol: f64) {
    let d = (got - Vector3::from(want)).amax();
    assert!(d < tol, "got {got:?}, want {want:?} (diff {d:e})");
}

fn close_q(got: &UnitQuaternion<f64>, xyzw: [f64; 4], tol: f64) {
    let want = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]));
    let a = got.angle_to(&want);
    assert!(a < tol, "orientation off by {a:e} rad: got {got:?}");
}

#[test]
fn ur5e_zero_and_upright() {
    let c = Chain::from_urdf_file(model("ur5e.urdf"), "base", "tool0").unwrap();
    assert_eq!(c.dof(), 6);
    let t = c.fk(&[0.0; 6]).unwrap();
    // (a2 + a3, -(d4 + d6), d1 - d5)
    close(&t.translation.vector, [-0.8172, -0.2329, 0.0628], 1e-9);
    close_q(&t.rotation, [std::f64::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f64::consts::FRAC_1_SQRT_2], 1e-8);
    // upright: shoulder lift and wrist 1 at -90 deg: straight up, d1 - a2 - a3 + d5 = 1.0794
    let up = [0.0, -std::f64::consts::FRAC_PI_2, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    let t = c.fk(&up).unwrap();
    close(&t.translation.vector, [0.0, -0.2329, 1.0794], 1e-9);
    close_q(&t.rotation, [0.0, std::f64::consts::FRAC_1_SQRT_2, -std::f64::consts::FRAC_1_SQRT_2, 0.0], 1e-8);
    // pinocchio on the same file
    let t = c.fk(&[0.3, -1.1, 0.7, 2.0, -0.4, 1.3]).unwrap();
    close(&t.translation.vector, [-0.3686464, -0.349594242, 0.735673723], 1e-8);
    close_q(&t.rotation, [0.143865018, -0.533551037, 0.833196656, -0.020235611], 1e-8);

    let c = Chain::from_urdf_file(model("ur5e.urdf"), "base_link", "tool0").unwrap();
    close(&c.fk(&[0.0; 6]).unwrap().translation.vector, [0.8172, 0.2329, 0.0628], 1e-9);
    // world is the root: same as base_link
    let w = Chain::from_urdf_file(model("ur5e.urdf"), "world", "tool0").unwrap();
    close(&w.fk(&[0.0; 6]).unwrap().translation.vector, [0.8172, 0.2329, 0.0628], 1e-9);
}

#[test]
fn ur5e_every_link() {
    let c = Chain::from_urdf_file(model("ur5e.urdf"), "base_link", "tool0").unwrap();
    let poses = c.link_poses(&[0.0; 6]).unwrap();
    let at = |name: &str| poses[c.link_index(name).unwrap_or_else(|| panic!("{name} missing"))];
    close(&at("shoulder_link").translation.vector, [0.0, 0.0, 0.1625], 1e-12);
    // base_link_inertia is rotated by pi: the upper arm extends along +x of base_link
    close(&at("forearm_link").translation.vector, [0.425, 0.0, 0.1625], 1e-9);
    close(&at("flange").translation.vector, [0.8172, 0.2329, 0.0628], 1e-9);
    // side links hang off the chain too
    assert!(c.link_index("ft_frame").is_some());
    assert!(c.link_index("base").is_some());
    // tool0 is the tip: its link pose equals fk
    let q = [0.2, -0.9, 1.1, -0.3, 0.8, -2.0];
    let tip = c.fk(&q).unwrap();
    let p = c.link_pose(&q, "tool0").unwrap().unwrap();
    assert!((tip.translation.vector - p.translation.vector).norm() < 1e-12);
    assert!(tip.rotation.angle_to(&p.rotation) < 1e-12);
}

#[test]
fn baxter_zero_with_electric_gripper() {
    let c = Chain::from_urdf_file(model("baxter_left_arm.urdf"), "base", "left_gripper").unwrap();
    assert_eq!(c.dof(), 7, "the finger joints are off the chain");
    close(&c.fk(&[0.0; 7]).unwrap().translation.vector, [0.908972, 1.103976, 0.320976], 1e-6);
    let hand = c.link_pose(&[0.0; 7], "left_hand").unwrap().unwrap();
    close(&hand.translation.vector, [0.797462, 0.992465, 0.320976], 1e-6);
    // pinocchio on the same file
    let t = c.fk(&[0.3, -0.5, 0.2, 1.0, -0.4, 0.8, 0.1]).unwrap();
    close(&t.translation.vector, [0.431523221, 1.041451587, -0.033608316], 1e-8);
    close_q(&t.rotation, [-0.595102684, 0.786693291, 0.027435399, 0.161906642], 1e-8);
}

#[test]
fn youbot_candle_and_rest() {
    let c = Chain::from_urdf_file(model("youbot_arm.urdf"), "arm_link_0", "arm_link_5").unwrap();
    assert_eq!(c.dof(), 5);
    let candle = [2.967060, 1.134464, -2.548181, 1.788962, 2.923426];
    let t = c.fk(&candle).unwrap();
    // a pure translation (0.024 + 0.033 - 0.002, 0, 0.096 + 0.019 + 0.155 + 0.135 + 0.130)
    close(&t.translation.vector, [0.055, 0.0, 0.535], 1e-6);
    assert!(t.rotation.angle() < 1e-6);
    let tcp = Chain::from_urdf_file(model("youbot_arm.urdf"), "arm_link_0", "tcp").unwrap();
    close(&tcp.fk(&candle).unwrap().translation.vector, [0.055, 0.0, 0.605], 1e-6);
    // the folded rest pose q = 0 (pinocchio on the same file)
    let t = tcp.fk(&[0.0; 5]).unwrap();
    close(&t.translation.vector, [0.072551871, -0.008561005, 0.386974994], 1e-8);
    close_q(&t.rotation, [-0.004069, 0.186479648, -0.191666564, 0.963572889], 1e-8);
    let t = tcp.fk(&[1.0, 0.5, -1.0, 1.5, 2.0]).unwrap();
    close(&t.translation.vector, [-0.039057333, 0.150712222, 0.48568552], 1e-8);
    // limits come through exactly
    let j3 = &c.joints()[2];
    assert_eq!((j3.lower, j3.upper), (-5.183627878423159, 0.0));
    assert_eq!(c.joints()[0].axis, Vector3::new(0.0, 0.0, -1.0));
}

#[test]
fn collision_shapes_are_read() {
    let c = Chain::from_urdf_file(model("ur5e.urdf"), "base_link", "tool0").unwrap();
    let upper = &c.links()[c.link_index("upper_arm_link").unwrap()];
    assert_eq!(upper.collision.len(), 1);
    let cap = upper.collision[0];
    assert!((cap.radius - 0.06).abs() < 1e-12);
    // the segment runs from the shoulder to the elbow at z = 0.138
    let xs = [cap.a.x, cap.b.x];
    assert!(xs.iter().any(|x| x.abs() < 1e-6) && xs.iter().any(|x| (x + 0.425).abs() < 1e-6), "{cap:?}");
    assert!((cap.a.z - 0.138).abs() < 1e-9 && (cap.b.z - 0.138).abs() < 1e-9);
}

const TWO_LINK: &str = r#"<robot name="t">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="JOINT2TYPE"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="AXIS"/>
    <limit lower="LOWER" upper="1" effort="1" velocity="1"/>MIMIC</joint>
</robot>"#;

fn two_link(kind: &str, axis: &str, lower: &str, mimic: &str) -> String {
    TWO_LINK.replace("JOINT2TYPE", kind).replace("AXIS", axis).replace("LOWER", lower).replace("MIMIC", mimic)
}

#[test]
fn errors_name_what_is_wrong() {
    let ok = two_link("prismatic", "1 0 0", "-1", "");
    let c = Chain::from_urdf_str(&ok, "ok.urdf", "a", "c").unwrap();
    assert_eq!(c.dof(), 2);
    close(&c.fk(&[0.0, 0.5]).unwrap().translation.vector, [1.5, 0.0, 1.0], 1e-12);

    let e = Chain::from_urdf_str(&ok, "x.urdf", "a", "nope").unwrap_err();
    assert!(matches!(&e, ModelError::MissingLink { link, .. } if link == "nope"), "{e}");
    assert!(e.to_string().contains("x.urdf") && e.to_string().contains("nope"));

    let e = Chain::from_urdf_str(&ok, "x.urdf", "c", "a").unwrap_err();
    assert!(matches!(e, ModelError::NoPath { .. }), "{e}");

    let e = Chain::from_urdf_str(&two_link("revolute", "1 0 0", "-1", r#"<mimic joint="j1"/>"#), "m.urdf", "a", "c")
        .unwrap_err();
    assert!(matches!(&e, ModelError::Mimic { joint, mimicked, .. } if joint == "j2" && mimicked == "j1"), "{e}");

    let e = Chain::from_urdf_str(&two_link("revolute", "0 0 0", "-1", ""), "z.urdf", "a", "c").unwrap_err();
    assert!(matches!(&e, ModelError::BadNumber { name, field: "axis xyz", .. } if name == "j2"), "{e}");

    let e = Chain::from_urdf_str(&two_link("revolute", "1 0 0", "2", ""), "l.urdf", "a", "c").unwrap_err();
    assert!(matches!(&e, ModelError::BadNumber { field: "limit lower/upper", .. }), "{e}");

    let e = Chain::from_urdf_str(&two_link("revolute", "1 0 0", "nan", ""), "n.urdf", "a", "c").unwrap_err();
    assert!(matches!(&e, ModelError::BadNumber { .. } | ModelError::Parse { .. }), "{e}");

    let e = Chain::from_urdf_str(&two_link("floating", "1 0 0", "-1", ""), "f.urdf", "a", "c").unwrap_err();
    assert!(matches!(&e, ModelError::UnsupportedJoint { joint, .. } if joint == "j2"), "{e}");

    let e = Chain::from_urdf_str("<robot name=\"x\"><link", "bad.urdf", "a", "c").unwrap_err();
    assert!(matches!(e, ModelError::Parse { .. }), "{e}");

    let e = Chain::from_urdf_file("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(matches!(e, ModelError::Io { .. }) && e.to_string().contains("/nonexistent/robot.urdf"));

    // a link with two parents
    let looped =
        ok.replace("</robot>", r#"<joint name="j3" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#);
    let e = Chain::from_urdf_str(&looped, "loop.urdf", "a", "c").unwrap_err();
    assert!(matches!(&e, ModelError::Loop { link, .. } if link == "c"), "{e}");

    // a cycle with no root
    let cyc = r#"<robot name="t"><link name="a"/><link name="b"/>
      <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    let e = Chain::from_urdf_str(cyc, "cyc.urdf", "a", "b").unwrap_err();
    assert!(matches!(e, ModelError::Loop { .. }), "{e}");

    // base below a movable joint
    let e = Chain::from_urdf_str(&ok, "r.urdf", "b", "a").unwrap_err();
    assert!(matches!(e, ModelError::NoPath { .. }), "{e}");
    let sib = ok.replace(
        "</robot>",
        r#"<link name="s"/><joint name="js" type="fixed"><parent link="b"/><child link="s"/></joint></robot>"#,
    );
    let e = Chain::from_urdf_str(&sib, "r.urdf", "c", "s").unwrap_err();
    assert!(matches!(&e, ModelError::ReversedJoint { joint, .. } if joint == "j2"), "{e}");

    // wrong joint count is an error, not a panic
    assert!(c.fk(&[0.0]).is_err());
}

#[test]
fn continuous_joints_have_no_limits() {
    let s = two_link("continuous", "0 1 0", "-1", "");
    let c = Chain::from_urdf_str(&s, "c.urdf", "a", "c").unwrap();
    assert_eq!(c.joints()[1].lower, f64::NEG_INFINITY);
    assert!(c.within_limits(&[0.0, 100.0], 0.0));
}

#[test]
fn chains_from_parts_are_checked() {
    use tristar_geom::Pose;
    use tristar_robot::{Joint, JointKind, Link};
    let joint = |axis: Vector3<f64>, lower: f64| Joint {
        name: "j".into(),
        kind: JointKind::Revolute,
        axis,
        t_prev_joint: Pose::translation(0.0, 0.0, 0.1),
        lower,
        upper: 1.0,
        velocity: 1.0,
        child_link: "l".into(),
    };
    let c =
        Chain::from_parts("t", "b", "tip", vec![joint(Vector3::new(0.0, 2.0, 0.0), -1.0)], vec![], Pose::identity())
            .unwrap();
    assert_eq!(c.joints()[0].axis, Vector3::y(), "axes are normalised");
    let e =
        Chain::from_parts("t", "b", "tip", vec![joint(Vector3::zeros(), -1.0)], vec![], Pose::identity()).unwrap_err();
    assert!(matches!(e, ModelError::BadNumber { field: "axis xyz", .. }), "{e}");
    let e = Chain::from_parts("t", "b", "tip", vec![joint(Vector3::z(), 2.0)], vec![], Pose::identity()).unwrap_err();
    assert!(matches!(e, ModelError::BadNumber { field: "limit lower/upper", .. }), "{e}");
    let link = Link { name: "x".into(), after_joint: Some(3), t_joint_link: Pose::identity(), collision: vec![] };
    let e =
        Chain::from_parts("t", "b", "tip", vec![joint(Vector3::z(), -1.0)], vec![link], Pose::identity()).unwrap_err();
    assert!(matches!(&e, ModelError::BadNumber { name, .. } if name == "x"), "{e}");
}
