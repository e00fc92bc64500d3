//! `inspect`: what a `.vdb` file holds, per grid (name, class, type, active
//! voxels, leaves, value range, world bounds, voxel size, half or full
//! floats, compression, metadata) and for the file (size, the compression
//! its grids share, metadata), as a
//! serialisable report.
//!
//! ```no_run
//! let report = firehair::io::vdb::inspect(std::path::Path::new("fire.0001.vdb")).unwrap();
//! println!("{}", serde_json::to_string_pretty(&report).unwrap());
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use glam::{IVec3, Vec3};
use serde::Serialize;

use super::read::{read, Leaf, Leaves, VdbGrid};
use super::{GridClass, MetaValue, ValueType, VdbError, VectorType};
use crate::grid::offset_to_local;
use crate::io::output::Compression;

/// What one grid holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridReport {
    /// Grid name.
    pub name: String,
    /// Grid class.
    pub class: GridClass,
    /// Value type.
    pub value_type: ValueType,
    /// Vector type, for vector grids.
    pub vector_type: Option<VectorType>,
    /// Active voxels.
    pub active_voxels: u64,
    /// Leaves (8×8×8 blocks) stored.
    pub leaf_count: u64,
    /// Smallest and largest finite active value (vector grids: length), if
    /// any active voxel is finite. NaN and infinite voxels are not in it:
    /// they are counted in `nan_voxels` and `infinite_voxels`.
    pub value_range: Option<[f32; 2]>,
    /// Active voxels whose value (vector grids: length) is NaN.
    pub nan_voxels: u64,
    /// Active voxels whose value (vector grids: length) is ±∞.
    pub infinite_voxels: u64,
    /// World box covered by the active voxels (voxel faces, not centres;
    /// for a rotated grid the box around them), m.
    pub world_bbox: Option<[[f64; 3]; 2]>,
    /// Voxel size per axis (m).
    pub voxel_size: [f64; 3],
    /// The index-to-world map, row by row (`[a, b, c, t]`: world = A · index + t).
    pub index_to_world: [[f64; 4]; 3],
    /// Whether that map is a cubic voxel size and a translation only, the
    /// only kind `render` draws (others are refused, not drawn unrotated).
    pub axis_aligned: bool,
    /// Stored as 16-bit half floats.
    pub half_float: bool,
    /// Compression of the grid's data (stored per grid).
    pub compression: Compression,
    /// Every metadata entry (OpenVDB's own included).
    pub metadata: BTreeMap<String, MetaValue>,
    /// Bytes firehair's sparse grid needs in memory to hold this grid (tile
    /// values plus topology) per active voxel.
    pub memory_bytes_per_active_voxel: Option<f64>,
}

/// What a file holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileReport {
    /// The file.
    pub path: String,
    /// Size on disk (bytes).
    pub file_bytes: u64,
    /// The compression every grid shares; `None` (JSON `null`) when the
    /// grids differ, as in a `zip` file from OpenVDB's own writer, which
    /// leaves fog volumes uncompressed.
    pub compression: Option<Compression>,
    /// File metadata.
    pub metadata: BTreeMap<String, MetaValue>,
    /// Grids, by name.
    pub grids: Vec<GridReport>,
}

/// Reads `path` and describes it.
pub fn inspect(path: &Path) -> Result<FileReport, VdbError> {
    let file = read(path)?;
    let file_bytes = std::fs::metadata(path)
        .map_err(|e| VdbError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?
        .len();
    Ok(FileReport {
        path: path.display().to_string(),
        file_bytes,
        compression: file.compression(),
        metadata: file.metadata.iter().cloned().collect(),
        grids: file.grids.iter().map(grid_report).collect(),
    })
}

fn grid_report(g: &VdbGrid) -> GridReport {
    let st = match &g.leaves {
        Leaves::Scalar(l) => stats(l, |v| *v),
        Leaves::Vector(l) => stats(l, |v: &Vec3| v.length()),
        Leaves::Unsupported => Stats::default(),
    };
    let m = &g.index_to_world;
    let world = |p: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
    };
    // The box around the eight corners of the active voxels' index box.
    let world_box = |lo: IVec3, hi: IVec3| {
        let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for corner in 0..8 {
            let p: [f64; 3] = std::array::from_fn(|a| match corner >> a & 1 {
                0 => lo[a] as f64 - 0.5,
                _ => hi[a] as f64 + 0.5,
            });
            let w = world(p);
            for a in 0..3 {
                b[0][a] = b[0][a].min(w[a]);
                b[1][a] = b[1][a].max(w[a]);
            }
        }
        b
    };
    let memory = match &g.leaves {
        Leaves::Scalar(_) => g
            .to_scalar_field()
            .ok()
            .map(|(t, f)| (t.bytes() + f.bytes(), t.active_voxels())),
        Leaves::Vector(_) => g
            .to_vector_field()
            .ok()
            .map(|(t, f)| (t.bytes() + f.bytes(), t.active_voxels())),
        Leaves::Unsupported => None,
    };
    GridReport {
        name: g.name.clone(),
        class: g.class,
        value_type: g.value_type.clone(),
        vector_type: (g.value_type == ValueType::Vec3).then_some(g.vector_type),
        active_voxels: g.active_voxels,
        leaf_count: st.leaves,
        value_range: st.range,
        nan_voxels: st.nan,
        infinite_voxels: st.infinite,
        world_bbox: st.bbox.map(|(lo, hi)| world_box(lo, hi)),
        voxel_size: g.voxel_size,
        index_to_world: g.index_to_world,
        axis_aligned: g.linear && g.axis_aligned(),
        half_float: g.half,
        compression: g.compression(),
        metadata: g.metadata.iter().cloned().collect(),
        memory_bytes_per_active_voxel: memory
            .filter(|&(_, active)| active > 0)
            .map(|(bytes, active)| bytes as f64 / active as f64),
    }
}

