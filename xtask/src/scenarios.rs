//! `cargo xtask scenarios`: the paper's experiments (section 3) in the simulation, against golden values.
//!
//! Runs every scenario file of `fixtures/scenarios/` (`--only NAME,...` keeps those whose name is or starts with
//! one of the names; `--task NAME` keeps one task), shows a progress bar, prints one table per scenario in the
//! shape of the paper's results, writes `target/tristar-report/` (a Markdown report with a section per study and
//! its figures as PNG and SVG, see `tristar_sim::report::write_report`, and every trial's JSON record under
//! `trials/`), and fails when a figure leaves the tolerance band of its golden value in
//! `fixtures/golden/<scenario>.ron`. `--update-golden` rewrites the golden files of the scenarios run instead
//! (review their diff like code). `--trials N` runs fewer or more trials, and is then not compared; `--quick` runs at
//! most 3 trials a cell (scans a tool), and is not compared either. On a terminal a progress bar shows the run; otherwise (output to a file or a pipe) a line is
//! printed as each cell (scenario, task, condition, method) and each scenario finishes.
//!
//! Scan scenarios (`study: scan`, paper 2.1.3) run first: every tool scanned and measured against its true mesh,
//! compared with their golden per-tool figures (`tristar_sim::scanning::study::ScanGolden`), and written up in
//! the report's last section, with what scanning costs Star 2 when a `tool_models: scanned` scenario ran beside
//! its true-model twin. The scans are kept in memory for the run, so that scenario reuses them.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, bail};
use tristar_sim::Task;
use tristar_sim::report::{GOLDEN_VERSION, Golden, Tolerance, compare, summarise_scenario, table, write_report};
use tristar_sim::scanning::study::{
    SCAN_GOLDEN_VERSION, ScanGolden, ScanScenarioResult, ScanTolerance, compare_scans, run_scan_scenario, scan_section,
    scan_table, scenario_tools,
};
use tristar_sim::scenario::{FinishedTrial, Method, Scenario, ScenarioResult, Study, run_scenarios};

use crate::args::{Args, usage};

pub struct Options {
    pub update_golden: bool,
    pub trials: Option<usize>,
    pub quick: bool,
    pub tasks: Vec<Task>,
    pub only: Vec<String>,
    pub records: bool,
}

pub const USAGE: &str = "cargo xtask scenarios [--only NAME[,NAME...]] [--task NAME] [--trials N | --quick] \
                         [--update-golden] [--no-records]";

/// At most this many trials a cell (scans a tool) with `--quick`.
const QUICK_TRIALS: usize = 3;

impl Options {
    pub fn parse(args: &[String]) -> anyhow::Result<Self> {
        let mut a = Args::new(args);
        let update_golden = a.flag("--update-golden");
        let records = !a.flag("--no-records");
        let quick = a.flag("--quick");
        let trials = a.value::<usize>("--trials", "a number")?;
        if quick && trials.is_some() {
            usage!("--quick and --trials: give one of them");
        }
        let only = a.list("--only", "scenario names")?;
        let mut tasks = Vec::new();
        for name in a.values::<String>("--task", "a task name")? {
            let Some(task) = Task::ALL.into_iter().find(|t| t.name() == name) else {
                usage!("unknown task `{name}` (expected one of {:?})", Task::ALL.map(|t| t.name()));
            };
            tasks.push(task);
        }
        if let Some(extra) = a.finish()?.first() {
            usage!("unexpected argument `{extra}`");
        }
        Ok(Options { update_golden, trials, quick, tasks, only, records })
    }

    /// Whether the run is a scenario file as written (so its golden values apply).
    fn as_written(&self) -> bool {
        self.trials.is_none() && !self.quick && self.tasks.is_empty()
    }
}

