//! Grouped bar charts with SD error bars: the paper's Figures 7 (Star 1), 10 (Star 2) and 11 (Star 3).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PlotError, draw_err, series_colour};
use crate::Task;
use crate::report::{Cell, headline};
use crate::scenario::Method;

/// One bar: a mean and its standard deviation (the error bar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bar {
    /// The mean.
    pub mean: f64,
    /// The standard deviation (drawn as ± SD).
    pub sd: f64,
}

/// The bars of one group (a condition, a substitute pair, an arm), one per series (method); `None` where the
/// series has no value there (not run, or every trial aborted).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BarGroup {
    /// The group's label under the axis.
    pub label: String,
    /// One entry per series of the panel.
    pub bars: Vec<Option<Bar>>,
}

/// One chart: groups of bars along x, one colour per series.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BarPanel {
    /// The panel's caption.
    pub title: String,
    /// The y axis' label, with the unit.
    pub y_label: String,
    /// The series' names (the legend), in colour order.
    pub series: Vec<String>,
    /// The groups.
    pub groups: Vec<BarGroup>,
    /// A fixed y range (success rates: 0–100 %); `None` fits the data from 0.
    pub y_range: Option<(f64, f64)>,
}

/// Panels in a grid, under a title.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BarFigure {
    /// The figure's title.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<BarPanel>,
    /// Panels per row.
    pub columns: usize,
}

/// The standard deviation of a success rate `p` over `n` trials as a sample of 0/1 outcomes (the error bar of a
/// success-rate bar): `sqrt(p (1 − p) n / (n − 1))`, 0 for fewer than two trials.
pub(crate) fn success_sd(p: f64, n: usize) -> f64 {
    if n < 2 { 0.0 } else { (p * (1.0 - p) * n as f64 / (n as f64 - 1.0)).max(0.0).sqrt() }
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::TriStar => "TRI-STAR",
        Method::Baseline => "baseline",
    }
}

/// The unit of a metric, from its name's suffix, for axis labels.
fn axis_label(metric: &str) -> String {
    for (suffix, unit) in [("_mm", "mm"), ("_cm", "cm"), ("_deg", "deg"), ("_pct", "%")] {
        if let Some(stem) = metric.strip_suffix(suffix) {
            return format!("{} ({unit})", stem.replace('_', " "));
        }
    }
    metric.replace('_', " ")
}

/// The bar chart of a study: per task (in the order of [`Task::ALL`]) two panels, the success rate (%) and the
/// task's first headline figure ([`headline`]), mean ± SD, with one group per (entry, condition) and one bar per
/// method. `entries` are labelled cell lists: for Star 1 one entry with an empty label (groups are the perception
/// conditions), for Star 2 one per substitute pair (`"pair 1"`), for Star 3 one per arm; a group is labelled
/// `"<entry> / <condition>"`, or just the condition when the label is empty.
pub(crate) fn study_bars(title: &str, entries: &[(String, Vec<Cell>)]) -> BarFigure {
    let mut methods: Vec<Method> = entries.iter().flat_map(|(_, cs)| cs.iter().map(|c| c.method)).collect();
    methods.sort();
    methods.dedup();
    let series: Vec<String> = methods.iter().map(|m| method_name(*m).to_string()).collect();
    let mut panels = Vec::new();
    for task in Task::ALL {
        let cells: Vec<(&str, &Cell)> = entries
            .iter()
            .flat_map(|(label, cs)| cs.iter().filter(|c| c.task == task).map(move |c| (label.as_str(), c)))
            .collect();
        if cells.is_empty() {
            continue;
        }
        let mut keys: Vec<(&str, &str)> = Vec::new();
        for (label, c) in &cells {
            if !keys.contains(&(*label, c.condition.as_str())) {
                keys.push((label, c.condition.as_str()));
            }
        }
        let groups = |value: &dyn Fn(&Cell) -> Option<Bar>| -> Vec<BarGroup> {
            keys.iter()
                .map(|(label, condition)| BarGroup {
                    label: if label.is_empty() { condition.to_string() } else { format!("{label} / {condition}") },
                    bars: methods
                        .iter()
                        .map(|m| {
                            cells
                                .iter()
                                .find(|(l, c)| l == label && c.condition == *condition && c.method == *m)
                                .and_then(|(_, c)| value(c))
                        })
                        .collect(),
                })
                .collect()
        };
        panels.push(BarPanel {
            title: format!("{task}: success"),
            y_label: "success (%)".to_string(),
            series: series.clone(),
            groups: groups(&|c| {
                Some(Bar { mean: 100.0 * c.success_rate, sd: 100.0 * success_sd(c.success_rate, c.trials) })
            }),
            y_range: Some((0.0, 130.0)),
        });
        let metric = headline(task)[0];
        panels.push(BarPanel {
            title: format!("{task}: {}", metric.replace('_', " ")),
            y_label: axis_label(metric),
            series: series.clone(),
            groups: groups(&|c| c.metrics.get(metric).map(|&(mean, sd)| Bar { mean, sd })),
            y_range: None,
        });
    }
    BarFigure { title: title.to_string(), panels, columns: 2 }
}

const PANEL_W: u32 = 560;
const PANEL_H: u32 = 260;
const TITLE_H: u32 = 40;

