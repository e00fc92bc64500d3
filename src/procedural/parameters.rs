//! The `[procedural]` section: fire-hair without a fire simulation (thesis
//! §9.1), the flame volume built straight from the strands.

use crate::parameters;
use crate::params::ramp::{Interpolation, Ramp};

parameters! {
    /// Procedural fire-hair (thesis §9.1): instead of the pyro solve, each frame's flame volume
    /// is built straight from the strands: noisy tubes along the hair and licks that break off
    /// near the tips. For look development in seconds and for crowds.
    section "procedural";
    pub struct ProceduralParameters {
        /// Build the fire procedurally instead of simulating it (`simulate --procedural`).
        enabled: bool = false, "";
        /// Pieces each strand is split into, by equal arc length; each has its own breakup noise
        /// (thesis Fig 7.10: per-segment noise, so the pattern does not slide one way).
        segments: u32 = 16, "", 1 => 10000;
        /// Flame tube radius at full radius_ramp (m). Keep it under control.tube_thickness for a
        /// fire that reads as hair (the score's "follow" counts emission within that radius).
        radius: f32 = 0.022, "m", 0.0 => 10.0;
        /// Tube radius profile from root (u = 0) to tip (u = 1).
        radius_ramp: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 1.0), (1.0, 0.6)]), "", 0.0 => 100.0;
        /// Profile across the tube over the distance from its axis in tube radii (0 on the axis,
        /// 1 on its surface, nothing beyond): multiplies every field.
        falloff: Ramp = Ramp::new(Interpolation::CatmullRom, vec![(0.0, 1.0), (0.5, 0.75), (1.0, 0.0)]), "", 0.0 => 100.0;
        /// Temperature on the axis at full temperature_ramp (dimensionless, as the simulation's).
        temperature: f32 = 2.0, "", 0.0 => 1e6;
        /// Temperature along the strand, root (u = 0) to tip (u = 1).
        temperature_ramp: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 0.8), (0.3, 1.0), (1.0, 0.6)]), "", 0.0 => 100.0;
        /// Heat on the axis at full heat_ramp (the flame colour of ramp shading; 1 = burning).
        heat: f32 = 1.0, "", 0.0 => 1e6;
        /// Heat along the strand, root to tip.
        heat_ramp: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 1.0), (1.0, 0.7)]), "", 0.0 => 100.0;
        /// Flame (the emissive `flame` grid) as a multiple of the heat.
        flame: f32 = 0.6, "", 0.0 => 1e6;
        /// Smoke density on the axis at full density_ramp.
        density: f32 = 0.01, "", 0.0 => 1e6;
        /// Smoke density along the strand, root to tip (most smoke at the tips).
        density_ramp: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 0.2), (1.0, 1.0)]), "", 0.0 => 100.0;
        /// Largest displacement of the sample points by the animated curl noise (m): the flicker.
        /// A point moves by noise_amplitude × the curl noise (magnitude about 1), never more than
        /// twice noise_amplitude, so the fire stays within radius + 2 × noise_amplitude of a strand.
        noise_amplitude: f32 = 0.008, "m", 0.0 => 10.0;
        /// Spatial frequency of the displacement noise (features ≈ 1 / frequency).
        noise_frequency: f32 = 12.0, "1/m", 0.0 => 10000.0;
        /// How fast the displacement noise evolves.
        noise_speed: f32 = 3.0, "1/s", 0.0 => 1000.0;
        /// Speed at which the displacement pattern climbs (+y, as flames rise).
        noise_rise: f32 = 0.6, "m/s", -1000.0 => 1000.0;
        /// Strength of the per-piece breakup noise on every field (0 = smooth tubes), as the fuel
        /// source's noise_amplitude: the fields are multiplied by max(0, 1 + 2 × breakup × fbm).
        breakup: f32 = 0.9, "", 0.0 => 100.0;
        /// Spatial frequency of the breakup noise across the strand.
        breakup_frequency: f32 = 14.0, "1/m", 0.0 => 10000.0;
        /// How many times longer the breakup's features are along the strand than across it:
        /// flame tongues streaked along the hair.
        breakup_stretch: f32 = 3.0, "", 0.01 => 100.0;
        /// Speed at which each piece's breakup pattern slides along it, root → tip.
        breakup_speed: f32 = 0.6, "m/s", -1000.0 => 1000.0;
        /// Fire speed along the strand tangent in `vel`, root → tip (negative: tip → root).
        flow: f32 = 1.0, "m/s", -1000.0 => 1000.0;
        /// Multiplier of flow along the strand.
        flow_ramp: Ramp = Ramp::constant(1.0), "", -100.0 => 100.0;
        /// Weight of the strand's own velocity in `vel` (1: the fire moves with the hair).
        follow_motion: f32 = 1.0, "", 0.0 => 100.0;
        /// Licks each strand sheds per second near its tip (0: none).
        licks: f32 = 8.0, "1/s", 0.0 => 10000.0;
        /// Where on the strand licks break off: from this u to the tip.
        lick_start: f32 = 0.7, "", 0.0 => 1.0;
        /// How long a lick lives; it fades out over this time.
        lick_lifetime: f32 = 0.2, "s", 0.001 => 100.0;
        /// Radius of a newborn lick (it thins to half as it fades).
        lick_radius: f32 = 0.02, "m", 0.0 => 10.0;
        /// How much of its trail a lick draws: it spans its path over the last lick_stretch seconds.
        lick_stretch: f32 = 0.05, "s", 0.0 => 100.0;
        /// Share of the hair's velocity a lick keeps once it breaks off (0: it hangs where it was
        /// born and the hair leaves it behind; 1: it moves with the hair).
        lick_inherit: f32 = 0.3, "", 0.0 => 1.0;
        /// Upward acceleration of a lick (m/s²): licks rise as they fade.
        buoyancy: f32 = 2.0, "m/s²", -1000.0 => 1000.0;
        /// Seed of the noise and the licks.
        seed: u64 = 1, "";
    }
}
