//! `tristar perceive`: the objects on the table in one or more calibrated depth views
//! (`tristar_percept::scene::find_objects`): the table removed, the objects clustered, the known meshes registered
//! to the clusters they fit, the rest kept as unknown objects' partial clouds.
//!
//! `-o scene.ron` writes a `SceneObjects` (docs/formats.md, "Perceived scene"); `--clusters DIR` writes each object's
//! points as `DIR/object_<n>.ply`; `--task-config NAME=OUT.ron` a task configuration for `tristar apply` at a known
//! object's pose; `--picture FILE.svg` draws the scene from above. Exit 0 when every known mesh was
//! found, 1 when one fits nothing (the scene is still written), 2 for bad input: a file that cannot be read, an
//! intrinsics file that does not match its image, a view with no depth in range.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde_json::json;
use tristar_percept::camera::read_camera;
use tristar_percept::depth::read_world_cloud;
use tristar_percept::scene::{KnownObject, ObjectsParams, SceneObjects, View, find_objects};

use super::files::{read_mesh, write_atomic, write_atomic_with};
use super::{Exit, Failure, Format, bad, finish, parse_list};

/// Arguments of `tristar perceive`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar perceive --depth left.png --camera left.ron --known puck=models/objects/puck.obj -o scene.ron
  tristar perceive --depth left.png --camera left.ron --depth right.npy --camera right.yaml \\
      --known duck=models/objects/duck.obj --known bowl=models/objects/large_bowl.obj --picture scene.svg

Each --depth is a view: a 16-bit PNG (units of --depth-scale, 0 = none) or a .npy (float metres, or uint16 units),
with its --camera (RON, or a ROS camera_info YAML with a t_world_camera key), given in the same order. The world
frame must be the table frame: z up, the table top at z = 0.")]
pub struct Args {
    /// A depth image, one per view (repeat for more views).
    #[arg(long = "depth", value_name = "D.png", required = true)]
    pub depth: Vec<PathBuf>,
    /// The camera of each view, in the order of --depth.
    #[arg(long = "camera", value_name = "C.ron", required = true)]
    pub camera: Vec<PathBuf>,
    /// The same camera's image of the empty table, per view (optional; all views or none).
    #[arg(long = "background", value_name = "B.png")]
    pub background: Vec<PathBuf>,
    /// Metres per unit of integer depth images.
    #[arg(long, value_name = "M", default_value_t = tristar_percept::depth::MILLIMETRES)]
    pub depth_scale: f64,
    /// Depths outside MIN,MAX (m, along the optical axis) are dropped.
    #[arg(long, value_name = "MIN,MAX", default_value = "0.1,5.0")]
    pub range: String,
    /// A known object: NAME=MESH (repeat for more).
    #[arg(long = "known", value_name = "NAME=MESH")]
    pub known: Vec<String>,
    /// Only points inside this box are looked at: X0,Y0,Z0,X1,Y1,Z1 (m, world frame). Default ±1 m, -0.1 to 1 m up.
    #[arg(long, value_name = "BOX")]
    pub workspace: Option<String>,
    /// Seed of the random choices (RANSAC, the model samples).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the scene (RON).
    #[arg(short = 'o', long = "output", value_name = "scene.ron")]
    pub output: Option<PathBuf>,
    /// Write each object's points as DIR/object_<n>.ply.
    #[arg(long, value_name = "DIR")]
    pub clusters: Option<PathBuf>,
    /// Write a task configuration for `tristar apply` from a known object's perceived pose: NAME=OUT.ron (start and
    /// goal both at the pose; edit the goal for a goal-based task). Repeatable.
    #[arg(long = "task-config", value_name = "NAME=OUT.ron")]
    pub task_config: Vec<String>,
    /// Draw the scene from above (SVG).
    #[arg(long, value_name = "FILE.svg")]
    pub picture: Option<PathBuf>,
    /// Summary format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn views(args: &Args) -> Result<Vec<View>, Failure> {
    if args.depth.len() != args.camera.len() {
        return Err(bad(format!(
            "--camera: {} cameras for {} depth images; give one --camera per --depth, in the same order",
            args.camera.len(),
            args.depth.len()
        )));
    }
    if !args.background.is_empty() && args.background.len() != args.depth.len() {
        return Err(bad(format!(
            "--background: {} backgrounds for {} views; give one per view or none",
            args.background.len(),
            args.depth.len()
        )));
    }
    let range = parse_list(&args.range, "--range")?;
    let [min, max] = range[..] else {
        return Err(bad(format!("--range: expected MIN,MAX, got `{}`", args.range)));
    };
    let cloud = |depth: &Path, camera: &tristar_percept::camera::Camera, flag: &str| {
        read_world_cloud(depth, camera, args.depth_scale, min, max).map_err(|e| bad(format!("{flag}: {e}")))
    };
    let mut out = Vec::with_capacity(args.depth.len());
    for (i, (d, c)) in args.depth.iter().zip(&args.camera).enumerate() {
        let camera = read_camera(c).map_err(|e| bad(format!("--camera: {e}")))?;
        let background = match args.background.get(i) {
            Some(b) => Some(cloud(b, &camera, "--background")?),
            None => None,
        };
        out.push(View { cloud: cloud(d, &camera, "--depth")?, background });
    }
    Ok(out)
}

