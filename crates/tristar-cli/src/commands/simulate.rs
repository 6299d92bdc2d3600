//! `tristar simulate`: one scenario file (docs/formats.md, "Scenario") run in the simulation, as `cargo xtask
//! scenarios` runs the shipped ones: every task learned from its demonstrations, applied to the scenario's trials,
//! executed on the arm and scored, TRI-STAR against the baseline. Prints the table of results (mean and SD per
//! task, method and condition) and writes every trial's record (JSON, docs/formats.md "Trial record") and the
//! report with its figures (`tristar_sim::report::write_report`) into `--out DIR/<scenario>/`.
//!
//! `--robot FILE --base LINK --tip LINK` replaces the scenario's arm with any serial arm given only by its URDF
//! (Star 3's "fourth arm"): the same skills, the same path, no code for that robot.

use std::path::PathBuf;

use tristar_robot::{Chain, Placements, PoseRecord};
use tristar_sim::Shipped;
use tristar_sim::report::{summarise_scenario, table};
use tristar_sim::scenario::{FinishedTrial, RobotSpec, Scenario, TrialResult, arm_from_spec, run_scenarios};

use super::robot::UrdfArmArgs;
use super::{Exit, Failure, bad, finish, models_dir, parse_pose};

/// Arguments of `tristar simulate`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar simulate fixtures/scenarios/star1.ron --trials 2
  tristar simulate fixtures/tutorial/pushing_one_trial.ron --out pushing_trials
  tristar simulate fixtures/tutorial/pushing_one_trial.ron --robot models/robots/ur5e.urdf --base base_link \\
      --tip tool0 --base-pose -0.45,0,0,0,0,0,1

Exit codes: 0 the scenario ran (the table gives the scores), 1 nothing could be executed (the arm cannot reach its
start configuration, or every trial aborted: the reasons are printed), 2 bad input.")]
pub struct Args {
    /// The scenario file (RON).
    #[arg(value_name = "SCENARIO.ron")]
    pub scenario: PathBuf,
    /// Run on this arm instead of the scenario's: any serial chain in a URDF file (--robot, --base, --tip,
    /// --base-pose, as for `apply` and `transfer`).
    #[command(flatten)]
    pub arm: UrdfArmArgs,
    /// Trials per task, condition and method, instead of the scenario's.
    #[arg(long, value_name = "N")]
    pub trials: Option<usize>,
    /// Where the trial records (DIR/<scenario>/<task>_<condition>_<method>_<NN>.json) and the report
    /// (DIR/<scenario>/report.md, figures as PNG and SVG) go. Default: ./tristar-simulate.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The models folder (robots/, objects/, demos/): the source objects, their demonstrations and the shipped
    /// arms. Default: $TRISTAR_MODELS, else the models/ folder of the source tree this binary was built from.
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
}