pub fn run(root: &Path, opts: &Options) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let shipped = tristar_sim::Shipped::at(root.join("models"));
    let dir = root.join("fixtures/scenarios");
    let mut scenarios = Scenario::all_in(&dir)?;
    if !opts.only.is_empty() {
        scenarios.retain(|s| opts.only.iter().any(|o| s.name.starts_with(o.as_str())));
        if scenarios.is_empty() {
            bail!("no scenario in {} matches --only {}", dir.display(), opts.only.join(","));
        }
    }
    for s in &mut scenarios {
        if let Some(n) = opts.trials {
            s.trials = n;
        }
        if opts.quick {
            s.trials = s.trials.min(QUICK_TRIALS);
        }
        if !opts.tasks.is_empty() {
            s.tasks.retain(|t| opts.tasks.contains(t));
        }
    }
    // A scan scenario has no tasks: `--task` leaves it out.
    scenarios.retain(|s| if s.study == Study::Scan { opts.tasks.is_empty() } else { !s.tasks.is_empty() });
    if opts.update_golden && !opts.as_written() {
        bail!("--update-golden needs the scenarios as written (no --trials, --quick or --task)");
    }
    let (scan_scenarios, scenarios): (Vec<Scenario>, Vec<Scenario>) =
        scenarios.into_iter().partition(|s| s.study == Study::Scan);

    let total: usize = scenarios.iter().map(|s| s.tasks.len() * s.perception.len() * s.methods.len() * s.trials).sum();
    let scans_total: usize = scan_scenarios
        .iter()
        .map(|s| Ok(scenario_tools(&shipped, s)?.len() * s.trials))
        .sum::<anyhow::Result<usize>>()?;
    let bar = indicatif::ProgressBar::new((total + scans_total) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials and scans {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let failed = AtomicUsize::new(0);
    let lines = (!std::io::stdout().is_terminal()).then(|| CellLines::new(&scenarios, started));
    let on_trial = |t: &FinishedTrial| {
        if t.result.outcome.as_ref().is_none_or(|o| !o.success) {
            failed.fetch_add(1, Ordering::Relaxed);
        }
        bar.inc(1);
        if let Some(lines) = &lines {
            lines.finished(t);
        }
    };
    // Scans first: a Star 2 scenario with `tool_models: scanned` reuses them (tristar_sim::scanning::scan_object_cached).
    let on_scan = |_: &tristar_sim::scanning::ScanReport| bar.inc(1);
    let mut scans: Vec<ScanScenarioResult> = Vec::new();
    for s in &scan_scenarios {
        scans.push(run_scan_scenario(&shipped, s, &on_scan)?);
        if lines.is_some() {
            println!("{:>7.1} s  {}: done", started.elapsed().as_secs_f64(), s.name);
        }
    }
    let scan_seconds = started.elapsed().as_secs_f64();
    let results = run_scenarios(&shipped, &scenarios, &on_trial)?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();

    let report_dir = root.join("target/tristar-report");
    std::fs::create_dir_all(&report_dir)?;
    let mut differences = Vec::new();
    for r in &scans {
        println!(
            "{} ({} scan(s) per tool): {}\n\n{}",
            r.scenario.name,
            r.scenario.trials,
            r.scenario.description,
            scan_table(r)
        );
        let golden_path = root.join("fixtures/golden").join(format!("{}.ron", r.scenario.name));
        if opts.update_golden {
            write_golden(&golden_path, &ScanGolden::of(r))?;
        } else if opts.as_written() {
            let golden: ScanGolden = read_golden(&golden_path, "scan golden")?;
            check_version(&golden_path, "scan golden", golden.version, SCAN_GOLDEN_VERSION)?;
            differences.extend(
                compare_scans(&r.tools, &golden, &ScanTolerance::default())
                    .into_iter()
                    .map(|d| format!("{}: {d}", r.scenario.name)),
            );
        }
    }
    for r in &results {
        let cells = summarise_scenario(r);
        let text = table(&cells);
        let heading =
            format!("{} ({} trials per cell, {})", r.scenario.name, r.scenario.trials, r.scenario.robot.label());
        println!("{heading}: {}\n\n{text}", r.scenario.description);
        if opts.records {
            write_records(&report_dir, r)?;
        }
        let golden_path = root.join("fixtures/golden").join(format!("{}.ron", r.scenario.name));
        if opts.update_golden {
            let golden =
                Golden { version: GOLDEN_VERSION, scenario: r.scenario.name.clone(), trials: r.scenario.trials, cells };
            write_golden(&golden_path, &golden)?;
        } else if opts.as_written() {
            let golden: Golden = read_golden(&golden_path, "golden")?;
            check_version(&golden_path, "golden", golden.version, GOLDEN_VERSION)?;
            differences.extend(
                compare(&cells, &golden, &Tolerance::default())
                    .into_iter()
                    .map(|d| format!("{}: {d}", r.scenario.name)),
            );
        }
    }
    let verdict = if opts.update_golden {
        "Golden values rewritten from this run.".to_string()
    } else if !opts.as_written() {
        "Run with `--trials`, `--quick` or `--task`: not compared with the golden values.".to_string()
    } else if differences.is_empty() {
        "Every figure is within tolerance of its golden value in `fixtures/golden/`.".to_string()
    } else {
        let list: Vec<String> = differences.iter().map(|d| format!("- {d}")).collect();
        format!("{} figure(s) left their golden band:\n\n{}", differences.len(), list.join("\n"))
    };
    let preamble = format!(
        "{} scenarios, {total} trials ({} not successful), {scans_total} tool scans ({scan_seconds:.1} s), \
         {elapsed:.1} s.\n\n{verdict}\n",
        results.len() + scans.len(),
        failed.load(Ordering::Relaxed)
    );
    let files = write_report(&report_dir, &results, &preamble)?;
    let md = files.markdown;
    let (scan_md, scan_figures) = scan_section(&report_dir, &scans, &results, scan_seconds)?;
    let mut text = std::fs::read_to_string(&md).with_context(|| md.display().to_string())?;
    text.push_str(&scan_md);
    std::fs::write(&md, text).with_context(|| md.display().to_string())?;
    println!("report: {} ({} figures, {elapsed:.1} s)", md.display(), files.figures.len() + scan_figures.len());
    if opts.update_golden {
        return Ok(());
    }
    if !opts.as_written() {
        println!("--trials, --quick or --task given: not compared with the golden values");
        return Ok(());
    }
    if differences.is_empty() {
        println!("all figures within tolerance of fixtures/golden/");
        Ok(())
    } else {
        for d in &differences {
            eprintln!("  {d}");
        }
        bail!("{} figure(s) left their golden band", differences.len())
    }
}

/// Writes a golden file (pretty RON) and says so.
fn write_golden(path: &Path, golden: &impl serde::Serialize) -> anyhow::Result<()> {
    std::fs::write(path, ron::ser::to_string_pretty(golden, ron::ser::PrettyConfig::new())? + "\n")?;
    println!("golden values rewritten: {} (review the diff; then `cargo xtask results`)\n", path.display());
    Ok(())
}

/// Reads a golden file of kind `what` ("golden", "scan golden").
fn read_golden<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: no golden values yet; review a run, then `--update-golden`", path.display()))?;
    ron::from_str(&text).with_context(|| format!("{}: not a {what} file", path.display()))
}

