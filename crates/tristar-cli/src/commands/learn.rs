//! `tristar learn`: a skill from a folder of demonstrations (paper 2.2.1).
//!
//! Every `*.ron` file of the folder is read as a [`Demonstration`], in file-name order. With `--tool` and
//! `--manipulandum` meshes, both surfaces are sampled (3,000 points each, seeded, as the scenarios do) and the skill
//! gets contact areas, which `tristar substitute` needs.

use std::path::{Path, PathBuf};

use tristar_skill::{ContactAngles, Demonstration, LearnParams, ObjectGeometry, Skill};

use super::files::{read_mesh, read_text, write_atomic};
use super::{Exit, Failure, bad, finish};

/// Arguments of `tristar learn`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar learn models/demos/knocking -o knocking.ron
  tristar learn models/demos/pushing -o pushing.ron --tool models/objects/plunger.obj --manipulandum models/objects/puck.obj

Demonstrations are RON files (models/demos/<task>/demo_NN.ron): task, tool and manipulandum ids, the
manipulandum's start and goal poses and the tool's keyframes t_world_tool. The meshes, in each object's own frame,
give the skill contact areas (needed by `tristar substitute`).")]
pub struct Args {
    /// The folder of demonstrations (every *.ron file in it).
    #[arg(value_name = "DEMOS_DIR")]
    pub demos: PathBuf,
    /// Where to write the skill (RON).
    #[arg(short = 'o', long = "output", value_name = "SKILL.ron")]
    pub output: PathBuf,
    /// The tool's mesh (OBJ, PLY or STL, metres, in the tool frame of the demonstrations), for contact areas.
    #[arg(long, value_name = "MESH", requires = "manipulandum")]
    pub tool: Option<PathBuf>,
    /// The manipulandum's mesh, for contact areas.
    #[arg(long, value_name = "MESH", requires = "tool")]
    pub manipulandum: Option<PathBuf>,
    /// Points sampled on each mesh for contact areas.
    #[arg(long, default_value_t = 3000, value_name = "N")]
    pub samples: usize,
}

/// Reads every `*.ron` demonstration of `dir`, in file-name order.
pub fn read_demos(dir: &Path) -> Result<Vec<Demonstration>, Failure> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| bad(format!("{}: cannot read the demonstrations folder: {e}", dir.display())))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(bad(format!(
            "{}: no demonstration (*.ron) files: learning needs at least 2 demonstrations, got 0",
            dir.display()
        )));
    }
    files
        .iter()
        .map(|f| {
            let text = read_text(f, "demonstration")?;
            Demonstration::from_ron(&text).map_err(|e| bad(format!("{}: {e}", f.display())))
        })
        .collect()
}

fn sample(path: &Path, flag: &str, n: usize, seed: u64) -> Result<Vec<nalgebra::Point3<f64>>, Failure> {
    let mesh = read_mesh(path, flag)?;
    let cloud = tristar_percept::sampling::sample_uniform(&mesh, n, seed)
        .map_err(|e| bad(format!("{flag} {}: {e}", path.display())))?;
    Ok(cloud.points().to_vec())
}

fn angles_text(a: &ContactAngles) -> String {
    match a {
        ContactAngles::Discrete(v) if v.len() == 1 => "a unique contact pose".to_string(),
        ContactAngles::Discrete(v) => {
            let d: Vec<String> = v.iter().map(|x| format!("{:.1}", x.to_degrees())).collect();
            format!("{} discrete contact poses at {} deg", v.len(), d.join(", "))
        }
        ContactAngles::Range(arc) => format!(
            "a range of contact poses, {:.1} deg wide from {:.1} deg",
            arc.width.to_degrees(),
            arc.start.to_degrees()
        ),
    }
}

/// A few lines on what was learned: category, template motions, contact class, contact areas, exclusions.
pub fn summary(skill: &Skill) -> String {
    let mut s = String::new();
    let r = &skill.report;
    s += &format!(
        "task {} (tool {}, manipulandum {}): {:?}, from {} demonstrations\n",
        skill.task, skill.tool, skill.manipulandum, skill.category, r.demonstrations
    );
    let motions: Vec<String> = skill
        .template
        .functional
        .iter()
        .map(|m| {
            if m.axis.is_translation() {
                format!("translation {:.1} mm", m.theta * 1e3)
            } else {
                let pitch = m.axis.omega().dot(m.axis.v());
                if pitch.abs() > 1e-6 {
                    format!("screw {:.1} deg, pitch {:.2} mm/rad", m.theta.to_degrees(), pitch * 1e3)
                } else {
                    format!("rotation {:.1} deg", m.theta.to_degrees())
                }
            }
        })
        .collect();
    if motions.is_empty() {
        s += &format!(
            "template: the functional component runs from the contact pose to the goal-implied pose (Pose-Based; \
             preparation and finishing averaged over {} demonstrations)\n",
            r.template_from.len()
        );
    } else {
        s += &format!(
            "template: {} functional motion(s): {} (averaged over {} demonstrations)\n",
            motions.len(),
            motions.join("; "),
            r.template_from.len()
        );
    }
    let axis = skill.contact.axis.direction();
    s += &format!(
        "contact class: {} about axis ({:.3}, {:.3}, {:.3}) in the tool frame (from {} demonstrations{})\n",
        angles_text(&skill.contact.angles),
        axis.x,
        axis.y,
        axis.z,
        r.contact_from.len(),
        skill.contact.ks_p_value.map(|p| format!(", KS p = {p:.3}")).unwrap_or_default()
    );
    match &skill.contact_areas {
        Some(a) => {
            s += &format!(
                "contact areas: {} tool points, {} manipulandum points (contact distance {:.1} mm)\n",
                a.tool.len(),
                a.manipulandum.len(),
                a.contact_distance * 1e3
            )
        }
        None => s += "contact areas: none (give --tool and --manipulandum meshes to learn them)\n",
    }
    for e in &r.excluded {
        s += &format!("excluded demonstration {} at {}: {}\n", e.index, e.stage, e.reason);
    }
    s
}

fn learn(args: &Args) -> Result<Exit, Failure> {
    let demos = read_demos(&args.demos)?;
    let geometry = match (&args.tool, &args.manipulandum) {
        (Some(t), Some(m)) => {
            if args.samples == 0 {
                return Err(bad("--samples: must be at least 1"));
            }
            Some(ObjectGeometry {
                tool_points: sample(t, "--tool", args.samples, 11)?,
                manipulandum_points: sample(m, "--manipulandum", args.samples, 12)?,
            })
        }
        _ => None,
    };
    let skill = Skill::learn(&demos, geometry.as_ref(), &LearnParams::default())
        .map_err(|e| bad(format!("{}: {e}", args.demos.display())))?;
    let text = skill.to_ron().map_err(|e| bad(e.to_string()))?;
    write_atomic(&args.output, text.as_bytes(), "-o")?;
    print!("{}", summary(&skill));
    println!("wrote {}", args.output.display());
    Ok(Exit::Success)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(learn(args))
}
