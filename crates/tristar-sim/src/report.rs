//! Scenario results summarised in the shape of the paper's tables (mean and SD per cell), compared against
//! golden values, and written up as a Markdown report with figures ([`write_report`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::scenario::{Method, ScenarioResult, Study, TrialResult};

/// The version of the golden-file format.
pub const GOLDEN_VERSION: u32 = 2;

/// One cell of the results table: a task, a method, a condition, and its figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// The task.
    pub task: Task,
    /// The method.
    pub method: Method,
    /// The condition (`"perfect"`, `"noise 2 mm"`, a substitute pair, a robot).
    pub condition: String,
    /// Trials run.
    pub trials: usize,
    /// Trials the robot aborted (or the skill could not be applied).
    pub aborted: usize,
    /// Share of trials that succeeded, in \[0, 1\] (aborted trials fail).
    pub success_rate: f64,
    /// Per metric: mean and standard deviation over the trials that were scored.
    pub metrics: BTreeMap<String, (f64, f64)>,
}

impl Cell {
    /// The share of the executed trials that succeeded, aborted trials left out (as the paper reports them);
    /// `None` when every trial aborted. [`Cell::success_rate`] counts them as failures.
    pub fn success_rate_executed(&self) -> Option<f64> {
        let executed = self.trials.checked_sub(self.aborted).filter(|&n| n > 0)?;
        let successes = (self.success_rate * self.trials as f64).round();
        Some(successes / executed as f64)
    }
}

/// Summarises a scenario's results into cells, one per (task, method, condition), in that order.
pub fn summarise_scenario(result: &crate::scenario::ScenarioResult) -> Vec<Cell> {
    let mut cells: Vec<Cell> = result
        .conditions
        .iter()
        .flat_map(|c| {
            let trials: Vec<TrialResult> = c.trials.iter().map(|t| t.result.clone()).collect();
            summarise(&trials, &c.condition)
        })
        .collect();
    cells.sort_by_key(|c| (c.task, c.method));
    cells
}

/// Summarises trial results into cells, one per (task, method) for the given condition.
pub(crate) fn summarise(results: &[TrialResult], condition: &str) -> Vec<Cell> {
    let mut groups: BTreeMap<(Task, Method), Vec<&TrialResult>> = BTreeMap::new();
    for r in results {
        groups.entry((r.task, r.method)).or_default().push(r);
    }
    groups
        .into_iter()
        .map(|((task, method), rs)| {
            let scored: Vec<_> = rs.iter().filter_map(|r| r.outcome.as_ref()).collect();
            let mut values: BTreeMap<String, Vec<f64>> = BTreeMap::new();
            for o in &scored {
                for (k, v) in &o.metrics {
                    if v.is_finite() {
                        values.entry(k.clone()).or_default().push(*v);
                    }
                }
            }
            let metrics = values.into_iter().map(|(k, v)| (k, mean_sd(&v))).collect();
            Cell {
                task,
                method,
                condition: condition.to_string(),
                trials: rs.len(),
                aborted: rs.iter().filter(|r| r.outcome.is_none()).count(),
                success_rate: scored.iter().filter(|o| o.success).count() as f64 / rs.len().max(1) as f64,
                metrics,
            }
        })
        .collect()
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// The figure of each task that the paper reports, by metric name, for the table's headline column.
pub fn headline(task: Task) -> &'static [&'static str] {
    match task {
        Task::Knocking => &["contact_error_mm", "strike_direction_error_deg"],
        Task::Stirring => &["circles", "min_wall_clearance_mm"],
        Task::Pushing => &["translation_error_cm", "yaw_error_deg"],
        Task::Scooping => &["rating", "cavity_offset_mm"],
        Task::Cutting => &["cut_pct", "min_edge_height_mm"],
        Task::Writing => &["mean_deviation_mm", "max_deviation_mm"],
        Task::ScrewDriving => &["axis_error_deg", "roll_error_deg", "lateral_offset_mm", "depth_error_mm"],
    }
}

