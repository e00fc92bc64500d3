//! Advection by the MacCormack scheme of Selle, Fedkiw, Kim, Liu & Rossignac
//! (2008), "An Unconditionally Stable MacCormack Method", J. Sci. Comput.
//!
//! A semi-Lagrangian step backward (trilinear sampling at `x − dt·u(x)`,
//! u read exactly at the lattice point x) gives
//! φ̂; a step forward from φ̂ gives φ̂̂; the corrected value φ̂ + ½(φ − φ̂̂)
//! cancels the leading error. Where the correction leaves the range of the
//! eight values the backtrace sampled it is limited, so the scheme stays
//! unconditionally stable: [`Scheme::MacCormack`] clamps it to that range
//! (keeps peaks best), [`Scheme::MacCormackRevert`] rejects it and keeps the
//! semi-Lagrangian φ̂ there (Selle's revert; conserves mass a little better,
//! erodes peaks more). `tests/pyro_advection.rs` prints both.
//!
//! Velocity is staggered: component `a` of voxel `ijk` lives at the face
//! `ijk − ½eₐ`, so each component is advected on its own shifted lattice.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::selle2008_maccormack::{advect_scalar, Scheme};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.fill(Vec3::X); // 1 voxel per second along +x
//! let mut d = Field::new(&topo, 0.0f32);
//! d.set(&topo, IVec3::new(3, 4, 4), 1.0);
//! let (mut out, mut tmp) = (d.clone(), d.clone());
//! advect_scalar(&topo, &vel, &d, &mut out, &mut tmp, 1.0, Scheme::MacCormack);
//! assert!((out.get(&topo, IVec3::new(4, 4, 4)) - 1.0).abs() < 1e-6);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::block::{
    block_index, Block, TileRing, BLOCK_LEN, EDGE, HALO, LEAF_BLOCK_INDEX, SPLIT, STRIDE,
};
use crate::grid::field::Tile;
use crate::grid::{offset_to_local, voxel_offset, Field, Topology};
use crate::pyro::voxels::{par_tiles_many_init, set_components};

pub use crate::pyro::parameters::Scheme;

/// Most lattices advected along one backtrace at a time.
const MAX_GROUP: usize = 4;

/// A scalar lattice read by tile slot and leaf offset: a scalar field or
/// one component of the MAC velocity.
trait Lattice: Sync {
    fn at(&self, slot: usize, offset: usize) -> f32;
    fn background(&self) -> f32;
    /// Fills `out` with the padded block of the centre tile of `ring`.
    fn fill(&self, ring: &TileRing<'_>, out: &mut Block<f32>);
    /// [`fill`](Self::fill)s `out[f]` from `ls[f]` for each `live[f]`.
    fn fill_live(ls: &[&Self], ring: &TileRing<'_>, live: &[bool], out: &mut [Block<f32>])
    where
        Self: Sized,
    {
        for f in (0..ls.len()).filter(|&f| live[f]) {
            ls[f].fill(ring, &mut out[f]);
        }
    }
}

impl Lattice for Field<f32> {
    #[inline]
    fn at(&self, slot: usize, offset: usize) -> f32 {
        self.tiles()[slot][offset]
    }
    #[inline]
    fn background(&self) -> f32 {
        self.background
    }
    fn fill(&self, ring: &TileRing<'_>, out: &mut Block<f32>) {
        out.refill(ring, self);
    }
}

/// Component `.1` of a vector field; `.2` is a tile of the field's
/// background (read where a ring tile is missing).
struct Component<'a>(&'a Field<Vec3>, usize, &'a Tile<Vec3>);

impl Lattice for Component<'_> {
    #[inline]
    fn at(&self, slot: usize, offset: usize) -> f32 {
        self.0.tiles()[slot][offset][self.1]
    }
    #[inline]
    fn background(&self) -> f32 {
        self.0.background[self.1]
    }
    fn fill(&self, ring: &TileRing<'_>, out: &mut Block<f32>) {
        let vt = VelTiles::new(ring, self.0, self.2);
        // A constant component per arm: `Vec3` indexing by a variable
        // branches per read.
        match self.1 {
            0 => fill_components(&vt, [0], [out]),
            1 => fill_components(&vt, [1], [out]),
            _ => fill_components(&vt, [2], [out]),
        }
    }
    /// All three components of one field, live, go in one sweep.
    fn fill_live(ls: &[&Self], ring: &TileRing<'_>, live: &[bool], out: &mut [Block<f32>]) {
        if let ([a, b, c], [oa, ob, oc]) = (ls, &mut *out) {
            let same = std::ptr::eq(a.0, b.0) && std::ptr::eq(a.0, c.0) && std::ptr::eq(a.2, c.2);
            let xyz = [a.1, b.1, c.1] == [0, 1, 2];
            if same && xyz && live[..3].iter().all(|&l| l) {
                let vt = VelTiles::new(ring, a.0, a.2);
                fill_components(&vt, [0, 1, 2], [oa, ob, oc]);
                return;
            }
        }
        for f in (0..ls.len()).filter(|&f| live[f]) {
            ls[f].fill(ring, &mut out[f]);
        }
    }
}

/// As [`Block::refill`] of an f32 field, for components `comps` of the
/// vector field whose ring tiles are `vt` (every block row's source tiles
/// looked up once for all of them).
#[inline(always)]
fn fill_components<const N: usize>(
    vt: &VelTiles<'_>,
    comps: [usize; N],
    out: [&mut Block<f32>; N],
) {
    const H: usize = HALO as usize;
    let mut out = out.map(|b| b.values_mut());
    for (x, &(tx, lx)) in SPLIT.iter().enumerate() {
        for (y, &(ty, ly)) in SPLIT.iter().enumerate() {
            let col = (tx * 3 + ty) * 3;
            let from = (lx << 6) | (ly << 3);
            let row = |t: usize| -> &[Vec3; LANES] {
                vt.tiles[col + t][from..from + LANES]
                    .try_into()
                    .expect("row")
            };
            // The block row, z = −HALO..8+HALO: the end of the lower tile's
            // row, the centre's, the start of the upper one's.
            let (lo, mid, hi) = (row(0), row(1), row(2));
            let r = (x * EDGE + y) * EDGE;
            for (o, &d) in out.iter_mut().zip(&comps) {
                let o: &mut [f32; EDGE] = (&mut o[r..r + EDGE]).try_into().expect("row");
                for z in 0..H {
                    o[z] = lo[LANES - H + z][d];
                    o[H + LANES + z] = hi[z][d];
                }
                for z in 0..LANES {
                    o[H + z] = mid[z][d];
                }
            }
        }
    }
}

/// ⌊x⌋ without a libm call: the scalar reference of [`floor_lanes`].
#[cfg(test)]
fn floor_i(x: f32) -> i32 {
    let t = x as i32;
    // Wrapping: below −2³¹ the saturated −2³¹ steps to 2³¹−1, as release
    // builds always did (such a cell is outside every block anyway).
    t.wrapping_sub((x < t as f32) as i32)
}

/// 2³¹: lanes of at least this magnitude saturate.
const TWO_31: f32 = 2_147_483_648.0;

/// [`floor_i`] of each lane, in a form that vectorises (`x as i32`
/// saturates lane by lane in scalar code): lanes inside the i32 range
/// truncate plainly, the others take the saturated value (0 for NaN, all
/// its compares being false); the results are [`floor_i`]'s for every input.
#[inline(always)]
fn floor_lanes(x: &Lanes) -> [i32; LANES] {
    let mut t = [0; LANES];
    for (t, &v) in t.iter_mut().zip(x) {
        let c = if v.abs() < TWO_31 { v } else { 0.0 };
        // SAFETY: `c` is finite with |c| < 2³¹, so it truncates to a
        // representable i32.
        let inner = unsafe { c.to_int_unchecked::<i32>() };
        let high = if v >= TWO_31 { i32::MAX } else { 0 };
        let low = if v <= -TWO_31 { i32::MIN } else { 0 };
        *t = inner | high | low;
    }
    let mut out = [0; LANES];
    for ((o, &t), &v) in out.iter_mut().zip(&t).zip(x) {
        *o = t.wrapping_sub((v < t as f32) as i32);
    }
    out
}

/// Lane-wise product `(x · y) · z`.
#[inline(always)]
fn mul3(x: &Lanes, y: &Lanes, z: &Lanes) -> Lanes {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = x[l] * y[l] * z[l];
    }
    out
}

