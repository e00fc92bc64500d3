//! Advection by the MacCormack scheme of Selle, Fedkiw, Kim, Liu & Rossignac
//! (2008), "An Unconditionally Stable MacCormack Method", J. Sci. Comput.
//! 35, 350–371.
//!
//! A field φ is carried by the velocity u over one step; k = Δt/Δx turns
//! velocity into voxels. At each lattice point x, with u read exactly at x
//! and φ sampled trilinearly:
//!
//! ```text
//! φ̂(x)    = φⁿ(x − k·u(x))             backward: semi-Lagrangian
//! φ̂̂(x)    = φ̂(x + k·u(x))              forward, from φ̂
//! φⁿ⁺¹(x) = φ̂(x) + ½ (φⁿ(x) − φ̂̂(x))    cancels the leading error
//! ```
//!
//! Where φⁿ⁺¹ leaves the range of the eight values of φⁿ the backtrace
//! sampled it is limited, so the scheme stays unconditionally stable:
//! [`Scheme::MacCormack`] clamps it to that range (keeps peaks best),
//! [`Scheme::MacCormackRevert`] rejects it and keeps the semi-Lagrangian φ̂
//! there (Selle's revert; conserves mass a little better, erodes peaks
//! more). `tests/pyro_advection.rs` prints both.
//!
//! Velocity is staggered: component `a` of voxel `ijk` lives at the face
//! `ijk − ½eₐ`, so each component is advected on its own shifted lattice.
//!
//! The code follows the equations: `trace` is the backtrace (the one place
//! an RK2 trace would change), `backward` gives φ̂, `correct` gives the
//! limited φⁿ⁺¹ (`limit_lanes`), `advect_group` runs them in order (another
//! scheme such as BFECC would be another arm there). The row
//! kernels they call work on eight voxels at once (see the
//! [module](super) overview); every fast path is tested bit for bit against
//! a scalar reference beside it.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::advection::selle2008_maccormack::{advect_scalar, Scheme};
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

use super::gathers::{Component, Lattice, VelTiles};
use super::lanes::{row_position, Lanes, LANES};
use super::row_cells::{dot, range, Corners, RowCells};
use super::scratch::{empty_tiles, Group, Scratch, Step, MAX_GROUP};
use super::simd::limit_lanes;
use super::velocity_rows::row_velocity;
use crate::grid::block::LEAF_BLOCK_INDEX;
use crate::grid::field::Tile;
use crate::grid::par::{par_tiles_many_init, set_components};
use crate::grid::{offset_to_local, tile_origin, Field, Topology};
use crate::pyro::scratch::{AdvectFields, PyroScratch};

pub use crate::pyro::parameters::Scheme;

/// The trace of the row of voxels at tile-local `l` (x, y; z = 0..8 in
/// the lanes) on lattice `axis`: how far, in voxels per axis, each voxel
/// moves over the step, d = k·u(x) with u read at the lattice point itself
/// (Selle's first-order trace). The backward pass samples at x − d, the
/// correction's forward trace at x + d. An RK2 (midpoint) trace would
/// change only this function.
#[inline(always)]
fn trace(vt: &VelTiles<'_>, l: IVec3, axis: Option<usize>, k: f32) -> [Lanes; 3] {
    row_velocity(vt, l.x, l.y, axis, k)
}

/// Advects a group of lattices: the backward pass into `fwd`, then
/// (MacCormack) the corrected value into `out`; semi-Lagrangian writes
/// `out` directly. See [`backward`] and [`correct`].
fn advect_group<'a, L: Lattice>(
    step: &Step<'_>,
    group: &Group<'_, L>,
    fwd: &mut [&'a mut Field<f32>],
    out: &mut [&'a mut Field<f32>],
) {
    if step.scheme == Scheme::SemiLagrangian {
        backward(step, group, out);
        return;
    }
    backward(step, group, fwd);
    let fwd: Vec<&Field<f32>> = fwd.iter().map(|f| &**f).collect();
    correct(step, group, &fwd, out);
}

/// Semi-Lagrangian pass, φ̂: each lattice of `group` sampled at its
/// backtrace into `out[f]`. Consecutive lattices on the same axis share one
/// backtrace (all scalars); the three velocity components each take their
/// own but share the tile loop and the ring's velocity tiles.
///
/// A tile whose whole ring is empty (`group.empty`) stays empty (the
/// backtrace stays inside the ring when [`reach`] < 7 voxels), so its
/// sampling is skipped.
///
/// Per tile each live source is copied into a padded block once; a cell
/// whose corners lie in the block reads them there, any other one tile by
/// tile: the same values, summed in the same order, so the result does not
/// depend on which path ran.
fn backward<L: Lattice>(step: &Step<'_>, group: &Group<'_, L>, out: &mut [&mut Field<f32>]) {
    let init = || Scratch::new(group.len(), false);
    let bg = [step.vel.background; 512];
    let (srcs, axes, k) = (group.srcs, group.axes, step.k);
    par_tiles_many_init(step.topo, out, init, |scr, slot, origin, tiles| {
        let Some((ring, live, vt)) = scr.load(step, group, &bg, slot, None, tiles) else {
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
                let axis = axes[f];
                if cells.as_ref().map_or(true, |c: &(_, _)| c.0 != axis) {
                    let d = trace(&vt, l, axis, k);
                    cells = Some((axis, RowCells::new(&p, &d, false)));
                }
                let (_, c) = cells.as_ref().expect("cells");
                let row: &mut Lanes = (&mut t[n0..n0 + LANES]).try_into().expect("row");
                *row = c.sample(&scr.src[f]);
                if !c.all_inside() {
                    for lane in (0..LANES).filter(|&z| !c.inside[z]) {
                        let cell = c.cell(lane);
                        let at = Corners::new(origin, &cell);
                        let corners = at.read(&ring, &scr.src[f], srcs[f]);
                        row[lane] = dot(&cell.weight, &corners);
                    }
                }
            }
        }
    });
}

