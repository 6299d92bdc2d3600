//! `tristar transfer`: a skill to a robot (Star 3, paper 2.4). A skill is tool poses, so transferring it needs no
//! retraining: for each task configuration the skill's candidates are planned on the named arm with the paper's
//! execution rules, and the command reports which configurations the arm executes in full, in part (a
//! preparation, contact or finishing component cut short) or not at all (no candidate's functional component is
//! feasible: the arm aborts), with the reasons. `--out-dir` writes each executed joint trajectory as CSV (the
//! format of `tristar apply --format csv` with an arm).

use std::fmt::Write as _;
use std::path::PathBuf;

use serde_json::json;

use super::apply::{DataFormat, Executed, candidates};
use super::files::{read_config, read_skill, write_atomic};
use super::robot::{RobotArgs, execute, hold, load_arm};
use super::{Exit, Failure, bad, finish};

/// Arguments of `tristar transfer`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar transfer knocking.ron --robot-name baxter_left_arm --config fixtures/configs/knocking.ron
  tristar transfer pushing.ron --robot-name ur5e --config fixtures/configs/pushing.ron --out-dir ur5e/ --format json
  tristar transfer cutting.ron --robot-name youbot_arm --config fixtures/configs/cutting.ron --grasp 0,0,0.12,0,0,0,1
  tristar transfer knocking.ron --robot my_arm.urdf --base base_link --tip flange --config fixtures/configs/knocking.ron

Exit codes: 0 every configuration executes (in full or in part), 1 the arm aborts at least one (the reasons are
printed), 2 bad input.")]
pub struct Args {
    /// The skill (RON, from `tristar learn`).
    #[arg(value_name = "SKILL.ron")]
    pub skill: PathBuf,
    /// Task configurations to check (repeat the flag for several).
    #[arg(long, value_name = "CONFIG.ron", required = true)]
    pub config: Vec<PathBuf>,
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Step between the contact angles of a range class (degrees).
    #[arg(long, default_value_t = 1.0, value_name = "DEG")]
    pub range_step: f64,
    /// Write each executed joint trajectory to DIR/<config name>.csv (atomically).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Report format: text (one line per configuration) or json.
    #[arg(long, value_enum, default_value_t = DataFormat::Text)]
    pub format: DataFormat,
}

fn transfer(args: &Args) -> Result<Exit, Failure> {
    if matches!(args.format, DataFormat::Csv | DataFormat::JointTrajectory) {
        return Err(bad("--format: transfer reports as text or json; use --out-dir for the CSV trajectories"));
    }
    if !args.robot.given() {
        return Err(bad("transfer needs an arm: give --robot-name NAME or --robot URDF --base LINK --tip LINK"));
    }
    let skill = read_skill(&args.skill)?;
    // Every file is read before anything is planned, so that bad input is reported first.
    let configs = args.config.iter().map(|p| read_config(p).map(|c| (p, c))).collect::<Result<Vec<_>, _>>()?;
    let arm = load_arm(&args.robot)?.expect("an arm was asked for");
    if let Some(d) = &args.out_dir {
        std::fs::create_dir_all(d).map_err(|e| bad(format!("--out-dir {}: {e}", d.display())))?;
    }
    let mut worst = Exit::Success;
    let mut rows = Vec::new();
    let mut text = String::new();
    let bar = indicatif::ProgressBar::new(configs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("planning on {msg} [{bar:30}] {pos}/{len} configurations ({elapsed})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(arm.arm.robot.name.clone());
    // The skill is applied to every configuration and the grasps are found before anything is planned or
    // written, so that bad input (a parameter the task does not take, a missing tool sidecar) leaves no files.
    let mut prepared = Vec::with_capacity(configs.len());
    for (path, config) in &configs {
        let cands = candidates(&skill, config, args.range_step, None, path)?;
        let holding = hold(&args.robot, &arm, &skill, &cands)?;
        prepared.push((*path, cands, holding));
    }
    for (path, cands, holding) in prepared {
        bar.inc(1);
        let trajectories: Vec<_> = cands.iter().map(|c| c.trajectory.clone()).collect();
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        match execute(&holding, &trajectories) {
            Ok((arm, t_ee_tool, plan)) => {
                let e = Executed { arm: &arm, t_ee_tool, plan };
                let mut written = None;
                if let Some(d) = &args.out_dir {
                    let f = d.join(format!("{name}.csv"));
                    write_atomic(&f, e.csv().as_bytes(), "--out-dir")?;
                    written = Some(f.display().to_string());
                }
                let viable = e.plan.reports.iter().filter(|r| r.viable).count();
                let _ = writeln!(
                    text,
                    "{}: {}: executed {} ({viable} of {} candidates executable, candidate {} chosen, joint motion \
                     {:.3} rad){}",
                    path.display(),
                    arm.robot.name,
                    if e.plan.cuts.is_empty() { "in full" } else { "in part" },
                    cands.len(),
                    e.plan.candidate,
                    e.plan.joint_motion,
                    written.as_ref().map(|f| format!(", wrote {f}")).unwrap_or_default()
                );
                for l in e.cut_lines() {
                    let _ = writeln!(text, "  cut short: {l}");
                }
                rows.push(json!({
                    "config": path.display().to_string(),
                    "status": e.status(),
                    "candidates": cands.len(),
                    "viable": viable,
                    "candidate": e.plan.candidate,
                    "joint_motion": e.plan.joint_motion,
                    "base_pose": e.json()["base_pose"],
                    "cuts": e.cut_lines(),
                    "trajectory_file": written,
                }));
            }
            Err(Failure::NotExecutable(why)) => {
                worst = worst.max(Exit::Unreachable);
                let _ = writeln!(text, "{}: aborted: {why}", path.display());
                rows.push(json!({
                    "config": path.display().to_string(),
                    "status": "aborted",
                    "candidates": cands.len(),
                    "reason": why,
                }));
            }
            Err(f) => return Err(f),
        }
    }
    bar.finish_and_clear();
    match args.format {
        DataFormat::Json => println!(
            "{}",
            json!({ "skill": args.skill.display().to_string(), "robot": arm.arm.robot.name,
                    "joint_names": arm.arm.joint_names(), "configs": rows })
        ),
        _ => print!("{text}"),
    }
    if worst != Exit::Success {
        eprintln!("tristar: not executable: {} aborts at least one configuration", arm.arm.robot.name);
    }
    Ok(worst)
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    finish(transfer(args))
}
