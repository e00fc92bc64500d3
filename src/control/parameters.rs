//! The `[control]` section.

use crate::parameters;
use crate::params::ramp::{Interpolation, Ramp};
use crate::params::source_mode::SourceMode;

parameters! {
    /// The velocity control field built around each strand (thesis §7.2, §8.2).
    section "control";
    pub struct ControlParameters {
        /// Points each strand is resampled to, by equal arc length (thesis default 1000).
        samples: u32 = 1000, "", 2 => 1_000_000;
        /// Target spacing of the scattered point cloud (thesis "Point Distance"). Each sample
        /// gets on average π·r²·Δs / point_distance³ scattered copies (r the local tube radius,
        /// Δs the sample spacing), at least one, so smaller values give a denser cloud. The
        /// default 0.7 voxel puts about 12 points in each one-voxel kernel, so no voxel inside
        /// the tube is missed; larger values fall back to the thesis' one point per sample.
        point_distance: f32 = 0.007, "m", 0.0001 => 10.0;
        /// Tube radius multiplier (thesis "Tube thickness"): radius = tube_thickness × tube_shape(u).
        tube_thickness: f32 = 0.025, "m", 0.0 => 10.0;
        /// Tube radius profile from root (u = 0) to tip (u = 1) (thesis "Tube shape").
        tube_shape: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 1.0), (1.0, 0.6)]), "", 0.0 => 100.0;
        /// Speed along the strand tangent (thesis "velocity scale").
        velocity_scale: f32 = 1.0, "m/s", -1000.0 => 1000.0;
        /// Multiplier of the tangent speed and the noise along the strand (thesis "Velocity ramp").
        velocity_ramp: Ramp = Ramp::constant(1.0), "", -100.0 => 100.0;
        /// Flip the tangent to point tip → root (thesis Reverse SOP, step 6). Ramps stay root → tip.
        reverse: bool = false, "";
        /// Weight of the strand's own simulated velocity added to each point: 1 = the field
        /// moves with the hair so the fire keeps up with a moving head, 0 = tangents only.
        follow_motion: f32 = 1.0, "", 0.0 => 100.0;
        /// Curl-noise speed added to the field (Bridson et al. 2007). The thesis adds it to each
        /// scattered point at its position; it is added once a voxel, at the centroid of the points
        /// the voxel averages, times their mean velocity ramp: the same average up to the noise's
        /// curvature over a kernel.
        noise_amplitude: f32 = 0.3, "m/s", 0.0 => 1000.0;
        /// Curl-noise spatial frequency (features ≈ 1 / frequency).
        noise_frequency: f32 = 8.0, "1/m", 0.0 => 10000.0;
        /// How fast the curl noise evolves.
        noise_speed: f32 = 1.0, "1/s", 0.0 => 1000.0;
        /// Seed of the scatter and the noise.
        seed: u64 = 1, "";
        /// Kernel radius with which each point reaches the voxels around it (thesis Fluid Source
        /// "sample distance"); never less than 0.87 voxel, so each point reaches its nearest voxel.
        sample_distance: f32 = 0.01, "m", 0.0 => 1.0;
        /// How the field's velocity combines with the fire's. `set` (default): inside the tubes the
        /// fire moves at the strands' velocity (blended by tube coverage × `pyro.ratio`, after the
        /// pressure projection), so the control steers without making the fire race (thesis §9.1).
        /// `add`: the thesis' Fig 8.24b, added at `pyro.ratio` by `pyro.guide_mode`. `max`: the
        /// larger per component. Fuel and temperature are never sourced from the control field.
        velocity_mode: SourceMode = SourceMode::Set, "";
        /// Where the strand mask starts to rise, in tube radii from the strand (inside it the
        /// mask is 0 and the pyro stage's `strand_cooling` does nothing).
        mask_inner: f32 = 0.5, "tube radii", 0.0 => 100.0;
        /// Where the strand mask reaches 1, in tube radii: beyond it the fire is off the hair and
        /// `strand_cooling` acts in full. Fire leaving a tip dies within (mask_outer − mask_inner)
        /// tube radii.
        mask_outer: f32 = 1.5, "tube radii", 0.0 => 100.0;
    }
}
