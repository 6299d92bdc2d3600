//! `tristar scan`: the simulated scan of a tool (paper 2.1.3, `tristar_sim::scanning`). The mesh is held in the
//! simulated gripper, turned through `--views` views in front of a depth sensor, regrasped end for end and scanned
//! again; the views are cleaned, merged with the wrist poses (whose axis carries a calibration error that SQP
//! refines), the two scans registered, and the merged cloud meshed (Poisson-disk 5,000, ball pivoting, Taubin,
//! hole filling). The result is measured against the input mesh (Chamfer and Hausdorff distance, mm).
//!
//! `-o OUT` writes the scanned mesh (`.obj`, `.ply` or `.stl`, by the extension), atomically: in its
//! minimum-bounding-box frame as the paper keeps it, or with `--frame input` placed where the scan puts it in the
//! input mesh's frame.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use serde_json::json;
use tristar_percept::TriangleMesh;
use tristar_percept::io::{PlyEncoding, write_obj, write_ply_mesh, write_stl};
use tristar_sim::Task;
use tristar_sim::scanning::{ScanError, ScanParams, ScanReport, scan_object_with_progress, scan_steps};
use tristar_sim::sensor::DepthNoise;
use tristar_sim::world::SceneObject;
use tristar_skill::object::SPEC_VERSION;
use tristar_skill::object::{Kind, ObjectSpec, Role};

use super::files::{read_mesh, write_atomic_with};
use super::segment::SummaryFormat;
use super::{Exit, Failure, bad, finish, pose_values};

/// The axis of the input mesh that the gripper holds along the wrist (its handle's axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Axis {
    /// The mesh's x axis.
    X,
    /// The mesh's y axis.
    Y,
    /// The mesh's z axis (the handle axis of the shipped tools).
    Z,
}

/// The frame the scanned mesh is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutFrame {
    /// Its minimum-volume bounding box: centred, the box's longest axis first (the paper's convention).
    Box,
    /// The input mesh's frame, where the scan puts it (through the known grasp of the first scan).
    Input,
}

/// Arguments of `tristar scan`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar scan models/objects/plastic_knife.obj --views 12 -o knife_scan.obj
  tristar scan models/objects/gavel.obj --noise 2 --seed 7 --format json -o gavel_scan.ply
  tristar scan my_tool.stl --along x --frame input -o my_tool_scan.stl

The mesh is in metres (at most 1.5 m across), held along its z axis (`--along`) by one end, then by the other.
Exit codes: 0 scanned; 1 the scan failed on this tool (the step and reason are printed); 2 bad input.")]
pub struct Args {
    /// The tool's mesh (OBJ, PLY or STL, metres; closed, so that it can be measured).
    #[arg(value_name = "MESH")]
    pub mesh: PathBuf,
    /// Write the scanned mesh (.obj, .ply or .stl), atomically.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Views per scan over one wrist turn (at least 3; the paper's set-up: 24).
    #[arg(long, value_name = "N", default_value_t = 24)]
    pub views: usize,
    /// Depth noise of the sensor (standard deviation along each ray), mm.
    #[arg(long, value_name = "MM", default_value_t = 1.0, allow_negative_numbers = true)]
    pub noise: f64,
    /// Seed of the noise, the calibration error's directions and the registration's RANSAC.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pixel decimation of the sensor (1: full resolution).
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub decimation: u32,
    /// Calibration error of the wrist axis: the angle between the true and the reported axis, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 0.5, allow_negative_numbers = true)]
    pub axis_tilt: f64,
    /// Calibration error of the wrist axis: their distance at the wrist, mm.
    #[arg(long, value_name = "MM", default_value_t = 2.0, allow_negative_numbers = true)]
    pub axis_offset: f64,
    /// Merge the views with the reported wrist poses, without refining the axis.
    #[arg(long)]
    pub no_refine: bool,
    /// Area-uniform samples per surface for the Chamfer and Hausdorff distances.
    #[arg(long, value_name = "N", default_value_t = 20_000)]
    pub metric_samples: usize,
    /// The mesh's axis the gripper holds along the wrist.
    #[arg(long, value_enum, default_value_t = Axis::Z)]
    pub along: Axis,
    /// The frame of the written mesh.
    #[arg(long, value_enum, default_value_t = OutFrame::Box)]
    pub frame: OutFrame,
    /// Summary format.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    pub format: SummaryFormat,
}

