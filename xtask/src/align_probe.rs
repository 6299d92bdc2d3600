//! `cargo xtask align-probe`: the three-step alignment of the Star 2 bench's pair (the hammer onto a turned 1.2×
//! copy, 5,000-point Poisson samples each, the striking face as the contact area), on one thread, in thread CPU
//! time and wall time (best of `--reps`), with the rotation error of each step against the known mapping, and
//! again without step 1's near-tie refinement, for its cost. `cargo bench -p tristar-skill --bench star2` times
//! the same pair with criterion.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use tristar_percept::{sampling, shapes};
use tristar_skill::alignment::{AlignmentObject, AlignmentResult, ObjectRole, ThreeStepAlignment};

use crate::args::{Args, usage};
use crate::timing::{Timed, best_of, thread_cpu_ms};

pub const USAGE: &str = "cargo xtask align-probe [--reps N]\n  --reps: alignments timed, the best kept (default 20)";

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let mut a = Args::new(args);
    let reps = a.value::<usize>("--reps", "a number of alignments")?.unwrap_or(20);
    if let Some(extra) = a.finish()?.first() {
        usage!("unexpected argument `{extra}`");
    }
    let mesh = shapes::hammer_mesh()?;
    let src = sampling::sample_poisson_disk(&mesh, 5000, 1)?.points().to_vec();
    let q = UnitQuaternion::from_euler_angles(0.7, -0.4, 1.9);
    let t_sub_src = Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.05), q);
    let sub: Vec<Point3<f64>> = sampling::sample_poisson_disk(&mesh, 5000, 2)?
        .points()
        .iter()
        .map(|p| t_sub_src * Point3::from(p.coords * 1.2))
        .collect();
    let contact: Vec<usize> = (0..src.len()).filter(|&i| src[i].x > 0.099).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build()?;
    let align = |params: &ThreeStepAlignment| -> anyhow::Result<Timed<AlignmentResult>> {
        pool.install(|| {
            best_of(reps, thread_cpu_ms, || {
                Ok(params.align(
                    &AlignmentObject::new(&src),
                    &contact,
                    &AlignmentObject::new(&sub),
                    ObjectRole::Tool,
                )?)
            })
        })
    };
    let params = ThreeStepAlignment::default();
    let with = align(&params)?;
    let r = &with.output;
    // t_src_sub should be t_sub_src⁻¹'s rotation.
    let error = |t: &Isometry3<f64>| (t.rotation * q).angle().to_degrees();
    let local = r.local.as_ref().map_or(f64::NAN, |l| error(&l.t_src_sub));
    println!(
        "align: {:.2} ms CPU, {:.2} ms wall (best of {reps}); chosen {:?}, rotation error {:.3}° (step 1 {:.3}°, \
         step 2 {local:.3}°); {} near ties refined",
        with.cpu_ms,
        with.wall_ms,
        r.chosen,
        error(&r.t_src_sub),
        error(&r.global.t_src_sub),
        r.near_ties.len()
    );
    let without = align(&ThreeStepAlignment { near_tie: None, ..params })?;
    println!(
        "align without the near-tie refinement: {:.2} ms CPU, {:.2} ms wall (best of {reps}); same mapping: {}",
        without.cpu_ms,
        without.wall_ms,
        without.output.t_src_sub == r.t_src_sub
    );
    Ok(())
}
