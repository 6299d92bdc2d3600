//! `tristar ik`: joint solutions for a tip pose.
//!
//! Prints every solution found (all closed-form branches for UR-family arms, nearest the seed first; distinct
//! numerical solutions otherwise). Batch lines: `{"pose": [x, y, z, qx, qy, qz, qw], "seed": [q1, ...]}` (seed
//! optional). Exit 1 when the pose is unreachable, with the residual of the closest configuration; for arms with
//! fewer than 6 joints a position + tool-axis solution is printed then, still with exit 1.

use serde::Deserialize;
use serde_json::json;
use tristar_robot::{IkError, IkGoal, IkSolution, IkSolver};

use super::{ChainArgs, Exit, Format, parse_list, pose_from_values, report_bad, run_batch};

/// Arguments of `tristar ik`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar ik --urdf models/robots/ur5e.urdf --base base --tip tool0 --pose -0.5,-0.2,0.4,1,0,0,0 --seed 0,-1,1,-1,1,0
  tristar ik --urdf models/robots/baxter_left_arm.urdf --base base --tip left_gripper --pose 0.7,0.6,0.1,0,1,0,0 --format json
  tristar ik --urdf models/robots/ur5e.urdf --base base --tip tool0 --batch poses.jsonl --format json

Every solution found is printed, nearest the seed first. Exit 1 when the pose is out of reach (the residual of the
closest configuration is printed). Batch lines: {\"pose\": [x,y,z,qx,qy,qz,qw], \"seed\": [q1, ...]}.")]
pub struct Args {
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Tip pose x,y,z,qx,qy,qz,qw (metres; quaternion x y z w, normalised here).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "batch")]
    pub pose: Option<String>,
    /// Seed joint values q1,q2,... (e.g. the current configuration); solutions nearest it come first. Default: zero,
    /// clamped into the joint limits.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    pose: Vec<f64>,
    #[serde(default)]
    seed: Option<Vec<f64>>,
}

fn goal_name(g: &IkGoal) -> &'static str {
    match g {
        IkGoal::Pose => "pose",
        IkGoal::PositionAndAxis { .. } => "position_and_axis",
    }
}

fn sol_json(s: &IkSolution) -> serde_json::Value {
    json!({
        "joints": s.q,
        "reached": goal_name(&s.goal),
        "position_error": s.position_error,
        "orientation_error": s.orientation_error,
        "axis_error": s.axis_error,
    })
}

fn one(solver: &IkSolver, pose: &[f64], seed: Option<&[f64]>, format: Format, line: Option<usize>) -> Exit {
    let at = |m: String| match line {
        Some(l) => format!("batch line {l}: {m}"),
        None => m,
    };
    let target = match pose_from_values(pose, "--pose") {
        Ok(t) => t,
        Err(m) => return report_bad(format, &at(m)),
    };
    let chain = solver.chain();
    let seed: Vec<f64> = match seed {
        Some(s) => s.to_vec(),
        None => chain.joints().iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect(),
    };
    if seed.len() != chain.dof() {
        return report_bad(format, &at(format!("--seed: expected {} joint values, got {}", chain.dof(), seed.len())));
    }
    match solver.solve_all(&target, &seed) {
        Ok(all) => {
            let full = all.first().is_some_and(|s| s.reaches_pose());
            match format {
                Format::Text => {
                    if !full {
                        eprintln!("tristar: the full pose is unreachable; position and tool axis only");
                    }
                    for s in &all {
                        let q: Vec<String> = s.q.iter().map(|v| format!("{v}")).collect();
                        println!(
                            "{}  # {} residual {:.3e} m {:.3e} rad",
                            q.join(","),
                            goal_name(&s.goal),
                            s.position_error,
                            s.orientation_error
                        );
                    }
                }
                Format::Json => {
                    let sols: Vec<_> = all.iter().map(sol_json).collect();
                    println!("{}", json!({ "reachable": full, "solutions": sols }));
                }
            }
            if full { Exit::Success } else { Exit::Unreachable }
        }
        Err(IkError::Unreachable { best }) => {
            match format {
                Format::Text => eprintln!(
                    "tristar: pose unreachable; closest {:?}: position error {:.3e} m, orientation error {:.3e} rad",
                    best.q, best.position_error, best.orientation_error
                ),
                Format::Json => println!(
                    "{}",
                    json!({ "reachable": false, "error": "unreachable", "position_error": best.position_error,
                            "orientation_error": best.orientation_error, "closest": best.q })
                ),
            }
            Exit::Unreachable
        }
        Err(e) => report_bad(format, &at(e.to_string())),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    let format = args.chain.format;
    let chain = match args.chain.load() {
        Ok(c) => c,
        Err(m) => return report_bad(format, &m),
    };
    let solver = IkSolver::new(chain);
    if let Some(path) = &args.chain.batch {
        return run_batch(path, format, "{\"pose\": [x,y,z,qx,qy,qz,qw], \"seed\": [..]}", |qy: Query, n| {
            one(&solver, &qy.pose, qy.seed.as_deref(), format, Some(n))
        });
    }
    let Some(pose_text) = &args.pose else { return report_bad(format, "--pose or --batch is required") };
    let pose = match parse_list(pose_text, "--pose") {
        Ok(p) => p,
        Err(m) => return report_bad(format, &m),
    };
    let seed = match args.seed.as_deref().map(|s| parse_list(s, "--seed")).transpose() {
        Ok(s) => s,
        Err(m) => return report_bad(format, &m),
    };
    one(&solver, &pose, seed.as_deref(), format, None)
}
