//! Parallel per-tile loops over the fields of one topology: each tile is
//! written by one task and sums are combined in slot order, so results never
//! depend on the thread count. Each loop checks every field it is given is
//! laid out for its topology ([`Field::assert_on`]).
//!
//! ```
//! use firehair::grid::par::{par_tiles, tile_sums};
//! use firehair::grid::{Field, Topology, Transform};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO, IVec3::X]);
//! let mut f = Field::new(&topo, 0.0f32);
//! par_tiles(&topo, &mut f, |slot, _, t| t.fill(slot as f32));
//! assert_eq!(tile_sums(&topo, |s, _| f.tiles()[s].iter().map(|&v| v as f64).sum()), 512.0);
//! ```

use glam::IVec3;
use rayon::prelude::*;

use crate::grid::field::Tile;
use crate::grid::{tile_origin, Field, GridValue, Topology};

/// Runs `f(slot, tile origin, tile)` over every tile of `out` in parallel.
#[track_caller]
pub fn par_tiles<T: GridValue>(
    topo: &Topology,
    out: &mut Field<T>,
    f: impl Fn(usize, IVec3, &mut Tile<T>) + Sync + Send,
) {
    out.assert_on(topo);
    let coords = topo.coords();
    out.tiles_mut()
        .par_iter_mut()
        .enumerate()
        .for_each(|(s, t)| f(s, tile_origin(coords[s]), t));
}

/// [`par_tiles`] with scratch `S` made by `init` once per rayon job (not
/// per tile) and handed to `f` first.
#[track_caller]
pub fn par_tiles_init<T: GridValue, S>(
    topo: &Topology,
    out: &mut Field<T>,
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize, IVec3, &mut Tile<T>) + Sync + Send,
) {
    out.assert_on(topo);
    let coords = topo.coords();
    out.tiles_mut()
        .par_iter_mut()
        .enumerate()
        .for_each_init(init, |scratch, (s, t)| {
            f(scratch, s, tile_origin(coords[s]), t)
        });
}

/// Runs `f(slot, tile origin, tiles)` over every tile in parallel, with
/// that tile of each field of `outs` (in order) writable: one pass that
/// writes several fields computes their shared inputs once.
#[track_caller]
pub fn par_tiles_many<T: GridValue>(
    topo: &Topology,
    outs: &mut [&mut Field<T>],
    f: impl Fn(usize, IVec3, &mut [&mut Tile<T>]) + Sync + Send,
) {
    par_tiles_many_init(topo, outs, || (), |_, s, o, t| f(s, o, t));
}

/// [`par_tiles_many`] with scratch `S` made by `init` once per rayon job
/// (not per tile) and handed to `f` first.
#[track_caller]
pub fn par_tiles_many_init<T: GridValue, S>(
    topo: &Topology,
    outs: &mut [&mut Field<T>],
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize, IVec3, &mut [&mut Tile<T>]) + Sync + Send,
) {
    for o in outs.iter() {
        o.assert_on(topo);
    }
    let coords = topo.coords();
    let mut rows: Vec<Vec<&mut Tile<T>>> = (0..coords.len())
        .map(|_| Vec::with_capacity(outs.len()))
        .collect();
    for o in outs.iter_mut() {
        for (row, t) in rows.iter_mut().zip(o.tiles_mut().iter_mut()) {
            row.push(t);
        }
    }
    rows.par_iter_mut()
        .enumerate()
        .for_each_init(init, |scratch, (s, row)| {
            f(scratch, s, tile_origin(coords[s]), row)
        });
}

/// Writes the three component fields `[x, y, z]` into the vector field `v`.
#[track_caller]
pub fn set_components(topo: &Topology, v: &mut Field<glam::Vec3>, [x, y, z]: [&Field<f32>; 3]) {
    for c in [x, y, z] {
        c.assert_on(topo);
    }
    par_tiles(topo, v, |s, _, tile| {
        let (x, y, z) = (&x.tiles()[s], &y.tiles()[s], &z.tiles()[s]);
        for (n, v) in tile.iter_mut().enumerate() {
            *v = glam::Vec3::new(x[n], y[n], z[n]);
        }
    });
}

/// Per-tile partial sums combined serially in slot order (deterministic).
pub fn tile_sums(topo: &Topology, f: impl Fn(usize, IVec3) -> f64 + Sync + Send) -> f64 {
    let parts: Vec<f64> = topo
        .coords()
        .par_iter()
        .enumerate()
        .map(|(s, &c)| f(s, tile_origin(c)))
        .collect();
    parts.iter().sum()
}

/// Runs `f(slot, tile)` over every tile of `out` in parallel and sums the
/// per-tile results serially in slot order (a fused update + dot product).
pub fn par_tiles_sum<T: GridValue>(
    out: &mut Field<T>,
    f: impl Fn(usize, &mut Tile<T>) -> f64 + Sync + Send,
) -> f64 {
    let parts: Vec<f64> = out
        .tiles_mut()
        .par_iter_mut()
        .enumerate()
        .map(|(s, t)| f(s, t))
        .collect();
    parts.iter().sum()
}

/// Largest per-tile value (max is order independent).
pub fn tile_max(topo: &Topology, f: impl Fn(usize, IVec3) -> f32 + Sync + Send) -> f32 {
    topo.coords()
        .par_iter()
        .enumerate()
        .map(|(s, &c)| f(s, tile_origin(c)))
        .reduce(|| 0.0, f32::max)
}
