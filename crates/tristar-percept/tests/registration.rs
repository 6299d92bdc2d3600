//! End to end through the public API: sample a mesh, write and read the clouds, register them with every method.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use tristar_percept::io::{self, PlyEncoding};
use tristar_percept::normals::estimate_normals_covariances;
use tristar_percept::registration::{
    GlobalParams, IcpParams, RobustKernel, gicp, icp_point_to_plane, icp_point_to_point, pose_error, register_global,
};
use tristar_percept::{KdTree, sampling, shapes};

#[test]
fn all_methods_recover_a_known_pose_from_files() {
    let dir = std::env::temp_dir().join(format!("tristar-percept-reg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = shapes::hammer_mesh().unwrap();
    let t = Isometry3::from_parts(
        Translation3::new(0.03, -0.02, 0.015),
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)), 0.26),
    );
    let src = sampling::sample_uniform(&mesh, 4000, 10).unwrap();
    let tgt = sampling::sample_uniform(&mesh, 4000, 11).unwrap().transformed(&t);
    io::write_ply_cloud(dir.join("s.ply"), &src, PlyEncoding::BinaryLittleEndian).unwrap();
    io::write_ply_cloud(dir.join("t.ply"), &tgt, PlyEncoding::Ascii).unwrap();
    let src = estimate_normals_covariances(&io::read_cloud(dir.join("s.ply")).unwrap(), 20, 1e-3).unwrap();
    let tgt = estimate_normals_covariances(&io::read_cloud(dir.join("t.ply")).unwrap(), 20, 1e-3).unwrap();
    let tree = KdTree::new(tgt.points()).unwrap();
    let id = Isometry3::identity();
    let p = IcpParams::default();
    let huber = IcpParams { kernel: RobustKernel::Huber { k: 0.005 }, ..p };
    for (name, r, rot_deg, trans_mm) in [
        ("plane", icp_point_to_plane(&src, &tgt, Some(&tree), &id, &p).unwrap(), 0.15, 0.5),
        ("plane+huber", icp_point_to_plane(&src, &tgt, Some(&tree), &id, &huber).unwrap(), 0.15, 0.5),
        ("gicp", gicp(&src, &tgt, Some(&tree), &id, &p).unwrap(), 0.1, 0.3),
        ("p2p", icp_point_to_point(&src, &tgt, Some(&tree), &id, &p).unwrap(), 1.0, 5.0),
    ] {
        let (er, et) = pose_error(&r.t_target_source, &t);
        assert!(er.to_degrees() < rot_deg && et * 1e3 < trans_mm, "{name}: {} deg {} mm", er.to_degrees(), et * 1e3);
        assert!(r.fitness > 0.99, "{name}");
        assert!(r.inlier_rmse > 0.0 && r.inlier_rmse < 3e-3, "{name}: rmse {}", r.inlier_rmse);
    }
    // a tree built on another cloud is refused
    let other = KdTree::new(&src.points()[..100]).unwrap();
    assert!(icp_point_to_plane(&src, &tgt, Some(&other), &id, &p).is_err());
    // and from far away only the global method finds it
    let far =
        Isometry3::from_parts(Translation3::new(0.5, 0.2, -0.1), UnitQuaternion::from_euler_angles(2.5, -1.0, 0.3));
    let tgt_far = tgt.transformed(&far);
    let g = register_global(&src, &tgt_far, &GlobalParams::for_voxel(0.006, 7)).unwrap();
    let (er, et) = pose_error(&g.t_target_source, &(far * t));
    assert!(er.to_degrees() < 1.0 && et < 2e-3, "global: {} deg {} mm", er.to_degrees(), et * 1e3);
}
