//! Failures of the `.vdb` writer and reader: an interrupted write leaves no
//! file under the final name, non-finite values are refused naming the grid
//! and voxel, a missing folder or a broken file is named, and no OpenVDB
//! exception crosses into Rust.

use std::path::PathBuf;

use firehair::files::atomic::temp_path;
use firehair::grid::{Field, Topology, Transform};
use firehair::io::vdb::{self, FileOptions, GridToWrite, MetaValue, VdbError};
use glam::{IVec3, Vec3};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fh-vdberr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fields() -> (Topology, Field<f32>, Field<Vec3>) {
    let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
    topo.insert_tiles([IVec3::ZERO, IVec3::new(-1, 0, 2)]);
    let mut d = Field::new(&topo, 0.0f32);
    d.fill(0.5);
    let v = Field::new(&topo, Vec3::X);
    (topo, d, v)
}

fn opts() -> FileOptions {
    FileOptions::new(3, 24.0, "h")
}

#[test]
fn write_interrupted_before_the_rename_leaves_no_file() {
    let dir = scratch("crash");
    let path = dir.join("fire.0003.vdb");
    let (topo, d, v) = fields();
    let grids = [
        GridToWrite::scalar("density", &topo, &d),
        GridToWrite::vector("vel", &topo, &v),
    ];
    let mut temp_was_complete = false;
    let err = vdb::write_with(&path, &grids, &opts(), || {
        // The whole file exists under the temporary name at this point.
        temp_was_complete = vdb::read(&temp_path(&path))
            .map(|f| f.grids.len() == 2)
            .unwrap_or(false);
        Err("simulated crash".into())
    })
    .unwrap_err();
    assert!(temp_was_complete);
    let msg = err.to_string();
    assert!(
        msg.contains("fire.0003.vdb") && msg.contains("simulated crash"),
        "{msg}"
    );
    assert!(!path.exists() && !temp_path(&path).exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);

    // An existing frame survives a failed rewrite untouched.
    vdb::write(&path, &grids, &opts()).unwrap();
    let before = std::fs::read(&path).unwrap();
    let (t2, mut d2, _) = fields();
    d2.fill(9.0);
    let again = [GridToWrite::scalar("density", &t2, &d2)];
    assert!(vdb::write_with(&path, &again, &opts(), || Err("crash".into())).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_finite_values_are_refused_naming_grid_and_voxel() {
    let dir = scratch("nan");
    let path = dir.join("bad.vdb");
    let (topo, d, mut v) = fields();
    let ijk = IVec3::new(-3, 4, 21);
    assert!(v.set(&topo, ijk, Vec3::new(0.0, f32::NAN, 0.0)));
    let grids = [
        GridToWrite::scalar("density", &topo, &d),
        GridToWrite::vector("vel", &topo, &v),
    ];
    let err = vdb::write(&path, &grids, &opts()).unwrap_err();
    match &err {
        VdbError::BadValue { grid, voxel, .. } => assert_eq!((grid.as_str(), *voxel), ("vel", ijk)),
        e => panic!("{e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("`vel`")
            && msg.contains("[-3, 4, 21]")
            && msg.contains("bad.vdb")
            && msg.contains("not finite"),
        "{msg}"
    );
    assert!(!path.exists());

    let (topo, mut d, _) = fields();
    d.background = f32::INFINITY;
    let err = vdb::write(&path, &[GridToWrite::scalar("heat", &topo, &d)], &opts()).unwrap_err();
    assert!(
        err.to_string().contains("`heat`") && err.to_string().contains("background"),
        "{err}"
    );

    // Finite but beyond the half range: refused with half on, kept exactly with it off.
    let (topo, mut d, _) = fields();
    d.set(&topo, IVec3::new(1, 1, 1), 1.0e5);
    let err = vdb::write(
        &path,
        &[GridToWrite::scalar("temperature", &topo, &d)],
        &opts(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("half-float range"), "{err}");
    vdb::write(
        &path,
        &[GridToWrite::scalar("temperature", &topo, &d).half(false)],
        &opts(),
    )
    .unwrap();
    let (t, back) = vdb::read(&path)
        .unwrap()
        .grid("temperature")
        .unwrap()
        .to_scalar_field()
        .unwrap();
    assert_eq!(back.get(&t, IVec3::new(1, 1, 1)), 1.0e5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_folder_broken_file_and_bad_requests_are_named() {
    let (topo, d, _) = fields();
    let grids = [GridToWrite::scalar("density", &topo, &d)];
    let missing = std::env::temp_dir()
        .join("fh-no-such-folder-xyz")
        .join("f.0001.vdb");
    let err = vdb::write(&missing, &grids, &opts()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("fh-no-such-folder-xyz/f.0001.vdb") && msg.contains("does not exist"),
        "{msg}"
    );

    let dir = scratch("broken");
    let junk = dir.join("junk.vdb");
    std::fs::write(&junk, b"this is not an OpenVDB file at all, just text").unwrap();
    let err = vdb::read(&junk).unwrap_err(); // an OpenVDB exception, caught in the shim
    assert!(err.to_string().contains("junk.vdb"), "{err}");
    let err = vdb::read(&dir.join("absent.vdb")).unwrap_err();
    assert!(
        err.to_string().contains("absent.vdb") && err.to_string().contains("no such file"),
        "{err}"
    );

    let path = dir.join("x.vdb");
    let twice = [
        GridToWrite::scalar("a", &topo, &d),
        GridToWrite::scalar("a", &topo, &d),
    ];
    assert!(vdb::write(&path, &twice, &opts())
        .unwrap_err()
        .to_string()
        .contains("two grids"));
    let mut o = opts();
    o.metadata
        .push(("units".into(), MetaValue::Str("cm".into())));
    assert!(vdb::write(&path, &grids, &o)
        .unwrap_err()
        .to_string()
        .contains("`units`"));
    let mut grown = topo.clone();
    grown.insert_tiles([IVec3::splat(5)]);
    let stale = [GridToWrite::scalar("density", &grown, &d)];
    assert!(vdb::write(&path, &stale, &opts())
        .unwrap_err()
        .to_string()
        .contains("missing resize"));
    // As many tiles, but another topology's slots.
    let mut other = Topology::new(topo.transform);
    other.insert_tiles(topo.coords().iter().rev().copied());
    let elsewhere = [GridToWrite::scalar("density", &other, &d)];
    assert!(vdb::write(&path, &elsewhere, &opts())
        .unwrap_err()
        .to_string()
        .contains("field laid out for topology generation"));
    assert!(!path.exists());
    let err = vdb::read(&junk).unwrap_err();
    eprintln!("broken file: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A cache file of several grids (about 100 kB with Blosc).
fn real_cache(dir: &std::path::Path) -> PathBuf {
    let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
    topo.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9)));
    let mut d = Field::new(&topo, 0.0f32);
    let mut t = Field::new(&topo, 0.0f32);
    for (slot, tile) in d.tiles_mut().iter_mut().enumerate() {
        for (n, v) in tile.iter_mut().enumerate() {
            *v = ((slot * 512 + n) as f32 * 0.013).sin().abs();
        }
    }
    for (slot, tile) in t.tiles_mut().iter_mut().enumerate() {
        for (n, v) in tile.iter_mut().enumerate() {
            *v = ((slot * 512 + n) as f32 * 0.007).cos() * 900.0;
        }
    }
    let v = Field::new(&topo, Vec3::new(0.0, 1.0, 0.5));
    let path = dir.join("fire.0007.vdb");
    let grids = [
        GridToWrite::scalar("density", &topo, &d),
        GridToWrite::scalar("temperature", &topo, &t),
        GridToWrite::vector("vel", &topo, &v),
    ];
    vdb::write(&path, &grids, &opts()).unwrap();
    path
}

#[test]
fn a_cut_file_is_refused_as_truncated_wherever_it_is_cut() {
    let dir = scratch("cut");
    let path = real_cache(&dir);
    let whole = std::fs::read(&path).unwrap();
    assert_eq!(vdb::read(&path).unwrap().grids.len(), 3);
    let cut = dir.join("cut.0007.vdb");
    // The last 1, 10 and 40 bytes (inside the last grid's data), half the
    // file, and inside the header and metadata.
    for keep in [
        whole.len() - 1,
        whole.len() - 10,
        whole.len() - 40,
        whole.len() / 2,
        300,
        30,
    ] {
        std::fs::write(&cut, &whole[..keep]).unwrap();
        let err = vdb::read(&cut).unwrap_err().to_string();
        assert!(
            err.starts_with(&format!(
                "cannot read {}: truncated or corrupt: ",
                cut.display()
            )),
            "{keep} bytes: {err}"
        );
        if keep > whole.len() / 2 {
            // Names the grid that is cut and both lengths.
            let want = format!(
                "grid \"vel\" ends at byte {} but the file has {keep} bytes",
                whole.len()
            );
            assert!(err.ends_with(&want), "{err}");
        }
        assert!(vdb::inspect(&cut).is_err());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_garbage_grid_type_is_refused_with_a_short_message() {
    let dir = scratch("garbage");
    let path = real_cache(&dir);
    let whole = std::fs::read(&path).unwrap();
    // The first grid descriptor's type string, "Tree_float_5_4_3_HalfFloat".
    let ty = b"Tree_float_5_4_3";
    let at = whole.windows(ty.len()).position(|w| w == ty).unwrap();
    let len_at = at - 4;
    let bad = dir.join("bad.vdb");
    let mut cases: Vec<(Vec<u8>, &str)> = Vec::new();
    // A length of 2^31 - 1 (an unchecked reader allocates 2 GB).
    let mut huge = whole.clone();
    huge[len_at..at].copy_from_slice(&0x7fff_ffffu32.to_le_bytes());
    cases.push((huge, "a grid type at byte"));
    // 1000 bytes of what follows read as the type name.
    let mut long = whole.clone();
    long[len_at..at].copy_from_slice(&1000u32.to_le_bytes());
    cases.push((long, "has unknown type"));
    // The same length, unprintable bytes.
    let mut junk = whole.clone();
    for b in &mut junk[at..at + ty.len()] {
        *b = 0x01;
    }
    cases.push((junk, "has unknown type \"????????????????"));
    for (bytes, want) in cases {
        std::fs::write(&bad, &bytes).unwrap();
        let err = vdb::read(&bad).unwrap_err().to_string();
        assert!(
            err.contains("truncated or corrupt: ") && err.contains(want),
            "{err}"
        );
        assert!(err.len() < 400, "{} bytes: {err}", err.len());
        assert!(err.chars().all(|c| (' '..='~').contains(&c)), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
