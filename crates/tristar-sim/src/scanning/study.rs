//! Tool scanning as a regression scenario (paper 2.1.3): a scenario file with `study: scan` scans every tool of
//! [`ScanSettings::tools`] (or every shipped tool) `trials` times and measures each scan against the tool's true
//! mesh. [`run_scan_scenario`] runs it, [`ScanGolden`] and [`compare_scans`] check it against
//! `fixtures/golden/<name>.ron`, and [`scan_section`] writes its part of the report: the per-tool table, the bar
//! figure of Chamfer and Hausdorff distances, and what scanning costs Star 2 (a scenario run with
//! `tool_models: scanned` beside the same scenario with the true models).

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ScanError, ScanParams, ScanReport, scan_object_cached, shipped_tool_names};
use crate::Shipped;
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel, Figure, PlotError, Written};
use crate::report::{Cell, ReportError, headline, summarise_scenario};
use crate::scenario::{Scenario, ScenarioResult, Study, ToolModels};
use crate::sensor::DepthNoise;
use crate::world::SceneObject;

/// How a scenario scans tools (the `scan` field of a scenario file). Every field has a default; the rest of
/// [`ScanParams`] keeps its defaults, and the seed is the scenario's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScanSettings {
    /// The shipped tools a scan scenario scans, by name; empty: every tool of `models/objects/`.
    pub tools: Vec<String>,
    /// Views per scan over one wrist turn (default 24).
    pub views: usize,
    /// Pixel decimation of the sensor (default 2).
    pub decimation: u32,
    /// Standard deviation of the depth noise, m (default 0.001).
    pub noise: f64,
    /// Area-uniform samples per surface for the Chamfer and Hausdorff distances (default 20,000).
    pub metric_samples: usize,
}

impl Default for ScanSettings {
    fn default() -> Self {
        let p = ScanParams::default();
        Self {
            tools: Vec::new(),
            views: p.views,
            decimation: p.decimation,
            noise: p.noise.sigma,
            metric_samples: p.metric_samples,
        }
    }
}

impl ScanSettings {
    /// The scan's parameters with `seed`.
    pub fn params(&self, seed: u64) -> ScanParams {
        ScanParams {
            views: self.views,
            decimation: self.decimation,
            noise: DepthNoise::gaussian(self.noise),
            metric_samples: self.metric_samples,
            seed,
            ..ScanParams::default()
        }
    }

    /// Checks the ranges (the message names the field).
    pub fn validate(&self) -> Result<(), String> {
        self.params(0).validate().map_err(|e| e.to_string())?;
        if let Some(t) = self.tools.iter().find(|t| t.is_empty() || t.contains(['/', '\\'])) {
            return Err(format!("tools: `{t}` is not the name of an object of models/objects"));
        }
        Ok(())
    }
}

/// The scans of one tool in a scan scenario: mean and SD over its scans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolScan {
    /// The tool.
    pub tool: String,
    /// Scans made (the scenario's `trials`).
    pub scans: usize,
    /// Chamfer distance to the true mesh, mm: mean and SD.
    pub chamfer_mm: (f64, f64),
    /// Hausdorff distance to the true mesh, mm: mean and SD.
    pub hausdorff_mm: (f64, f64),
    /// Volume of the scanned mesh over the true one: mean and SD.
    pub volume_ratio: (f64, f64),
    /// Scans whose mesh came out closed.
    pub closed: usize,
}

/// What a scan scenario gave.
#[derive(Debug, Clone)]
pub struct ScanScenarioResult {
    /// The scenario as run.
    pub scenario: Scenario,
    /// Per tool, in name order.
    pub tools: Vec<ToolScan>,
    /// Every scan, per tool in the order of `tools`, then by seed.
    pub reports: Vec<Vec<std::sync::Arc<ScanReport>>>,
}