/// The cell around a sample point: its lower corner and the trilinear
/// weights of its eight corners in (x, y, z) bit order.
struct Cell {
    base: IVec3,
    weight: [f32; 8],
}

impl Cell {
    /// The cell of lattice position `q` (index space, or tile-local): the
    /// scalar reference of [`RowCells::new`].
    #[cfg(test)]
    fn new(q: Vec3) -> Self {
        let base = IVec3::new(floor_i(q.x), floor_i(q.y), floor_i(q.z));
        let f = q - base.as_vec3();
        let g = Vec3::ONE - f;
        let weight = [
            g.x * g.y * g.z,
            g.x * g.y * f.z,
            g.x * f.y * g.z,
            g.x * f.y * f.z,
            f.x * g.y * g.z,
            f.x * g.y * f.z,
            f.x * f.y * g.z,
            f.x * f.y * f.z,
        ];
        Self { base, weight }
    }
}

/// Trilinear value of corner values `c` (one summation order for every path).
#[inline(always)]
fn dot(w: &[f32; 8], c: &[f32; 8]) -> f32 {
    (0..8).map(|n| w[n] * c[n]).sum()
}

/// Minimum and maximum of eight corner values, NaN ignored like
/// `f32::min` (the running bounds never turn NaN) but with one compare each.
#[inline(always)]
fn range(c: &[f32; 8]) -> (f32, f32) {
    c.iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (if v < lo { v } else { lo }, if v > hi { v } else { hi })
        })
}

/// Block-index distance of each cell corner from the lower one.
const CORNER: [usize; 8] = {
    let [x, y, _] = STRIDE;
    [0, 1, y, y + 1, x, x + 1, x + y, x + y + 1]
};
/// Entries from a cell's lower corner to its upper one, inclusive.
const CELL_SPAN: usize = CORNER[7] + 1;

/// Where the eight corners of a cell are read: from the padded blocks
/// (the cell lies inside them: the common case) or tile by tile through a
/// [`Stencil`] of the cell with this lower corner (index space), made per
/// read: the rare case stays small.
#[derive(Clone, Copy)]
enum Corners {
    Block(usize),
    Ring(IVec3),
}

impl Corners {
    /// Corners of tile-local `cell` of the tile at `origin`.
    #[inline(always)]
    fn new(origin: IVec3, cell: &Cell) -> Self {
        // Lower corner in −HALO..=8+HALO−2 on every axis (negative wraps high).
        let inside = |c: i32| (c.wrapping_add(HALO) as u32) <= (EDGE - 2) as u32;
        let b = cell.base;
        if inside(b.x) && inside(b.y) && inside(b.z) {
            Self::Block(block_index(b))
        } else {
            Self::Ring(origin + b)
        }
    }

    /// The corner values, from `block` (the padded block of `lattice`) or
    /// from `lattice` itself.
    #[inline(always)]
    fn read<L: Lattice>(&self, ring: &TileRing<'_>, block: &Block<f32>, lattice: &L) -> [f32; 8] {
        match self {
            Self::Block(base) => {
                let w: &[f32; CELL_SPAN] = block.values()[*base..*base + CELL_SPAN]
                    .try_into()
                    .expect("cell span");
                CORNER.map(|c| w[c])
            }
            Self::Ring(b) => Stencil::new(ring, *b).corners(lattice),
        }
    }
}

/// Tile slots and leaf offsets of the eight corners of a cell.
struct Stencil {
    slot: [u32; 8],
    offset: [u16; 8],
}

impl Stencil {
    /// The stencil of the cell with lower corner `b` (index space).
    #[inline]
    fn new(ring: &TileRing<'_>, b: IVec3) -> Self {
        let mut offset = [0u16; 8];
        let slot = if (b & IVec3::splat(7)).cmplt(IVec3::splat(7)).all() {
            // The whole cell lies in one tile: one lookup.
            let base = voxel_offset(b) as u16;
            for (o, d) in offset.iter_mut().zip([0, 1, 8, 9, 64, 65, 72, 73]) {
                *o = base + d;
            }
            [ring.slot(b).map_or(u32::MAX, |s| s as u32); 8]
        } else {
            for (n, o) in offset.iter_mut().enumerate() {
                let c = b + IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1);
                *o = voxel_offset(c) as u16;
            }
            ring.corner_slots(b)
        };
        Self { slot, offset }
    }

    /// The eight corner values (background where a tile is missing).
    #[inline]
    fn corners<L: Lattice>(&self, l: &L) -> [f32; 8] {
        std::array::from_fn(|n| {
            if self.slot[n] == u32::MAX {
                l.background()
            } else {
                l.at(self.slot[n] as usize, self.offset[n] as usize)
            }
        })
    }
}

