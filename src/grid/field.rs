//! One quantity (density, temperature, velocity, …) stored over a
//! [`Topology`]: a contiguous `Vec` of 512-value tiles aligned with the
//! topology's slots, plus the background value that every voxel outside the
//! allocated tiles has.
//!
//! A field remembers the [`Generation`] of the slot layout it was laid out
//! for; every operation that pairs it with a topology checks the topology
//! still has that layout (whole-field operations always, per-voxel
//! [`Field::get`]/[`Field::set`] in debug builds), so a field is never read
//! through another layout's slots. A mismatch is a programming error and
//! panics with both generations.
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
//! assert_eq!(vel.layout(), topo.generation());
//! ```

use std::ops::{Add, Mul, Sub};

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::topology::Generation;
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
#[derive(Debug, Clone)]
pub struct Field<T: GridValue> {
    data: Vec<Tile<T>>,
    /// Value of every voxel outside the allocated tiles.
    pub background: T,
    /// Generation of the slot layout `data` follows.
    layout: Generation,
}

/// Equal values and background, whatever topology each lies on (a field
/// and its copy on a clone or a rebuilt topology compare equal).
impl<T: GridValue> PartialEq for Field<T> {
    fn eq(&self, other: &Self) -> bool {
        self.data == other.data && self.background == other.background
    }
}

/// A field met a topology whose slots it was not laid out for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("field laid out for topology generation {field} used with generation {topo}")]
pub struct LayoutMismatch {
    /// The generation the field was laid out for.
    pub field: Generation,
    /// The topology's generation.
    pub topo: Generation,
}

impl LayoutMismatch {
    /// The mismatch of a field laid out for `field` with a topology of
    /// generation `topo`, if they differ.
    pub fn of(field: Generation, topo: Generation) -> Option<Self> {
        (field != topo).then_some(Self { field, topo })
    }
}

/// Panics: a field laid out for generation `field` met a topology of
/// generation `topo` (out of line: the checks inline to one compare).
#[cold]
#[inline(never)]
#[track_caller]
fn layout_mismatch(field: Generation, topo: Generation, what: &str) -> ! {
    panic!("{}{what}", LayoutMismatch { field, topo })
}

impl<T: GridValue> Field<T> {
    /// A field with every allocated voxel at `background`.
    pub fn new(topo: &Topology, background: T) -> Self {
        Self {
            data: vec![[background; TILE_VOXELS]; topo.len()],
            background,
            layout: topo.generation(),
        }
    }

    /// Generation of the topology layout this field is laid out for.
    #[inline]
    pub fn layout(&self) -> Generation {
        self.layout
    }

    /// Panics unless this field is laid out for `topo`'s current slots.
    #[inline]
    #[track_caller]
    pub fn assert_on(&self, topo: &Topology) {
        if self.layout != topo.generation() {
            layout_mismatch(self.layout, topo.generation(), "");
        }
    }

    /// [`assert_on`](Self::assert_on) in debug builds only (per-voxel paths).
    #[inline(always)]
    #[track_caller]
    fn debug_assert_on(&self, topo: &Topology) {
        if cfg!(debug_assertions) {
            self.assert_on(topo);
        }
    }

    /// Grows to the topology's tile count after tiles were appended to it;
    /// new tiles hold the background. Panics unless `topo` only appended
    /// tiles since this field's layout ([`Topology::extends`]): after a
    /// removal the field must follow by [`remap`](Self::remap).
    #[track_caller]
    pub fn resize(&mut self, topo: &Topology) {
        if !topo.extends(self.layout) {
            layout_mismatch(
                self.layout,
                topo.generation(),
                " (resize: not an append of the field's layout)",
            );
        }
        self.grow_to(topo);
    }

    /// Lays this buffer out for `topo` whatever layout it had, keeping its
    /// memory: the values are left over from its earlier use, so only a
    /// scratch field whose values are written before they are read may
    /// be reused this way. New tiles hold the background.
    pub fn reuse_for(&mut self, topo: &Topology) {
        self.grow_to(topo);
    }

    fn grow_to(&mut self, topo: &Topology) {
        // Grow to the exact length: a large buffer's realloc remaps its pages
        // instead of copying them, and no doubling leaves slack to trim.
        self.data
            .reserve_exact(topo.len().saturating_sub(self.data.len()));
        self.data.resize(topo.len(), [self.background; TILE_VOXELS]);
        self.layout = topo.generation();
    }

    /// Gives back the capacity beyond the tiles stored (in place, no copy
    /// for a large buffer).
    pub fn shrink_to_fit(&mut self) {
        self.data.shrink_to_fit();
    }

