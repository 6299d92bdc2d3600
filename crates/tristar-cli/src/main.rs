//! `tristar`: the command-line front end. It parses arguments, reads files, calls the library crates and prints;
//! it holds no algorithm of its own.

use clap::Parser;

/// Learn tool-use skills from demonstrations and run them with new tools, objects and robots.
#[derive(Debug, Parser)]
#[command(name = "tristar", version, about)]
struct Cli {}

fn main() {
    let _cli = Cli::parse();
    eprintln!(
        "tristar: no subcommand exists yet; kinematics (fk, ik), learn, apply, substitute, transfer, scan, segment \
         and simulate arrive with their issues. See README.md."
    );
    std::process::exit(2);
}
