//! Body forces on the MAC velocity, computed at voxel centres and averaged
//! onto the faces:
//!
//! - buoyancy `buoyancy_lift·(T − ambient)·up − smoke_weight·density·up`;
//! - turbulence: curl noise ([`crate::tools::noise::curl`]) × `turbulence`,
//!   scaled by min(T, 1) so it lives in the fire;
//! - disturbance (Houdini's sense): a random acceleration, constant over
//!   blocks of `disturbance_block` voxels and drawn afresh every substep, so
//!   it breaks up the flow locally but averages to zero over time and adds
//!   no net motion; scaled by min(T, 1);
//! - shredding (thesis §8.3.2; Houdini's *Gas Shred*): the velocity change
//!   `−shredding·k(T)·∇T` per 1/24 s frame ([`SHRED_FRAME_RATE`]), spread
//!   evenly over the substeps, with ∇T the temperature gradient in 1/m and k
//!   the [`shred_weight`] (+1 below `shred_threshold`, −1 above, blended over
//!   `shred_width`): below the threshold the gas is pushed down the gradient,
//!   away from the heat (stretch), above it up the gradient, into the heat
//!   (squash), so the flame's edge tears apart into streaks and licks;
//! - drag `u ← u·e^(−drag·dt)` and explicit viscosity ν∇²u.
//!
//! ```
//! use firehair::pyro::forces::disturbance_at;
//! use glam::IVec3;
//! // Same block, same substep: same vector; it changes between substeps.
//! let a = disturbance_at(IVec3::new(1, 2, 3), 4, 7, 0);
//! assert_eq!(a, disturbance_at(IVec3::new(2, 3, 0), 4, 7, 0));
//! assert_ne!(a, disturbance_at(IVec3::new(1, 2, 3), 4, 8, 0));
//! // Shredding stretches below the threshold and squashes above it.
//! use firehair::pyro::forces::shred_weight;
//! assert_eq!((shred_weight(0.1, 0.5, 0.2), shred_weight(0.9, 0.5, 0.2)), (1.0, -1.0));
//! assert_eq!(shred_weight(0.5, 0.5, 0.2), 0.0);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::block::{block_index, Block, TileRing, STRIDE};
use crate::grid::par::{par_tiles, par_tiles_init, par_tiles_many_init, set_components};
use crate::grid::{offset_to_local, Accessor, Field, Topology};
use crate::pyro::scratch::PyroScratch;
use crate::pyro::{PyroParameters, PyroState};
use crate::tools::noise::{random01, CachedCurl};

/// Frames per second of shredding's amount: `shredding·k·∇T` is the velocity
/// change over one frame at 24 fps (Houdini's Gas Shred Scale, read as an
/// amount per frame at Houdini's default of one step per frame), so the
/// acceleration is 24 times it, whatever the scene's substeps or frame rate.
pub const SHRED_FRAME_RATE: f32 = 24.0;

/// Shredding's weight at temperature `t` (Houdini's *Gas Shred* stretch and
/// squash): +1 (stretch) at or below `threshold − width/2`, −1 (squash) at or
/// above `threshold + width/2`, linear in between; `width = 0` is a step.
#[inline]
pub fn shred_weight(t: f32, threshold: f32, width: f32) -> f32 {
    if width > 0.0 {
        ((threshold - t) * 2.0 / width).clamp(-1.0, 1.0)
    } else if t < threshold {
        1.0
    } else {
        -1.0
    }
}

/// Random vector in [−1, 1]³ of the block holding voxel `ijk` at substep `step`.
#[inline]
pub fn disturbance_at(ijk: IVec3, block: u32, step: u64, seed: u32) -> Vec3 {
    let b = ijk.div_euclid(IVec3::splat(block.max(1) as i32));
    let key = (b.x as u32 as u64)
        .wrapping_mul(0x9E37_79B9)
        .wrapping_add((b.y as u32 as u64).wrapping_mul(0x85EB_CA6B) << 1)
        .wrapping_add((b.z as u32 as u64).wrapping_mul(0xC2B2_AE35) << 2)
        .wrapping_add(step.wrapping_mul(0x27D4_EB2F) << 3);
    let s = (seed as u64) << 32;
    Vec3::new(
        random01(s, key.wrapping_mul(3)),
        random01(s, key.wrapping_mul(3) + 1),
        random01(s, key.wrapping_mul(3) + 2),
    ) * 2.0
        - Vec3::ONE
}