/// Velocity at the lattice point of local voxel `l` (block index `i`): the
/// voxel centre (`axis` None) or the face `ijk − ½eₐ`, read directly from
/// the faces around it: the own component is the face itself, the others
/// the mean of the four faces around it. The scalar reference of
/// [`row_velocity`].
#[cfg(test)]
#[inline(always)]
fn lattice_velocity(b: &Block<Vec3>, i: usize, axis: Option<usize>) -> Vec3 {
    let c = b.at(i);
    match axis {
        None => crate::pyro::state::block_centre_velocity(b, i),
        Some(a) => {
            let back = i - STRIDE[a];
            let mut out = Vec3::ZERO;
            for d in 0..3 {
                out[d] = if d == a {
                    c[a]
                } else {
                    let s = STRIDE[d];
                    0.25 * (c[d] + b.at(i + s)[d] + b.at(back)[d] + b.at(back + s)[d])
                };
            }
            out
        }
    }
}

/// Lanes of a row: the eight voxels along z at one local (x, y), which are
/// contiguous in the tile and in the padded block.
const LANES: usize = 8;
type Lanes = [f32; LANES];

/// Highest block index of a cell's lower corner whose cell fits the block
/// (outside lanes are clamped to it, so every corner read is in bounds).
const MAX_BASE: usize = BLOCK_LEN - CELL_SPAN;

/// The start value of `Iterator::sum` for `f32`, so lane sums are the
/// scalar [`dot`] bit for bit (its sign matters when every product is −0).
#[inline(always)]
fn sum_start() -> f32 {
    std::iter::empty::<f32>().sum()
}

/// The velocity tiles of a 3×3×3 ring, looked up once per tile (a missing
/// one reads as a tile of the background), from which each row's lattice
/// velocity is read directly: no padded velocity block is copied.
struct VelTiles<'a> {
    tiles: [&'a Tile<Vec3>; 27],
}

impl<'a> VelTiles<'a> {
    /// The tiles of `vel` around the centre of `ring`; `bg` is a tile of
    /// `vel`'s background.
    fn new(ring: &TileRing<'_>, vel: &'a Field<Vec3>, bg: &'a Tile<Vec3>) -> Self {
        let t = vel.tiles();
        Self {
            tiles: std::array::from_fn(|n| {
                let d = IVec3::new(n as i32 / 9, (n as i32 / 3) % 3, n as i32 % 3) - IVec3::ONE;
                ring.neighbour(d).map_or(bg, |s| &t[s])
            }),
        }
    }

    /// Component `d` of the voxels at local `(x, y, z + dz)`, z = 0..8
    /// (x and y in −1..=8, dz in −1..=1): the row of a padded block
    /// shifted by `(x, y, dz)`, the same values.
    #[inline(always)]
    fn lanes(&self, x: i32, y: i32, dz: i32, d: usize) -> Lanes {
        let col = (((x >> 3) + 1) * 9 + ((y >> 3) + 1) * 3) as usize;
        let from = (((x & 7) << 6) | ((y & 7) << 3)) as usize;
        let mid: &[Vec3; LANES] = self.tiles[col + 1][from..from + LANES]
            .try_into()
            .expect("row");
        let mut out = [0.0; LANES];
        match dz {
            0 => {
                for l in 0..LANES {
                    out[l] = mid[l][d];
                }
            }
            1 => {
                for l in 0..LANES - 1 {
                    out[l] = mid[l + 1][d];
                }
                out[LANES - 1] = self.tiles[col + 2][from][d];
            }
            _ => {
                out[0] = self.tiles[col][from + LANES - 1][d];
                for l in 1..LANES {
                    out[l] = mid[l - 1][d];
                }
            }
        }
        out
    }
}

/// Unit step along axis `a` as (x, y, z).
const STEP: [[i32; 3]; 3] = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];

/// `k` × the lattice velocity of each voxel of the row at local `(x, y)`,
/// per axis.
#[inline(always)]
fn row_velocity(v: &VelTiles<'_>, x: i32, y: i32, axis: Option<usize>, k: f32) -> [Lanes; 3] {
    // One arm per lattice and component, so every offset is a constant.
    match axis {
        None => [
            centre_row::<0>(v, x, y, k),
            centre_row::<1>(v, x, y, k),
            centre_row::<2>(v, x, y, k),
        ],
        Some(0) => [
            face_row::<0, 0>(v, x, y, k),
            face_row::<0, 1>(v, x, y, k),
            face_row::<0, 2>(v, x, y, k),
        ],
        Some(1) => [
            face_row::<1, 0>(v, x, y, k),
            face_row::<1, 1>(v, x, y, k),
            face_row::<1, 2>(v, x, y, k),
        ],
        Some(_) => [
            face_row::<2, 0>(v, x, y, k),
            face_row::<2, 1>(v, x, y, k),
            face_row::<2, 2>(v, x, y, k),
        ],
    }
}

/// Component `D` of the centre velocity, as `block_centre_velocity`, lane
/// by lane.
#[inline(always)]
fn centre_row<const D: usize>(v: &VelTiles<'_>, x: i32, y: i32, k: f32) -> Lanes {
    let [sx, sy, sz] = STEP[D];
    let (c, up) = (v.lanes(x, y, 0, D), v.lanes(x + sx, y + sy, sz, D));
    let mut o = [0.0; LANES];
    for l in 0..LANES {
        o[l] = k * (0.5 * (c[l] + up[l]));
    }
    o
}

/// Component `D` of the velocity on the face of axis `A`, as
/// `lattice_velocity`, lane by lane.
#[inline(always)]
fn face_row<const A: usize, const D: usize>(v: &VelTiles<'_>, x: i32, y: i32, k: f32) -> Lanes {
    let c = v.lanes(x, y, 0, D);
    let mut o = [0.0; LANES];
    if D == A {
        for l in 0..LANES {
            o[l] = k * c[l];
        }
    } else {
        let [bx, by, bz] = STEP[A].map(|s| -s);
        let [sx, sy, sz] = STEP[D];
        let cs = v.lanes(x + sx, y + sy, sz, D);
        let cb = v.lanes(x + bx, y + by, bz, D);
        let bs = v.lanes(x + bx + sx, y + by + sy, bz + sz, D);
        for l in 0..LANES {
            o[l] = k * (0.25 * (c[l] + cs[l] + cb[l] + bs[l]));
        }
    }
    o
}

/// The cells around one sample point per voxel of a row, in lanes: the
/// same values [`Cell::new`] and [`Corners::new`] give voxel by voxel.
struct RowCells {
    /// Trilinear weights, corner-major ((x, y, z) bit order).
    weight: [Lanes; 8],
    /// Tile-local lower corner per axis.
    base: [[i32; LANES]; 3],
    /// Block index of the lower corner (clamped for outside lanes).
    index: [usize; LANES],
    /// Whether the lane's cell lies in the padded block.
    inside: [bool; LANES],
}

