//! A padded copy of one tile: its 8³ voxels plus a halo of [`HALO`] voxels
//! on every side, gathered from the 26 neighbour tiles with one slot lookup
//! each (background where a neighbour is missing). Stencils then read plain
//! array entries instead of looking up a tile per voxel, and every value is
//! read once per tile rather than once per stencil that touches it.
//!
//! The face-padded blocks of [`gather_faces`] are the narrow kind the
//! 7-point pressure stencils need: an M³ block (a tile, M = 8, or a coarse
//! level held inside the tiles, M = 4 or 2) plus one layer from each of its
//! six face neighbours, computed on the fly by a [`RowSource`] (so a fused
//! update such as z + βd is formed while copying).
//!
//! ```
//! use firehair::grid::block::{Block, TileRing};
//! use firehair::grid::{Field, Topology, Transform};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO, IVec3::X]);
//! let mut f = Field::new(&topo, 0.0f32);
//! f.set(&topo, IVec3::new(8, 3, 4), 2.0); // first voxel of the +x tile
//! let ring = TileRing::new(&topo, IVec3::ZERO);
//! let b = Block::gather(&ring, &f);
//! assert_eq!(b.get(IVec3::new(8, 3, 4)), 2.0); // local coordinates of tile 0
//! assert_eq!(b.get(IVec3::new(-1, 0, 0)), 0.0); // missing tile: background
//! ```

use glam::IVec3;

use crate::grid::{tile_of, Field, GridValue, Topology};

/// Halo width, voxels.
pub const HALO: i32 = 2;
/// Edge of a padded block, voxels.
pub const EDGE: usize = 8 + 2 * HALO as usize;
/// Entries of a padded block.
pub const BLOCK_LEN: usize = EDGE * EDGE * EDGE;

/// Index of local coordinate `l` (each axis in −HALO..8+HALO) in a block.
#[inline]
pub fn block_index(l: IVec3) -> usize {
    let p = l + IVec3::splat(HALO);
    (p.x as usize * EDGE + p.y as usize) * EDGE + p.z as usize
}

/// The slots of the 3×3×3 tiles around one tile, looked up once.
#[derive(Debug, Clone, Copy)]
pub struct TileRing<'a> {
    topo: &'a Topology,
    centre: IVec3,
    slots: [u32; 27],
}

impl<'a> TileRing<'a> {
    /// The ring around tile coordinate `centre`.
    pub fn new(topo: &'a Topology, centre: IVec3) -> Self {
        let mut slots = [u32::MAX; 27];
        for (n, s) in slots.iter_mut().enumerate() {
            let d = IVec3::new(n as i32 / 9, (n as i32 / 3) % 3, n as i32 % 3) - IVec3::ONE;
            *s = topo.slot(centre + d).map_or(u32::MAX, |s| s as u32);
        }
        Self {
            topo,
            centre,
            slots,
        }
    }

    /// Slot of the tile at offset `d` (each axis −1..=1) from the centre.
    #[inline(always)]
    pub fn neighbour(&self, d: IVec3) -> Option<usize> {
        let s = self.slots[((d.x + 1) * 9 + (d.y + 1) * 3 + d.z + 1) as usize];
        (s != u32::MAX).then_some(s as usize)
    }

    /// Slot of the tile holding voxel `ijk` (index space), if allocated;
    /// beyond the ring it falls back to the hash map.
    #[inline(always)]
    pub fn slot(&self, ijk: IVec3) -> Option<usize> {
        let d = tile_of(ijk) - self.centre;
        if d.abs().max_element() <= 1 {
            self.neighbour(d)
        } else {
            self.topo.slot(tile_of(ijk))
        }
    }

