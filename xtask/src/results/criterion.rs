//! The criterion benchmarks (`cargo bench`, `crates/*/benches`), rendered from criterion's output:
//! every `new/estimates.json` under the criterion directory, named by the `full_id` of the `benchmark.json` beside it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use anyhow::Context;
use serde::Deserialize;

#[derive(Deserialize)]
struct Benchmark {
    full_id: String,
}

#[derive(Deserialize)]
struct Estimates {
    mean: Estimate,
    median: Estimate,
}

#[derive(Deserialize)]
struct Estimate {
    point_estimate: f64,
    confidence_interval: Interval,
}

#[derive(Deserialize)]
struct Interval {
    lower_bound: f64,
    upper_bound: f64,
}

/// Every `new` directory under `dir` (criterion's layout: `<group>/<function>/[<value>/]new/`).
fn new_dirs(dir: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| dir.display().to_string())? {
        let path = entry.with_context(|| dir.display().to_string())?.path();
        if !path.is_dir() {
            continue;
        }
        if path.file_name().is_some_and(|n| n == "new") {
            if path.join("estimates.json").is_file() {
                out.push(path);
            }
        } else if path.file_name().is_none_or(|n| n != "base" && n != "change" && n != "report") {
            new_dirs(&path, out)?;
        }
    }
    Ok(())
}

fn read<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    serde_json::from_str(&text).with_context(|| format!("{}: not criterion's format", path.display()))
}

/// A duration given in ns, in the unit that suits it.
fn duration(ns: f64) -> String {
    match ns {
        v if v < 1e3 => format!("{v:.1} ns"),
        v if v < 1e6 => format!("{:.2} µs", v / 1e3),
        v if v < 1e9 => format!("{:.2} ms", v / 1e6),
        v => format!("{:.3} s", v / 1e9),
    }
}

/// The UTC date of a time, `YYYY-MM-DD` (Howard Hinnant's `civil_from_days`).
fn date(t: SystemTime) -> String {
    let days = t.duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs() / 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

/// The section's text; `shown` is how the file names `dir`.
pub fn section(dir: &Path, shown: &str) -> anyhow::Result<String> {
    let how = "`cargo bench` (or `cargo bench -p CRATE`), then `cargo xtask results`; the benches are in \
               `crates/*/benches`";
    if !dir.is_dir() {
        return Ok(format!("No criterion output in `{shown}`: run {how}.\n"));
    }
    let mut dirs = Vec::new();
    new_dirs(dir, &mut dirs)?;
    let mut rows = Vec::new();
    let mut newest = SystemTime::UNIX_EPOCH;
    for d in &dirs {
        let estimates: Estimates = read(&d.join("estimates.json"))?;
        let name = match read::<Benchmark>(&d.join("benchmark.json")) {
            Ok(b) => b.full_id,
            Err(_) => d.parent().and_then(|p| p.strip_prefix(dir).ok()).map_or("?".into(), |p| p.display().to_string()),
        };
        if let Ok(modified) = std::fs::metadata(d.join("estimates.json")).and_then(|m| m.modified()) {
            newest = newest.max(modified);
        }
        rows.push((name, estimates));
    }
    if rows.is_empty() {
        return Ok(format!("No criterion estimates in `{shown}`: run {how}.\n"));
    }
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let mut out = format!(
        "Criterion's estimates in `{shown}` (wall time per iteration; the newest written {}), rendered on a machine \
         with {cpu}: timings of the machine and moment they were taken, with whatever else ran then. To refresh: \
         {how}.\n\n| bench | mean | 95 % interval of the mean | median |\n|---|---:|---:|---:|\n",
        date(newest)
    );
    for (name, e) in rows {
        writeln!(
            out,
            "| {} | {} | {} – {} | {} |",
            name.replace('|', "\\|"),
            duration(e.mean.point_estimate),
            duration(e.mean.confidence_interval.lower_bound),
            duration(e.mean.confidence_interval.upper_bound),
            duration(e.median.point_estimate)
        )
        .expect("writing to a String");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_durations() {
        let t = |s: u64| SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(s);
        assert_eq!(date(t(0)), "1970-01-01");
        assert_eq!(date(t(951_782_400)), "2000-02-29");
        assert_eq!(date(t(1_798_761_600)), "2027-01-01");
        assert_eq!((duration(92.94), duration(18_200_000.0)), ("92.9 ns".into(), "18.20 ms".into()));
    }

    #[test]
    fn reads_criterions_layout() {
        let dir = std::env::temp_dir().join(format!("xtask-criterion-{}", std::process::id()));
        let new = dir.join("ur5e/fk_tool0_pose/new");
        std::fs::create_dir_all(&new).unwrap();
        let estimate = r#"{"confidence_interval":{"confidence_level":0.95,"lower_bound":90.0,"upper_bound":95.0},"point_estimate":92.9,"standard_error":1.0}"#;
        std::fs::write(new.join("estimates.json"), format!(r#"{{"mean":{estimate},"median":{estimate}}}"#)).unwrap();
        std::fs::write(new.join("benchmark.json"), r#"{"full_id":"ur5e/fk_tool0_pose"}"#).unwrap();
        let text = section(&dir, "here").unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(text.contains("| ur5e/fk_tool0_pose | 92.9 ns | 90.0 ns – 95.0 ns | 92.9 ns |"), "{text}");
        assert_eq!(
            section(&dir, "here").unwrap().lines().next().unwrap(),
            "No criterion output in `here`: run \
            `cargo bench` (or `cargo bench -p CRATE`), then `cargo xtask results`; the benches are in `crates/*/benches`."
        );
    }
}