impl RowCells {
    /// The cells of tile-local positions `p ± v` (`ahead`: plus) per lane.
    #[inline(always)]
    fn new(p: &[Lanes; 3], v: &[Lanes; 3], ahead: bool) -> Self {
        let mut q = [[0.0; LANES]; 3];
        for d in 0..3 {
            for lane in 0..LANES {
                q[d][lane] = if ahead {
                    p[d][lane] + v[d][lane]
                } else {
                    p[d][lane] - v[d][lane]
                };
            }
        }
        let base = [floor_lanes(&q[0]), floor_lanes(&q[1]), floor_lanes(&q[2])];
        let mut f = [[0.0; LANES]; 3];
        let mut g = [[0.0; LANES]; 3];
        for d in 0..3 {
            for lane in 0..LANES {
                f[d][lane] = q[d][lane] - base[d][lane] as f32;
                g[d][lane] = 1.0 - f[d][lane];
            }
        }
        let ([fx, fy, fz], [gx, gy, gz]) = (&f, &g);
        let weight = [
            mul3(gx, gy, gz),
            mul3(gx, gy, fz),
            mul3(gx, fy, gz),
            mul3(gx, fy, fz),
            mul3(fx, gy, gz),
            mul3(fx, gy, fz),
            mul3(fx, fy, gz),
            mul3(fx, fy, fz),
        ];
        // As in `Corners::new`: lower corner in −HALO..=8+HALO−2 per axis.
        let ok = |c: i32| (c.wrapping_add(HALO) as u32) <= (EDGE - 2) as u32;
        let mut index = [0; LANES];
        let mut inside = [false; LANES];
        for lane in 0..LANES {
            let [x, y, z] = [0, 1, 2].map(|d| base[d][lane]);
            inside[lane] = ok(x) & ok(y) & ok(z);
            let i = ((x.wrapping_add(HALO) as usize).wrapping_mul(EDGE)
                + y.wrapping_add(HALO) as usize)
                .wrapping_mul(EDGE)
                .wrapping_add(z.wrapping_add(HALO) as usize);
            index[lane] = if inside[lane] { i } else { 0 }.min(MAX_BASE);
        }
        Self {
            weight,
            base,
            index,
            inside,
        }
    }

    /// Whether every lane's cell lies in the block.
    #[inline(always)]
    fn all_inside(&self) -> bool {
        self.inside.iter().all(|&b| b)
    }

    /// The scalar cell of one lane.
    #[inline]
    fn cell(&self, lane: usize) -> Cell {
        Cell {
            base: IVec3::new(self.base[0][lane], self.base[1][lane], self.base[2][lane]),
            weight: std::array::from_fn(|n| self.weight[n][lane]),
        }
    }

    /// Corner values read from `block`, corner-major (only inside lanes
    /// are meaningful).
    #[inline(always)]
    fn corners(&self, block: &Block<f32>) -> [Lanes; 8] {
        let v = block.values();
        let mut c = [[0.0; LANES]; 8];
        for (lane, &b) in self.index.iter().enumerate() {
            for (c, off) in c.iter_mut().zip(CORNER) {
                c[lane] = v[b + off];
            }
        }
        c
    }

    /// Trilinear values from `block` per lane ([`dot`]'s order per lane).
    #[inline(always)]
    fn sample(&self, block: &Block<f32>) -> Lanes {
        let c = self.corners(block);
        let mut acc = [sum_start(); LANES];
        for (w, c) in self.weight.iter().zip(&c) {
            for ((a, &w), &c) in acc.iter_mut().zip(w).zip(c) {
                *a += w * c;
            }
        }
        acc
    }

    /// [`range`] of the corners in `block` per lane.
    #[inline(always)]
    fn range(&self, block: &Block<f32>) -> (Lanes, Lanes) {
        let c = self.corners(block);
        let mut lo = [f32::INFINITY; LANES];
        let mut hi = [f32::NEG_INFINITY; LANES];
        for row in &c {
            for lane in 0..LANES {
                let v = row[lane];
                lo[lane] = if v < lo[lane] { v } else { lo[lane] };
                hi[lane] = if v > hi[lane] { v } else { hi[lane] };
            }
        }
        (lo, hi)
    }
}

/// Tile-local positions of the row at local (x, y) per axis.
#[inline(always)]
fn row_position(l: IVec3) -> [Lanes; 3] {
    [
        [l.x as f32; LANES],
        [l.y as f32; LANES],
        std::array::from_fn(|z| z as f32),
    ]
}

/// The limited MacCormack value: `corrected` kept in `lo..=hi` by the
/// scheme's rule.
#[inline(always)]
fn limit(hat: f32, corrected: f32, lo: f32, hi: f32, scheme: Scheme) -> f32 {
    if scheme == Scheme::MacCormackRevert {
        if corrected < lo || corrected > hi {
            hat
        } else {
            corrected
        }
    } else {
        // clamp without its lo ≤ hi assertion (all-NaN corners give
        // lo > hi); a NaN stays NaN so the substep's check catches it.
        if corrected < lo {
            lo
        } else if corrected > hi {
            hi
        } else {
            corrected
        }
    }
}

/// Per tile: whether it holds only the background value.
fn empty_tiles(f: &Field<f32>) -> Vec<bool> {
    f.tiles()
        .iter()
        .map(|t| t.iter().all(|&v| v == f.background))
        .collect()
}

/// Whether every tile of the 3×3×3 ring is missing or empty.
fn ring_empty(ring: &TileRing<'_>, empty: &[bool]) -> bool {
    (0..27).all(|n| {
        let d = IVec3::new(n / 9, (n / 3) % 3, n % 3) - IVec3::ONE;
        ring.neighbour(d).map_or(true, |s| empty[s])
    })
}

/// Fills the output tiles of sources with nothing to carry (`live` false)
/// with the background; whether any source is live.
fn clear_dead<L: Lattice>(
    tiles: &mut [&mut Tile<f32>],
    srcs: &[&L],
    live: &[bool; MAX_GROUP],
) -> bool {
    for (f, t) in tiles.iter_mut().enumerate() {
        if !live[f] {
            t.fill(srcs[f].background());
        }
    }
    live.contains(&true)
}

/// One thread's padded blocks: each source and (MacCormack correction)
/// each forward result.
struct Scratch {
    src: Vec<Block<f32>>,
    fwd: Vec<Block<f32>>,
}

