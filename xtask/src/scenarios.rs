//! `cargo xtask scenarios`: the Star 1 scenario matrix of the paper (3.1) in the simulation, against golden values.
//!
//! Every task × {TRI-STAR, baseline} × {perfect perception, 2 mm perception noise}, `--trials` trials each
//! (default 10) on the UR5e. Prints the table, writes it and every trial's result under `target/tristar-report/`,
//! and fails when a figure leaves the tolerance band of its golden value in `fixtures/golden/star1.ron`.
//! `--update-golden` rewrites the golden file instead (review its diff like code).

use std::path::Path;

use anyhow::{Context, bail};
use tristar_sim::Task;
use tristar_sim::report::{GOLDEN_VERSION, Golden, Tolerance, compare, summarise, table};
use tristar_sim::scenario::{Arm, ScenarioParams, TrialResult, run_task};

pub struct Options {
    pub update_golden: bool,
    pub trials: usize,
    pub tasks: Vec<Task>,
}

impl Options {
    pub fn parse(args: &[String]) -> anyhow::Result<Self> {
        let mut o = Options { update_golden: false, trials: 10, tasks: Vec::new() };
        let mut it = args.iter();
        while let Some(a) = it.next() {
            match a.as_str() {
                "--update-golden" => o.update_golden = true,
                "--trials" => {
                    o.trials =
                        it.next().context("--trials needs a number")?.parse().context("--trials needs a number")?
                }
                "--task" => {
                    let name = it.next().context("--task needs a task name")?;
                    let task = Task::ALL.into_iter().find(|t| t.name() == name).with_context(|| {
                        format!("unknown task `{name}` (expected one of {:?})", Task::ALL.map(|t| t.name()))
                    })?;
                    o.tasks.push(task);
                }
                other => bail!("unknown option `{other}` (expected --update-golden, --trials N, --task NAME)"),
            }
        }
        if o.tasks.is_empty() {
            o.tasks = Task::ALL.to_vec();
        }
        Ok(o)
    }
}

/// The conditions of the matrix: a name and the perception noise (m).
const CONDITIONS: [(&str, f64); 2] = [("perfect", 0.0), ("noise 2 mm", 0.002)];

pub fn run(root: &Path, opts: &Options) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let arm = Arm::shipped("ur5e")?;
    let mut cells = Vec::new();
    let mut all: Vec<(String, TrialResult)> = Vec::new();
    for (condition, noise) in CONDITIONS {
        let params = ScenarioParams { trials: opts.trials, perception_noise: noise, ..ScenarioParams::default() };
        // The tasks are independent: run them on every core, then put them back in order.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(opts.tasks.len()).max(1);
        let chunks: Vec<Vec<Task>> =
            (0..threads).map(|k| opts.tasks.iter().copied().skip(k).step_by(threads).collect()).collect();
        let mut results: Vec<(Task, Vec<TrialResult>)> = std::thread::scope(|s| {
            let handles: Vec<_> = chunks
                .iter()
                .map(|tasks| {
                    let (arm, params) = (&arm, &params);
                    s.spawn(move || tasks.iter().map(|&t| run_task(t, arm, params).map(|r| (t, r))).collect::<Vec<_>>())
                })
                .collect();
            handles.into_iter().flat_map(|h| h.join().expect("a scenario thread panicked")).collect::<Result<_, _>>()
        })?;
        results.sort_by_key(|(t, _)| *t);
        let flat: Vec<TrialResult> = results.into_iter().flat_map(|(_, r)| r).collect();
        cells.extend(summarise(&flat, condition));
        all.extend(flat.into_iter().map(|r| (condition.to_string(), r)));
    }
    let text = table(&cells);
    println!("Star 1 (paper 3.1): {} trials per cell on the UR5e\n\n{text}", opts.trials);

    let report_dir = root.join("target/tristar-report");
    std::fs::create_dir_all(&report_dir)?;
    std::fs::write(report_dir.join("star1.md"), format!("# Star 1\n\n{text}"))?;
    let pretty = ron::ser::PrettyConfig::new();
    std::fs::write(report_dir.join("star1_trials.ron"), ron::ser::to_string_pretty(&all, pretty.clone())?)?;
    println!("report: {}", report_dir.join("star1.md").display());

    let golden_path = root.join("fixtures/golden/star1.ron");
    let full = opts.trials == 10 && opts.tasks.len() == Task::ALL.len();
    if opts.update_golden {
        if !full {
            bail!("--update-golden needs the full matrix (all tasks, 10 trials)");
        }
        let golden = Golden { version: GOLDEN_VERSION, cells };
        std::fs::write(&golden_path, ron::ser::to_string_pretty(&golden, pretty)? + "\n")?;
        println!("golden values rewritten: {} (review the diff)", golden_path.display());
        return Ok(());
    }
    if !full {
        println!("partial run ({:.0} s): not compared with the golden values", started.elapsed().as_secs_f64());
        return Ok(());
    }
    let text = std::fs::read_to_string(&golden_path).with_context(|| {
        format!("{}: no golden values yet; review a run, then `--update-golden`", golden_path.display())
    })?;
    let golden: Golden =
        ron::from_str(&text).with_context(|| format!("{}: not a golden file", golden_path.display()))?;
    if golden.version != GOLDEN_VERSION {
        bail!(
            "{}: golden format version {} (this build reads {GOLDEN_VERSION})",
            golden_path.display(),
            golden.version
        );
    }
    let diffs = compare(&cells, &golden, &Tolerance::default());
    if diffs.is_empty() {
        println!(
            "all figures within tolerance of {} ({:.0} s)",
            golden_path.display(),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    } else {
        for d in &diffs {
            eprintln!("  {d}");
        }
        bail!("{} figure(s) left their golden band", diffs.len())
    }
}
