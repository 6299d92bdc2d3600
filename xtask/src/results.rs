//! `cargo xtask results` (stub)
pub const USAGE: &str = "cargo xtask results [--check]";
pub fn run(_root: &std::path::Path, _args: &[String]) -> anyhow::Result<()> { Ok(()) }
