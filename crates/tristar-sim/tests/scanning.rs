//! The simulated scan of one tool, end to end: two grasps, a wrist axis with a calibration error, the mesh measured
//! against the true one. The default settings except a lighter measurement (5,000 samples); every tool with the
//! default settings is the `scan_tools` scenario (`cargo xtask scenarios --only scan_tools`, table in
//! docs/results.md).

use tristar_sim::scanning::{ScanParams, scan_tool, shipped_tool_names};

fn light() -> ScanParams {
    ScanParams { metric_samples: 5000, ..Default::default() }
}

#[test]
fn scanning_the_plastic_knife_recovers_its_shape_within_1_5_mm() {
    let r = scan_tool(&shipped(), "plastic_knife", &light()).unwrap();
    // the refinement must bring the axis closer, where the tool is, than the calibration error it started from
    // (the tilt alone is poorly observable on a thin blade turning about its own length: not asserted)
    for s in &r.scans {
        assert!(s.axis_offset_refined_mm < 0.5 * s.axis_offset_reported_mm, "{s:?}");
        assert!(s.axis_cost_mm.1 < s.axis_cost_mm.0, "{s:?}");
    }
    assert!(r.closed, "the filled mesh is closed");
    assert!(r.chamfer_mm < 1.5, "chamfer {:.2} mm", r.chamfer_mm);
    assert!(r.hausdorff_mm < 10.0, "hausdorff {:.2} mm", r.hausdorff_mm);
    assert!((r.volume_ratio - 1.0).abs() < 0.15, "volume ratio {:.3}", r.volume_ratio);
}

#[test]
fn the_shipped_tools_are_the_22_with_role_tool() {
    let names = shipped_tool_names(&shipped()).unwrap();
    assert_eq!(names.len(), 22);
    assert!(names.contains(&"gavel".to_string()) && !names.contains(&"puck".to_string()));
}

#[test]
fn a_scan_is_the_same_on_one_thread_and_on_two() {
    let p = ScanParams { metric_samples: 2000, ..Default::default() };
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let a = two.install(|| scan_tool(&shipped(), "plastic_knife", &p)).unwrap();
    let b = one.install(|| scan_tool(&shipped(), "plastic_knife", &p)).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.chamfer_mm.to_bits(), b.chamfer_mm.to_bits());
    assert_eq!(a.t_tool_mesh, b.t_tool_mesh);
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
