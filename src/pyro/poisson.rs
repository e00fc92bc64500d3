//! The pressure Poisson problem over the sparse tiles, shared by the
//! conjugate gradients of [`crate::pyro::pcg_projection`] and the multigrid
//! preconditioner of [`crate::pyro::mcadams2010_multigrid`]: the cell kinds,
//! the matrix diagonal, the divergence (the right-hand side) and the
//! 7-point operator with its one row kernel, [`stencil_row`].
//!
//! Cells: *fluid* = allocated, outside every collider, with all six
//! neighbours allocated; *solid* = centre inside a collider; the rest
//! (the outer voxel layer of the region) is *open air* with p = 0. The
//! matrix on the fluid cells: diagonal = number of non-solid neighbours,
//! −1 per fluid neighbour (symmetric positive definite; Dirichlet in open
//! air, Neumann at solids). A fluid cell walled in by solids has no
//! equation (diagonal 0). The diagonal is a small integer, kept as bytes.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::poisson::{apply, divergence, Cells, Diagonal};
//! use firehair::grid::neighbours::Neighbours;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles((0..8).map(|i| IVec3::new(i & 1, (i >> 1) & 1, i >> 2)));
//! let nb = Neighbours::new(&topo);
//! let cells = Cells::classify(&topo, &nb, &[]);
//! let dg = Diagonal::new(&nb, &cells);
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.set(&topo, IVec3::new(8, 8, 8), Vec3::X);
//! let mut div = Field::new(&topo, 0.0f32);
//! divergence(&topo, &nb, &cells, &vel, &mut div);
//! assert_eq!(div.get(&topo, IVec3::new(7, 8, 8)), 10.0); // 1 m/s out over 0.1 m
//! let mut q = div.clone();
//! let xq = apply(&nb, &dg, &div, &mut q); // q = A div, returns div·q
//! assert_eq!(q.get(&topo, IVec3::new(7, 8, 8)), 6.0 * 10.0 + 10.0);
//! assert!(xq > 0.0);
//! ```

use glam::Vec3;
use rayon::prelude::*;

use crate::grid::block::{face_index, gather_faces, RowSource, FACE_BLOCK_LEN};
use crate::grid::neighbours::Neighbours;
use crate::grid::par::par_tiles;
use crate::grid::{offset_to_local, Field, Mask, Topology};
use crate::pyro::sources::Collider;

/// Per-tile fluid and solid masks.
#[derive(Debug, Clone, Default)]
pub struct Cells {
    /// Fluid cells (unknowns of the solve).
    pub fluid: Vec<Mask>,
    /// Cells inside a collider.
    pub solid: Vec<Mask>,
}