impl ScanScenarioResult {
    /// The median over the tools of the mean Chamfer and of the mean Hausdorff distance, mm.
    pub fn medians(&self) -> (f64, f64) {
        let med = |f: &dyn Fn(&ToolScan) -> f64| {
            let mut v: Vec<f64> = self.tools.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            match v.len() {
                0 => f64::NAN,
                n if n % 2 == 1 => v[n / 2],
                n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
            }
        };
        (med(&|t| t.chamfer_mm.0), med(&|t| t.hausdorff_mm.0))
    }
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// The tools a scan scenario scans: its `scan.tools`, or every tool of `shipped`.
pub fn scenario_tools(shipped: &Shipped, scenario: &Scenario) -> Result<Vec<String>, ScanError> {
    if scenario.scan.tools.is_empty() { shipped_tool_names(shipped) } else { Ok(scenario.scan.tools.clone()) }
}

/// Runs a scan scenario: every (tool, scan) on rayon's pool, through [`scan_object_cached`] (so a Star 2 scenario
/// with `tool_models: scanned` in the same run reuses the scans of equal settings and seed). `on_scan` is called
/// as each scan finishes, from any thread. The result is the same for any number of threads.
pub fn run_scan_scenario(
    shipped: &Shipped,
    scenario: &Scenario,
    on_scan: &(dyn Fn(&ScanReport) + Sync),
) -> Result<ScanScenarioResult, ScanError> {
    if scenario.study != Study::Scan {
        return Err(ScanError::InvalidParameter {
            name: "study",
            message: format!("{}: not a scan scenario (study: {:?})", scenario.name, scenario.study),
        });
    }
    let tools = scenario_tools(shipped, scenario)?;
    let objects: Vec<SceneObject> = tools.iter().map(|t| shipped.object(t)).collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, u64)> =
        (0..tools.len()).flat_map(|t| (0..scenario.trials as u64).map(move |i| (t, i))).collect();
    let done: Vec<std::sync::Arc<ScanReport>> = jobs
        .par_iter()
        .map(|&(t, i)| {
            let r = scan_object_cached(&objects[t], &scenario.scan.params(scenario.seed.wrapping_add(i)))?;
            on_scan(&r);
            Ok(r)
        })
        .collect::<Result<_, ScanError>>()?;
    let reports: Vec<Vec<_>> = done.chunks(scenario.trials.max(1)).map(<[_]>::to_vec).collect();
    let summaries = tools
        .iter()
        .zip(&reports)
        .map(|(name, rs)| {
            let of = |f: &dyn Fn(&ScanReport) -> f64| mean_sd(&rs.iter().map(|r| f(r)).collect::<Vec<_>>());
            ToolScan {
                tool: name.clone(),
                scans: rs.len(),
                chamfer_mm: of(&|r| r.chamfer_mm),
                hausdorff_mm: of(&|r| r.hausdorff_mm),
                volume_ratio: of(&|r| r.volume_ratio),
                closed: rs.iter().filter(|r| r.closed).count(),
            }
        })
        .collect();
    Ok(ScanScenarioResult { scenario: scenario.clone(), tools: summaries, reports })
}

/// The version of the scan golden-file format.
pub const SCAN_GOLDEN_VERSION: u32 = 1;

/// Golden values of a scan scenario (`fixtures/golden/<name>.ron`): the per-tool figures of a reviewed run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanGolden {
    /// Format version ([`SCAN_GOLDEN_VERSION`]).
    pub version: u32,
    /// The scenario's name.
    pub scenario: String,
    /// Scans per tool of the run.
    pub trials: usize,
    /// Per tool.
    pub tools: Vec<ToolScan>,
}

impl ScanGolden {
    /// The golden values of a run.
    pub fn of(result: &ScanScenarioResult) -> Self {
        Self {
            version: SCAN_GOLDEN_VERSION,
            scenario: result.scenario.name.clone(),
            trials: result.scenario.trials,
            tools: result.tools.clone(),
        }
    }
}

/// How far a scan's figures may move from their golden values. A scan is bit-for-bit repeatable on one machine;
/// the band is for other machines and for small changes of the pipeline, wide enough for a RANSAC draw that lands
/// a little differently and narrow enough to catch a scan that breaks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScanTolerance {
    /// Relative slack of every mean (default 0.1).
    pub relative: f64,
    /// Absolute slack of the Chamfer distance, mm (default 0.1).
    pub chamfer_mm: f64,
    /// Absolute slack of the Hausdorff distance, mm (default 1.0).
    pub hausdorff_mm: f64,
    /// Absolute slack of the volume ratio (default 0.05).
    pub volume_ratio: f64,
}

