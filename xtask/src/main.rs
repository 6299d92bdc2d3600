//! `cargo xtask`: the project's chores as a Rust program, so nothing needs a shell script.
//!
//! - `cargo xtask scenarios`: the end-to-end regression scenarios against `fixtures/golden/`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("scenarios") => scenarios(),
        Some("help") | Some("--help") | Some("-h") | None => {
            print_help();
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("xtask: unknown task `{other}`\n");
            print_help();
            ExitCode::from(2)
        }
    }
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\n\
         tasks:\n  \
         scenarios    run the end-to-end regression scenarios (Star 1, 2, 3) against fixtures/golden/"
    );
}

fn scenarios() -> ExitCode {
    println!(
        "tristar scenarios: no scenario exists yet.\n\
         The simulation, the seven task evaluators and the scenario matrix of docs/ARCHITECTURE.md arrive with \
         issue 6 (Star 1), issue 7 (Star 2) and issue 8 (Star 3). Nothing was run and nothing was compared."
    );
    ExitCode::SUCCESS
}
