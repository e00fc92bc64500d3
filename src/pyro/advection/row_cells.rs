//! The trilinear cells around sample points: per voxel ([`Cell`], the
//! scalar reference) and per row of eight voxels in lanes ([`RowCells`], the
//! fast path). A cell whose eight corners lie in the padded block reads them
//! there; any other one reads them tile by tile through a [`Stencil`]. Both
//! give the same values summed in the same order, so a result never depends
//! on which path ran; the tests below check that bit for bit.
//!
//! ```ignore
//! // (private module) The cells of the row at local (x, y) = (2, 3), traced
//! // back by v, sampled from the padded block of a lattice:
//! let cells = RowCells::new(&row_position(IVec3::new(2, 3, 0)), &v, false);
//! let values: Lanes = cells.sample(&block);
//! ```

use glam::IVec3;

use super::gathers::Lattice;
use super::lanes::{floor_lanes, mul3, sum_start, Lanes, LANES};
use super::simd::{add_products, widen};
use crate::grid::block::{block_index, Block, TileRing, BLOCK_LEN, EDGE, HALO, STRIDE};
use crate::grid::voxel_offset;

/// The cell around a sample point: its lower corner and the trilinear
/// weights of its eight corners in (x, y, z) bit order.
pub(super) struct Cell {
    pub(super) base: IVec3,
    pub(super) weight: [f32; 8],
}

impl Cell {
    /// The cell of lattice position `q` (index space, or tile-local): the
    /// scalar reference of [`RowCells::new`].
    #[cfg(test)]
    pub(super) fn new(q: glam::Vec3) -> Self {
        use super::lanes::floor_i;
        use glam::Vec3;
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
pub(super) fn dot(w: &[f32; 8], c: &[f32; 8]) -> f32 {
    (0..8).map(|n| w[n] * c[n]).sum()
}

/// Minimum and maximum of eight corner values, NaN ignored like
/// `f32::min` (the running bounds never turn NaN) but with one compare each.
#[inline(always)]
pub(super) fn range(c: &[f32; 8]) -> (f32, f32) {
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

/// Highest block index of a cell's lower corner whose cell fits the block
/// (outside lanes are clamped to it, so every corner read is in bounds).
const MAX_BASE: usize = BLOCK_LEN - CELL_SPAN;

/// Whether a lower corner coordinate (tile-local) keeps its cell inside the
/// padded block: −HALO..=8+HALO−2 (negative wraps high).
#[inline(always)]
fn in_block(c: i32) -> bool {
    (c.wrapping_add(HALO) as u32) <= (EDGE - 2) as u32
}

/// Where the eight corners of a cell are read: from the padded blocks
/// (the cell lies inside them: the common case) or tile by tile through a
/// [`Stencil`] of the cell with this lower corner (index space), made per
/// read: the rare case stays small.
#[derive(Clone, Copy)]
pub(super) enum Corners {
    Block(usize),
    Ring(IVec3),
}

impl Corners {
    /// Corners of tile-local `cell` of the tile at `origin`.
    #[inline(always)]
    pub(super) fn new(origin: IVec3, cell: &Cell) -> Self {
        let b = cell.base;
        if in_block(b.x) && in_block(b.y) && in_block(b.z) {
            Self::Block(block_index(b))
        } else {
            Self::Ring(origin + b)
        }
    }

    /// The corner values, from `block` (the padded block of `lattice`) or
    /// from `lattice` itself.
    #[inline(always)]
    pub(super) fn read<L: Lattice>(
        &self,
        ring: &TileRing<'_>,
        block: &Block<f32>,
        lattice: &L,
    ) -> [f32; 8] {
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
pub(super) struct Stencil {
    slot: [u32; 8],
    offset: [u16; 8],
}

impl Stencil {
    /// The stencil of the cell with lower corner `b` (index space).
    #[inline]
    pub(super) fn new(ring: &TileRing<'_>, b: IVec3) -> Self {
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
    pub(super) fn corners<L: Lattice>(&self, l: &L) -> [f32; 8] {
        std::array::from_fn(|n| {
            if self.slot[n] == u32::MAX {
                l.background()
            } else {
                l.at(self.slot[n] as usize, self.offset[n] as usize)
            }
        })
    }
}

/// The cells around one sample point per voxel of a row, in lanes: the
/// same values [`Cell::new`] and [`Corners::new`] give voxel by voxel.
pub(super) struct RowCells {
    /// Trilinear weights, corner-major ((x, y, z) bit order).
    weight: [Lanes; 8],
    /// Tile-local lower corner per axis.
    base: [[i32; LANES]; 3],
    /// Block index of the lower corner (clamped for outside lanes).
    index: [usize; LANES],
    /// Whether the lane's cell lies in the padded block.
    pub(super) inside: [bool; LANES],
}

impl RowCells {
    /// The cells of tile-local positions `p ± v` (`ahead`: plus) per lane.
    #[inline(always)]
    pub(super) fn new(p: &[Lanes; 3], v: &[Lanes; 3], ahead: bool) -> Self {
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
        let mut index = [0; LANES];
        let mut inside = [false; LANES];
        for lane in 0..LANES {
            let [x, y, z] = [0, 1, 2].map(|d| base[d][lane]);
            inside[lane] = in_block(x) & in_block(y) & in_block(z);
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
    pub(super) fn all_inside(&self) -> bool {
        self.inside.iter().all(|&b| b)
    }

    /// The scalar cell of one lane.
    #[inline]
    pub(super) fn cell(&self, lane: usize) -> Cell {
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
    pub(super) fn sample(&self, block: &Block<f32>) -> Lanes {
        let c = self.corners(block);
        let mut acc = [sum_start(); LANES];
        for (w, c) in self.weight.iter().zip(&c) {
            add_products(&mut acc, w, c);
        }
        acc
    }

    /// [`range`] of the corners in `block` per lane.
    #[inline(always)]
    pub(super) fn range(&self, block: &Block<f32>) -> (Lanes, Lanes) {
        let c = self.corners(block);
        let mut lo = [f32::INFINITY; LANES];
        let mut hi = [f32::NEG_INFINITY; LANES];
        for row in &c {
            widen(&mut lo, &mut hi, row);
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::grid::{offset_to_local, tile_origin, Field};
    use crate::pyro::advection::fixtures::region;
    use crate::pyro::advection::lanes::row_position;

    #[test]
    fn stencil_reproduces_a_linear_function() {
        let topo = region();
        let mut f = Field::new(&topo, 0.0f32);
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = tile_origin(c) + offset_to_local(n);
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
                let p = tile_origin(c) + offset_to_local(n);
                f.tiles_mut()[s][n] = (p.x * 1000 + p.y * 37 + p.z) as f32;
            }
        }
        // Tile (0, 2, 1): some ring tiles are missing (background).
        for centre in [IVec3::ONE, IVec3::new(0, 2, 1)] {
            let ring = TileRing::new(&topo, centre);
            let origin = tile_origin(centre);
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
}