/// The cells as a Markdown table: success rate (aborted trials counted as failures), aborts, the success rate of the
/// executed trials (aborted ones left out, as the paper reports them), and the task's headline figures as mean (SD).
pub fn table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| task | method | condition | success | aborted | success, aborted left out | figures, mean (SD) |\n\
         |---|---|---|---:|---:|---:|---|\n",
    );
    for c in cells {
        let figures: Vec<String> = headline(c.task)
            .iter()
            .filter_map(|name| c.metrics.get(*name).map(|(m, sd)| format!("{name} {m:.2} ({sd:.2})")))
            .collect();
        let executed = c.success_rate_executed().map_or_else(|| "–".to_string(), |r| format!("{:.0}%", 100.0 * r));
        out.push_str(&format!(
            "| {} | {:?} | {} | {:.0}% | {}/{} | {executed} | {} |\n",
            c.task,
            c.method,
            c.condition,
            100.0 * c.success_rate,
            c.aborted,
            c.trials,
            figures.join(", ")
        ));
    }
    out
}

/// Golden values: the cells of a reviewed run of one scenario (`fixtures/golden/<scenario>.ron`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Golden {
    /// Format version ([`GOLDEN_VERSION`]).
    pub version: u32,
    /// The scenario's name.
    pub scenario: String,
    /// Trials per cell of the run.
    pub trials: usize,
    /// The cells.
    pub cells: Vec<Cell>,
}

/// How far a figure may move from its golden value before the scenario fails.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    /// Absolute slack of a success rate (share). Default 0.1 (one trial in ten).
    pub success_rate: f64,
    /// Relative slack of a metric's mean. Default 0.1.
    pub relative: f64,
    /// Absolute slack of a metric's mean, in its own unit, added to the relative one. Default 0.5.
    pub absolute: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self { success_rate: 0.1, relative: 0.1, absolute: 0.5 }
    }
}

/// Every figure of `cells` that left its golden band, as a line for people; empty when all agree. A cell or a
/// figure missing on either side is a difference too.
pub fn compare(cells: &[Cell], golden: &Golden, tol: &Tolerance) -> Vec<String> {
    let key = |c: &Cell| (c.task, c.method, c.condition.clone());
    let gold: BTreeMap<_, &Cell> = golden.cells.iter().map(|c| (key(c), c)).collect();
    let now: BTreeMap<_, &Cell> = cells.iter().map(|c| (key(c), c)).collect();
    let mut out = Vec::new();
    for (k, g) in &gold {
        let Some(c) = now.get(k) else {
            out.push(format!("{} {:?} {}: in the golden file but not run", k.0, k.1, k.2));
            continue;
        };
        if (c.success_rate - g.success_rate).abs() > tol.success_rate + 1e-12 {
            out.push(format!("{} {:?} {}: success {:.2}, golden {:.2}", k.0, k.1, k.2, c.success_rate, g.success_rate));
        }
        if c.aborted != g.aborted {
            out.push(format!("{} {:?} {}: {} aborted, golden {}", k.0, k.1, k.2, c.aborted, g.aborted));
        }
        for (name, (gm, _)) in &g.metrics {
            match c.metrics.get(name) {
                None => out.push(format!("{} {:?} {}: {name} missing", k.0, k.1, k.2)),
                Some((m, _)) if (m - gm).abs() > tol.relative * gm.abs() + tol.absolute => {
                    out.push(format!("{} {:?} {}: {name} {m:.3}, golden {gm:.3}", k.0, k.1, k.2))
                }
                _ => {}
            }
        }
    }
    for k in now.keys() {
        if !gold.contains_key(k) {
            out.push(format!("{} {:?} {}: run but not in the golden file", k.0, k.1, k.2));
        }
    }
    out
}

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A figure failed.
    #[error("figure {name}: {source}")]
    Plot {
        /// The figure's file stem.
        name: String,
        /// Why.
        #[source]
        source: crate::plot::PlotError,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// What [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `report.md`.
    pub markdown: PathBuf,
    /// Every figure, PNG and SVG.
    pub figures: Vec<crate::plot::Written>,
}