    /// Slots (`u32::MAX`: missing) of the tiles holding the eight corners
    /// of the cell with lower corner `b`, in (x, y, z) bit order.
    #[inline(always)]
    pub fn corner_slots(&self, b: IVec3) -> [u32; 8] {
        let d = tile_of(b) - self.centre;
        // 1 on each axis where the cell crosses into the next tile.
        let up = IVec3::new(
            ((b.x & 7) == 7) as i32,
            ((b.y & 7) == 7) as i32,
            ((b.z & 7) == 7) as i32,
        );
        let far = d + up;
        let mut out = [u32::MAX; 8];
        if d.min_element() >= -1 && far.max_element() <= 1 {
            for (n, o) in out.iter_mut().enumerate() {
                let c = IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1);
                let t = d + (c & up);
                *o = self.slots[((t.x + 1) * 9 + (t.y + 1) * 3 + t.z + 1) as usize];
            }
        } else {
            for (n, o) in out.iter_mut().enumerate() {
                let c = IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1);
                *o = self
                    .topo
                    .slot(tile_of(b + c))
                    .map_or(u32::MAX, |s| s as u32);
            }
        }
        out
    }
}

/// A padded copy of one tile of a field.
#[derive(Clone)]
pub struct Block<T: GridValue> {
    data: Box<[T; BLOCK_LEN]>,
}

/// Copies `N` values of `tile` from leaf offset `from` into `row`, or the
/// background where the tile is missing (`N` constant: no memcpy call).
#[inline(always)]
fn segment<T: GridValue, const N: usize>(
    row: &mut [T],
    tile: Option<&[T; 512]>,
    from: usize,
    background: T,
) {
    let row: &mut [T; N] = (&mut row[..N]).try_into().expect("segment length");
    match tile {
        Some(t) => {
            let src: &[T; N] = t[from..from + N].try_into().expect("segment length");
            *row = *src;
        }
        None => *row = [background; N],
    }
}

impl<T: GridValue> Block<T> {
    /// A block holding `v` everywhere, to be [`refill`](Self::refill)ed.
    pub fn filled(v: T) -> Self {
        // Built on the heap: `Box::new([v; N])` would copy it from the stack.
        let data = vec![v; BLOCK_LEN].into_boxed_slice();
        Self {
            data: data
                .try_into()
                .unwrap_or_else(|_| unreachable!("block length")),
        }
    }

    /// Copies the centre tile of `ring` and its halo from `f`.
    #[track_caller]
    pub fn gather(ring: &TileRing<'_>, f: &Field<T>) -> Self {
        let mut b = Self::filled(f.background);
        b.refill(ring, f);
        b
    }

    /// Overwrites this block with the centre tile of `ring` of `f`; panics
    /// unless `f` is laid out for the ring's topology.
    #[track_caller]
    pub fn refill(&mut self, ring: &TileRing<'_>, f: &Field<T>) {
        f.assert_on(ring.topo);
        const H: usize = HALO as usize;
        let tiles = f.tiles();
        let bg = f.background;
        // The three tiles along z of each of the 3×3 (x, y) ring columns,
        // looked up once per block rather than once per row.
        let cols: [[Option<&[T; 512]>; 3]; 9] = std::array::from_fn(|c| {
            std::array::from_fn(|z| {
                let s = ring.slots[c * 3 + z];
                (s != u32::MAX).then(|| &tiles[s as usize])
            })
        });
        for (x, plane) in self.data.chunks_exact_mut(EDGE * EDGE).enumerate() {
            let (tx, lx) = SPLIT[x];
            for (y, row) in plane.chunks_exact_mut(EDGE).enumerate() {
                let (ty, ly) = SPLIT[y];
                let [lo, mid, hi] = cols[tx * 3 + ty];
                let from = (lx << 6) | (ly << 3);
                segment::<T, H>(row, lo, from + 8 - H, bg);
                segment::<T, 8>(&mut row[H..], mid, from, bg);
                segment::<T, H>(&mut row[H + 8..], hi, from, bg);
            }
        }
    }

    /// All entries, in [`block_index`] order.
    #[inline]
    pub fn values(&self) -> &[T; BLOCK_LEN] {
        &self.data
    }

    /// All entries, writable, in [`block_index`] order.
    #[inline]
    pub fn values_mut(&mut self) -> &mut [T; BLOCK_LEN] {
        &mut self.data
    }

    /// Value at local coordinate `l` (each axis in −HALO..8+HALO).
    #[inline]
    pub fn get(&self, l: IVec3) -> T {
        self.data[block_index(l)]
    }

