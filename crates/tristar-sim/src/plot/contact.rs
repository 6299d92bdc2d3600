//! The paper's Figure 9: source and substitute objects as point samples, with the contact areas the three-step
//! alignment mapped onto the substitutes.

use nalgebra::Point3;
use plotters::coord::Shift;
use plotters::prelude::*;
use tristar_skill::{AlignmentResult, AlignmentStep, ContactAreas, ObjectGeometry, SubstitutionPlan};

use super::{FONT, Figure, PlotError, draw_err, equal_ranges};
use crate::Task;
use crate::scenario::TaskRun;

/// One substituted object: the source's samples and contact area, the substitute's samples, action part and
/// mapped contact area (indices into the samples), each in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectContact {
    /// The source object's name.
    pub source_name: String,
    /// The source's surface samples (m).
    pub source_points: Vec<Point3<f64>>,
    /// The source's contact area (learned from the demonstrations).
    pub source_contact: Vec<usize>,
    /// The substitute's name.
    pub substitute_name: String,
    /// The substitute's surface samples (m).
    pub substitute_points: Vec<Point3<f64>>,
    /// The substitute's action part (the segment holding contact area 1).
    pub substitute_action_part: Vec<usize>,
    /// The substitute's contact area, as mapped.
    pub substitute_contact: Vec<usize>,
    /// The alignment step that was chosen (`"global"` or `"local"`).
    pub step: String,
}

impl ObjectContact {
    /// The object's contact map from the source's samples and contact area and an alignment result.
    pub fn new(
        source: (&str, &[Point3<f64>], &[usize]),
        substitute: (&str, &[Point3<f64>]),
        alignment: &AlignmentResult,
    ) -> Self {
        Self {
            source_name: source.0.to_string(),
            source_points: source.1.to_vec(),
            source_contact: source.2.to_vec(),
            substitute_name: substitute.0.to_string(),
            substitute_points: substitute.1.to_vec(),
            substitute_action_part: alignment.substitute_action_part.clone(),
            substitute_contact: alignment.contact.clone(),
            step: match alignment.chosen {
                AlignmentStep::Global => "global",
                AlignmentStep::Local => "local",
            }
            .to_string(),
        }
    }
}

/// A Star 2 task's substitution, ready to draw: the tool's and (except for Infinite-Goal tasks, whose manipulandum
/// is not mapped) the manipulandum's contact maps.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMap {
    /// The task.
    pub task: Task,
    /// The substitution's label (`"pair 1"`).
    pub label: String,
    /// The tool.
    pub tool: ObjectContact,
    /// The manipulandum, when it was aligned.
    pub manipulandum: Option<ObjectContact>,
}

impl ContactMap {
    /// The contact map of a plan: the source's geometry and contact areas (the skill's), the substitutes' names
    /// and samples, and the three-step alignment's plan.
    pub fn new(
        task: Task,
        label: &str,
        source: (&str, &str, &ObjectGeometry, &ContactAreas),
        substitutes: (&str, &str, &[Point3<f64>], &[Point3<f64>]),
        plan: &SubstitutionPlan,
    ) -> Self {
        let (src_tool, src_man, g, areas) = source;
        let (sub_tool, sub_man, tool_points, man_points) = substitutes;
        Self {
            task,
            label: label.to_string(),
            tool: ObjectContact::new((src_tool, &g.tool_points, &areas.tool), (sub_tool, tool_points), &plan.tool),
            manipulandum: plan.manipulandum.as_ref().map(|m| {
                ObjectContact::new((src_man, &g.manipulandum_points, &areas.manipulandum), (sub_man, man_points), m)
            }),
        }
    }

    /// The contact map of a task run with substitutes; `None` for source objects or a skill without geometry.
    pub fn of(run: &TaskRun, label: &str) -> Option<Self> {
        let sub = run.substitution.as_ref()?;
        let skill = &run.setup.skill;
        let (g, areas) = (skill.geometry.as_ref()?, skill.contact_areas.as_ref()?);
        Some(Self::new(
            run.task(),
            label,
            (&run.setup.tool.spec.name, &run.setup.manipulandum.spec.name, g, areas),
            (&run.tool.spec.name, &run.manipulandum.spec.name, &sub.tool_points, &sub.manipulandum_points),
            &sub.plan,
        ))
    }
}

