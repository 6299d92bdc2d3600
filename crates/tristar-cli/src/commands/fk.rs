//! `tristar fk`: the tip pose at given joint values.
//!
//! Batch lines: `{"joints": [q1, q2, ...]}`.

use serde::Deserialize;
use serde_json::json;
use tristar_robot::Chain;

use super::{ChainArgs, Exit, Format, parse_list, pose_values, report_bad, run_batch};

/// Arguments of `tristar fk`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:
  tristar fk --urdf models/robots/ur5e.urdf --base base --tip tool0 --joints -1.57,-1.2,1.4,-1.6,-1.57,0
  tristar fk --urdf models/robots/youbot_arm.urdf --base arm_link_0 --tip tcp --joints 2.9,1.1,-2.5,1.7,2.9 --format json
  tristar fk --urdf models/robots/ur5e.urdf --base base --tip tool0 --batch queries.jsonl --format json

Prints the tip pose as x y z qx qy qz qw (metres, quaternion x y z w). Batch lines: {\"joints\": [q1, ...]}.")]
pub struct Args {
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Joint values q1,q2,... (radians, metres for prismatic joints), base to tip.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "batch")]
    pub joints: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    joints: Vec<f64>,
}

fn one(chain: &Chain, q: &[f64], format: Format, line: Option<usize>) -> Exit {
    match chain.fk(q) {
        Ok(t) => {
            let (p, r) = pose_values(&t);
            match format {
                Format::Text => {
                    println!("{} {} {} {} {} {} {}", p[0], p[1], p[2], r[0], r[1], r[2], r[3]);
                }
                Format::Json => println!("{}", json!({ "translation": p, "quaternion": r })),
            }
            Exit::Success
        }
        Err(e) => report_bad(format, &with_line(line, &format!("--joints: {e}"))),
    }
}

fn with_line(line: Option<usize>, m: &str) -> String {
    match line {
        Some(l) => format!("batch line {l}: {m}"),
        None => m.to_string(),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Exit {
    let format = args.chain.format;
    let chain = match args.chain.load() {
        Ok(c) => c,
        Err(m) => return report_bad(format, &m),
    };
    if let Some(path) = &args.chain.batch {
        return run_batch(path, format, "{\"joints\": [..]}", |qy: Query, n| one(&chain, &qy.joints, format, Some(n)));
    }
    let Some(text) = &args.joints else { return report_bad(format, "--joints or --batch is required") };
    match parse_list(text, "--joints") {
        Ok(q) => one(&chain, &q, format, None),
        Err(m) => report_bad(format, &m),
    }
}