impl Default for ScanTolerance {
    fn default() -> Self {
        Self { relative: 0.1, chamfer_mm: 0.1, hausdorff_mm: 1.0, volume_ratio: 0.05 }
    }
}

/// Every figure of `tools` that left its golden band, as a line for people; empty when all agree. A tool missing
/// on either side, or a different count of closed meshes, is a difference too.
pub fn compare_scans(tools: &[ToolScan], golden: &ScanGolden, tol: &ScanTolerance) -> Vec<String> {
    let now: BTreeMap<&str, &ToolScan> = tools.iter().map(|t| (t.tool.as_str(), t)).collect();
    let gold: BTreeMap<&str, &ToolScan> = golden.tools.iter().map(|t| (t.tool.as_str(), t)).collect();
    let mut out = Vec::new();
    for (name, g) in &gold {
        let Some(t) = now.get(name) else {
            out.push(format!("{name}: in the golden file but not scanned"));
            continue;
        };
        for (what, m, gm, abs) in [
            ("chamfer_mm", t.chamfer_mm.0, g.chamfer_mm.0, tol.chamfer_mm),
            ("hausdorff_mm", t.hausdorff_mm.0, g.hausdorff_mm.0, tol.hausdorff_mm),
            ("volume_ratio", t.volume_ratio.0, g.volume_ratio.0, tol.volume_ratio),
        ] {
            let within = (m - gm).abs() <= tol.relative * gm.abs() + abs;
            // a NaN on either side is never within
            if !within || m.is_nan() || gm.is_nan() {
                out.push(format!("{name}: {what} {m:.3}, golden {gm:.3}"));
            }
        }
        if t.closed != g.closed || t.scans != g.scans {
            out.push(format!("{name}: {} of {} closed, golden {} of {}", t.closed, t.scans, g.closed, g.scans));
        }
    }
    for name in now.keys() {
        if !gold.contains_key(name) {
            out.push(format!("{name}: scanned but not in the golden file"));
        }
    }
    out
}

/// The per-tool table in Markdown: Chamfer, Hausdorff and volume ratio, mean (SD), closed meshes; and for one scan
/// per tool the two one-way mean distances and the registration's error.
pub fn scan_table(result: &ScanScenarioResult) -> String {
    let mut out = String::from(
        "| tool | Chamfer mm | Hausdorff mm | scan→true mm | true→scan mm | volume ratio | closed | \
         registration error (° / mm) |\n|---|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for (t, rs) in result.tools.iter().zip(&result.reports) {
        let one_way = |f: &dyn Fn(&ScanReport) -> f64| mean_sd(&rs.iter().map(|r| f(r)).collect::<Vec<_>>()).0;
        let reg: Vec<String> =
            rs.iter().map(|r| format!("{:.1} / {:.1}", r.registration_error.0, r.registration_error.1)).collect();
        out.push_str(&format!(
            "| {} | {:.2} ({:.2}) | {:.1} ({:.1}) | {:.2} | {:.2} | {:.3} | {}/{} | {} |\n",
            t.tool,
            t.chamfer_mm.0,
            t.chamfer_mm.1,
            t.hausdorff_mm.0,
            t.hausdorff_mm.1,
            one_way(&|r| r.scan_to_true_mm),
            one_way(&|r| r.true_to_scan_mm),
            t.volume_ratio.0,
            t.closed,
            t.scans,
            reg.join("; ")
        ));
    }
    let (c, h) = result.medians();
    out.push_str(&format!("| **median** | {c:.2} | {h:.1} | | | | | |\n"));
    out
}

/// Tools per panel of the scan figure (their names must fit under the bars).
const TOOLS_PER_PANEL: usize = 5;

