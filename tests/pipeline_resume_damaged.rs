//! `firehair simulate --resume` on a folder whose finished frames were
//! damaged after the run: a truncated `.vdb` at the checkpoint's frame, a
//! truncated hair `.obj`, a deleted velocity sidecar, a deleted earlier
//! `.vdb`. Resume checks every file of every frame it keeps, continues from
//! the newest checkpoint before the first damaged frame (from the start when
//! there is none), says which frames it simulates again, exits 0, and leaves
//! every file byte-identical to an uninterrupted run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[allow(dead_code)]
mod pipeline_common;
use pipeline_common::frame_files;

const FRAMES: u32 = 5;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-damaged-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `firehair simulate` on the coarse scene into `out`.
fn simulate(out: &Path, extra: &[&str], abort_at: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_firehair"));
    cmd.args(["simulate", "-o"]).arg(out);
    cmd.args(["--frames", &format!("1-{FRAMES}")]);
    for s in pipeline_common::COARSE {
        cmd.args(["--set", s]);
    }
    cmd.args(["--set", "output.usd=false"]);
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

/// A finished run in a new folder.
fn finished(tag: &str) -> PathBuf {
    let out = scratch(tag);
    let o = simulate(&out, &[], None);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

fn truncate(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    std::fs::write(path, &bytes[..bytes.len() / 2]).unwrap();
}

/// Resumes, expects exit 0, `says` in stderr and the uninterrupted run's
/// files and log.
fn resume_and_compare(out: &Path, says: &[&str]) {
    let o = simulate(out, &["--resume"], None);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    for s in says {
        assert!(err.contains(s), "expected {s:?} in:\n{err}");
    }
    let got = frame_files(out);
    let want = reference();
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in want {
        assert!(
            got[name] == *bytes,
            "{name} differs from the uninterrupted run"
        );
    }
    let log = std::fs::read_to_string(out.join("firehair.log.jsonl")).unwrap();
    let frames: Vec<u64> = log
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["frame"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(frames, (1..=FRAMES as u64).collect::<Vec<_>>(), "{log}");
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_truncated_cache_at_the_checkpoint_frame_resumes_from_the_checkpoint_before() {
    // A folder with checkpoints of frames 3 and 5: killed writing the
    // checkpoint of frame 4, that of frame 3 kept aside, resumed to the
    // end, put back.
    let out = scratch("vdb");
    let o = simulate(&out, &[], Some("checkpoint:4"));
    assert!(!o.status.success());
    let ck3 = out.join("firehair.0003.checkpoint");
    let kept = std::fs::read(&ck3).unwrap();
    let o = simulate(&out, &["--resume"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&ck3, kept).unwrap();
    assert!(out.join("firehair.0005.checkpoint").is_file());
    truncate(&out.join("firehair.0005.vdb"));
    resume_and_compare(
        &out,
        &["resuming after frame 3: frames 4–5 are simulated again, as frame 5 is damaged (firehair.0005.vdb: "],
    );
}

#[test]
fn a_truncated_cache_without_an_earlier_checkpoint_resumes_from_the_start() {
    let out = finished("vdb-only");
    truncate(&out.join("firehair.0005.vdb"));
    resume_and_compare(
        &out,
        &["resuming from the start: frames 1–5 are simulated again, as frame 5 is damaged (firehair.0005.vdb: "],
    );
}

#[test]
fn a_truncated_hair_obj_is_simulated_again() {
    let out = finished("obj");
    truncate(&out.join("firehair_hair.0003.obj"));
    resume_and_compare(
        &out,
        &["frames 1–5 are simulated again, as frame 3 is damaged (firehair_hair.0003.obj"],
    );
}

#[test]
fn a_deleted_sidecar_is_simulated_again() {
    let out = finished("json");
    std::fs::remove_file(out.join("firehair_hair.0002.json")).unwrap();
    resume_and_compare(
        &out,
        &["frames 1–5 are simulated again, as frame 2 is damaged (firehair_hair.0002.json: missing)"],
    );
}

#[test]
fn a_deleted_earlier_cache_is_simulated_again() {
    let out = finished("earlier");
    std::fs::remove_file(out.join("firehair.0001.vdb")).unwrap();
    resume_and_compare(
        &out,
        &["frames 1–5 are simulated again, as frame 1 is damaged (firehair.0001.vdb: missing)"],
    );
}
