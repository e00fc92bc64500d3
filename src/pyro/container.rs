//! The dynamically resizing container: before each substep the pyro region
//! becomes the tiles where density, flame, fuel or temperature exceed
//! `activation_threshold`, plus the tiles every source touches, dilated by
//! `padding` voxels and by how far the flow can travel this substep; tiles
//! outside that set are retired. Fuel too cold to burn decays
//! ([`crate::pyro::combustion`], `cold_fuel_decay`), so the invisible fuel a
//! moving fire leaves behind lets its tiles go: the region follows the fire.
//!
//! Growth is limited to a world box, voxel by voxel ([`world_box`]), and a
//! budget of allocated voxels: over it, `error` stops the run and `clamp`
//! keeps exactly the budget's worth of tiles, padding farthest from the fire
//! first to go ([`budget`]).
//!
//! ```
//! use firehair::grid::{Topology, Transform};
//! use firehair::pyro::container::plan;
//! use firehair::pyro::{PyroParameters, PyroState, Sources};
//! use glam::{IVec3, Vec3};
//! let p = PyroParameters { voxel_size: 0.1, ..Default::default() };
//! let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
//! s.insert_tiles([IVec3::ZERO]);
//! s.density.fill(1.0);
//! let wanted = plan(&p, &s, &Sources::empty(s.topo.transform), 0.0).unwrap();
//! assert_eq!(wanted.len(), 27); // one full tile, padded by 4 voxels: its 26 neighbours join
//! ```

use glam::{IVec3, Vec3};
use hashbrown::HashMap;

use crate::grid::{
    offset_to_local, tile_of, tile_origin, Field, GridValue, Topology, TILE_DIM, TILE_VOXELS,
};
use crate::pyro::{BudgetMode, PyroParameters, PyroSolver, PyroState, Sources};

pub mod budget;
pub mod world_box;

pub use world_box::clip_to_box;

/// The container would exceed its budget: (voxels needed, budget).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverBudget(pub u64, pub u64);

/// A box of voxels, inclusive corners, pyro index space.
type VoxelBox = (IVec3, IVec3);

/// Per tile of `fields` (all on one topology): the local bounds (inclusive)
/// of the voxels whose magnitude exceeds `threshold` in any field.
fn live_bounds<T: GridValue>(fields: &[&Field<T>], threshold: f32) -> Vec<Option<VoxelBox>> {
    use rayon::prelude::*;
    let n = fields.first().map_or(0, |f| f.len());
    (0..n)
        .into_par_iter()
        .map(|s| {
            let mut b: Option<VoxelBox> = None;
            for f in fields {
                for (k, v) in f.tiles()[s].iter().enumerate() {
                    if v.magnitude() > threshold {
                        let l = offset_to_local(k);
                        b = Some(b.map_or((l, l), |(lo, hi)| (lo.min(l), hi.max(l))));
                    }
                }
            }
            b
        })
        .collect()
}

/// Voxel boxes (pyro index space) of the live voxels of `topo`'s tiles,
/// each with how many voxels its tile's fastest flow travels in `dt`.
fn field_boxes(state: &PyroState, threshold: f32, dt: f32) -> Vec<(VoxelBox, i32)> {
    let topo = &state.topo;
    let fields = [
        &state.density,
        &state.flame,
        &state.fuel,
        &state.temperature,
    ];
    let bounds = live_bounds(&fields, threshold);
    let speeds = state.vel.tile_magnitudes();
    let k = dt / topo.transform.voxel_size;
    topo.coords()
        .iter()
        .zip(bounds)
        .zip(speeds)
        .filter_map(|((&c, b), u)| {
            let (lo, hi) = b?;
            Some((
                (tile_origin(c) + lo, tile_origin(c) + hi),
                travel_voxels(u * k),
            ))
        })
        .collect()
}

/// Whole voxels covering a travel of `v` voxels (0 for none, capped).
fn travel_voxels(v: f32) -> i32 {
    v.ceil().clamp(0.0, 512.0) as i32
}

