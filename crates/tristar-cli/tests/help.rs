//! Every command's `--help` ends with examples of that command.

mod common;

#[test]
fn every_command_has_examples() {
    let dir = common::repo();
    for cmd in ["learn", "apply", "transfer", "substitute", "scan", "segment", "fk", "ik"] {
        let (code, out, err) = common::run_in(&dir, &[cmd, "--help"]);
        assert_eq!(code, 0, "{err}");
        let examples =
            out.split("Examples:\n").nth(1).unwrap_or_else(|| panic!("`tristar {cmd} --help` has no examples"));
        assert!(
            examples.lines().next().is_some_and(|l| l.trim_start().starts_with(&format!("tristar {cmd} "))),
            "{out}"
        );
    }
    let (code, out, _) = common::run_in(&dir, &["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("Exit codes") && out.contains("tristar learn "), "{out}");
}
