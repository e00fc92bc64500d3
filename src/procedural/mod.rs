//! Procedural fire-hair (thesis §9.1): the flame volume built straight from
//! the strands, with no fire simulation, for look development in seconds
//! and for crowds.
//!
//! "Simulation is not necessarily the only approach … animating noise added
//! to the deformation of geometry, then procedurally giving it heat and
//! temperature attributes … rendered using a fire shader." Per frame:
//!
//! 1. [`pieces`]: each strand becomes `segments` tapered pieces with their
//!    own breakup noise; [`licks`]: small flames breaking off near the tips,
//!    trailing behind the hair, rising and fading.
//! 2. [`rasterize`]: every voxel the pieces reach takes `temperature`,
//!    `heat` and `density` from ramps over the strand parameter `u` and over
//!    the distance to the axis (`falloff`), sampled at a point the animated
//!    curl noise displaces, and a `vel` that follows the strands.
//! 3. [`ProceduralBuilder::build`] writes them into a [`PyroState`], the
//!    simulation's own sparse grid (`flame` = `flame` × heat; fuel,
//!    divergence and pressure 0; velocity on the MAC faces), so the cache,
//!    the USD stage, `render`, `score`, `wedge` and `farm` take it as they
//!    take a simulated frame.
//!
//! A frame depends only on the strands at its time and the seed: it is the
//! same every time, on any thread count, resumed or not.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::hair::strand::{HairFrame, Strand};
//! use firehair::procedural::{ProceduralBuilder, ProceduralParameters};
//! use glam::{IVec3, Vec3};
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y * 0.3], velocities: vec![Vec3::ZERO; 2], radius: 0.001 };
//! let frame = HairFrame { time: 0.5, strands: vec![s] };
//! let p = ProceduralParameters { noise_amplitude: 0.0, breakup: 0.0, licks: 0.0, ..Default::default() };
//! let fire = ProceduralBuilder::new().build(&frame, &p, Transform::new(0.01, Vec3::ZERO));
//! let t = fire.state.temperature.get(&fire.state.topo, IVec3::new(0, 10, 0));
//! assert!((t - p.temperature * p.temperature_ramp.eval(1.0 / 3.0)).abs() < 1e-3);
//! // The fire flows up the strand at `flow`.
//! let v = fire.state.cell_centred_vel().get(&fire.state.topo, IVec3::new(0, 10, 0));
//! assert!((v - Vec3::Y * p.flow).length() < 1e-5);
//! assert_eq!(fire.state.temperature.get(&fire.state.topo, IVec3::new(5, 10, 0)), 0.0);
//! ```

pub mod licks;
pub mod parameters;
pub mod pieces;
pub mod rasterize;

use std::time::Instant;

use glam::{IVec3, Vec3};
use rayon::prelude::*;
use serde::Serialize;

pub use parameters::ProceduralParameters;

use crate::grid::{offset_to_local, voxel_offset, Accessor, Field, Topology, Transform};
use crate::hair::strand::HairFrame;
use crate::pyro::PyroState;
use crate::tools::tile_bins::TileBins;
use pieces::{AlongStrand, Piece};
use rasterize::FireTile;

/// What one procedural frame did (the run log's `procedural`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ProceduralReport {
    /// Tube pieces drawn.
    pub pieces: usize,
    /// Licks alive and drawn.
    pub licks: usize,
    /// Tiles of the fire.
    pub active_tiles: usize,
    /// Voxels some piece reaches.
    pub active_voxels: u64,
    /// Wall time of the build, s.
    pub seconds: f64,
}

/// A frame of procedural fire.
#[derive(Debug, Clone)]
pub struct ProceduralFire {
    /// The fire, in the simulation's state layout.
    pub state: PyroState,
    /// The tiles it was made from, with the flow's weights and instances
    /// (what a part of a crowd keeps for the merge).
    pub tiles: Vec<FireTile>,
    /// What the build did.
    pub report: ProceduralReport,
}

/// Noise ids a crowd instance's strands take: instance `k`'s strand `j` is
/// `k · STRAND_IDS_PER_INSTANCE + j` (as many as `groom.strands` allows),
/// so a part of a crowd draws the noise the whole crowd does.
pub const STRAND_IDS_PER_INSTANCE: usize = 10_000;

/// Builds procedural fire, owning the scratch memory reused between calls.
#[derive(Debug, Default)]
pub struct ProceduralBuilder {
    per_strand: Vec<(AlongStrand, Vec<Piece>, Vec<Piece>)>,
    pieces: Vec<Piece>,
    bins: TileBins,
}

impl ProceduralBuilder {
    /// A builder with empty scratch memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fire of `frame`'s strands (one character's) at the frame's time
    /// on the lattice of `transform`. Degenerate strands contribute nothing.
    pub fn build(
        &mut self,
        frame: &HairFrame,
        p: &ProceduralParameters,
        transform: Transform,
    ) -> ProceduralFire {
        self.build_crowd(frame, &[(0, frame.strands.len())], p, transform)
    }