fn known(args: &Args) -> Result<Vec<KnownObject>, Failure> {
    let mut out: Vec<KnownObject> = Vec::new();
    for k in &args.known {
        let Some((name, path)) = k.split_once('=').filter(|(n, p)| !n.is_empty() && !p.is_empty()) else {
            return Err(bad(format!("--known: expected NAME=MESH, got `{k}`")));
        };
        if out.iter().any(|o| o.name == name) {
            return Err(bad(format!("--known: `{name}` is given twice")));
        }
        out.push(KnownObject { name: name.to_string(), mesh: read_mesh(Path::new(path), "--known")? });
    }
    Ok(out)
}

fn params(args: &Args) -> Result<ObjectsParams, Failure> {
    let mut p = ObjectsParams::default();
    p.estimation.scene.seed = args.seed;
    if let Some(w) = &args.workspace {
        let v = parse_list(w, "--workspace")?;
        let [x0, y0, z0, x1, y1, z1] = v[..] else {
            return Err(bad(format!("--workspace: expected X0,Y0,Z0,X1,Y1,Z1, got `{w}`")));
        };
        if !(x0 < x1 && y0 < y1 && z0 < z1) {
            return Err(bad(format!("--workspace: the first corner must be below the second on every axis: `{w}`")));
        }
        p.estimation.scene.workspace.min = Point3::new(x0, y0, z0);
        p.estimation.scene.workspace.max = Point3::new(x1, y1, z1);
    }
    Ok(p)
}

/// The scene from above: each object's points, known ones in colour with their names.
fn picture(scene: &SceneObjects, known: &[KnownObject]) -> String {
    let pts: Vec<Point3<f64>> = scene.objects.iter().flat_map(|o| o.cloud.points().iter().copied()).collect();
    let (mut lo, mut hi) = (Point3::new(-0.1, -0.1, 0.0), Point3::new(0.1, 0.1, 0.0));
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let (size, margin) = (640.0, 40.0);
    let scale = (size - 2.0 * margin) / (hi.x - lo.x).max(hi.y - lo.y).max(1e-6);
    // x to the right, y up
    let at = |p: &Point3<f64>| (margin + (p.x - lo.x) * scale, size - margin - (p.y - lo.y) * scale);
    let colours = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{size}\" viewBox=\"0 0 {size} {size}\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-family=\"sans-serif\" font-size=\"13\">top view, x right, y up; {} objects</text>\n",
        scene.objects.len()
    );
    for (i, o) in scene.objects.iter().enumerate() {
        let colour = if o.known.is_some() { colours[i % colours.len()] } else { "#999999" };
        let step = (o.cloud.len() / 2000).max(1);
        for p in o.cloud.points().iter().step_by(step) {
            let (x, y) = at(p);
            let _ = writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"1\" fill=\"{colour}\"/>");
        }
        if let Some(k) = &o.known
            && let Some(mesh) = known.iter().find(|m| m.name == k.name)
        {
            // the posed mesh's outline: its vertices from above, sparsely
            let step = (mesh.mesh.vertices().len() / 400).max(1);
            for v in mesh.mesh.vertices().iter().step_by(step) {
                let (x, y) = at(&(k.t_world_object * v));
                let _ = writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"0.6\" fill=\"black\" opacity=\"0.4\"/>");
            }
        }
        let (x, y) = at(&o.centroid);
        let label = o
            .known
            .as_ref()
            .map_or_else(|| format!("object {i} (unknown)"), |k| format!("{} ({:.2})", k.name, k.fitness));
        let _ = writeln!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" font-family=\"sans-serif\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            y - 12.0,
            label.replace('&', "&amp;").replace('<', "&lt;")
        );
    }
    s + "</svg>\n"
}

