//! `firehair inspect` and `firehair render` on a cache written by the library.

use std::path::PathBuf;
use std::process::Command;

use firehair::grid::{Field, Topology, Transform};
use firehair::io::vdb::{self, FileOptions, GridToWrite};
use glam::{IVec3, Vec3};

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
