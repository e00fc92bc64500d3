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

use crate::grid::block::{block_index, Block, TileRing, STRIDE};
use crate::grid::field::Tile;
use crate::grid::{offset_to_local, voxel_offset, Field, Topology};
use crate::pyro::state::block_centre_velocity;
use crate::pyro::voxels::{par_tiles_many, set_components};

pub use crate::pyro::parameters::Scheme;

/// A scalar lattice read by tile slot and leaf offset: a scalar field or
/// one component of the MAC velocity.
trait Lattice: Sync {
    fn at(&self, slot: usize, offset: usize) -> f32;
    fn background(&self) -> f32;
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
}

/// Component `.1` of a vector field.
struct Component<'a>(&'a Field<Vec3>, usize);

impl Lattice for Component<'_> {
    #[inline]
    fn at(&self, slot: usize, offset: usize) -> f32 {
        self.0.tiles()[slot][offset][self.1]
    }
    #[inline]
    fn background(&self) -> f32 {
        self.0.background[self.1]
    }
}

/// ⌊x⌋ without a libm call.
#[inline]
fn floor_i(x: f32) -> i32 {
    let t = x as i32;
    t - (x < t as f32) as i32
}

/// The eight lattice corners around a sample point and their trilinear
/// weights, found once and read for every field advected along the same
/// backtrace.
struct Stencil {
    slot: [u32; 8],
    offset: [u16; 8],
    weight: [f32; 8],
}

impl Stencil {
    /// The stencil of lattice position `q` (index space).
    #[inline(always)]
    fn new(ring: &TileRing<'_>, q: Vec3) -> Self {
        let b = IVec3::new(floor_i(q.x), floor_i(q.y), floor_i(q.z));
        let f = q - b.as_vec3();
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
        Self {
            slot,
            offset,
            weight,
        }
    }

    #[inline]
    fn corner<L: Lattice>(&self, l: &L, n: usize) -> f32 {
        if self.slot[n] == u32::MAX {
            l.background()
        } else {
            l.at(self.slot[n] as usize, self.offset[n] as usize)
        }
    }

    /// Trilinear value.
    #[inline]
    fn value<L: Lattice>(&self, l: &L) -> f32 {
        (0..8).map(|n| self.weight[n] * self.corner(l, n)).sum()
    }

    /// Minimum and maximum of the eight corners.
    #[inline]
    fn range<L: Lattice>(&self, l: &L) -> (f32, f32) {
        (0..8).fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), n| {
            let c = self.corner(l, n);
            (lo.min(c), hi.max(c))
        })
    }
}

