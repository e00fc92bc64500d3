//! One quantity (density, temperature, velocity, …) stored over a
//! [`Topology`]: a contiguous `Vec` of 512-value tiles aligned with the
//! topology's slots, plus the background value that every voxel outside the
//! allocated tiles has.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut vel = Field::<Vec3>::new(&topo, Vec3::ZERO);
//! vel.fill(Vec3::X);
//! topo.insert_tiles([IVec3::X]);
//! vel.resize(&topo); // new tile starts at the background
//! assert_eq!(vel.get(&topo, IVec3::new(9, 0, 0)), Vec3::ZERO);
//! ```

use std::ops::{Add, Mul, Sub};

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::{tile_of, tile_origin, voxel_offset, Remap, Topology, TILE_VOXELS};

/// A value a field can hold.
pub trait GridValue:
    Copy
    + Send
    + Sync
    + PartialEq
    + Default
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f32, Output = Self>
    + 'static
{
    /// Every component finite.
    fn is_finite_value(&self) -> bool;
    /// Largest absolute component (for pruning and reporting).
    fn magnitude(&self) -> f32;
}

impl GridValue for f32 {
    #[inline]
    fn is_finite_value(&self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn magnitude(&self) -> f32 {
        self.abs()
    }
}

impl GridValue for Vec3 {
    #[inline]
    fn is_finite_value(&self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn magnitude(&self) -> f32 {
        self.abs().max_element()
    }
}

/// One tile's values in OpenVDB leaf order.
pub type Tile<T> = [T; TILE_VOXELS];

/// Values of one quantity over the tiles of a topology.
#[derive(Debug, Clone, PartialEq)]
pub struct Field<T: GridValue> {
    data: Vec<Tile<T>>,
    /// Value of every voxel outside the allocated tiles.
    pub background: T,
}

impl<T: GridValue> Field<T> {
    /// A field with every allocated voxel at `background`.
    pub fn new(topo: &Topology, background: T) -> Self {
        Self {
            data: vec![[background; TILE_VOXELS]; topo.len()],
            background,
        }
    }

    /// Grows (or shrinks) to the topology's tile count; new tiles hold the background.
    pub fn resize(&mut self, topo: &Topology) {
        // Grow to the exact length: a large buffer's realloc remaps its pages
        // instead of copying them, and no doubling leaves slack to trim.
        self.data
            .reserve_exact(topo.len().saturating_sub(self.data.len()));
        self.data.resize(topo.len(), [self.background; TILE_VOXELS]);
    }

    /// Gives back the capacity beyond the tiles stored (in place, no copy
    /// for a large buffer).
    pub fn shrink_to_fit(&mut self) {
        self.data.shrink_to_fit();
    }

    /// Follows a [`Topology::retain`].
    pub fn remap(&mut self, remap: &Remap) {
        let kept = remap.kept();
        for (new, &old) in kept.iter().enumerate() {
            if new != old {
                self.data[new] = self.data[old];
            }
        }
        self.data.truncate(kept.len());
    }

    /// Number of tiles stored.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// No tiles stored.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Value at a voxel (background outside the allocated tiles).
    #[inline]
    pub fn get(&self, topo: &Topology, ijk: IVec3) -> T {
        match topo.slot(tile_of(ijk)) {
            Some(s) => self.data[s][voxel_offset(ijk)],
            None => self.background,
        }
    }

    /// Sets a voxel; returns false (and changes nothing) outside the tiles.
    #[inline]
    pub fn set(&mut self, topo: &Topology, ijk: IVec3, v: T) -> bool {
        match topo.slot(tile_of(ijk)) {
            Some(s) => {
                self.data[s][voxel_offset(ijk)] = v;
                true
            }
            None => false,
        }
    }

    /// Tile data in slot order.
    pub fn tiles(&self) -> &[Tile<T>] {
        &self.data
    }

    /// Mutable tile data in slot order.
    pub fn tiles_mut(&mut self) -> &mut [Tile<T>] {
        &mut self.data
    }

