//! Failures of the `.vdb` writer and reader: an interrupted write leaves no
//! file under the final name, non-finite values are refused naming the grid
//! and voxel, a missing folder or a broken file is named, and no OpenVDB
//! exception crosses into Rust.

use std::path::PathBuf;

use firehair::grid::{Field, Topology, Transform};
use firehair::io::atomic::temp_path;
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
    assert!(!path.exists());
    let err = vdb::read(&junk).unwrap_err();
    eprintln!("broken file: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
