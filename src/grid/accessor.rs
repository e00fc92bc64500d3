//! Read access that remembers the last tile it visited, so neighbourhood
//! stencils and trilinear sampling skip most hash lookups.
//!
//! ```
//! use firehair::grid::{Accessor, Field, Topology, Transform};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut f = Field::new(&topo, 0.0f32);
//! f.fill(2.0);
//! let mut acc = Accessor::new(&topo, &f);
//! assert_eq!(acc.get(IVec3::new(3, 3, 3)), 2.0);
//! assert_eq!(acc.get(IVec3::new(-3, 3, 3)), 0.0);
//! ```

use glam::IVec3;

use super::{tile_of, voxel_offset, Field, GridValue, Topology};

/// Cached read access to one field.
pub struct Accessor<'a, T: GridValue> {
    topo: &'a Topology,
    field: &'a Field<T>,
    last_tile: IVec3,
    last_slot: Option<usize>,
}

impl<'a, T: GridValue> Accessor<'a, T> {
    /// An accessor with an empty cache; panics unless `field` is laid out
    /// for `topo` ([`Field::assert_on`]).
    #[track_caller]
    pub fn new(topo: &'a Topology, field: &'a Field<T>) -> Self {
        field.assert_on(topo);
        let last_tile = IVec3::splat(i32::MIN);
        Self {
            topo,
            field,
            last_tile,
            last_slot: None,
        }
    }

    /// The topology read through.
    pub fn topology(&self) -> &'a Topology {
        self.topo
    }

    /// Value at a voxel (background outside the tiles).
    #[inline]
    pub fn get(&mut self, ijk: IVec3) -> T {
        let tile = tile_of(ijk);
        if tile != self.last_tile {
            self.last_tile = tile;
            self.last_slot = self.topo.slot(tile);
        }
        match self.last_slot {
            Some(s) => self.field.tiles()[s][voxel_offset(ijk)],
            None => self.field.background,
        }
    }

    /// Whether the voxel lies in an allocated tile.
    #[inline]
    pub fn is_allocated(&mut self, ijk: IVec3) -> bool {
        let tile = tile_of(ijk);
        if tile != self.last_tile {
            self.last_tile = tile;
            self.last_slot = self.topo.slot(tile);
        }
        self.last_slot.is_some()
    }
}