/// Writers by the output's extension, checked before the scan so that a bad name costs nothing.
#[derive(Debug, Clone, Copy)]
enum MeshFormat {
    Obj,
    Ply,
    Stl,
}

fn mesh_format(path: &Path) -> Result<MeshFormat, Failure> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("obj") => Ok(MeshFormat::Obj),
        Some("ply") => Ok(MeshFormat::Ply),
        Some("stl") => Ok(MeshFormat::Stl),
        _ => Err(bad(format!("-o {}: expected a .obj, .ply or .stl file", path.display()))),
    }
}

fn write_mesh_as(path: &Path, mesh: &TriangleMesh, format: MeshFormat) -> Result<(), String> {
    match format {
        MeshFormat::Obj => write_obj(path, mesh),
        MeshFormat::Ply => write_ply_mesh(path, mesh, PlyEncoding::BinaryLittleEndian),
        MeshFormat::Stl => write_stl(path, mesh),
    }
    .map_err(|e| e.to_string())
}

/// The largest tool the simulated set-up holds (m across its bounding box), and the smallest it can see.
const MAX_DIAGONAL: f64 = 1.5;
const MIN_DIAGONAL: f64 = 0.01;

fn params(args: &Args) -> Result<ScanParams, Failure> {
    let finite_non_negative = |v: f64, flag: &str| {
        if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(bad(format!("{flag}: expected a number >= 0, got {v}"))) }
    };
    let p = ScanParams {
        views: args.views,
        decimation: args.decimation,
        noise: DepthNoise::gaussian(finite_non_negative(args.noise, "--noise")? * 1e-3),
        axis_tilt_deg: finite_non_negative(args.axis_tilt, "--axis-tilt")?,
        axis_offset_mm: finite_non_negative(args.axis_offset, "--axis-offset")?,
        refine_axis: !args.no_refine,
        metric_samples: args.metric_samples,
        seed: args.seed,
        ..ScanParams::default()
    };
    p.validate().map_err(|e| {
        let flag = match &e {
            ScanError::InvalidParameter { name, .. } => format!("--{}", name.replace('_', "-")),
            _ => "options".to_string(),
        };
        bad(format!("{flag}: {e}"))
    })?;
    Ok(p)
}

/// `t_input_held`: the held frame (the `--along` axis as z) in the input mesh's frame.
fn held_frame(along: Axis) -> Isometry3<f64> {
    // columns: the held frame's x, y, z in the input's frame (a proper rotation)
    let cols = match along {
        Axis::Z => [Vector3::x(), Vector3::y(), Vector3::z()],
        Axis::X => [Vector3::y(), Vector3::z(), Vector3::x()],
        Axis::Y => [Vector3::z(), Vector3::x(), Vector3::y()],
    };
    let r = Rotation3::from_basis_unchecked(&cols);
    Isometry3::from_parts(nalgebra::Translation3::identity(), UnitQuaternion::from_rotation_matrix(&r))
}

fn tool_object(path: &Path, mesh: TriangleMesh) -> SceneObject {
    let name = path.file_stem().map_or_else(|| "tool".to_string(), |s| s.to_string_lossy().into_owned());
    SceneObject {
        mesh,
        spec: ObjectSpec {
            version: SPEC_VERSION,
            name,
            role: Role::Tool,
            // not used by the scan; the sidecar needs one
            task: Task::Knocking,
            kind: Kind::Source,
            units: "m".into(),
            description: format!("{} as given to tristar scan", path.display()),
            features: Vec::new(),
            material: None,
        },
        mesh_file: Some(path.to_path_buf()),
    }
}

