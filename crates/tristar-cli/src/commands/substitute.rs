//! `tristar substitute`: how a skill maps onto a substitute tool and manipulandum (Star 2, paper 2.3): the
//! three-step alignment of each substitute against the skill's source object (`tristar_skill::plan_substitution`),
//! printing `t_srctool_subtool`, `t_srcman_subman` (the identity for Infinite-Goal tasks), the functional scale and
//! the contact areas; `--picture` draws them; `--save` keeps the substitution (RON) for `tristar apply
//! --substitution`.

use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use serde_json::{Value, json};
use tristar_skill::alignment::{AlignmentObject, AlignmentResult, AlignmentStep, ThreeStepAlignment};
use tristar_skill::substitute::{SubstituteObjects, SubstitutionPlan, plan_substitution};
use tristar_skill::{ContactAreas, ObjectGeometry, Skill};

use super::files::{read_mesh, read_skill, write_atomic};
use super::segment::SummaryFormat;
use super::svg::{Panel, picture};
use super::{Exit, Failure, bad, finish, pose_values};

/// Arguments of `tristar substitute`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar substitute --skill knocking.ron --tool models/objects/mallet.obj --manipulandum models/objects/wood_block.obj
  tristar substitute --skill knocking.ron --tool models/objects/toy_hammer.obj \\
      --manipulandum models/objects/gavel_target.obj --format json --picture mapping.svg
  tristar substitute --skill knocking.ron --tool models/objects/mallet.obj --manipulandum models/objects/wood_block.obj \\
      --segment 3,0.3 --source-tool models/objects/gavel.obj --save mallet.substitution.ron
  tristar substitute --skill knocking.ron --tool models/objects/mallet.obj --manipulandum models/objects/wood_block.obj \\
      --sweep --source-tool models/objects/gavel.obj
  tristar substitute --skill knocking.ron --tool models/objects/wooden_spoon.obj --manipulandum models/objects/tin_can.obj \\
      --tool-handle 0,0.0015,-0.0695 --source-handle 0,0,-0.0409

The skill must have been learned with --tool and --manipulandum meshes (it needs their contact areas). The handles
are the objects' `handle` features (models/objects/*.ron) where the robot holds them. Poses are
x,y,z,qx,qy,qz,qw (metres, quaternion x y z w); t_srctool_subtool is the substitute tool's frame in the source
tool's.")]
pub struct Args {
    /// The skill (RON, learned with meshes).
    #[arg(long, value_name = "SKILL.ron")]
    pub skill: PathBuf,
    /// The substitute tool's mesh (in its own frame, metres).
    #[arg(long, value_name = "MESH")]
    pub tool: PathBuf,
    /// The substitute manipulandum's mesh.
    #[arg(long, value_name = "MESH")]
    pub manipulandum: PathBuf,
    /// Points sampled on each substitute.
    #[arg(long, default_value_t = 3000, value_name = "N")]
    pub samples: usize,
    /// Segment the substitute tool (and, with --source-tool, the source tool) with k clusters and smoothness λ,
    /// K,LAMBDA, so the action part is the segment holding the contact area. Default: no segmentation (the
    /// action part is the contact area).
    #[arg(long, value_name = "K,LAMBDA", conflicts_with = "sweep")]
    pub segment: Option<String>,
    /// Segment the substitute tool (and, with --source-tool, the source tool) by the paper's sweep (k = 2..8,
    /// λ = 0.1..0.7, the segment count by the paper's rule), as the scenarios do.
    #[arg(long)]
    pub sweep: bool,
    /// The source tool's mesh the skill was learned with, to segment its sampled points (with --segment or
    /// --sweep).
    #[arg(long, value_name = "MESH")]
    pub source_tool: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    pub format: SummaryFormat,
    /// Draw the source and substitute objects with their contact areas as SVG (atomically).
    #[arg(long, value_name = "FILE.svg")]
    pub picture: Option<PathBuf>,
    /// Write the substitution (RON) for `tristar apply --substitution` (atomically).
    #[arg(long, value_name = "FILE.ron")]
    pub save: Option<PathBuf>,
    /// Where the robot holds the substitute tool, a point x,y,z in its frame (m; on its handle). With
    /// --source-handle, the alignment keeps the two held points together and the tool held the same way round (the
    /// scenarios' priors), and decides between a flat tool's two faces by how its contact area fits as held.
    #[arg(long, value_name = "X,Y,Z", requires = "source_handle", allow_hyphen_values = true)]
    pub tool_handle: Option<String>,
    /// Where the source tool was held, a point x,y,z in the source tool's frame (m); with --tool-handle.
    #[arg(long, value_name = "X,Y,Z", requires = "tool_handle", allow_hyphen_values = true)]
    pub source_handle: Option<String>,
}

