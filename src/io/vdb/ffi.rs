//! Owning Rust handles over the raw `openvdb-sys` calls: each handle frees
//! its C object on drop, and every status code becomes a `Result` carrying
//! the shim's message.

use std::ffi::{CStr, CString};
use std::marker::PhantomData;
use std::path::Path;

use glam::{IVec3, Vec3};
use openvdb_sys as sys;

use super::MetaValue;
use crate::grid::{Mask, TILE_VOXELS};

// Vector tiles cross the boundary as 1536 interleaved floats.
const _: () = assert!(std::mem::size_of::<[Vec3; TILE_VOXELS]>() == 3 * 4 * TILE_VOXELS);

/// Why a call into the OpenVDB shim failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FfiError {
    /// The shim's (or OpenVDB's) own message.
    #[error("{0}")]
    Shim(String),
    /// A name or value with a NUL byte cannot cross into C.
    #[error("`{0}` contains a NUL byte")]
    Nul(String),
    /// A path with a NUL byte cannot cross into C.
    #[error("path contains a NUL byte")]
    NulPath,
    /// A leaf's values could not be allocated.
    #[error("out of memory at leaf {leaf} of {count}")]
    OutOfMemory {
        /// The leaf.
        leaf: u64,
        /// The grid's leaves.
        count: u64,
    },
}

/// Turns a shim status into a `Result` with its message.
fn check(rc: i32) -> Result<(), FfiError> {
    if rc as u32 == sys::FH_VDB_OK {
        return Ok(());
    }
    // SAFETY: the shim returns a NUL-terminated thread-local string.
    let msg = unsafe { CStr::from_ptr(sys::fh_vdb_last_error()) };
    Err(FfiError::Shim(msg.to_string_lossy().into_owned()))
}

pub(super) fn cstring(s: &str) -> Result<CString, FfiError> {
    CString::new(s).map_err(|_| FfiError::Nul(s.escape_debug().to_string()))
}

pub(super) fn path_cstring(p: &Path) -> Result<CString, FfiError> {
    use std::os::unix::ffi::OsStrExt;
    CString::new(p.as_os_str().as_bytes()).map_err(|_| FfiError::NulPath)
}

fn text(p: *const std::os::raw::c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: non-null pointers from the shim are NUL-terminated strings.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// A metadata table borrowed from a grid, writer or file.
pub(super) struct Meta<'a>(*mut sys::FhVdbMeta, PhantomData<&'a mut ()>);

impl Meta<'_> {
    pub fn set(&mut self, name: &str, value: &MetaValue) -> Result<(), FfiError> {
        let n = cstring(name)?;
        // SAFETY: self.0 is a live table (borrowed from its owner); strings outlive the call.
        check(unsafe {
            match value {
                MetaValue::Str(s) | MetaValue::Other(s) => {
                    let v = cstring(s)?;
                    sys::fh_vdb_meta_set_string(self.0, n.as_ptr(), v.as_ptr())
                }
                MetaValue::Float(x) => sys::fh_vdb_meta_set_float(self.0, n.as_ptr(), *x as f32),
                MetaValue::Int(i) => sys::fh_vdb_meta_set_int(self.0, n.as_ptr(), *i),
            }
        })
    }

    pub fn entries(&self) -> Result<Vec<(String, MetaValue)>, FfiError> {
        // SAFETY: live table; each entry's strings are copied before the next call.
        let count = unsafe { sys::fh_vdb_meta_count(self.0) };
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let mut e = std::mem::MaybeUninit::<sys::FhVdbMetaEntry>::zeroed();
            check(unsafe { sys::fh_vdb_meta_get(self.0, i, e.as_mut_ptr()) })?;
            let e = unsafe { e.assume_init() };
            let value = match e.kind as u32 {
                sys::FH_VDB_META_STRING => MetaValue::Str(text(e.text)),
                sys::FH_VDB_META_FLOAT => MetaValue::Float(e.number),
                sys::FH_VDB_META_INT => MetaValue::Int(e.integer),
                _ => MetaValue::Other(format!("{}: {}", text(e.type_name), text(e.text))),
            };
            out.push((text(e.name), value));
        }
        Ok(out)
    }
}

/// A FloatGrid or Vec3fGrid.
pub(super) struct Grid(*mut sys::FhVdbGrid);

impl Drop for Grid {
    fn drop(&mut self) {
        // SAFETY: we own the handle.
        unsafe { sys::fh_vdb_grid_free(self.0) }
    }
}