    /// Parallel iterator over (tile origin in index space, tile values).
    pub fn par_tiles_mut<'a>(
        &'a mut self,
        topo: &'a Topology,
    ) -> impl IndexedParallelIterator<Item = (IVec3, &'a mut Tile<T>)> + 'a {
        debug_assert_eq!(
            self.data.len(),
            topo.len(),
            "field out of sync with topology"
        );
        topo.coords()
            .par_iter()
            .map(|&c| tile_origin(c))
            .zip(self.data.par_iter_mut())
    }

    /// This field (on `from`) copied onto `to`, a topology holding every tile
    /// of `from`; tiles only `to` has hold the background.
    pub fn copied_onto(&self, from: &Topology, to: &Topology) -> Field<T> {
        let mut out = Field::new(to, self.background);
        for (slot, &c) in from.coords().iter().enumerate() {
            if let Some(s) = to.slot(c) {
                out.data[s] = self.data[slot];
            }
        }
        out
    }

    /// Sets every allocated voxel.
    pub fn fill(&mut self, v: T) {
        self.data.par_iter_mut().for_each(|t| *t = [v; TILE_VOXELS]);
    }

    /// Bytes held by the values.
    pub fn bytes(&self) -> usize {
        self.data.capacity() * std::mem::size_of::<Tile<T>>()
    }

    /// First non-finite value, as (tile slot, leaf offset).
    pub fn find_non_finite(&self) -> Option<(usize, usize)> {
        self.data
            .par_iter()
            .enumerate()
            .filter(|(_, t)| !tile_is_finite(t))
            .filter_map(|(s, t)| first_non_finite(t).map(|o| (s, o)))
            .min()
    }

    /// Whether every value of the tile at `slot` is finite.
    #[inline]
    pub fn tile_is_finite(&self, slot: usize) -> bool {
        tile_is_finite(&self.data[slot])
    }

    /// Leaf offset of the first non-finite value of the tile at `slot`.
    #[inline]
    pub fn first_non_finite_in(&self, slot: usize) -> Option<usize> {
        first_non_finite(&self.data[slot])
    }

    /// Largest magnitude of each tile (for pruning).
    pub fn tile_magnitudes(&self) -> Vec<f32> {
        self.data
            .par_iter()
            .map(|t| t.iter().fold(0.0f32, |m, v| m.max(v.magnitude())))
            .collect()
    }
}

/// Whether every value of `t` is finite: one pass without an early exit,
/// so it vectorises (the search for the bad value runs only on a bad tile).
#[inline]
fn tile_is_finite<T: GridValue>(t: &Tile<T>) -> bool {
    t.iter().fold(true, |ok, v| ok & v.is_finite_value())
}

/// Offset of the first non-finite value of `t`.
#[inline]
fn first_non_finite<T: GridValue>(t: &Tile<T>) -> Option<usize> {
    t.iter().position(|v| !v.is_finite_value())
}

impl Field<f32> {
    /// Sum of every allocated value, in a fixed order (per-tile sums added in
    /// slot order) so the result is the same for any thread count.
    pub fn sum(&self) -> f64 {
        let per_tile: Vec<f64> = self
            .data
            .par_iter()
            .map(|t| t.iter().map(|&v| v as f64).sum::<f64>())
            .collect();
        per_tile.iter().sum()
    }

    /// Smallest and largest allocated value, if any tile exists.
    pub fn min_max(&self) -> Option<(f32, f32)> {
        self.data
            .iter()
            .flat_map(|t| t.iter())
            .fold(None, |acc, &v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn get_set_and_remap() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO, IVec3::X, IVec3::Y]);
        let mut f = Field::new(&topo, -1.0f32);
        assert!(f.set(&topo, IVec3::new(9, 0, 0), 3.0));
        assert!(!f.set(&topo, IVec3::new(0, 0, 9), 3.0));
        let r = topo.retain(|_, c| c != IVec3::ZERO);
        f.remap(&r);
        assert_eq!(f.len(), 2);
        assert_eq!(f.get(&topo, IVec3::new(9, 0, 0)), 3.0);
        assert_eq!(f.get(&topo, IVec3::new(0, 0, 0)), -1.0);
    }

    #[test]
    fn copied_onto_a_larger_topology_keeps_values_and_pads_with_background() {
        let mut small = Topology::new(Transform::new(1.0, Vec3::ZERO));
        small.insert_tiles([IVec3::X]);
        let mut f = Field::new(&small, -1.0f32);
        f.set(&small, IVec3::new(9, 1, 2), 4.0);
        let mut big = Topology::new(Transform::new(1.0, Vec3::ZERO));
        big.insert_tiles([IVec3::ZERO, IVec3::X]);
        let g = f.copied_onto(&small, &big);
        assert_eq!(g.len(), 2);
        assert_eq!(g.get(&big, IVec3::new(9, 1, 2)), 4.0);
        assert_eq!(g.get(&big, IVec3::new(1, 1, 2)), -1.0);
    }

    #[test]
    fn memory_overhead_of_one_float_field_is_within_ten_percent() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        let n = 16;
        topo.insert_tiles((0..n * n * n).map(|i| IVec3::new(i % n, (i / n) % n, i / (n * n))));
        let f = Field::new(&topo, 0.0f32);
        let per_voxel = (topo.bytes() + f.bytes()) as f64 / topo.active_voxels() as f64;
        assert!(
            (4.0..=4.4).contains(&per_voxel),
            "{per_voxel} bytes per voxel"
        );
    }

    #[test]
    fn parallel_and_serial_fill_agree() {
        let mut topo = Topology::new(Transform::new(0.5, Vec3::ZERO));
        topo.insert_tiles((0..40).map(|i| IVec3::new(i, -i, i % 3)));
        let mut a = Field::new(&topo, 0.0f32);
        let mut b = a.clone();
        let rule = |o: IVec3, n: usize| (o.x * 3 - o.y + o.z) as f32 * 0.1 + n as f32 * 1e-3;
        a.par_tiles_mut(&topo).for_each(|(o, t)| {
            for (n, v) in t.iter_mut().enumerate() {
                *v = rule(o, n);
            }
        });
        for (s, &c) in topo.coords().iter().enumerate() {
            for (n, v) in b.tiles_mut()[s].iter_mut().enumerate() {
                *v = rule(tile_origin(c), n);
            }
        }
        assert_eq!(a, b);
        assert_eq!(a.sum().to_bits(), b.sum().to_bits());
    }
}
