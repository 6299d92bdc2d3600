//! The report's figures, drawn with plotters into PNG and SVG files side by side.
//!
//! Each figure is a plain data type that can be built from what the scenario runner returns (summarised
//! [`Cell`](crate::report::Cell)s, [`TrialRecord`](crate::scenario::TrialRecord)s, a Star 2 task's
//! [`ContactMap`]) and drawn with [`Figure::write`], which writes `<stem>.png` and `<stem>.svg`:
//!
//! - `BarFigure`: the paper's Figures 7, 10 and 11 (success rate and the task's headline figure, mean and SD,
//!   TRI-STAR against the baseline, per condition, substitute pair or arm);
//! - `LetterFigure`: the letters "R" the tool tip wrote, in the letter's frame, against the letter asked for;
//! - `PushFigure`: top views of pushes: the manipulandum's start and goal and the tool tip's path;
//! - `ContactFigure`: the paper's Figure 9: source and substitute point samples with their contact areas.
//!
//! Text is set in DejaVu Sans, shipped in `assets/` (its licence beside it) and registered with plotters once
//! (`register_font`), so no system font is read.

mod bars;
mod contact;
mod paths;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

pub(crate) use bars::{Bar, BarFigure, BarGroup, BarPanel, study_bars};
pub(crate) use contact::ContactFigure;
pub use contact::{ContactMap, ObjectContact};
pub(crate) use paths::{LetterFigure, PushFigure, letter_trace, push_path};

/// The font family every figure's text uses (registered by [`register_font`]).
pub(crate) const FONT: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the shipped DejaVu Sans as plotters' `sans-serif` (once per process; later calls are free).
pub(crate) fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Draw("the shipped DejaVu Sans could not be read as a font".into())) }
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to draw (an empty figure is not written).
    #[error("{0}: nothing to draw")]
    Empty(String),
    /// plotters failed (drawing or writing the file).
    #[error("drawing: {0}")]
    Draw(String),
    /// The output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Shorthand for plotters' errors.
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// The files one figure was written to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Its size in pixels (width, height).
    fn size(&self) -> (u32, u32);

    /// Whether there is nothing to draw (then [`Figure::write`] writes no file and returns
    /// [`PlotError::Empty`]).
    fn is_empty(&self) -> bool;

    /// Its title, for messages.
    fn title(&self) -> &str;

    /// Draws it on `area` (already white).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;

    /// Writes `<stem>.png` and `<stem>.svg` (the directory must exist).
    fn write(&self, stem: &Path) -> Result<Written, PlotError>
    where
        Self: Sized,
    {
        if self.is_empty() {
            return Err(PlotError::Empty(self.title().to_string()));
        }
        register_font()?;
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let size = self.size();
        {
            let area = BitMapBackend::new(&png, size).into_drawing_area();
            area.fill(&WHITE).map_err(draw_err)?;
            self.draw(&area)?;
            area.present().map_err(draw_err)?;
        }
        {
            let area = SVGBackend::new(&svg, size).into_drawing_area();
            area.fill(&WHITE).map_err(draw_err)?;
            self.draw(&area)?;
            area.present().map_err(draw_err)?;
        }
        Ok(Written { png, svg })
    }
}

/// The colour of a series by its index: TRI-STAR blue, the baseline orange, then others.
pub(crate) fn series_colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    PALETTE[i % PALETTE.len()]
}

/// Ranges around `points` (x, y) with equal scale on both axes for a plotting area of `w` x `h` pixels, with a
/// margin of `pad` of the larger extent; a unit square around the origin when there are no finite points.
pub(crate) fn equal_ranges(points: impl IntoIterator<Item = (f64, f64)>, w: f64, h: f64, pad: f64) -> [f64; 4] {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 > x1 {
        return [-1.0, 1.0, -1.0, 1.0];
    }
    let span = (x1 - x0).max(y1 - y0).max(1e-9) * (1.0 + 2.0 * pad);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    // Units per pixel so that the larger relative extent fits.
    let upp = (span / w.max(1.0)).max(span / h.max(1.0));
    let (hw, hh) = (0.5 * upp * w, 0.5 * upp * h);
    [cx - hw, cx + hw, cy - hh, cy + hh]
}