fn check_mesh(path: &Path, mesh: &TriangleMesh) -> Result<(), Failure> {
    let (lo, hi) = mesh.bounds();
    let diagonal = (hi - lo).norm();
    if !(MIN_DIAGONAL..=MAX_DIAGONAL).contains(&diagonal) {
        return Err(bad(format!(
            "MESH {}: {:.3} m across its bounding box; expected a tool in metres, {MIN_DIAGONAL} to {MAX_DIAGONAL} m \
             (a mesh in millimetres is 1000 times too large)",
            path.display(),
            diagonal
        )));
    }
    if mesh.volume().abs() < 1e-12 {
        return Err(bad(format!("MESH {}: encloses no volume; expected a closed tool mesh", path.display())));
    }
    Ok(())
}

fn summary_json(args: &Args, r: &ScanReport, t_input_mesh: &Isometry3<f64>) -> serde_json::Value {
    let (p, q) = pose_values(t_input_mesh);
    let axis: Vec<serde_json::Value> = r
        .scans
        .iter()
        .map(|s| {
            json!({
                "points": s.points,
                "axis_error_reported_deg": s.axis_error_reported_deg,
                "axis_offset_reported_mm": s.axis_offset_reported_mm,
                "axis_error_refined_deg": s.axis_error_refined_deg,
                "axis_offset_refined_mm": s.axis_offset_refined_mm,
            })
        })
        .collect();
    let mut v = json!({
        "mesh": args.mesh.display().to_string(),
        "views": args.views,
        "noise_mm": args.noise,
        "seed": args.seed,
        "chamfer_mm": r.chamfer_mm,
        "hausdorff_mm": r.hausdorff_mm,
        "scan_to_true_mm": r.scan_to_true_mm,
        "true_to_scan_mm": r.true_to_scan_mm,
        "volume_ratio": r.volume_ratio,
        "closed": r.closed,
        "vertices": r.mesh.vertices().len(),
        "faces": r.mesh.faces().len(),
        "merged_points": r.merged_points,
        "holes_filled": r.holes_filled,
        "registration_error_deg": r.registration_error.0,
        "registration_error_mm": r.registration_error.1,
        "registration_fitness": r.registration_fitness,
        "scans": axis,
        "t_input_mesh": [p[0], p[1], p[2], q[0], q[1], q[2], q[3]],
        "frame": match args.frame { OutFrame::Box => "box", OutFrame::Input => "input" },
    });
    if let Some(o) = &args.output {
        v["output"] = json!(o.display().to_string());
    }
    v
}

fn print_text(args: &Args, r: &ScanReport, t_input_mesh: &Isometry3<f64>) {
    let closed = if r.closed { "closed" } else { "not closed" };
    println!(
        "{}: scanned in 2 × {} views ({} mm depth noise, seed {}): {} vertices, {} faces, {closed}",
        args.mesh.display(),
        args.views,
        args.noise,
        args.seed,
        r.mesh.vertices().len(),
        r.mesh.faces().len()
    );
    println!(
        "  against the input: Chamfer {:.2} mm, Hausdorff {:.2} mm (scan→input {:.2} mm, input→scan {:.2} mm), \
         volume ratio {:.3}",
        r.chamfer_mm, r.hausdorff_mm, r.scan_to_true_mm, r.true_to_scan_mm, r.volume_ratio
    );
    for (name, s) in ["a", "b"].iter().zip(&r.scans) {
        println!(
            "  scan {name}: {} points; wrist axis {:.2}° / {:.2} mm off as reported, {:.2}° / {:.2} mm {}",
            s.points,
            s.axis_error_reported_deg,
            s.axis_offset_reported_mm,
            s.axis_error_refined_deg,
            s.axis_offset_refined_mm,
            if args.no_refine { "used (not refined)" } else { "refined" }
        );
    }
    println!(
        "  regrasp registration: {:.2}° / {:.2} mm off, fitness {:.2}",
        r.registration_error.0, r.registration_error.1, r.registration_fitness
    );
    let (p, q) = pose_values(t_input_mesh);
    println!(
        "  the mesh's frame in the input's (x y z qx qy qz qw): {:.4} {:.4} {:.4} {:.4} {:.4} {:.4} {:.4}",
        p[0], p[1], p[2], q[0], q[1], q[2], q[3]
    );
    if let Some(o) = &args.output {
        let frame = match args.frame {
            OutFrame::Box => "its minimum-bounding-box frame",
            OutFrame::Input => "the input's frame",
        };
        println!("wrote {} ({frame})", o.display());
    }
}

