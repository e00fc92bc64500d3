//! Writing several grids of the sparse grid into one `.vdb` file,
//! atomically, after refusing values OpenVDB would store wrongly.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::io::vdb::{write, FileOptions, GridToWrite, VdbError};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut heat = Field::new(&topo, 0.0f32);
//! heat.set(&topo, IVec3::new(1, 2, 3), f32::NAN);
//! let path = std::env::temp_dir().join("fh-never-written.vdb");
//! let err = write(&path, &[GridToWrite::scalar("heat", &topo, &heat)], &FileOptions::new(1, 24.0, "")).unwrap_err();
//! assert!(matches!(&err, VdbError::BadValue { grid, voxel, .. } if grid == "heat" && *voxel == IVec3::new(1, 2, 3)));
//! assert!(!path.exists());
//! ```

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use glam::Vec3;
use openvdb_sys as sys;
use rayon::prelude::*;

use super::clip::kept;
use super::ffi::{FfiError, Grid, Writer};
use super::{GridClass, MetaValue, VdbError, VectorType};
use crate::files::atomic::{write_atomic_with, HookError, WriteError};
use crate::grid::{
    offset_to_local, tile_origin, Field, GridValue, LayoutMismatch, Mask, Topology, TILE_VOXELS,
};
use crate::io::output::Compression;

/// Largest finite half-float value.
const HALF_MAX: f32 = 65504.0;

/// Keys of the file metadata that firehair writes itself.
pub const RESERVED_FILE_KEYS: [&str; 7] = [
    "creator",
    "firehair_version",
    "openvdb_version",
    "frame",
    "fps",
    "scene_hash",
    "units",
];

/// Values of one grid to write.
#[derive(Debug, Clone, Copy)]
pub enum GridData<'a> {
    /// A scalar field (FloatGrid).
    Scalar(&'a Field<f32>),
    /// A vector field (Vec3fGrid).
    Vector(&'a Field<Vec3>),
}

/// One grid of a file: its values, topology and how OpenVDB labels them.
#[derive(Debug, Clone)]
pub struct GridToWrite<'a> {
    /// Grid name (unique in the file).
    pub name: String,
    /// Tiles, active masks and transform.
    pub topology: &'a Topology,
    /// Values, aligned with the topology's slots.
    pub data: GridData<'a>,
    /// What the grid represents.
    pub class: GridClass,
    /// How a vector grid transforms (ignored for scalars).
    pub vector_type: VectorType,
    /// Store as 16-bit half floats (about 3 significant digits, |v| ≤ 65504).
    pub half: bool,
    /// Extra per-grid metadata.
    pub metadata: Vec<(String, MetaValue)>,
    /// Write voxels within this distance of the background value (the
    /// magnitude of their difference) as inactive, and leave out leaves with
    /// nothing else: a reader samples the background there. `None` keeps
    /// every voxel of the topology's masks; `Some(0.0)` drops exact
    /// background values only (lossless); Blender clips its caches at 1e-6.
    pub clip: Option<f32>,
    /// Per topology slot, the only voxels that may be written (intersected
    /// with the topology's masks), e.g. velocity where the smoke is: see
    /// [`clip_masks`](super::clip_masks). The others are written inactive with the background.
    pub within: Option<&'a [Mask]>,
}

impl<'a> GridToWrite<'a> {
    /// A density-like scalar grid: fog volume, half floats.
    pub fn scalar(name: &str, topology: &'a Topology, field: &'a Field<f32>) -> Self {
        Self {
            name: name.into(),
            topology,
            data: GridData::Scalar(field),
            class: GridClass::FogVolume,
            vector_type: VectorType::Invariant,
            half: true,
            metadata: Vec::new(),
            clip: None,
            within: None,
        }
    }

    /// A velocity grid: class unknown, contravariant relative, half floats.
    pub fn vector(name: &str, topology: &'a Topology, field: &'a Field<Vec3>) -> Self {
        Self {
            name: name.into(),
            topology,
            data: GridData::Vector(field),
            class: GridClass::Unknown,
            vector_type: VectorType::ContravariantRelative,
            half: true,
            metadata: Vec::new(),
            clip: None,
            within: None,
        }
    }