/// Refuses a golden file written in another format version than this build reads.
fn check_version(path: &Path, what: &str, found: u32, reads: u32) -> anyhow::Result<()> {
    if found != reads {
        bail!("{}: {what} format version {found} (this build reads {reads})", path.display());
    }
    Ok(())
}

/// Every trial's record as `trials/<scenario>/<task>_<condition>_<method>_<index>.json`, in a folder emptied first
/// (so that no record of an earlier run with more trials stays beside this run's).
fn write_records(report_dir: &Path, r: &ScenarioResult) -> anyhow::Result<()> {
    let dir = report_dir.join("trials").join(&r.scenario.name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir)?;
    }
    tristar_sim::scenario::write_records(&dir, r)?;
    Ok(())
}

/// A cell of a scenario's table: scenario, task, condition and method.
type Cell = (String, Task, String, Method);

/// The lines printed as cells and scenarios finish, when the output is not a terminal.
struct CellLines {
    started: std::time::Instant,
    /// Per cell: its trials, those to go and the successes so far.
    cells: Mutex<BTreeMap<Cell, (usize, usize, usize)>>,
}

impl CellLines {
    fn new(scenarios: &[Scenario], started: std::time::Instant) -> Self {
        let mut cells = BTreeMap::new();
        for s in scenarios {
            for &task in &s.tasks {
                for p in &s.perception {
                    for &m in &s.methods {
                        cells.insert((s.name.clone(), task, p.label(), m), (s.trials, s.trials, 0));
                    }
                }
            }
        }
        Self { started, cells: Mutex::new(cells) }
    }

    fn finished(&self, t: &FinishedTrial) {
        let r = t.result;
        let key = (t.scenario.to_string(), r.task, t.condition.to_string(), r.method);
        let mut cells = self.cells.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let Some((trials, to_go, ok)) = cells.get_mut(&key) else { return };
        *to_go -= 1;
        *ok += usize::from(r.outcome.as_ref().is_some_and(|o| o.success));
        if *to_go > 0 {
            return;
        }
        let elapsed = self.started.elapsed().as_secs_f64();
        println!(
            "{elapsed:>7.1} s  {} {} {} {:?}: {ok}/{trials} successful",
            t.scenario, r.task, t.condition, r.method
        );
        if cells.iter().all(|(k, (_, to_go, _))| k.0 != t.scenario || *to_go == 0) {
            println!("{elapsed:>7.1} s  {}: done", t.scenario);
        }
    }
}
