//! Which tiles exist: tile coordinates in slot order, a `hashbrown` map from
//! coordinate to slot, and a per-tile active mask.
//!
//! Slots are dense (0..len) so fields can store tile data contiguously. New
//! tiles are appended in sorted coordinate order, and removal keeps the
//! order of the survivors, so the layout never depends on thread count.
//!
//! Each slot layout has a [`Generation`]: a fresh one from a global counter
//! when the topology is made and whenever tiles are added or removed (not
//! when only an active mask changes; a clone keeps it). A [`super::Field`]
//! remembers the generation it was laid out for, and the operations that
//! pair a field with a topology check the two agree, so a field can never
//! be read through another layout's slots. Appending keeps every old slot
//! where it was, so the topology also keeps the generations its appends
//! passed through since the last removal ([`Topology::extends`]): a field
//! on one of them may still grow with [`super::Field::resize`].
//!
//! ```
//! use firehair::grid::{Topology, Transform};
//! use glam::{IVec3, Vec3};
//! let mut t = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! let empty = t.generation();
//! assert_eq!(t.insert_tiles([IVec3::new(1, 0, 0), IVec3::ZERO, IVec3::ZERO]), 2);
//! assert_eq!(t.slot(IVec3::ZERO), Some(0)); // sorted before (1, 0, 0)
//! assert!(t.generation() != empty && t.extends(empty)); // an append
//! let remap = t.retain(|_, c| c.x == 1);
//! assert_eq!((t.len(), remap.kept()), (1, &[1][..]));
//! assert!(!t.extends(empty)); // slot 1 moved to 0
//! assert_eq!(t.clone().generation(), t.generation()); // the same slots
//! ```

use std::sync::atomic::{AtomicU64, Ordering};

use glam::{IVec3, Vec3};
use hashbrown::HashMap;

use super::{tile_origin, Mask, Transform, TILE_DIM, TILE_VOXELS};

/// The identity of one slot layout of a [`Topology`]: equal generations
/// mean the same tiles in the same slots.
pub type Generation = u64;

/// Generations handed out so far (0 is never one).
static GENERATIONS: AtomicU64 = AtomicU64::new(0);

/// A generation no topology has had yet.
fn fresh_generation() -> Generation {
    GENERATIONS.fetch_add(1, Ordering::Relaxed) + 1
}

/// How many earlier generations a topology remembers reaching by appends.
const EXTENDED_KEPT: usize = 64;

/// The set of allocated tiles of a sparse grid.
#[derive(Debug, Clone)]
pub struct Topology {
    /// World ↔ index transform shared by every field on this topology.
    pub transform: Transform,
    index: HashMap<IVec3, u32>,
    coords: Vec<IVec3>,
    masks: Vec<Mask>,
    generation: Generation,
    /// Earlier generations whose slots are a prefix of the current ones
    /// (reached by appends since the last removal), oldest first, at most
    /// [`EXTENDED_KEPT`].
    extended: Vec<Generation>,
}

/// How slots moved when tiles were removed: `kept()[new] = old`.
/// Apply it to every field on the topology with [`super::Field::remap`].
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    kept: Vec<usize>,
    before: Generation,
    after: Generation,
}

impl Remap {
    /// Old slot of each new slot.
    pub fn kept(&self) -> &[usize] {
        &self.kept
    }

    /// Generation of the topology before the removal (the fields to remap are on it).
    pub fn before(&self) -> Generation {
        self.before
    }

    /// Generation of the topology after the removal (the remapped fields are on it).
    pub fn after(&self) -> Generation {
        self.after
    }
}

impl Topology {
    /// An empty topology.
    pub fn new(transform: Transform) -> Self {
        Self {
            transform,
            index: HashMap::new(),
            coords: Vec::new(),
            masks: Vec::new(),
            generation: fresh_generation(),
            extended: Vec::new(),
        }
    }

    /// The generation of the current slot layout.
    #[inline]
    pub fn generation(&self) -> Generation {
        self.generation
    }

    /// Whether a field laid out for generation `g` can follow this
    /// topology by [`super::Field::resize`]: `g` is the current generation
    /// or one that appends (no removal since) turned into it.
    pub fn extends(&self, g: Generation) -> bool {
        g == self.generation || self.extended.contains(&g)
    }

