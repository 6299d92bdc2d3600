use std::path::PathBuf;
use tristar_robot::Chain;

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/robots").join(name)
}

#[test]
fn quick() {
    let c = Chain::from_urdf_file(model("ur5e.urdf"), "base", "tool0").unwrap();
    println!("{:?}", c.fk(&[0.0; 6]).unwrap().translation);
    let c = Chain::from_urdf_file(model("baxter_left_arm.urdf"), "base", "left_gripper").unwrap();
    println!("{:?}", c.fk(&[0.0; 7]).unwrap().translation);
    let c = Chain::from_urdf_file(model("youbot_arm.urdf"), "arm_link_0", "arm_link_5").unwrap();
    println!("{:?}", c.fk(&[2.967060, 1.134464, -2.548181, 1.788962, 2.923426]).unwrap());
}