/// Adds buoyancy, turbulence, disturbance and shredding (dt-scaled) to the
/// velocity, then drag and viscosity. `scratch` holds the centre forces.
pub fn apply(p: &PyroParameters, state: &mut PyroState, scratch: &mut PyroScratch, dt: f32) {
    let topo = &state.topo;
    let t = topo.transform;
    let dx = t.voxel_size;
    let up = p.up.normalize_or_zero();
    let step = state.step_index;
    let time = state.time;
    {
        let [fx, fy, fz] = scratch.components_mut();
        let (temp, dens) = (&state.temperature, &state.density);
        // One pass computes each voxel's force vector once, into three fields.
        let init = || Block::filled(0.0f32);
        par_tiles_many_init(topo, &mut [fx, fy, fz], init, |block, slot, origin, out| {
            // The temperature around the tile, for its gradient.
            let shred = (p.shredding > 0.0).then(|| {
                let ring = TileRing::new(topo, topo.coords()[slot]);
                block.refill(&ring, temp);
                &*block
            });
            // Voxels of a tile mostly share a noise cell.
            let mut noise_at = CachedCurl::new(p.seed);
            #[allow(clippy::needless_range_loop)] // n indexes three outputs and the inputs
            for n in 0..512 {
                let l = offset_to_local(n);
                let ijk = origin + l;
                let tv = temp.tiles()[slot][n];
                let mut f = up
                    * (p.buoyancy_lift * (tv - p.ambient_temperature)
                        - p.smoke_weight * dens.tiles()[slot][n]);
                let fire = tv.clamp(0.0, 1.0);
                if p.turbulence > 0.0 && fire > 0.0 {
                    let w = t.index_to_world(ijk);
                    f += p.turbulence * fire * noise_at.curl(w, time, p.turbulence_frequency);
                }
                if p.disturbance > 0.0 && fire > 0.0 {
                    f += p.disturbance
                        * fire
                        * disturbance_at(ijk, p.disturbance_block, step, p.seed);
                }
                if let Some(tb) = shred {
                    let i = block_index(l);
                    // ∇T in 1/m (central differences).
                    let g = Vec3::new(
                        tb.at(i + STRIDE[0]) - tb.at(i - STRIDE[0]),
                        tb.at(i + STRIDE[1]) - tb.at(i - STRIDE[1]),
                        tb.at(i + STRIDE[2]) - tb.at(i - STRIDE[2]),
                    ) * (0.5 / dx);
                    let k = shred_weight(tv, p.shred_threshold, p.shred_width);
                    f -= SHRED_FRAME_RATE * p.shredding * k * g;
                }
                out[0][n] = f.x;
                out[1][n] = f.y;
                out[2][n] = f.z;
            }
        });
    }
    let [fx, fy, fz] = scratch.components();
    let drag = (-p.drag * dt).exp();
    let init = || -> [Block<f32>; 3] { std::array::from_fn(|_| Block::filled(0.0)) };
    par_tiles_init(topo, &mut state.vel, init, |fb, slot, _, tile| {
        let ring = TileRing::new(topo, topo.coords()[slot]);
        for (b, f) in fb.iter_mut().zip([fx, fy, fz]) {
            b.refill(&ring, f);
        }
        for (n, v) in tile.iter_mut().enumerate() {
            let i = block_index(offset_to_local(n));
            for a in 0..3 {
                v[a] = (v[a] + dt * fb[a].face(i, a)) * drag;
            }
        }
    });
    if p.viscosity > 0.0 {
        diffuse(topo, &mut state.vel, scratch, p.viscosity * dt / (dx * dx));
    }
}

/// Explicit diffusion u += k∇²u (k = ν·dt/dx²), in enough sub-iterations to be stable.
fn diffuse(topo: &Topology, vel: &mut Field<Vec3>, scratch: &mut PyroScratch, k: f32) {
    let iterations = (k / 0.15).ceil().max(1.0) as u32;
    let k = k / iterations as f32;
    for _ in 0..iterations {
        for (a, out) in scratch.components_mut().into_iter().enumerate() {
            let v = &*vel;
            par_tiles(topo, out, |_, origin, tile| {
                let mut acc = Accessor::new(topo, v);
                for (n, o) in tile.iter_mut().enumerate() {
                    let ijk = origin + offset_to_local(n);
                    let c = acc.get(ijk)[a];
                    let sum: f32 = crate::grid::neighbours::FACES
                        .iter()
                        .map(|&d| acc.get(ijk + d)[a])
                        .sum();
                    *o = c + k * (sum - 6.0 * c);
                }
            });
        }
        set_components(topo, vel, scratch.components());
    }
}
