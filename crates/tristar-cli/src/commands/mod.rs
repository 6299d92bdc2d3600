//! Subcommands and what they share: number-list parsing, pose formatting, the outcome and its exit code.

pub mod apply;
pub mod files;
pub mod fk;
pub mod ik;
pub mod learn;
pub mod perceive;
pub mod robot;
pub mod scan;
pub mod segment;
pub mod simulate;
pub mod substitute;
pub mod svg;
pub mod transfer;

use std::path::PathBuf;

use clap::ValueEnum;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use tristar_geom::Pose;
use tristar_robot::Chain;

/// How a command ended; decides the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Exit {
    /// Exit 0.
    Success,
    /// Exit 1: valid request that cannot be met (unreachable pose).
    Unreachable,
    /// Exit 2: bad input.
    BadInput,
}

impl Exit {
    /// The process exit code.
    pub fn exit_code(self) -> i32 {
        match self {
            Exit::Success => 0,
            Exit::Unreachable => 1,
            Exit::BadInput => 2,
        }
    }
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable lines.
    Text,
    /// One JSON object per query (translation in metres, quaternion x y z w).
    Json,
}

/// The options every kinematics command takes.
#[derive(Debug, clap::Args)]
pub struct ChainArgs {
    /// The URDF file.
    #[arg(long)]
    pub urdf: PathBuf,
    /// The base link.
    #[arg(long)]
    pub base: String,
    /// The tip link.
    #[arg(long)]
    pub tip: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Read many queries from FILE, one JSON object a line (see the subcommand's help).
    #[arg(long, value_name = "FILE")]
    pub batch: Option<PathBuf>,
}

impl ChainArgs {
    /// Loads the chain or reports the error (bad input).
    pub fn load(&self) -> Result<Chain, String> {
        Chain::from_urdf_file(&self.urdf, &self.base, &self.tip).map_err(|e| e.to_string())
    }
}

/// Parses `a,b,c` into numbers; `what` names the flag in errors.
pub fn parse_list(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what}: item {} is `{s}`, expected a finite number", i + 1))
        })
        .collect()
}

/// The one pose format of every command (`ik --pose`, `--base-pose` of `apply`, `transfer` and `simulate`,
/// `--grasp`): `x,y,z,qx,qy,qz,qw`, translation in metres and a quaternion x y z w (normalised here; must not be
/// zero), as the poses the commands print. Six numbers (x, y, z and roll, pitch, yaw, which `simulate` once read)
/// are refused with a message that says so, rather than read as something else. See docs/decisions.md.
pub fn parse_pose(text: &str, flag: &str) -> Result<Pose, String> {
    pose_from_values(&parse_list(text, flag)?, flag)
}

/// A pose from x, y, z (m) and a quaternion qx, qy, qz, qw (normalised here; must not be zero): the numbers of
/// [`parse_pose`], or of a batch line's `"pose"`.
pub fn pose_from_values(v: &[f64], what: &str) -> Result<Pose, String> {
    if v.len() == 6 {
        return Err(format!(
            "{what}: expected 7 numbers x,y,z,qx,qy,qz,qw (m; quaternion x y z w), got 6: roll, pitch, yaw are not \
             read, give the rotation as a quaternion (e.g. no rotation: 0,0,0,1)"
        ));
    }
    if v.len() != 7 {
        return Err(format!("{what}: expected 7 numbers x,y,z,qx,qy,qz,qw (m; quaternion x y z w), got {}", v.len()));
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(format!("{what}: holds a non-finite number"));
    }
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    if q.norm() < 1e-9 {
        return Err(format!("{what}: the quaternion (qx,qy,qz,qw) is zero"));
    }
    Ok(Pose::from_parts(Translation3::new(v[0], v[1], v[2]), UnitQuaternion::from_quaternion(q)))
}

/// Translation and quaternion (x y z w) of a pose.
pub fn pose_values(t: &Pose) -> ([f64; 3], [f64; 4]) {
    let p = t.translation.vector;
    let q = t.rotation.coords; // (i, j, k, w)
    ([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
}

/// Reads a batch file into (line number, line) pairs, skipping blank lines and `#` comments.
pub fn read_batch(path: &std::path::Path) -> Result<Vec<(usize, String)>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read the batch file: {e}", path.display()))?;
    Ok(text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| (i + 1, l.to_string()))
        .collect())
}

/// Prints a bad-input message in the chosen format (stderr for text, a JSON error object on stdout for json).
pub fn report_bad(format: Format, message: &str) -> Exit {
    match format {
        Format::Text => eprintln!("tristar: {message}"),
        Format::Json => println!("{}", serde_json::json!({ "error": "bad_input", "message": message })),
    }
    Exit::BadInput
}

/// Runs `one` on every query of the batch file `path` (one JSON object per line) with its line number, and returns
/// the worst exit; a line that is not a `Q` is bad input, reported with what was `expected`.
pub fn run_batch<Q: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    format: Format,
    expected: &str,
    one: impl Fn(Q, usize) -> Exit,
) -> Exit {
    let lines = match read_batch(path) {
        Ok(l) => l,
        Err(m) => return report_bad(format, &m),
    };
    let mut worst = Exit::Success;
    for (n, l) in lines {
        let o = match serde_json::from_str::<Q>(&l) {
            Ok(q) => one(q, n),
            Err(e) => report_bad(format, &format!("{}: line {n}: {e}; expected {expected}", path.display())),
        };
        worst = worst.max(o);
    }
    worst
}

/// Why a command stopped short: bad input (exit 2) or a valid request that cannot be met (exit 1). The message
/// names the file, flag or line.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// Exit 2.
    Bad(String),
    /// Exit 1.
    NotExecutable(String),
}

impl Failure {
    /// Prints the message on stderr and returns the outcome.
    pub fn report(&self) -> Exit {
        match self {
            Failure::Bad(m) => {
                eprintln!("tristar: {m}");
                Exit::BadInput
            }
            Failure::NotExecutable(m) => {
                eprintln!("tristar: not executable: {m}");
                Exit::Unreachable
            }
        }
    }
}

/// Maps a command's result onto its outcome, printing the failure.
pub fn finish(result: Result<Exit, Failure>) -> Exit {
    result.unwrap_or_else(|f| f.report())
}

/// Bad input.
pub fn bad(message: impl Into<String>) -> Failure {
    Failure::Bad(message.into())
}

impl From<String> for Failure {
    fn from(m: String) -> Self {
        Failure::Bad(m)
    }
}

/// The environment variable that names the models folder (`robots/`, `objects/`) of an installed `tristar`.
pub const MODELS_ENV: &str = "TRISTAR_MODELS";

/// The models folder (`robots/placements.ron` and its URDFs, `objects/<name>.obj` with sidecars), found in one
/// documented order: the `--models` flag, then `$TRISTAR_MODELS`, then the `models/` folder of the source tree this
/// binary was built from, when it still exists. An installed binary with neither flag nor variable, away from its
/// source tree, gets an error that says so.
pub fn models_dir(flag: Option<&std::path::Path>) -> Result<PathBuf, Failure> {
    if let Some(dir) = flag {
        return Ok(dir.to_path_buf());
    }
    if let Some(dir) = std::env::var_os(MODELS_ENV).filter(|v| !v.is_empty()) {
        return Ok(PathBuf::from(dir));
    }
    let built = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    if built.join("robots").is_dir() {
        return Ok(built);
    }
    Err(bad(format!(
        "no models folder: give --models DIR or set {MODELS_ENV} (the folder that holds robots/ and objects/)"
    )))
}
