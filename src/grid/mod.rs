//! Storage of the sparse tiled grid: only the 8×8×8 tiles around the strands
//! and the fire exist in memory.
//!
//! A [`Topology`] owns the tile coordinates (found through a `hashbrown`
//! map) and a per-tile active mask; any number of [`Field`]s share one
//! topology, so a stage walks the tiles once for density, temperature, fuel,
//! flame and velocity together. Tile data is contiguous (`Vec<[T; 512]>`) in
//! OpenVDB's leaf layout, so stages run over tiles in parallel with rayon and
//! the cache writer hands whole leaves to OpenVDB.
//!
//! Per-tile parallel loops over fields live in [`par`], the face directions
//! and face-neighbour slots of tiles in [`neighbours`], padded copies of a
//! tile with its halo in [`block`].
//!
//! Algorithms over this storage (activation, dilation, pruning, sampling)
//! live in [`crate::tools`], one per file.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use glam::IVec3;
//! let mut topo = Topology::new(Transform::new(0.1, glam::Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut density = Field::<f32>::new(&topo, 0.0);
//! density.set(&topo, IVec3::new(1, 2, 3), 0.5);
//! assert_eq!(density.get(&topo, IVec3::new(1, 2, 3)), 0.5);
//! assert_eq!(density.get(&topo, IVec3::new(100, 0, 0)), 0.0); // background
//! ```

pub mod accessor;
pub mod block;
pub mod field;
pub mod mask;
pub mod neighbours;
pub mod par;
pub mod round;
pub mod topology;
pub mod transform;

pub use accessor::Accessor;
pub use field::{Field, GridValue, LayoutMismatch};
pub use mask::Mask;
pub use topology::{Generation, Remap, Topology};
pub use transform::Transform;

use glam::IVec3;

/// Voxels along one edge of a tile (an OpenVDB leaf node).
pub const TILE_DIM: i32 = 8;
/// log2 of [`TILE_DIM`].
pub const TILE_LOG2: i32 = 3;
/// Voxels in one tile.
pub const TILE_VOXELS: usize = 512;

/// Tile coordinate holding a voxel (floor division by 8).
#[inline]
pub fn tile_of(ijk: IVec3) -> IVec3 {
    IVec3::new(ijk.x >> TILE_LOG2, ijk.y >> TILE_LOG2, ijk.z >> TILE_LOG2)
}

/// Offset of a voxel inside its tile in OpenVDB's leaf order
/// `(x & 7) << 6 | (y & 7) << 3 | (z & 7)`.
#[inline]
pub fn voxel_offset(ijk: IVec3) -> usize {
    (((ijk.x & 7) << 6) | ((ijk.y & 7) << 3) | (ijk.z & 7)) as usize
}

/// Local (0..8) coordinate of a leaf-order offset.
#[inline]
pub fn offset_to_local(offset: usize) -> IVec3 {
    let o = offset as i32;
    IVec3::new(o >> 6, (o >> 3) & 7, o & 7)
}

/// Index-space origin (minimum voxel) of a tile.
#[inline]
pub fn tile_origin(tile: IVec3) -> IVec3 {
    tile * TILE_DIM
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_math_handles_negative_coordinates() {
        assert_eq!(tile_of(IVec3::new(-1, 0, 8)), IVec3::new(-1, 0, 1));
        assert_eq!(voxel_offset(IVec3::new(-1, 0, 0)), 7 << 6);
        assert_eq!(voxel_offset(IVec3::new(1, 2, 3)), 64 + 16 + 3);
        for o in [0, 1, 77, 511] {
            assert_eq!(voxel_offset(offset_to_local(o)), o);
        }
    }
}
