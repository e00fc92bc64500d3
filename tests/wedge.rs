//! `firehair wedge`: the cross product of `--vary` values, one folder per
//! variant with its effective scene beside its cache, and the sheet with a
//! row per variant and a column per chosen frame. Bad `--vary` values fail
//! before anything runs, with the message `--set` gives.

use std::path::{Path, PathBuf};

use firehair::scene::Scene;

#[allow(dead_code)]
mod common;
use common::{firehair, firehair_ok};

fn work_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-wedge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Width and height from a PNG's IHDR.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[1..4], b"PNG", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn bad_vary_value_fails_before_anything_runs_with_the_set_message() {
    let dir = work_dir("bad");
    let d = dir.to_str().unwrap();
    let out = firehair(&["wedge", "--vary", "pyro.voxel_size=0.05,-1", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
    let wedge_err = String::from_utf8_lossy(&out.stderr).into_owned();
    let set = firehair(&[
        "simulate",
        "--set",
        "pyro.voxel_size=-1",
        "--out",
        dir.join("never").to_str().unwrap(),
    ]);
    assert_eq!(set.status.code(), Some(2));
    assert_eq!(wedge_err, String::from_utf8_lossy(&set.stderr));
    assert!(wedge_err.contains("pyro.voxel_size"), "{wedge_err}");
    assert!(!dir.exists(), "nothing is written before the check");

    let out = firehair(&["wedge", "--vary", "pyro.voxel_sise=1,2", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.exists());
}

/// A key varied twice would label variants by the first list while the
/// last one wins in every scene: refused, one line naming the key.
#[test]
fn a_key_varied_twice_is_refused_naming_it() {
    let dir = work_dir("twice");
    let d = dir.to_str().unwrap();
    let out = firehair(&[
        "wedge",
        "--vary",
        "pyro.disturbance=1,2",
        "--vary",
        "pyro.disturbance=3",
        "--out",
        d,
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: --vary pyro.disturbance=3: pyro.disturbance is varied twice"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing is written before the check");

    // The same value twice in one list would run two variants into one folder.
    let out = firehair(&["wedge", "--vary", "pyro.disturbance=1,1", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("pyro.disturbance-1"),
        "names the folder: {err}"
    );
    assert!(!dir.exists());
}

/// `--sheet-frames` kept duplicates and had no cap (1,000 columns ran
/// until the test timed out): refused before anything is written.
#[test]
fn sheet_frames_are_unique_within_the_shot_and_capped() {
    let dir = work_dir("sheet");
    let d = dir.to_str().unwrap();
    for (frames, list, expect) in [
        (
            "1-48",
            "24,2-30",
            "--sheet-frames 24,2-30: frame 24 is listed twice",
        ),
        ("1-48", "5,5", "--sheet-frames 5,5: frame 5 is listed twice"),
        (
            "1-1000",
            "1-1000",
            "--sheet-frames 1-1000: 1000 frames, over the limit of 64 sheet columns",
        ),
        (
            "1-48",
            "40-60",
            "--sheet-frames 40-60: frame 60 is not simulated (1-48)",
        ),
    ] {
        let out = firehair(&[
            "wedge",
            "--vary",
            "pyro.disturbance=1,2",
            "--frames",
            frames,
            "--sheet-frames",
            list,
            "--out",
            d,
        ]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{list}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with(&format!("error: {expect}")), "{err}");
        assert!(!dir.exists(), "nothing is written before the check");
    }
}

#[test]
fn two_by_two_wedge_makes_four_folders_their_scenes_and_the_sheet() {
    let dir = work_dir("grid");
    firehair_ok(&[
        "--quiet",
        "wedge",
        "--vary",
        "pyro.voxel_size=0.06,0.08",
        "--vary",
        "control.noise_amplitude=0,0.3",
        "--out",
        dir.to_str().unwrap(),
        "--frames",
        "1-3",
        "--render",
        "--set",
        "render.width=160",
        "--set",
        "render.height=120",
    ]);
    let folders = [
        ("pyro.voxel_size-0.06__control.noise_amplitude-0", 0.06, 0.0),
        (
            "pyro.voxel_size-0.06__control.noise_amplitude-0.3",
            0.06,
            0.3,
        ),
        ("pyro.voxel_size-0.08__control.noise_amplitude-0", 0.08, 0.0),
        (
            "pyro.voxel_size-0.08__control.noise_amplitude-0.3",
            0.08,
            0.3,
        ),
    ];
    for (name, voxel, noise) in folders {
        let f = dir.join(name);
        let scene = Scene::load(&f.join("firehair.scene.toml")).unwrap();
        assert_eq!(scene.pyro.voxel_size, voxel, "{name}");
        assert_eq!(scene.control.noise_amplitude, noise, "{name}");
        assert_eq!(scene.render.width, 160, "--set applies to every variant");
        for frame in [1, 2, 3] {
            assert!(
                f.join(format!("firehair.{frame:04}.vdb")).is_file(),
                "{name}"
            );
            assert!(
                f.join(format!("render/firehair.{frame:04}.png")).is_file(),
                "{name}"
            );
        }
        assert!(!f.join("firehair.0004.vdb").exists());
    }
    let m = firehair::wedge::Manifest::load(&dir).unwrap();
    assert_eq!(m.variants.len(), 4);
    // Frame 1 is the initial state (no fire yet): the sheet starts at 2.
    assert_eq!(m.sheet_frames, vec![2, 3]);
    // Four rows of 160x120 cells, two columns: taller than wide.
    let (w, h) = png_size(&dir.join("wedge_sheet.png"));
    assert!((2 * 160..3 * 160).contains(&w), "two columns: {w}x{h}");
    assert!(
        (4 * 120..5 * 120 + 4 * 60).contains(&h),
        "four rows: {w}x{h}"
    );
}