/// The scan figure: per group of tools two panels, the Chamfer and the Hausdorff distance (mm, mean ± SD).
pub(crate) fn scan_figure(result: &ScanScenarioResult) -> BarFigure {
    let mut panels = Vec::new();
    let chunks: Vec<&[ToolScan]> = result.tools.chunks(TOOLS_PER_PANEL).collect();
    for (i, chunk) in chunks.iter().enumerate() {
        for (name, f) in [
            ("Chamfer", (|t: &ToolScan| t.chamfer_mm) as fn(&ToolScan) -> (f64, f64)),
            ("Hausdorff", |t: &ToolScan| t.hausdorff_mm),
        ] {
            panels.push(BarPanel {
                title: format!("{name} distance ({} of {})", i + 1, chunks.len()),
                y_label: format!("{name} (mm)"),
                series: vec![name.to_string()],
                groups: chunk
                    .iter()
                    .map(|t| {
                        let (mean, sd) = f(t);
                        BarGroup { label: t.tool.replace('_', " "), bars: vec![Some(Bar { mean, sd })] }
                    })
                    .collect(),
                y_range: None,
            });
        }
    }
    BarFigure {
        title: format!("{}: scanned against true meshes (paper 2.1.3)", result.scenario.name),
        panels,
        columns: 2,
    }
}

/// What scanning costs Star 2, as a Markdown table: each scenario run with `tool_models: scanned` beside the
/// scenario of the same objects, robot and seed run with the true models, cell by cell (task, method,
/// condition): success and the task's first headline figure. Empty when no such pair was run.
pub(crate) fn scanned_vs_true(results: &[ScenarioResult]) -> String {
    let mut out = String::new();
    for scanned in results.iter().filter(|r| r.scenario.tool_models == ToolModels::Scanned) {
        let s = &scanned.scenario;
        let Some(truth) = results.iter().find(|r| {
            let t = &r.scenario;
            t.tool_models == ToolModels::True && t.objects == s.objects && t.robot == s.robot && t.seed == s.seed
        }) else {
            continue;
        };
        if out.is_empty() {
            out.push_str(
                "| scenario | task | method | condition | success (true → scanned) | figure | true | scanned |\n\
                 |---|---|---|---|---:|---|---:|---:|\n",
            );
        }
        let gold: Vec<Cell> = summarise_scenario(truth);
        for c in summarise_scenario(scanned) {
            let Some(t) = gold.iter().find(|g| g.task == c.task && g.method == c.method && g.condition == c.condition)
            else {
                continue;
            };
            let metric = headline(c.task)[0];
            let fig = |cell: &Cell| {
                cell.metrics.get(metric).map_or_else(|| "–".to_string(), |(m, sd)| format!("{m:.2} ({sd:.2})"))
            };
            out.push_str(&format!(
                "| {} vs {} | {} | {:?} | {} | {:.0}% → {:.0}% | {metric} | {} | {} |\n",
                s.name,
                truth.scenario.name,
                c.task,
                c.method,
                c.condition,
                100.0 * t.success_rate,
                100.0 * c.success_rate,
                fig(t),
                fig(&c)
            ));
        }
    }
    out
}

