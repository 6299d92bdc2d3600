//! Paths from trial records, seen from above: the letters "R" the tool tip wrote, and pushes.

use nalgebra::{Point2, Point3, Rotation2};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PlotError, draw_err, equal_ranges, series_colour};
use crate::evaluate::writing::{ON_BOARD_ABOVE, ON_BOARD_BELOW};
use crate::scenario::TrialRecord;

/// The tip's positions along a record's executed tool trajectory, in the world, with whether each was executed
/// after the free move from home (`false` for the `approach` waypoint).
fn tip_path(record: &TrialRecord, tip: &Point3<f64>) -> Vec<(Point3<f64>, bool)> {
    record
        .tool_trajectory
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let approach = record.joint_trajectory.get(i).is_some_and(|j| j.component == "approach");
            (t.pose.to_pose() * tip, !approach)
        })
        .collect()
}

/// A writing trial's letter: the reference and the tip's trace, in the letter's frame (mm).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LetterTrace {
    /// The panel's caption (the trial, the arm).
    pub label: String,
    /// The letter asked for ([`crate::letter`] at the trial's scale and rotation), sampled every 0.5 mm (mm).
    pub reference: Vec<(f64, f64)>,
    /// The tip's path (mm) and whether the tip touched the board there (within the writing evaluator's band,
    /// [`ON_BOARD_BELOW`] into it to [`ON_BOARD_ABOVE`] above it).
    pub trace: Vec<(f64, f64, bool)>,
    /// A line of figures under the caption (e.g. the mean deviation).
    pub note: String,
}

/// The letter of a writing trial's record, the tool's `tip` given in its frame; `None` for a record without a
/// letter target (another task) or without an executed trajectory.
pub(crate) fn letter_trace(record: &TrialRecord, tip: &Point3<f64>, label: &str) -> Option<LetterTrace> {
    let target = record.letter?;
    if record.tool_trajectory.is_empty() {
        return None;
    }
    let turn = Rotation2::new(target.rotation);
    let reference = crate::letter::sample(5e-4 / target.scale.max(1e-3))
        .into_iter()
        .map(|p| turn * Point2::from(p.coords * target.scale))
        .map(|p| (p.x * 1e3, p.y * 1e3))
        .collect();
    let t_letter_world = target.t_world_letter.to_pose().inverse();
    let trace = tip_path(record, tip)
        .into_iter()
        .filter(|(_, executed)| *executed)
        .map(|(p, _)| {
            let q = t_letter_world * p;
            (q.x * 1e3, q.y * 1e3, (-ON_BOARD_BELOW..=ON_BOARD_ABOVE).contains(&q.z))
        })
        .collect();
    Some(LetterTrace { label: label.to_string(), reference, trace, note: note(record, &["mean_deviation_mm"]) })
}

/// The figures of a record's outcome as a short note, or why it aborted.
fn note(record: &TrialRecord, metrics: &[&str]) -> String {
    if let Some(why) = &record.aborted {
        let short: String = why.chars().take(40).collect();
        return format!("aborted: {short}");
    }
    let Some(o) = &record.outcome else { return String::new() };
    let mut parts: Vec<String> =
        metrics.iter().filter_map(|m| o.metric(m).map(|v| format!("{} {v:.2}", m.replace('_', " ")))).collect();
    parts.push(if o.success { "success".to_string() } else { "failed".to_string() });
    parts.join(", ")
}

/// A push seen from above: the manipulandum's start and goal and the tool tip's path (world x, y in cm).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PushPath {
    /// The panel's caption.
    pub label: String,
    /// The manipulandum's start position (cm).
    pub start: (f64, f64),
    /// Its goal position (cm).
    pub goal: Option<(f64, f64)>,
    /// The tip's path (cm), and whether each point was executed (after the free move from home) within
    /// [`PUSH_HEIGHT`] of the manipulandum's start height, where it can push (drawn bold; the rest light).
    pub tip: Vec<(f64, f64, bool)>,
    /// A line of figures.
    pub note: String,
}

/// The push of a record (its manipulandum's start and goal, the tool's `tip` given in its frame); `None` when the
/// record has no manipulandum start pose.
pub(crate) fn push_path(record: &TrialRecord, tip: &Point3<f64>, label: &str) -> Option<PushPath> {
    let man = record.objects.iter().find(|o| o.role == "manipulandum")?;
    let xy = |p: &crate::scenario::PoseJson| (p.position[0] * 100.0, p.position[1] * 100.0);
    let start = xy(man.t_world_start.as_ref()?);
    let goal = man.t_world_goal.as_ref().map(xy);
    let table = man.t_world_start.as_ref()?.position[2];
    let tip = tip_path(record, tip)
        .into_iter()
        .map(|(p, e)| (p.x * 100.0, p.y * 100.0, e && p.z - table <= PUSH_HEIGHT))
        .collect();
    Some(PushPath {
        label: label.to_string(),
        start,
        goal,
        tip,
        note: note(record, &["translation_error_cm", "yaw_error_deg"]),
    })
}

