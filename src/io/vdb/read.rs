//! Reading a `.vdb` file back: every grid's description, metadata and
//! leaves, and the conversion of a grid into the sparse grid's
//! ([`Topology`], [`Field`]) pair.
//!
//! ```no_run
//! let file = firehair::io::vdb::read(std::path::Path::new("fire.0001.vdb")).unwrap();
//! for g in &file.grids {
//!     println!("{} {:?} {} active", g.name, g.value_type, g.active_voxels);
//! }
//! ```

use std::path::{Path, PathBuf};

use glam::{IVec3, Vec3};
use openvdb_sys as sys;

use super::ffi::{self, FfiError, Grid};
use super::{GridClass, MetaValue, ValueType, VdbError, VectorType};
use crate::grid::{Field, GridValue, Mask, Topology, Transform, TILE_LOG2, TILE_VOXELS};
use crate::io::output::Compression;

/// One 8×8×8 leaf as stored in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Leaf<T> {
    /// Index-space origin (a multiple of 8).
    pub origin: IVec3,
    /// Active voxels.
    pub mask: Mask,
    /// Values in leaf order (inactive ones included).
    pub values: Box<[T; TILE_VOXELS]>,
}

/// The leaves of a grid, by value type.
#[derive(Debug, Clone, PartialEq)]
pub enum Leaves {
    /// FloatGrid leaves.
    Scalar(Vec<Leaf<f32>>),
    /// Vec3fGrid leaves.
    Vector(Vec<Leaf<Vec3>>),
    /// A value type firehair does not read.
    Unsupported,
}

/// One grid read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct VdbGrid {
    /// Grid name.
    pub name: String,
    /// Value type.
    pub value_type: ValueType,
    /// Grid class.
    pub class: GridClass,
    /// Vector type (`Invariant` for scalars).
    pub vector_type: VectorType,
    /// Whether the transform is linear (voxel size and translation are exact).
    pub linear: bool,
    /// Voxel size per axis (m).
    pub voxel_size: [f64; 3],
    /// World position of voxel (0, 0, 0)'s centre (m).
    pub translation: [f64; 3],
    /// The linear map from index to world space, row by row: world =
    /// `M[.][0..3]` · index + `M[.][3]` (rotation, shear and scale included).
    pub index_to_world: [[f64; 4]; 3],
    /// Stored as 16-bit half floats.
    pub half: bool,
    /// Background value (`[v, 0, 0]` for scalars).
    pub background: [f32; 3],
    /// Active voxels, as OpenVDB counts them.
    pub active_voxels: u64,
    /// OpenVDB compression flags the grid's data is stored with (each grid
    /// has its own: OpenVDB's writer drops zip for fog volumes).
    pub compression_flags: u32,
    /// Every metadata entry, OpenVDB's own (class, file_bbox_min, …) included, by name.
    pub metadata: Vec<(String, MetaValue)>,
    /// Values.
    pub leaves: Leaves,
}

/// A file's grids and metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct VdbFile {
    /// The file.
    pub path: PathBuf,
    /// Grids, in the order OpenVDB returns them (by name, not write order).
    pub grids: Vec<VdbGrid>,
    /// File metadata, by name.
    pub metadata: Vec<(String, MetaValue)>,
    /// OpenVDB compression flags of the first grid in the file.
    pub compression_flags: u32,
}

impl VdbFile {
    /// The grid called `name`.
    pub fn grid(&self, name: &str) -> Option<&VdbGrid> {
        self.grids.iter().find(|g| g.name == name)
    }

    /// A file metadata value.
    pub fn meta(&self, key: &str) -> Option<&MetaValue> {
        find(&self.metadata, key)
    }

    /// The compression every grid is stored with, `None` if they differ
    /// (each grid's is [`VdbGrid::compression`]).
    pub fn compression(&self) -> Option<Compression> {
        let mut each = self.grids.iter().map(VdbGrid::compression);
        match each.next() {
            None => Some(compression_of(self.compression_flags)),
            Some(first) => each.all(|c| c == first).then_some(first),
        }
    }
}