/// The report's section on scanning, as Markdown to append to `report.md`, with its figures written into `dir`
/// (`scan_<scenario>.png`/`.svg`): for each scan scenario its figure and table, then `scanned_vs_true` over
/// `results`. `scan_seconds` is the wall time the scans took.
pub fn scan_section(
    dir: &Path,
    scans: &[ScanScenarioResult],
    results: &[ScenarioResult],
    scan_seconds: f64,
) -> Result<(String, Vec<Written>), ReportError> {
    let mut md = String::from("\n## Tool scanning and reconstruction\n\n");
    let mut written = Vec::new();
    if scans.is_empty() {
        md.push_str("No scan scenario in this invocation (`cargo xtask scenarios --only scan` runs it).\n");
    }
    for r in scans {
        let (c, h) = r.medians();
        md.push_str(&format!(
            "Scenario `{}`: {} tools, {} scan(s) each ({} views, {} mm depth noise, seed {}), {scan_seconds:.1} s; \
             each tool held in the gripper, turned in front of a simulated depth sensor, regrasped, merged and \
             meshed (paper 2.1.3), then measured against its true mesh. Median Chamfer {c:.2} mm, median \
             Hausdorff {h:.1} mm.\n",
            r.scenario.name,
            r.tools.len(),
            r.scenario.trials,
            r.scenario.scan.views,
            r.scenario.scan.noise * 1e3,
            r.scenario.seed
        ));
        let stem = format!("scan_{}", r.scenario.name);
        match scan_figure(r).write(&dir.join(&stem)) {
            Ok(w) => {
                let caption = "Chamfer and Hausdorff distance of each scanned tool to its true mesh (mm)";
                md.push_str(&format!("\n![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))\n"));
                written.push(w);
            }
            Err(PlotError::Empty(_)) => {}
            Err(source) => return Err(ReportError::Plot { name: stem, source }),
        }
        md.push('\n');
        md.push_str(&scan_table(r));
    }
    let costs = scanned_vs_true(results);
    md.push_str("\n### What scanning costs Star 2\n\n");
    if costs.is_empty() {
        md.push_str(
            "Not run in this invocation: it needs a scenario with `tool_models: scanned` and the same scenario with \
             the true models (`cargo xtask scenarios --only star2_pair1,star2_scanned`).\n",
        );
    } else {
        md.push_str(
            "The planner knows the substitute tool only by its scan (the alignment, the contact areas and the \
             baseline's random contacts use the scanned mesh); the evaluators score with the true mesh.\n\n",
        );
        md.push_str(&costs);
    }
    Ok((md, written))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tool(name: &str, chamfer: f64, hausdorff: f64) -> ToolScan {
        ToolScan {
            tool: name.into(),
            scans: 1,
            chamfer_mm: (chamfer, 0.0),
            hausdorff_mm: (hausdorff, 0.0),
            volume_ratio: (1.0, 0.0),
            closed: 1,
        }
    }

    #[test]
    fn golden_comparison_flags_what_left_its_band() {
        let tools = vec![tool("gavel", 1.0, 8.0), tool("mallet", 0.9, 8.4)];
        let golden = ScanGolden { version: SCAN_GOLDEN_VERSION, scenario: "s".into(), trials: 1, tools: tools.clone() };
        let tol = ScanTolerance::default();
        assert!(compare_scans(&tools, &golden, &tol).is_empty());
        // within the band: 10% + 0.1 mm of 1.0 is 0.2 mm; 10% + 1 mm of 8.0 is 1.8 mm
        let near = vec![tool("gavel", 1.19, 9.7), tool("mallet", 0.9, 8.4)];
        assert!(compare_scans(&near, &golden, &tol).is_empty());
        let mut worse = vec![tool("gavel", 1.25, 8.0), tool("mallet", 0.9, 8.4), tool("rake", 1.0, 6.0)];
        worse[1].closed = 0;
        let d = compare_scans(&worse, &golden, &tol);
        assert_eq!(d.len(), 3, "{d:?}");
        assert!(d[0].starts_with("gavel: chamfer_mm 1.250"));
        assert!(d[1].starts_with("mallet: 0 of 1 closed"));
        assert!(d[2].starts_with("rake: scanned but not"));
        let nan = vec![tool("gavel", f64::NAN, 8.0), tool("mallet", 0.9, 8.4)];
        assert_eq!(compare_scans(&nan, &golden, &tol).len(), 1, "a NaN is never within tolerance");
    }

    #[test]
    fn medians_and_the_figure_cover_every_tool() {
        let scenario = Scenario::from_ron_str(
            "(version: 1, name: \"scan\", study: scan, tasks: [], trials: 1, seed: 1)",
            Path::new("scan.ron"),
        )
        .unwrap();
        let tools: Vec<ToolScan> = (0..8).map(|i| tool(&format!("t{i}"), i as f64, 10.0 * i as f64)).collect();
        let r = ScanScenarioResult { scenario, reports: vec![Vec::new(); tools.len()], tools };
        assert_eq!(r.medians(), (3.5, 35.0));
        let f = scan_figure(&r);
        // 8 tools: two chunks, a Chamfer and a Hausdorff panel each
        assert_eq!(f.panels.len(), 4);
        assert_eq!(f.panels.iter().map(|p| p.groups.len()).sum::<usize>(), 16);
        assert!(scan_table(&r).contains("| **median** | 3.50 | 35.0 |"));
    }
}