    /// Marks an append: the old layout is a prefix of the new one.
    fn appended(&mut self) {
        if self.extended.len() == EXTENDED_KEPT {
            self.extended.remove(0);
        }
        self.extended.push(self.generation);
        self.generation = fresh_generation();
    }

    /// Number of tiles.
    pub fn len(&self) -> usize {
        self.coords.len()
    }

    /// No tiles.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// Slot of a tile coordinate.
    #[inline]
    pub fn slot(&self, tile: IVec3) -> Option<usize> {
        self.index.get(&tile).map(|&s| s as usize)
    }

    /// Tile coordinates in slot order.
    pub fn coords(&self) -> &[IVec3] {
        &self.coords
    }

    /// Active masks in slot order.
    pub fn masks(&self) -> &[Mask] {
        &self.masks
    }

    /// Mutable active mask of one slot (the slots stay: same generation).
    pub fn mask_mut(&mut self, slot: usize) -> &mut Mask {
        &mut self.masks[slot]
    }

    /// Adds tiles (fully active); returns how many were new. Fields on this
    /// topology must then be grown with [`super::Field::resize`].
    pub fn insert_tiles(&mut self, tiles: impl IntoIterator<Item = IVec3>) -> usize {
        self.insert_tiles_masked(tiles.into_iter().map(|t| (t, Mask::FULL)))
    }

    /// Adds tiles with given masks; an existing tile gets the union of masks.
    /// Returns how many tiles were new.
    pub fn insert_tiles_masked(&mut self, tiles: impl IntoIterator<Item = (IVec3, Mask)>) -> usize {
        let mut fresh: Vec<(IVec3, Mask)> = Vec::new();
        for (t, m) in tiles {
            match self.index.get(&t) {
                Some(&s) => {
                    let s = s as usize;
                    self.masks[s] = self.masks[s].union(&m);
                }
                None => fresh.push((t, m)),
            }
        }
        fresh.sort_by_key(|a| a.0.to_array());
        let before = self.coords.len();
        for (t, m) in fresh {
            match self.index.get(&t) {
                Some(&s) => {
                    let s = s as usize;
                    self.masks[s] = self.masks[s].union(&m);
                }
                None => {
                    self.index.insert(t, self.coords.len() as u32);
                    self.coords.push(t);
                    self.masks.push(m);
                }
            }
        }
        let added = self.coords.len() - before;
        if added > 0 {
            self.appended();
        }
        added
    }

    /// Keeps the tiles for which `keep(slot, coord)` is true, in order.
    /// Removing any is a new generation, and no earlier one extends to it.
    pub fn retain(&mut self, mut keep: impl FnMut(usize, IVec3) -> bool) -> Remap {
        let kept: Vec<usize> = (0..self.coords.len())
            .filter(|&s| keep(s, self.coords[s]))
            .collect();
        let before = self.generation;
        if kept.len() < self.coords.len() {
            self.generation = fresh_generation();
            self.extended.clear();
        }
        self.coords = kept.iter().map(|&s| self.coords[s]).collect();
        self.masks = kept.iter().map(|&s| self.masks[s]).collect();
        self.index.clear();
        for (s, &c) in self.coords.iter().enumerate() {
            self.index.insert(c, s as u32);
        }
        Remap {
            kept,
            before,
            after: self.generation,
        }
    }

    /// Adds every tile of `other` (union of topologies; masks are OR-ed).
    pub fn union(&mut self, other: &Topology) -> usize {
        self.insert_tiles_masked(
            other
                .coords
                .iter()
                .copied()
                .zip(other.masks.iter().copied()),
        )
    }

    /// Number of active voxels.
    pub fn active_voxels(&self) -> u64 {
        self.masks.iter().map(|m| m.count() as u64).sum()
    }

    /// Voxels allocated (tiles × 512).
    pub fn allocated_voxels(&self) -> u64 {
        (self.coords.len() * TILE_VOXELS) as u64
    }

    /// Bytes held by the topology itself (coordinates, masks, hash map).
    pub fn bytes(&self) -> usize {
        let entry = std::mem::size_of::<(IVec3, u32)>() + 1; // key, value, control byte
        self.coords.capacity() * std::mem::size_of::<IVec3>()
            + self.masks.capacity() * std::mem::size_of::<Mask>()
            + self.index.capacity() * entry
    }