fn summary(scene: &SceneObjects, params: &ObjectsParams, format: Format) -> String {
    let (tilt, height) = scene.table_frame_error();
    match format {
        Format::Json => {
            let objects: Vec<_> = scene
                .objects
                .iter()
                .map(|o| {
                    let known = o.known.as_ref().map(|k| {
                        let (p, q) = super::pose_values(&k.t_world_object);
                        json!({ "name": k.name, "position": p, "quaternion_xyzw": q, "fitness": k.fitness,
                                "inlier_rmse": k.inlier_rmse, "equivalent_turns_deg": k.equivalent_turns_deg })
                    });
                    json!({ "points": o.points, "points_per_view": o.points_per_view,
                            "centroid": [o.centroid.x, o.centroid.y, o.centroid.z], "known": known })
                })
                .collect();
            json!({ "table": { "tilt_deg": tilt.to_degrees(), "height_m": height, "inliers": scene.table.inliers },
                    "objects": objects, "not_found": scene.not_found })
            .to_string()
                + "\n"
        }
        Format::Text => {
            let mut s = format!(
                "table: {} points, {:.2} deg from level, {:.1} mm from z = 0\n",
                scene.table.inliers,
                tilt.to_degrees(),
                height * 1e3
            );
            for (i, o) in scene.objects.iter().enumerate() {
                let c = o.centroid;
                let _ = write!(s, "object {i}: {} points at ({:.3}, {:.3}, {:.3}) m", o.points, c.x, c.y, c.z);
                match &o.known {
                    Some(k) => {
                        let (p, q) = super::pose_values(&k.t_world_object);
                        let steps = (std::f64::consts::TAU / params.ambiguity_step).round() as usize;
                        let turns = if k.equivalent_turns_deg.is_empty() {
                            "pinned down".to_string()
                        } else if 2 * k.equivalent_turns_deg.len() >= steps {
                            "as good turned by any angle (a solid of revolution, as seen)".to_string()
                        } else {
                            let t: Vec<String> = k.equivalent_turns_deg.iter().map(|t| format!("{t:.0}")).collect();
                            format!("as good turned by {} deg", t.join(", "))
                        };
                        let _ = writeln!(
                            s,
                            ": {} at {:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}, fitness {:.3}, rmse {:.2} mm, {turns}",
                            k.name,
                            p[0],
                            p[1],
                            p[2],
                            q[0],
                            q[1],
                            q[2],
                            q[3],
                            k.fitness,
                            k.inlier_rmse * 1e3
                        );
                    }
                    None => s.push_str(": unknown\n"),
                }
            }
            for n in &scene.not_found {
                let _ = writeln!(s, "not found: {n} fits no object");
            }
            s
        }
    }
}

/// The `--task-config` requests, NAME and OUT.ron each, every NAME one of `known`.
fn task_configs<'a>(args: &'a Args, known: &[KnownObject]) -> Result<Vec<(&'a str, &'a str)>, Failure> {
    args.task_config
        .iter()
        .map(|spec| {
            let Some((name, path)) = spec.split_once('=').filter(|(n, p)| !n.is_empty() && !p.is_empty()) else {
                return Err(bad(format!("--task-config: expected NAME=OUT.ron, got `{spec}`")));
            };
            if !known.iter().any(|k| k.name == name) {
                return Err(bad(format!("--task-config: `{name}` is not one of the --known objects")));
            }
            Ok((name, path))
        })
        .collect()
}

fn run_inner(args: &Args) -> Result<Exit, Failure> {
    let views = views(args)?;
    let known = known(args)?;
    let task_configs = task_configs(args, &known)?;
    let params = params(args)?;
    let scene = find_objects(&views, &known, &params).map_err(|e| bad(format!("the views: {e}")))?;
    if let Some(out) = &args.output {
        let text = ron::ser::to_string_pretty(&scene, ron::ser::PrettyConfig::default())
            .map_err(|e| bad(format!("-o: cannot write the scene: {e}")))?;
        write_atomic(out, (text + "\n").as_bytes(), "-o")?;
    }
    if let Some(dir) = &args.clusters {
        std::fs::create_dir_all(dir).map_err(|e| bad(format!("--clusters {}: {e}", dir.display())))?;
        for (i, o) in scene.objects.iter().enumerate() {
            let path = dir.join(format!("object_{i}.ply"));
            write_atomic_with(&path, "--clusters", |tmp| {
                tristar_percept::io::write_ply_cloud(
                    tmp,
                    &o.cloud,
                    tristar_percept::io::PlyEncoding::BinaryLittleEndian,
                )
                .map_err(|e| e.to_string())
            })?;
        }
    }
    for (name, path) in &task_configs {
        let Some(pose) = scene.objects.iter().filter_map(|o| o.known.as_ref()).find(|k| k.name == *name) else {
            continue; // reported below as not found
        };
        let config = tristar_skill::TaskConfig::at(pose.t_world_object)
            .to_ron()
            .map_err(|e| bad(format!("--task-config: {e}")))?;
        write_atomic(Path::new(*path), config.as_bytes(), "--task-config")?;
    }
    if let Some(p) = &args.picture {
        write_atomic(p, picture(&scene, &known).as_bytes(), "--picture")?;
    }
    super::files::emit(None, &summary(&scene, &params, args.format))?;
    if scene.not_found.is_empty() {
        Ok(Exit::Success)
    } else {
        Err(Failure::NotExecutable(format!("{} fit no object in the views", scene.not_found.join(", "))))
    }
}

/// Runs `tristar perceive`.
pub fn run(args: &Args) -> Exit {
    finish(run_inner(args))
}
