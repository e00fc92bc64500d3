//! Strand confinement: fire that leaves the hair cools and dies (the
//! masked cooling and dissipation a studio puts on guided fire: Houdini's
//! Pyro solver with a cooling field and a dissipation field driven by a
//! *Gas Field Mask* of the guide curves).
//!
//! With `m(x) ∈ [0, 1]` the strand mask of the control field
//! ([`crate::control::strand_mask`]: 0 within `control.mask_inner` tube radii
//! of a strand, 1 beyond `control.mask_outer`), over one substep
//!
//! - temperature, flame, heat and fuel: `φ ← φ · e^(−ratio · strand_cooling · m · dt)`;
//! - density: `ρ ← ρ · e^(−ratio · strand_dissipation · m · dt)`.
//!
//! The mask is built from the control tubes, so it is part of the control
//! field and acts at the control's weight `ratio` (`ratio = 0`, no control
//! field, turns it off with the control velocity).
//!
//! So nothing changes on the hair, and a tongue of fire moving off it at
//! speed `u` falls to 1/e within about `u / strand_cooling` once it is past
//! the mask's outer radius: the flame is drawn along the strands and flickers
//! off their tips instead of gathering into a plume. Fuel goes with it, so
//! unburned fuel carried off the hair does not ignite elsewhere (nor keep
//! container tiles alive). The thesis has none of this (`strand_cooling =
//! strand_dissipation = 0`, the default of [`PyroParameters`]).
//!
//! ```
//! use firehair::pyro::strand_confinement::factor;
//! assert_eq!(factor(40.0, 0.0, 0.01), 1.0); // on the strand
//! assert!((factor(40.0, 1.0, 0.01) - (-0.4f32).exp()).abs() < 1e-6);
//! ```

use crate::grid::{offset_to_local, Field};
use crate::pyro::sources::SourceSampler;
use crate::pyro::voxels::par_tiles;
use crate::pyro::{PyroParameters, PyroState, Sources};

/// Factor a confined field is multiplied by over `dt` at mask value `m`.
#[inline]
pub fn factor(rate: f32, m: f32, dt: f32) -> f32 {
    (-rate * m * dt).exp()
}

/// Applies strand confinement to the state (no-op without a strand mask or
/// with both rates 0). `scratch` (fitted to the state's topology) receives
/// the mask at the pyro voxels.
pub fn confine(
    p: &PyroParameters,
    state: &mut PyroState,
    sources: &Sources,
    scratch: &mut Field<f32>,
    dt: f32,
) {
    let Some(mask) = &sources.strand_mask else {
        return;
    };
    // Part of the control field: at its weight `ratio` (0 turns it off).
    let (cool, diss) = (p.ratio * p.strand_cooling, p.ratio * p.strand_dissipation);
    if cool <= 0.0 && diss <= 0.0 {
        return;
    }
    let topo = &state.topo;
    let transform = topo.transform;
    // The mask at every pyro voxel, once (1 where the mask has no tile).
    par_tiles(topo, scratch, |slot, _, tile| {
        let mut at = SourceSampler::new(&sources.topo, mask, transform, topo.coords()[slot]);
        for (n, o) in tile.iter_mut().enumerate() {
            *o = at.centre(offset_to_local(n)).clamp(0.0, 1.0);
        }
    });
    let m = &*scratch;
    let scale = |rate: f32, f: &mut Field<f32>| {
        if rate <= 0.0 {
            return;
        }
        par_tiles(topo, f, |slot, _, tile| {
            let ms = &m.tiles()[slot];
            for (v, &w) in tile.iter_mut().zip(ms.iter()) {
                if w > 0.0 {
                    *v *= factor(rate, w, dt);
                }
            }
        });
    };
    scale(cool, &mut state.temperature);
    scale(cool, &mut state.flame);
    scale(cool, &mut state.heat);
    scale(cool, &mut state.fuel);
    scale(diss, &mut state.density);
}
