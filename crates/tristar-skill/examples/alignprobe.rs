//! Times the three-step alignment of the bench's pair (the hammer onto a turned 1.2× copy, 5,000-point Poisson
//! samples) and its parts, on one thread, in thread CPU time (`/proc/thread-self/schedstat`) and wall time:
//! `cargo run --release -p tristar-skill --example alignprobe`.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use tristar_percept::bbox::min_volume_obb_of_subset;
use tristar_percept::{sampling, shapes};
use tristar_skill::alignment::{AlignmentObject, BOX_POINTS, ObjectRole, ThreeStepAlignment};

fn cpu_ns() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0.0)
}

fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut best = (f64::INFINITY, f64::INFINITY);
    let mut out = None;
    for _ in 0..reps {
        let (c, t) = (cpu_ns(), std::time::Instant::now());
        out = Some(f());
        best = (best.0.min((cpu_ns() - c) / 1e6), best.1.min(t.elapsed().as_secs_f64() * 1e3));
    }
    (best.0, best.1, out.expect("at least one run"))
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build().expect("pool");
    pool.install(|| {
        let mesh = shapes::hammer_mesh().expect("hammer");
        let src = sampling::sample_poisson_disk(&mesh, 5000, 1).expect("sample").points().to_vec();
        let q = UnitQuaternion::from_euler_angles(0.7, -0.4, 1.9);
        let t_sub_src = Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.05), q);
        let sub: Vec<Point3<f64>> = sampling::sample_poisson_disk(&mesh, 5000, 2)
            .expect("sample")
            .points()
            .iter()
            .map(|p| t_sub_src * Point3::from(p.coords * 1.2))
            .collect();
        let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].x > 0.099).collect();
        let params = ThreeStepAlignment::default();
        let (c, w, _) = time(20, || min_volume_obb_of_subset(&src, BOX_POINTS).expect("box"));
        println!("box: {c:.2} ms CPU, {w:.2} ms wall");
        let (c, w, r) = time(20, || {
            params
                .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
                .expect("aligns")
        });
        // t_src_sub should be t_sub_src⁻¹'s rotation.
        let err = (r.t_src_sub.rotation * q).angle().to_degrees();
        let err1 = (r.global.t_src_sub.rotation * q).angle().to_degrees();
        let err2 = r.local.as_ref().map(|l| (l.t_src_sub.rotation * q).angle().to_degrees()).unwrap_or(f64::NAN);
        if let Some(n) = std::env::args().nth(1).and_then(|a| a.parse::<usize>().ok()) {
            // For `/usr/bin/time`: n more runs, so that the process's user time / n is the CPU time of one.
            let t = std::time::Instant::now();
            for _ in 0..n {
                let _ = params.align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool);
            }
            println!("{n} more runs: {:.2} ms wall each", t.elapsed().as_secs_f64() * 1e3 / n as f64);
        }
        println!(
            "align: {c:.2} ms CPU, {w:.2} ms wall (best of 20); chosen {:?}, rotation error {err:.3}° (step 1 {err1:.3}°, step 2 {err2:.3}°); {} near ties refined",
            r.chosen,
            r.near_ties.len()
        );
        // Without step 1's near-tie refinement, for its cost.
        let plain = ThreeStepAlignment { near_tie: None, ..params };
        let (c, w, r0) = time(20, || {
            plain
                .align(&AlignmentObject::new(&src), &contact, &AlignmentObject::new(&sub), ObjectRole::Tool)
                .expect("aligns")
        });
        println!(
            "align without the near-tie refinement: {c:.2} ms CPU, {w:.2} ms wall (best of 20); same mapping: {}",
            r0.t_src_sub == r.t_src_sub
        );
    });
}