/// Index of the collider nearest to (most inside at) `p`, if `p` is inside one.
pub(crate) fn inside(colliders: &[&dyn Collider], p: Vec3) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (i, c) in colliders.iter().enumerate() {
        let d = c.signed_distance(p);
        if d < 0.0 && best.map_or(true, |(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|b| b.0)
}

/// Marks the voxels of tile `c` inside a collider. Along each row a voxel at
/// distance `d` from every collider's surface keeps its side for the next
/// `⌊|d|/h − ½⌋` voxels (Lipschitz-1 distances, half a voxel of margin), so
/// voxels far from every surface are not asked.
fn solid_voxels(
    colliders: &[&dyn Collider],
    t: crate::grid::Transform,
    c: glam::IVec3,
    m: &mut Mask,
) {
    let h = t.voxel_size;
    for row in 0..64 {
        let mut z = 0;
        while z < 8 {
            let n = row * 8 + z;
            let ijk = crate::grid::tile_origin(c) + offset_to_local(n);
            let p = t.index_to_world(ijk);
            // Nearest surface over all colliders, and whether inside one.
            let (mut near, mut solid) = (f32::INFINITY, false);
            for k in colliders {
                let d = k.signed_distance(p);
                near = near.min(d.abs());
                solid |= d < 0.0;
            }
            let run = if near.is_finite() {
                ((near / h - 0.5).floor().max(0.0) as usize).min(7 - z)
            } else {
                0
            };
            for k in 0..=run {
                m.set(n + k, solid);
            }
            z += run + 1;
        }
    }
}

impl Cells {
    /// Classifies every allocated voxel.
    pub fn classify(topo: &Topology, nb: &Neighbours, colliders: &[&dyn Collider]) -> Cells {
        let t = topo.transform;
        let solid: Vec<Mask> = topo
            .coords()
            .par_iter()
            .map(|&c| {
                let mut m = Mask::EMPTY;
                // Signed distances are Lipschitz-1: a tile whose centre is
                // farther from every collider than its corner voxels holds
                // no solid voxel.
                let centre =
                    t.index_to_world(crate::grid::tile_origin(c)) + Vec3::splat(3.5 * t.voxel_size);
                let half_diagonal = 3.5 * 3f32.sqrt() * t.voxel_size;
                let d: Vec<f32> = colliders
                    .iter()
                    .map(|k| k.signed_distance(centre))
                    .collect();
                // A tile deep inside one collider is solid throughout (with a
                // margin for distances that are Lipschitz-1 only roughly).
                if d.iter().any(|&d| d < -1.25 * half_diagonal) {
                    return Mask::FULL;
                }
                if d.iter().any(|&d| d <= half_diagonal) {
                    solid_voxels(colliders, t, c, &mut m);
                }
                m
            })
            .collect();
        let fluid = (0..topo.len())
            .into_par_iter()
            .map(|s| {
                let mut m = Mask::EMPTY;
                // With all six face neighbours allocated, every non-solid voxel has its six.
                let enclosed = nb.of(s).iter().all(|&t| t != u32::MAX);
                for n in 0..512 {
                    let l = offset_to_local(n);
                    if !solid[s].get(n) && (enclosed || (0..6).all(|d| nb.step(s, l, d).is_some()))
                    {
                        m.set(n, true);
                    }
                }
                m
            })
            .collect();
        Cells { fluid, solid }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.fluid.capacity() + self.solid.capacity()) * std::mem::size_of::<Mask>()
    }

    /// Whether the voxel at (slot, offset) is fluid (`None`: unallocated, no).
    #[inline]
    pub fn is_fluid(&self, at: Option<(usize, usize)>) -> bool {
        at.is_some_and(|(s, o)| self.fluid[s].get(o))
    }

    /// Whether the voxel at (slot, offset) is solid (`None`: unallocated, no).
    #[inline]
    pub fn is_solid(&self, at: Option<(usize, usize)>) -> bool {
        at.is_some_and(|(s, o)| self.solid[s].get(o))
    }
}

/// The matrix diagonal per voxel as bytes (0..=6): non-solid neighbours
/// on fluid cells, 0 elsewhere. A cell has an equation where it is > 0.
#[derive(Debug, Clone, Default)]
pub struct Diagonal {
    tiles: Vec<[u8; 512]>,
}

impl Diagonal {
    /// The diagonal of these cells.
    pub fn new(nb: &Neighbours, cells: &Cells) -> Self {
        let mut d = Self::default();
        d.update(nb, cells);
        d
    }

    /// Recomputes the diagonal for these cells, reusing the memory.
    pub fn update(&mut self, nb: &Neighbours, cells: &Cells) {
        let tiles = cells.fluid.len();
        self.tiles.resize(tiles, [0; 512]);
        self.tiles.shrink_to(tiles);
        self.tiles.par_iter_mut().enumerate().for_each(|(s, out)| {
            let fl = &cells.fluid[s];
            let simple = cells.solid[s].is_empty()
                && nb
                    .of(s)
                    .iter()
                    .all(|&t| t == u32::MAX || cells.solid[t as usize].is_empty());
            for (n, o) in out.iter_mut().enumerate() {
                *o = if !fl.get(n) {
                    0
                } else if simple {
                    6
                } else {
                    let l = offset_to_local(n);
                    (0..6)
                        .filter(|&d| !cells.is_solid(nb.step(s, l, d)))
                        .count() as u8
                };
            }
        });
    }

