//! Crowds (`[crowd] instances`, thesis §9.1): an instance's time offset
//! shifts its motion by exactly that amount and its placement moves it
//! rigidly; spreading the crowd does not grow the grid beyond its fire, in
//! either mode; a killed crowd run resumes to the same bytes on another
//! thread count; bad rows are user errors naming the file, line and key.
//!
//! `cargo test --release --test crowd`

#[allow(dead_code)]
mod common;
#[allow(dead_code)]
mod pipeline_common;

use std::path::{Path, PathBuf};

use common::firehair;
use firehair::hair::crowd::{Crowd, CrowdParameters};
use firehair::hair::parameters::Motion;
use firehair::hair::{CharacterParameters, GroomParameters, HairParameters, HairSections};
use glam::{Quat, Vec3};
use pipeline_common::frame_files;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("firehair_crowd_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn an_instances_time_offset_shifts_its_motion_by_exactly_that_amount() {
    let character = CharacterParameters {
        motion: Motion::Dance,
        ..Default::default()
    };
    let groom = GroomParameters {
        strands: 5,
        ..Default::default()
    };
    let hair = HairParameters {
        divisions: 8,
        substeps: 40,
        ..Default::default()
    };
    let sections = HairSections {
        character: &character,
        groom: &groom,
        hair: &hair,
        name: "crowd",
        fps: 24.0,
        frame_start: 1,
        frame_end: 14,
        shot: &Default::default(),
        placement: Default::default(),
    };
    let k = 3; // frames ahead
    let crowd = CrowdParameters {
        instances: vec![
            vec![0.0, 0.0, 0.0, 0.0, 7.0],
            vec![0.0, 0.0, 0.0, k as f32 / 24.0, 7.0],
            vec![2.0, -1.0, 90.0, 0.0, 7.0],
        ],
        ..Default::default()
    };
    let mut c = Crowd::new(sections, &crowd).unwrap();
    let n = groom.strands as usize;
    let mut frames = Vec::new();
    for f in 1..=14 {
        let t = c.frame_time(f);
        let frame = c.advance_to(t).unwrap().clone();
        assert_eq!(frame.strands.len(), 3 * n);
        // Each instance's colliders: head, neck, torso.
        let col = c.colliders(t);
        assert_eq!(col.len(), 9);
        frames.push((t, frame, col));
    }
    // Instance 2 at frame F is instance 1 at frame F + k, bit for bit: the
    // same groom, the same substeps, its clock ahead.
    let mut compared = 0;
    for f in 0..frames.len() - k {
        let (ahead, now) = (
            &frames[f].1.strands[n..2 * n],
            &frames[f + k].1.strands[..n],
        );
        for (a, b) in ahead.iter().zip(now) {
            assert!(
                a.points == b.points && a.velocities == b.velocities,
                "frame {}: the offset instance is not the first one {k} frames on",
                f + 1
            );
        }
        // Its head collider too (up to the time's rounding in f32).
        let (ha, hb) = (frames[f].2[3].centre(), frames[f + k].2[0].centre());
        assert!(ha.distance(hb) < 1e-5, "frame {}: head {ha} vs {hb}", f + 1);
        compared += 1;
    }
    assert_eq!(compared, 11);
    // The dance moves: the offset is not trivially the same state.
    let (a, b) = (
        &frames[5].1.strands[n].points,
        &frames[5].1.strands[0].points,
    );
    assert!(a.last().unwrap().distance(*b.last().unwrap()) > 0.01);
    // Instance 3 is instance 1 turned 90° about +y and moved to (2, 0, -1).
    let turn = Quat::from_rotation_y(90f32.to_radians());
    let shift = Vec3::new(2.0, 0.0, -1.0);
    for (f, (_, frame, _)) in frames.iter().enumerate() {
        for (a, b) in frame.strands[2 * n..].iter().zip(&frame.strands[..n]) {
            for (p, q) in a.points.iter().zip(&b.points) {
                let want = turn * *q + shift;
                assert!(p.distance(want) < 2e-4, "frame {}: {p} vs {want}", f + 1);
            }
            for (v, w) in a.velocities.iter().zip(&b.velocities) {
                let want = turn * *w;
                assert!(v.distance(want) < 2e-3, "frame {}: {v} vs {want}", f + 1);
            }
        }
    }
}

/// The largest fire state (bytes of state and solver scratch) and active
/// voxel count over a run's frames, from its log.
fn peak_grid(out: &Path, name: &str) -> (f64, f64) {
    let text = std::fs::read_to_string(out.join(format!("{name}.log.jsonl"))).unwrap();
    let mut peak = (0.0f64, 0.0f64);
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let p = &v["pyro"];
        let bytes = p["state_bytes"].as_f64().unwrap() + p["scratch_bytes"].as_f64().unwrap();
        peak.0 = peak.0.max(bytes);
        peak.1 = peak.1.max(p["active_voxels"].as_f64().unwrap());
    }
    peak
}