#[cfg(test)]
pub(crate) mod testing {
    use nalgebra::{Point3, Translation3, UnitQuaternion};
    use tristar_geom::Pose;

    use crate::Task;
    use crate::scenario::{
        JointWaypoint, LetterTarget, Method, ObjectRecord, PoseJson, RobotRecord, TimedPose, TrialRecord,
    };

    /// Checks the PNG signature and the SVG root element of a written figure, and that both are non-trivial.
    pub(crate) fn assert_valid(w: &super::Written) {
        let png = std::fs::read(&w.png).expect("the PNG was written");
        assert!(png.len() > 1000, "{} is {} bytes", w.png.display(), png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature of {}", w.png.display());
        let svg = std::fs::read_to_string(&w.svg).expect("the SVG was written");
        let start = svg.trim_start();
        let root = start.strip_prefix("<?xml").map_or(start, |rest| &rest[rest.find("?>").unwrap() + 2..]).trim_start();
        assert!(root.starts_with("<svg"), "SVG root element of {}: {}", w.svg.display(), &root[..root.len().min(80)]);
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    /// A record whose tool (tip at its origin) visits `tips` in the world, after an approach from above.
    pub(crate) fn record(task: Task, tips: &[Point3<f64>], letter: Option<LetterTarget>) -> TrialRecord {
        let id = PoseJson::from(&Pose::identity());
        let mut points = vec![Point3::new(0.0, 0.0, 0.3)];
        points.extend_from_slice(tips);
        let at = |p: &Point3<f64>| {
            PoseJson::from(&Pose::from_parts(Translation3::from(p.coords), UnitQuaternion::identity()))
        };
        TrialRecord {
            version: 1,
            scenario: "test".into(),
            task,
            method: Method::TriStar,
            condition: "perfect".into(),
            index: 0,
            robot: RobotRecord {
                name: "arm".into(),
                urdf: "arm.urdf".into(),
                base_link: "base".into(),
                tip_link: "tool0".into(),
                t_world_base: id,
                joint_names: vec!["j1".into()],
            },
            t_ee_tool: id,
            t_ee_tool_believed: None,
            objects: vec![ObjectRecord {
                id: "puck".into(),
                role: "manipulandum".into(),
                mesh: "models/objects/puck.obj".into(),
                t_world_start: Some(at(&Point3::new(0.01, 0.0, 0.0))),
                t_world_goal: Some(at(&Point3::new(0.11, 0.0, 0.0))),
            }],
            letter,
            perceived_start: id,
            candidates: 1,
            chosen_candidate: Some(0),
            chosen_contact: None,
            joint_trajectory: points
                .iter()
                .enumerate()
                .map(|(i, _)| JointWaypoint {
                    time: i as f64,
                    q: vec![0.0],
                    component: if i == 0 { "approach" } else { "functional" }.into(),
                })
                .collect(),
            tool_trajectory: points
                .iter()
                .enumerate()
                .map(|(i, p)| TimedPose { time: i as f64, pose: at(p) })
                .collect(),
            aborted: None,
            cut: Vec::new(),
            outcome: None,
        }
    }

    /// A fresh directory for a test's figures.
    pub fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("tristar-plot-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_ranges_keep_the_aspect() {
        let r = equal_ranges([(0.0, 0.0), (2.0, 1.0)], 200.0, 100.0, 0.0);
        assert!(((r[1] - r[0]) / (r[3] - r[2]) - 2.0).abs() < 1e-12);
        assert!(r[0] <= 0.0 && r[1] >= 2.0 && r[2] <= 0.0 && r[3] >= 1.0);
        let r = equal_ranges([(0.0, 0.0), (1.0, 4.0)], 200.0, 100.0, 0.0);
        assert!(((r[1] - r[0]) / (r[3] - r[2]) - 2.0).abs() < 1e-12);
        assert!(r[2] <= 0.0 && r[3] >= 4.0);
        assert_eq!(equal_ranges([(f64::NAN, 0.0)], 10.0, 10.0, 0.1), [-1.0, 1.0, -1.0, 1.0]);
    }

    #[test]
    fn the_font_registers() {
        register_font().unwrap();
        register_font().unwrap();
    }
}