    /// The bytes of every tile, in slot order.
    #[inline]
    pub fn tiles(&self) -> &[[u8; 512]] {
        &self.tiles
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.tiles.capacity() * 512
    }
}

/// Divergence of the MAC velocity at voxel (slot, offset), 1/s (0 where a
/// face is missing): the per-voxel definition [`div_tile`] is checked against.
#[cfg(test)]
fn div_at(vel: &Field<Vec3>, nb: &Neighbours, s: usize, n: usize, inv_dx: f32) -> f32 {
    let l = offset_to_local(n);
    let here = vel.tiles()[s][n];
    let mut d = 0.0;
    for a in 0..3 {
        if let Some((s2, o2)) = nb.step(s, l, 2 * a) {
            d += vel.tiles()[s2][o2][a] - here[a];
        }
    }
    d * inv_dx
}

/// `div_at` of every voxel of tile `s`, reading the faces by row instead
/// of a neighbour lookup per voxel (the same sums in the same order; a
/// missing neighbour tile adds nothing, as in `div_at`).
#[inline]
pub(crate) fn div_tile(
    vel: &Field<Vec3>,
    nb: &Neighbours,
    s: usize,
    inv_dx: f32,
    out: &mut [f32; 512],
) {
    let ns = nb.of(s);
    let tiles = vel.tiles();
    let get = |t: u32| (t != u32::MAX).then(|| &tiles[t as usize]);
    let (here, tx, ty, tz) = (&tiles[s], get(ns[0]), get(ns[2]), get(ns[4]));
    let row = |t: &[Vec3; 512], n: usize| -> [Vec3; 8] { t[n..n + 8].try_into().expect("row") };
    for i in 0..8 {
        for j in 0..8 {
            let n = i * 64 + j * 8;
            let h = row(here, n);
            let xn = if i < 7 {
                Some(row(here, n + 64))
            } else {
                tx.map(|t| row(t, j * 8))
            };
            let yn = if j < 7 {
                Some(row(here, n + 8))
            } else {
                ty.map(|t| row(t, i * 64))
            };
            let zlast = tz.map(|t| t[n].z);
            let o: &mut [f32; 8] = (&mut out[n..n + 8]).try_into().expect("row");
            for k in 0..8 {
                let mut d = 0.0;
                if let Some(xn) = &xn {
                    d += xn[k].x - h[k].x;
                }
                if let Some(yn) = &yn {
                    d += yn[k].y - h[k].y;
                }
                let zn = if k < 7 {
                    Some(h[(k + 1).min(7)].z)
                } else {
                    zlast
                };
                if let Some(zn) = zn {
                    d += zn - h[k].z;
                }
                o[k] = d * inv_dx;
            }
        }
    }
}

/// Divergence of the MAC velocity on fluid cells (0 elsewhere), 1/s.
pub fn divergence(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    vel: &Field<Vec3>,
    out: &mut Field<f32>,
) {
    let inv_dx = 1.0 / topo.transform.voxel_size;
    par_tiles(topo, out, |s, _, tile| {
        let fl = &cells.fluid[s];
        div_tile(vel, nb, s, inv_dx, tile);
        for (n, o) in tile.iter_mut().enumerate() {
            if !fl.get(n) {
                *o = 0.0;
            }
        }
    });
}

