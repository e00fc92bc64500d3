//! The dynamically resizing container: before each substep the pyro region
//! becomes the tiles where density, flame, fuel or temperature exceed
//! `activation_threshold`, plus the tiles every source touches, dilated by
//! `padding_tiles` and by how far the flow can travel this substep; tiles
//! outside that set are retired. Growth is limited to a world box and a
//! budget of active voxels (error or clamp).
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
//! assert_eq!(wanted.len(), 27); // one tile, padded by one tile
//! ```

use glam::{IVec3, Vec3};

use crate::grid::{tile_origin, Field, Topology, TILE_DIM, TILE_VOXELS};
use crate::pyro::{BudgetMode, PyroParameters, PyroState, Sources};
use crate::tools::dilate::dilate_tiles;
use crate::tools::prune::tiles_above;

/// The container would exceed its budget: (voxels needed, budget).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverBudget(pub u64, pub u64);

/// Pyro tiles covering the world box of every source tile holding a value
/// above `threshold`.
fn source_tiles(sources: &Sources, topo: &Topology, threshold: f32) -> Vec<IVec3> {
    let n = sources.topo.len();
    let mut live = vec![false; n];
    let mut mark = |f: &Option<Field<f32>>| {
        if let Some(f) = f {
            for (l, k) in live.iter_mut().zip(tiles_above(&[f], threshold)) {
                *l |= k;
            }
        }
    };
    mark(&sources.fuel);
    mark(&sources.temperature);
    mark(&sources.density);
    if let Some(v) = &sources.vel {
        for (l, m) in live.iter_mut().zip(v.tile_magnitudes()) {
            *l |= m > threshold;
        }
    }
    let st = sources.topo.transform;
    let pt = topo.transform;
    let mut out = Vec::new();
    for (s, &c) in sources.topo.coords().iter().enumerate() {
        if !live[s] {
            continue;
        }
        let lo = st.index_to_world(tile_origin(c));
        let hi = st.index_to_world(tile_origin(c) + IVec3::splat(TILE_DIM - 1));
        let a = crate::grid::tile_of(pt.world_to_index(lo).floor().as_ivec3());
        let b = crate::grid::tile_of(pt.world_to_index(hi).ceil().as_ivec3());
        for x in a.x..=b.x {
            for y in a.y..=b.y {
                for z in a.z..=b.z {
                    out.push(IVec3::new(x, y, z));
                }
            }
        }
    }
    out
}

/// Whether any voxel centre of tile `c` lies in the world box.
fn in_bbox(p: &PyroParameters, topo: &Topology, c: IVec3) -> bool {
    let t = topo.transform;
    let lo = t.index_to_world(tile_origin(c));
    let hi = t.index_to_world(tile_origin(c) + IVec3::splat(TILE_DIM - 1));
    lo.cmple(p.bbox_max).all() && hi.cmpge(p.bbox_min).all()
}

/// The tiles the container should hold for a substep in which the flow can
/// travel `travel` metres.
pub fn plan(
    p: &PyroParameters,
    state: &PyroState,
    sources: &Sources,
    travel: f32,
) -> Result<Topology, OverBudget> {
    let topo = &state.topo;
    let live = tiles_above(
        &[
            &state.density,
            &state.flame,
            &state.fuel,
            &state.temperature,
        ],
        p.activation_threshold,
    );
    let mut seeds: Vec<IVec3> = topo
        .coords()
        .iter()
        .zip(&live)
        .filter(|(_, &l)| l)
        .map(|(&c, _)| c)
        .collect();
    seeds.extend(source_tiles(sources, topo, p.activation_threshold));
    // The padding already holds whatever travels less than its width, so
    // only whole tiles of travel beyond it add padding (hugs the fire).
    let pad_len = p.padding_tiles as f32 * TILE_DIM as f32 * topo.transform.voxel_size;
    let travel_tiles = ((travel - pad_len) / (TILE_DIM as f32 * topo.transform.voxel_size))
        .ceil()
        .clamp(0.0, 64.0) as u32;
    let build = |pad: u32| {
        let mut t = Topology::new(topo.transform);
        t.insert_tiles(seeds.iter().copied());
        if pad > 0 && !t.is_empty() {
            dilate_tiles(&mut t, pad);
        }
        t.retain(|_, c| in_bbox(p, topo, c));
        t
    };
    let budget = p.max_active_voxels;
    let wanted = build(p.padding_tiles + travel_tiles);
    if wanted.allocated_voxels() <= budget {
        return Ok(wanted);
    }
    if p.budget_mode == BudgetMode::Error {
        return Err(OverBudget(wanted.allocated_voxels(), budget));
    }
    let bare = build(0);
    if bare.allocated_voxels() <= budget {
        return Ok(bare);
    }
    // Keep the strongest tiles (ties by coordinate order): deterministic.
    let mags: Vec<f32> = {
        let fields = [
            &state.density,
            &state.flame,
            &state.fuel,
            &state.temperature,
        ];
        let m: Vec<Vec<f32>> = fields.iter().map(|f| f.tile_magnitudes()).collect();
        (0..topo.len())
            .map(|s| m.iter().map(|v| v[s]).fold(0.0, f32::max))
            .collect()
    };
    let mut ranked: Vec<(f32, IVec3)> = bare
        .coords()
        .iter()
        .map(|&c| (topo.slot(c).map_or(f32::INFINITY, |s| mags[s]), c))
        .collect();
    ranked.sort_by(|a, b| {
        b.0.total_cmp(&a.0)
            .then(a.1.to_array().cmp(&b.1.to_array()))
    });
    ranked.truncate((budget / TILE_VOXELS as u64) as usize);
    let mut t = Topology::new(topo.transform);
    t.insert_tiles(ranked.into_iter().map(|r| r.1));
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