    /// Sets half-float storage.
    pub fn half(mut self, on: bool) -> Self {
        self.half = on;
        self
    }

    /// Sets the clip level (see [`GridToWrite::clip`]).
    pub fn clip(mut self, clip: Option<f32>) -> Self {
        self.clip = clip;
        self
    }

    /// Restricts the written voxels (see [`GridToWrite::within`]).
    pub fn within(mut self, masks: &'a [Mask]) -> Self {
        self.within = Some(masks);
        self
    }

    /// Sets the grid class.
    pub fn class(mut self, class: GridClass) -> Self {
        self.class = class;
        self
    }

    /// Sets the vector type.
    pub fn vector_type(mut self, ty: VectorType) -> Self {
        self.vector_type = ty;
        self
    }

    /// Adds a metadata entry.
    pub fn meta(mut self, key: &str, value: MetaValue) -> Self {
        self.metadata.push((key.into(), value));
        self
    }
}

/// File-level metadata and compression.
#[derive(Debug, Clone, PartialEq)]
pub struct FileOptions {
    /// Frame number.
    pub frame: u32,
    /// Frames per second.
    pub fps: f32,
    /// Hash of the scene that produced the file.
    pub scene_hash: String,
    /// Compression of grid data (Blosc by default).
    pub compression: Compression,
    /// Extra file metadata (keys must not be in [`RESERVED_FILE_KEYS`]).
    pub metadata: Vec<(String, MetaValue)>,
}

impl FileOptions {
    /// Blosc-compressed file of `frame`.
    pub fn new(frame: u32, fps: f32, scene_hash: &str) -> Self {
        Self {
            frame,
            fps,
            scene_hash: scene_hash.into(),
            compression: Compression::Blosc,
            metadata: Vec::new(),
        }
    }

    /// Every file metadata entry written, in order.
    fn entries(&self) -> Vec<(String, MetaValue)> {
        let b = crate::build_info::VERSION;
        let mut out = vec![
            ("creator".into(), MetaValue::Str(format!("firehair {b}"))),
            (
                "firehair_version".into(),
                MetaValue::Str(format!("{b} ({})", crate::build_info::GIT_COMMIT)),
            ),
            (
                "openvdb_version".into(),
                MetaValue::Str(super::openvdb_version()),
            ),
            ("frame".into(), MetaValue::Int(self.frame as i64)),
            ("fps".into(), MetaValue::Float(self.fps as f64)),
            ("scene_hash".into(), MetaValue::Str(self.scene_hash.clone())),
            ("units".into(), MetaValue::Str("m".into())),
        ];
        out.extend(self.metadata.iter().cloned());
        out
    }
}

/// OpenVDB compression flags for a choice (active-mask compression is
/// lossless and always on, as in OpenVDB's defaults).
pub(super) fn compression_flags(c: Compression) -> u32 {
    sys::FH_VDB_COMPRESS_ACTIVE_MASK
        | match c {
            Compression::Blosc => sys::FH_VDB_COMPRESS_BLOSC,
            Compression::Zip => sys::FH_VDB_COMPRESS_ZIP,
            Compression::None => sys::FH_VDB_COMPRESS_NONE,
        }
}

/// Writes `grids` and the file metadata to `path` atomically.
pub fn write(path: &Path, grids: &[GridToWrite], options: &FileOptions) -> Result<(), VdbError> {
    write_with(path, grids, options, || Ok(()))
}

/// As [`write`], with a hook run between writing the temporary file and
/// renaming it (tests simulate a crash there).
pub fn write_with(
    path: &Path,
    grids: &[GridToWrite],
    options: &FileOptions,
    before_rename: impl FnOnce() -> Result<(), HookError>,
) -> Result<(), VdbError> {
    prepare(path, grids, options)?.commit_with(before_rename)
}

