//! `firehair inspect` and `firehair render` on a cache written by the library.

use std::path::PathBuf;
use std::process::Command;

use firehair::grid::{Field, Topology, Transform};
use firehair::io::vdb::{self, FileOptions, GridToWrite};
use glam::{IVec3, Vec3};

#[allow(dead_code)]
mod common;
use common::{firehair, firehair_ok};

fn cache(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fh-cli-cache-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut topo = Topology::new(Transform::new(0.02, Vec3::new(0.0, 1.5, 0.0)));
    // A 4×4×4-tile block: 32 768 active voxels in full tiles.
    topo.insert_tiles((0..64).map(|i| IVec3::new(i % 4, (i / 4) % 4, i / 16)));
    let mut density = Field::new(&topo, 0.0f32);
    let mut temperature = Field::new(&topo, 0.0f32);
    let centre = Vec3::splat(16.0);
    for (slot, &c) in topo.coords().to_vec().iter().enumerate() {
        for n in 0..512 {
            let ijk = firehair::grid::tile_origin(c) + firehair::grid::offset_to_local(n);
            let r = (ijk.as_vec3() - centre).length() / 12.0;
            let v = (1.0 - r * r).max(0.0);
            density.tiles_mut()[slot][n] = v;
            temperature.tiles_mut()[slot][n] = 2.0 * v;
        }
    }
    for frame in [1u32, 2] {
        let grids = [
            GridToWrite::scalar("density", &topo, &density),
            GridToWrite::scalar("temperature", &topo, &temperature),
        ];
        let path = dir.join(format!("shot.{frame:04}.vdb"));
        vdb::write(&path, &grids, &FileOptions::new(frame, 24.0, "feed")).unwrap();
    }
    dir
}

