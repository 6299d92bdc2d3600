//! Numerical robustness on degenerate geometry (issue 9): collinear, coplanar and coincident points for bounding
//! boxes, normals and the k-d tree; flat and sliver meshes for sampling, the SDF and segmentation. Each call must
//! return a result or a typed error, never panic, and what it returns must be finite and hold the input.

use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use tristar_percept::bbox::{Aabb, min_volume_obb, pca_obb};
use tristar_percept::normals::{NormalOrientation, estimate_normals};
use tristar_percept::segmentation::{FaceGraph, SdfParams, SegmentParams, sdf_values, segment};
use tristar_percept::{KdTree, PointCloud, TriangleMesh, sampling};

const CASES: u32 = 64;

fn finite(p: &Point3<f64>) -> bool {
    p.coords.iter().all(|x| x.is_finite())
}

/// Points on a line through `a` along `d`, some of them repeated.
fn collinear() -> impl Strategy<Value = Vec<Point3<f64>>> {
    (
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::collection::vec(prop_oneof![Just(0.0), -0.5f64..0.5], 1..40),
    )
        .prop_map(|(a, d, ts)| {
            let d = Vector3::from(d);
            let d = if d.norm() < 1e-3 { Vector3::x() } else { d };
            ts.iter().map(|t| Point3::from(a) + d * *t).collect()
        })
}

/// Points on a plane (z = c after a rotation), some repeated.
fn coplanar() -> impl Strategy<Value = Vec<Point3<f64>>> {
    (
        proptest::array::uniform3(-3.0f64..3.0),
        -1.0f64..1.0,
        proptest::collection::vec((-0.2f64..0.2, -0.2f64..0.2), 3..60),
    )
        .prop_map(|(rpy, c, xy)| {
            let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
            xy.iter().map(|(x, y)| r * Point3::new(*x, *y, c)).collect()
        })
}

fn check_boxes(points: &[Point3<f64>]) {
    let aabb = Aabb::from_points(points).expect("a non-empty finite set has a box");
    assert!(points.iter().all(|p| aabb.contains(p)));
    for obb in [pca_obb(points), min_volume_obb(points)] {
        match obb {
            Ok(b) => {
                assert!(b.volume().is_finite() && b.volume() >= 0.0);
                let scale = 1e-9 * (1.0 + aabb.extents().norm());
                assert!(points.iter().all(|p| b.contains(p, scale)), "the box holds every point");
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    #[test]
    fn boxes_of_collinear_points(points in collinear()) {
        check_boxes(&points);
    }

    #[test]
    fn boxes_and_normals_of_coplanar_points(points in coplanar()) {
        check_boxes(&points);
        let cloud = PointCloud::new(points.clone()).expect("finite points");
        match estimate_normals(&cloud, 8, NormalOrientation::Unoriented) {
            Ok(normals) => prop_assert!(normals.iter().all(|n| n.iter().all(|x| x.is_finite()))),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    /// Every point the same: the k-d tree, nearest neighbours, boxes and normals.
    #[test]
    fn coincident_points(p in proptest::array::uniform3(-1.0f64..1.0), n in 1usize..30) {
        let points = vec![Point3::from(p); n];
        check_boxes(&points);
        let tree = KdTree::new(&points).expect("a tree of equal points");
        let nb = tree.knn(&Point3::from(p), 5);
        prop_assert_eq!(nb.len(), n.min(5));
        let cloud = PointCloud::new(points).expect("finite points");
        if let Ok(normals) = estimate_normals(&cloud, 4, NormalOrientation::Unoriented) {
            prop_assert!(normals.iter().all(|v| v.iter().all(|x| x.is_finite())));
        }
    }

    /// A flat mesh (a fan of triangles in one plane), with some zero-area slivers: it samples; the SDF and the
    /// segmentation return a value or a typed error (a plate has no inside for the SDF's rays).
    #[test]
    fn flat_meshes_for_sampling_and_the_sdf(
        rim in proptest::collection::vec((0.01f64..0.1, 0.0f64..std::f64::consts::TAU), 3..12),
        slivers in 0usize..3,
    ) {
        let mut vertices = vec![Point3::origin()];
        let mut rim = rim;
        rim.sort_by(|a, b| a.1.total_cmp(&b.1));
        vertices.extend(rim.iter().map(|(r, a)| Point3::new(r * a.cos(), r * a.sin(), 0.0)));
        let n = rim.len() as u32;
        let mut faces: Vec<[u32; 3]> = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
        faces.extend((0..slivers as u32).map(|i| [1 + i % n, 1 + i % n, 0]));
        let Ok(mesh) = TriangleMesh::new(vertices, faces) else {
            // every rim point at one angle: zero area, refused at construction
            return Ok(());
        };
        let cloud = sampling::sample_uniform(&mesh, 200, 3).expect("a flat mesh has area to sample");
        prop_assert!(cloud.points().iter().all(finite));
        prop_assert!(cloud.points().iter().all(|p| p.z.abs() < 1e-12), "samples stay on the plane");
        let graph = FaceGraph::new(&mesh);
        match sdf_values(&mesh, &graph, &SdfParams::default()) {
            Ok(v) => prop_assert!(v.raw.iter().chain(v.normalized.iter()).all(|x| x.is_finite())),
            Err(e) => prop_assert!(e.to_string().contains("no ray hit"), "{e}"),
        }
        match segment(&mesh, 2, 0.3, &SegmentParams::default()) {
            Ok(s) => prop_assert_eq!(s.labels.len(), mesh.faces().len()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
