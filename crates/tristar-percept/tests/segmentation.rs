//! Segmentation on meshes with known answers: a thick cube with a thin rod, voxelised hammers, the gavel, and
//! CGAL's SDF values on the gavel.

use nalgebra::{Point3, Vector3};
use tristar_percept::segmentation::voxel::{voxel_boxes_mesh, voxel_cube_and_rod, voxel_hammer};
use tristar_percept::segmentation::{
    FaceGraph, SdfParams, SegmentParams, SweepParams, compare_sdf, read_sdf_values, sdf_values, segment, sweep,
    write_sdf_values,
};
use tristar_percept::{TriangleMesh, sampling};

fn cube_and_rod() -> TriangleMesh {
    voxel_cube_and_rod().unwrap()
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
    // Rays in the 120° cone also hit the neighbouring walls, so a box's SDF is below its thickness (10 and 60 mm),
    // but the ratio holds.
    assert!(mean(&rod) > 0.006 && mean(&rod) < 0.011, "{}", mean(&rod));
    assert!(mean(&cube) > 0.03 && mean(&cube) < 0.06, "{}", mean(&cube));
    assert!(mean(&cube) > 3.5 * mean(&rod));
    assert!(s.normalized.iter().all(|x| (0.0..=1.0).contains(x)));
}

#[test]
fn cube_and_rod_split_in_two() {
    let m = cube_and_rod();
    let s = segment(&m, 2, 0.3, &SegmentParams::default()).unwrap();
    // Exactly two segments: the rod and the cube (CGAL's energy: cuts run along the concave crease at the joint).
    assert_eq!(s.count, 2);
    rod_is_one_segment(&m, &s.labels);
}

/// Every rod face above the joint shares one label that no cube face away from the joint has.
fn rod_is_one_segment(m: &TriangleMesh, labels: &[usize]) {
    let s = labels;
    // The rod's faces well away from the joint are one segment, the cube's another.
    let rod_label = s[(0..m.faces().len()).find(|&f| centroid(m, f).z > 0.1).unwrap()];
    let wrong = (0..m.faces().len())
        .filter(|&f| {
            let z = centroid(m, f).z;
            (z > 0.04 && s[f] != rod_label) || (z < 0.025 && s[f] == rod_label)
        })
        .count();
    assert_eq!(wrong, 0);
}

#[test]
fn the_sweep_separates_the_rod_and_does_not_depend_on_threads() {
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
    // Every one of the 49 runs gives the rod and the cube.
    assert_eq!(r.histogram, vec![(2, 49)]);
    assert_eq!(r.chosen_count, 2);
    for run in &r.runs {
        rod_is_one_segment(&m, &run.segmentation.labels);
    }
    // The deterministic choice among equal results: the first run in (k, λ) order.
    assert_eq!((r.chosen, r.runs[r.chosen].k, r.runs[r.chosen].lambda), (0, 2, 0.1));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let r1 = one.install(|| sweep(&m, &params, None)).unwrap();
    assert_eq!(r1, r);
}

#[test]
fn the_hammer_splits_into_handle_and_head() {
    // The project's hammer (handle 25 × 35 mm, head 35 × 40 mm across) is nearly as thick in the handle as in the
    // head, and its SDF does not split it (nor does CGAL's on the peers' hammers of bench/peers, one segment at every
    // λ ≥ 0.3): one segment wins the sweep.
    let flat = voxel_hammer(0.005).unwrap();
    let rf = sweep(&flat, &SweepParams::default(), None).unwrap();
    eprintln!("project hammer: {} faces, histogram {:?}", flat.faces().len(), rf.histogram);
    assert_eq!(rf.chosen_count, 1);
    // A mallet-like hammer, a 15 mm handle under a 40 mm head, splits into the two.
    let m = voxel_boxes_mesh(
        &[
            (Point3::new(0.0, 0.0, -0.05), Vector3::new(0.015, 0.015, 0.25)),
            (Point3::new(0.02, 0.0, 0.095), Vector3::new(0.12, 0.04, 0.04)),
        ],
        0.005,
    )
    .unwrap();
    let r = sweep(&m, &SweepParams::default(), None).unwrap();
    eprintln!("hammer: {} faces, histogram {:?}, chosen count {}", m.faces().len(), r.histogram, r.chosen_count);
    assert_eq!(r.chosen_count, 2);
    let seg = r.segmentation();
    // The handle (below the head) and the head's far end (x < -2 cm) are in different segments, each whole.
    let handle = (0..m.faces().len()).filter(|&f| centroid(&m, f).z < 0.06).map(|f| seg.labels[f]).collect::<Vec<_>>();
    let head = (0..m.faces().len())
        .filter(|&f| centroid(&m, f).z > 0.08 && centroid(&m, f).x < -0.02)
        .map(|f| seg.labels[f])
        .collect::<Vec<_>>();
    let majority = |v: &[usize]| {
        let mut c = std::collections::HashMap::new();
        v.iter().for_each(|l| *c.entry(*l).or_insert(0usize) += 1);
        c.into_iter().max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0))).unwrap()
    };
    let (lh, nh) = majority(&handle);
    let (ld, nd) = majority(&head);
    eprintln!(
        "handle: {:.0}% in segment {lh}; head end: {:.0}% in segment {ld}",
        100.0 * nh as f64 / handle.len() as f64,
        100.0 * nd as f64 / head.len() as f64
    );
    assert!(lh != ld && nh == handle.len() && nd == head.len());
    // Point labels follow the faces.
    let pts = sampling::sample_uniform(&m, 500, 1).unwrap();
    let lp = tristar_percept::segmentation::label_points(&m, seg, pts.points()).unwrap();
    for (p, l) in pts.points().iter().zip(&lp) {
        if p.z < -0.1 && p.z > -0.18 {
            assert_eq!(*l, lh);
        }
    }
}

