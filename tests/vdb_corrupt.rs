//! Corrupt `.vdb` files that crashed `firehair inspect` and `render` inside
//! OpenVDB (found by the long fuzz run): each case is the fuzz's kind of
//! byte mutation, made at the same structure of a freshly written cache (a
//! flipped child-mask or value-mask bit, a metadata length, a value block's
//! size, a root child count). Each runs the binary under the fuzz
//! harness's 2 GiB address-space cap and must exit 2 with one line naming
//! the file, the grid and the numbers, and write nothing.
//!
//! ```text
//! cargo test --release --test vdb_corrupt
//! ```

use std::path::{Path, PathBuf};

use firehair::grid::{Field, Topology, Transform};
use firehair::io::vdb::{self, FileOptions, GridToWrite};
use glam::{IVec3, Vec3};

mod fuzz_common;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-vdbcorrupt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A blosc cache of 27 tiles: density, temperature and vel (as `simulate` writes).
fn cache(dir: &Path) -> PathBuf {
    let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
    topo.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9)));
    let mut d = Field::new(&topo, 0.0f32);
    for (slot, tile) in d.tiles_mut().iter_mut().enumerate() {
        for (n, v) in tile.iter_mut().enumerate() {
            *v = ((slot * 512 + n) as f32 * 0.013).sin().abs() + 0.01;
        }
    }
    let t = Field::new(&topo, 300.0f32);
    let v = Field::new(&topo, Vec3::new(0.0, 1.0, 0.5));
    let path = dir.join("fire.0007.vdb");
    let grids = [
        GridToWrite::scalar("density", &topo, &d),
        GridToWrite::scalar("temperature", &topo, &t),
        GridToWrite::vector("vel", &topo, &v),
    ];
    vdb::write(&path, &grids, &FileOptions::new(7, 24.0, "h")).unwrap();
    path
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn i64_at(b: &[u8], at: usize) -> i64 {
    i64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// Byte offsets inside the "density" grid of a cache, found by walking its
/// layout (OpenVDB 10: descriptor, flags, metadata, transform, topology).
struct Density {
    /// The length of the grid's first metadata value.
    first_meta_len: usize,
    /// The root's child count.
    root_children: usize,
    /// The first 32³ node's child mask (4096 bytes) and value mask (4096 bytes).
    child_mask: usize,
    value_mask: usize,
    /// The first leaf buffer (its 64-byte mask, then its values).
    first_leaf: usize,
}

fn density(b: &[u8]) -> Density {
    let name = b"\x07\x00\x00\x00density";
    let mut at = b.windows(name.len()).position(|w| w == name).unwrap() + name.len();
    for _ in 0..2 {
        at += 4 + u32_at(b, at) as usize; // type, instance parent
    }
    let grid_pos = i64_at(b, at) as usize;
    let block_pos = i64_at(b, at + 8) as usize;
    at = grid_pos + 4; // compression flags
    let count = u32_at(b, at);
    at += 4;
    let mut first_meta_len = 0;
    for i in 0..count {
        at += 4 + u32_at(b, at) as usize; // name
        at += 4 + u32_at(b, at) as usize; // type
        if i == 0 {
            first_meta_len = at;
        }
        at += 4 + u32_at(b, at) as usize;
    }
    let map_len = u32_at(b, at) as usize;
    assert_eq!(&b[at + 4..at + 4 + map_len], b"UniformScaleTranslateMap");
    at += 4 + map_len + 6 * 24;
    at += 4 + 4; // buffer count, background
    assert_eq!(u32_at(b, at), 0, "no root tiles");
    let root_children = at + 4;
    assert_eq!(u32_at(b, root_children), 1, "one root child");
    let child_mask = root_children + 4 + 12;
    Density {
        first_meta_len,
        root_children,
        child_mask,
        value_mask: child_mask + 4096,
        first_leaf: block_pos,
    }
}

/// Runs `firehair ARGS` under the fuzz cap: (exit code, stderr).
fn run(args: &[&str]) -> (Option<i32>, String) {
    let bin = Path::new(env!("CARGO_BIN_EXE_firehair"));
    let out = fuzz_common::capped(bin, args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `inspect` and `render` of `bytes` exit 2 with one line containing
/// `want` and write nothing; else what went wrong.
fn refused(dir: &Path, case: &str, bytes: &[u8], want: &str) -> Result<(), String> {
    let file = dir.join(format!("{case}.0007.vdb"));
    std::fs::write(&file, bytes).unwrap();
    let f = file.to_str().unwrap();
    let out = dir.join(format!("{case}-render"));
    let o = out.to_str().unwrap();
    let render = fuzz_common::render_args(f, o);
    for args in [&["inspect", f][..], &render[..]] {
        let (code, err) = run(args);
        let head = format!("error: cannot read {f}: ");
        let one_line = err.lines().count() == 1;
        if code != Some(2) || !one_line || !err.starts_with(&head) || !err.contains(want) {
            return Err(format!(
                "{case}: `{}`: exit {code:?}, want 2 and {want:?}: {}",
                args[0],
                err.trim_end()
            ));
        }
    }
    // `render` makes its output folder first; no image may be in it.
    let written = std::fs::read_dir(&out).map_or(0, |d| d.count());
    if written > 0 {
        return Err(format!("{case}: render wrote into {}", out.display()));
    }
    Ok(())
}

#[test]
fn the_fuzz_crashes_are_refused_before_openvdb_reads() {
    let dir = scratch("fuzz");
    let whole = std::fs::read(cache(&dir)).unwrap();
    assert_eq!(
        vdb::read(&dir.join("fire.0007.vdb")).unwrap().grids.len(),
        3
    );
    let at = density(&whole);
    let mut failed = Vec::new();
    let mut check = |case: &str, bytes: &[u8], want: &str| {
        if let Err(e) = refused(&dir, case, bytes, want) {
            failed.push(e);
        }
    };
    // OpenVDB stores each leaf's values after one mask-compression code: 0
    // (no inactive values) here, so the block size follows it.
    assert_eq!(whole[at.first_leaf + 64], 0);

    // A child-mask bit set where there is no child (fuzz cases 94, 151:
    // OpenVDB read the next bytes as a node and overran a value buffer,
    // "free(): invalid pointer" or a segfault).
    let mut b = whole.clone();
    b[at.child_mask + 4000] = 0x10;
    check("child-bit", &b, "truncated or corrupt: grid \"density\": ");

    // Eight value-mask bits (fuzz cases 0, 132: eight 128³ active tiles
    // read as values from the bytes after them).
    let mut b = whole.clone();
    b[at.value_mask + 4000] = 0xff;
    check("value-bits", &b, "truncated or corrupt: grid \"density\": ");

    // A metadata value of 905,969,664 bytes (fuzz case 123: OpenVDB
    // allocated it and failed after 2 s at the cap).
    let mut b = whole.clone();
    b[at.first_meta_len..at.first_meta_len + 4].copy_from_slice(&0x3600_0000u32.to_le_bytes());
    check(
        "meta-length",
        &b,
        "claims 905969664 bytes, past the end at byte",
    );

    // A raw (uncompressed) leaf block longer than the leaf (fuzz case 94's
    // overrun: blosc's reader copies it into a buffer sized by the mask).
    let mut b = whole.clone();
    let size = at.first_leaf + 65;
    b[size..size + 8].copy_from_slice(&(-4096i64).to_le_bytes());
    check(
        "raw-block",
        &b,
        "are a raw block of 4096 bytes, not the 1024 its masks give",
    );

    // 100,000 root children (fuzz cases 40, 61, 163: OpenVDB allocated
    // nodes until the 2 GiB cap; Rust then aborted allocating a leaf).
    let mut b = whole.clone();
    b[at.root_children..at.root_children + 4].copy_from_slice(&100_000u32.to_le_bytes());
    check(
        "root-children",
        &b,
        "its root claims 0 tiles and 100000 children, more than the",
    );

    assert!(failed.is_empty(), "{}", failed.join("\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}