impl Grid {
    pub fn new(
        vector: bool,
        voxel_size: f64,
        translation: [f64; 3],
        background: [f32; 3],
    ) -> Result<Self, FfiError> {
        let ty = if vector {
            sys::FH_VDB_TYPE_VEC3F
        } else {
            sys::FH_VDB_TYPE_FLOAT
        };
        let mut g = std::ptr::null_mut();
        // SAFETY: arrays outlive the call; the shim writes the handle on success.
        check(unsafe {
            sys::fh_vdb_grid_new(
                ty as i32,
                voxel_size,
                translation.as_ptr(),
                background.as_ptr(),
                &mut g,
            )
        })?;
        Ok(Grid(g))
    }

    pub fn set_name(&mut self, name: &str) -> Result<(), FfiError> {
        let n = cstring(name)?;
        check(unsafe { sys::fh_vdb_grid_set_name(self.0, n.as_ptr()) })
    }

    pub fn set_class(&mut self, class: i32) -> Result<(), FfiError> {
        check(unsafe { sys::fh_vdb_grid_set_class(self.0, class) })
    }

    pub fn set_vector_type(&mut self, ty: i32) -> Result<(), FfiError> {
        check(unsafe { sys::fh_vdb_grid_set_vector_type(self.0, ty) })
    }

    pub fn set_save_half(&mut self, half: bool) -> Result<(), FfiError> {
        check(unsafe { sys::fh_vdb_grid_set_save_half(self.0, half as i32) })
    }

    /// Adds one leaf; `values` holds 512 (scalar) or 1536 (vector) floats.
    pub fn add_leaf(&mut self, origin: IVec3, values: &[f32], mask: &Mask) -> Result<(), FfiError> {
        let o = origin.to_array();
        // SAFETY: the shim reads exactly `values.len()` floats (it checks the count) and 8 words.
        check(unsafe {
            sys::fh_vdb_grid_add_leaf(
                self.0,
                o.as_ptr(),
                values.as_ptr(),
                values.len(),
                mask.0.as_ptr(),
            )
        })
    }

    /// Describes the grid (splitting active tiles into leaves first).
    pub fn info(&mut self) -> Result<sys::FhVdbGridInfo, FfiError> {
        let mut info = std::mem::MaybeUninit::<sys::FhVdbGridInfo>::zeroed();
        check(unsafe { sys::fh_vdb_grid_info(self.0, info.as_mut_ptr()) })?;
        // SAFETY: filled by the shim on success (and zeroed before).
        Ok(unsafe { info.assume_init() })
    }

    /// Reads leaf `index` into `values` (512 or 1536 floats); returns origin and mask.
    pub fn read_leaf(&mut self, index: u64, values: &mut [f32]) -> Result<(IVec3, Mask), FfiError> {
        let mut origin = [0i32; 3];
        let mut mask = Mask::EMPTY;
        // SAFETY: the shim writes exactly `values.len()` floats (it checks the count) and 8 words.
        check(unsafe {
            sys::fh_vdb_grid_read_leaf(
                self.0,
                index,
                origin.as_mut_ptr(),
                values.as_mut_ptr(),
                values.len(),
                mask.0.as_mut_ptr(),
            )
        })?;
        Ok((IVec3::from_array(origin), mask))
    }

    pub fn meta(&mut self) -> Meta<'_> {
        Meta(unsafe { sys::fh_vdb_grid_meta(self.0) }, PhantomData)
    }
}

/// Grids and file metadata to be written together.
pub(super) struct Writer(*mut sys::FhVdbWriter);

impl Drop for Writer {
    fn drop(&mut self) {
        unsafe { sys::fh_vdb_writer_free(self.0) }
    }
}

impl Writer {
    pub fn new() -> Result<Self, FfiError> {
        let mut w = std::ptr::null_mut();
        check(unsafe { sys::fh_vdb_writer_new(&mut w) })?;
        Ok(Writer(w))
    }

    /// Shares `grid` with the writer (the C side keeps it alive).
    pub fn add(&mut self, grid: &Grid) -> Result<(), FfiError> {
        check(unsafe { sys::fh_vdb_writer_add_grid(self.0, grid.0) })
    }

    pub fn meta(&mut self) -> Meta<'_> {
        Meta(unsafe { sys::fh_vdb_writer_meta(self.0) }, PhantomData)
    }

    pub fn write(&self, path: &Path, compression: u32) -> Result<(), FfiError> {
        let p = path_cstring(path)?;
        check(unsafe { sys::fh_vdb_writer_write(self.0, p.as_ptr(), compression) })
    }
}