/// How each study's section is introduced, and the shape of the paper's figure it reproduces.
fn study_intro(study: Study) -> (&'static str, &'static str, &'static str) {
    match study {
        Study::Star1 => (
            "Star 1: new configurations and grasps",
            "The source tool and manipulandum of each task at new start and goal poses, held with grasps that differ \
             from the demonstrations' (paper 3.1). The bars are in the shape of the paper's Figure 7: success rate \
             and the task's headline figure, mean ± SD over the trials, TRI-STAR against the baseline (a random \
             demonstration's end-effector path replayed).",
            "fig7",
        ),
        Study::Star2 => (
            "Star 2: substitute tools and manipulanda",
            "Each task with substitute tool/manipulandum pairs it was never shown (paper 3.2), through the three-step \
             alignment; the baseline takes a random contact area and contact pose on the substitutes. The bars are in \
             the shape of the paper's Figure 10, the contact maps in that of its Figure 9 (grey: the samples; blue: \
             the substitute's action part; red: the contact area, learned on the source and mapped onto the \
             substitute).",
            "fig10",
        ),
        Study::Star3 => (
            "Star 3: other arms",
            "The skills learned once from the UR5e demonstrations, run on other arms with no retraining (paper 3.3). \
             The bars are in the shape of the paper's Figure 11; the UR5e's come from the Star 1 run when it was \
             run too (TRI-STAR only, the Star 3 tasks).",
            "fig11",
        ),
        Study::Scan => ("Tool scanning", "Scan scenarios (see the section on tool scanning).", "scan"),
        Study::Noise => (
            "Noise sweep: depth noise and grasp perception error",
            "Star 1's tasks (source objects, new configurations and grasps, the UR5e, TRI-STAR only) under growing \
             depth noise σ of the two simulated sensors, and, on exact depths, a growing error in the planner's \
             belief about the tool's pose in the gripper (a translation and a rotation of the given size in a random \
             direction, per trial; the tool is held at the true grasp). `noise 0 mm` runs the sensor pipeline on \
             exact depths, so it shows registration's own error. The bars: success rate and the task's first \
             headline figure, mean ± SD over the trials.",
            "noise",
        ),
    }
}

/// The noise sweep's figures: `(stem suffix, caption, cells)`, the depth-noise conditions (no grasp error) and the
/// grasp-error conditions (with the exact-depth cell as their zero), each cell's condition shortened for the axis.
fn noise_panels(cells: &[Cell]) -> Vec<(&'static str, &'static str, Vec<Cell>)> {
    let depth: Vec<Cell> = cells
        .iter()
        .filter(|c| !c.condition.contains("grasp"))
        .map(|c| Cell { condition: c.condition.replace("noise ", "σ "), ..c.clone() })
        .collect();
    let grasp: Vec<Cell> = cells
        .iter()
        .filter(|c| c.condition == "noise 0 mm" || c.condition.starts_with("noise 0 mm, grasp"))
        .map(|c| {
            let label = c.condition.strip_prefix("noise 0 mm, ").map_or("grasp 0", |g| g);
            Cell { condition: label.to_string(), ..c.clone() }
        })
        .collect();
    vec![
        ("depth", "success and headline figure per task against the depth noise σ", depth),
        ("grasp", "success and headline figure per task against the grasp perception error (exact depths)", grasp),
    ]
}

/// The label of a scenario's results within its study's figure: empty for Star 1 (the groups are the perception
/// conditions), the substitute pair for Star 2, the arm for Star 3.
fn entry_label(r: &ScenarioResult) -> String {
    match r.scenario.study {
        Study::Star1 => String::new(),
        Study::Star2 => r.scenario.objects_label(),
        Study::Star3 => r.scenario.robot.label(),
        // scan scenarios have no trials; their section is `crate::scanning::study::scan_section`
        Study::Scan => r.scenario.name.clone(),
        Study::Noise => String::new(),
    }
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Counts of equal strings, most frequent first, as `3× why; 1× other`.
fn tally<'a>(items: impl Iterator<Item = &'a str>, max_len: usize) -> String {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for s in items {
        let short: String = if s.chars().count() > max_len {
            s.chars().take(max_len).chain("…".chars()).collect()
        } else {
            s.to_string()
        };
        *counts.entry(short).or_default() += 1;
    }
    let mut v: Vec<(String, usize)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v.into_iter().map(|(s, n)| format!("{n}× {}", md_escape(&s))).collect::<Vec<_>>().join("; ")
}