fn gavel() -> TriangleMesh {
    tristar_percept::io::read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/objects/gavel.obj")).unwrap()
}

#[test]
fn the_gavel_is_one_segment_as_in_cgal() {
    // models/objects/gavel.obj: a round handle along z (z < 0.077 m), a cylindrical head across it at z ≈ 0.1 m.
    // CGAL 5.5 gives one segment for all 49 settings on this mesh (its SDF is identical to ours, see
    // `the_sdf_equals_cgals_on_the_gavel`; its mixture and cut differ in detail); so does the sweep here, and
    // the paper's rule keeps one segment.
    let m = gavel();
    assert!(FaceGraph::new(&m).incident.iter().all(|e| e.len() == 3), "the gavel is closed");
    let r = sweep(&m, &SweepParams::default(), None).unwrap();
    eprintln!("gavel: {} faces, histogram {:?}, chosen {}", m.faces().len(), r.histogram, r.chosen_count);
    assert_eq!(r.histogram[0].0, 1);
    assert!(r.histogram[0].1 >= 40);
    assert_eq!(r.chosen_count, 1);
    assert!(r.segmentation().labels.iter().all(|&l| l == 0));
}

/// CGAL 5.5.1's `sdf_values` on the gavel (defaults: 2π/3, 25 rays, post-processing), written by
/// `cgal_sdf models/objects/gavel.obj 1 --sdf-out tests/data/cgal_sdf_gavel.txt` (`bench/peers/cgal_sdf.cpp`).
#[test]
fn the_sdf_equals_cgals_on_the_gavel() {
    let m = gavel();
    let cgal = read_sdf_values(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/cgal_sdf_gavel.txt")).unwrap();
    let s = sdf_values(&m, &FaceGraph::new(&m), &SdfParams::default()).unwrap();
    let c = compare_sdf(&s.normalized, &cgal).unwrap();
    eprintln!("gavel vs CGAL: {c:?}; raw range {:.3}–{:.3} mm", s.range.0 * 1e3, s.range.1 * 1e3);
    // Same algorithm, same rays: equal to rounding (the faces' values differ from CGAL's by < 1e-9).
    assert_eq!(c.within_5_percent, 1.0);
    let worst = s.normalized.iter().zip(&cgal).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
    // CGAL's range of the smoothed values (its return value, printed by cgal_sdf): 5.08596625–44.4472676 mm.
    assert!((s.range.0 - 0.00508596625).abs() < 1e-11 && (s.range.1 - 0.0444472676).abs() < 1e-10);
    // The file round trip keeps every value.
    let dir = std::env::temp_dir().join(format!("tristar-sdf-gavel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_sdf_values(dir.join("v.txt"), &s.normalized).unwrap();
    assert_eq!(read_sdf_values(dir.join("v.txt")).unwrap(), s.normalized);
    std::fs::remove_dir_all(&dir).ok();
}

/// Side by side with CGAL on any mesh, when asked for: `TRISTAR_SDF_MESH=mesh.obj TRISTAR_SDF_CGAL=values.txt
/// cargo test -p tristar-percept --test segmentation cgal`, the values from `cgal_sdf MESH 1 --sdf-out values.txt`
/// (`bench/peers/cgal_sdf.cpp`; `cargo xtask sdf-probe` prints the same comparison in more detail).
#[test]
fn cgal_comparison() {
    let (Ok(mesh), Ok(values)) = (std::env::var("TRISTAR_SDF_MESH"), std::env::var("TRISTAR_SDF_CGAL")) else {
        eprintln!("cgal_comparison skipped: set TRISTAR_SDF_MESH and TRISTAR_SDF_CGAL to compare with CGAL");
        return;
    };
    let m = tristar_percept::io::read_mesh(&mesh).unwrap();
    let cgal = read_sdf_values(&values).unwrap();
    let s = sdf_values(&m, &FaceGraph::new(&m), &SdfParams::default()).unwrap();
    let c = compare_sdf(&s.normalized, &cgal).unwrap();
    eprintln!("{} faces vs CGAL: {c:?}", m.faces().len());
    assert!(c.within_5_percent > 0.99, "{c:?}");
}