fn point(text: &Option<String>, flag: &str) -> Result<Option<Point3<f64>>, Failure> {
    let Some(t) = text else { return Ok(None) };
    match super::parse_list(t, flag).map_err(bad)?.as_slice() {
        [x, y, z] => Ok(Some(Point3::new(*x, *y, *z))),
        v => Err(bad(format!("{flag}: expected x,y,z (three numbers, m), got {}", v.len()))),
    }
}

fn sample(
    mesh: &tristar_percept::TriangleMesh,
    n: usize,
    seed: u64,
    flag: &str,
    path: &std::path::Path,
) -> Result<Vec<Point3<f64>>, Failure> {
    tristar_percept::sampling::sample_uniform(mesh, n, seed)
        .map(|c| c.points().to_vec())
        .map_err(|e| bad(format!("{flag} {}: {e}", path.display())))
}

fn labels(
    mesh: &tristar_percept::TriangleMesh,
    points: &[Point3<f64>],
    k: usize,
    lambda: f64,
    flag: &str,
    path: &std::path::Path,
) -> Result<Vec<usize>, Failure> {
    use tristar_percept::segmentation::{SegmentParams, label_points, segment};
    let at = |e: tristar_percept::PerceptError| bad(format!("{flag} {}: segmenting: {e}", path.display()));
    let s = segment(mesh, k, lambda, &SegmentParams::default()).map_err(at)?;
    label_points(mesh, &s, points).map_err(at)
}

/// How the tools are segmented.
#[derive(Debug, Clone, Copy)]
enum Segmenting {
    /// One run with k clusters and smoothness λ.
    Once(usize, f64),
    /// The paper's sweep.
    Sweep,
}

fn labels_by(
    how: Segmenting,
    mesh: &tristar_percept::TriangleMesh,
    points: &[Point3<f64>],
    flag: &str,
    path: &std::path::Path,
) -> Result<Vec<usize>, Failure> {
    match how {
        Segmenting::Once(k, l) => labels(mesh, points, k, l, flag, path),
        Segmenting::Sweep => tristar_percept::segmentation::segment_labels(mesh, points)
            .map_err(|e| bad(format!("{flag} {}: segmenting: {e}", path.display()))),
    }
}

fn centroid(points: &[Point3<f64>], idx: &[usize]) -> Option<[f64; 3]> {
    if idx.is_empty() {
        return None;
    }
    let c = idx.iter().fold(nalgebra::Vector3::zeros(), |s, &i| s + points[i].coords) / idx.len() as f64;
    Some([c.x, c.y, c.z])
}

fn pose7(t: &tristar_geom::Pose) -> [f64; 7] {
    let (p, q) = pose_values(t);
    [p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
}

fn step(s: AlignmentStep) -> &'static str {
    match s {
        AlignmentStep::Global => "global",
        AlignmentStep::Local => "local",
    }
}

fn finite(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn alignment_json(a: &AlignmentResult, points: &[Point3<f64>]) -> Value {
    json!({
        "t_src_sub": pose7(&a.t_src_sub),
        "chosen_step": step(a.chosen),
        "contact_points": a.contact.len(),
        "contact_centroid": centroid(points, &a.contact),
        "global_similarity": finite(a.global.similarity),
        "local_similarity": a.local.as_ref().ok().map(|l| finite(l.similarity)),
        "local_failure": a.local.as_ref().err(),
        "action_part_points": a.substitute_action_part.len(),
    })
}

fn pose_text(t: &tristar_geom::Pose) -> String {
    let v = pose7(t);
    let angle = t.rotation.angle().to_degrees();
    format!(
        "{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4} (rotation {angle:.1} deg)",
        v[0], v[1], v[2], v[3], v[4], v[5], v[6]
    )
}

/// How `--segment K,LAMBDA` or `--sweep` asks for the substitute tool to be segmented.
fn segmenting(args: &Args) -> Result<Option<Segmenting>, Failure> {
    let segment = match &args.segment {
        None => None,
        Some(t) => {
            let parts: Vec<&str> = t.split(',').map(str::trim).collect();
            let (Some(k), Some(l), 2) = (
                parts.first().and_then(|s| s.parse::<usize>().ok()),
                parts.get(1).and_then(|s| s.parse::<f64>().ok()),
                parts.len(),
            ) else {
                return Err(bad(format!("--segment: expected K,LAMBDA (e.g. 3,0.3), got `{t}`")));
            };
            if k == 0 || !(0.0..=1.0).contains(&l) {
                return Err(bad(format!("--segment: k must be >= 1 and λ within [0, 1], got `{t}`")));
            }
            Some(Segmenting::Once(k, l))
        }
    };
    Ok(if args.sweep { Some(Segmenting::Sweep) } else { segment })
}

/// What a substitution planned, for its summary.
struct Run<'a> {
    skill: &'a Skill,
    plan: &'a SubstitutionPlan,
    tool_points: &'a [Point3<f64>],
    man_points: &'a [Point3<f64>],
    source_areas: &'a ContactAreas,
}