/// The scenario with the command's overrides applied, its arm checked, and the models folder it runs on.
fn scenario(args: &Args) -> Result<(Scenario, Shipped), Failure> {
    let shipped = Shipped::at(models_dir(args.models.as_deref())?);
    if !shipped.is_models() {
        return Err(bad(format!("{}: not a models folder (it needs robots/ and objects/)", shipped.root().display())));
    }
    let mut s = Scenario::from_file(&args.scenario).map_err(|e| bad(e.to_string()))?;
    if s.study == tristar_sim::scenario::Study::Scan {
        return Err(bad(format!(
            "{}: a scan scenario (study: scan) has no trials to simulate; run it with `cargo xtask scenarios --only \
             {}`, or scan one mesh with `tristar scan MESH`",
            args.scenario.display(),
            s.name
        )));
    }
    if let Some(n) = args.trials {
        if n == 0 {
            return Err(bad("--trials: at least 1"));
        }
        s.trials = n;
    }
    if let Some(urdf) = &args.arm.robot {
        let (Some(base), Some(tip)) = (&args.arm.base, &args.arm.tip) else {
            return Err(bad("--robot needs --base LINK and --tip LINK"));
        };
        Chain::from_urdf_file(urdf, base, tip).map_err(|e| bad(format!("--robot: {e}")))?;
        let t_world_base = match &args.arm.base_pose {
            Some(text) => {
                // the scenario file keeps a base pose as xyz and rpy (as the placements file does)
                let t = parse_pose(text, "--base-pose")?;
                let (roll, pitch, yaw) = t.rotation.euler_angles();
                let p = t.translation.vector;
                PoseRecord { xyz: [p.x, p.y, p.z], rpy: [roll, pitch, yaw] }
            }
            None => PoseRecord { xyz: [0.0; 3], rpy: [0.0; 3] },
        };
        s.robot = RobotSpec::Urdf { path: urdf.clone(), base_link: base.clone(), tip_link: tip.clone(), t_world_base };
    } else if let RobotSpec::Shipped(name) = &s.robot {
        let file = shipped.placements_file();
        let placements = Placements::from_file(&file).map_err(|e| bad(e.to_string()))?;
        if placements.robot(name).is_err() {
            let known: Vec<&str> = placements.robots.iter().map(|r| r.name.as_str()).collect();
            return Err(bad(format!(
                "{}: `robot`: no shipped arm `{name}` (known: {})",
                args.scenario.display(),
                known.join(", ")
            )));
        }
    } else if let RobotSpec::Urdf { path, base_link, tip_link, .. } = &s.robot {
        Chain::from_urdf_file(path, base_link, tip_link)
            .map_err(|e| bad(format!("{}: `robot`: {e}", args.scenario.display())))?;
    }
    // Every task's objects load (a missing named object is bad input, found before anything is run or written).
    for &task in &s.tasks {
        s.objects_for(&shipped, task).map_err(|e| bad(format!("{}: {e}", args.scenario.display())))?;
    }
    // The arm loads; one that cannot reach its start configuration is a valid request that cannot be met.
    arm_from_spec(&shipped, &s.robot).map_err(|e| Failure::NotExecutable(e.to_string()))?;
    Ok((s, shipped))
}

fn simulate(args: &Args) -> Result<Exit, Failure> {
    let (s, shipped) = scenario(args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("tristar-simulate"));
    let dir = out.join(&s.name);

    let total = s.tasks.len() * s.perception.len() * s.methods.len() * s.trials;
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let on_trial = |_: &FinishedTrial| bar.inc(1);
    let results = run_scenarios(&shipped, std::slice::from_ref(&s), &on_trial);
    bar.finish_and_clear();
    let results = results.map_err(|e| match e {
        tristar_sim::scenario::ScenarioError::Robot(m) => Failure::NotExecutable(m),
        other => bad(format!("{}: {other}", args.scenario.display())),
    })?;
    let r = &results[0];
    // The output folder is made once the trials have run, so that a scenario that fails leaves none behind.
    std::fs::create_dir_all(&dir).map_err(|e| bad(format!("--out {}: {e}", dir.display())))?;

    let written =
        tristar_sim::scenario::write_records(&dir, r).map_err(|e| bad(format!("--out {}: {e}", dir.display())))?;
    let cells = summarise_scenario(r);
    println!("{} ({} trials per cell, {}): {}\n\n{}", s.name, s.trials, s.robot.label(), s.description, table(&cells));
    println!("{written} trial records in {}", dir.display());
    let preamble = format!("`tristar simulate {}`", args.scenario.display());
    let files = tristar_sim::report::write_report(&dir, &results, &preamble)
        .map_err(|e| bad(format!("--out {}: {e}", dir.display())))?;
    println!("report: {} ({} figures)", files.markdown.display(), files.figures.len());

    let trials: Vec<&TrialResult> = r.conditions.iter().flat_map(|c| c.trials.iter().map(|t| &t.result)).collect();
    if !trials.is_empty() && trials.iter().all(|t| t.aborted.is_some()) {
        let mut reasons: Vec<&str> = trials.iter().filter_map(|t| t.aborted.as_deref()).collect();
        reasons.sort();
        reasons.dedup();
        return Err(Failure::NotExecutable(format!("every trial aborted; why: {}", reasons.join("; "))));
    }
    Ok(Exit::Success)
}

/// Runs `tristar simulate`.
pub fn run(args: &Args) -> Exit {
    finish(simulate(args))
}