pub(super) fn compression_of(flags: u32) -> Compression {
    if flags & sys::FH_VDB_COMPRESS_BLOSC != 0 {
        Compression::Blosc
    } else if flags & sys::FH_VDB_COMPRESS_ZIP != 0 {
        Compression::Zip
    } else {
        Compression::None
    }
}

fn find<'a>(entries: &'a [(String, MetaValue)], key: &str) -> Option<&'a MetaValue> {
    entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
}

impl VdbGrid {
    /// Compression of this grid's data.
    pub fn compression(&self) -> Compression {
        compression_of(self.compression_flags)
    }

    /// A metadata value.
    pub fn meta(&self, key: &str) -> Option<&MetaValue> {
        find(&self.metadata, key)
    }

    /// Whether the index axes are the world axes, scaled alike: the map is
    /// `voxel_size · index + translation` (no rotation, shear or stretch).
    pub fn axis_aligned(&self) -> bool {
        let m = &self.index_to_world;
        let s = m[0][0];
        let tol = 1e-6 * s.abs();
        s > 0.0
            && (0..3).all(|i| (0..3).all(|j| (m[i][j] - if i == j { s } else { 0.0 }).abs() <= tol))
    }

    /// The grid's transform as the sparse grid's (linear, cubic voxels
    /// along the world axes); any other transform is refused, naming it.
    pub fn transform(&self) -> Result<Transform, VdbError> {
        if !self.linear {
            return Err(
                self.err("has a non-linear (frustum) transform, which is not supported".into())
            );
        }
        if !self.axis_aligned() {
            return Err(self.err(format!(
                "has a rotated, sheared or non-cubic transform (index to world {}), which is not supported: resample it onto an axis-aligned grid with cubic voxels",
                matrix_text(&self.index_to_world)
            )));
        }
        let x = self.index_to_world[0][0];
        let t = self.translation;
        Ok(Transform::new(
            x as f32,
            Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32),
        ))
    }

    /// The grid as a scalar field on its own topology.
    pub fn to_scalar_field(&self) -> Result<(Topology, Field<f32>), VdbError> {
        match &self.leaves {
            Leaves::Scalar(l) => to_field(self.transform()?, l, self.background[0]),
            _ => Err(self.err(format!("is {:?}, not a scalar grid", self.value_type))),
        }
    }

    /// The grid as a vector field on its own topology.
    pub fn to_vector_field(&self) -> Result<(Topology, Field<Vec3>), VdbError> {
        match &self.leaves {
            Leaves::Vector(l) => to_field(self.transform()?, l, Vec3::from_array(self.background)),
            _ => Err(self.err(format!("is {:?}, not a vector grid", self.value_type))),
        }
    }

    fn err(&self, reason: String) -> VdbError {
        VdbError::Grid {
            grid: self.name.clone(),
            reason,
        }
    }
}

