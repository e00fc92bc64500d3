//! What every command-line test shares: running the built `firehair`
//! binary, its output captured and its panics without the backtrace hint
//! (`RUST_BACKTRACE` removed, so a message is compared as users see it).
//!
//! ```ignore
//! #[allow(dead_code)]
//! mod common;
//! use common::firehair;
//! let out = firehair(&["--version"]);
//! assert!(out.status.success());
//! let out = common::firehair_ok(&["--version"]); // the same, asserted
//! ```

use std::process::{Command, Output};

/// Runs `firehair ARGS…` to completion and returns its output.
pub fn firehair(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary runs")
}

/// [`firehair`], asserting the run succeeded (its stderr is the message
/// when it did not).
#[track_caller]
pub fn firehair_ok(args: &[&str]) -> Output {
    let out = firehair(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