    /// Value at a block index.
    #[inline]
    pub fn at(&self, index: usize) -> T {
        self.data[index]
    }

    /// Mean of the voxel at block index `i` and its neighbour along −eₐ:
    /// a cell-centred field at the MAC face `i − ½eₐ`.
    #[inline]
    pub fn face(&self, i: usize, a: usize) -> T {
        (self.data[i] + self.data[i - STRIDE[a]]) * 0.5
    }
}

/// Block-index stride of one step along each axis.
pub const STRIDE: [usize; 3] = [EDGE * EDGE, EDGE, 1];

/// Block coordinate along one axis → (ring offset 0..3, coordinate in that tile).
pub const SPLIT: [(usize, usize); EDGE] = {
    let mut out = [(0, 0); EDGE];
    let mut c = 0;
    while c < EDGE {
        let l = c as i32 - HALO;
        out[c] = (((l >> 3) + 1) as usize, (l & 7) as usize);
        c += 1;
    }
    out
};

/// [`block_index`] of each leaf offset of the centre tile (a table: the
/// per-voxel loops then do one load instead of the index arithmetic).
pub const LEAF_BLOCK_INDEX: [u16; 512] = {
    let mut out = [0u16; 512];
    let mut n = 0;
    while n < 512 {
        let (x, y, z) = (n >> 6, (n >> 3) & 7, n & 7);
        let h = HALO as usize;
        out[n] = (((x + h) * EDGE + y + h) * EDGE + z + h) as u16;
        n += 1;
    }
    out
};

/// Entries of the largest face-padded block, (8 + 2)³.
pub const FACE_BLOCK_LEN: usize = 1000;

/// Index of cell (i, j, k) (each axis 0..M+2; the block's own cells are
/// 1..=M) in a face-padded block of edge M.
#[inline(always)]
pub const fn face_index<const M: usize>(i: usize, j: usize, k: usize) -> usize {
    (i * (M + 2) + j) * (M + 2) + k
}

/// The values [`gather_faces`] copies, block by block: methods rather than
/// closures so that they are always inlined into the row loops. Block `t`
/// holds M³ cells in (i, j, k) order, k fastest.
pub trait RowSource<const M: usize> {
    /// The M cells of block `t` from cell `n` along k.
    fn row(&self, t: usize, n: usize) -> [f32; M];
    /// Cell `n` of block `t`.
    fn cell(&self, t: usize, n: usize) -> f32;
}

/// A field's own tiles.
impl RowSource<8> for Field<f32> {
    #[inline(always)]
    fn row(&self, t: usize, n: usize) -> [f32; 8] {
        self.tiles()[t][n..n + 8].try_into().expect("row")
    }
    #[inline(always)]
    fn cell(&self, t: usize, n: usize) -> f32 {
        self.tiles()[t][n]
    }
}

