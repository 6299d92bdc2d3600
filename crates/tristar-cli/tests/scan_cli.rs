//! `tristar scan`: the simulated scan of a tool mesh, its summary, its output file and its exit codes.

mod common;

use common::{run_in, scratch};

/// A light scan: 12 views, a lighter measurement.
const LIGHT: [&str; 4] = ["--views", "12", "--metric-samples", "5000"];

fn args<'a>(mesh: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["scan", mesh];
    a.extend(LIGHT);
    a.extend(extra);
    a
}

#[test]
fn a_scan_writes_a_closed_mesh_near_the_input_and_a_json_summary() {
    let dir = scratch("scan-ok");
    let (code, out, err) = run_in(
        &dir,
        &args("models/objects/gavel.obj", &["--format", "json", "-o", "gavel_scan.ply", "--frame", "input"]),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let chamfer = v["chamfer_mm"].as_f64().unwrap();
    let hausdorff = v["hausdorff_mm"].as_f64().unwrap();
    assert!(chamfer > 0.0 && chamfer < 1.5, "chamfer {chamfer} mm");
    assert!(hausdorff >= chamfer && hausdorff < 10.0, "hausdorff {hausdorff} mm");
    assert_eq!(v["closed"], true);
    assert_eq!(v["output"], "gavel_scan.ply");
    assert_eq!(v["t_input_mesh"].as_array().map(Vec::len), Some(7));
    // the written mesh, in the input's frame, covers the gavel: bounding boxes within a few mm
    let scanned = tristar_percept::io::read_mesh(dir.join("gavel_scan.ply")).expect("a readable PLY");
    let input = tristar_percept::io::read_mesh(dir.join("models/objects/gavel.obj")).unwrap();
    assert_eq!(scanned.faces().len(), v["faces"].as_u64().unwrap() as usize);
    let ((a0, a1), (b0, b1)) = (scanned.bounds(), input.bounds());
    assert!((a0 - b0).norm() < 0.008 && (a1 - b1).norm() < 0.008, "{a0} {a1} against {b0} {b1}");
    // nothing else was left in the folder (the temporary file was renamed)
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "fixtures" && n != "models")
        .collect();
    assert_eq!(left, ["gavel_scan.ply"]);
}

#[test]
fn the_text_summary_names_the_distances_and_the_box_frame() {
    let dir = scratch("scan-text");
    let (code, out, err) = run_in(&dir, &args("models/objects/mallet.obj", &["--seed", "3", "-o", "mallet.obj"]));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 × 12 views") && out.contains("seed 3"), "{out}");
    assert!(out.contains("Chamfer") && out.contains("Hausdorff"), "{out}");
    assert!(out.contains("wrote mallet.obj (its minimum-bounding-box frame)"), "{out}");
    // the box frame: centred on the mesh's bounding box
    let m = tristar_percept::io::read_mesh(dir.join("mallet.obj")).unwrap();
    let (lo, hi) = m.bounds();
    assert!(nalgebra::center(&lo, &hi).coords.norm() < 0.005, "{lo} {hi}");
}

#[test]
fn bad_input_exits_2_and_leaves_no_output() {
    let dir = scratch("scan-bad");
    std::fs::write(dir.join("broken.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    // a gavel in millimetres
    let gavel = tristar_percept::io::read_mesh(dir.join("models/objects/gavel.obj")).unwrap();
    let mm = gavel.scaled(&nalgebra::Vector3::repeat(1000.0)).unwrap();
    tristar_percept::io::write_obj(dir.join("gavel_mm.obj"), &mm).unwrap();
    for (mesh, extra, says) in [
        ("broken.obj", vec![], "broken.obj"),
        ("missing.obj", vec![], "missing.obj"),
        ("gavel_mm.obj", vec![], "metres"),
        ("models/objects/gavel.obj", vec!["--views", "2"], "--views"),
        ("models/objects/gavel.obj", vec!["--noise", "-1"], "--noise"),
        ("models/objects/gavel.obj", vec!["--decimation", "0"], "--decimation"),
    ] {
        let mut a = args(mesh, &extra);
        a.extend(["-o", "out.obj"]);
        let (code, out, err) = run_in(&dir, &a);
        assert_eq!(code, 2, "{mesh} {extra:?}: {out} {err}");
        assert!(err.contains(says), "{mesh} {extra:?}: `{err}` does not name `{says}`");
        assert!(!dir.join("out.obj").exists(), "{mesh} {extra:?}: an output was written");
    }
    // an output name that no writer takes is refused before the scan
    let (code, _, err) = run_in(&dir, &args("models/objects/gavel.obj", &["-o", "gavel.txt"]));
    assert_eq!(code, 2);
    assert!(err.contains("gavel.txt") && err.contains(".obj, .ply or .stl"), "{err}");
    assert!(!dir.join("gavel.txt").exists());
}

#[test]
fn a_tool_the_gripper_hides_cannot_be_scanned_exit_1() {
    // a 12 mm cube: the fingers close over all of it, so no view keeps a point of it
    let dir = scratch("scan-hidden");
    let s = 0.006;
    let mut obj = String::new();
    for x in [-s, s] {
        for y in [-s, s] {
            for z in [-s, s] {
                obj += &format!("v {x} {y} {z}\n");
            }
        }
    }
    for f in [[1, 2, 3], [2, 4, 3], [5, 7, 6], [6, 7, 8], [1, 5, 2], [2, 5, 6], [3, 4, 7], [4, 8, 7], [1, 3, 5]] {
        obj += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    obj += "f 3 7 5\nf 2 6 4\nf 4 6 8\n";
    std::fs::write(dir.join("cube.obj"), obj).unwrap();
    let (code, out, err) = run_in(&dir, &args("cube.obj", &["-o", "cube_scan.obj"]));
    assert_eq!(code, 1, "{out} {err}");
    assert!(err.contains("not executable") && err.contains("scanning `cube`"), "{err}");
    assert!(!dir.join("cube_scan.obj").exists());
}

#[test]
fn simulate_refuses_a_scan_scenario() {
    let dir = scratch("scan-simulate");
    let (code, _, err) = run_in(&dir, &["simulate", "fixtures/scenarios/scan_tools.ron", "--out", "sim"]);
    assert_eq!(code, 2);
    assert!(err.contains("scan scenario") && err.contains("tristar scan"), "{err}");
    assert!(!dir.join("sim").exists());
}