impl Scratch {
    fn new(m: usize) -> Self {
        Self {
            src: (0..m).map(|_| Block::filled(0.0)).collect(),
            fwd: Vec::new(),
        }
    }

    /// The tile prologue of both passes: fills the outputs of sources with
    /// nothing to carry with the background, then the velocity tiles of
    /// the ring (`bg`: a tile of the velocity background) and the blocks of
    /// the live sources (and of their forward results, when `fwd` is
    /// given). `None` when no source is live.
    #[allow(clippy::too_many_arguments)]
    fn load<'t, 'v, L: Lattice>(
        &mut self,
        topo: &'t Topology,
        slot: usize,
        vel: &'v Field<Vec3>,
        bg: &'v Tile<Vec3>,
        srcs: &[&L],
        fwd: Option<&[&Field<f32>]>,
        empty: Option<&[Vec<bool>]>,
        tiles: &mut [&mut Tile<f32>],
    ) -> Option<(TileRing<'t>, [bool; MAX_GROUP], VelTiles<'v>)> {
        let ring = TileRing::new(topo, topo.coords()[slot]);
        let live = live_sources(&ring, srcs.len(), empty);
        if !clear_dead(tiles, srcs, &live) {
            return None;
        }
        let vt = VelTiles::new(&ring, vel, bg);
        L::fill_live(srcs, &ring, &live, &mut self.src);
        if let Some(fwd) = fwd {
            for f in (0..srcs.len()).filter(|&f| live[f]) {
                self.fwd[f].refill(&ring, fwd[f]);
            }
        }
        Some((ring, live, vt))
    }
}