/// The Star 3 table of how trials were executed: per arm, task and method, the trials executed fully, partly
/// (some component cut short) or aborted ([`TrialResult::execution`]), with the reasons.
pub(crate) fn execution_table(results: &[&ScenarioResult]) -> String {
    let mut out = String::from(
        "| arm | task | method | full | partial | aborted | why (partial: components cut; aborted: reason) |\n\
         |---|---|---|---:|---:|---:|---|\n",
    );
    for r in results {
        let mut groups: BTreeMap<(Task, Method), Vec<&TrialResult>> = BTreeMap::new();
        for c in &r.conditions {
            for t in &c.trials {
                groups.entry((c.task, t.result.method)).or_default().push(&t.result);
            }
        }
        for ((task, method), trials) in groups {
            let count = |e: &str| trials.iter().filter(|t| t.execution() == e).count();
            let cut = tally(
                trials
                    .iter()
                    .filter(|t| t.execution() == "partial")
                    .flat_map(|t| t.cut.iter())
                    .map(|c| c.split(':').next().unwrap_or(c.as_str())),
                40,
            );
            let aborted = tally(trials.iter().filter_map(|t| t.aborted.as_deref()), 120);
            let why: Vec<String> = [("cut", cut), ("aborted", aborted)]
                .into_iter()
                .filter(|(_, s)| !s.is_empty())
                .map(|(k, s)| format!("{k}: {s}"))
                .collect();
            out.push_str(&format!(
                "| {} | {task} | {method:?} | {} | {} | {} | {} |\n",
                r.scenario.robot.label(),
                count("full"),
                count("partial"),
                count("aborted"),
                why.join("<br>")
            ));
        }
    }
    out
}

/// The records of one task's trials with one method, in scenario, condition and trial order.
fn records<'a>(
    r: &'a ScenarioResult,
    task: Task,
    method: Method,
) -> impl Iterator<Item = &'a crate::scenario::TrialRecord> + 'a {
    r.conditions
        .iter()
        .filter(move |c| c.task == task)
        .flat_map(|c| c.trials.iter())
        .filter(move |t| t.result.method == method)
        .map(|t| &t.record)
}

/// The tool tip of a record's tool (its sidecar's `tip`), or the tool frame's origin.
fn tip_of(result: &ScenarioResult, record: &crate::scenario::TrialRecord) -> nalgebra::Point3<f64> {
    record
        .objects
        .iter()
        .find(|o| o.role == "tool")
        .and_then(|o| result.tool_tips.get(&o.id).copied())
        .unwrap_or_else(nalgebra::Point3::origin)
}

/// Up to this many trials appear in a letters or push-paths figure.
pub(crate) const MAX_PATH_PANELS: usize = 10;

