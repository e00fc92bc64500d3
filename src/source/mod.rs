//! The fire fuel source made from the strands (thesis §7.3, §8.3, Fig 7.10,
//! 8.21, 8.24).
//!
//! Stage 2b: strands → small tapered cylinders ([`cylinders`]), each with
//! its own animated noise → anti-aliased sparse fuel, temperature, density
//! and velocity sources ([`aa_capsule`]). How each source combines with the
//! simulation's field is set per field by a
//! [`SourceMode`](crate::params::source_mode::SourceMode) (`fuel_mode`,
//! `temperature_mode`, `density_mode`, `velocity_mode`), applied by the
//! pyro stage.
//!
//! Emission multiplier of a cylinder at world point `p` and time `t`:
//! `max(0, 1 + 2 × noise_amplitude × fbm(noise_frequency × (p − drift ×
//! noise_speed × t) + offset))` with the cylinder's own `offset` and unit
//! `drift` (two octaves of gradient noise, typically within ±0.5, so
//! amplitude 1 swings emission between about 0 and 2). The source fields
//! are `fuel × emission`, `temperature × emission`, `density × emission`
//! (rates per second) and `velocity_scale ×` the strand velocity.
//!
//! ```
//! use firehair::grid::Transform;
//! use firehair::hair::strand::{HairFrame, Strand};
//! use firehair::source::{FuelParameters, FuelSourceBuilder};
//! use glam::{IVec3, Vec3};
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y * 0.35], velocities: vec![Vec3::X; 2], radius: 0.001 };
//! let frame = HairFrame { time: 0.0, strands: vec![s] };
//! let params = FuelParameters { noise_amplitude: 0.0, fuel: 1.0, ..Default::default() };
//! let src = FuelSourceBuilder::new().build(&frame, &params, Transform::new(0.01, Vec3::ZERO), 0.0);
//! assert_eq!(src.fuel.get(&src.topo, IVec3::new(0, 5, 0)), 1.0);
//! assert_eq!(src.vel.get(&src.topo, IVec3::new(0, 5, 0)), Vec3::X);
//! assert_eq!(src.fuel.get(&src.topo, IVec3::new(5, 5, 0)), 0.0);
//! ```

pub mod aa_capsule;
pub mod cylinders;
pub mod parameters;

use glam::Vec3;
use rayon::prelude::*;

pub use parameters::{FuelMode, FuelParameters};

use crate::grid::{Field, Topology, Transform};
use crate::hair::strand::HairFrame;
use crate::tools::noise::fbm;
use crate::tools::noise::noise_seed;
use crate::tools::tile_bins::TileBins;
use cylinders::{strand_cylinders, Cylinder};

/// The fuel source on its own sparse topology (the pyro lattice).
#[derive(Debug, Clone)]
pub struct FuelSource {
    /// Tiles inside the cylinders (active mask = voxels with coverage).
    pub topo: Topology,
    /// Fuel rate (1/s).
    pub fuel: Field<f32>,
    /// Temperature rate (1/s).
    pub temperature: Field<f32>,
    /// Smoke density rate (1/s).
    pub density: Field<f32>,
    /// Source velocity: the strands' velocity × `velocity_scale` (m/s).
    pub vel: Field<Vec3>,
    /// Emission strength (coverage × noise, before the rates): the combined
    /// `fuel_source` debug grid.
    pub emission: Field<f32>,
}

impl FuelSource {
    /// A source with no tiles (no strands) on the lattice of `transform`.
    pub fn empty(transform: Transform) -> Self {
        Self::zeros(Topology::new(transform))
    }

    /// Every field zero over `topo`.
    fn zeros(topo: Topology) -> Self {
        Self {
            fuel: Field::new(&topo, 0.0),
            temperature: Field::new(&topo, 0.0),
            density: Field::new(&topo, 0.0),
            vel: Field::new(&topo, Vec3::ZERO),
            emission: Field::new(&topo, 0.0),
            topo,
        }
    }
}

/// Builds fuel sources, owning the scratch memory reused between calls.
#[derive(Debug, Default)]
pub struct FuelSourceBuilder {
    per_strand: Vec<Vec<Cylinder>>,
    cylinders: Vec<Cylinder>,
    bins: TileBins,
}

impl FuelSourceBuilder {
    /// A builder with empty scratch memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fuel source of `frame`'s strands at `time` (s, animates the
    /// noise) on the lattice of `transform`. Degenerate strands contribute nothing.
    pub fn build(
        &mut self,
        frame: &HairFrame,
        params: &FuelParameters,
        transform: Transform,
        time: f32,
    ) -> FuelSource {
        self.per_strand.resize_with(frame.strands.len(), Vec::new);
        self.per_strand
            .par_iter_mut()
            .zip(frame.strands.par_iter().enumerate())
            .for_each(|(out, (i, s))| {
                out.clear();
                strand_cylinders(s, i, params, out);
            });
        self.cylinders.clear();
        for c in &self.per_strand {
            self.cylinders.extend_from_slice(c);
        }
        let nseed = noise_seed(params.seed);
        let (amp, freq) = (params.noise_amplitude, params.noise_frequency);
        let shift = params.noise_speed * time;
        let noise = |c: &Cylinder, p: Vec3| {
            if amp == 0.0 {
                return 1.0;
            }
            let q = (p - c.noise.drift * shift) * freq + c.noise.offset;
            (1.0 + 2.0 * amp * fbm(q, nseed, 2)).max(0.0)
        };
        let tiles = aa_capsule::rasterize(&self.cylinders, transform, &mut self.bins, noise);
        let mut topo = Topology::new(transform);
        topo.insert_tiles_masked(tiles.iter().map(|t| (t.tile, t.mask)));
        let mut out = FuelSource::zeros(topo);
        for t in &tiles {
            let s = out.topo.slot(t.tile).expect("tile was just inserted");
            for (o, &e) in t.emission.iter().enumerate() {
                out.fuel.tiles_mut()[s][o] = params.fuel * e;
                out.temperature.tiles_mut()[s][o] = params.temperature * e;
                out.density.tiles_mut()[s][o] = params.density * e;
                out.vel.tiles_mut()[s][o] = t.vel[o] * params.velocity_scale;
            }
            out.emission.tiles_mut()[s] = *t.emission;
        }
        out
    }

    /// The cylinders of the last build, strand by strand.
    pub fn cylinders(&self) -> &[Cylinder] {
        &self.cylinders
    }
}