/// Advects a group of lattices: the backward pass into `fwd`, then
/// (MacCormack) the corrected value into `out`; semi-Lagrangian writes
/// `out` directly. See [`backward`] and [`correct`].
#[allow(clippy::too_many_arguments)]
fn advect_group<'a, L: Lattice>(
    topo: &Topology,
    vel: &Field<Vec3>,
    srcs: &[&L],
    axes: &[Option<usize>],
    fwd: &mut [&'a mut Field<f32>],
    out: &mut [&'a mut Field<f32>],
    empty: Option<&[Vec<bool>]>,
    k: f32,
    scheme: Scheme,
) {
    if scheme == Scheme::SemiLagrangian {
        backward(topo, vel, srcs, axes, out, empty, k);
        return;
    }
    backward(topo, vel, srcs, axes, fwd, empty, k);
    let fwd: Vec<&Field<f32>> = fwd.iter().map(|f| &**f).collect();
    correct(topo, vel, srcs, axes, &fwd, out, empty, k, scheme);
}

/// Which sources a tile must sample (`empty`: see [`backward`]).
#[inline]
fn live_sources(ring: &TileRing<'_>, m: usize, empty: Option<&[Vec<bool>]>) -> [bool; MAX_GROUP] {
    std::array::from_fn(|f| f < m && empty.map_or(true, |e| !ring_empty(ring, &e[f])))
}

/// Semi-Lagrangian pass: each lattice `srcs[f]` (velocity lattice
/// `axes[f]`: cell centres or one MAC face) sampled at its backtrace into
/// `out[f]`. Consecutive lattices on the same axis share one backtrace
/// (all scalars); the three velocity components each take their own but
/// share the tile loop and the ring's velocity tiles.
///
/// `empty` marks tiles of each source holding only the background; a tile
/// whose whole ring is empty stays empty (the backtrace stays inside the
/// ring when `reach` < 7 voxels), so its sampling is skipped.
///
/// Per tile each live source is copied into a padded block once; a cell
/// whose corners lie in the block reads them there, any other one through
/// a [`Stencil`]: the same values, summed in the same order, so the result
/// does not depend on which path ran.
fn backward<L: Lattice>(
    topo: &Topology,
    vel: &Field<Vec3>,
    srcs: &[&L],
    axes: &[Option<usize>],
    out: &mut [&mut Field<f32>],
    empty: Option<&[Vec<bool>]>,
    k: f32,
) {
    let m = srcs.len();
    assert!(m <= MAX_GROUP, "at most {MAX_GROUP} lattices per group");
    assert_eq!(axes.len(), m);
    let init = || Scratch::new(m);
    let bg = [vel.background; 512];
    par_tiles_many_init(topo, out, init, |scr, slot, origin, tiles| {
        let Some((ring, live, vt)) = scr.load(topo, slot, vel, &bg, srcs, None, empty, tiles)
        else {
            return;
        };
        for n0 in (0..512).step_by(LANES) {
            let l = offset_to_local(n0);
            let p = row_position(l);
            let mut cells = None;
            for (f, t) in tiles.iter_mut().enumerate() {
                if !live[f] {
                    continue;
                }
                // The backtraces of this lattice's axis, made once per row.
                if cells.as_ref().map_or(true, |c: &(_, _)| c.0 != axes[f]) {
                    let v = row_velocity(&vt, l.x, l.y, axes[f], k);
                    cells = Some((axes[f], RowCells::new(&p, &v, false)));
                }
                let (_, c) = cells.as_ref().expect("cells");
                let row: &mut Lanes = (&mut t[n0..n0 + LANES]).try_into().expect("row");
                *row = c.sample(&scr.src[f]);
                if !c.all_inside() {
                    for lane in (0..LANES).filter(|&z| !c.inside[z]) {
                        let cell = c.cell(lane);
                        let at = Corners::new(origin, &cell);
                        row[lane] = dot(&cell.weight, &at.read(&ring, &scr.src[f], srcs[f]));
                    }
                }
            }
        }
    });
}

/// MacCormack pass: the forward trace of `fwd[f]` corrects it, limited to
/// the range of the backtrace corners of `srcs[f]`, into `out[f]`.
#[allow(clippy::too_many_arguments)]
fn correct<L: Lattice>(
    topo: &Topology,
    vel: &Field<Vec3>,
    srcs: &[&L],
    axes: &[Option<usize>],
    fwd: &[&Field<f32>],
    out: &mut [&mut Field<f32>],
    empty: Option<&[Vec<bool>]>,
    k: f32,
    scheme: Scheme,
) {
    let m = srcs.len();
    assert!(m <= MAX_GROUP, "at most {MAX_GROUP} lattices per group");
    assert_eq!(axes.len(), m);
    let init = || {
        let mut s = Scratch::new(m);
        s.fwd = (0..m).map(|_| Block::filled(0.0)).collect();
        s
    };
    let bg = [vel.background; 512];
    par_tiles_many_init(topo, out, init, |scr, slot, origin, tiles| {
        let Some((ring, live, vt)) = scr.load(topo, slot, vel, &bg, srcs, Some(fwd), empty, tiles)
        else {
            return;
        };
        for n0 in (0..512).step_by(LANES) {
            let l = offset_to_local(n0);
            let i0 = LEAF_BLOCK_INDEX[n0] as usize;
            let p = row_position(l);
            let mut cells = None;
            for (f, t) in tiles.iter_mut().enumerate() {
                if !live[f] {
                    continue;
                }
                if cells.as_ref().map_or(true, |c: &(_, _, _)| c.0 != axes[f]) {
                    let v = row_velocity(&vt, l.x, l.y, axes[f], k);
                    let back = RowCells::new(&p, &v, false);
                    let ahead = RowCells::new(&p, &v, true);
                    cells = Some((axes[f], back, ahead));
                }
                let (_, back, ahead) = cells.as_ref().expect("cells");
                let (src, fb) = (&scr.src[f], &scr.fwd[f]);
                let hat: &Lanes = fb.values()[i0..i0 + LANES].try_into().expect("row");
                let here: &Lanes = src.values()[i0..i0 + LANES].try_into().expect("row");
                let (lo, hi) = back.range(src);
                let again = ahead.sample(fb);
                let row: &mut Lanes = (&mut t[n0..n0 + LANES]).try_into().expect("row");
                for lane in 0..LANES {
                    let corrected = hat[lane] + 0.5 * (here[lane] - again[lane]);
                    row[lane] = limit(hat[lane], corrected, lo[lane], hi[lane], scheme);
                }
                if !(back.all_inside() && ahead.all_inside()) {
                    // The rare cells leaving the block: the voxel again,
                    // corners read through its stencil.
                    for lane in (0..LANES).filter(|&z| !(back.inside[z] && ahead.inside[z])) {
                        let (b, a) = (back.cell(lane), ahead.cell(lane));
                        let b = Corners::new(origin, &b).read(&ring, src, srcs[f]);
                        let c = Corners::new(origin, &a).read(&ring, fb, fwd[f]);
                        let (lo, hi) = range(&b);
                        let again = dot(&a.weight, &c);
                        let corrected = hat[lane] + 0.5 * (here[lane] - again);
                        row[lane] = limit(hat[lane], corrected, lo, hi, scheme);
                    }
                }
            }
        }
    });
}

/// Largest backtrace along any axis, voxels: k × the largest face speed.
fn reach(vel: &Field<Vec3>, k: f32) -> f32 {
    use rayon::prelude::*;
    let m = vel
        .tiles()
        .par_iter()
        .map(|t: &Tile<Vec3>| t.iter().fold(0.0f32, |m, v| m.max(v.abs().max_element())))
        .reduce(|| 0.0, f32::max);
    k * m
}

/// Advects a cell-centred scalar `src` by the MAC velocity over `k = dt/dx`
/// (s/m·m/s → voxels per unit velocity) into `out`; `tmp` is scratch.
pub fn advect_scalar(
    topo: &Topology,
    vel: &Field<Vec3>,
    src: &Field<f32>,
    out: &mut Field<f32>,
    tmp: &mut Field<f32>,
    k: f32,
    scheme: Scheme,
) {
    let empty = (reach(vel, k) < 7.0).then(|| vec![empty_tiles(src)]);
    advect_group(
        topo,
        vel,
        &[src],
        &[None],
        &mut [tmp],
        &mut [out],
        empty.as_deref(),
        k,
        scheme,
    );
}

/// Advects several cell-centred scalars in place, sharing each voxel's
/// backtrace between them. Semi-Lagrangian takes four at a time (one
/// scratch field each). MacCormack takes three at a time through the
/// backward pass (three scratch fields), then corrects the first into the
/// fourth; swapped into place it frees its old field, so the other two are
/// corrected together; fewer than three go as one group (two fields each).
pub fn advect_scalars(
    topo: &Topology,
    vel: &Field<Vec3>,
    fields: &mut [&mut Field<f32>],
    scratch: &mut [Field<f32>; 4],
    k: f32,
    scheme: Scheme,
) {
    let skip = reach(vel, k) < 7.0;
    let per = if scheme == Scheme::SemiLagrangian {
        4
    } else {
        3
    };
    for group in fields.chunks_mut(per) {
        let n = group.len();
        let empty: Option<Vec<Vec<bool>>> =
            skip.then(|| group.iter().map(|f| empty_tiles(f)).collect());
        let empty = empty.as_deref();
        let axes = [None; MAX_GROUP];
        let [s0, s1, s2, s3] = &mut *scratch;
        if scheme == Scheme::SemiLagrangian {
            let srcs: Vec<&Field<f32>> = group.iter().map(|f| &**f).collect();
            let mut out = vec![s0, s1, s2, s3];
            out.truncate(n);
            backward(topo, vel, &srcs, &axes[..n], &mut out, empty, k);
            for (f, o) in group.iter_mut().zip(out) {
                std::mem::swap(*f, o);
            }
        } else if n == 3 {
            let [a, b, c] = group else {
                unreachable!("three fields")
            };
            {
                let srcs: [&Field<f32>; 3] = [a, b, c];
                backward(topo, vel, &srcs, &axes[..3], &mut [s0, s1, s2], empty, k);
                let e = |r: std::ops::Range<usize>| empty.map(|e| &e[r]);
                correct(
                    topo,
                    vel,
                    &srcs[..1],
                    &axes[..1],
                    &[s0],
                    &mut [s3],
                    e(0..1),
                    k,
                    scheme,
                );
            }
            std::mem::swap(*a, s3);
            // s3 now holds the old `a`: free, as is `s0` (its forward result).
            let srcs: [&Field<f32>; 2] = [b, c];
            let e = empty.map(|e| &e[1..]);
            correct(
                topo,
                vel,
                &srcs,
                &axes[..2],
                &[s1, s2],
                &mut [s0, s3],
                e,
                k,
                scheme,
            );
            std::mem::swap(*b, s0);
            std::mem::swap(*c, s3);
        } else {
            let srcs: Vec<&Field<f32>> = group.iter().map(|f| &**f).collect();
            let (mut fwd, mut out) = (vec![s0, s1], vec![s2, s3]);
            fwd.truncate(n);
            out.truncate(n);
            advect_group(
                topo,
                vel,
                &srcs,
                &axes[..n],
                &mut fwd,
                &mut out,
                empty,
                k,
                scheme,
            );
            for (f, o) in group.iter_mut().zip(out) {
                std::mem::swap(*f, o);
            }
        }
    }
}

/// Advects the MAC velocity by itself; needs four scratch fields. The
/// backward pass takes all three components at once (one tile loop, one
/// sweep filling the three component blocks); the correction takes one at
/// a time, each writing into the scratch field the previous one no longer
/// needs.
pub fn advect_velocity(
    topo: &Topology,
    vel: &mut Field<Vec3>,
    scratch: &mut [Field<f32>; 4],
    k: f32,
    scheme: Scheme,
) {
    let axes = [Some(0), Some(1), Some(2)];
    {
        let v = &*vel;
        let bg = [v.background; 512];
        let comps = [0, 1, 2].map(|a| Component(v, a, &bg));
        let srcs: Vec<&Component<'_>> = comps.iter().collect();
        let [s0, s1, s2, s3] = &mut *scratch;
        backward(topo, v, &srcs, &axes, &mut [s0, s1, &mut *s2], None, k);
        if scheme != Scheme::SemiLagrangian {
            // x: s0 → s3, y: s1 → s0, z: s2 → s1.
            let c = |a: usize, fwd: &Field<f32>, out: &mut Field<f32>| {
                let r = a..a + 1;
                correct(
                    topo,
                    v,
                    &srcs[r.clone()],
                    &axes[r],
                    &[fwd],
                    &mut [out],
                    None,
                    k,
                    scheme,
                )
            };
            c(0, s0, s3);
            c(1, s1, s0);
            c(2, s2, s1);
        }
    }
    let [s0, s1, s2, s3] = &*scratch;
    let out = if scheme == Scheme::SemiLagrangian {
        [s0, s1, s2]
    } else {
        [s3, s0, s1]
    };
    set_components(topo, vel, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    fn region() -> Topology {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        // An L of tiles, so the ring has missing neighbours.
        topo.insert_tiles(
            (0..27)
                .map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9))
                .filter(|t| t.z < 2 || t.x == 0),
        );
        topo
    }

    #[test]
    fn stencil_reproduces_a_linear_function() {
        let topo = region();
        let mut f = Field::new(&topo, 0.0f32);
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = crate::grid::tile_origin(c) + offset_to_local(n);
                f.tiles_mut()[s][n] = 0.5 * p.x as f32 - 0.25 * p.y as f32 + 2.0 * p.z as f32;
            }
        }
        let ring = TileRing::new(&topo, IVec3::ONE);
        // Cells inside one tile and cells across tile faces and corners.
        for q in [
            Vec3::new(9.3, 10.6, 11.1),
            Vec3::new(7.5, 15.2, 7.9),
            Vec3::new(15.9, 7.01, 12.4),
        ] {
            let cell = Cell::new(q);
            let got = dot(&cell.weight, &Stencil::new(&ring, cell.base).corners(&f));
            let want = 0.5 * q.x - 0.25 * q.y + 2.0 * q.z;
            assert!((got - want).abs() < 1e-4, "{q}: {got} vs {want}");
            assert!((cell.weight.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn floor_lanes_equals_floor_i_everywhere() {
        let xs = [
            0.0,
            -0.0,
            -0.5,
            2.5,
            -7.0,
            1e-30,
            -1e-30,
            8388607.5,
            -8388609.0,
            2_147_483_520.0,
            2_147_483_648.0,
            -2_147_483_648.0,
            -2_147_483_904.0,
            3e9,
            -3e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            -1.75,
            7.999_999_5,
            -2.000_000_2,
        ];
        for chunk in xs.chunks(LANES) {
            let mut x = [0.0; LANES];
            x[..chunk.len()].copy_from_slice(chunk);
            assert_eq!(floor_lanes(&x), x.map(floor_i), "{x:?}");
        }
        assert_eq!([floor_i(-0.5), floor_i(2.5), floor_i(f32::NAN)], [-1, 2, 0]);
    }

    /// A velocity field on [`region`] with varied values (some −0) and a
    /// background of its own, so missing tiles show.
    fn varied_velocity(topo: &Topology) -> Field<Vec3> {
        let mut vel = Field::new(topo, Vec3::new(0.25, -0.5, -0.0));
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = (crate::grid::tile_origin(c) + offset_to_local(n)).as_vec3();
                let x = p.dot(Vec3::new(1.3, 0.7, 0.11));
                vel.tiles_mut()[s][n] = Vec3::new(
                    (x * 0.31).sin(),
                    (x * 0.17).cos() * 3.0,
                    if n % 7 == 0 { -0.0 } else { (x * 0.05).sin() },
                );
            }
        }
        vel
    }

    #[test]
    fn row_velocity_equals_lattice_velocity_bit_for_bit() {
        let topo = region();
        let vel = varied_velocity(&topo);
        let bg = [vel.background; 512];
        let mut rows = 0;
        // Every tile: inner ones and ones with missing neighbours.
        for &centre in topo.coords() {
            let ring = TileRing::new(&topo, centre);
            let b = Block::gather(&ring, &vel);
            let vt = VelTiles::new(&ring, &vel, &bg);
            for axis in [None, Some(0), Some(1), Some(2)] {
                for n0 in (0..512).step_by(LANES) {
                    let (l, i0) = (offset_to_local(n0), LEAF_BLOCK_INDEX[n0] as usize);
                    let row = row_velocity(&vt, l.x, l.y, axis, 0.7);
                    for lane in 0..LANES {
                        let want = 0.7 * lattice_velocity(&b, i0 + lane, axis);
                        for (d, r) in row.iter().enumerate() {
                            assert_eq!(r[lane].to_bits(), want[d].to_bits(), "{centre} {l}");
                        }
                    }
                    rows += 1;
                }
            }
        }
        assert_eq!(rows, topo.coords().len() * 4 * 64);
    }

    #[test]
    fn component_fill_equals_the_vector_block() {
        let topo = region();
        let vel = varied_velocity(&topo);
        let bg = [vel.background; 512];
        let comps = [0, 1, 2].map(|d| Component(&vel, d, &bg));
        let refs: Vec<&Component<'_>> = comps.iter().collect();
        for &centre in topo.coords() {
            let ring = TileRing::new(&topo, centre);
            let b = Block::gather(&ring, &vel);
            // One at a time, and all three in one sweep.
            let mut single = Block::filled(f32::NAN);
            let mut all: Vec<Block<f32>> = (0..3).map(|_| Block::filled(f32::NAN)).collect();
            Component::fill_live(&refs, &ring, &[true; 3], &mut all);
            for d in 0..3 {
                comps[d].fill(&ring, &mut single);
                for n in 0..BLOCK_LEN {
                    let want = b.values()[n][d].to_bits();
                    assert_eq!(single.values()[n].to_bits(), want, "{centre} {d}");
                    assert_eq!(all[d].values()[n].to_bits(), want, "{centre} {d}");
                }
            }
        }
    }

    #[test]
    fn row_cells_equal_voxel_cells_bit_for_bit() {
        // Positions inside the block, on its edges, beyond it, huge and NaN.
        let specials = [0.0, -0.0, -2.0, -2.5, 8.999, 9.0, 9.5, -1e30, 3e9, f32::NAN];
        let mut block = Block::filled(0.0f32);
        for (i, b) in block.values_mut().iter_mut().enumerate() {
            *b = if i % 5 == 0 {
                -0.0
            } else {
                (i as f32 * 0.37).sin()
            };
        }
        let mut state = 7u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1 << 24) as f32 * 16.0 - 4.0
        };
        for round in 0..200 {
            let p = row_position(IVec3::new(round % 8, (round / 8) % 8, 0));
            let v: [Lanes; 3] = std::array::from_fn(|d| {
                std::array::from_fn(|z| {
                    let r = next();
                    if (round as usize + d + z) % 13 == 0 {
                        specials[(round as usize + z) % specials.len()]
                    } else {
                        r
                    }
                })
            });
            for ahead in [false, true] {
                let row = RowCells::new(&p, &v, ahead);
                let (sampled, (lo, hi)) = (row.sample(&block), row.range(&block));
                for lane in 0..LANES {
                    let pv = Vec3::new(p[0][lane], p[1][lane], p[2][lane]);
                    let vv = Vec3::new(v[0][lane], v[1][lane], v[2][lane]);
                    let want = Cell::new(if ahead { pv + vv } else { pv - vv });
                    let got = row.cell(lane);
                    assert_eq!(got.base, want.base);
                    let bits = |w: [f32; 8]| w.map(f32::to_bits);
                    assert_eq!(bits(got.weight), bits(want.weight), "{pv} {vv}");
                    let at = Corners::new(IVec3::ZERO, &want);
                    match at {
                        Corners::Block(i) => {
                            assert!(row.inside[lane]);
                            assert_eq!(row.index[lane], i);
                            let c = CORNER.map(|c| block.values()[i + c]);
                            let (l, h) = range(&c);
                            let d = dot(&want.weight, &c);
                            assert_eq!(sampled[lane].to_bits(), d.to_bits());
                            assert_eq!((lo[lane], hi[lane]), (l, h));
                        }
                        Corners::Ring(_) => assert!(!row.inside[lane]),
                    }
                }
            }
        }
    }

    #[test]
    fn block_corners_equal_ring_corners() {
        let topo = region();
        let mut f = Field::new(&topo, -3.0f32);
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = crate::grid::tile_origin(c) + offset_to_local(n);
                f.tiles_mut()[s][n] = (p.x * 1000 + p.y * 37 + p.z) as f32;
            }
        }
        // Tile (0, 2, 1): some ring tiles are missing (background).
        for centre in [IVec3::ONE, IVec3::new(0, 2, 1)] {
            let ring = TileRing::new(&topo, centre);
            let origin = crate::grid::tile_origin(centre);
            let mut b = Block::filled(0.0);
            f.fill(&ring, &mut b);
            let mut fast = 0;
            for x in -HALO - 1..8 + HALO {
                for y in -HALO - 1..8 + HALO {
                    for z in -HALO - 1..8 + HALO {
                        let base = IVec3::new(x, y, z);
                        let at = Corners::new(
                            origin,
                            &Cell {
                                base,
                                weight: [0.0; 8],
                            },
                        );
                        fast += matches!(at, Corners::Block(_)) as usize;
                        let want = Stencil::new(&ring, origin + base).corners(&f);
                        assert_eq!(at.read(&ring, &b, &f), want, "{base}");
                    }
                }
            }
            assert_eq!(fast, (EDGE - 1).pow(3));
        }
    }

    #[test]
    fn fused_scalars_match_one_at_a_time_bit_for_bit() {
        let topo = region();
        let mut vel = Field::new(&topo, Vec3::ZERO);
        let mut fields: Vec<Field<f32>> = (0..3).map(|_| Field::new(&topo, 0.0)).collect();
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = (crate::grid::tile_origin(c) + offset_to_local(n)).as_vec3();
                vel.tiles_mut()[s][n] = Vec3::new((p.y * 0.3).sin(), (p.z * 0.2).cos(), 0.5) * 2.0;
                fields[0].tiles_mut()[s][n] =
                    (-(p - Vec3::splat(12.0)).length_squared() / 20.0).exp();
                fields[1].tiles_mut()[s][n] = (p.x * 0.1).sin();
                // Third field: one corner only, so most rings are empty and skipped.
                if p.max_element() < 4.0 {
                    fields[2].tiles_mut()[s][n] = 1.0;
                }
            }
        }
        for scheme in [
            Scheme::MacCormack,
            Scheme::MacCormackRevert,
            Scheme::SemiLagrangian,
        ] {
            let mut single = fields.clone();
            for f in single.iter_mut() {
                let (mut out, mut tmp) = (f.clone(), f.clone());
                advect_scalar(&topo, &vel, f, &mut out, &mut tmp, 0.7, scheme);
                *f = out;
            }
            let mut fused = fields.clone();
            let mut scratch: [Field<f32>; 4] = std::array::from_fn(|_| Field::new(&topo, 0.0));
            let [a, b, c] = &mut fused[..] else {
                unreachable!()
            };
            advect_scalars(&topo, &vel, &mut [a, b, c], &mut scratch, 0.7, scheme);
            for (x, y) in single.iter().zip(&fused) {
                assert_eq!(x.tiles(), y.tiles(), "{scheme:?}");
            }
            // The skipped tiles are exactly the ones with nothing to carry.
            assert!(fused[2].tiles()[topo.slot(IVec3::new(2, 2, 1)).unwrap()]
                .iter()
                .all(|&v| v == 0.0));
        }
    }

    #[test]
    fn uniform_velocity_advects_itself_unchanged() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9)));
        let mut vel = Field::new(&topo, Vec3::ZERO);
        vel.fill(Vec3::new(0.3, -0.2, 0.1));
        let mut s: [Field<f32>; 4] = std::array::from_fn(|_| Field::new(&topo, 0.0));
        advect_velocity(&topo, &mut vel, &mut s, 1.0, Scheme::MacCormack);
        // Centre tile is far from the edge (background 0) for one step.
        let v = vel.get(&topo, IVec3::new(12, 12, 12));
        assert!(
            (v - Vec3::new(0.3, -0.2, 0.1)).abs().max_element() < 1e-6,
            "{v}"
        );
    }
}
