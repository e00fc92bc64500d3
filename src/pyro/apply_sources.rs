//! Stage 1 of the pyro substep: every source field (fuel, temperature,
//! smoke density, velocity) sampled at the pyro voxels and combined into the
//! state by its [`SourceMode`]; only tiles near the sources are visited.
//!
//! ```
//! use firehair::pyro::SourceMode;
//! // A source value `s` meets the field value `v` over a substep `dt`:
//! assert_eq!(SourceMode::Add.apply(1.0, 2.0, 0.5), 2.0); // v + s·dt
//! assert_eq!(SourceMode::Max.apply(1.0, 2.0, 0.5), 2.0); // max(v, s)
//! ```

use glam::{IVec3, Vec3};

use crate::grid::par::par_tiles;
use crate::grid::{offset_to_local, Field, Topology};
use crate::pyro::sources::SourceSampler;
use crate::pyro::{PyroState, SourceMode, Sources};

/// World box of a topology's voxel centres, grown by `pad` metres.
pub(super) fn padded_bbox(topo: &Topology, pad: f32) -> Option<(Vec3, Vec3)> {
    topo.world_bbox()
        .map(|(a, b)| (a - Vec3::splat(pad), b + Vec3::splat(pad)))
}

/// Whether the tile at `origin` (index space) of `topo` overlaps a world box.
pub(super) fn tile_overlaps(topo: &Topology, origin: IVec3, bbox: (Vec3, Vec3)) -> bool {
    let t = topo.transform;
    let lo = t.index_to_world(origin) - Vec3::splat(t.voxel_size);
    let hi = t.index_to_world(origin + IVec3::splat(7)) + Vec3::splat(t.voxel_size);
    lo.cmple(bbox.1).all() && hi.cmpge(bbox.0).all()
}

/// Samples a cell-centred source scalar at each voxel and combines it by `mode`.
fn source_scalar(
    topo: &Topology,
    field: &mut Field<f32>,
    src: &Sources,
    s: &Option<Field<f32>>,
    mode: SourceMode,
    dt: f32,
) {
    let Some(s) = s else { return };
    let Some(bbox) = padded_bbox(&src.topo, src.topo.transform.voxel_size) else {
        return;
    };
    if mode == SourceMode::None {
        return;
    }
    par_tiles(topo, field, |slot, origin, tile| {
        if !tile_overlaps(topo, origin, bbox) {
            return;
        }
        let mut at = SourceSampler::new(&src.topo, s, topo.transform, topo.coords()[slot]);
        for (n, o) in tile.iter_mut().enumerate() {
            *o = mode.apply(*o, at.centre(offset_to_local(n)), dt);
        }
    });
}

/// Stage 1: every source field combined by its mode.
pub(super) fn apply_sources(state: &mut PyroState, src: &Sources, dt: f32) {
    let topo = &state.topo;
    source_scalar(topo, &mut state.fuel, src, &src.fuel, src.fuel_mode, dt);
    source_scalar(
        topo,
        &mut state.temperature,
        src,
        &src.temperature,
        src.temperature_mode,
        dt,
    );
    source_scalar(
        topo,
        &mut state.density,
        src,
        &src.density,
        src.density_mode,
        dt,
    );
    let (Some(sv), Some(bbox)) = (
        &src.vel,
        padded_bbox(&src.topo, src.topo.transform.voxel_size),
    ) else {
        return;
    };
    if src.vel_mode == SourceMode::None {
        return;
    }
    par_tiles(topo, &mut state.vel, |slot, origin, tile| {
        if !tile_overlaps(topo, origin, bbox) {
            return;
        }
        let mut at = SourceSampler::new(&src.topo, sv, topo.transform, topo.coords()[slot]);
        for (n, v) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n);
            for a in 0..3 {
                v[a] = src.vel_mode.apply(v[a], at.face_component(l, a), dt);
            }
        }
    });
}
