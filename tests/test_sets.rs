//! The two test sets stay true: every integration test is in the quick set
//! (`cargo test-quick`, `.cargo/config.toml`: Rust and libopenvdb-dev only)
//! or in [`STUDIO`] (the full suite, the README's test command), not both;
//! and no quick test calls a tool the quick set promises not to need.
//!
//! `cargo test --release --test test_sets`

use std::collections::BTreeSet;
use std::path::Path;

/// The tests that need more than Rust and libopenvdb-dev, and what.
const STUDIO: [(&str, &str); 14] = [
    ("blender_client", "Blender"),
    (
        "body_curves",
        "usd-core (Pixar's reader, in target/usd-venv)",
    ),
    ("body_errors", "usd-core"),
    ("body_usd", "usd-core"),
    ("shot_camera", "usd-core"),
    ("usd_stage", "usd-core"),
    ("farm_slurm", "a Slurm cluster (.ci/slurm-up.sh)"),
    (
        "io_faults",
        "root (a full filesystem mounted) and pyopenvdb",
    ),
    (
        "render_validation",
        "Blender, POV-Ray, pyopenvdb and vdb_render",
    ),
    ("render_validation_fire", "Blender"),
    ("vdb_bindings", "bindgen"),
    ("vdb_compression", "pyopenvdb and vdb_print"),
    ("vdb_roundtrip", "pyopenvdb and vdb_print"),
    (
        "look_scores",
        "nothing more, but it runs every look (half a minute)",
    ),
];

/// What a quick test must not run.
const TOOLS: [&str; 12] = [
    "blender",
    "povray",
    "sbatch",
    "sinfo",
    "scontrol",
    "pyopenvdb",
    "usd_python",
    "run_python",
    "run_source",
    "vdb_print",
    "vdb_render",
    "bindgen",
];

/// The `--test` targets of the `test-quick` alias in `config`.
fn quick_targets(config: &str) -> Vec<String> {
    let doc: toml::Table = config.parse().expect(".cargo/config.toml is TOML");
    let words = doc["alias"]["test-quick"]
        .as_array()
        .expect("an alias test-quick, a list of words");
    let words: Vec<&str> = words.iter().map(|w| w.as_str().unwrap()).collect();
    assert_eq!(&words[..3], ["test", "--release", "--lib"]);
    words
        .windows(2)
        .filter(|w| w[0] == "--test")
        .map(|w| w[1].to_string())
        .collect()
}

/// The integration tests in `dir` (its top-level `.rs` files).
fn tests_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter_map(|n| n.strip_suffix(".rs").map(String::from))
        .collect()
}

/// Why the sets are wrong, if they are.
fn check(config: &str, dir: &Path) -> Result<(), String> {
    let quick = quick_targets(config);
    let quick_set: BTreeSet<String> = quick.iter().cloned().collect();
    if quick_set.len() != quick.len() {
        return Err("the quick set names a test twice".into());
    }
    let studio: BTreeSet<String> = STUDIO.iter().map(|s| s.0.to_string()).collect();
    let all = tests_in(dir);
    for t in &all {
        match (quick_set.contains(t), studio.contains(t)) {
            (true, true) => return Err(format!("{t} is in both sets")),
            (false, false) => {
                return Err(format!(
                    "{t} is in neither set: add it to test-quick in .cargo/config.toml, or to \
                     STUDIO with what it needs"
                ))
            }
            _ => {}
        }
    }
    if let Some(t) = quick_set.union(&studio).find(|t| !all.contains(*t)) {
        return Err(format!("{t} is listed but there is no tests/{t}.rs"));
    }
    // This file names the tools; it runs none.
    for t in quick.iter().filter(|t| *t != "test_sets") {
        let text = std::fs::read_to_string(dir.join(format!("{t}.rs"))).unwrap();
        if let Some(tool) = TOOLS.iter().find(|tool| text.contains(*tool)) {
            return Err(format!("{t} is quick but uses {tool}"));
        }
    }
    Ok(())
}

#[test]
fn every_test_is_quick_or_studio_and_no_quick_one_needs_a_studio_tool() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = std::fs::read_to_string(root.join(".cargo/config.toml")).unwrap();
    check(&config, &root.join("tests")).unwrap();
}

#[test]
fn a_studio_test_in_the_quick_set_fails_the_check() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = std::fs::read_to_string(root.join(".cargo/config.toml")).unwrap();
    let moved = config.replace(
        "\"test\", \"--release\", \"--lib\",",
        "\"test\", \"--release\", \"--lib\", \"--test\", \"farm_slurm\",",
    );
    assert_ne!(moved, config);
    let e = check(&moved, &root.join("tests")).unwrap_err();
    assert_eq!(e, "farm_slurm is in both sets");
}
