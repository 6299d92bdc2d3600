//! Scenario results summarised in the shape of the paper's tables (mean and SD per cell), and compared against
//! golden values.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::scenario::{Method, TrialResult};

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
pub fn summarise(results: &[TrialResult], condition: &str) -> Vec<Cell> {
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

/// The cells as a Markdown table: success rate, aborts, and the task's headline figures as mean (SD).
pub fn table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| task | method | condition | success | aborted | figures, mean (SD) |\n|---|---|---|---:|---:|---|\n",
    );
    for c in cells {
        let figures: Vec<String> = headline(c.task)
            .iter()
            .filter_map(|name| c.metrics.get(*name).map(|(m, sd)| format!("{name} {m:.2} ({sd:.2})")))
            .collect();
        out.push_str(&format!(
            "| {} | {:?} | {} | {:.0}% | {}/{} | {} |\n",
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
    }
}
