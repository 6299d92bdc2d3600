//! Segmentation on meshes with known answers: a thick cube with a thin rod, and a voxelised hammer.

use nalgebra::{Point3, Vector3};
use tristar_percept::segmentation::voxel::{voxel_boxes_mesh, voxel_hammer};
use tristar_percept::segmentation::{FaceGraph, SdfParams, SegmentParams, SweepParams, sdf_values, segment, sweep};
use tristar_percept::{TriangleMesh, sampling};

fn cube_and_rod() -> TriangleMesh {
    voxel_boxes_mesh(
        &[
            (Point3::new(0.0, 0.0, 0.0), Vector3::repeat(0.06)),
            (Point3::new(0.0, 0.0, 0.09), Vector3::new(0.01, 0.01, 0.12)),
        ],
        0.005,
    )
    .unwrap()
}

fn centroid(m: &TriangleMesh, f: usize) -> Point3<f64> {
    let [a, b, c] = m.triangle(f);
    Point3::from((a.coords + b.coords + c.coords) / 3.0)
}

#[test]
fn the_voxel_mesh_is_closed() {
    let m = cube_and_rod();
    let g = FaceGraph::new(&m);
    // Every face has exactly three neighbours and the volume is the two boxes'.
    assert!(g.incident.iter().all(|e| e.len() == 3));
    assert!((m.volume() - (0.06f64.powi(3) + 0.01 * 0.01 * 0.12)).abs() < 1e-12);
}

#[test]
fn sdf_measures_thickness() {
    let m = cube_and_rod();
    let g = FaceGraph::new(&m);
    let s = sdf_values(&m, &g, &SdfParams::default()).unwrap();
    let mut rod = Vec::new();
    let mut cube = Vec::new();
    for f in 0..m.faces().len() {
        let c = centroid(&m, f);
        if c.z > 0.06 && c.z < 0.14 {
            rod.push(s.raw[f]);
        } else if c.z < 0.02 && c.z > -0.02 {
            cube.push(s.raw[f]);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!("rod SDF {:.2} mm, cube SDF {:.2} mm", mean(&rod) * 1e3, mean(&cube) * 1e3);
    // The rod is 10 mm thick, the cube 60 mm: the cone's slanted rays lengthen the mean somewhat.
    assert!(mean(&rod) > 0.009 && mean(&rod) < 0.014, "{}", mean(&rod));
    assert!(mean(&cube) > 0.055 && mean(&cube) < 0.075, "{}", mean(&cube));
    assert!(s.normalized.iter().all(|x| (0.0..=1.0).contains(x)));
}

#[test]
fn cube_and_rod_split_in_two() {
    let m = cube_and_rod();
    let s = segment(&m, 2, 0.3, &SegmentParams::default()).unwrap();
    assert_eq!(s.count, 2);
    // The rod's faces well away from the joint are one segment, the cube's another.
    let rod_label = s.labels[(0..m.faces().len()).find(|&f| centroid(&m, f).z > 0.1).unwrap()];
    let wrong = (0..m.faces().len())
        .filter(|&f| {
            let z = centroid(&m, f).z;
            (z > 0.04 && s.labels[f] != rod_label) || (z < 0.025 && s.labels[f] == rod_label)
        })
        .count();
    assert_eq!(wrong, 0);
}

#[test]
fn the_sweep_chooses_two_segments_and_does_not_depend_on_threads() {
    let m = cube_and_rod();
    let params = SweepParams::default();
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let progress = |_: usize, total: usize| {
        assert_eq!(total, 49);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let r = two.install(|| sweep(&m, &params, Some(&progress))).unwrap();
    assert_eq!(r.runs.len(), 49);
    assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 49);
    assert!((r.runs.last().unwrap().lambda - 0.7).abs() < 1e-15 && r.runs.last().unwrap().k == 8);
    eprintln!("cube+rod histogram {:?}", r.histogram);
    assert_eq!(r.chosen_count, 2);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let r1 = one.install(|| sweep(&m, &params, None)).unwrap();
    assert_eq!(r1, r);
}

#[test]
fn the_hammer_splits_into_handle_and_head() {
    let m = voxel_hammer(0.005).unwrap();
    let r = sweep(&m, &SweepParams::default(), None).unwrap();
    eprintln!("hammer: {} faces, histogram {:?}", m.faces().len(), r.histogram);
    let seg = r.segmentation();
    // The handle's lower part and the head's far end (x < -2 cm) are in different segments.
    let handle = (0..m.faces().len()).filter(|&f| centroid(&m, f).z < -0.05).map(|f| seg.labels[f]).collect::<Vec<_>>();
    let head = (0..m.faces().len())
        .filter(|&f| centroid(&m, f).z > 0.08 && centroid(&m, f).x < -0.02)
        .map(|f| seg.labels[f])
        .collect::<Vec<_>>();
    eprintln!("chosen count {}, handle labels {:?}, head labels {:?}", r.chosen_count, &handle[..5], &head[..5]);
    assert!(r.chosen_count >= 2);
    assert!(handle.iter().all(|&l| l == handle[0]) && head.iter().all(|&l| l == head[0]) && handle[0] != head[0]);
    // Point labels follow the faces.
    let pts = sampling::sample_uniform(&m, 500, 1).unwrap();
    let lp = tristar_percept::segmentation::label_points(&m, seg, pts.points()).unwrap();
    for (p, l) in pts.points().iter().zip(&lp) {
        if p.z < -0.06 {
            assert_eq!(*l, handle[0]);
        }
    }
}