    /// Follows a [`Topology::retain`]; panics unless this field was laid
    /// out for the topology before it.
    #[track_caller]
    pub fn remap(&mut self, remap: &Remap) {
        if self.layout != remap.before() {
            layout_mismatch(self.layout, remap.before(), " (remap)");
        }
        self.layout = remap.after();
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
    #[track_caller]
    pub fn get(&self, topo: &Topology, ijk: IVec3) -> T {
        self.debug_assert_on(topo);
        match topo.slot(tile_of(ijk)) {
            Some(s) => self.data[s][voxel_offset(ijk)],
            None => self.background,
        }
    }

    /// Sets a voxel; returns false (and changes nothing) outside the tiles.
    #[inline]
    #[track_caller]
    pub fn set(&mut self, topo: &Topology, ijk: IVec3, v: T) -> bool {
        self.debug_assert_on(topo);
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
    #[track_caller]
    pub fn par_tiles_mut<'a>(
        &'a mut self,
        topo: &'a Topology,
    ) -> impl IndexedParallelIterator<Item = (IVec3, &'a mut Tile<T>)> + 'a {
        self.assert_on(topo);
        topo.coords()
            .par_iter()
            .map(|&c| tile_origin(c))
            .zip(self.data.par_iter_mut())
    }

    /// This field (on `from`) copied onto `to`, a topology holding every tile
    /// of `from`; tiles only `to` has hold the background.
    #[track_caller]
    pub fn copied_onto(&self, from: &Topology, to: &Topology) -> Field<T> {
        self.assert_on(from);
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

    fn line(n: i32) -> Topology {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles((0..n).map(|x| IVec3::new(x, 0, 0)));
        topo
    }

    #[test]
    #[cfg(debug_assertions)] // `get` checks in debug builds only
    #[should_panic(expected = "field laid out for topology generation")]
    fn a_voxel_read_through_another_topology_panics() {
        let (a, b) = (line(2), line(2)); // the same tiles, but not the same topology
        let f = Field::new(&a, 1.0f32);
        f.get(&b, IVec3::ZERO);
    }

    #[test]
    #[should_panic(expected = "field laid out for topology generation")]
    fn a_field_read_through_another_topology_panics() {
        let (a, b) = (line(2), line(2));
        let f = Field::new(&a, 1.0f32);
        crate::grid::Accessor::new(&b, &f);
    }

    #[test]
    fn a_field_survives_insert_and_resize_then_retain_and_remap() {
        let mut topo = line(2);
        let mut f = Field::new(&topo, -1.0f32);
        f.set(&topo, IVec3::new(9, 0, 0), 2.0);
        // Two appends before the field follows: its slots are still a prefix.
        topo.insert_tiles([IVec3::new(5, 0, 0)]);
        topo.insert_tiles([IVec3::new(-3, 0, 0)]);
        f.resize(&topo);
        assert_eq!(f.layout(), topo.generation());
        assert!(f.set(&topo, IVec3::new(-20, 0, 0), 3.0));
        let r = topo.retain(|_, c| c.x != 0);
        f.remap(&r);
        assert_eq!((f.len(), f.layout()), (3, topo.generation()));
        assert_eq!(f.get(&topo, IVec3::new(9, 0, 0)), 2.0);
        assert_eq!(f.get(&topo, IVec3::new(-20, 0, 0)), 3.0);
        assert_eq!(f.get(&topo, IVec3::new(1, 0, 0)), -1.0); // retired: background
        f.par_tiles_mut(&topo).for_each(|(_, t)| t[0] += 1.0);
    }

    #[test]
    fn a_clone_of_the_topology_accepts_the_others_fields() {
        let topo = line(3);
        let copy = topo.clone();
        let mut f = Field::new(&copy, 0.0f32);
        f.set(&topo, IVec3::new(17, 0, 0), 1.0);
        f.par_tiles_mut(&topo).for_each(|(_, t)| t[1] = 2.0);
        assert_eq!(
            crate::grid::Accessor::new(&topo, &f).get(IVec3::new(17, 0, 0)),
            1.0
        );
        // Compared by values: the same field on a rebuilt topology is equal.
        let g = f.copied_onto(&topo, &line(3));
        assert_ne!(g.layout(), f.layout());
        assert_eq!(f, g);
    }

    #[test]
    #[should_panic(expected = "field laid out for topology generation")]
    fn par_tiles_mut_refuses_a_field_not_resized_after_an_insert() {
        let mut topo = line(1);
        let mut f = Field::new(&topo, 0.0f32);
        topo.insert_tiles([IVec3::X]);
        f.par_tiles_mut(&topo).for_each(|(_, t)| t[0] = 1.0);
    }

    #[test]
    #[should_panic(expected = "not an append of the field's layout")]
    fn resize_refuses_a_field_from_before_a_removal() {
        let mut topo = line(3);
        let mut f = Field::new(&topo, 0.0f32);
        topo.retain(|s, _| s != 0);
        topo.insert_tiles([IVec3::new(7, 0, 0)]);
        f.resize(&topo); // slot 0 moved: the old tiles would sit in the wrong slots
    }

    #[test]
    #[should_panic(expected = "(remap)")]
    fn remap_refuses_a_field_of_another_topology() {
        let (mut a, b) = (line(3), line(3));
        let mut f = Field::new(&b, 0.0f32);
        let r = a.retain(|s, _| s != 1);
        f.remap(&r);
    }

    #[test]
    #[should_panic(expected = "field laid out for topology generation")]
    fn copied_onto_refuses_a_field_not_on_from() {
        let (a, b) = (line(1), line(2));
        Field::new(&a, 0.0f32).copied_onto(&b, &b);
    }

    #[test]
    fn a_reused_buffer_takes_any_layout() {
        let mut topo = line(3);
        let mut scratch = Field::new(&topo, 0.0f32);
        topo.retain(|s, _| s != 0);
        topo.insert_tiles([IVec3::new(9, 0, 0)]);
        scratch.reuse_for(&topo);
        assert_eq!((scratch.len(), scratch.layout()), (3, topo.generation()));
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
