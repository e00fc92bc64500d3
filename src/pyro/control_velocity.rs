//! Stage 5 of the pyro substep: the control field's velocity applied to the
//! fire's MAC faces (thesis §7.2, "the control field"), by the control's
//! `velocity_mode` (`add`, `set`, `max`) and, for `add`, the `guide_mode`
//! (`add` or `direction`); weighted by the strand tubes' coverage.
//!
//! ```
//! use firehair::pyro::{GuideMode, PyroParameters};
//! let p = PyroParameters::default();
//! // The thesis' control: ratio × the control velocity once per control_time.
//! assert_eq!(p.guide_mode, GuideMode::Add);
//! assert!(p.ratio > 0.0 && p.control_time > 0.0);
//! ```

use glam::Vec3;

use super::apply_sources::{padded_bbox, tile_overlaps};
use crate::grid::par::{par_tiles, set_components};
use crate::grid::{offset_to_local, Accessor, Field};
use crate::pyro::scratch::PyroScratch;
use crate::pyro::sources::SourceSampler;
use crate::pyro::{GuideMode, PyroParameters, PyroState, SourceMode, Sources};

/// Replaces each MAC face component `v` of the tiles near the sources by
/// `op(v, c, w)`, with `c` the control velocity's component and `w` the
/// tube coverage there (1 without a weight field).
fn control_faces(
    state: &mut PyroState,
    src: &Sources,
    cv: &Field<Vec3>,
    bbox: (Vec3, Vec3),
    op: impl Fn(f32, f32, f32) -> f32 + Sync,
) {
    let topo = &state.topo;
    let weight = src.control_weight.as_ref();
    par_tiles(topo, &mut state.vel, |slot, origin, tile| {
        if !tile_overlaps(topo, origin, bbox) {
            return;
        }
        let tc = topo.coords()[slot];
        let mut ca = SourceSampler::new(&src.topo, cv, topo.transform, tc);
        let mut wa = weight.map(|w| SourceSampler::new(&src.topo, w, topo.transform, tc));
        for (n, v) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n);
            for a in 0..3 {
                let w = wa.as_mut().map_or(1.0, |wa| wa.face(l, a));
                v[a] = op(v[a], ca.face_component(l, a), w);
            }
        }
    });
}

/// Stage 5: the control field's velocity at `ratio` (thesis §7.2), by the
/// control's `velocity_mode`, with `w` the tube coverage (0..1):
///
/// - `add` (the thesis), by `guide_mode`: added (`add`: u += ratio·w·c·dt/
///   control_time, the full control velocity once per `control_time`) or as a
///   turn toward its direction keeping the fire's speed (`direction`, thesis
///   §9.1 future work);
/// - `set`: a blend toward the control velocity, u += (c − u)·w·(1 −
///   e^(−ratio·dt/control_time)): inside the tubes the fire moves *at* the
///   strands' velocity instead of gaining it every frame, so a control strong
///   enough to steer does not make the fire race (thesis §9.1's drawback);
/// - `max`: per component, u ← u + (max(u, ratio·c) − u)·w.
pub(super) fn apply_control(
    p: &PyroParameters,
    state: &mut PyroState,
    src: &Sources,
    scratch: &mut PyroScratch,
    dt: f32,
) {
    let Some(cv) = &src.control_vel else { return };
    let Some(bbox) = padded_bbox(&src.topo, src.topo.transform.voxel_size) else {
        return;
    };
    if p.ratio == 0.0 || src.control_mode == SourceMode::None {
        return;
    }
    let gain = p.ratio * dt / p.control_time;
    let topo = &state.topo;
    let weight = src.control_weight.as_ref();
    if matches!(src.control_mode, SourceMode::Set | SourceMode::Max) {
        // `set`: blend toward the control velocity by the tube coverage ×
        // `ratio`; `max`: where the tube covers the face, the larger of the
        // component and `ratio` × the control's.
        let set = src.control_mode == SourceMode::Set;
        control_faces(state, src, cv, bbox, |v, c, w| {
            let w = w.clamp(0.0, 1.0);
            if w <= 0.0 {
                v
            } else if set {
                v + (c - v) * (w * p.ratio).min(1.0)
            } else {
                v + (v.max(p.ratio * c) - v) * w
            }
        });
        return;
    }
    match p.guide_mode {
        GuideMode::Add => control_faces(state, src, cv, bbox, |v, c, w| v + gain * w * c),
        GuideMode::Direction => {
            let vel = &state.vel;
            for (a, out) in scratch.components_mut().into_iter().enumerate() {
                par_tiles(topo, out, |slot, origin, tile| {
                    let mut va = Accessor::new(topo, vel);
                    let tc = topo.coords()[slot];
                    let mut ca = SourceSampler::new(&src.topo, cv, topo.transform, tc);
                    let mut wa =
                        weight.map(|w| SourceSampler::new(&src.topo, w, topo.transform, tc));
                    let overlaps = tile_overlaps(topo, origin, bbox);
                    for (n, o) in tile.iter_mut().enumerate() {
                        *o = vel.tiles()[slot][n][a];
                        if !overlaps {
                            continue;
                        }
                        let l = offset_to_local(n);
                        let fi = (origin + l).as_vec3() - Vec3::AXES[a] * 0.5;
                        let w = wa.as_mut().map_or(1.0, |wa| wa.face(l, a));
                        let u = crate::tools::sample::staggered(&mut va, fi);
                        let c = ca.face(l, a);
                        if let (Some(uh), Some(ch)) = (u.try_normalize(), c.try_normalize()) {
                            let t = (gain * w).clamp(0.0, 1.0);
                            let dir = uh.lerp(ch, t).try_normalize().unwrap_or(uh);
                            *o = (u.length() * dir)[a];
                        }
                    }
                });
            }
            set_components(topo, &mut state.vel, scratch.components());
        }
    }
}