/// A file checked and converted to OpenVDB grids in memory, not yet on
/// disk: [`prepare`] copies the values, so the fields can change (the next
/// frame can simulate) while another thread [`commit`](PreparedFile::commit)s it.
pub struct PreparedFile {
    path: PathBuf,
    writer: Writer,
    // The C side shares the grids; keep our handles alive until written.
    _grids: Vec<BuiltGrid>,
    flags: u32,
}

/// A grid [`build`] made, not yet shared with a writer.
struct BuiltGrid(Grid);

// SAFETY: a freshly built grid's handle is held by this value alone (the
// writer shares it only later, on the thread that owns the writer), so
// moving it to another thread moves every access with it; OpenVDB objects
// are safe to use from any one thread, and the shim's error text is
// thread-local, read on the thread that made the call.
unsafe impl Send for BuiltGrid {}

// SAFETY: a PreparedFile owns its OpenVDB writer and grids alone (nothing
// else holds their handles), so moving it to another thread moves every
// access with it; OpenVDB objects are safe to use from any one thread.
unsafe impl Send for PreparedFile {}

impl PreparedFile {
    /// Where [`commit`](Self::commit) writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the file atomically (temporary file, sync, rename).
    pub fn commit(self) -> Result<(), VdbError> {
        self.commit_with(|| Ok(()))
    }

    /// As [`commit`](Self::commit), with a hook before the rename.
    pub fn commit_with(
        self,
        before_rename: impl FnOnce() -> Result<(), HookError>,
    ) -> Result<(), VdbError> {
        let (writer, flags) = (&self.writer, self.flags);
        write_atomic_with(&self.path, |tmp| writer.write(tmp, flags), before_rename)?;
        Ok(())
    }
}