impl Run<'_> {
    fn json(&self, args: &Args) -> Value {
        let Run { skill, plan, tool_points, man_points, source_areas } = self;
        let sub = &plan.substitution;
        json!({
            "skill": args.skill.display().to_string(),
            "task": skill.task,
            "category": format!("{:?}", skill.category),
            "t_srctool_subtool": pose7(&sub.t_srctool_subtool),
            "t_srcman_subman": pose7(&sub.t_srcman_subman),
            "functional_scale": sub.functional_scale,
            "tool": alignment_json(&plan.tool, tool_points),
            "manipulandum": plan.manipulandum.as_ref().map(|m| alignment_json(m, man_points)),
            "source_contact_points": { "tool": source_areas.tool.len(), "manipulandum": source_areas.manipulandum.len() },
            "support": plan.support.map(|r| json!({
                "clearance": r.clearance,
                "reaches": r.reaches(),
                "down_tool": [r.down_tool.x, r.down_tool.y, r.down_tool.z],
            })),
        })
    }

    fn text(&self, args: &Args) -> String {
        let Run { skill, plan, tool_points, man_points, .. } = self;
        let sub = &plan.substitution;
        let mut s = String::new();
        let _ = writeln!(s, "{} ({:?}): {} -> {}", skill.task, skill.category, skill.tool, args.tool.display());
        let _ = writeln!(s, "t_srctool_subtool {}", pose_text(&sub.t_srctool_subtool));
        let t = &plan.tool;
        let _ = writeln!(
            s,
            "  tool contact area: {} of {} points, centred at {} m in the substitute's frame; {} step chosen",
            t.contact.len(),
            tool_points.len(),
            centroid(tool_points, &t.contact)
                .map(|c| format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2]))
                .unwrap_or_else(|| "(none)".into()),
            step(t.chosen)
        );
        match &plan.manipulandum {
            Some(m) => {
                let _ = writeln!(s, "t_srcman_subman {}", pose_text(&sub.t_srcman_subman));
                let _ = writeln!(
                    s,
                    "  manipulandum contact area: {} of {} points, {} step chosen",
                    m.contact.len(),
                    man_points.len(),
                    step(m.chosen)
                );
            }
            None => {
                let _ = writeln!(s, "t_srcman_subman identity (an Infinite-Goal task needs no manipulandum mapping)");
            }
        }
        let _ = writeln!(s, "functional scale {:.3}", sub.functional_scale);
        match plan.support {
            Some(r) if r.reaches() => {
                let _ = writeln!(
                    s,
                    "the motion reaches the table (the source tool {:.1} mm from it): the substitute tool is placed \
                     as low as the source's contact area, the manipulandum on the same table",
                    r.clearance * 1e3
                );
            }
            Some(r) => {
                let _ = writeln!(s, "the motion stays {:.1} mm above the table", r.clearance * 1e3);
            }
            None => {}
        }
        for (p, what) in [(&args.picture, "picture"), (&args.save, "substitution")] {
            if let Some(p) = p {
                let _ = writeln!(s, "wrote the {what} {}", p.display());
            }
        }
        s
    }
}

/// The four panels of `--picture`: source and substitute, tool and manipulandum, contact areas marked.
struct Panels<'a> {
    skill: &'a Skill,
    geometry: &'a ObjectGeometry,
    source_areas: &'a ContactAreas,
    plan: &'a SubstitutionPlan,
    tool_points: &'a [Point3<f64>],
    man_points: &'a [Point3<f64>],
}