/// How far above the manipulandum's start height the tip is drawn as pushing (m).
pub(crate) const PUSH_HEIGHT: f64 = 0.04;

const PANEL: u32 = 320;
const TITLE_H: u32 = 40;

fn grid_size(n: usize, columns: usize) -> (u32, u32) {
    let cols = columns.clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    (cols as u32 * PANEL, rows as u32 * PANEL + TITLE_H)
}

/// The letters of several trials (or arms), one panel each.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LetterFigure {
    /// The figure's title.
    pub title: String,
    /// One per panel.
    pub traces: Vec<LetterTrace>,
    /// Panels per row.
    pub columns: usize,
}

impl Figure for LetterFigure {
    fn is_empty(&self) -> bool {
        self.traces.is_empty()
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        grid_size(self.traces.len(), self.columns)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        if self.traces.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let body = area.titled(&self.title, (FONT, 22)).map_err(draw_err)?;
        let cols = self.columns.clamp(1, self.traces.len());
        let rows = self.traces.len().div_ceil(cols);
        for (t, cell) in self.traces.iter().zip(body.split_evenly((rows, cols))) {
            let pts = t.reference.iter().copied().chain(t.trace.iter().filter(|p| p.2).map(|p| (p.0, p.1)));
            let mut chart = top_view(&cell, &format!("{}\n{}", t.label, t.note), pts, "x (mm)", "y (mm)")?;
            chart
                .draw_series(LineSeries::new(t.reference.iter().copied(), RGBColor(170, 170, 170).stroke_width(4)))
                .map_err(draw_err)?
                .label("asked")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], RGBColor(170, 170, 170).stroke_width(4)));
            for (down, segment) in runs(&t.trace) {
                let style =
                    if down { series_colour(0).stroke_width(2) } else { RGBColor(220, 220, 220).stroke_width(1) };
                chart.draw_series(LineSeries::new(segment, style)).map_err(draw_err)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(vec![], series_colour(0).stroke_width(2))))
                .map_err(draw_err)?
                .label("tip on the board")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], series_colour(0).stroke_width(2)));
            legend(&mut chart)?;
        }
        Ok(())
    }
}

/// Consecutive points with the same flag, each run including the first point of the next so lines join up.
fn runs(points: &[(f64, f64, bool)]) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for (i, &(x, y, flag)) in points.iter().enumerate() {
        match out.last_mut() {
            Some((f, seg)) if *f == flag => seg.push((x, y)),
            _ => {
                let mut seg = Vec::new();
                if i > 0 {
                    seg.push((points[i - 1].0, points[i - 1].1));
                }
                seg.push((x, y));
                out.push((flag, seg));
            }
        }
    }
    out
}

type TopChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A chart with equal scales on both axes around `points`.
fn top_view<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    points: impl Iterator<Item = (f64, f64)>,
    x_label: &str,
    y_label: &str,
) -> Result<TopChart<'a, DB>, PlotError> {
    let (w, h) = area.dim_in_pixel();
    let (label_x, label_y, caption_h) = (40.0, 50.0, 44.0);
    let r = equal_ranges(points, w as f64 - label_y - 16.0, h as f64 - label_x - caption_h - 16.0, 0.08);
    let mut lines = caption.lines();
    let first = lines.next().unwrap_or_default();
    let rest: Vec<&str> = lines.collect();
    area.draw(&Text::new(first.to_string(), (8, 4), (FONT, 14))).map_err(draw_err)?;
    if !rest.is_empty() {
        let grey = (FONT, 12).into_font().color(&RGBColor(90, 90, 90));
        area.draw(&Text::new(rest.join(" "), (8, 24), grey)).map_err(draw_err)?;
    }
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_top(caption_h as u32)
        .x_label_area_size(label_x as u32)
        .y_label_area_size(label_y as u32)
        .build_cartesian_2d(r[0]..r[1], r[2]..r[3])
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(5)
        .y_labels(5)
        .label_style((FONT, 11))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut TopChart<'a, DB>) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(RGBColor(200, 200, 200))
        .label_font((FONT, 11))
        .draw()
        .map_err(draw_err)
}

/// Pushes, one panel each.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PushFigure {
    /// The figure's title.
    pub title: String,
    /// One per panel.
    pub paths: Vec<PushPath>,
    /// Panels per row.
    pub columns: usize,
}

