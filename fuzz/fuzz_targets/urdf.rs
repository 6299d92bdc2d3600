//! URDF text -> kinematic chain (`Chain::from_urdf_robot` on urdf-rs's parse, as `Chain::from_urdf_str` does) for a
//! few base/tip pairs, then FK, the Jacobian and one IK solve on whatever chain comes out.
#![no_main]

use nalgebra::Matrix6xX;
use tristar_robot::{Chain, IkSolver, JacobianFrame};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // The XML is parsed once (what `Chain::from_urdf_str` does first; a text urdf-rs refuses is a `ModelError::Parse`
    // there and goes no further), and the chain builder runs on the parsed robot for base/tip pairs taken from the
    // file's own link names, so that it is reached.
    let Ok(robot) = urdf_rs::read_from_string(text) else { return };
    let links: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
    if links.is_empty() {
        let _ = Chain::from_urdf_robot(&robot, "fuzz", "base", "tip");
        return;
    }
    let pairs = [(0, links.len() - 1), (links.len() - 1, 0), (0, links.len() / 2)];
    for (b, t) in pairs {
        let Ok(chain) = Chain::from_urdf_robot(&robot, "fuzz", &links[b], &links[t]) else { continue };
        let n = chain.dof();
        let q: Vec<f64> = chain.joints().iter().map(|j| 0.5 * (j.lower.max(-10.0) + j.upper.min(10.0))).collect();
        assert_eq!(q.len(), n);
        let Ok(pose) = chain.fk(&q) else { panic!("fk refused a vector of the chain's length") };
        let mut j = Matrix6xX::zeros(n);
        chain.jacobian_into(&q, JacobianFrame::WorldAligned, &mut j).expect("sizes match");
        if pose.translation.vector.iter().all(|x| x.is_finite()) && n <= 8 {
            let solver = IkSolver::new(chain.clone());
            let _ = solver.solve(&pose, &q);
        }
    }
});