#[test]
fn spreading_the_crowd_does_not_grow_the_grid_beyond_the_fire() {
    let scene = root().join("scenes/crowd.toml");
    let scene = scene.to_str().unwrap();
    for (mode, frames) in [("--procedural", "1-6"), ("--simulated", "1-5")] {
        let mut peaks = Vec::new();
        for spread in ["1", "2"] {
            let out = scratch(&format!("spread{spread}{mode}"));
            let mut args = vec!["-q", "simulate", scene, "--frames", frames, "-o"];
            args.push(out.to_str().unwrap());
            let set = format!("crowd.spread={spread}");
            args.extend(["--set", &set, "--set", "groom.strands=10"]);
            if mode == "--procedural" {
                args.push(mode);
            }
            let o = firehair(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            peaks.push(peak_grid(&out, "crowd"));
            let _ = std::fs::remove_dir_all(&out);
        }
        let (near, far) = (peaks[0], peaks[1]);
        // Fire there is: ten heads' worth.
        assert!(near.1 > 20_000.0, "{mode}: {near:?}");
        // Four times the area, the same fire: the grid within 10 %.
        assert!(
            (far.0 / near.0 - 1.0).abs() <= 0.1 && (far.1 / near.1 - 1.0).abs() <= 0.1,
            "{mode}: spread 1 {near:?}, spread 2 {far:?} (bytes, active voxels)"
        );
    }
}

#[test]
fn a_killed_crowd_run_resumes_to_the_same_files_on_any_thread_count() {
    use std::os::unix::process::ExitStatusExt;
    let crowd =
        "crowd.instances=[[0, 0, 0, 0, 1], [0.8, -0.4, -30, 0.3, 2], [-0.8, 0.3, 25, 0.6, 3]]";
    let run = |out: &Path, extra: &[&str], abort: Option<&str>| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_firehair"));
        cmd.args(["-q", "simulate", "--frames", "1-6", "-o"])
            .arg(out);
        cmd.args(["--set", "groom.strands=6", "--set", crowd]);
        cmd.args(["--set", "pyro.bbox_min=[-1.5, 1.25, -1]"]);
        cmd.args(["--set", "pyro.bbox_max=[1.5, 2.5, 1]"]);
        cmd.args(extra).env_remove("FIREHAIR_TEST_ABORT_AT");
        if let Some(a) = abort {
            cmd.env("FIREHAIR_TEST_ABORT_AT", a);
        }
        cmd.output().unwrap()
    };
    let whole = scratch("whole");
    let o = run(&whole, &["--threads", "1"], None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let killed = scratch("killed");
    let o = run(&killed, &["--threads", "2"], Some("pyro:4"));
    assert_eq!(o.status.signal(), Some(9), "{:?}", o.status);
    let o = run(&killed, &["--threads", "2", "--resume"], None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (frame_files(&whole), frame_files(&killed));
    assert_eq!(a.len(), 18);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs after the resume");
    }
    // Three heads of six strands in the hair file.
    let obj = String::from_utf8_lossy(&a["firehair_hair.0006.obj"]).into_owned();
    assert_eq!(
        obj.matches("\no strand").count() + obj.starts_with("o strand") as usize,
        18
    );
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&killed);
}

#[test]
fn bad_rows_and_a_crowd_of_the_studios_body_are_user_errors() {
    let dir = scratch("errors");
    std::fs::create_dir_all(&dir).unwrap();
    for (rows, says) in [
        (
            "[[0, 0, 0]]",
            "item 1: needs 5 numbers [x, z, heading, time_offset, seed], found 3",
        ),
        (
            "[[0, 0, 0, 0, 1], [1, 0, 0, 75, 2]]",
            "item 2: time_offset 75 s (allowed: 0 to 60 s)",
        ),
        (
            "[[0, 0, 0, 0, 1.5]]",
            "item 1: seed 1.5 (allowed: a whole number",
        ),
        (
            "[[0, 0, 0, 0, 1], [15, 0, 0, 0, 2]]",
            "item 2: its head is at [14.9",
        ),
    ] {
        let file = dir.join("shot.toml");
        std::fs::write(
            &file,
            format!("[output]\nframe_end = 2\n\n[crowd]\ninstances = {rows}\n"),
        )
        .unwrap();
        let o = firehair(&[
            "simulate",
            file.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{rows}: {err}");
        assert!(
            err.contains("crowd.instances") && err.contains(says),
            "{rows}: {err}"
        );
        assert!(err.contains("shot.toml"), "{rows}: {err}");
        if !says.contains("head") {
            assert!(err.contains("shot.toml:5:"), "{rows}: the line: {err}");
        }
    }
    let usd = root().join("scenes/usd_character.toml");
    let o = firehair(&[
        "simulate",
        usd.to_str().unwrap(),
        "--set",
        "crowd.instances=[[0, 0, 0, 0, 1], [1, 0, 0, 0, 2]]",
        "-o",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("crowd.instances") && err.contains("[shot] body"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