/// MacCormack pass, φⁿ⁺¹: the forward trace of φ̂ (`fwd[f]`) corrects it,
/// limited to the range of the backtrace corners of φⁿ (`srcs[f]`),
/// into `out[f]`.
fn correct<L: Lattice>(
    step: &Step<'_>,
    group: &Group<'_, L>,
    fwd: &[&Field<f32>],
    out: &mut [&mut Field<f32>],
) {
    let init = || Scratch::new(group.len(), true);
    let bg = [step.vel.background; 512];
    par_tiles_many_init(step.topo, out, init, |scr, slot, _, tiles| {
        correct_tile(step, group, fwd, &bg, scr, slot, tiles)
    });
}

/// [`correct`] of the tile at `slot` (`bg`: a tile of the velocity
/// background). Kept out of line: inlined into the rayon closure, the pass
/// took about a quarter more instructions (callgrind).
#[inline(never)]
fn correct_tile<L: Lattice>(
    step: &Step<'_>,
    group: &Group<'_, L>,
    fwd: &[&Field<f32>],
    bg: &Tile<Vec3>,
    scr: &mut Scratch,
    slot: usize,
    tiles: &mut [&mut Tile<f32>],
) {
    let (srcs, axes, k) = (group.srcs, group.axes, step.k);
    let revert = step.scheme == Scheme::MacCormackRevert;
    let origin = tile_origin(step.topo.coords()[slot]);
    let Some((ring, live, vt)) = scr.load(step, group, bg, slot, Some(fwd), tiles) else {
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
            let axis = axes[f];
            if cells.as_ref().map_or(true, |c: &(_, _, _)| c.0 != axis) {
                let d = trace(&vt, l, axis, k);
                let back = RowCells::new(&p, &d, false);
                let ahead = RowCells::new(&p, &d, true);
                cells = Some((axis, back, ahead));
            }
            let (_, back, ahead) = cells.as_ref().expect("cells");
            let (src, fb) = (&scr.src[f], &scr.fwd[f]);
            let hat: &Lanes = fb.values()[i0..i0 + LANES].try_into().expect("row");
            let here: &Lanes = src.values()[i0..i0 + LANES].try_into().expect("row");
            // The range of φⁿ's backtrace corners and φ̂ at the forward trace.
            let (mut lo, mut hi) = back.range(src);
            let mut again = ahead.sample(fb);
            if !(back.all_inside() && ahead.all_inside()) {
                // The rare cells leaving the block: their corners read tile
                // by tile.
                for lane in (0..LANES).filter(|&z| !(back.inside[z] && ahead.inside[z])) {
                    let (b, a) = (back.cell(lane), ahead.cell(lane));
                    let b = Corners::new(origin, &b).read(&ring, src, srcs[f]);
                    let c = Corners::new(origin, &a).read(&ring, fb, fwd[f]);
                    (lo[lane], hi[lane]) = range(&b);
                    again[lane] = dot(&a.weight, &c);
                }
            }
            let row: &mut Lanes = (&mut t[n0..n0 + LANES]).try_into().expect("row");
            *row = limit_lanes(hat, here, &again, &lo, &hi, revert);
        }
    }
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
    vel.assert_on(topo);
    src.assert_on(topo);
    let step = Step {
        topo,
        vel,
        k,
        scheme,
    };
    let empty = (reach(vel, k) < 7.0).then(|| vec![empty_tiles(src)]);
    let srcs = [src];
    let group = Group::new(&srcs, &[None], empty.as_deref());
    advect_group(&step, &group, &mut [tmp], &mut [out]);
}

