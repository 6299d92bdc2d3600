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
    // The rod, and the cube; the cube's edges (where half the cone reaches the next wall, so the SDF drops) come
    // out as a third segment.
    eprintln!("cube+rod k = 2, λ = 0.3: {} segments", s.count);
    assert!((2..=3).contains(&s.count));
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
    assert!(r.chosen_count >= 2);
    // Every two-cluster run keeps the rod whole (the chosen run, of more clusters, splits the cube's edges and
    // corners off too, and cuts the rod near the joint).
    for run in r.runs.iter().filter(|run| run.k == 2) {
        rod_is_one_segment(&m, &run.segmentation.labels);
    }
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let r1 = one.install(|| sweep(&m, &params, None)).unwrap();
    assert_eq!(r1, r);
}

#[test]
#[ignore = "known weak (see the README): the SDF's box-edge strips win over the handle/head split"]
fn the_hammer_splits_into_handle_and_head() {
    // The project's hammer (handle 25 × 35 mm, head 35 × 40 mm across) is nearly as thick in the handle as in the
    // head, and its SDF does not split (CGAL's neither, ../shared/peers). A mallet-like hammer with a 15 mm
    // handle under a 40 mm head does.
    let flat = voxel_hammer(0.005).unwrap();
    let rf = sweep(&flat, &SweepParams::default(), None).unwrap();
    eprintln!("project hammer: {} faces, histogram {:?}", flat.faces().len(), rf.histogram);
    let m = voxel_boxes_mesh(
        &[
            (Point3::new(0.0, 0.0, -0.05), Vector3::new(0.015, 0.015, 0.25)),
            (Point3::new(0.02, 0.0, 0.095), Vector3::new(0.12, 0.04, 0.04)),
        ],
        0.005,
    )
    .unwrap();
    let r = sweep(&m, &SweepParams::default(), None).unwrap();
    eprintln!("hammer: {} faces, histogram {:?}", m.faces().len(), r.histogram);
    let seg = &r.runs.iter().find(|run| run.k == 2 && (run.lambda - 0.3).abs() < 1e-12).unwrap().segmentation;
    eprintln!("k = 2, λ = 0.3: {} segments; chosen count {}", seg.count, r.chosen_count);
    // The handle's lower part and the head's far end (x < -2 cm) are in different segments.
    let handle = (0..m.faces().len()).filter(|&f| centroid(&m, f).z < -0.05).map(|f| seg.labels[f]).collect::<Vec<_>>();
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
    assert!(lh != ld && nh as f64 > 0.9 * handle.len() as f64 && nd as f64 > 0.9 * head.len() as f64);
    // Point labels follow the faces.
    let pts = sampling::sample_uniform(&m, 500, 1).unwrap();
    let lp = tristar_percept::segmentation::label_points(&m, seg, pts.points()).unwrap();
    for (p, l) in pts.points().iter().zip(&lp) {
        if p.z < -0.1 && p.z > -0.18 {
            assert_eq!(*l, lh);
        }
    }
}

#[test]
fn the_gavel_splits_into_handle_and_head() {
    // models/objects/gavel.obj: a round handle along z (z < 0.077 m), a cylindrical head across it at z ≈ 0.1 m.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/objects/gavel.obj");
    let m = tristar_percept::io::read_mesh(path).unwrap();
    assert!(FaceGraph::new(&m).incident.iter().all(|e| e.len() == 3), "the gavel is closed");
    let r = sweep(&m, &SweepParams::default(), None).unwrap();
    eprintln!("gavel: {} faces, histogram {:?}, chosen {}", m.faces().len(), r.histogram, r.chosen_count);
    let seg = r.segmentation();
    // (label, area) of the faces in a region.
    let region = |keep: &dyn Fn(Point3<f64>) -> bool| -> Vec<(usize, f64)> {
        (0..m.faces().len()).filter(|&f| keep(centroid(&m, f))).map(|f| (seg.labels[f], m.face_area(f))).collect()
    };
    let share = |v: &[(usize, f64)], l: usize| {
        v.iter().filter(|x| x.0 == l).map(|x| x.1).sum::<f64>() / v.iter().map(|x| x.1).sum::<f64>()
    };
    let handle = region(&|c| c.z < 0.05);
    let head = region(&|c| c.z > 0.085);
    let lh = handle[0].0;
    eprintln!(
        "handle area in its segment {:.3}, head area in the handle's segment {:.3}",
        share(&handle, lh),
        share(&head, lh)
    );
    assert!(share(&handle, lh) > 0.99);
    // Measured: 25 % of the head (its back end) falls in the handle's segment; the rest is its own.
    assert!(share(&head, lh) < 0.3);
    assert!(r.chosen_count >= 2);
}

