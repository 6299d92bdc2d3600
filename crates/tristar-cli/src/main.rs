//! `tristar`: the command-line front end. It parses arguments, reads files, calls the library crates and prints;
//! it holds no algorithm of its own.
//!
//! Each subcommand lives in its own module under `commands/` with an `Args` struct (clap) and a `run` function
//! returning an [`Exit`](commands::Exit); add a subcommand by adding a module and a variant of [`Command`].
//!
//! Exit codes: 0 success, 1 the request is valid but cannot be met (e.g. an unreachable pose; the residual is
//! printed), 2 bad input (the message names the flag, file or line).

#![forbid(unsafe_code)]
// The arguments' doc comments are clap's help text, where `<tool>` and `DIR/<scenario>` are placeholders, not HTML.
#![allow(rustdoc::invalid_html_tags)]

mod commands;

use clap::{Parser, Subcommand};

/// Learn tool-use skills from demonstrations and run them with new tools, objects and robots.
#[derive(Debug, Parser)]
#[command(
    name = "tristar",
    version,
    about,
    after_help = "From demonstrations to a robot trajectory (docs/tutorial.md):
  tristar learn models/demos/knocking -o knocking.ron --tool models/objects/gavel.obj --manipulandum models/objects/gavel_target.obj
  tristar apply knocking.ron --config fixtures/configs/knocking.ron --robot-name ur5e -o knocking_ur5e.csv
  tristar transfer knocking.ron --robot-name baxter_left_arm --config fixtures/configs/knocking.ron
  tristar substitute --skill knocking.ron --tool models/objects/mallet.obj --manipulandum models/objects/wood_block.obj
  tristar scan models/objects/plastic_knife.obj --views 12 -o knife_scan.obj
  tristar segment models/objects/mallet.obj --k 3 --lambda 0.3 -o mallet_segments.ply
  tristar perceive --depth view.png --camera view.ron --known puck=models/objects/puck.obj -o scene.ron
  tristar simulate fixtures/scenarios/star1.ron --trials 2 --out trials

Exit codes: 0 success, 1 a valid request the robot cannot carry out (the reason is printed), 2 bad input (the
message names the file, flag or line). `tristar COMMAND --help` has examples for each command."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a skill from a folder of demonstrations.
    Learn(commands::learn::Args),
    /// Apply a skill to a task configuration: candidate tool trajectories, and with an arm the joint trajectory.
    Apply(commands::apply::Args),
    /// Map a skill onto a substitute tool and manipulandum (three-step alignment).
    Substitute(commands::substitute::Args),
    /// Run a skill on a robot: which task configurations the arm executes, in full, in part or not at all.
    Transfer(commands::transfer::Args),
    /// Scan a tool in simulation: views in front of a depth sensor, merged, meshed, measured against the input.
    Scan(commands::scan::Args),
    /// Find the objects on the table in calibrated depth views, and the poses of the known ones.
    Perceive(commands::perceive::Args),
    /// Segment a mesh by its shape diameter function (one run, or the paper's sweep).
    Segment(commands::segment::Args),
    /// Run a scenario file in the simulation: learn, apply, execute and score every trial; write the records.
    Simulate(commands::simulate::Args),
    /// Forward kinematics: the tip pose of a URDF chain at given joint values.
    Fk(commands::fk::Args),
    /// Inverse kinematics: joint solutions of a URDF chain for a tip pose.
    Ik(commands::ik::Args),
}

fn main() {
    let cli = Cli::parse();
    let outcome = match &cli.command {
        Command::Learn(a) => commands::learn::run(a),
        Command::Apply(a) => commands::apply::run(a),
        Command::Substitute(a) => commands::substitute::run(a),
        Command::Transfer(a) => commands::transfer::run(a),
        Command::Scan(a) => commands::scan::run(a),
        Command::Perceive(a) => commands::perceive::run(a),
        Command::Segment(a) => commands::segment::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Fk(a) => commands::fk::run(a),
        Command::Ik(a) => commands::ik::run(a),
    };
    std::process::exit(outcome.exit_code());
}
