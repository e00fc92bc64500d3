//! `firehair simulate --resume`: a run killed (SIGKILL) during the fire
//! step, during the cache write or during the checkpoint write, then
//! resumed, leaves every `.vdb`, hair `.obj` and velocity sidecar
//! byte-identical to an uninterrupted run, no temporary file and a log with
//! each frame once. A resume of another scene or program version is refused
//! naming what differs, and leaves the folder as it was.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[allow(dead_code)]
mod pipeline_common;
use pipeline_common::frame_files;

const FRAMES: u32 = 6;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-resume-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `firehair -q simulate` on the coarse scene into `out`.
fn simulate(out: &Path, extra: &[&str], abort_at: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_firehair"));
    cmd.args(["-q", "simulate", "-o"]).arg(out);
    cmd.args(["--frames", &format!("1-{FRAMES}")]);
    for s in pipeline_common::COARSE {
        cmd.args(["--set", s]);
    }
    cmd.args(extra);
    cmd.env_remove("FIREHAIR_TEST_ABORT_AT");
    if let Some(a) = abort_at {
        cmd.env("FIREHAIR_TEST_ABORT_AT", a);
    }
    cmd.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The uninterrupted run, made once.
fn reference() -> &'static BTreeMap<String, Vec<u8>> {
    static REF: OnceLock<BTreeMap<String, Vec<u8>>> = OnceLock::new();
    REF.get_or_init(|| {
        let out = scratch("reference");
        let o = simulate(&out, &[], None);
        assert!(o.status.success(), "{}", stderr(&o));
        let f = frame_files(&out);
        assert_eq!(f.len(), 3 * FRAMES as usize);
        std::fs::remove_dir_all(&out).unwrap();
        f
    })
}

/// The frames of the log, in order.
fn log_frames(out: &Path) -> Vec<u64> {
    std::fs::read_to_string(out.join("firehair.log.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["frame"].as_u64().unwrap()
        })
        .collect()
}

