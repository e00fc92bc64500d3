//! What the user sees when a write fails mid-run, and what is on disk
//! afterwards: a full disk (injected everywhere with
//! `FIREHAIR_TEST_FAIL_WRITE`, real on a small tmpfs when the tests run as
//! root), a per-file size limit (a real failed `write(2)` inside the OpenVDB
//! shim, everywhere), a reader that closes the pipe, and a rotated grid.
//! Every failed run must exit 1 naming the file and the OS error, keep each
//! earlier frame whole and logged, log nothing of the failed frame, and
//! leave no temporary file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const EXE: &str = env!("CARGO_BIN_EXE_firehair");

/// A small, fast run: about 240 kB of cache a frame, growing each frame.
/// A checkpoint is larger than a frame's cache, so with checkpoints on a
/// small disk would fill on the checkpoint first: these runs test the cache
/// writes (checkpoint writes have their own test below).
const SETS: [&str; 4] = [
    "pyro.voxel_size=0.03",
    "groom.strands=4",
    "control.samples=100",
    "output.checkpoint_every=0",
];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-iofault-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn simulate_args(out: &Path, frames: &str) -> Vec<String> {
    let mut a: Vec<String> = ["simulate", "--quiet", "--frames", frames, "--out"]
        .map(String::from)
        .to_vec();
    a.push(out.display().to_string());
    for s in SETS {
        a.extend(["--set".to_string(), s.to_string()]);
    }
    a
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Frames with a line in the run log.
fn logged_frames(dir: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(dir.join("firehair.log.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["frame"]
                .as_u64()
                .unwrap()
        })
        .collect()
}

/// Whether pyopenvdb reads every grid of `path` (None: no pyopenvdb here).
fn pyopenvdb_reads(path: &Path) -> Option<bool> {
    let code = "import sys, pyopenvdb as v; g, m = v.readAll(sys.argv[1]); \
                [x.activeVoxelCount() for x in g]; print(len(g))";
    let o = Command::new("/usr/bin/python3")
        .args(["-c", code, path.to_str().unwrap()])
        .output()
        .ok()?;
    if stderr(&o).contains("No module named") {
        return None;
    }
    Some(o.status.success())
}

/// The state after a run that failed writing frame `failed`'s cache: every
/// earlier frame complete, readable and logged; nothing of `failed` or later;
/// no temporary file.
fn check_aftermath(dir: &Path, failed: u32) {
    for f in 1..failed {
        let vdb = dir.join(format!("firehair.{f:04}.vdb"));
        let o = Command::new(EXE)
            .args(["inspect", vdb.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "frame {f}: {}", stderr(&o));
        match pyopenvdb_reads(&vdb) {
            Some(ok) => assert!(ok, "pyopenvdb cannot read {}", vdb.display()),
            None => eprintln!("pyopenvdb not installed: frame {f} checked with inspect only"),
        }
        for x in ["obj", "json"] {
            assert!(dir.join(format!("firehair_hair.{f:04}.{x}")).is_file());
        }
    }
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for n in &names {
        assert!(
            !n.starts_with('.') && !n.ends_with(".tmp"),
            "left behind: {n} in {names:?}"
        );
        let frame = n.rsplit('.').nth(1).and_then(|f| f.parse::<u32>().ok());
        if let Some(f) = frame {
            assert!(
                f < failed,
                "{n} of a frame at or after the failed frame {failed}"
            );
        }
    }
    assert_eq!(logged_frames(dir), (1..failed as u64).collect::<Vec<_>>());
}

#[test]
fn an_injected_full_disk_stops_the_run_naming_the_cache_file() {
    let dir = scratch("inject");
    let out = Command::new(EXE)
        .args(simulate_args(&dir, "1-5"))
        .env("FIREHAIR_TEST_FAIL_WRITE", "firehair.0003.vdb")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "error: cannot write {}: No space left on device (os error 28)",
            dir.join("firehair.0003.vdb").display()
        )
    );
    check_aftermath(&dir, 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The hair files and the cache of a frame are written at once: a failed
/// hair file removes the frame's cache, written meanwhile.
#[test]
fn a_failed_hair_write_stops_the_run_and_takes_the_frames_cache_with_it() {
    let dir = scratch("inject-hair");
    let out = Command::new(EXE)
        .args(simulate_args(&dir, "1-5"))
        .env("FIREHAIR_TEST_FAIL_WRITE", "firehair_hair.0003.json")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "cannot write {}",
            dir.join("firehair_hair.0003.json").display()
        )) && err
            .trim_end()
            .ends_with("No space left on device (os error 28)"),
        "{err}"
    );
    check_aftermath(&dir, 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_checkpoint_write_stops_the_run_naming_the_checkpoint() {
    let dir = scratch("checkpoint");
    let mut args = simulate_args(&dir, "1-5");
    args.retain(|a| a != "output.checkpoint_every=0");
    args.pop(); // the `--set` before it
    let out = Command::new(EXE)
        .args(&args)
        .env("FIREHAIR_TEST_FAIL_WRITE", "firehair.0003.checkpoint")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let named = dir.join("firehair.0003.checkpoint").display().to_string();
    assert!(
        err.contains(&named) && err.contains("No space left on device (os error 28)"),
        "{err}"
    );
    // Frames 1 to 3 are whole (frame 3 lost only its checkpoint) and logged,
    // and the message says so; the newest complete checkpoint is frame 2's;
    // no temporary file is left.
    assert!(
        err.contains("frames up to 3 are complete on disk and logged"),
        "{err}"
    );
    for f in 1..4 {
        let vdb = dir.join(format!("firehair.{f:04}.vdb"));
        let o = Command::new(EXE)
            .args(["inspect", vdb.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "frame {f}: {}", stderr(&o));
    }
    assert!(dir.join("firehair.0002.checkpoint").is_file());
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    assert_eq!(logged_frames(&dir), [1, 2, 3]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_write_inside_the_openvdb_shim_stops_the_run_naming_the_cache_file() {
    // The whole run's file sizes, then the same run where no file may grow
    // past frame 2's cache: frame 3's (larger) fails in the middle of
    // OpenVDB's writer, with the kernel's EFBIG, on any machine.
    let whole = scratch("fsize-whole");
    let o = Command::new(EXE)
        .args(simulate_args(&whole, "1-4"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let size = |f: u32| {
        std::fs::metadata(whole.join(format!("firehair.{f:04}.vdb")))
            .unwrap()
            .len()
    };
    assert!(
        size(1) <= size(2) && size(2) < size(3),
        "frames grow: {} {} {}",
        size(1),
        size(2),
        size(3)
    );
    let limit = size(2).to_string();
    std::fs::remove_dir_all(&whole).unwrap();

    let dir = scratch("fsize");
    // SIGXFSZ ignored (kept across exec): write(2) returns EFBIG instead.
    let script = "trap '' XFSZ; exec prlimit --fsize=\"$0\" \"$@\"";
    let out = Command::new("sh")
        .args(["-c", script, &limit, EXE])
        .args(simulate_args(&dir, "1-4"))
        .output()
        .unwrap();
    let err = stderr(&out);
    if err.contains("prlimit: not found") {
        eprintln!("skipped: no prlimit");
        return;
    }
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "error: cannot write {}: File too large (os error 27)",
            dir.join("firehair.0003.vdb").display()
        )
    );
    check_aftermath(&dir, 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Unmounts on drop.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_tmpfs_stops_the_run_naming_the_file_that_did_not_fit() {
    let dir = scratch("tmpfs");
    let uid = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| o.stdout)
        .unwrap_or_default();
    if String::from_utf8_lossy(&uid).trim() != "0" {
        eprintln!("skipped: mounting a tmpfs needs root");
        return;
    }
    // 700 kB: the scene file, two frames' caches and hair, not a third cache.
    let m = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=700k",
            "tmpfs",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    if !m.status.success() {
        eprintln!("skipped: cannot mount a tmpfs: {}", stderr(&m).trim());
        return;
    }
    let mount = Mount(dir.clone());
    let run = dir.join("run");
    let out = Command::new(EXE)
        .args(simulate_args(&run, "1-6"))
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    // The frame that did not fit: the first one without its cache.
    let failed = (1..=6)
        .find(|f| !run.join(format!("firehair.{f:04}.vdb")).exists())
        .unwrap();
    assert!(failed >= 2, "{err}");
    // A frame's cache and hair files are written at once, so whichever of
    // them meets the full disk first is the one named (a hair file prefixed
    // by its side); the frame's other files are removed either way.
    let named = |file: &str, prefix: &str| {
        format!(
            "error: {prefix}cannot write {}: No space left on device (os error 28)",
            run.join(file).display()
        )
    };
    let choices = [
        named(&format!("firehair.{failed:04}.vdb"), ""),
        named(&format!("firehair_hair.{failed:04}.obj"), "hair: "),
        named(&format!("firehair_hair.{failed:04}.json"), "hair: "),
    ];
    assert!(choices.iter().any(|c| c == err.trim_end()), "{err}");
    check_aftermath(&run, failed);
    drop(mount);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_into_a_closed_pipe_ends_quietly() {
    let dir = scratch("pipe");
    let o = Command::new(EXE)
        .args(simulate_args(&dir, "1-1"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let vdb = dir.join("firehair.0001.vdb");
    // Many copies: far more text than a pipe holds. The reader is gone
    // before the first line is written (as `| head -1` is after one line).
    let files = vec![vdb.to_str().unwrap(); 200];
    for json in [false, true] {
        let mut cmd = Command::new(EXE);
        cmd.arg("inspect");
        if json {
            cmd.arg("--json");
        }
        let mut child = cmd
            .args(&files)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "json {json}: {:?} {}",
            out.status,
            stderr(&out)
        );
        assert_eq!(stderr(&out), "", "json {json}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_refuses_a_cut_cache_as_a_user_error() {
    let dir = scratch("cut");
    let o = Command::new(EXE)
        .args(simulate_args(&dir, "1-1"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read(dir.join("firehair.0001.vdb")).unwrap();
    let cut = dir.join("cut.vdb");
    for keep in [
        whole.len() - 1,
        whole.len() - 10,
        whole.len() - 40,
        whole.len() / 2,
    ] {
        std::fs::write(&cut, &whole[..keep]).unwrap();
        let out = Command::new(EXE)
            .args(["inspect", cut.to_str().unwrap()])
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{keep}: {err}");
        assert_eq!(out.stdout, b"", "no report of a cut file");
        assert_eq!(err.lines().count(), 1, "{err}");
        let want = format!(
            "error: cannot read {}: truncated or corrupt: grid ",
            cut.display()
        );
        assert!(err.starts_with(&want), "{err}");
        assert!(
            err.trim_end()
                .ends_with(&format!("but the file has {keep} bytes")),
            "{err}"
        );
        // pyopenvdb agrees.
        if let Some(ok) = pyopenvdb_reads(&cut) {
            assert!(!ok, "pyopenvdb read {keep} bytes of {}", whole.len());
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 41×5×5-voxel bar of density 1 along index x, voxel size 1 cm, written
/// by pyopenvdb, turned `degrees` about z. None without pyopenvdb.
fn bar(path: &Path, degrees: f64) -> Option<()> {
    let code = r#"
import math, sys
import pyopenvdb as vdb
g = vdb.FloatGrid()
g.name = "density"
g.gridClass = vdb.GridClass.FOG_VOLUME
acc = g.getAccessor()
for i in range(-20, 21):
    for j in range(-2, 3):
        for k in range(-2, 3):
            acc.setValueOn((i, j, k), 1.0)
s, a = 0.01, math.radians(float(sys.argv[2]))
c, n = s * math.cos(a), s * math.sin(a)
# Row vectors: world = index * M, the translation in the last row.
g.transform = vdb.createLinearTransform([[c, n, 0, 0], [-n, c, 0, 0], [0, 0, s, 0], [0, 1.8, 0, 1]])
vdb.write(sys.argv[1], grids=[g])
"#;
    let o = Command::new("/usr/bin/python3")
        .args(["-c", code, path.to_str().unwrap(), &degrees.to_string()])
        .output()
        .ok()?;
    if stderr(&o).contains("No module named") {
        eprintln!("skipped: pyopenvdb not installed");
        return None;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    Some(())
}

#[test]
fn a_rotated_grid_is_shown_by_inspect_and_refused_by_render() {
    let dir = scratch("rotated");
    let (rot, flat) = (dir.join("rot.vdb"), dir.join("flat.vdb"));
    if bar(&rot, 45.0).is_none() || bar(&flat, 0.0).is_none() {
        return;
    }
    let inspect = |p: &Path| {
        let o = Command::new(EXE)
            .args(["inspect", "--json", p.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v[0]["grids"][0].clone()
    };
    let g = inspect(&rot);
    assert_eq!(g["axis_aligned"], false);
    // Column x of the map is index x's direction: (cos 45°, sin 45°, 0) cm.
    let m = |i: usize, j: usize| g["index_to_world"][i][j].as_f64().unwrap();
    let h = 0.01 * std::f64::consts::FRAC_1_SQRT_2;
    for (i, j, want) in [
        (0, 0, h),
        (1, 0, h),
        (0, 1, -h),
        (1, 1, h),
        (2, 2, 0.01),
        (1, 3, 1.8),
    ] {
        assert!((m(i, j) - want).abs() < 1e-9, "M[{i}][{j}] = {}", m(i, j));
    }
    // The bar's corners (±20.5, ±2.5) voxels turned 45°: x spans ±(20.5 + 2.5) h.
    let x_hi = g["world_bbox"][1][0].as_f64().unwrap();
    assert!((x_hi - 23.0 * h).abs() < 1e-9, "{x_hi}");
    assert_eq!(inspect(&flat)["axis_aligned"], true);
    let text = Command::new(EXE)
        .args(["inspect", rot.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    assert!(
        text.contains("transform: index to world [[0.007071, -0.007071, 0, 0], [0.007071, 0.007071, 0, 1.8], [0, 0, 0.01, 0]]"),
        "{text}"
    );

    let render = |p: &Path| {
        Command::new(EXE)
            .args(["render", p.to_str().unwrap(), "--quiet", "--out"])
            .arg(dir.join("images"))
            .args(["--set", "render.width=64", "--set", "render.height=36"])
            .output()
            .unwrap()
    };
    let out = render(&rot);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with(&format!(
            "error: {}: grid `density`: has a rotated",
            rot.display()
        )),
        "{err}"
    );
    assert!(!dir.join("images/rot.png").exists());
    let out = render(&flat);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.join("images/flat.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}