/// Fills `pad` ((M+2)³ entries used, [`face_index`] order) with block `s`
/// of `src` and the facing layers of its six face neighbours `faces`
/// (+x, −x, +y, −y, +z, −z; `u32::MAX`: missing, read as 0). The block and
/// the x and y faces are copied row by row, the z faces cell by cell.
/// Edges and corners of the pad are neither written nor meant to be read.
#[inline(always)]
pub fn gather_faces<const M: usize>(
    s: usize,
    faces: [u32; 6],
    src: &impl RowSource<M>,
    pad: &mut [f32; FACE_BLOCK_LEN],
) {
    let at = |i: usize, j: usize, k: usize| (i * M + j) * M + k;
    let pi = face_index::<M>;
    let mut put = |o: usize, v: [f32; M]| pad[o..o + M].copy_from_slice(&v);
    for i in 0..M {
        for j in 0..M {
            put(pi(i + 1, j + 1, 1), src.row(s, at(i, j, 0)));
        }
    }
    let last = M - 1;
    let rows = |t: u32, n: usize| {
        if t == u32::MAX {
            [0.0; M]
        } else {
            src.row(t as usize, n)
        }
    };
    for a in 0..M {
        put(pi(M + 1, a + 1, 1), rows(faces[0], at(0, a, 0)));
        put(pi(0, a + 1, 1), rows(faces[1], at(last, a, 0)));
        put(pi(a + 1, M + 1, 1), rows(faces[2], at(a, 0, 0)));
        put(pi(a + 1, 0, 1), rows(faces[3], at(a, last, 0)));
    }
    for (t, k, kp) in [(faces[4], 0, M + 1), (faces[5], last, 0)] {
        for a in 0..M {
            for b in 0..M {
                pad[pi(a + 1, b + 1, kp)] = if t == u32::MAX {
                    0.0
                } else {
                    src.cell(t as usize, at(a, b, k))
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;
    use glam::Vec3;

    #[test]
    fn block_matches_direct_reads_everywhere_in_the_halo() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        // Centre tile plus a few neighbours (some missing).
        topo.insert_tiles([
            IVec3::ZERO,
            IVec3::X,
            IVec3::NEG_Y,
            IVec3::new(1, 1, 1),
            IVec3::new(-1, 0, -1),
        ]);
        let mut f = Field::new(&topo, -1.0f32);
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let ijk = crate::grid::tile_origin(c) + crate::grid::offset_to_local(n);
                f.tiles_mut()[s][n] = (ijk.x * 1000 + ijk.y * 37 + ijk.z) as f32;
            }
        }
        let ring = TileRing::new(&topo, IVec3::ZERO);
        let b = Block::gather(&ring, &f);
        for (n, &i) in LEAF_BLOCK_INDEX.iter().enumerate() {
            assert_eq!(i as usize, block_index(crate::grid::offset_to_local(n)));
        }
        for x in -HALO..8 + HALO {
            for y in -HALO..8 + HALO {
                for z in -HALO..8 + HALO {
                    let l = IVec3::new(x, y, z);
                    assert_eq!(b.get(l), f.get(&topo, l), "{l}");
                }
            }
        }
    }

    /// Blocks of edge M laid end to end; cell n of block t = t·1000 + n.
    struct Numbered<const M: usize>;
    impl<const M: usize> RowSource<M> for Numbered<M> {
        fn row(&self, t: usize, n: usize) -> [f32; M] {
            std::array::from_fn(|k| self.cell(t, n + k))
        }
        fn cell(&self, t: usize, n: usize) -> f32 {
            (t * 1000 + n) as f32
        }
    }

    /// Every face cell of block `s` (0 when `faces` is missing there) for edge M.
    fn check_faces<const M: usize>(faces: [u32; 6]) {
        let mut pad = [f32::NAN; FACE_BLOCK_LEN];
        gather_faces::<M>(7, faces, &Numbered::<M>, &mut pad);
        let m = M as i32;
        let at = |q: IVec3| ((q.x * m + q.y) * m + q.z) as f32;
        for i in -1..=m {
            for j in -1..=m {
                for k in -1..=m {
                    let q = IVec3::new(i, j, k);
                    let outside = [i, j, k].iter().filter(|&&c| c < 0 || c >= m).count();
                    if outside > 1 {
                        continue; // edges and corners: never read
                    }
                    let dir = (0..3).find(|&a| q[a] < 0 || q[a] >= m);
                    let want = match dir {
                        None => 7000.0 + at(q),
                        Some(a) => {
                            let f = faces[2 * a + (q[a] < 0) as usize];
                            let mut w = q;
                            w[a] = q[a].rem_euclid(m);
                            if f == u32::MAX {
                                0.0
                            } else {
                                f as f32 * 1000.0 + at(w)
                            }
                        }
                    };
                    let got =
                        pad[face_index::<M>((i + 1) as usize, (j + 1) as usize, (k + 1) as usize)];
                    assert_eq!(got, want, "M = {M}, cell {q}");
                }
            }
        }
    }

    #[test]
    fn face_gather_matches_direct_reads_on_every_face() {
        check_faces::<8>([1, 2, 3, u32::MAX, 5, 6]);
        check_faces::<8>([u32::MAX, 2, 3, 4, u32::MAX, 6]);
        check_faces::<4>([1, u32::MAX, 3, 4, 5, u32::MAX]);
        check_faces::<2>([1, 2, u32::MAX, 4, 5, 6]);
    }
}