/// Voxel boxes (pyro index space) covering every source voxel above
/// `threshold`, per source tile.
fn source_boxes(sources: &Sources, topo: &Topology, threshold: f32) -> Vec<VoxelBox> {
    let scalars: Vec<&Field<f32>> = [&sources.fuel, &sources.temperature, &sources.density]
        .into_iter()
        .flatten()
        .collect();
    let mut bounds = if scalars.is_empty() {
        vec![None; sources.topo.len()]
    } else {
        live_bounds(&scalars, threshold)
    };
    if let Some(v) = &sources.vel {
        for (b, vb) in bounds.iter_mut().zip(live_bounds(&[v], threshold)) {
            *b = match (*b, vb) {
                (Some((a, c)), Some((d, e))) => Some((a.min(d), c.max(e))),
                (x, y) => x.or(y),
            };
        }
    }
    let (st, pt) = (sources.topo.transform, topo.transform);
    sources
        .topo
        .coords()
        .iter()
        .zip(bounds)
        .filter_map(|(&c, b)| {
            let (lo, hi) = b?;
            let lo = pt.world_to_index(st.index_to_world(tile_origin(c) + lo));
            let hi = pt.world_to_index(st.index_to_world(tile_origin(c) + hi));
            Some((lo.floor().as_ivec3(), hi.ceil().as_ivec3()))
        })
        .collect()
}

/// Whether any voxel centre of tile `c` lies in the world box.
fn in_bbox(p: &PyroParameters, topo: &Topology, c: IVec3) -> bool {
    let t = topo.transform;
    let lo = t.index_to_world(tile_origin(c));
    let hi = t.index_to_world(tile_origin(c) + IVec3::splat(TILE_DIM - 1));
    lo.cmple(p.bbox_max).all() && hi.cmpge(p.bbox_min).all()
}

/// Voxels between the box `lo..=hi` and the nearest voxel of tile `c`
/// (Chebyshev distance; 0 when the tile holds a voxel of the box).
fn gap(lo: IVec3, hi: IVec3, c: IVec3) -> i32 {
    let (o, e) = (tile_origin(c), tile_origin(c) + IVec3::splat(TILE_DIM - 1));
    (lo - e).max(o - hi).max(IVec3::ZERO).max_element()
}

/// Every tile (in the world box) within reach of a box, where a box reaches
/// `padding` plus its travel voxels, with its smallest gap to one: 0 for
/// the tiles of the fire and the sources themselves.
fn reach_tiles(
    p: &PyroParameters,
    topo: &Topology,
    boxes: &[(VoxelBox, i32)],
) -> Vec<(IVec3, i32)> {
    let mut gaps: HashMap<IVec3, i32> = HashMap::new();
    for &((lo, hi), travel) in boxes {
        let reach = p.padding as i32 + travel;
        let (a, b) = (
            tile_of(lo - IVec3::splat(reach)),
            tile_of(hi + IVec3::splat(reach)),
        );
        for x in a.x..=b.x {
            for y in a.y..=b.y {
                for z in a.z..=b.z {
                    let c = IVec3::new(x, y, z);
                    let g = gap(lo, hi, c);
                    match gaps.get_mut(&c) {
                        Some(old) => *old = (*old).min(g),
                        None if in_bbox(p, topo, c) => {
                            gaps.insert(c, g);
                        }
                        None => {}
                    }
                }
            }
        }
    }
    let mut tiles: Vec<(IVec3, i32)> = gaps.into_iter().collect();
    tiles.sort_by_key(|t| t.0.to_array());
    tiles
}

/// The tiles the container should hold for a substep of `dt` seconds: every
/// tile within `padding` voxels, plus how far the local flow travels in
/// `dt`, of a live voxel or a source voxel. Over the budget, `error` mode
/// fails; `clamp` keeps the budget's worth of tiles ([`budget::clamp`]).
pub fn plan(
    p: &PyroParameters,
    state: &PyroState,
    sources: &Sources,
    dt: f32,
) -> Result<Topology, OverBudget> {
    let topo = &state.topo;
    let mut boxes = field_boxes(state, p.activation_threshold, dt);
    // Sources sit where the strands move fastest: they take the fastest travel.
    let fastest = travel_voxels(PyroSolver::max_speed(state) * dt / topo.transform.voxel_size);
    boxes.extend(
        source_boxes(sources, topo, p.activation_threshold)
            .into_iter()
            .map(|b| (b, fastest)),
    );
    // Voxel-exact padding: a tile joins only when a live voxel lies within
    // reach of it, so the region hugs the fire instead of growing a whole
    // tile ring around every live tile.
    let mut tiles = reach_tiles(p, topo, &boxes);
    let budget = p.max_active_voxels;
    let needed = (tiles.len() * TILE_VOXELS) as u64;
    if needed > budget {
        if p.budget_mode == BudgetMode::Error {
            return Err(OverBudget(needed, budget));
        }
        tiles = budget::clamp(state, tiles, budget);
    }
    let mut t = Topology::new(topo.transform);
    t.insert_tiles(tiles.into_iter().map(|t| t.0));
    Ok(t)
}