/// A 3×4 map as `[[a, b, c, t], …]` with 6 significant digits.
pub fn matrix_text(m: &[[f64; 4]; 3]) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| {
            let v: Vec<String> = r
                .iter()
                .map(|x| {
                    format!("{:.6}", x)
                        .trim_end_matches('0')
                        .trim_end_matches('.')
                        .to_string()
                })
                .collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn to_field<T: GridValue>(
    transform: Transform,
    leaves: &[Leaf<T>],
    background: T,
) -> Result<(Topology, Field<T>), VdbError> {
    let mut topo = Topology::new(transform);
    let tile = |l: &Leaf<T>| l.origin >> TILE_LOG2;
    topo.insert_tiles_masked(leaves.iter().map(|l| (tile(l), l.mask)));
    let mut field = Field::new(&topo, background);
    for l in leaves {
        let slot = topo.slot(tile(l)).expect("tile inserted above");
        field.tiles_mut()[slot] = *l.values;
    }
    Ok((topo, field))
}

/// Reads every grid (fully) and the metadata of a `.vdb` file. A grid that
/// would take more than [`MAX_GRID_BYTES`](super::MAX_GRID_BYTES) in memory,
/// or a file over [`MAX_FILE_BYTES`](super::MAX_FILE_BYTES), is refused
/// before anything is read, as is a file whose masks, lengths or value
/// blocks are impossible (`truncated or corrupt: …`).
pub fn read(path: &Path) -> Result<VdbFile, VdbError> {
    read_within(path, super::MAX_GRID_BYTES, super::MAX_FILE_BYTES, None)
}

/// As [`read`], with only the grids named in `names`: the first grid of
/// each, in file order (a name the file lacks is skipped). The whole file
/// is checked as by [`read`], so a damaged file fails the same way.
pub fn read_grids(path: &Path, names: &[&str]) -> Result<VdbFile, VdbError> {
    read_within(
        path,
        super::MAX_GRID_BYTES,
        super::MAX_FILE_BYTES,
        Some(names),
    )
}

fn read_within(
    path: &Path,
    max_grid_bytes: u64,
    max_file_bytes: u64,
    names: Option<&[&str]>,
) -> Result<VdbFile, VdbError> {
    let fail = |reason: String| VdbError::Read {
        path: path.to_path_buf(),
        reason,
    };
    // OpenVDB opens the file by name: a FIFO would block it.
    crate::files::regular::check(path).map_err(|e| fail(e.to_string()))?;
    let shim = |e: FfiError| fail(e.to_string());
    let mut file = match names {
        None => ffi::File::open(path, max_grid_bytes, max_file_bytes),
        Some(n) => ffi::File::open_grids(path, max_grid_bytes, max_file_bytes, n),
    }
    .map_err(shim)?;
    let metadata = file.meta().entries().map_err(shim)?;
    let compression_flags = file.compression();
    let handles = file.grids().map_err(shim)?;
    // Each grid's OpenVDB tree is freed once copied (the handles hold the
    // last references), so the copies never hold every grid twice.
    drop(file);
    let grids = handles
        .into_iter()
        .map(|g| read_grid(g).map_err(shim))
        .collect::<Result<_, _>>()?;
    Ok(VdbFile {
        path: path.to_path_buf(),
        grids,
        metadata,
        compression_flags,
    })
}

fn read_grid(mut g: Grid) -> Result<VdbGrid, FfiError> {
    let info = g.info()?;
    let n = info.leaf_count;
    let leaves = match info.value_type as u32 {
        sys::FH_VDB_TYPE_FLOAT => {
            Leaves::Scalar(read_leaves(&mut g, n, |v: &mut [f32; TILE_VOXELS]| {
                &mut v[..]
            })?)
        }
        sys::FH_VDB_TYPE_VEC3F => {
            Leaves::Vector(read_leaves(&mut g, n, |v: &mut [Vec3; TILE_VOXELS]| {
                // SAFETY: Vec3 is #[repr(C)] { x, y, z: f32 } (size checked in ffi.rs).
                unsafe {
                    std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f32>(), 3 * TILE_VOXELS)
                }
            })?)
        }
        _ => Leaves::Unsupported,
    };
    let type_name = ffi::fixed_text(&info.value_type_name);
    Ok(VdbGrid {
        name: ffi::fixed_text(&info.name),
        value_type: match &leaves {
            Leaves::Scalar(_) => ValueType::Float,
            Leaves::Vector(_) => ValueType::Vec3,
            Leaves::Unsupported => ValueType::Other(type_name),
        },
        class: GridClass::from_raw(info.grid_class),
        vector_type: VectorType::from_raw(info.vector_type),
        linear: info.linear != 0,
        voxel_size: info.voxel_size,
        translation: info.translation,
        index_to_world: info.index_to_world,
        half: info.save_half != 0,
        background: info.background,
        active_voxels: info.active_voxels,
        compression_flags: info.compression,
        metadata: g.meta().entries()?,
        leaves,
    })
}

fn read_leaves<T: GridValue>(
    g: &mut Grid,
    count: u64,
    floats: impl Fn(&mut [T; TILE_VOXELS]) -> &mut [f32],
) -> Result<Vec<Leaf<T>>, FfiError> {
    (0..count)
        .map(|i| {
            let mut values = try_leaf_box::<T>().ok_or(FfiError::OutOfMemory { leaf: i, count })?;
            let (origin, mask) = g.read_leaf(i, floats(&mut values))?;
            Ok(Leaf {
                origin,
                mask,
                values,
            })
        })
        .collect()
}

