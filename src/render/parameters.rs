//! The `[render]` section: camera, light, smoke and flame shading of the
//! preview renderer (thesis §6.2, §8.4).

use glam::Vec3;

use crate::params::ramp::{ColorRamp, Interpolation, Ramp};
use crate::{param_enum, parameters};

param_enum! {
    /// How flame colour is chosen (thesis §6.2).
    pub enum Shading {
        /// Blackbody colour of the temperature (Planck's law, CIE 1931 → sRGB).
        Physical = "physical",
        /// The artist's colour ramp over heat.
        Ramp = "ramp",
    }
}

/// Thesis §6.2: fire is "a ramp from bright yellow to deep brown red";
/// position 0 is the coolest heat, 1 the hottest.
pub fn default_flame_ramp() -> ColorRamp {
    Ramp::new(
        Interpolation::Linear,
        vec![
            (0.0, Vec3::new(0.25, 0.04, 0.01)),
            (0.5, Vec3::new(0.9, 0.3, 0.03)),
            (1.0, Vec3::new(1.0, 0.9, 0.45)),
        ],
    )
}

parameters! {
    /// The preview render (thesis §6.2, §8.4): density is smoke, temperature
    /// the density of flame, heat picks the flame colour from the ramp.
    section "render";
    pub struct RenderParameters {
        /// Image width (width × height at most 8192 × 4096 pixels).
        width: u32 = 640, "px", 16 => 8192;
        /// Image height.
        height: u32 = 360, "px", 16 => 8192;
        /// Camera position (the default frames the default scene's fire region, 1.25 to 2.5 m high, from the front).
        camera_position: Vec3 = Vec3::new(0.0, 1.9, 2.5), "m", -10000.0 => 10000.0;
        /// The point the camera looks at.
        camera_look_at: Vec3 = Vec3::new(0.0, 1.9, 0.0), "m", -10000.0 => 10000.0;
        /// The direction that is up in the image.
        camera_up: Vec3 = Vec3::Y, "", -1000.0 => 1000.0;
        /// Vertical field of view.
        fov: f32 = 40.0, "deg", 1.0 => 170.0;
        /// How far the camera moves with the character over the ground: 0 a fixed camera, 1 a
        /// tracking shot that keeps the head where it was at the start frame (its x and z followed,
        /// not its bob; a crowd's mean head). It moves the shot's camera too.
        camera_follow: f32 = 0.0, "", 0.0 => 1.0;
        /// A dolly: the camera's distance to its look-at point over the shot, as a fraction of
        /// its own (below 1 moves in, above 1 pulls back), over u from 0 at `output.frame_start`
        /// to 1 at `output.frame_end`. The look-at point, the up direction and the field of view
        /// stay; it moves a tracking or the shot's camera too. The USD stage's camera follows it.
        camera_dolly: Ramp = Ramp::constant(1.0), "", 0.05 => 20.0;
        /// Primary ray step, in voxels.
        step: f32 = 0.5, "voxels", 0.05 => 8.0;
        /// Step of the rays toward the light that precompute smoke shadows, in voxels.
        shadow_step: f32 = 1.0, "voxels", 0.1 => 8.0;
        /// Smoke absorption per metre per unit density (RGB).
        absorption: Vec3 = Vec3::splat(10.0), "1/m", 0.0 => 1e6;
        /// Smoke scattering per metre per unit density (RGB).
        scattering: Vec3 = Vec3::splat(30.0), "1/m", 0.0 => 1e6;
        /// Direction toward the light (normalised when used).
        light_direction: Vec3 = Vec3::new(0.5, 1.0, 0.5), "", -1000.0 => 1000.0;
        /// Light colour times intensity (linear RGB).
        light_color: Vec3 = Vec3::splat(1.0), "", 0.0 => 1e6;
        /// Flame colour: "physical" (blackbody of temperature) or "ramp" (colour ramp over heat).
        shading: Shading = Shading::Physical, "";
        /// Emitted radiance per metre per unit of flame density.
        emission_intensity: f32 = 5.0, "1/m", 0.0 => 1e6;
        /// Weight of the temperature field in the flame density (thesis §8.4: temperature is the density of flame).
        temperature_weight: f32 = 1.0, "", 0.0 => 1e6;
        /// Weight of the flame field in the flame density.
        flame_weight: f32 = 0.0, "", 0.0 => 1e6;
        /// Kelvin at temperature 0: T_K = temperature_offset + temperature × kelvin_per_unit.
        temperature_offset: f32 = 500.0, "K", 0.0 => 1e5;
        /// Kelvin per unit of the temperature field.
        kelvin_per_unit: f32 = 1500.0, "K", 0.0 => 1e5;
        /// Flame colour ramp over heat (position = heat / heat_max; thesis §6.2 yellow to brown red).
        flame_ramp: ColorRamp = default_flame_ramp(), "";
        /// Heat at the ramp's position 1 (heat falls back to temperature when absent).
        heat_max: f32 = 1.0, "", 1e-6 => 1e6;
        /// Seed of the per-pixel jitter of the ray start.
        seed: u64 = 1, "";
        /// Strand layer line width (0: strands not drawn).
        strand_width: f32 = 1.5, "px", 0.0 => 64.0;
        /// Strand layer colour (linear RGB).
        strand_color: Vec3 = Vec3::new(0.9, 0.75, 0.5), "", 0.0 => 1e6;
        /// Draw the character (head sphere, or the `groom.mesh` head with `groom.scalp = "mesh"`; neck and torso capsules) as a shaded surface that hides the fire behind it.
        character: bool = true, "";
        /// Character albedo (linear RGB; dark, so the fire reads over it).
        character_color: Vec3 = Vec3::splat(0.08), "", 0.0 => 1.0;
        /// Ambient light on the character, as a fraction of light_color added to the Lambert term.
        character_ambient: f32 = 0.3, "", 0.0 => 10.0;
    }
}