    /// The fire of a crowd's frame: `layout` says whose strands `frame`
    /// holds, in order (each instance's row from 0 and its strand count, as
    /// [`crate::hair::crowd::Crowd::layout`] gives). Each instance's pieces
    /// follow one another, tubes then licks.
    pub fn build_crowd(
        &mut self,
        frame: &HairFrame,
        layout: &[(u32, usize)],
        p: &ProceduralParameters,
        transform: Transform,
    ) -> ProceduralFire {
        let clock = Instant::now();
        let time = frame.time;
        let n = frame.strands.len();
        debug_assert_eq!(layout.iter().map(|l| l.1).sum::<usize>(), n);
        // Each strand's instance and noise id.
        let ids: Vec<(u32, usize)> = (layout.iter())
            .flat_map(|&(k, count)| {
                (0..count).map(move |j| (k, k as usize * STRAND_IDS_PER_INSTANCE + j))
            })
            .collect();
        self.per_strand.resize_with(n, Default::default);
        self.per_strand
            .par_iter_mut()
            .zip(frame.strands.par_iter().zip(&ids))
            .for_each(|((along, tubes, licks), (s, &(k, id)))| {
                tubes.clear();
                licks.clear();
                pieces::strand_pieces(s, id, p, along, tubes);
                licks::strand_licks(along, id, p, time, licks);
                for piece in tubes.iter_mut().chain(licks.iter_mut()) {
                    piece.instance = k;
                }
            });
        self.pieces.clear();
        let mut report = ProceduralReport::default();
        let mut first = 0;
        for &(_, count) in layout {
            let strands = &self.per_strand[first..first + count];
            for (_, tubes, _) in strands {
                self.pieces.extend_from_slice(tubes);
                report.pieces += tubes.len();
            }
            for (_, _, licks) in strands {
                self.pieces.extend_from_slice(licks);
                report.licks += licks.len();
            }
            first += count;
        }
        let tiles = rasterize::rasterize(&self.pieces, p, transform, time, &mut self.bins);
        let state = state_from_tiles(&tiles, p, transform, time);
        report.active_tiles = state.topo.len();
        report.active_voxels = state.topo.active_voxels();
        report.seconds = clock.elapsed().as_secs_f64();
        ProceduralFire {
            state,
            tiles,
            report,
        }
    }
}

/// The simulation's state of procedural fire `tiles` at `time`:
/// temperature, heat and density as drawn, `flame` = `flame` × heat, fuel,
/// divergence and pressure 0, the velocity on the MAC faces
/// ([`faces_from_centres`]). The merge of a crowd's parts calls it too.
pub fn state_from_tiles(
    tiles: &[FireTile],
    p: &ProceduralParameters,
    transform: Transform,
    time: f32,
) -> PyroState {
    let mut topo = Topology::new(transform);
    topo.insert_tiles_masked(tiles.iter().map(|t| (t.tile, t.mask)));
    let drawn = |of: &dyn Fn(&rasterize::FireTile) -> &[f32; 512]| {
        let mut f = Field::new(&topo, 0.0);
        for t in tiles {
            let s = topo.slot(t.tile).expect("tile was just inserted");
            f.tiles_mut()[s] = *of(t);
        }
        f
    };
    let temperature = drawn(&|t| &t.temperature);
    let heat = drawn(&|t| &t.heat);
    let density = drawn(&|t| &t.density);
    let mut flame = heat.clone();
    for tile in flame.tiles_mut() {
        for v in tile.iter_mut() {
            *v *= p.flame;
        }
    }
    let zero = || Field::new(&topo, 0.0);
    let mut centred = Field::new(&topo, Vec3::ZERO);
    for t in tiles {
        let s = topo.slot(t.tile).expect("tile was just inserted");
        centred.tiles_mut()[s] = *t.vel;
    }
    let vel = faces_from_centres(&topo, &centred);
    let scalars = [density, temperature, zero(), flame, heat, zero(), zero()];
    let mut state = PyroState::from_parts(topo, vel, scalars);
    state.time = time;
    state
}

/// MAC face velocities from cell-centred ones: component `a` of voxel `ijk`
/// (the face at `ijk − ½eₐ`) is the mean of the two cells it parts (a cell
/// outside the fire counts as still).
pub fn faces_from_centres(topo: &Topology, centred: &Field<Vec3>) -> Field<Vec3> {
    let mut out = Field::new(topo, Vec3::ZERO);
    crate::grid::par::par_tiles(topo, &mut out, |slot, origin, tile| {
        let own = &centred.tiles()[slot];
        let mut acc = Accessor::new(topo, centred);
        for (n, o) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n);
            // The cell below on each axis: in this tile unless on its low face.
            let mut below = |axis: usize| {
                let step = [IVec3::X, IVec3::Y, IVec3::Z][axis];
                let v = match l[axis] > 0 {
                    true => own[voxel_offset(l - step)],
                    false => acc.get(origin + l - step),
                };
                v[axis]
            };
            let b = Vec3::new(below(0), below(1), below(2));
            *o = 0.5 * (own[n] + b);
        }
    });
    out
}