#[test]
fn inspect_prints_grids_and_bytes_per_active_voxel() {
    let dir = cache("inspect");
    let file = dir.join("shot.0001.vdb");
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(["inspect", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    println!("{text}");
    assert!(text.contains("grid \"density\": FogVolume Float"), "{text}");
    assert!(text.contains("32768 active voxels in 64 leaves"), "{text}");
    assert!(text.contains("file units = \"m\""), "{text}");
    // One float field over full tiles: within 10% of 4 bytes per voxel.
    let bpv: f64 = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("in memory: "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("inspect prints bytes per active voxel");
    assert!((4.0..=4.4).contains(&bpv), "{bpv} bytes per active voxel");

    let json = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(["inspect", "--json", file.to_str().unwrap()])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v[0]["grids"].as_array().unwrap().len(), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_of_a_bad_file_is_one_error_line() {
    let dir = cache("bad");
    let bad = dir.join("not.vdb");
    std::fs::write(&bad, b"hello").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args(["inspect", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("not.vdb"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_writes_exr_png_and_a_contact_sheet() {
    let dir = cache("render");
    let out_dir = dir.join("images");
    let out = Command::new(env!("CARGO_BIN_EXE_firehair"))
        .args([
            "render",
            dir.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--set",
            "render.width=64",
            "--set",
            "render.height=36",
            "--set",
            "render.camera_position=[0.3, 1.8, 1.5]",
            "--set",
            "render.camera_look_at=[0.3, 1.8, 0.3]",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "shot.0001.exr",
        "shot.0001.png",
        "shot.0002.png",
        "contact_sheet.png",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The values of one channel of an EXR file.
fn channel(path: &std::path::Path, name: &str) -> Option<Vec<f32>> {
    let img = exr::prelude::read_all_flat_layers_from_file(path).unwrap();
    let ch = img.layer_data[0]
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)?;
    Some(
        (0..ch.sample_data.len())
            .map(|i| ch.sample_data.value_by_flat_index(i).to_f32())
            .collect(),
    )
}

const SMALL: [&str; 4] = ["--set", "render.width=64", "--set", "render.height=36"];

#[test]
fn render_reads_the_scene_beside_the_cache() {
    let dir = cache("scene");
    let out_dir = dir.join("images");
    let (o, d) = (out_dir.to_str().unwrap(), dir.to_str().unwrap());
    let run = |extra: &[&str]| {
        let mut args = vec!["render", d, "--out", o, "--quiet"];
        args.extend(SMALL);
        args.extend(extra);
        firehair_ok(&args);
        channel(&out_dir.join("shot.0001.exr"), "character.A")
    };
    // No shot.scene.toml: the built-in scene, whose camera frames the head.
    let alpha = run(&[]).expect("the built-in scene draws the character");
    assert!(alpha.contains(&1.0));
    // shot.scene.toml (the name simulate writes for shot.<frame>.vdb) turns it off.
    std::fs::write(dir.join("shot.scene.toml"), "[render]\ncharacter = false\n").unwrap();
    assert_eq!(run(&[]), None);
    // --scene wins over the file beside the cache.
    let scene = dir.join("other.toml");
    std::fs::write(&scene, "[render]\ncharacter = true\n").unwrap();
    assert!(run(&["--scene", scene.to_str().unwrap()]).is_some());
    // A bad scene beside the cache is a user error naming it.
    std::fs::write(dir.join("shot.scene.toml"), "[render]\ncharacter = 3\n").unwrap();
    let mut args = vec!["render", d, "--out", o, "--quiet"];
    args.extend(SMALL);
    let out = firehair(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shot.scene.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_lays_caches_side_by_side_on_a_labelled_sheet() {
    let (a, b) = (cache("sheet_a"), cache("sheet_b"));
    let out_dir = a.join("images");
    let sheet = a.join("sheet.png");
    let mut args = vec![
        "render",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--frames",
        "1,2",
        "--out",
        out_dir.to_str().unwrap(),
        "--sheet",
        sheet.to_str().unwrap(),
        "--quiet",
    ];
    args.extend(SMALL);
    firehair_ok(&args);
    // Each input's images in its own folder.
    for d in [&a, &b] {
        let sub = out_dir.join(d.file_name().unwrap());
        assert!(sub.join("shot.0002.exr").is_file(), "{}", sub.display());
    }
    // Two columns, two rows of 64×36 cells with 4 px gaps: the PNG header's size.
    let png = std::fs::read(&sheet).unwrap();
    let be = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (2 * 68 + 4, 2 * 40 + 4));
    // Two inputs with the same folder name would overwrite each other's images.
    let twin = a.join("twin").join(b.file_name().unwrap());
    std::fs::create_dir_all(&twin).unwrap();
    std::fs::copy(b.join("shot.0001.vdb"), twin.join("shot.0001.vdb")).unwrap();
    let out = firehair(&[
        "render",
        b.to_str().unwrap(),
        twin.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn simulate_render_and_render_pose_the_character_alike() {
    let dir = std::env::temp_dir().join(format!("fh-cli-sim-render-{}", std::process::id()));
    let sets = [
        "pyro.voxel_size=0.03",
        "groom.strands=4",
        "control.samples=100",
        "render.width=64",
        "render.height=36",
        "character.walk_speed=0.8",
    ];
    let mut args = vec![
        "simulate",
        "--out",
        dir.to_str().unwrap(),
        "--frames",
        "1-3",
    ];
    args.extend(["--render", "--quiet"]);
    for s in &sets {
        args.extend(["--set", s]);
    }
    firehair_ok(&args);
    let again = dir.join("again");
    let mut args = vec![
        "render",
        dir.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ];
    args.push("--quiet");
    for s in &sets {
        args.extend(["--set", s]);
    }
    firehair_ok(&args);
    // Walking at 0.8 m/s the head moves 3 cm a frame: the same layer means the same time.
    let layer = |p: std::path::PathBuf| channel(&p, "character.A").unwrap();
    let first = layer(dir.join("render/firehair.0001.exr"));
    for f in 1..=3 {
        let name = format!("firehair.{f:04}.exr");
        let a = layer(dir.join("render").join(&name));
        assert_eq!(a, layer(again.join(&name)), "frame {f}");
        assert!(a.contains(&1.0));
        if f > 1 {
            assert_ne!(a, first, "the character moves between frames");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A camera the scene cannot build is the user's error in `render` as in
/// `simulate` (exit 2), whether its up is zero or its image too large.
#[test]
fn render_camera_errors_exit_2_like_simulate() {
    let dir = cache("camera");
    let out = dir.join("render");
    let (d, o) = (dir.to_str().unwrap(), out.to_str().unwrap());
    for set in [
        vec!["render.camera_up=[0,0,0]"],
        vec!["render.width=8192", "render.height=8192"],
    ] {
        let mut args = vec!["-q", "render", d, "--frames", "1", "--out", o];
        for s in &set {
            args.extend(["--set", s]);
        }
        let r = firehair(&args);
        let e = String::from_utf8_lossy(&r.stderr).into_owned();
        assert_eq!(r.status.code(), Some(2), "{set:?}: {e}");
        assert!(e.starts_with("error: render camera: "), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A NaN voxel (a damaged file: the writer refuses NaN) is counted on its
/// own line, not hidden by a value range of the finite voxels.
#[test]
fn inspect_counts_a_nan_voxel_apart_from_the_value_range() {
    let dir = std::env::temp_dir().join(format!("fh-cli-nan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut topo = Topology::new(Transform::new(0.02, Vec3::ZERO));
    topo.insert_tiles([IVec3::ZERO]);
    let mut density = Field::new(&topo, 0.0f32);
    density.tiles_mut()[0].fill(0.25);
    density.tiles_mut()[0][100] = 0.5;
    let path = dir.join("nan.0001.vdb");
    let mut options = FileOptions::new(1, 24.0, "feed");
    options.compression = firehair::io::output::Compression::None;
    let mut grid = GridToWrite::scalar("density", &topo, &density);
    grid.half = false;
    vdb::write(&path, &[grid], &options).unwrap();
    // The one 0.5 of the uncompressed leaf values becomes a NaN.
    let mut bytes = std::fs::read(&path).unwrap();
    let half = 0.5f32.to_le_bytes();
    let at = bytes.windows(4).rposition(|w| w == half).unwrap();
    bytes[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();

    let r = firehair(&["inspect", path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&r.stdout).into_owned();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(text.contains("values 0.25 to 0.25;"), "{text}");
    assert!(
        text.contains("non-finite: 1 NaN and 0 infinite active voxel(s)"),
        "{text}"
    );
    let r = firehair(&["inspect", "--json", path.to_str().unwrap()]);
    let json: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(json[0]["grids"][0]["nan_voxels"], 1);
    assert_eq!(json[0]["grids"][0]["infinite_voxels"], 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