    /// Index-space bounding box of the allocated tiles (min voxel, max voxel), if any.
    pub fn index_bbox(&self) -> Option<(IVec3, IVec3)> {
        let mut it = self.coords.iter();
        let first = *it.next()?;
        let (lo, hi) = it.fold((first, first), |(lo, hi), &c| (lo.min(c), hi.max(c)));
        Some((
            tile_origin(lo),
            tile_origin(hi) + IVec3::splat(TILE_DIM - 1),
        ))
    }

    /// World-space bounding box of the allocated tiles (voxel centres), if any.
    pub fn world_bbox(&self) -> Option<(Vec3, Vec3)> {
        let (lo, hi) = self.index_bbox()?;
        Some((
            self.transform.index_to_world(lo),
            self.transform.index_to_world(hi),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topo() -> Topology {
        Topology::new(Transform::new(1.0, Vec3::ZERO))
    }

    #[test]
    fn insert_is_sorted_and_deduplicated() {
        let mut t = topo();
        t.insert_tiles([
            IVec3::new(2, 0, 0),
            IVec3::new(-1, 0, 0),
            IVec3::new(2, 0, 0),
        ]);
        assert_eq!(t.coords(), &[IVec3::new(-1, 0, 0), IVec3::new(2, 0, 0)]);
        assert_eq!(t.active_voxels(), 1024);
        assert_eq!(
            t.index_bbox(),
            Some((IVec3::new(-8, 0, 0), IVec3::new(23, 7, 7)))
        );
    }

    #[test]
    fn union_ors_masks() {
        let mut a = topo();
        let mut m = Mask::EMPTY;
        m.set(0, true);
        a.insert_tiles_masked([(IVec3::ZERO, m)]);
        let mut b = topo();
        let mut m2 = Mask::EMPTY;
        m2.set(1, true);
        b.insert_tiles_masked([(IVec3::ZERO, m2), (IVec3::X, Mask::FULL)]);
        assert_eq!(a.union(&b), 1);
        assert_eq!(a.masks()[0].count(), 2);
        assert_eq!(a.active_voxels(), 514);
    }

    #[test]
    fn the_generation_follows_the_slot_layout() {
        let mut t = topo();
        let g0 = t.generation();
        assert_ne!(
            Topology::new(t.transform).generation(),
            g0,
            "fresh per topology"
        );
        t.insert_tiles([IVec3::ZERO, IVec3::X]);
        let g1 = t.generation();
        assert_ne!(g1, g0);
        // Nothing new, or only masks: the same slots, the same generation.
        assert_eq!(t.insert_tiles([IVec3::ZERO]), 0);
        t.insert_tiles_masked([(IVec3::X, Mask::EMPTY)]);
        t.mask_mut(0).set(3, false);
        assert_eq!(t.generation(), g1);
        assert_eq!(t.clone().generation(), g1);
        // Appends extend every generation since the last removal.
        t.union(&{
            let mut u = topo();
            u.insert_tiles([IVec3::Y]);
            u
        });
        let g2 = t.generation();
        assert!(g2 != g1 && t.extends(g0) && t.extends(g1) && t.extends(g2));
        // Keeping every tile changes nothing; removing one starts afresh.
        let r = t.retain(|_, _| true);
        assert_eq!((r.before(), r.after(), t.generation()), (g2, g2, g2));
        let r = t.retain(|_, c| c != IVec3::ZERO);
        assert_eq!(r.before(), g2);
        assert!(r.after() != g2 && r.after() == t.generation());
        assert!(!t.extends(g2) && !t.extends(g1) && t.extends(t.generation()));
    }

    #[test]
    fn only_the_last_64_appended_generations_are_kept() {
        let mut t = topo();
        let first = t.generation();
        t.insert_tiles([IVec3::ZERO]);
        let second = t.generation();
        for x in 1..=64 {
            t.insert_tiles([IVec3::new(x, 0, 0)]);
        }
        assert!(!t.extends(first) && t.extends(second));
        assert_eq!(t.extended.len(), EXTENDED_KEPT);
    }

    #[test]
    fn retain_keeps_order_and_reindexes() {
        let mut t = topo();
        t.insert_tiles((0..5).map(|x| IVec3::new(x, 0, 0)));
        let r = t.retain(|s, _| s % 2 == 0);
        assert_eq!(r.kept(), &[0, 2, 4]);
        assert_eq!(t.slot(IVec3::new(4, 0, 0)), Some(2));
        assert_eq!(t.slot(IVec3::new(1, 0, 0)), None);
    }
}