/// A leaf's value array, or `None` when the allocation fails (instead of
/// aborting the process).
fn try_leaf_box<T: GridValue>() -> Option<Box<[T; TILE_VOXELS]>> {
    let mut v = Vec::new();
    v.try_reserve_exact(TILE_VOXELS).ok()?;
    v.resize(TILE_VOXELS, T::default());
    v.into_boxed_slice().try_into().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vdb::{write, FileOptions, GridToWrite};

    #[test]
    fn a_grid_or_file_over_the_memory_budget_is_refused_naming_both_numbers() {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO]);
        let d = Field::new(&topo, 0.5f32);
        let v = Field::new(&topo, Vec3::X);
        let dir = std::env::temp_dir().join(format!("fh-vdb-budget-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fire.0001.vdb");
        let grids = [
            GridToWrite::scalar("density", &topo, &d),
            GridToWrite::vector("vel", &topo, &v),
        ];
        write(&path, &grids, &FileOptions::new(1, 24.0, "h")).unwrap();
        assert_eq!(read(&path).unwrap().grids.len(), 2);
        // One leaf of 4-byte values (2,048 + 96 bytes) under one 16³ node
        // (4,096 8-byte slots + 1,024) under one 32³ node (32,768 + 8,192).
        let density = 2144 + 33792 + 270336;
        let err = read_within(&path, density - 1, u64::MAX, None)
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            format!(
                "cannot read {}: grid \"density\" would take {density} bytes in memory (1 leaves of 8^3 \
                 4-byte values, active tiles included), over the reader's budget of {} bytes a grid",
                path.display(),
                density - 1
            )
        );
        assert!(
            read_within(&path, density, density, None).is_err(),
            "vel is over the file budget"
        );
        // 12-byte values: a 6,240-byte leaf, 12-byte node slots.
        let vel = 6240 + 50176 + 401408;
        let err = read_within(&path, vel, density + vel - 1, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with(&format!(
                "grid \"vel\" would take {vel} bytes in memory (1 leaves of 8^3 12-byte values, \
                 active tiles included), bringing the file to {} bytes, over the reader's budget of \
                 {} bytes a file",
                density + vel,
                density + vel - 1
            )),
            "{err}"
        );
        assert!(read_within(&path, vel, density + vel, None).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn read_grids_reads_the_named_grids_alone_in_file_order_and_checks_the_whole_file() {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO, IVec3::X]);
        let (d, t) = (Field::new(&topo, 0.5f32), Field::new(&topo, 2.0f32));
        let v = Field::new(&topo, Vec3::X);
        let dir = std::env::temp_dir().join(format!("fh-vdb-some-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fire.0001.vdb");
        let grids = [
            GridToWrite::scalar("density", &topo, &d),
            GridToWrite::vector("vel", &topo, &v),
            GridToWrite::scalar("temperature", &topo, &t),
        ];
        write(&path, &grids, &FileOptions::new(1, 24.0, "h")).unwrap();
        let all = read(&path).unwrap();
        let some = read_grids(&path, &["temperature", "absent", "density"]).unwrap();
        let names: Vec<&str> = some.grids.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["density", "temperature"]);
        for g in &some.grids {
            let same = all.grids.iter().find(|a| a.name == g.name).unwrap();
            let (Leaves::Scalar(a), Leaves::Scalar(b)) = (&same.leaves, &g.leaves) else {
                panic!("scalar grids")
            };
            assert_eq!(a.len(), b.len());
            assert!(a
                .iter()
                .zip(b)
                .all(|(x, y)| x.values == y.values && x.mask == y.mask));
        }
        assert_eq!(some.metadata, all.metadata);
        assert!(read_grids(&path, &[]).unwrap().grids.is_empty());
        // A cut file fails as a whole, whichever grids are asked for.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 100]).unwrap();
        let cut = read_grids(&path, &["density"]).unwrap_err().to_string();
        assert!(cut.contains("truncated or corrupt"), "{cut}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