impl Figure for BarFigure {
    fn is_empty(&self) -> bool {
        self.panels.is_empty()
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1) as u32;
        let rows = (self.panels.len() as u32).div_ceil(cols).max(1);
        (cols * PANEL_W, rows * PANEL_H + TITLE_H)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let body = area.titled(&self.title, (FONT, 22)).map_err(draw_err)?;
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols);
        for (panel, cell) in self.panels.iter().zip(body.split_evenly((rows, cols))) {
            draw_panel(panel, &cell)?;
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(p: &BarPanel, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
    let n = p.groups.len().max(1);
    let (lo, hi) = p.y_range.unwrap_or_else(|| {
        let bars = p.groups.iter().flat_map(|g| g.bars.iter().flatten());
        // From 0 (or the lowest negative mean) to the highest error bar, with room above for the legend; error
        // bars reaching below 0 are clipped, as the figures are non-negative errors, counts and shares.
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for b in bars {
            if b.mean.is_finite() {
                hi = hi.max(b.mean + b.sd.max(0.0));
                lo = lo.min(b.mean);
            }
        }
        if hi - lo <= 1e-12 { (lo, lo + 1.0) } else { (lo, hi + 0.3 * (hi - lo)) }
    });
    let labels: Vec<String> = p.groups.iter().map(|g| g.label.clone()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 16))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
        .map_err(draw_err)?;
    let formatter = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 {
            labels.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&formatter)
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 12))
        .draw()
        .map_err(draw_err)?;
    let k = p.series.len().max(1);
    let width = 0.8 / k as f64;
    for (s, name) in p.series.iter().enumerate() {
        let colour = series_colour(s);
        let bars: Vec<(f64, Bar)> = p
            .groups
            .iter()
            .enumerate()
            .filter_map(|(g, group)| group.bars.get(s).copied().flatten().map(|b| (g as f64, b)))
            .filter(|(_, b)| b.mean.is_finite())
            .collect();
        let x0 = |g: f64| g - 0.4 + s as f64 * width;
        chart
            .draw_series(bars.iter().map(|&(g, b)| {
                Rectangle::new([(x0(g) + 0.02 * width, 0f64.max(lo)), (x0(g) + 0.98 * width, b.mean)], colour.filled())
            }))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
        // Error bars: ± SD with caps.
        chart
            .draw_series(bars.iter().filter(|(_, b)| b.sd.is_finite() && b.sd > 0.0).map(|&(g, b)| {
                let c = x0(g) + 0.5 * width;
                let (a, z) = (b.mean - b.sd, b.mean + b.sd);
                let cap = 0.15 * width;
                PathElement::new(
                    vec![(c - cap, a), (c + cap, a), (c, a), (c, z), (c - cap, z), (c + cap, z)],
                    BLACK.stroke_width(1),
                )
            }))
            .map_err(draw_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 12))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::plot::testing;

    fn cell(task: Task, method: Method, condition: &str, success: f64, metric: (f64, f64)) -> Cell {
        Cell {
            task,
            method,
            condition: condition.to_string(),
            trials: 10,
            aborted: 0,
            success_rate: success,
            metrics: BTreeMap::from([(headline(task)[0].to_string(), metric)]),
        }
    }

    #[test]
    fn a_study_becomes_two_panels_per_task_and_is_written() {
        let cells = vec![
            cell(Task::Pushing, Method::TriStar, "perfect", 1.0, (0.4, 0.1)),
            cell(Task::Pushing, Method::Baseline, "perfect", 0.3, (6.0, 2.0)),
            cell(Task::Pushing, Method::TriStar, "noise 2 mm", 0.9, (1.1, 0.5)),
            cell(Task::Knocking, Method::TriStar, "perfect", 1.0, (2.0, 1.0)),
        ];
        let fig = study_bars("Star 1", &[(String::new(), cells.clone())]);
        // Knocking comes before pushing, as in Task::ALL.
        let titles: Vec<&str> = fig.panels.iter().map(|p| p.title.as_str()).collect();
        assert_eq!(
            titles,
            ["knocking: success", "knocking: contact error mm", "pushing: success", "pushing: translation error cm"]
        );
        let push = &fig.panels[3];
        assert_eq!(push.series, ["TRI-STAR", "baseline"]);
        assert_eq!(push.groups.iter().map(|g| g.label.as_str()).collect::<Vec<_>>(), ["perfect", "noise 2 mm"]);
        assert_eq!(push.groups[0].bars, [Some(Bar { mean: 0.4, sd: 0.1 }), Some(Bar { mean: 6.0, sd: 2.0 })]);
        assert_eq!(push.groups[1].bars[1], None, "no baseline with noise");
        assert_eq!(push.y_label, "translation error (cm)");
        let success = &fig.panels[2];
        assert!((success.groups[0].bars[1].unwrap().mean - 30.0).abs() < 1e-9);
        assert!((success.groups[0].bars[1].unwrap().sd - 100.0 * success_sd(0.3, 10)).abs() < 1e-9);

        let labelled = study_bars("Star 3", &[("ur5e".into(), cells.clone()), ("youbot_arm".into(), cells)]);
        assert_eq!(labelled.panels[3].groups[2].label, "youbot_arm / perfect");

        let dir = testing::dir("bars");
        testing::assert_valid(&fig.write(&dir.join("fig7")).unwrap());
        assert!(matches!(study_bars("none", &[]).write(&dir.join("none")), Err(PlotError::Empty(_))));
        assert!(!dir.join("none.png").exists(), "an empty figure leaves no file");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn success_sd_is_that_of_zero_one_samples() {
        // 3 successes in 4: values 1,1,1,0, mean 0.75, sample variance 0.25.
        assert!((success_sd(0.75, 4) - 0.5).abs() < 1e-12);
        assert_eq!(success_sd(1.0, 10), 0.0);
        assert_eq!(success_sd(0.5, 1), 0.0);
    }
}