/// One panel: an object's samples with highlighted subsets.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ContactPanel {
    /// The caption.
    pub label: String,
    /// The samples (m).
    pub points: Vec<Point3<f64>>,
    /// The action part (drawn light).
    pub action_part: Vec<usize>,
    /// The contact area (drawn red).
    pub contact: Vec<usize>,
}

/// The paper's Figure 9 for one task: a row for the tool and one for the manipulandum, the source in the first
/// column and each substitute after it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ContactFigure {
    /// The title.
    pub title: String,
    /// Rows of panels.
    pub rows: Vec<Vec<ContactPanel>>,
}

impl ContactFigure {
    /// The figure of one task from its substitutions (the source taken from the first).
    pub(crate) fn of_task(task: Task, maps: &[ContactMap]) -> Self {
        let maps: Vec<&ContactMap> = maps.iter().filter(|m| m.task == task).collect();
        let row = |pick: &dyn Fn(&ContactMap) -> Option<&ObjectContact>| -> Vec<ContactPanel> {
            let objects: Vec<(&str, &ObjectContact)> =
                maps.iter().filter_map(|m| pick(m).map(|o| (m.label.as_str(), o))).collect();
            let Some((_, first)) = objects.first() else { return Vec::new() };
            let mut panels = vec![ContactPanel {
                label: format!("source: {}", first.source_name),
                points: first.source_points.clone(),
                action_part: Vec::new(),
                contact: first.source_contact.clone(),
            }];
            panels.extend(objects.iter().map(|(label, o)| ContactPanel {
                label: format!("{label}: {} ({})", o.substitute_name, o.step),
                points: o.substitute_points.clone(),
                action_part: o.substitute_action_part.clone(),
                contact: o.substitute_contact.clone(),
            }));
            panels
        };
        let rows: Vec<Vec<ContactPanel>> = [row(&|m| Some(&m.tool)), row(&|m| m.manipulandum.as_ref())]
            .into_iter()
            .filter(|r| !r.is_empty())
            .collect();
        Self { title: format!("{task}: contact areas, source and substitutes"), rows }
    }
}

const PANEL: u32 = 300;
const TITLE_H: u32 = 40;
/// At most this many plain (not highlighted) samples are drawn per panel, evenly strided.
const MAX_PLAIN: usize = 1500;

/// The two axes along which the points spread most, larger first.
fn view_axes(points: &[Point3<f64>]) -> (usize, usize) {
    let mut ext = [0.0f64; 3];
    for (a, e) in ext.iter_mut().enumerate() {
        let (lo, hi) =
            points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[a]), hi.max(p[a])));
        *e = if hi >= lo { hi - lo } else { 0.0 };
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| ext[b].total_cmp(&ext[a]));
    (order[0], order[1])
}

const AXIS: [&str; 3] = ["x", "y", "z"];

