//! `cargo xtask`: the project's chores as a Rust program, so nothing needs a shell script. Each task is a module
//! with a usage line; `cargo xtask` lists them, `cargo xtask TASK --help` prints a task's usage.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod align_probe;
mod args;
mod gen_base_skill;
mod gen_demos;
mod gen_objects;
mod gen_views;
mod icp_probe;
mod results;
mod scenarios;
mod scoop_probe;
mod sdf_probe;
mod seg_probe;
mod timing;

/// One task: its name, what it does, its usage, and how to run it from the workspace root with its arguments.
struct Task {
    name: &'static str,
    summary: &'static str,
    usage: &'static str,
    run: fn(&Path, &[String]) -> anyhow::Result<()>,
}

const TASKS: &[Task] = &[
    Task {
        name: "scenarios",
        summary: "the scenario matrix (Star 1-3, tool scanning) against fixtures/golden/",
        usage: scenarios::USAGE,
        run: |root, args| scenarios::run(root, &scenarios::Options::parse(args)?),
    },
    Task {
        name: "results",
        summary: "write docs/results.md from fixtures/golden/, bench/peers/results/ and criterion's output",
        usage: results::USAGE,
        run: results::run,
    },
    Task {
        name: "gen-demos",
        summary: "regenerate models/demos/ (20 teacher demonstrations per task)",
        usage: "cargo xtask gen-demos (no arguments)",
        run: |root, args| no_arguments(args).and_then(|()| gen_demos::run(&root.join("models"))),
    },
    Task {
        name: "gen-objects",
        summary: "regenerate models/objects/ (meshes and RON sidecars) from the catalogue in tristar-sim",
        usage: "cargo xtask gen-objects (no arguments)",
        run: |root, args| no_arguments(args).and_then(|()| gen_objects::run(&root.join("models/objects"))),
    },
    Task {
        name: "gen-views",
        summary: "regenerate fixtures/views/ (the tutorial's depth views: 16-bit PNGs and their cameras)",
        usage: "cargo xtask gen-views (no arguments)",
        run: |root, args| no_arguments(args).and_then(|()| gen_views::run(root)),
    },
    Task {
        name: "gen-base-skill",
        summary: "regenerate fixtures/bad/skills/base.ron (the skill of fixtures/bad/demos/control)",
        usage: "cargo xtask gen-base-skill (no arguments)",
        run: |root, args| no_arguments(args).and_then(|()| gen_base_skill::run(&root.join("fixtures/bad"))),
    },
    Task {
        name: "icp-probe",
        summary: "registration timed as bench/peers/sgprobe.py times small_gicp (the side by side's probe)",
        usage: icp_probe::USAGE,
        run: icp_probe::run,
    },
    Task {
        name: "sdf-probe",
        summary: "a mesh's shape diameter function timed and compared face by face with CGAL's",
        usage: sdf_probe::USAGE,
        run: |_, args| sdf_probe::run(args),
    },
    Task {
        name: "seg-probe",
        summary: "the segmentation sweep timed, with its segment counts (the CGAL side by side's probe)",
        usage: seg_probe::USAGE,
        run: |_, args| seg_probe::run(args),
    },
    Task {
        name: "align-probe",
        summary: "the three-step alignment of the Star 2 bench's pair timed in CPU time, with its errors",
        usage: align_probe::USAGE,
        run: |_, args| align_probe::run(args),
    },
    Task {
        name: "scoop-probe",
        summary: "scoops of a shipped object off the bare table, swept over tilt, height and rise, scored by physics",
        usage: scoop_probe::USAGE,
        run: |_, args| scoop_probe::run(args),
    },
];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first().map(String::as_str) else {
        print_help();
        return ExitCode::SUCCESS;
    };
    if matches!(name, "help" | "--help" | "-h") {
        print_help();
        return ExitCode::SUCCESS;
    }
    let Some(task) = TASKS.iter().find(|t| t.name == name) else {
        eprintln!("xtask: unknown task `{name}`\n");
        print_help();
        return ExitCode::from(2);
    };
    let rest = &args[1..];
    if rest.iter().any(|a| a == "--help" || a == "-h") {
        println!("{}: {}\n\n{}", task.name, task.summary, task.usage);
        return ExitCode::SUCCESS;
    }
    match (task.run)(&project_root(), rest) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<args::UsageError>() => {
            eprintln!("xtask {}: {e:#}\n\nusage: {}", task.name, task.usage);
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("xtask {}: {e:#}", task.name);
            ExitCode::FAILURE
        }
    }
}

fn print_help() {
    println!("cargo xtask <task> [--help]\n\ntasks:");
    for t in TASKS {
        println!("  {:<15}{}", t.name, t.summary);
    }
}

fn no_arguments(args: &[String]) -> anyhow::Result<()> {
    match args.first() {
        Some(a) => args::usage!("takes no arguments, got `{a}`"),
        None => Ok(()),
    }
}

/// The workspace root: the parent of this crate's directory.
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}