impl Figure for PushFigure {
    fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        grid_size(self.paths.len(), self.columns)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        if self.paths.is_empty() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let body = area.titled(&self.title, (FONT, 22)).map_err(draw_err)?;
        let cols = self.columns.clamp(1, self.paths.len());
        let rows = self.paths.len().div_ceil(cols);
        for (p, cell) in self.paths.iter().zip(body.split_evenly((rows, cols))) {
            let pts = std::iter::once(p.start).chain(p.goal).chain(p.tip.iter().skip(1).map(|t| (t.0, t.1)));
            let mut chart = top_view(&cell, &format!("{}\n{}", p.label, p.note), pts, "x (cm)", "y (cm)")?;
            for (low, segment) in runs(&p.tip) {
                let style =
                    if low { series_colour(0).stroke_width(2) } else { RGBColor(200, 215, 235).stroke_width(1) };
                chart.draw_series(LineSeries::new(segment, style)).map_err(draw_err)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(vec![], series_colour(0).stroke_width(2))))
                .map_err(draw_err)?
                .label("tool tip, low")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], series_colour(0).stroke_width(2)));
            chart
                .draw_series(std::iter::once(Circle::new(p.start, 6, BLACK.filled())))
                .map_err(draw_err)?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 7, y), 5, BLACK.filled()));
            if let Some(goal) = p.goal {
                chart
                    .draw_series(std::iter::once(Cross::new(goal, 7, series_colour(2).stroke_width(3))))
                    .map_err(draw_err)?
                    .label("goal")
                    .legend(|(x, y)| Cross::new((x + 7, y), 5, series_colour(2).stroke_width(3)));
            }
            legend(&mut chart)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use tristar_geom::Pose;

    use super::*;
    use crate::Task;
    use crate::plot::testing::{self, record};
    use crate::scenario::{LetterTarget, PoseJson};

    #[test]
    fn a_letter_traced_exactly_lies_on_its_reference_and_is_drawn() {
        let t_world_letter = Pose::from_parts(Translation3::new(0.1, -0.05, 0.02), UnitQuaternion::identity());
        let (scale, rotation) = (1.2, 0.3f64);
        let turn = Rotation2::new(rotation);
        // The tip traces the letter on the board, then lifts 5 cm.
        let mut tips: Vec<Point3<f64>> = crate::letter::sample(2e-3)
            .into_iter()
            .map(|p| turn * Point2::from(p.coords * scale))
            .map(|p| t_world_letter * Point3::new(p.x, p.y, 0.0))
            .collect();
        tips.push(tips.last().unwrap() + Vector3::new(0.0, 0.0, 0.05));
        let target = LetterTarget { t_world_letter: PoseJson::from(&t_world_letter), scale, rotation };
        let rec = record(Task::Writing, &tips, Some(target));
        let trace = letter_trace(&rec, &Point3::origin(), "trial 0").unwrap();
        assert_eq!(trace.trace.len(), tips.len(), "the approach from home is left out");
        assert!(trace.trace[..tips.len() - 1].iter().all(|p| p.2), "on the board");
        assert!(!trace.trace.last().unwrap().2, "lifted off");
        for &(x, y, _) in &trace.trace[..tips.len() - 1] {
            let d = trace.reference.iter().map(|r| (r.0 - x).hypot(r.1 - y)).fold(f64::INFINITY, f64::min);
            assert!(d < 0.3, "{d} mm from the reference");
        }
        // The reference is the letter at 1.2 x 60 mm tall.
        let h = trace.reference.iter().map(|r| r.0.hypot(r.1)).fold(0.0, f64::max);
        assert!(h > 0.9 * 72.0 && h < 1.2 * 72.0, "{h}");
        assert!(letter_trace(&record(Task::Pushing, &tips, None), &Point3::origin(), "").is_none());

        let dir = testing::dir("letters");
        let fig = LetterFigure { title: "R".into(), traces: vec![trace.clone(), trace], columns: 2 };
        testing::assert_valid(&fig.write(&dir.join("letters")).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_push_path_is_read_in_centimetres_and_drawn() {
        let tips: Vec<Point3<f64>> = (0..20).map(|i| Point3::new(-0.02 + 0.006 * i as f64, 0.0, 0.01)).collect();
        let rec = record(Task::Pushing, &tips, None);
        let p = push_path(&rec, &Point3::origin(), "trial 0").unwrap();
        assert_eq!(p.start, (1.0, 0.0));
        assert!((p.goal.unwrap().0 - 11.0).abs() < 1e-9);
        assert_eq!(p.tip.len(), 21);
        assert!(!p.tip[0].2 && p.tip[1..].iter().all(|t| t.2));
        assert!((p.tip[1].0 + 2.0).abs() < 1e-9);
        let dir = testing::dir("push");
        let fig = PushFigure { title: "pushes".into(), paths: vec![p], columns: 3 };
        assert_eq!(fig.size(), (PANEL, PANEL + TITLE_H));
        testing::assert_valid(&fig.write(&dir.join("push")).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn runs_join_up() {
        let r = runs(&[(0.0, 0.0, true), (1.0, 0.0, true), (2.0, 0.0, false), (3.0, 0.0, true)]);
        assert_eq!(r.len(), 3);
        assert_eq!(r[1], (false, vec![(1.0, 0.0), (2.0, 0.0)]));
        assert_eq!(r[2], (true, vec![(2.0, 0.0), (3.0, 0.0)]));
    }
}
