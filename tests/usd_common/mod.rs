//! Pixar's usd-core for the tests: the interpreter of the virtual
//! environment the README's test command makes, and a runner for the
//! scripts under `tests/usd/`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `$FIREHAIR_USD_PYTHON`, else `target/usd-venv/bin/python`.
pub fn usd_python() -> PathBuf {
    let p = std::env::var_os("FIREHAIR_USD_PYTHON").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("target/usd-venv/bin/python"),
        PathBuf::from,
    );
    assert!(
        p.is_file(),
        "{}: no Python with usd-core; make it with `python3 -m venv --system-site-packages \
         target/usd-venv && target/usd-venv/bin/pip install usd-core` (the README's test command does)",
        p.display()
    );
    p
}

/// Runs a Python snippet (or script with `args`) with usd-core; panics
/// with its output if it fails.
pub fn run_python(script: &Path, args: &[&str]) -> String {
    let out = Command::new(usd_python())
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{} failed:\n{}\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs Python source text with usd-core.
pub fn run_source(dir: &Path, source: &str, args: &[&str]) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let script = dir.join("make.py");
    std::fs::write(&script, source).unwrap();
    run_python(&script, args)
}

/// A fresh temporary folder.
pub fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped example character.
pub fn walker() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/usd/walker.usdc")
}
