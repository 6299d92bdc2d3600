//! Reproducibility (issue 9): the scenario runner gives bit-identical results run twice and on rayon pools of 1 and
//! 2 threads. A reduced matrix of the shipped scenario files (Star 1: three tasks; Star 2: one task with its
//! substitutes; 2 trials each, both methods, every perception condition of the file, so the simulated sensors and
//! their noise run too) is run three times: on a pool of 1 thread, then twice on a pool of 2. Every trial's record
//! (the JSON `tristar simulate` writes: configuration, grasp, candidates, joint trajectory, tool poses, scores) and
//! its scored result must be the same text each time; JSON and `Debug` write every `f64` in its shortest
//! round-trip form, so equal text is equal bits.

use std::path::PathBuf;

use tristar_sim::Task;
use tristar_sim::scenario::{Scenario, ScenarioResult, run_scenarios};

fn scenario_file(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/scenarios/{name}.ron"));
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The reduced matrix: a few tasks of Star 1 and Star 2, two trials each.
fn matrix() -> Vec<Scenario> {
    let mut star1 = scenario_file("star1");
    star1.tasks = vec![Task::Knocking, Task::Pushing, Task::Writing];
    star1.trials = 2;
    let mut star2 = scenario_file("star2_pair1");
    star2.tasks = vec![Task::Pushing];
    star2.trials = 2;
    vec![star1, star2]
}

/// Every trial of every scenario, one line each: its record as JSON and its result as `Debug`.
fn text(results: &[ScenarioResult]) -> Vec<String> {
    results
        .iter()
        .flat_map(|r| r.conditions.iter().flat_map(|c| c.trials.iter()))
        .map(|t| {
            let json = serde_json::to_string(&t.record).expect("a trial record serialises");
            format!("{json}\n{:?}", t.result)
        })
        .collect()
}

fn run_on(threads: usize, scenarios: &[Scenario]) -> Vec<String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    let results = pool.install(|| run_scenarios(&shipped(), scenarios, &|_| {})).expect("the reduced matrix runs");
    text(&results)
}

#[test]
fn scenarios_are_bit_identical_run_twice_and_on_1_or_2_threads() {
    let scenarios = matrix();
    let expected: usize =
        scenarios.iter().map(|s| s.tasks.len() * s.perception.len() * s.methods.len() * s.trials).sum();
    let one = run_on(1, &scenarios);
    assert_eq!(one.len(), expected, "every trial of the matrix ran");
    // the trials score: a determinism test of runs that all abort would compare little
    assert!(one.iter().any(|t| t.contains("success: true")), "some trial succeeds");
    for (run, threads) in [("first", 2), ("second", 2)] {
        let other = run_on(threads, &scenarios);
        assert_eq!(other.len(), one.len());
        for (i, (a, b)) in one.iter().zip(&other).enumerate() {
            assert!(
                a == b,
                "trial {i} differs between 1 thread and the {run} run on {threads} threads:\n{a}\n---\n{b}"
            );
        }
    }
}

/// The models folder of this source tree.
fn shipped() -> tristar_sim::Shipped {
    tristar_sim::Shipped::source_tree().expect("the source tree's models folder")
}