/// The 7-point row kernel on a face-padded block of edge M
/// ([`gather_faces`]): the M values of the row from index `c` and the
/// sums of their six neighbours, added −x, +x, −y, +y, −z, +z (every
/// level's operator is `D·x − scale·sum` on its own cells).
#[inline(always)]
pub fn stencil_row<const M: usize>(pad: &[f32; FACE_BLOCK_LEN], c: usize) -> [[f32; M]; 2] {
    let p = M + 2;
    let row = |o: usize| -> &[f32; M] { pad[o..o + M].try_into().expect("row") };
    let (xm, xp, ym, yp) = (row(c - p * p), row(c + p * p), row(c - p), row(c + p));
    let (zm, centre, zp) = (row(c - 1), row(c), row(c + 1));
    let mut out = [[0.0; M]; 2];
    for k in 0..M {
        out[0][k] = centre[k];
        out[1][k] = xm[k] + xp[k] + ym[k] + yp[k] + zm[k] + zp[k];
    }
    out
}

/// q = A x on cells with an equation (0 elsewhere), returning x·q from
/// per-tile f64 partial sums added in slot order (each row of 8 summed in
/// f32 first). `x` is read through a padded copy per tile, so a source
/// such as z + βd is formed on the fly. Every vector the solves use is
/// zero off the equations, so a neighbour's value enters the sum without
/// checking its kind.
pub fn apply(
    nb: &Neighbours,
    dg: &Diagonal,
    x: &(impl RowSource<8> + Sync),
    q: &mut Field<f32>,
) -> f64 {
    let dg = dg.tiles();
    let parts: Vec<f64> = q
        .tiles_mut()
        .par_iter_mut()
        .enumerate()
        .map_init(
            || Box::new([0.0f32; FACE_BLOCK_LEN]),
            |pad, (s, tile)| {
                gather_faces::<8>(s, nb.of(s), x, pad);
                let dgs = &dg[s];
                let mut part = 0.0f64;
                for i in 0..8 {
                    for j in 0..8 {
                        let n = i * 64 + j * 8;
                        let [centre, sum] = stencil_row::<8>(pad, face_index::<8>(i + 1, j + 1, 1));
                        let ds: &[u8; 8] = dgs[n..n + 8].try_into().expect("row");
                        let out: &mut [f32; 8] = (&mut tile[n..n + 8]).try_into().expect("row");
                        let mut prod = [0.0f32; 8];
                        for k in 0..8 {
                            let d = ds[k] as f32;
                            let v = if d > 0.0 { d * centre[k] - sum[k] } else { 0.0 };
                            out[k] = v;
                            prod[k] = v * centre[k];
                        }
                        let mut row = 0.0f32;
                        for v in prod {
                            row += v;
                        }
                        part += row as f64;
                    }
                }
                part
            },
        )
        .collect();
    parts.iter().sum()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::grid::Transform;
    use crate::pyro::sources::SphereCollider;
    use crate::tools::noise::random01;
    use glam::IVec3;

    /// 4³ tiles with a sphere inside, random velocities, and random values
    /// on the fluid cells (the CG tests' fixture too).
    pub(crate) fn setup() -> (Topology, Neighbours, Cells, Field<Vec3>, Field<f32>) {
        let n = 4;
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles((0..n * n * n).map(|i| IVec3::new(i % n, (i / n) % n, i / (n * n))));
        let nb = Neighbours::new(&topo);
        let sphere = SphereCollider {
            centre: Vec3::splat(1.2),
            radius: 0.7,
            velocity: Vec3::ZERO,
        };
        let cells = Cells::classify(&topo, &nb, &[&sphere]);
        let mut vel = Field::new(&topo, Vec3::ZERO);
        let mut x = Field::new(&topo, 0.0f32);
        for (s, (vt, xt)) in vel.tiles_mut().iter_mut().zip(x.tiles_mut()).enumerate() {
            for n in 0..512 {
                let r = |k: u64| random01(k, (s * 512 + n) as u64) - 0.5;
                vt[n] = Vec3::new(r(1), r(2), r(3));
                xt[n] = if cells.fluid[s].get(n) { r(4) } else { 0.0 };
            }
        }
        (topo, nb, cells, vel, x)
    }

    #[test]
    fn solid_cells_equal_a_test_of_every_voxel() {
        // Tiles deep inside, cut by and far from two spheres, one of them
        // big enough to hold whole tiles.
        let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
        topo.insert_tiles((0..6 * 6 * 6).map(|i| IVec3::new(i % 6, (i / 6) % 6, i / 36)));
        let nb = Neighbours::new(&topo);
        let big = SphereCollider {
            centre: Vec3::splat(1.1),
            radius: 0.9,
            velocity: Vec3::ZERO,
        };
        let small = SphereCollider {
            centre: Vec3::new(2.0, 0.3, 0.4),
            radius: 0.27,
            velocity: Vec3::ZERO,
        };
        let colliders: [&dyn Collider; 2] = [&big, &small];
        let cells = Cells::classify(&topo, &nb, &colliders);
        let t = topo.transform;
        let (mut solid, mut full) = (0, 0);
        for (s, &c) in topo.coords().iter().enumerate() {
            full += cells.solid[s].is_full() as usize;
            for n in 0..512 {
                let p = t.index_to_world(crate::grid::tile_origin(c) + offset_to_local(n));
                let want = inside(&colliders, p).is_some();
                assert_eq!(cells.solid[s].get(n), want, "tile {c} voxel {n}");
                solid += want as usize;
            }
        }
        assert!(
            full > 0 && solid > full * 512,
            "{full} full tiles, {solid} solid voxels"
        );
    }

    #[test]
    fn row_divergence_matches_the_lookups() {
        let (topo, nb, _, vel, _) = setup();
        let mut rows = 0;
        for s in 0..topo.len() {
            let mut out = [0.0f32; 512];
            div_tile(&vel, &nb, s, 10.0, &mut out);
            rows += nb.of(s).iter().step_by(2).any(|&t| t == u32::MAX) as usize;
            for (n, &d) in out.iter().enumerate() {
                assert_eq!(d.to_bits(), div_at(&vel, &nb, s, n, 10.0).to_bits());
            }
        }
        assert_eq!(rows, 64 - 27, "tiles missing a neighbour");
    }

    #[test]
    fn operator_matches_the_lookups() {
        let (topo, nb, cells, _, mut x) = setup();
        let dg = Diagonal::new(&nb, &cells);
        // A fluid cell off the equations keeps x = 0, as in every solve.
        for (xs, ds) in x.tiles_mut().iter_mut().zip(dg.tiles()) {
            for (v, &d) in xs.iter_mut().zip(ds) {
                if d == 0 {
                    *v = 0.0;
                }
            }
        }
        let mut q = x.clone();
        let xq = apply(&nb, &dg, &x, &mut q);
        let (mut dot, mut walled) = (0.0f64, 0);
        for s in 0..topo.len() {
            for n in 0..512 {
                let l = offset_to_local(n);
                let d = dg.tiles()[s][n];
                let solid_next = (0..6).filter(|&k| cells.is_solid(nb.step(s, l, k))).count();
                if cells.fluid[s].get(n) {
                    assert_eq!(d as usize, 6 - solid_next, "slot {s} offset {n}");
                }
                walled += (cells.fluid[s].get(n) && solid_next > 0) as usize;
                let want = if d > 0 {
                    let mut sum = 0.0f32;
                    for k in [1, 0, 3, 2, 5, 4] {
                        if let Some((s2, o2)) = nb.step(s, l, k) {
                            sum += x.tiles()[s2][o2];
                        }
                    }
                    d as f32 * x.tiles()[s][n] - sum
                } else {
                    0.0
                };
                assert_eq!(
                    q.tiles()[s][n].to_bits(),
                    want.to_bits(),
                    "slot {s} offset {n}"
                );
                dot += (want * x.tiles()[s][n]) as f64;
            }
        }
        assert!(walled > 0, "some fluid cells touch the sphere");
        assert!((xq - dot).abs() <= 1e-4 * dot.abs(), "{xq} {dot}");
    }
}