/// An opened file with its grids loaded.
pub(super) struct File(*mut sys::FhVdbFile);

impl Drop for File {
    fn drop(&mut self) {
        unsafe { sys::fh_vdb_file_free(self.0) }
    }
}

impl File {
    /// Opens and reads `path`, refusing a grid over `max_grid_bytes` or a
    /// file over `max_file_bytes` of memory (worked out before reading).
    pub fn open(path: &Path, max_grid_bytes: u64, max_file_bytes: u64) -> Result<Self, FfiError> {
        let p = path_cstring(path)?;
        let mut f = std::ptr::null_mut();
        check(unsafe {
            sys::fh_vdb_file_open(p.as_ptr(), max_grid_bytes, max_file_bytes, &mut f)
        })?;
        Ok(File(f))
    }

    /// As [`Self::open`], reading only the first grid of each of `names`
    /// (in file order; names the file lacks are skipped). The whole file's
    /// layout and budgets are checked as by [`Self::open`].
    pub fn open_grids(
        path: &Path,
        max_grid_bytes: u64,
        max_file_bytes: u64,
        names: &[&str],
    ) -> Result<Self, FfiError> {
        let p = path_cstring(path)?;
        let names: Vec<CString> = names
            .iter()
            .map(|n| CString::new(*n).map_err(|_| FfiError::Nul(n.to_string())))
            .collect::<Result<_, _>>()?;
        let ptrs: Vec<*const std::os::raw::c_char> = names.iter().map(|n| n.as_ptr()).collect();
        let mut f = std::ptr::null_mut();
        check(unsafe {
            sys::fh_vdb_file_open_grids(
                p.as_ptr(),
                max_grid_bytes,
                max_file_bytes,
                ptrs.as_ptr(),
                ptrs.len(),
                &mut f,
            )
        })?;
        Ok(File(f))
    }

    pub fn grids(&self) -> Result<Vec<Grid>, FfiError> {
        let n = unsafe { sys::fh_vdb_file_grid_count(self.0) };
        (0..n)
            .map(|i| {
                let mut g = std::ptr::null_mut();
                check(unsafe { sys::fh_vdb_file_grid(self.0, i, &mut g) })?;
                Ok(Grid(g))
            })
            .collect()
    }

    pub fn meta(&mut self) -> Meta<'_> {
        Meta(unsafe { sys::fh_vdb_file_meta(self.0) }, PhantomData)
    }

    pub fn compression(&self) -> u32 {
        unsafe { sys::fh_vdb_file_compression(self.0) }
    }
}

/// Name of a fixed-size C string field.
pub(super) fn fixed_text(chars: &[std::os::raw::c_char]) -> String {
    let bytes: Vec<u8> = chars
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// OpenVDB's library version, e.g. "10.0.1".
pub fn library_version() -> String {
    text(unsafe { sys::fh_vdb_library_version() })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer of one dense float leaf (incompressible enough to fill a few blocks).
    fn writer_of_one_leaf() -> (Writer, Grid) {
        let mut g = Grid::new(false, 0.1, [0.0; 3], [0.0; 3]).unwrap();
        let values: Vec<f32> = (0..512).map(|n| (n as f32 * 0.37).sin()).collect();
        g.add_leaf(IVec3::ZERO, &values, &Mask::FULL).unwrap();
        let mut w = Writer::new().unwrap();
        w.add(&g).unwrap();
        (w, g)
    }

    #[test]
    fn every_write_is_checked_a_full_device_is_named() {
        // /dev/full accepts the open and refuses every write with ENOSPC:
        // OpenVDB's own writer (an unchecked std::ofstream) reported success here.
        let (w, _g) = writer_of_one_leaf();
        let err = w.write(Path::new("/dev/full"), 0).unwrap_err();
        assert_eq!(err.to_string(), "No space left on device (os error 28)");
        let err = w
            .write(Path::new("/nonexistent-fh-dir/f.vdb"), 0)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("cannot create the file: No such file or directory"),
            "{err}"
        );
        // The same writer still writes a whole file where there is room.
        let path = std::env::temp_dir().join(format!("fh-ffi-full-{}.vdb", std::process::id()));
        w.write(&path, 0).unwrap();
        assert!(File::open(&path, u64::MAX, u64::MAX).is_ok());
        std::fs::remove_file(&path).unwrap();
    }
}
