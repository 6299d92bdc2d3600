//! CPU and wall time for the probes (Linux: `/proc`). A probe that compares with a peer measures CPU time, so that
//! other processes' load on a shared machine hardly matters.

use std::time::Instant;

use anyhow::Context;

/// CPU time of the calling thread so far, ms (`/proc/thread-self/schedstat`, updated at scheduler ticks and
/// switches, so a single short call is quantised: see [`best_batch`]).
pub fn thread_cpu_ms() -> anyhow::Result<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").context("thread CPU time needs Linux's /proc")?;
    let ns: f64 = text.split_whitespace().next().and_then(|v| v.parse().ok()).context("/proc/thread-self/schedstat")?;
    Ok(ns / 1e6)
}

/// CPU time of the whole process so far (all threads, user + system), ms, from `/proc/self/stat` (10 ms ticks).
pub fn process_cpu_ms() -> anyhow::Result<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").context("process CPU time needs Linux's /proc")?;
    let fields: Vec<&str> = text.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|x| x.parse::<f64>().ok()).context("/proc/self/stat");
    Ok((ticks(11)? + ticks(12)?) * 10.0)
}

/// Minimum CPU time per batch of [`best_batch`], ms.
pub const BATCH_MS: f64 = 300.0;
/// Batches per figure of [`best_batch`] (the best is kept).
pub const BATCHES: usize = 3;

/// `f`'s thread CPU time per call, ms: after one warm-up call, the mean over as many calls as fill at least
/// [`BATCH_MS`], best of [`BATCHES`] such batches (the rule of `bench/peers/sgprobe.py`); and the last output.
pub fn best_batch<T>(mut f: impl FnMut() -> T) -> anyhow::Result<(f64, T)> {
    let mut out = f();
    let mut best = f64::INFINITY;
    for _ in 0..BATCHES {
        let t0 = thread_cpu_ms()?;
        let mut reps = 0usize;
        while reps < 1 || thread_cpu_ms()? - t0 < BATCH_MS {
            out = std::hint::black_box(f());
            reps += 1;
        }
        best = best.min((thread_cpu_ms()? - t0) / reps as f64);
    }
    Ok((best, out))
}

/// The best of `reps` calls of `f` (at least one), each by the clock `cpu` (ms) and by wall time (ms), and the last
/// output.
pub fn best_of<T>(
    reps: usize,
    cpu: fn() -> anyhow::Result<f64>,
    mut f: impl FnMut() -> anyhow::Result<T>,
) -> anyhow::Result<Timed<T>> {
    let (mut cpu_ms, mut wall_ms) = (f64::INFINITY, f64::INFINITY);
    let mut last = None;
    for _ in 0..reps.max(1) {
        let (c0, t0) = (cpu()?, Instant::now());
        last = Some(f()?);
        cpu_ms = cpu_ms.min(cpu()? - c0);
        wall_ms = wall_ms.min(t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(Timed { cpu_ms, wall_ms, output: last.expect("at least one call") })
}

/// What [`best_of`] measured.
pub struct Timed<T> {
    pub cpu_ms: f64,
    pub wall_ms: f64,
    pub output: T,
}