fn scan_cmd(args: &Args) -> Result<Exit, Failure> {
    let format = args.output.as_deref().map(mesh_format).transpose()?;
    let params = params(args)?;
    let input = read_mesh(&args.mesh, "MESH")?;
    check_mesh(&args.mesh, &input)?;
    let t_input_held = held_frame(args.along);
    let held = input.transformed(&t_input_held.inverse()).map_err(|e| bad(format!("MESH: {e}")))?;
    let tool = tool_object(&args.mesh, held);

    let steps = scan_steps(&params) as u64;
    let pb = indicatif::ProgressBar::new(steps);
    pb.set_style(
        indicatif::ProgressStyle::with_template("scanning [{bar:30}] {pos}/{len} {msg} ({elapsed})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let progress = |done: usize, _total: usize, what: &'static str| {
        pb.set_position(done as u64);
        pb.set_message(what);
    };
    let result = scan_object_with_progress(&tool, &params, &progress);
    pb.finish_and_clear();
    let report = result.map_err(|e| match e {
        ScanError::InvalidParameter { .. } | ScanError::World(_) | ScanError::Listing(_) => bad(e.to_string()),
        // a valid tool that the set-up cannot scan: the step and the reason
        ScanError::Percept { .. } | ScanError::Sensor(_) => Failure::NotExecutable(e.to_string()),
    })?;
    let t_input_mesh = t_input_held * report.t_tool_mesh;

    if let (Some(path), Some(format)) = (&args.output, format) {
        let mesh = match args.frame {
            OutFrame::Box => report.mesh.clone(),
            OutFrame::Input => report.mesh.transformed(&t_input_mesh).map_err(|e| bad(format!("-o: {e}")))?,
        };
        write_atomic_with(path, "-o", |tmp| write_mesh_as(tmp, &mesh, format))?;
    }
    match args.format {
        SummaryFormat::Json => println!("{}", summary_json(args, &report, &t_input_mesh)),
        SummaryFormat::Text => print_text(args, &report, &t_input_mesh),
    }
    Ok(Exit::Success)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(scan_cmd(args))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_held_frame_puts_the_chosen_axis_along_z() {
        for (along, axis) in [(Axis::X, Vector3::x()), (Axis::Y, Vector3::y()), (Axis::Z, Vector3::z())] {
            let t = held_frame(along);
            assert!((t * Vector3::z() - axis).norm() < 1e-12, "{along:?}");
            assert!((t.rotation.to_rotation_matrix().matrix().determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn output_names_are_checked_before_the_scan() {
        assert!(matches!(mesh_format(Path::new("a.OBJ")), Ok(MeshFormat::Obj)));
        assert!(matches!(mesh_format(Path::new("a.stl")), Ok(MeshFormat::Stl)));
        assert!(matches!(mesh_format(Path::new("a.txt")), Err(Failure::Bad(m)) if m.contains(".obj, .ply or .stl")));
        assert!(matches!(mesh_format(Path::new("noext")), Err(Failure::Bad(_))));
    }
}
