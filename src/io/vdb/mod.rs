//! The per-frame OpenVDB cache: several grids of the sparse grid
//! ([`crate::grid`]) written into one `.vdb` file, read back, and inspected.
//!
//! Grids go through the small C shim of `openvdb-sys` one 8×8×8 leaf at a
//! time (a tile of [`Field`] is already an OpenVDB leaf: same order, same
//! mask). Each grid carries a name, a class (fog volume for densities), a
//! vector type (velocity is *contravariant relative*: a displacement per
//! second, which a change of frame scales and rotates but does not
//! translate; Houdini and Blender read a vector grid named `vel` as
//! velocity), the linear transform of its [`Topology`], half-float storage
//! (on by default) and metadata. Files carry firehair's version, the frame,
//! fps, a scene hash and `units = "m"`, and are written atomically
//! ([`crate::files::atomic`]). Non-finite values are refused before anything
//! is written.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::io::vdb::{self, FileOptions, GridToWrite};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.05, Vec3::new(0.0, 1.0, 0.0)));
//! topo.insert_tiles([IVec3::ZERO, IVec3::X]);
//! let mut density = Field::new(&topo, 0.0f32);
//! density.set(&topo, IVec3::new(9, 2, 3), 0.75);
//! let vel = Field::new(&topo, Vec3::Y);
//! let dir = std::env::temp_dir().join(format!("fh-vdb-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("fire.0001.vdb");
//! let grids = [
//!     GridToWrite::scalar("density", &topo, &density).half(false),
//!     GridToWrite::vector("vel", &topo, &vel),
//! ];
//! vdb::write(&path, &grids, &FileOptions::new(1, 24.0, "abc123")).unwrap();
//!
//! let file = vdb::read(&path).unwrap();
//! let (t, d) = file.grid("density").unwrap().to_scalar_field().unwrap();
//! assert_eq!(d.get(&t, IVec3::new(9, 2, 3)), 0.75);
//! assert_eq!(file.meta("units"), Some(&vdb::MetaValue::Str("m".into())));
//! let report = vdb::inspect(&path).unwrap();
//! assert_eq!(report.grids.len(), 2);
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

mod clip;
mod ffi;
mod fire;
mod inspect;
mod read;
mod uuid;
mod write;

use std::path::PathBuf;

use glam::IVec3;
use serde::Serialize;

pub use clip::clip_masks;
pub use fire::{grids_hold_fire, holds_fire};
pub use inspect::{inspect, FileReport, GridReport};
pub use read::{matrix_text, read, read_grids, Leaf, Leaves, VdbFile, VdbGrid};
pub use uuid::{frame_uuid, set_file_uuid, UuidError};
pub use write::{
    prepare, write, write_with, FileOptions, GridData, GridToWrite, PreparedFile,
    RESERVED_FILE_KEYS,
};

#[cfg(doc)]
use crate::grid::{Field, Topology};

/// The most memory one grid may take once read (512 MiB): its leaves at
/// 8³ values each, active tiles counted as the leaves reading splits them
/// into, plus OpenVDB's node tables. [`read`] (and so `inspect`, `render`
/// and `score`) works this out from the file's masks before OpenVDB
/// allocates anything and refuses a grid over it (exit code 2). A grid at
/// the simulator's default `pyro.max_active_voxels` (32 M voxels; a `vel`
/// grid of 12-byte values is about 390 MB) fits; a 1,000-frame walk's
/// grids hold about 60 k voxels (under 1 MB).
pub const MAX_GRID_BYTES: u64 = 512 << 20;

/// The most memory all grids of one file may take together once read (1 GiB).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Version of the OpenVDB library linked in, e.g. "10.0.1".
pub fn openvdb_version() -> String {
    ffi::library_version()
}

/// A metadata value (OpenVDB stores `Float` as 32-bit "float" and `Int` as
/// "int64"; other types read from foreign files come back as `Other`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MetaValue {
    /// "string".
    Str(String),
    /// "float" or "double".
    Float(f64),
    /// "int32", "int64" or "bool".
    Int(i64),
    /// Any other type, as "type: value" text (written back as a string).
    Other(String),
}

/// What a grid represents (OpenVDB's grid class).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GridClass {
    /// No particular meaning (velocity, temperature).
    #[serde(rename = "unknown")]
    Unknown = 0,
    /// Signed distance field.
    #[serde(rename = "level set")]
    LevelSet = 1,
    /// Density-like, 0 outside (smoke, flame, fuel).
    #[serde(rename = "fog volume")]
    FogVolume = 2,
    /// Vector components at face centres (MAC).
    #[serde(rename = "staggered")]
    Staggered = 3,
}

impl GridClass {
    fn from_raw(v: i32) -> Self {
        match v {
            1 => Self::LevelSet,
            2 => Self::FogVolume,
            3 => Self::Staggered,
            _ => Self::Unknown,
        }
    }
}

/// How a vector grid transforms under a change of frame (OpenVDB's VecType).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum VectorType {
    /// Not transformed (colours, plain triples).
    #[serde(rename = "invariant")]
    Invariant = 0,
    /// Gradients.
    #[serde(rename = "covariant")]
    Covariant = 1,
    /// Normals.
    #[serde(rename = "covariant normalize")]
    CovariantNormalize = 2,
    /// Displacements and velocities: scaled and rotated, not translated.
    #[serde(rename = "contravariant relative")]
    ContravariantRelative = 3,
    /// Positions.
    #[serde(rename = "contravariant absolute")]
    ContravariantAbsolute = 4,
}

impl VectorType {
    fn from_raw(v: i32) -> Self {
        match v {
            1 => Self::Covariant,
            2 => Self::CovariantNormalize,
            3 => Self::ContravariantRelative,
            4 => Self::ContravariantAbsolute,
            _ => Self::Invariant,
        }
    }
}

/// Value type of a grid.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum ValueType {
    /// `FloatGrid`.
    #[serde(rename = "float")]
    Float,
    /// `Vec3fGrid` ("vec3s").
    #[serde(rename = "vec3s")]
    Vec3,
    /// Any other OpenVDB type (listed, values not read).
    #[serde(untagged)]
    Other(String),
}

/// Why a cache file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum VdbError {
    /// The file could not be written (atomic write failed, OpenVDB refused…).
    #[error(transparent)]
    Write(#[from] crate::files::atomic::WriteError),
    /// The file could not be read.
    #[error("cannot read {}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A value that cannot be stored; nothing was written.
    #[error("cannot write {}: grid `{grid}` has {value} at voxel {voxel} (world {world:?}): {reason}", path.display())]
    BadValue {
        /// The file that was not written.
        path: PathBuf,
        /// The grid holding the value.
        grid: String,
        /// Index-space voxel.
        voxel: IVec3,
        /// World position of the voxel's centre (m).
        world: [f32; 3],
        /// The value, printed.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A grid that cannot be written or converted.
    #[error("grid `{grid}`: {reason}")]
    Grid {
        /// The grid.
        grid: String,
        /// Why.
        reason: String,
    },
}