/// Velocity at the lattice point of local voxel `l` (block index `i`): the
/// voxel centre (`axis` None) or the face `ijk − ½eₐ`, read directly from
/// the faces around it: the own component is the face itself, the others
/// the mean of the four faces around it.
#[inline]
fn lattice_velocity(b: &Block<Vec3>, i: usize, axis: Option<usize>) -> Vec3 {
    let c = b.at(i);
    match axis {
        None => block_centre_velocity(b, i),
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
/// with the background; `None` when no source is live.
fn clear_dead<L: Lattice>(
    tiles: &mut [&mut crate::grid::field::Tile<f32>],
    srcs: &[&L],
    live: Vec<bool>,
) -> Option<Vec<bool>> {
    for (f, t) in tiles.iter_mut().enumerate() {
        if !live[f] {
            t.fill(srcs[f].background());
        }
    }
    live.contains(&true).then_some(live)
}

/// Advects a group of lattices that share one backtrace (all scalars, or
/// one velocity component): the forward pass into `fwd`, then (MacCormack)
/// the corrected value into `out`; semi-Lagrangian writes `out` directly.
/// `empty` marks tiles of each source holding only the background; a tile
/// whose whole ring is empty stays empty (the backtrace stays inside the
/// ring when `reach` < 7 voxels), so its sampling is skipped.
#[allow(clippy::too_many_arguments)]
fn advect_group<'a, L: Lattice>(
    topo: &Topology,
    vel: &Field<Vec3>,
    srcs: &[&L],
    axis: Option<usize>,
    fwd: &mut [&'a mut Field<f32>],
    out: &mut [&'a mut Field<f32>],
    empty: Option<&[Vec<bool>]>,
    k: f32,
    scheme: Scheme,
) {
    let m = srcs.len();
    // Which sources a tile must sample.
    let live = |ring: &TileRing<'_>| -> Vec<bool> {
        (0..m)
            .map(|f| empty.map_or(true, |e| !ring_empty(ring, &e[f])))
            .collect()
    };
    let first: &mut [&'a mut Field<f32>] = if scheme == Scheme::SemiLagrangian {
        &mut *out
    } else {
        &mut *fwd
    };
    par_tiles_many(topo, first, |slot, origin, tiles| {
        let ring = TileRing::new(topo, topo.coords()[slot]);
        let Some(live) = clear_dead(tiles, srcs, live(&ring)) else {
            return;
        };
        let vb = Block::gather(&ring, vel);
        for n in 0..512 {
            let l = offset_to_local(n);
            let v = lattice_velocity(&vb, block_index(l), axis);
            let st = Stencil::new(&ring, (origin + l).as_vec3() - k * v);
            for (f, t) in tiles.iter_mut().enumerate() {
                if live[f] {
                    t[n] = st.value(srcs[f]);
                }
            }
        }
    });
    if scheme == Scheme::SemiLagrangian {
        return;
    }
    let fwd: Vec<&Field<f32>> = fwd.iter().map(|f| &**f).collect();
    par_tiles_many(topo, out, |slot, origin, tiles| {
        let ring = TileRing::new(topo, topo.coords()[slot]);
        let Some(live) = clear_dead(tiles, srcs, live(&ring)) else {
            return;
        };
        let vb = Block::gather(&ring, vel);
        for n in 0..512 {
            let l = offset_to_local(n);
            let v = k * lattice_velocity(&vb, block_index(l), axis);
            let p = (origin + l).as_vec3();
            let (back, ahead) = (Stencil::new(&ring, p - v), Stencil::new(&ring, p + v));
            for (f, t) in tiles.iter_mut().enumerate() {
                if !live[f] {
                    continue;
                }
                let hat = fwd[f].tiles()[slot][n];
                let (lo, hi) = back.range(srcs[f]);
                let again = ahead.value(fwd[f]);
                let corrected = hat + 0.5 * (srcs[f].at(slot, n) - again);
                t[n] = if scheme == Scheme::MacCormackRevert {
                    if corrected < lo || corrected > hi {
                        hat
                    } else {
                        corrected
                    }
                } else {
                    corrected.clamp(lo, hi)
                };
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
        None,
        &mut [tmp],
        &mut [out],
        empty.as_deref(),
        k,
        scheme,
    );
}

/// Advects several cell-centred scalars in place, sharing each voxel's
/// backtrace between them (two at a time: each needs two of the four
/// scratch fields; four at a time for semi-Lagrangian).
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
        2
    };
    for group in fields.chunks_mut(per) {
        let n = group.len();
        let empty: Option<Vec<Vec<bool>>> =
            skip.then(|| group.iter().map(|f| empty_tiles(f)).collect());
        let [a, b, c, d] = &mut *scratch;
        let (mut fwd, mut out): (Vec<&mut Field<f32>>, Vec<&mut Field<f32>>) = if per == 4 {
            (Vec::new(), vec![a, b, c, d])
        } else {
            (vec![a, b], vec![c, d])
        };
        fwd.truncate(n.min(fwd.len()));
        out.truncate(n);
        {
            let srcs: Vec<&Field<f32>> = group.iter().map(|f| &**f).collect();
            advect_group(
                topo,
                vel,
                &srcs,
                None,
                &mut fwd,
                &mut out,
                empty.as_deref(),
                k,
                scheme,
            );
        }
        for (f, o) in group.iter_mut().zip(out) {
            std::mem::swap(*f, o);
        }
    }
}

/// Advects the MAC velocity by itself; needs four scratch fields.
pub fn advect_velocity(
    topo: &Topology,
    vel: &mut Field<Vec3>,
    scratch: &mut [Field<f32>; 4],
    k: f32,
    scheme: Scheme,
) {
    let [fwd, ox, oy, oz] = scratch;
    for (a, out) in [ox, oy, oz].into_iter().enumerate() {
        advect_group(
            topo,
            vel,
            &[&Component(vel, a)],
            Some(a),
            &mut [&mut *fwd],
            &mut [out],
            None,
            k,
            scheme,
        );
    }
    let [_, ox, oy, oz] = &*scratch;
    set_components(topo, vel, [ox, oy, oz]);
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
            let st = Stencil::new(&ring, q);
            let want = 0.5 * q.x - 0.25 * q.y + 2.0 * q.z;
            assert!(
                (st.value(&f) - want).abs() < 1e-4,
                "{q}: {} vs {want}",
                st.value(&f)
            );
            assert!((st.weight.iter().sum::<f32>() - 1.0).abs() < 1e-6);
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
