//! A procedural crowd split into parts (`crowd.only`) and merged back
//! (`firehair merge`): the merged caches and hair files are byte for byte
//! those of one run of the whole crowd, where the instances' fire meets
//! too; parts
//! that are not one crowd, and a part of a simulated crowd, are user errors.
//!
//! `cargo test --release --test crowd_merge`

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
mod pipeline_common;

use std::path::{Path, PathBuf};

use common::firehair;
use firehair::io::vdb::{self, Leaves};
use pipeline_common::frame_files;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("firehair_merge_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Three characters close enough that their fire meets.
const CROWD: &str =
    "crowd.instances=[[-0.1, 0, 10, 0, 1], [0.1, 0, -5, 0.35, 2], [0, 0.2, 40, 0.7, 3]]";

/// `simulate --procedural` of the three, frames 1–4, with `extra`.
fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    run_frames(out, "1-4", extra)
}

/// As [`run`], of `frames`.
fn run_frames(out: &Path, frames: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["simulate", "--procedural", "--frames", frames, "-o"];
    args.push(out.to_str().unwrap());
    args.extend(["--set", "groom.strands=8", "--set", CROWD]);
    args.extend(extra);
    firehair(&args)
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Active voxels of grid `name` in the cache at `path`, by index.
fn active(path: &Path, name: &str) -> std::collections::BTreeSet<[i32; 3]> {
    let file = vdb::read(path).unwrap();
    let Leaves::Scalar(leaves) = &file.grid(name).unwrap().leaves else {
        panic!("{name} is not a float grid")
    };
    let mut out = std::collections::BTreeSet::new();
    for l in leaves {
        for o in 0..512 {
            if l.mask.get(o) {
                let local = firehair::grid::offset_to_local(o);
                out.insert((l.origin + local).to_array());
            }
        }
    }
    out
}

/// "N frames (M with fire)" of the stage line a command printed.
fn fire_count(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let line = (text.lines().find(|l| l.contains(" with fire)")))
        .unwrap_or_else(|| panic!("no stage line in: {text}"));
    let from = line.find(".usda: ").expect("the stage's path") + ".usda: ".len();
    let to = from + line[from..].find(')').expect("the count's end") + 1;
    line[from..to].to_string()
}

#[test]
fn the_merged_parts_are_the_whole_crowds_caches_byte_for_byte() {
    let (whole, first, rest, merged) = (
        scratch("whole"),
        scratch("first"),
        scratch("rest"),
        scratch("merged"),
    );
    let whole_run = run(&whole, &[]);
    ok(&whole_run);
    ok(&run(&first, &["--set", "crowd.only=[1, 1]"]));
    ok(&run(&rest, &["--set", "crowd.only=[2, 3]"]));
    // The parts meet: voxels where the first character's fire and the
    // others' both reach.
    let frame = "firehair.0004.vdb";
    let shared = active(&first.join(frame), "part_weight")
        .intersection(&active(&rest.join(frame), "part_weight"))
        .count();
    assert!(shared > 50, "only {shared} voxels shared");
    // Given in either order.
    let o = firehair(&[
        "merge",
        rest.to_str().unwrap(),
        first.to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
    ]);
    ok(&o);
    // Its stage counts the fire it merged as the whole crowd's run counts
    // the fire it wrote, and as reading the frames back does.
    let read_back = firehair(&["usd", merged.to_str().unwrap()]);
    ok(&read_back);
    let merged_count = fire_count(&o.stderr);
    assert_eq!(merged_count, fire_count(&whole_run.stderr));
    assert_eq!(merged_count, fire_count(&read_back.stderr));
    assert!(merged_count.starts_with("4 frames ("), "{merged_count}");
    // Every cache, hair OBJ and sidecar.
    let (a, b) = (frame_files(&whole), frame_files(&merged));
    assert_eq!(a.len(), 12);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs from the whole crowd's");
    }
    // The merged folder names the whole crowd's scene: it renders and
    // scores as a run does.
    let scene = std::fs::read_to_string(merged.join("firehair.scene.toml")).unwrap();
    assert!(scene.contains("only = []"), "{scene}");
    for d in [whole, first, rest, merged] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn parts_that_are_not_one_crowd_and_a_simulated_part_are_user_errors() {
    let dir = scratch("errors");
    let (a, b, c) = (dir.join("a"), dir.join("b"), dir.join("c"));
    let part = |out: &Path, rows: &str| {
        let set = format!("crowd.only={rows}");
        let o = run_frames(out, "1-2", &["--set", &set]);
        ok(&o);
    };
    part(&a, "[1, 2]");
    part(&b, "[2, 3]");
    part(&c, "[3, 3]");
    let merge = |parts: &[&Path]| {
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| p.to_str().unwrap()));
        let out = dir.join("out");
        args.extend(["-o", out.to_str().unwrap()]);
        let o = firehair(&args);
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = merge(&[&a, &b]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("rows 2-3 overlap an earlier part's"), "{err}");
    let (code, err) = merge(&[&c]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("rows 1-2 are in no part"), "{err}");
    let (code, err) = merge(&[&a]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("rows 3-3 of the crowd are in no part"),
        "{err}"
    );
    // A frame one part lacks.
    std::fs::remove_file(c.join("firehair.0002.vdb")).unwrap();
    let (code, err) = merge(&[&a, &c]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("firehair.0002.vdb: missing"), "{err}");
    // A folder that is no part.
    let plain = dir.join("plain");
    ok(&run_frames(&plain, "1-1", &[]));
    let (code, err) = merge(&[&plain]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("not a part of a crowd"), "{err}");
    // Simulated, the instances are one flow: refused before anything runs.
    let o = firehair(&[
        "simulate",
        "--frames",
        "1-1",
        "-o",
        dir.join("sim").to_str().unwrap(),
        "--set",
        CROWD,
        "--set",
        "crowd.only=[1, 1]",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("crowd.only") && err.contains("procedural"),
        "{err}"
    );
    // The farm refuses to split a simulated crowd, before it needs Slurm.
    let farm_dir = dir.join("farm");
    let o = firehair(&[
        "farm",
        "submit",
        "--vary",
        "procedural.seed=1,2",
        "--parts",
        "2",
        "--set",
        CROWD,
        "--out",
        farm_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--parts 2: variant procedural.seed=1 is not procedural"),
        "{err}"
    );
    assert!(!farm_dir.join("farm.json").exists());
    // Rows out of range name the key and the range.
    let o = run(&dir.join("bad"), &["--set", "crowd.only=[2, 5]"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("crowd.only") && err.contains("1 <= first <= last <= 3"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