/// Advects several cell-centred scalars in place, sharing each voxel's
/// backtrace between them. Semi-Lagrangian takes four at a time (one
/// scratch field each). MacCormack takes three at a time through the
/// backward pass (φ̂ into the three `hat` fields), then corrects the first
/// into `next`; swapped into place it frees its old field, so the other two
/// are corrected together (into the first's spent φ̂ and its old field);
/// fewer than three go as one group (φ̂ and φⁿ⁺¹ in two fields each).
pub fn advect_scalars(
    topo: &Topology,
    vel: &Field<Vec3>,
    fields: &mut [&mut Field<f32>],
    scratch: &mut PyroScratch,
    k: f32,
    scheme: Scheme,
) {
    vel.assert_on(topo);
    for f in fields.iter() {
        f.assert_on(topo);
    }
    let step = Step {
        topo,
        vel,
        k,
        scheme,
    };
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
        let AdvectFields {
            hat: [hat_a, hat_b, hat_c],
            next,
        } = scratch.advection();
        if scheme == Scheme::SemiLagrangian {
            // φ̂ is the result: one field per scalar.
            let srcs: Vec<&Field<f32>> = group.iter().map(|f| &**f).collect();
            let mut out = vec![hat_a, hat_b, hat_c, next];
            out.truncate(n);
            backward(&step, &Group::new(&srcs, &axes[..n], empty), &mut out);
            for (f, o) in group.iter_mut().zip(out) {
                std::mem::swap(*f, o);
            }
        } else if n == 3 {
            let [a, b, c] = group else {
                unreachable!("three fields")
            };
            let next_a = next;
            {
                let srcs: [&Field<f32>; 3] = [a, b, c];
                let g = Group::new(&srcs, &axes[..3], empty);
                backward(&step, &g, &mut [hat_a, hat_b, hat_c]);
                correct(&step, &g.part(0..1), &[hat_a], &mut [next_a]);
            }
            std::mem::swap(*a, next_a);
            // `next_a` now holds the old `a`: free, as is `hat_a` (spent).
            let (next_b, next_c) = (hat_a, next_a);
            let srcs: [&Field<f32>; 2] = [b, c];
            let g = Group::new(&srcs, &axes[..2], empty.map(|e| &e[1..]));
            correct(&step, &g, &[hat_b, hat_c], &mut [next_b, next_c]);
            std::mem::swap(*b, next_b);
            std::mem::swap(*c, next_c);
        } else {
            // One or two scalars: φ̂ into the first two fields, φⁿ⁺¹ into the others.
            let srcs: Vec<&Field<f32>> = group.iter().map(|f| &**f).collect();
            let (mut fwd, mut out) = (vec![hat_a, hat_b], vec![hat_c, next]);
            fwd.truncate(n);
            out.truncate(n);
            let g = Group::new(&srcs, &axes[..n], empty);
            advect_group(&step, &g, &mut fwd, &mut out);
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
/// needs (x into `next`, y into x's spent φ̂, z into y's).
pub fn advect_velocity(
    topo: &Topology,
    vel: &mut Field<Vec3>,
    scratch: &mut PyroScratch,
    k: f32,
    scheme: Scheme,
) {
    vel.assert_on(topo);
    let axes = [Some(0), Some(1), Some(2)];
    let AdvectFields {
        hat: [hat_x, hat_y, hat_z],
        next,
    } = scratch.advection();
    let new = {
        let v = &*vel;
        let step = Step {
            topo,
            vel: v,
            k,
            scheme,
        };
        let bg = [v.background; 512];
        let comps = [0, 1, 2].map(|a| Component(v, a, &bg));
        let srcs: Vec<&Component<'_>> = comps.iter().collect();
        let g = Group::new(&srcs, &axes, None);
        backward(&step, &g, &mut [&mut *hat_x, &mut *hat_y, &mut *hat_z]);
        if scheme == Scheme::SemiLagrangian {
            // φ̂ is the result.
            [&*hat_x, &*hat_y, &*hat_z]
        } else {
            let c = |a: usize, fwd: &Field<f32>, out: &mut Field<f32>| {
                correct(&step, &g.part(a..a + 1), &[fwd], &mut [out])
            };
            let new_x = next;
            c(0, hat_x, new_x);
            let new_y = hat_x; // x's φ̂ is spent
            c(1, hat_y, new_y);
            let new_z = hat_y; // y's φ̂ is spent
            c(2, hat_z, new_z);
            [&*new_x, &*new_y, &*new_z]
        }
    };
    set_components(topo, vel, new);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;
    use crate::pyro::advection::fixtures::region;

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
            let mut scratch = PyroScratch::new(&topo);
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
        let mut s = PyroScratch::new(&topo);
        advect_velocity(&topo, &mut vel, &mut s, 1.0, Scheme::MacCormack);
        // Centre tile is far from the edge (background 0) for one step.
        let v = vel.get(&topo, IVec3::new(12, 12, 12));
        assert!(
            (v - Vec3::new(0.3, -0.2, 0.1)).abs().max_element() < 1e-6,
            "{v}"
        );
    }
}