impl Panels<'_> {
    fn picture(&self, args: &Args) -> String {
        let Panels { skill, geometry, source_areas, plan, tool_points, man_points } = self;
        let man_contact = plan.manipulandum.as_ref().map(|m| m.contact.clone()).unwrap_or_default();
        let panels = [
            (format!("source tool {}", skill.tool), &geometry.tool_points[..], &source_areas.tool[..]),
            (format!("substitute tool {}", args.tool.display()), tool_points, &plan.tool.contact[..]),
            (
                format!("source manipulandum {}", skill.manipulandum),
                &geometry.manipulandum_points,
                &source_areas.manipulandum,
            ),
            (format!("substitute manipulandum {}", args.manipulandum.display()), man_points, &man_contact),
        ]
        .map(|(title, points, contact)| Panel { title, points, contact });
        picture(&panels, 2)
    }
}

fn substitute(args: &Args) -> Result<Exit, Failure> {
    if args.samples == 0 {
        return Err(bad("--samples: must be at least 1"));
    }
    let segment = segmenting(args)?;
    if args.source_tool.is_some() && segment.is_none() {
        return Err(bad("--source-tool: only used to segment the source tool, with --segment or --sweep"));
    }
    let skill = read_skill(&args.skill)?;
    let Some(geometry) = &skill.geometry else {
        return Err(bad(format!(
            "{}: the skill has no object geometry; learn it with --tool and --manipulandum meshes",
            args.skill.display()
        )));
    };
    let Some(source_areas) = &skill.contact_areas else {
        return Err(bad(format!("{}: the skill has no contact areas", args.skill.display())));
    };
    let tool_mesh = read_mesh(&args.tool, "--tool")?;
    let man_mesh = read_mesh(&args.manipulandum, "--manipulandum")?;
    let tool_points = sample(&tool_mesh, args.samples, 21, "--tool", &args.tool)?;
    let man_points = sample(&man_mesh, args.samples, 22, "--manipulandum", &args.manipulandum)?;
    let (tool_labels, source_labels) = match segment {
        None => (None, None),
        Some(how) => {
            let t = labels_by(how, &tool_mesh, &tool_points, "--tool", &args.tool)?;
            let s = match &args.source_tool {
                Some(p) => {
                    let m = read_mesh(p, "--source-tool")?;
                    Some(labels_by(how, &m, &geometry.tool_points, "--source-tool", p)?)
                }
                None => None,
            };
            (Some(t), s)
        }
    };
    let objects = SubstituteObjects {
        tool: AlignmentObject {
            points: &tool_points,
            segments: tool_labels.as_deref(),
            anchor: point(&args.tool_handle, "--tool-handle")?,
        },
        manipulandum: AlignmentObject::new(&man_points),
        source_tool_segments: source_labels.as_deref(),
        source_tool_anchor: point(&args.source_handle, "--source-handle")?,
    };
    // The manipulanda rest upright on the table (the world's z is up), as in the scenarios: a mapping that turns
    // the substitute manipulandum over would put the tool's trajectory under the table top, where the arm's
    // collision model refuses it (the wooden block was mapped upside down, the mallet struck it from below).
    let params = ThreeStepAlignment { manipulandum_up: Some(Vector3::z()), ..ThreeStepAlignment::default() };
    let plan = plan_substitution(&skill, &objects, &params)
        .map_err(|e| Failure::NotExecutable(format!("{}: {e}", args.tool.display())))?;
    let sub = &plan.substitution;
    if let Some(p) = &args.save {
        let text = ron::ser::to_string_pretty(sub, ron::ser::PrettyConfig::default())
            .map_err(|e| bad(format!("--save: {e}")))?;
        write_atomic(p, text.as_bytes(), "--save")?;
    }
    if let Some(p) = &args.picture {
        let panels = Panels {
            skill: &skill,
            geometry,
            source_areas,
            plan: &plan,
            tool_points: &tool_points,
            man_points: &man_points,
        };
        write_atomic(p, panels.picture(args).as_bytes(), "--picture")?;
    }
    let run = Run { skill: &skill, plan: &plan, tool_points: &tool_points, man_points: &man_points, source_areas };
    match args.format {
        SummaryFormat::Json => println!("{}", run.json(args)),
        SummaryFormat::Text => print!("{}", run.text(args)),
    }
    Ok(Exit::Success)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(substitute(args))
}
