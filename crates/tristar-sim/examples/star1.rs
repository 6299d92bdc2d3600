//! Runs a few Star 1 trials of each task (or of the tasks named on the command line) and prints what happened.
//!
//! `cargo run --release -p tristar-sim --example star1 -- [TRIALS] [TASK ...]`

use tristar_sim::Task;
use tristar_sim::scenario::{Arm, Method, ScenarioParams, TaskRun, TaskSetup, run_trial, trials};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(2);
    let tasks: Vec<Task> =
        Task::ALL.into_iter().filter(|t| args.len() < 2 || args[1..].iter().any(|a| a == t.name())).collect();
    let arm = Arm::shipped("ur5e")?;
    let params = ScenarioParams { trials: n, ..ScenarioParams::default() };
    for task in tasks {
        let t0 = std::time::Instant::now();
        let setup = TaskSetup::learn(task)?;
        println!(
            "{task}: {:?}, {} functional segments, learned in {:.2} s",
            setup.skill.category,
            setup.skill.template.functional.len(),
            t0.elapsed().as_secs_f64()
        );
        let run = TaskRun::source(&setup);
        for (i, trial) in trials(&run, &params).iter().enumerate() {
            for method in [Method::TriStar, Method::Baseline] {
                let t = std::time::Instant::now();
                let r = run_trial(&run, &arm, trial, i, method, &params).result;
                println!(
                    "  {i} {method:?}: {} candidates, {:.2} s, aborted: {:?}, cut: {:?}, outcome: {:?}",
                    r.candidates,
                    t.elapsed().as_secs_f64(),
                    r.aborted.as_deref().map(|s| &s[..s.len().min(140)]),
                    r.cut,
                    r.outcome
                );
            }
        }
    }
    Ok(())
}