/// Writes `dir/report.md` with a section per study (Star 1, Star 2, Star 3: its figures, the table of each of its
/// scenarios, and for Star 3 the execution counts), and the figures beside it as PNG and SVG:
/// `fig7_star1`/`fig10_star2`/`fig11_star3` (bars), `letters_<study>` (the letters "R" of TRI-STAR's writing
/// trials; for Star 3 the first trial of each arm), `push_<study>` (TRI-STAR's pushes) and `fig9_<task>` (Star 2
/// contact maps). `preamble` goes under the title (timings, golden-value verdicts). A study that was not run gets
/// a line saying so.
pub fn write_report(dir: &Path, results: &[ScenarioResult], preamble: &str) -> Result<ReportFiles, ReportError> {
    use crate::plot::{
        ContactFigure, Figure, LetterFigure, PlotError, PushFigure, letter_trace, push_path, study_bars,
    };
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let mut figures = Vec::new();
    let mut md = format!("# tristar scenarios\n\n{}\n", preamble.trim_end());
    let mut figure = |md: &mut String,
                      name: &str,
                      caption: &str,
                      f: &dyn Fn(&Path) -> Result<crate::plot::Written, PlotError>|
     -> Result<(), ReportError> {
        match f(&dir.join(name)) {
            Ok(w) => {
                md.push_str(&format!("\n![{caption}]({name}.png)\n\n*{caption}* ([SVG]({name}.svg))\n"));
                figures.push(w);
                Ok(())
            }
            Err(PlotError::Empty(_)) => Ok(()),
            Err(source) => Err(ReportError::Plot { name: name.to_string(), source }),
        }
    };
    for study in [Study::Star1, Study::Star2, Study::Star3, Study::Noise] {
        let (heading, intro, fig) = study_intro(study);
        let runs: Vec<&ScenarioResult> = results.iter().filter(|r| r.scenario.study == study).collect();
        let tag = format!("{study:?}").to_lowercase();
        md.push_str(&format!("\n## {heading}\n\n"));
        if runs.is_empty() {
            md.push_str(&format!("Not run in this invocation (`cargo xtask scenarios --only {tag}` runs it).\n"));
            continue;
        }
        md.push_str(intro);
        md.push('\n');
        let entries: Vec<(String, Vec<Cell>)> = runs.iter().map(|r| (entry_label(r), summarise_scenario(r))).collect();
        if study == Study::Noise {
            for (r, (_, cells)) in runs.iter().zip(&entries) {
                for (suffix, caption, panel_cells) in noise_panels(cells) {
                    let bars = study_bars(&format!("{}: {caption}", r.scenario.name), &[(String::new(), panel_cells)]);
                    figure(&mut md, &format!("{fig}_{}_{suffix}", r.scenario.name), caption, &|p| bars.write(p))?;
                }
                md.push_str(&format!(
                    "\n### {} ({} trials per cell, {}, {})\n\n{}\n\n{}",
                    r.scenario.name,
                    r.scenario.trials,
                    r.scenario.robot.label(),
                    r.scenario.objects.label(),
                    r.scenario.description,
                    table(cells)
                ));
            }
            continue;
        }
        // Star 3 compares arms: the arms of Star 1 runs (the UR5e the skills were taught on) join its figures, with
        // TRI-STAR's cells of the Star 3 tasks.
        let mut arms: Vec<&ScenarioResult> = runs.clone();
        let mut bar_entries = entries.clone();
        if study == Study::Star3 {
            let tasks: Vec<Task> = runs.iter().flat_map(|r| r.scenario.tasks.iter().copied()).collect();
            for r in results.iter().filter(|r| r.scenario.study == Study::Star1) {
                if runs.iter().any(|s| s.scenario.robot == r.scenario.robot) {
                    continue;
                }
                let cells: Vec<Cell> = summarise_scenario(r)
                    .into_iter()
                    .filter(|c| c.method == Method::TriStar && tasks.contains(&c.task))
                    .collect();
                bar_entries.insert(0, (format!("{} (Star 1)", r.scenario.robot.label()), cells));
                arms.insert(0, r);
            }
        }
        let bars = study_bars(&format!("{heading} (mean ± SD)"), &bar_entries);
        figure(&mut md, &format!("{fig}_{tag}"), &format!("{heading}: success and headline figure per task"), &|p| {
            bars.write(p)
        })?;

        // The letters "R": every TRI-STAR writing trial (Star 1, 2), or the first one of each arm (Star 3).
        let mut letters = Vec::new();
        for r in &arms {
            let recs: Vec<_> = records(r, Task::Writing, Method::TriStar).collect();
            let take = if study == Study::Star3 { 1 } else { MAX_PATH_PANELS };
            for rec in recs.into_iter().take(take) {
                let label = if study == Study::Star3 {
                    format!("{} (trial {})", rec.robot.name, rec.index)
                } else {
                    format!("trial {} ({})", rec.index, rec.condition)
                };
                letters.extend(letter_trace(rec, &tip_of(r, rec), &label));
            }
        }
        letters.truncate(if study == Study::Star3 { usize::MAX } else { MAX_PATH_PANELS });
        let lf = LetterFigure {
            title: format!("{heading}: the letter \"R\", tool tip in the letter's frame"),
            traces: letters,
            columns: 5,
        };
        figure(
            &mut md,
            &format!("letters_{tag}"),
            "The letters \"R\" written (grey: asked; blue: the tip on the board)",
            &|p| lf.write(p),
        )?;

        let mut pushes = Vec::new();
        for r in &runs {
            for rec in records(r, Task::Pushing, Method::TriStar) {
                let label = format!("{} trial {} ({})", entry_label(r), rec.index, rec.condition);
                pushes.extend(push_path(rec, &tip_of(r, rec), label.trim()));
            }
        }
        pushes.truncate(MAX_PATH_PANELS);
        let pf = PushFigure { title: format!("{heading}: pushes seen from above"), paths: pushes, columns: 5 };
        figure(
            &mut md,
            &format!("push_{tag}"),
            "Pushes: the manipulandum's start and goal and the tool tip's path",
            &|p| pf.write(p),
        )?;

        if study == Study::Star2 {
            let maps: Vec<crate::plot::ContactMap> = runs.iter().flat_map(|r| r.contact_maps.iter().cloned()).collect();
            for task in Task::ALL {
                let cf = ContactFigure::of_task(task, &maps);
                figure(
                    &mut md,
                    &format!("fig9_{task}"),
                    &format!("{task}: contact areas on the source and substitutes"),
                    &|p| cf.write(p),
                )?;
            }
        }
        if study == Study::Star3 {
            md.push_str("\n### How the trials were executed\n\n");
            md.push_str(&execution_table(&runs));
        }
        for (r, (_, cells)) in runs.iter().zip(&entries) {
            md.push_str(&format!(
                "\n### {} ({} trials per cell, {}, {})\n\n{}\n\n{}",
                r.scenario.name,
                r.scenario.trials,
                r.scenario.robot.label(),
                r.scenario.objects_label(),
                r.scenario.description,
                table(cells)
            ));
        }
    }
    let markdown = dir.join("report.md");
    std::fs::write(&markdown, md).map_err(|source| ReportError::Io { path: markdown.clone(), source })?;
    Ok(ReportFiles { markdown, figures })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::Outcome;

    fn result(task: Task, success: bool, err: Option<f64>) -> TrialResult {
        TrialResult {
            task,
            method: Method::TriStar,
            index: 0,
            candidates: 1,
            aborted: err.is_none().then(|| "no".to_string()),
            cut: vec![],
            outcome: err.map(|e| Outcome { success, metrics: [("translation_error_cm".to_string(), e)].into() }),
        }
    }

    #[test]
    fn summaries_and_golden_comparison() {
        let rs = vec![
            result(Task::Pushing, true, Some(1.0)),
            result(Task::Pushing, true, Some(3.0)),
            result(Task::Pushing, false, None),
        ];
        let cells = summarise(&rs, "perfect");
        assert_eq!(cells.len(), 1);
        let c = &cells[0];
        assert_eq!((c.trials, c.aborted), (3, 1));
        assert!((c.success_rate - 2.0 / 3.0).abs() < 1e-12);
        let (m, sd) = c.metrics["translation_error_cm"];
        assert!((m - 2.0).abs() < 1e-12 && (sd - 2f64.sqrt()).abs() < 1e-12);
        let golden = Golden { version: GOLDEN_VERSION, scenario: "test".into(), trials: 3, cells: cells.clone() };
        assert!(compare(&cells, &golden, &Tolerance::default()).is_empty());
        let mut worse = cells.clone();
        worse[0].metrics.insert("translation_error_cm".to_string(), (4.0, 0.0));
        let diff = compare(&worse, &golden, &Tolerance::default());
        assert_eq!(diff.len(), 1, "{diff:?}");
        assert!(table(&cells).contains("translation_error_cm 2.00 (1.41)"));
        // aborted trials both ways: failures (2 of 3), or left out (2 of the 2 executed)
        assert_eq!(c.success_rate_executed(), Some(1.0));
        assert!(table(&cells).contains("| 67% | 1/3 | 100% |"), "{}", table(&cells));
        let all_aborted = Cell { aborted: 3, success_rate: 0.0, ..c.clone() };
        assert_eq!(all_aborted.success_rate_executed(), None);
        assert!(table(&[all_aborted]).contains("| 0% | 3/3 | – |"));
    }

    #[test]
    fn the_report_has_a_section_per_study_figures_and_execution_counts() {
        use crate::plot::testing;
        use crate::scenario::{ConditionResult, Scenario, TrialRun};
        let scenario = |name: &str, study: &str, robot: &str| {
            let text = format!(
                "(version: 1, name: \"{name}\", study: {study}, tasks: [pushing], robot: shipped(\"{robot}\"), \
                 trials: 2, seed: 1)"
            );
            Scenario::from_ron_str(&text, Path::new("test.ron")).unwrap()
        };
        let tips: Vec<nalgebra::Point3<f64>> =
            (0..10).map(|i| nalgebra::Point3::new(-0.02 + 0.01 * i as f64, 0.0, 0.01)).collect();
        let trial = |index: usize, method: Method, aborted: Option<&str>, cut: Vec<String>| {
            let mut record = testing::record(Task::Pushing, &tips, None);
            record.index = index;
            record.method = method;
            let outcome = aborted.is_none().then(|| crate::evaluate::Outcome {
                success: index == 0,
                metrics: [("translation_error_cm".to_string(), 1.0 + index as f64)].into(),
            });
            record.outcome.clone_from(&outcome);
            let result = TrialResult {
                task: Task::Pushing,
                method,
                index,
                candidates: 1,
                aborted: aborted.map(str::to_string),
                cut,
                outcome,
            };
            TrialRun { result, record }
        };
        let result = |s: Scenario, trials: Vec<TrialRun>| ScenarioResult {
            scenario: s,
            conditions: vec![ConditionResult { task: Task::Pushing, condition: "perfect".into(), trials }],
            contact_maps: Vec::new(),
            tool_tips: Default::default(),
        };
        let results = vec![
            result(
                scenario("star1", "star1", "ur5e"),
                vec![trial(0, Method::TriStar, None, vec![]), trial(1, Method::Baseline, None, vec![])],
            ),
            result(
                scenario("star3_youbot", "star3", "youbot_arm"),
                vec![
                    trial(0, Method::TriStar, None, vec!["Preparation: 3 of 20 waypoints".into()]),
                    trial(1, Method::TriStar, Some("no candidate's functional component can be executed"), vec![]),
                ],
            ),
        ];
        let dir = testing::dir("report");
        let files = write_report(&dir, &results, "preamble line").unwrap();
        let md = std::fs::read_to_string(&files.markdown).unwrap();
        let sections: Vec<&str> = md.lines().filter(|l| l.starts_with("## ")).collect();
        assert_eq!(sections.len(), 4, "{sections:?}");
        assert!(md.contains("Not run in this invocation (`cargo xtask scenarios --only noise`"));
        assert!(md.contains("preamble line"));
        assert!(md.contains("Not run in this invocation (`cargo xtask scenarios --only star2`"));
        assert!(md.contains("![") && md.contains("(fig7_star1.png)") && md.contains("(fig11_star3.png)"));
        assert!(md.contains("(push_star1.png)"));
        // Every embedded image exists, and nothing is embedded that was not written.
        for w in &files.figures {
            testing::assert_valid(w);
            let name = w.png.file_name().unwrap().to_string_lossy().into_owned();
            assert!(md.contains(&format!("({name})")), "{name} is not in the report");
        }
        // No writing trials: no letters figure.
        assert!(!md.contains("letters_") && !dir.join("letters_star1.png").exists());
        // Star 3: one partial and one aborted trial of TRI-STAR on the youBot, with the reasons.
        let row = md.lines().find(|l| l.starts_with("| youbot_arm | pushing | TriStar |")).unwrap();
        assert!(row.contains("| 0 | 1 | 1 |"), "{row}");
        assert!(row.contains("cut: 1× Preparation") && row.contains("aborted: 1× no candidate"), "{row}");
        assert!(md.contains("### star3_youbot (2 trials per cell, youbot_arm, source)"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