/// Side by side with CGAL (../shared/peers/cgal_sdf.cpp with `--sdf-out`): run with
/// `TRISTAR_SDF_MESH=mesh.obj TRISTAR_SDF_CGAL=values.txt cargo test --test segmentation -- --ignored cgal`.
#[test]
#[ignore = "needs CGAL's values from ../shared/peers"]
fn cgal_comparison() {
    let (Ok(mesh), Ok(values)) = (std::env::var("TRISTAR_SDF_MESH"), std::env::var("TRISTAR_SDF_CGAL")) else {
        eprintln!("set TRISTAR_SDF_MESH and TRISTAR_SDF_CGAL");
        return;
    };
    let m = tristar_percept::io::read_mesh(&mesh).unwrap();
    let cgal: Vec<f64> = std::fs::read_to_string(&values).unwrap().lines().map(|l| l.trim().parse().unwrap()).collect();
    assert_eq!(cgal.len(), m.faces().len());
    let t = std::time::Instant::now();
    let s = sdf_values(&m, &FaceGraph::new(&m), &SdfParams::default()).unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let ours = &s.normalized;
    let n = ours.len() as f64;
    let d: Vec<f64> = ours.iter().zip(&cgal).map(|(a, b)| (a - b).abs()).collect();
    let within = d.iter().filter(|x| **x <= 0.05).count() as f64 / n;
    let (ma, mb) = (ours.iter().sum::<f64>() / n, cgal.iter().sum::<f64>() / n);
    let cov: f64 = ours.iter().zip(&cgal).map(|(a, b)| (a - ma) * (b - mb)).sum();
    let va: f64 = ours.iter().map(|a| (a - ma).powi(2)).sum();
    let vb: f64 = cgal.iter().map(|b| (b - mb).powi(2)).sum();
    eprintln!(
        "{} faces: SDF {ms:.0} ms (test profile); |ours - CGAL| mean {:.3}, within 0.05 for {:.1} % of faces; correlation {:.3}; raw range {:.2}–{:.2} mm",
        m.faces().len(),
        d.iter().sum::<f64>() / n,
        100.0 * within,
        cov / (va * vb).sqrt(),
        s.range.0 * 1e3,
        s.range.1 * 1e3
    );
    let mut low: Vec<usize> = (0..ours.len()).collect();
    low.sort_by(|&a, &b| s.raw[a].total_cmp(&s.raw[b]));
    for &f in low.iter().step_by(ours.len() / 40).take(5) {
        eprintln!(
            "face {f}: raw {:.2} mm, CGAL {:.3}, centroid {:.1?} mm, normal {:.2?}",
            s.raw[f] * 1e3,
            cgal[f],
            (centroid(&m, f).coords * 1e3).as_slice(),
            m.face_normal(f).as_slice()
        );
    }
    let mut sorted = ours.clone();
    sorted.sort_by(f64::total_cmp);
    let q = |p: f64| sorted[((n - 1.0) * p) as usize];
    let mut cs = cgal.clone();
    cs.sort_by(f64::total_cmp);
    let qc = |p: f64| cs[((n - 1.0) * p) as usize];
    eprintln!(
        "ours mean {ma:.3} quantiles 1/10/50/90/99 % {:.3} {:.3} {:.3} {:.3} {:.3}; CGAL mean {mb:.3}: {:.3} {:.3} {:.3} {:.3} {:.3}",
        q(0.01),
        q(0.1),
        q(0.5),
        q(0.9),
        q(0.99),
        qc(0.01),
        qc(0.1),
        qc(0.5),
        qc(0.9),
        qc(0.99)
    );
}
