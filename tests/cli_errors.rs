//! Bad input on the command line gives one clear error line per problem and
//! a non-zero exit code, never a panic or a backtrace.

use std::path::PathBuf;

#[allow(dead_code)]
mod common;
use common::{firehair, firehair_ok};

fn scene_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fh-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs and returns (exit code, stderr), checking it is a clean user error.
fn fails(args: &[&str]) -> (i32, String) {
    let out = firehair(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected failure for {args:?}");
    assert!(!err.contains("panicked"), "panic for {args:?}: {err}");
    assert!(
        !err.contains("RUST_BACKTRACE"),
        "backtrace hint for {args:?}: {err}"
    );
    (out.status.code().unwrap_or(-1), err)
}

#[test]
fn unknown_key_names_file_line_column_and_the_nearest_or_known_keys() {
    let p = scene_file(
        "unknown.toml",
        "[pyro]\ndissipation = 0.3\nshreding = 0.1\n",
    );
    let (code, err) = fails(&["simulate", p.to_str().unwrap()]);
    assert_eq!(code, 2);
    let expected = format!("error: {}:3:1: pyro.shreding: unknown key", p.display());
    assert!(err.starts_with(&expected), "{err}");
    assert!(
        err.contains("unknown key; did you mean shredding?"),
        "{err}"
    );
    // Nothing close: the section's keys are listed.
    let p = scene_file("far.toml", "[pyro]\ncolour = 1\n");
    let (code, err) = fails(&["simulate", p.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("pyro.colour: unknown key (known in [pyro]: voxel_size,"),
        "{err}"
    );
}

#[test]
fn wrong_type_and_out_of_range_name_the_allowed_range() {
    let p = scene_file(
        "range.toml",
        "[pyro]\ndissipation = 4.0\nratio = \"high\"\n",
    );
    let (_, err) = fails(&["simulate", p.to_str().unwrap()]);
    let lines: Vec<_> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0]
            .contains(":2:15: pyro.dissipation: 4 is out of range (allowed: number from 0 to 1)"),
        "{err}"
    );
    assert!(
        lines[1].contains(":3:9: pyro.ratio: expected a number, found string"),
        "{err}"
    );
}

#[test]
fn not_toml_is_located() {
    let p = scene_file("broken.toml", "[pyro\ndissipation = 0.3\n");
    let (_, err) = fails(&["simulate", p.to_str().unwrap()]);
    assert!(
        err.contains("broken.toml:1:") && err.contains("not valid TOML"),
        "{err}"
    );
}

#[test]
fn bad_set_overrides_are_explained() {
    let (code, err) = fails(&["simulate", "--set", "pyro.dissipation=-1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--set pyro.dissipation=-1: pyro.dissipation: -1 is out of range"),
        "{err}"
    );
    let (_, err) = fails(&["simulate", "--set", "dissipation=0.1"]);
    assert!(err.contains("is not section.key"), "{err}");
    let (_, err) = fails(&["simulate", "--set", "pyro.dissipation"]);
    assert!(err.contains("expected section.key=value"), "{err}");
}

#[test]
fn missing_scene_file_and_bad_frames() {
    let (_, err) = fails(&["simulate", "/nonexistent/shot.toml"]);
    assert!(
        err.contains("/nonexistent/shot.toml: cannot read the scene"),
        "{err}"
    );
    let (_, err) = fails(&["simulate", "--frames", "9-3"]);
    assert!(err.contains("comes before the first"), "{err}");
    let (_, err) = fails(&["simulate", "--threads", "0"]);
    assert!(err.contains("--threads must be at least 1"), "{err}");
}

#[test]
fn printed_scene_is_a_valid_scene() {
    let out = firehair(&["scene"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("dissipation = 0.4"), "thesis default");
    let p = scene_file("printed.toml", &text);
    let out = firehair_ok(&["scene", "--from", p.to_str().unwrap()]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), text);
}

/// 50,000 unknown sections: rejected with the first 20 in file order and a
/// count of the rest (the file is indexed once, not rescanned per error).
#[test]
fn a_huge_bad_scene_prints_twenty_errors_and_counts_the_rest() {
    let text: String = (0..50_000).map(|i| format!("[unknown{i}]\n")).collect();
    let p = scene_file("huge_unknown.toml", &text);
    let (code, err) = fails(&["simulate", p.to_str().unwrap(), "-o", "unused"]);
    assert_eq!(code, 2);
    let lines: Vec<_> = err.lines().collect();
    assert_eq!(lines.len(), 21, "{}", &err[..err.len().min(2000)]);
    let first = format!("error: {}:1:2: unknown0: unknown section", p.display());
    assert!(lines[0].starts_with(&first), "{}", lines[0]);
    assert!(lines[19].contains(":20:2: unknown19: "), "{}", lines[19]);
    assert_eq!(lines[20], "error: … and 49980 more errors");
}