impl Figure for ContactFigure {
    fn is_empty(&self) -> bool {
        self.rows.iter().all(Vec::is_empty)
    }

    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        let cols = self.rows.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
        (cols * PANEL, self.rows.len().max(1) as u32 * PANEL + TITLE_H)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let cols = self.rows.iter().map(Vec::len).max().unwrap_or(0);
        if cols == 0 {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let body = area.titled(&self.title, (FONT, 20)).map_err(draw_err)?;
        let cells = body.split_evenly((self.rows.len(), cols));
        for (r, row) in self.rows.iter().enumerate() {
            for (c, panel) in row.iter().enumerate() {
                draw_panel(panel, &cells[r * cols + c])?;
            }
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(p: &ContactPanel, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
    let (a, b) = view_axes(&p.points);
    let mm = |q: &Point3<f64>| (q[a] * 1e3, q[b] * 1e3);
    let (w, h) = area.dim_in_pixel();
    let r = equal_ranges(p.points.iter().map(mm), w as f64 - 66.0, h as f64 - 80.0, 0.05);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.label, (FONT, 13))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(44)
        .build_cartesian_2d(r[0]..r[1], r[2]..r[3])
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} (mm)", AXIS[a]))
        .y_desc(format!("{} (mm)", AXIS[b]))
        .x_labels(4)
        .y_labels(4)
        .label_style((FONT, 10))
        .draw()
        .map_err(draw_err)?;
    let mut flag = vec![0u8; p.points.len()];
    for &i in &p.action_part {
        if let Some(f) = flag.get_mut(i) {
            *f = 1;
        }
    }
    for &i in &p.contact {
        if let Some(f) = flag.get_mut(i) {
            *f = 2;
        }
    }
    let plain: Vec<usize> = (0..p.points.len()).filter(|&i| flag[i] == 0).collect();
    let stride = plain.len().div_ceil(MAX_PLAIN).max(1);
    let grey = RGBColor(160, 160, 160);
    chart
        .draw_series(plain.iter().step_by(stride).map(|&i| Circle::new(mm(&p.points[i]), 1, grey.filled())))
        .map_err(draw_err)?;
    let action = RGBColor(120, 170, 230);
    chart
        .draw_series(
            (0..p.points.len()).filter(|&i| flag[i] == 1).map(|i| Circle::new(mm(&p.points[i]), 1, action.filled())),
        )
        .map_err(draw_err)?;
    chart
        .draw_series(
            (0..p.points.len())
                .filter(|&i| flag[i] == 2)
                .map(|i| Circle::new(mm(&p.points[i]), 2, RGBColor(214, 39, 40).filled())),
        )
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::testing;

    fn grid(nx: usize, ny: usize, scale: f64) -> Vec<Point3<f64>> {
        (0..nx * ny)
            .map(|i| Point3::new((i % nx) as f64 * scale, (i / nx) as f64 * 0.5 * scale, 0.001 * (i % 3) as f64))
            .collect()
    }

    fn object(name: &str, scale: f64) -> ObjectContact {
        let source_points = grid(40, 20, 0.002);
        let substitute_points = grid(30, 30, 0.002 * scale);
        ObjectContact {
            source_name: "gavel".into(),
            source_points,
            source_contact: (0..40).collect(),
            substitute_name: name.into(),
            substitute_points,
            substitute_action_part: (0..300).collect(),
            substitute_contact: (0..30).collect(),
            step: "local".into(),
        }
    }

    #[test]
    fn the_figure_has_the_source_then_each_substitute_and_is_written() {
        let maps = vec![
            ContactMap {
                task: Task::Knocking,
                label: "pair 1".into(),
                tool: object("mallet", 1.0),
                manipulandum: None,
            },
            ContactMap {
                task: Task::Knocking,
                label: "pair 2".into(),
                tool: object("toy_hammer", 0.6),
                manipulandum: Some(object("drum", 2.0)),
            },
            ContactMap { task: Task::Pushing, label: "pair 1".into(), tool: object("rake", 1.0), manipulandum: None },
        ];
        let fig = ContactFigure::of_task(Task::Knocking, &maps);
        assert_eq!(fig.rows.len(), 2);
        let labels: Vec<&str> = fig.rows[0].iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["source: gavel", "pair 1: mallet (local)", "pair 2: toy_hammer (local)"]);
        assert_eq!(fig.rows[1].len(), 2, "only pair 2 mapped its manipulandum");
        assert_eq!(fig.size(), (3 * PANEL, 2 * PANEL + TITLE_H));
        // The grid spreads along x, then y: the view shows x across and y up.
        assert_eq!(view_axes(&fig.rows[0][0].points), (0, 1));
        let dir = testing::dir("contact");
        testing::assert_valid(&fig.write(&dir.join("fig9_knocking")).unwrap());
        let empty = ContactFigure::of_task(Task::Cutting, &maps);
        assert!(matches!(empty.write(&dir.join("none")), Err(PlotError::Empty(_))));
        assert!(!dir.join("none.png").exists() && !dir.join("none.svg").exists(), "an empty figure leaves no file");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