/// Checks `grids` (nothing is written if a value is refused) and copies
/// them, with the file metadata, into OpenVDB grids for [`PreparedFile::commit`].
pub fn prepare(
    path: &Path,
    grids: &[GridToWrite],
    options: &FileOptions,
) -> Result<PreparedFile, VdbError> {
    let fail = |e: FfiError| {
        VdbError::Write(WriteError {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    };
    validate(path, grids, options)?;
    let mut writer = Writer::new().map_err(fail)?;
    // Each grid is copied into OpenVDB on its own rayon task (they share
    // nothing), then handed to the writer in the caller's order.
    let built: Vec<BuiltGrid> = grids
        .par_iter()
        .map(|g| {
            build(g).map(BuiltGrid).map_err(|e| VdbError::Grid {
                grid: g.name.clone(),
                reason: e.to_string(),
            })
        })
        .collect::<Result<_, _>>()?;
    for g in &built {
        writer.add(&g.0).map_err(fail)?;
    }
    for (k, v) in options.entries() {
        writer.meta().set(&k, &v).map_err(fail)?;
    }
    Ok(PreparedFile {
        path: path.to_path_buf(),
        writer,
        _grids: built,
        flags: compression_flags(options.compression),
    })
}

/// Refuses, before anything is written, what OpenVDB would store wrongly.
fn validate(path: &Path, grids: &[GridToWrite], options: &FileOptions) -> Result<(), VdbError> {
    let grid_err = |g: &str, reason: String| VdbError::Grid {
        grid: g.into(),
        reason,
    };
    for (i, g) in grids.iter().enumerate() {
        if g.name.is_empty() || g.name.len() > 255 {
            return Err(grid_err(
                &g.name,
                "a grid name must have 1 to 255 bytes".into(),
            ));
        }
        if grids[..i].iter().any(|o| o.name == g.name) {
            return Err(grid_err(&g.name, "two grids have this name".into()));
        }
        let t = g.topology.transform;
        if !(t.voxel_size.is_finite() && t.voxel_size > 0.0 && t.origin.is_finite()) {
            return Err(grid_err(&g.name, format!("invalid transform {t:?}")));
        }
        let (len, layout) = match g.data {
            GridData::Scalar(f) => (f.len(), f.layout()),
            GridData::Vector(f) => (f.len(), f.layout()),
        };
        if len != g.topology.len() {
            return Err(grid_err(
                &g.name,
                format!(
                    "field has {len} tiles, topology {} (missing resize?)",
                    g.topology.len()
                ),
            ));
        }
        if let Some(m) = LayoutMismatch::of(layout, g.topology.generation()) {
            return Err(grid_err(&g.name, m.to_string()));
        }
        if let Some(w) = g.within {
            if w.len() != len {
                return Err(grid_err(
                    &g.name,
                    format!("`within` has {} masks, topology {len} tiles", w.len()),
                ));
            }
        }
        match g.data {
            GridData::Scalar(f) => check_values(path, g, f)?,
            GridData::Vector(f) => check_values(path, g, f)?,
        }
    }
    if let Some((k, _)) = options
        .metadata
        .iter()
        .find(|(k, _)| RESERVED_FILE_KEYS.contains(&k.as_str()))
    {
        return Err(VdbError::Write(WriteError {
            path: path.to_path_buf(),
            reason: format!("file metadata key `{k}` is written by firehair itself"),
        }));
    }
    Ok(())
}

/// First value (in slot, then leaf order) that is non-finite, or outside
/// the half-float range when the grid is stored as halves.
fn check_values<T: GridValue>(path: &Path, g: &GridToWrite, f: &Field<T>) -> Result<(), VdbError> {
    let bad = |v: &T| !v.is_finite_value() || (g.half && v.magnitude() > HALF_MAX);
    let reason = |v: &T| {
        if v.is_finite_value() {
            format!("beyond the half-float range ±{HALF_MAX}; store this grid as full floats")
        } else {
            "not finite".to_string()
        }
    };
    if bad(&f.background) {
        return Err(VdbError::Grid {
            grid: g.name.clone(),
            reason: format!(
                "background {:?} is {}; nothing written to {}",
                f.background,
                reason(&f.background),
                path.display()
            ),
        });
    }
    let found = f
        .tiles()
        .par_iter()
        .enumerate()
        .filter_map(|(s, t)| t.iter().position(&bad).map(|o| (s, o)))
        .min();
    let Some((s, o)) = found else { return Ok(()) };
    let v = f.tiles()[s][o];
    let voxel = tile_origin(g.topology.coords()[s]) + offset_to_local(o);
    Err(VdbError::BadValue {
        path: path.to_path_buf(),
        grid: g.name.clone(),
        voxel,
        world: g.topology.transform.index_to_world(voxel).to_array(),
        value: format!("{v:?}"),
        reason: reason(&v),
    })
}

/// The OpenVDB grid of one [`GridToWrite`], filled leaf by leaf.
fn build(g: &GridToWrite) -> Result<Grid, FfiError> {
    let t = g.topology.transform;
    let translation = t.origin.as_dvec3().to_array();
    let (vector, background) = match g.data {
        GridData::Scalar(f) => (false, [f.background, 0.0, 0.0]),
        GridData::Vector(f) => (true, f.background.to_array()),
    };
    let mut grid = Grid::new(vector, t.voxel_size as f64, translation, background)?;
    grid.set_name(&g.name)?;
    grid.set_class(g.class as i32)?;
    if vector {
        grid.set_vector_type(g.vector_type as i32)?;
    }
    grid.set_save_half(g.half)?;
    for (k, v) in &g.metadata {
        grid.meta().set(k, v)?;
    }
    // Voxels the clip or `within` turn off take the background value.
    let clean = g.clip.is_some() || g.within.is_some();
    let coords = g.topology.coords().iter().zip(g.topology.masks());
    for (slot, (&c, mask)) in coords.enumerate() {
        let o = tile_origin(c);
        let mask = &match g.within {
            Some(w) => mask.intersection(&w[slot]),
            None => *mask,
        };
        match g.data {
            GridData::Scalar(f) => {
                let (tile, mask) = clipped(&f.tiles()[slot], f.background, g.clip, mask, clean);
                if !mask.is_empty() {
                    grid.add_leaf(o, &tile[..], &mask)?;
                }
            }
            GridData::Vector(f) => {
                let (tile, mask) = clipped(&f.tiles()[slot], f.background, g.clip, mask, clean);
                if !mask.is_empty() {
                    grid.add_leaf(o, vec3_floats(&tile), &mask)?;
                }
            }
        }
    }
    Ok(grid)
}

/// `tile` and `mask` as written with `clip`: the voxels within `clip` of
/// the background leave the mask; with `clean`, every voxel off the mask
/// takes the background value (OpenVDB then stores the active values
/// alone). The caller leaves out an all-inactive result: it would only
/// cost space.
fn clipped<'t, T: GridValue>(
    tile: &'t [T; TILE_VOXELS],
    background: T,
    clip: Option<f32>,
    mask: &Mask,
    clean: bool,
) -> (Cow<'t, [T; TILE_VOXELS]>, Mask) {
    let out = clip.map_or(*mask, |c| kept(tile, background, c, mask));
    if !clean || out.is_full() {
        return (Cow::Borrowed(tile), out);
    }
    let mut t = *tile;
    for (n, v) in t.iter_mut().enumerate() {
        if !out.get(n) {
            *v = background;
        }
    }
    (Cow::Owned(t), out)
}

/// A vector tile as its 1536 interleaved floats.
fn vec3_floats(tile: &[Vec3; TILE_VOXELS]) -> &[f32] {
    // SAFETY: glam's Vec3 is #[repr(C)] { x, y, z: f32 } (size checked in ffi.rs).
    unsafe { std::slice::from_raw_parts(tile.as_ptr().cast::<f32>(), 3 * TILE_VOXELS) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vdb::read::compression_of;

    #[test]
    fn compression_flags_round_trip_and_keep_active_mask() {
        for c in [Compression::Blosc, Compression::Zip, Compression::None] {
            let flags = compression_flags(c);
            assert_eq!(compression_of(flags), c);
            assert_ne!(flags & sys::FH_VDB_COMPRESS_ACTIVE_MASK, 0);
        }
        assert_eq!(compression_flags(Compression::Zip), 0b011);
    }

    #[test]
    fn file_metadata_has_the_required_keys_in_order() {
        let keys: Vec<String> = FileOptions::new(2, 30.0, "x")
            .entries()
            .into_iter()
            .map(|(k, _)| k)
            .collect();
        assert_eq!(keys, RESERVED_FILE_KEYS.map(String::from));
    }

    #[test]
    fn clipped_voxels_leave_the_mask() {
        let mut tile = [0.0f32; TILE_VOXELS];
        tile[3] = 1.0;
        tile[64] = -0.0; // equals the background
        tile[100] = -1e-7; // within the clip
        tile[200] = 2e-6;
        tile[511] = 2.0;
        let mut mask = Mask::FULL;
        mask.set(511, false); // inactive stays inactive
        let on = |m: Mask| m.iter_on().collect::<Vec<_>>();
        let (t, m) = clipped(&tile, 0.0, Some(1e-6), &mask, true);
        assert_eq!(on(m), vec![3, 200]);
        // Inactive voxels hold the background, so OpenVDB stores active values alone.
        assert_eq!((t[100], t[200], t[511]), (0.0, 2e-6, 0.0));
        assert_eq!(
            on(clipped(&tile, 0.0, Some(0.0), &mask, true).1),
            vec![3, 100, 200]
        );
        let (t, m) = clipped(&tile, 0.0, None, &mask, false);
        assert!(matches!(t, Cow::Borrowed(_)) && m == mask);
        let v = [Vec3::X; TILE_VOXELS];
        assert_eq!(
            clipped(&v, Vec3::X, Some(0.0), &Mask::FULL, true).1,
            Mask::EMPTY
        );
        let (t, m) = clipped(&v, Vec3::ZERO, Some(0.5), &Mask::FULL, true);
        assert!(matches!(t, Cow::Borrowed(_)) && m.is_full());
    }
}