/// Kills a run at each point in turn, then resumes; returns what the
/// folder held after each kill.
fn kill_and_resume(tag: &str, kills: &[&str]) -> Vec<Vec<String>> {
    let out = scratch(tag);
    let mut after_kills = Vec::new();
    for k in kills {
        let resume: &[&str] = if after_kills.is_empty() {
            &[]
        } else {
            &["--resume"]
        };
        let o = simulate(&out, resume, Some(k));
        assert_eq!(
            o.status.signal(),
            Some(9),
            "{k}: {:?} {}",
            o.status,
            stderr(&o)
        );
        after_kills.push(names(&out));
    }
    let o = simulate(&out, &["--resume"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = frame_files(&out);
    let want = reference();
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in want {
        assert!(
            got[name] == *bytes,
            "{tag}: {name} differs from the uninterrupted run"
        );
    }
    let left = names(&out);
    assert!(
        left.iter()
            .all(|n| !n.ends_with(".tmp") && n != ".firehair.lock"),
        "{tag}: {left:?}"
    );
    // Only the last checkpoint is kept.
    let checkpoints: Vec<&String> = left.iter().filter(|n| n.ends_with(".checkpoint")).collect();
    assert_eq!(checkpoints, vec!["firehair.0006.checkpoint"], "{tag}");
    let frames = log_frames(&out);
    let mut unique = frames.clone();
    unique.dedup();
    assert_eq!(unique, frames, "{tag}: a frame logged twice: {frames:?}");
    assert!(frames.windows(2).all(|w| w[0] < w[1]), "{frames:?}");
    assert_eq!(frames.last(), Some(&(FRAMES as u64)));
    std::fs::remove_dir_all(&out).unwrap();
    after_kills
}

#[test]
fn two_identical_runs_give_byte_identical_files() {
    let out = scratch("twice");
    let o = simulate(&out, &[], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(frame_files(&out) == *reference(), "a second run differs");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn killed_during_the_fire_step_resumes_identically() {
    let seen = kill_and_resume("pyro", &["pyro:4"]);
    // Frame 4 was never written; nothing half-written is left.
    assert!(
        !seen[0].iter().any(|n| n.contains(".0004.")),
        "{:?}",
        seen[0]
    );
    assert!(
        seen[0].iter().any(|n| n.ends_with(".checkpoint")),
        "{:?}",
        seen[0]
    );
}

#[test]
fn killed_during_the_cache_write_resumes_identically() {
    let seen = kill_and_resume("cache", &["cache:3"]);
    assert!(seen[0]
        .iter()
        .any(|n| n.starts_with(".firehair.0003.vdb.") && n.ends_with(".tmp")));
    assert!(!seen[0].contains(&"firehair.0003.vdb".to_string()));
    assert!(
        seen[0].contains(&"firehair.0002.checkpoint".to_string()),
        "{:?}",
        seen[0]
    );
}

#[test]
fn killed_during_the_checkpoint_write_resumes_identically() {
    let seen = kill_and_resume("checkpoint", &["checkpoint:3"]);
    // The frame's cache is complete, its checkpoint only in the temporary file.
    assert!(seen[0].contains(&"firehair.0003.vdb".to_string()));
    assert!(seen[0]
        .iter()
        .any(|n| n.starts_with(".firehair.0003.checkpoint.")));
    assert!(
        seen[0].contains(&"firehair.0002.checkpoint".to_string()),
        "{:?}",
        seen[0]
    );
}

#[test]
fn killed_before_anything_and_again_after_resuming_still_identical() {
    // Frame 1 killed in its fire step (no checkpoint yet: --resume starts
    // over), then the resumed run killed writing the last cache.
    let seen = kill_and_resume("twice-killed", &["pyro:1", "cache:6", "checkpoint:6"]);
    assert!(
        !seen[0].iter().any(|n| n.ends_with(".checkpoint")),
        "{:?}",
        seen[0]
    );
    assert!(
        seen[1].contains(&"firehair.0005.checkpoint".to_string()),
        "{:?}",
        seen[1]
    );
}

#[test]
fn resuming_another_scene_or_version_is_refused_naming_the_difference() {
    let out = scratch("wrong");
    let o = simulate(&out, &[], Some("pyro:4"));
    assert_eq!(o.status.signal(), Some(9));
    let before = names(&out);
    let log = std::fs::read(out.join("firehair.log.jsonl")).unwrap();
    assert!(!log.is_empty());

    let o = simulate(&out, &["--resume", "--set", "pyro.dissipation=0.25"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("pyro.dissipation") && e.contains("0.25 now"),
        "{e}"
    );
    assert!(!e.contains("pyro.voxel_size"), "{e}");

    // Another program version: the checkpoint's header says so.
    let (frame, path) = firehair::io::checkpoint::list(&out, "firehair")
        .pop()
        .unwrap();
    let mut ck = firehair::io::checkpoint::read(&path).unwrap();
    assert_eq!(ck.header.frame, frame);
    ck.header.program = "firehair 0.0.1 (commit 0123abc)".into();
    firehair::io::checkpoint::write(&path, &ck.header, &ck.hair, &ck.pyro, || Ok(())).unwrap();
    let o = simulate(&out, &["--resume"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("0.0.1 (commit 0123abc)") && e.contains(&firehair::pipeline::program_version()),
        "{e}"
    );

    // Neither refusal touched the folder: same files, same log (only the
    // killed run's lock and temporaries are gone).
    let outputs = |v: &[String]| -> Vec<String> {
        v.iter()
            .filter(|n| !n.ends_with(".tmp") && !n.ends_with(".lock"))
            .cloned()
            .collect()
    };
    let (now, was) = (outputs(&names(&out)), outputs(&before));
    assert_eq!(now, was);
    assert_eq!(std::fs::read(out.join("firehair.log.jsonl")).unwrap(), log);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn resume_without_a_checkpoint_starts_over_and_hair_only_is_refused() {
    let out = scratch("none");
    let o = simulate(&out, &["--resume"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(frame_files(&out) == *reference());
    let o = simulate(&out, &["--resume", "--hair-only"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--hair-only"), "{}", stderr(&o));
    // A finished run resumed has nothing left to do and leaves it alone.
    let o = simulate(&out, &["--resume"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(frame_files(&out) == *reference());
    assert_eq!(log_frames(&out), (1..=FRAMES as u64).collect::<Vec<_>>());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_later_first_frame_says_the_fire_starts_from_nothing() {
    let out = scratch("later");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_firehair"));
    cmd.args(["simulate", "--hair-only", "--frames", "3-4", "-o"])
        .arg(&out);
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("starts the shot at frame 3") && e.contains("fire from nothing"),
        "{e}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_rerun_that_fails_in_set_up_keeps_the_old_log_and_scene() {
    let out = scratch("setup");
    let o = simulate(&out, &[], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = std::fs::read(out.join("firehair.log.jsonl")).unwrap();
    let scene = std::fs::read(out.join("firehair.scene.toml")).unwrap();
    // Valid as a value, refused when the character is built.
    let o = simulate(&out, &["--set", "character.motion=keyframes"], None);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("keyframes"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("firehair.log.jsonl")).unwrap(), log);
    assert_eq!(
        std::fs::read(out.join("firehair.scene.toml")).unwrap(),
        scene
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// A checkpoint renamed to another frame's name is refused before anything
/// is touched: exit 2, one line naming the file and both frames, and the
/// folder (log, caches, checkpoint) byte-identical afterwards.
#[test]
fn a_checkpoint_under_another_frames_name_is_refused_untouched() {
    let out = scratch("renamed");
    let o = simulate(&out, &[], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let (frame, path) = firehair::io::checkpoint::list(&out, "firehair")
        .pop()
        .unwrap();
    assert_eq!(frame, FRAMES);
    let renamed = out.join("firehair.0003.checkpoint");
    std::fs::rename(&path, &renamed).unwrap();
    let everything = |dir: &Path| -> BTreeMap<String, Vec<u8>> {
        names(dir)
            .into_iter()
            .filter(|n| !n.ends_with(".lock") && dir.join(n).is_file())
            .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
            .collect()
    };
    let before = everything(&out);

    let o = simulate(&out, &["--resume"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    let want = format!("{} holds frame {FRAMES}, not frame 3", renamed.display());
    assert!(e.contains(&want), "{e}");
    assert!(everything(&out) == before, "the folder is unchanged");
    assert_eq!(log_frames(&out), (1..=FRAMES as u64).collect::<Vec<_>>());
    std::fs::remove_dir_all(&out).unwrap();
}
