//! Damaged USD stages never crash firehair: the two reproducers in
//! `tests/fuzz_corpus/` (an allocation of petabytes that aborts and a panic
//! inside the `openusd` reader) and 40 seeded mutations of the shipped
//! walker (bytes changed, or the file cut) each end a one-frame `simulate`
//! with exit 0, or with exit 2 and one line naming the file: never a panic,
//! an abort or a hang.
//!
//! ```text
//! cargo test --release --test body_fuzz
//! ```

mod usd_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use usd_common::{temp, walker};

/// Runs a one-frame simulate on `stage`: (exit code, stderr).
fn run(stage: &Path, out: &Path) -> (i32, String) {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/usd_character.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .arg("simulate")
        .arg(&scene)
        .arg("-o")
        .arg(out)
        .args(["--frames", "1-1", "-q"])
        .args(["--set", "pyro.voxel_size=0.05", "--set", "groom.strands=4"])
        .arg("--set")
        .arg(format!("shot.usd_file={}", stage.display()))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(out);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn check(stage: &Path, out: &Path) -> i32 {
    let (code, err) = run(stage, out);
    assert!(
        code == 0 || code == 2,
        "{}: exit {code} (a crash): {err}",
        stage.display()
    );
    if code == 2 {
        assert_eq!(err.lines().count(), 1, "{}: {err}", stage.display());
        assert!(err.contains(&stage.display().to_string()), "{err}");
    }
    code
}

#[test]
fn damaged_stages_are_refused_not_crashed_on() {
    let dir = temp("body-fuzz");
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    for name in [
        "usd-simulate-alloc-abort.usdc",
        "usd-simulate-index-panic.usdc",
    ] {
        let code = check(&corpus.join(name), &dir.join("out"));
        assert_eq!(code, 2, "{name} was read");
    }
    let original = std::fs::read(walker()).unwrap();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let (mut refused, mut read) = (0, 0);
    for case in 0..40 {
        let mut bytes = original.clone();
        if case % 8 == 0 {
            bytes.truncate((next() as usize) % bytes.len());
        } else {
            for _ in 0..1 + next() % 16 {
                let k = (next() as usize) % bytes.len();
                bytes[k] = next() as u8;
            }
        }
        let path: PathBuf = dir.join(format!("m{case:02}.usdc"));
        std::fs::write(&path, &bytes).unwrap();
        match check(&path, &dir.join("out")) {
            0 => read += 1,
            _ => refused += 1,
        }
    }
    eprintln!("40 mutated stages: {read} read, {refused} refused");
    assert!(refused >= 5, "only {refused} of 40 damaged stages refused");
    std::fs::remove_dir_all(&dir).unwrap();
}
