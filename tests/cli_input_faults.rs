//! Bad input the hostile test of issue #15 found: each is now one clear
//! line and exit 2 (a user error), before anything is simulated or written.
//! Each test names what the user saw before.

use std::path::PathBuf;

#[allow(dead_code)]
mod common;
use common::firehair;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fh-faults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `simulate --frames 1 --set …` into a fresh folder; checks exit 2,
/// one `error:` line containing `expect`, and that nothing was written.
fn user_error(name: &str, extra: &[&str], expect: &str) {
    let dir = scratch(name);
    let out = dir.join("out");
    let mut args = vec!["-q", "simulate", "--out", out.to_str().unwrap()];
    if !extra.contains(&"--frames") {
        args.extend(["--frames", "1"]);
    }
    args.extend_from_slice(extra);
    let o = firehair(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {args:?}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(expect),
        "{name}: {err}"
    );
    assert!(!out.exists(), "{name}: the output folder was created");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_input_files_are_user_errors() {
    // Exit 1 ("hair: …") before.
    user_error(
        "curve",
        &[
            "--set",
            "hair.source=obj",
            "--set",
            "hair.curve_file=/nonexistent/c.obj",
        ],
        "hair.curve_file: cannot read /nonexistent/c.obj",
    );
    user_error(
        "bvh",
        &[
            "--set",
            "character.motion=bvh",
            "--set",
            "character.bvh_file=/nonexistent/m.bvh",
        ],
        "character.bvh_file: cannot read /nonexistent/m.bvh",
    );
    user_error(
        "nobvh",
        &["--set", "character.motion=bvh"],
        "needs character.bvh_file",
    );
    user_error(
        "keys",
        &["--set", "character.motion=keyframes"],
        "needs character.keyframes",
    );
}

#[test]
fn unknown_joint_and_mesh_group_are_user_errors() {
    let dir = scratch("files");
    let bvh = dir.join("m.bvh");
    std::fs::write(
        &bvh,
        "HIERARCHY ROOT Hips { OFFSET 0 100 0 CHANNELS 3 Xposition Yposition Zposition } \
         MOTION Frames: 1 Frame Time: 0.04 0 0 0",
    )
    .unwrap();
    let file = format!("character.bvh_file={}", bvh.display());
    user_error(
        "joint",
        &[
            "--set",
            "character.motion=bvh",
            "--set",
            &file,
            "--set",
            "character.bvh_joint=Head",
        ],
        "character.bvh_joint",
    );
    let mesh = dir.join("head.obj");
    std::fs::write(
        &mesh,
        "v 0 1.7 0\nv 0.1 1.6 0\nv 0 1.6 0.1\nf 1 2 3\ng scalp\nl 1 2\n",
    )
    .unwrap();
    let m = format!("groom.mesh={}", mesh.display());
    user_error(
        "group",
        &[
            "--set",
            "groom.scalp=mesh",
            "--set",
            &m,
            "--set",
            "groom.mesh_group=roots",
        ],
        "groom.mesh_group: the mesh has no group `roots`",
    );
    // `/dev/zero` as a curve read until memory ran out before (then was cut
    // at 64 MiB); a device is no input file (tests/input_files.rs).
    user_error(
        "zero",
        &[
            "--set",
            "hair.source=obj",
            "--set",
            "hair.curve_file=/dev/zero",
        ],
        "is a character device, not a regular file",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn motion_faults_are_user_errors() {
    let dir = scratch("motion");
    // Each of these panicked, hung or aborted before.
    let cases = [
        ("nochannels", "HIERARCHY ROOT Head { OFFSET 0 0 0 } MOTION Frames: 1 Frame Time: 0.1", "no joint has CHANNELS"),
        ("huge", "HIERARCHY ROOT Head { OFFSET 0 0 0 CHANNELS 1e30 Xrotation } MOTION Frames: 1 Frame Time: 0.1 0", "CHANNELS count"),
        ("nantime", "HIERARCHY ROOT Head { OFFSET 0 0 0 CHANNELS 1 Xrotation } MOTION Frames: 1 Frame Time: nan 0", "Frame Time: `nan` is not a finite number"),
        // A row with a value too many was accepted before (issue #25), and
        // no BVH error named its line.
        ("longrow", "HIERARCHY ROOT Head { OFFSET 0 0 0 CHANNELS 1 Xrotation }\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 1\n2\n", "longrow.bvh:5:3: frame 1 has more than 1 values"),
    ];
    for (name, text, expect) in cases {
        let p = dir.join(format!("{name}.bvh"));
        std::fs::write(&p, text).unwrap();
        let file = format!("character.bvh_file={}", p.display());
        user_error(
            name,
            &["--set", "character.motion=bvh", "--set", &file],
            expect,
        );
    }
    let mut deep = String::from("HIERARCHY ROOT Head { OFFSET 0 0 0 CHANNELS 1 Xrotation ");
    deep += &"JOINT J { OFFSET 0 1 0 ".repeat(10_000);
    deep += &"} ".repeat(10_001);
    deep += "MOTION Frames: 1 Frame Time: 0.1 0";
    let p = dir.join("deep.bvh");
    std::fs::write(&p, deep).unwrap();
    let file = format!("character.bvh_file={}", p.display());
    user_error(
        "deep",
        &["--set", "character.motion=bvh", "--set", &file],
        "nested more than 256 deep",
    );
    // NaN keyframe times panicked at hair/character.rs:220 before.
    user_error(
        "nankeys",
        &[
            "--set",
            "character.motion=keyframes",
            "--set",
            "character.keyframes=[[0,0,0,0,0,0,0],[nan,0,0,0,0,0,0]]",
        ],
        "expected a finite number, found nan",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn impossible_boxes_and_substeps_are_refused() {
    // Ran to an empty shot with exit 0 before.
    user_error(
        "inverted",
        &[
            "--set",
            "pyro.bbox_min=[1, 1, 1]",
            "--set",
            "pyro.bbox_max=[-1, -1, -1]",
        ],
        "must lie below pyro.bbox_max",
    );
    user_error("nanbox", &["--set", "pyro.bbox_min=[nan, 0, 0]"], "finite");
    user_error(
        "away",
        &[
            "--set",
            "pyro.bbox_min=[5, 5, 5]",
            "--set",
            "pyro.bbox_max=[9, 9, 9]",
        ],
        "misses the character",
    );
    user_error(
        "substeps",
        &[
            "--set",
            "pyro.min_substeps=8",
            "--set",
            "pyro.max_substeps=2",
        ],
        "pyro.min_substeps: 8 is above pyro.max_substeps (2)",
    );
}

#[test]
fn render_and_camera_values_are_range_checked() {
    // NaN pixels reached the EXR before; a NaN camera read "look-at must differ".
    user_error(
        "absorption",
        &["--set", "render.absorption=[inf, inf, inf]"],
        "render.absorption",
    );
    user_error(
        "scattering",
        &["--set", "render.scattering=[-1, 0, 0]"],
        "-1 is out of range",
    );
    user_error(
        "camera",
        &["--set", "render.camera_up=[nan, 1, 0]"],
        "finite",
    );
    user_error(
        "pixels",
        &["--set", "render.width=8192", "--set", "render.height=8192"],
        "pixels, over the limit",
    );
}

#[test]
fn output_names_stay_inside_the_output_folder() {
    // `../x` wrote outside --out, "" made hidden files, newlines went into names.
    for (name, set) in [
        ("up", "output.name=../x"),
        ("abs", "output.name=/tmp/x"),
        ("empty", "output.name=\"\""),
        ("nl", "output.name=\"a\\nb\""),
        // Accepted before (issue #25): blank, and a zero-width space.
        ("blank", "output.name=\" \""),
        ("zwsp", "output.name=\"\\u200B\""),
    ] {
        user_error(name, &["--set", set], "output.name");
    }
    // Duplicates were caught only when frame 1 was written.
    user_error(
        "grids",
        &["--set", "output.grids=[\"vel\", \"vel\"]"],
        "`vel` is listed twice",
    );
}

#[test]
fn frames_and_threads_are_bounded() {
    user_error(
        "frames",
        &["--frames", "0-4294967295"],
        "out of range (allowed: 0 to 99999)",
    );
    user_error(
        "threads",
        &["--threads", "100000"],
        "--threads 100000 is out of range (allowed: 1 to 1024)",
    );
    let dir = scratch("big");
    let p = dir.join("big.toml");
    std::fs::write(&p, format!("# {}\n", "x".repeat(5 << 20))).unwrap();
    let o = firehair(&[
        "simulate",
        p.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("larger than 4 MiB"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
