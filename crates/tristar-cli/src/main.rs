//! `tristar`: the command-line front end. It parses arguments, reads files, calls the library crates and prints;
//! it holds no algorithm of its own.
//!
//! Each subcommand lives in its own module under `commands/` with an `Args` struct (clap) and a `run` function
//! returning an [`Outcome`](commands::Outcome); add a subcommand by adding a module and a variant of [`Command`].
//!
//! Exit codes: 0 success, 1 the request is valid but cannot be met (e.g. an unreachable pose; the residual is
//! printed), 2 bad input (the message names the flag, file or line).

#![forbid(unsafe_code)]

mod commands;

use clap::{Parser, Subcommand};

/// Learn tool-use skills from demonstrations and run them with new tools, objects and robots.
#[derive(Debug, Parser)]
#[command(name = "tristar", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: the tip pose of a URDF chain at given joint values.
    Fk(commands::fk::Args),
    /// Inverse kinematics: joint solutions of a URDF chain for a tip pose.
    Ik(commands::ik::Args),
}

fn main() {
    let cli = Cli::parse();
    let outcome = match &cli.command {
        Command::Fk(a) => commands::fk::run(a),
        Command::Ik(a) => commands::ik::run(a),
    };
    std::process::exit(outcome.exit_code());
}
