//! `firehair score` on a small simulated cache: the JSON is well formed and
//! in range, it equals the score the simulation logged from its live state
//! (same voxels after clipping), it reads the effective scene `simulate`
//! writes beside the cache, and missing files or grids are user errors.

use std::path::{Path, PathBuf};
use std::process::Output;

use firehair::grid::{Field, Topology, Transform};
use firehair::io::vdb::{self, FileOptions, GridToWrite};
use firehair::scene::Scene;
use glam::{IVec3, Vec3};
use serde_json::Value;

#[allow(dead_code)]
mod common;
use common::firehair;

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// A four-frame coarse shot (the start frame's initial state, then three
/// frames of fire) with a full-float cache and a tube radius
/// other than the default (so reading the wrong scene shows).
const SETS: [&str; 5] = [
    "pyro.voxel_size=0.03",
    "groom.strands=8",
    "control.samples=200",
    "output.half_float=false",
    "control.tube_thickness=0.04",
];

fn simulate(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    let mut args = vec![
        "-q",
        "simulate",
        "--out",
        dir.to_str().unwrap(),
        "--frames",
        "1-4",
    ];
    for s in SETS {
        args.extend(["--set", s]);
    }
    ok(&firehair(&args));
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

fn score_json(args: &[&str]) -> Value {
    let mut all = vec!["score", "--json"];
    all.extend_from_slice(args);
    serde_json::from_str(&ok(&firehair(&all))).unwrap()
}

#[test]
fn the_cache_scores_as_the_live_state_did() {
    let dir = std::env::temp_dir().join(format!("fh-score-{}", std::process::id()));
    simulate(&dir);
    let d = dir.to_str().unwrap();

    // The effective scene is beside the cache, every value filled in.
    let scene = Scene::load(&dir.join("firehair.scene.toml")).unwrap();
    let mut want = Scene::builtin();
    for o in SETS
        .iter()
        .chain(&["output.frame_start=1", "output.frame_end=4"])
    {
        want.apply_override(o).unwrap();
    }
    assert_eq!(scene, want);
    assert_eq!(scene.control.tube_thickness, 0.04);
    let text = std::fs::read_to_string(dir.join("firehair.scene.toml")).unwrap();
    assert!(text.contains("burn_rate = "), "every key is written");

    let report = score_json(&[d]);
    let all = report["frames"].as_array().unwrap();
    assert_eq!(all.len(), 4);
    // The start frame is the initial state at t = 0: no fire yet, scores 0,
    // left out of the summary.
    assert_eq!((num(&all[0], "voxels"), num(&all[0], "follow")), (0.0, 0.0));
    let frames = &all[1..];
    for f in frames {
        for key in ["follow", "near", "cover"] {
            assert!((0.0..=1.0).contains(&num(f, key)), "{key} in {f}");
        }
        assert!((-1.0..=1.0).contains(&num(f, "along")), "{f}");
        assert!(num(f, "emission") > 0.0 && num(f, "voxels") > 0.0, "{f}");
        assert!(num(f, "follow") <= num(f, "near"), "{f}");
    }
    assert_eq!(num(&report["summary"], "frames"), 3.0);
    for key in ["follow", "near", "cover", "along"] {
        let (min, mean) = (
            num(&report["summary"]["min"], key),
            num(&report["summary"]["mean"], key),
        );
        let values: Vec<f64> = frames.iter().map(|f| num(f, key)).collect();
        let want = values.iter().sum::<f64>() / 3.0;
        assert!((mean - want).abs() < 1e-6 && min <= mean + 1e-12, "{key}");
    }

    // The log line of each frame carries the live state's score; the cache
    // (full floats, clipped at 1e-6) gives the same up to float noise.
    let log = std::fs::read_to_string(dir.join("firehair.log.jsonl")).unwrap();
    let lines: Vec<Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    for (line, f) in lines.iter().zip(all) {
        let live = &line["score"];
        assert_eq!(
            live["voxels"], f["voxels"],
            "frame {}: same voxels",
            line["frame"]
        );
        for key in ["follow", "near", "cover", "along"] {
            let (a, b) = (num(live, key), num(f, key));
            assert!(
                (a - b).abs() <= 1e-5,
                "frame {}: {key} live {a}, cache {b}",
                line["frame"]
            );
        }
        let (a, b) = (num(live, "emission"), num(f, "emission"));
        assert!((a - b).abs() <= 1e-9 * a, "emission live {a}, cache {b}");
        assert!(num(line, "score_seconds") >= 0.0);
    }

    // The scene beside the cache set R; --set and --scene change it.
    let wide = score_json(&[d, "--frames", "4", "--set", "control.tube_thickness=0.08"]);
    assert_eq!(wide["frames"].as_array().unwrap().len(), 1);
    let last = &frames[2];
    assert!(num(&wide["frames"][0], "follow") > num(last, "follow"));
    assert_eq!(wide["frames"][0]["emission"], last["emission"]);
    let builtin = dir.join("builtin.toml");
    std::fs::write(&builtin, "").unwrap();
    let narrow = score_json(&[
        dir.join("firehair.0004.vdb").to_str().unwrap(),
        "--scene",
        builtin.to_str().unwrap(),
    ]);
    assert!(num(&narrow["frames"][0], "follow") < num(last, "follow"));
    // A flame weight adds the flame field to E.
    let flame = score_json(&[d, "--frames", "4", "--set", "render.flame_weight=1"]);
    assert!(num(&flame["frames"][0], "emission") > num(last, "emission"));

    // Text: a header, a line per frame, min and mean.
    let text = ok(&firehair(&["score", d]));
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 7, "{text}");
    assert!(
        rows[1].trim_start().starts_with("1 ") && rows[6].trim_start().starts_with("mean"),
        "{text}"
    );

    // A frame without its strands is a user error naming the file.
    let lone = dir.join("lone");
    std::fs::create_dir_all(&lone).unwrap();
    std::fs::copy(
        dir.join("firehair.0002.vdb"),
        lone.join("firehair.0002.vdb"),
    )
    .unwrap();
    let out = firehair(&["score", lone.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("firehair_hair.0002.obj"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_grids_and_files_are_user_errors() {
    let dir = std::env::temp_dir().join(format!("fh-score-grids-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
    topo.insert_tiles([IVec3::ZERO]);
    let mut t = Field::new(&topo, 0.0f32);
    t.set(&topo, IVec3::new(1, 1, 1), 1.0);
    let path: PathBuf = dir.join("shot.0001.vdb");
    vdb::write(
        &path,
        &[GridToWrite::scalar("temperature", &topo, &t)],
        &FileOptions::new(1, 24.0, "feed"),
    )
    .unwrap();
    std::fs::write(dir.join("shot_hair.0001.obj"), "v 0 0 0\nv 0 1 0\nl 1 2\n").unwrap();
    let out = firehair(&["score", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shot.0001.vdb") && err.contains("`vel`"),
        "{err}"
    );
    let out = firehair(&["score", dir.join("nothing.vdb").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = firehair(&["score", dir.to_str().unwrap(), "--frames", "5-6"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no .vdb files of frames 5-6"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