/// Makes the state's tiles exactly `wanted` (new tiles start at zero).
/// Returns (tiles added, tiles removed).
pub fn apply(state: &mut PyroState, wanted: &Topology) -> (usize, usize) {
    let before = state.topo.len();
    state.retain(|_, c| wanted.slot(c).is_some());
    let removed = before - state.topo.len();
    let added = state.insert_tiles(wanted.coords().iter().copied());
    (added, removed)
}

/// World centre of mass of a non-negative field, if it has any mass.
pub fn centroid(topo: &Topology, f: &Field<f32>) -> Option<Vec3> {
    f.assert_on(topo);
    let t = topo.transform;
    let mut m = 0.0f64;
    let mut c = [0.0f64; 3];
    for (s, &tc) in topo.coords().iter().enumerate() {
        for (n, &v) in f.tiles()[s].iter().enumerate() {
            if v > 0.0 {
                let w = t.index_to_world(tile_origin(tc) + crate::grid::offset_to_local(n));
                m += v as f64;
                for k in 0..3 {
                    c[k] += v as f64 * w[k] as f64;
                }
            }
        }
    }
    (m > 0.0).then(|| Vec3::new((c[0] / m) as f32, (c[1] / m) as f32, (c[2] / m) as f32))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    fn one_voxel(at: IVec3, speed: f32) -> PyroState {
        let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
        s.insert_tiles([IVec3::ZERO]);
        s.temperature.set(&s.topo, at, 1.0);
        s.vel.fill(Vec3::new(speed, 0.0, 0.0));
        s
    }

    fn params(padding: u32) -> PyroParameters {
        PyroParameters {
            voxel_size: 0.1,
            padding,
            ..Default::default()
        }
    }

    #[test]
    fn padding_pulls_in_only_the_tiles_within_reach_of_a_live_voxel() {
        let none = Sources::empty(Transform::new(0.1, Vec3::ZERO));
        // Centre of the tile: 2 voxels of padding stay inside it.
        let s = one_voxel(IVec3::splat(4), 0.0);
        assert_eq!(plan(&params(2), &s, &none, 0.1).unwrap().len(), 1);
        // Next to the +x face: the +x neighbour joins, nothing else.
        let s = one_voxel(IVec3::new(6, 4, 4), 0.0);
        let t = plan(&params(2), &s, &none, 0.1).unwrap();
        assert_eq!(t.coords(), &[IVec3::ZERO, IVec3::X]);
        // From voxel 4, 4 voxels reach the high neighbours (8) but not the
        // low ones (−1): 2×2×2 tiles. 5 voxels reach both: 27.
        let s = one_voxel(IVec3::splat(4), 0.0);
        assert_eq!(plan(&params(4), &s, &none, 0.1).unwrap().len(), 8);
        assert_eq!(plan(&params(5), &s, &none, 0.1).unwrap().len(), 27);
    }

    #[test]
    fn the_local_flow_adds_its_travel_to_the_padding() {
        let none = Sources::empty(Transform::new(0.1, Vec3::ZERO));
        // 2 m/s for 0.1 s over 0.1 m voxels: 2 voxels of travel, plus 2 of
        // padding reach the high neighbours from voxel 4: 2×2×2 tiles.
        let s = one_voxel(IVec3::splat(4), 2.0);
        assert_eq!(plan(&params(2), &s, &none, 0.1).unwrap().len(), 8);
        // 1.5 voxels of travel rounds up to 2: the same.
        let s = one_voxel(IVec3::splat(4), 1.5);
        assert_eq!(plan(&params(2), &s, &none, 0.1).unwrap().len(), 8);
        // Half a voxel of travel: 3 voxels of reach stay in the tile on the low side
        // (voxel 4 - 3 = 1) and the high side (4 + 3 = 7).
        let s = one_voxel(IVec3::splat(4), 0.5);
        assert_eq!(plan(&params(2), &s, &none, 0.1).unwrap().len(), 1);
    }
}