/// What [`stats`] finds in a grid's leaves.
#[derive(Debug, Default, PartialEq)]
struct Stats {
    /// Leaves stored.
    leaves: u64,
    /// Range of the finite measures of active voxels.
    range: Option<[f32; 2]>,
    /// Active voxels whose measure is NaN.
    nan: u64,
    /// Active voxels whose measure is ±∞.
    infinite: u64,
    /// Index box of the active voxels.
    bbox: Option<(IVec3, IVec3)>,
}

/// Leaf count, range of `measure` over finite active voxels, NaN and
/// infinite counts, index box of active voxels.
fn stats<T>(leaves: &[Leaf<T>], measure: impl Fn(&T) -> f32) -> Stats {
    let mut s = Stats {
        leaves: leaves.len() as u64,
        ..Stats::default()
    };
    for l in leaves {
        for n in l.mask.iter_on() {
            let m = measure(&l.values[n]);
            if m.is_nan() {
                s.nan += 1;
            } else if m.is_infinite() {
                s.infinite += 1;
            } else {
                s.range = Some(s.range.map_or([m, m], |[lo, hi]| [lo.min(m), hi.max(m)]));
            }
            let ijk = l.origin + offset_to_local(n);
            s.bbox = Some(
                s.bbox
                    .map_or((ijk, ijk), |(lo, hi)| (lo.min(ijk), hi.max(ijk))),
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Mask;

    #[test]
    fn stats_cover_only_active_voxels() {
        let mut values = Box::new([0.0f32; 512]);
        values[0] = -7.0; // inactive: ignored
        values[(1 << 6) | (2 << 3) | 3] = 2.5;
        values[511] = -1.0;
        let mut mask = Mask::EMPTY;
        mask.set((1 << 6) | (2 << 3) | 3, true);
        mask.set(511, true);
        let leaf = Leaf {
            origin: IVec3::new(8, -8, 0),
            mask,
            values,
        };
        let s = stats(&[leaf], |v| *v);
        assert_eq!(s.leaves, 1);
        assert_eq!(s.range, Some([-1.0, 2.5]));
        assert_eq!((s.nan, s.infinite), (0, 0));
        assert_eq!(s.bbox, Some((IVec3::new(9, -6, 3), IVec3::new(15, -1, 7))));
    }

    #[test]
    fn nan_and_infinite_voxels_are_counted_not_hidden_in_the_range() {
        let mut values = Box::new([0.5f32; 512]);
        values[1] = f32::NAN;
        values[2] = f32::INFINITY;
        values[3] = f32::NEG_INFINITY;
        values[4] = f32::NAN;
        let mut mask = Mask::EMPTY;
        for n in 0..6 {
            mask.set(n, true);
        }
        let leaf = Leaf {
            origin: IVec3::ZERO,
            mask,
            values,
        };
        let s = stats(&[leaf], |v| *v);
        assert_eq!(s.range, Some([0.5, 0.5]));
        assert_eq!((s.nan, s.infinite), (2, 2));
        let mut all_nan = Box::new([0.0f32; 512]);
        all_nan[0] = f32::NAN;
        let mut mask = Mask::EMPTY;
        mask.set(0, true);
        let leaf = Leaf {
            origin: IVec3::ZERO,
            mask,
            values: all_nan,
        };
        let s = stats(&[leaf], |v| *v);
        assert_eq!((s.range, s.nan), (None, 1), "no finite value: no range");
    }
}
