//! The ray marcher: emission–absorption volume rendering with single
//! scattering of one directional light, over the occupied tiles only.
//!
//! Along a camera ray, at steps `ds` placed at `(k + jitter) · step` (the
//! jitter is a hash of the pixel index, so a frame renders the same twice
//! and on any thread count), with density `ρ`, extinction
//! `σt = ρ (absorption + scattering)` and step transmittance `e^{−σt ds}`:
//!
//! - smoke    `L_s += T · ρ σs · light · T_light · (1 − e^{−σt ds}) / σt`
//! - emission `L_e += T · ε · colour · (1 − e^{−σt ds}) / σt`, with flame
//!   density `ε = emission_intensity (w_T · temperature + w_F · flame)`
//!   (thesis §8.4) and `colour` blackbody of `T_K = temperature_offset +
//!   temperature · kelvin_per_unit` (physical) or `flame_ramp(heat / heat_max)`.
//!
//! The phase function is isotropic and normalised to 1, so an opaque white
//! smoke of albedo 1 facing the light reads `light_color` (as `vdb_render`).
//! Alpha is `1 − mean(T)`. Rows run in parallel; each pixel is independent.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::render::{render, RenderParameters, Volume};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut v = Volume::new(topo);
//! v.density = Some(Field::new(&v.topo, 0.0));
//! v.density.as_mut().unwrap().fill(1.0);
//! let p = RenderParameters { width: 32, height: 32, camera_position: Vec3::new(0.2, 0.2, 2.0),
//!     camera_look_at: Vec3::splat(0.2), ..Default::default() };
//! let img = render(&v, &p).unwrap();
//! assert!(img.alpha[16 * 32 + 16] > 0.9 && img.alpha[0] == 0.0);
//! ```

use glam::Vec3;
use rayon::prelude::*;

use super::amanatides1987_dda::Occupancy;
use super::image::Image;
use super::parameters::Shading;
use super::shadow::light_transmittance;
use super::volume::{Sampler, Volume};
use super::wyman2013_blackbody::Blackbody;
use super::{camera::Camera, RenderError, RenderParameters};
use crate::tools::noise::random01;

/// One ray's result.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RayResult {
    /// Emitted radiance reaching the camera.
    pub emission: Vec3,
    /// Scattered light reaching the camera.
    pub smoke: Vec3,
    /// Transmittance through the whole volume.
    pub transmittance: Vec3,
}

/// Renders the volume with the camera, light and shading of `p`.
pub fn render(v: &Volume, p: &RenderParameters) -> Result<Image, RenderError> {
    v.validate()?;
    let cam = Camera::new(p)?;
    let ext = p.absorption + p.scattering;
    let light = v
        .density
        .as_ref()
        .map(|_| light_transmittance(v, p.light_direction, ext, p.shadow_step));
    let ctx = Context {
        v,
        p,
        occ: Occupancy::new(&v.topo),
        light: light.as_ref(),
        blackbody: Blackbody::default(),
    };
    let (w, h) = (p.width as usize, p.height as usize);
    let mut img = Image::new(p.width, p.height);
    let rows: Vec<Vec<RayResult>> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut s = Sampler::new(v, ctx.light);
            (0..w)
                .map(|x| {
                    let jitter = random01(p.seed, (y * w + x) as u64);
                    let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5);
                    ctx.march(&mut s, cam.position, d, jitter)
                })
                .collect()
        })
        .collect();
    for (y, row) in rows.into_iter().enumerate() {
        for (x, r) in row.into_iter().enumerate() {
            let i = y * w + x;
            img.emission[i] = r.emission;
            img.smoke[i] = r.smoke;
            img.alpha[i] = 1.0 - (r.transmittance.x + r.transmittance.y + r.transmittance.z) / 3.0;
        }
    }
    Ok(img)
}

/// As [`render`], plus the strands (world-space polylines) drawn as their
/// own layer, seen through the volume in the beauty.
pub fn render_with_strands(
    v: &Volume,
    p: &RenderParameters,
    strands: &[Vec<Vec3>],
) -> Result<Image, RenderError> {
    let mut img = render(v, p)?;
    img.strands = super::strands::draw_strands(&Camera::new(p)?, p, strands);
    Ok(img)
}

struct Context<'a> {
    v: &'a Volume,
    p: &'a RenderParameters,
    occ: Occupancy,
    light: Option<&'a crate::grid::Field<Vec3>>,
    blackbody: Blackbody,
}

impl Context<'_> {
    /// Marches the world ray `o + t d` (d unit).
    fn march(&self, s: &mut Sampler<'_>, o: Vec3, d: Vec3, jitter: f32) -> RayResult {
        let p = self.p;
        let tf = &self.v.topo.transform;
        let oi = tf.world_to_index(o);
        let step = p.step;
        let ds = step * tf.voxel_size;
        let ext = p.absorption + p.scattering;
        let mut out = RayResult {
            transmittance: Vec3::ONE,
            ..Default::default()
        };
        let emits = self.v.temperature.is_some() || self.v.flame.is_some();
        for (t0, t1) in self.occ.spans(oi, d, f32::INFINITY) {
            let mut k = ((t0 / step) - jitter).ceil();
            loop {
                let t = (k + jitter) * step;
                if t >= t1 {
                    break;
                }
                k += 1.0;
                let q = s.sample(oi + d * t);
                let rho = q.density.max(0.0);
                let flame = if emits {
                    (p.temperature_weight * q.temperature + p.flame_weight * q.flame).max(0.0)
                        * p.emission_intensity
                } else {
                    0.0
                };
                if rho <= 0.0 && flame <= 0.0 {
                    continue;
                }
                let sigma_t = ext * rho;
                let dt = (-sigma_t * ds).exp();
                // ∫ e^{−σt s} ds over the step, exact for constant σt.
                let wgt = Vec3::select(
                    sigma_t.cmpgt(Vec3::splat(1e-6)),
                    (Vec3::ONE - dt) / sigma_t,
                    Vec3::splat(ds),
                );
                let tr = out.transmittance;
                if rho > 0.0 {
                    let lit = q.light.max(Vec3::ZERO) * p.light_color;
                    out.smoke += tr * p.scattering * rho * lit * wgt;
                }
                if flame > 0.0 {
                    out.emission += tr * self.flame_color(q.temperature, q.heat) * flame * wgt;
                }
                out.transmittance = tr * dt;
                if out.transmittance.max_element() < 1e-4 {
                    return out;
                }
            }
        }
        out
    }

    fn flame_color(&self, temperature: f32, heat: f32) -> Vec3 {
        let heat = self.v.heat.is_some().then_some(heat);
        flame_color(self.p, &self.blackbody, temperature, heat)
    }
}

/// Flame colour of a sample: blackbody of `T_K = temperature_offset +
/// temperature · kelvin_per_unit` (physical), or the ramp at
/// `heat / heat_max` where heat falls back to temperature (ramp).
pub fn flame_color(
    p: &RenderParameters,
    bb: &Blackbody,
    temperature: f32,
    heat: Option<f32>,
) -> Vec3 {
    match p.shading {
        Shading::Physical => bb.rgb(p.temperature_offset + temperature * p.kelvin_per_unit),
        Shading::Ramp => p.flame_ramp.eval(heat.unwrap_or(temperature) / p.heat_max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::parameters::default_flame_ramp;

    #[test]
    fn ramp_mode_gives_the_ramp_at_its_control_points() {
        let p = RenderParameters {
            shading: Shading::Ramp,
            heat_max: 2.0,
            ..Default::default()
        };
        let bb = Blackbody::default();
        for &(u, c) in default_flame_ramp().points() {
            assert_eq!(flame_color(&p, &bb, 0.0, Some(u * 2.0)), c);
            assert_eq!(flame_color(&p, &bb, u * 2.0, None), c); // heat falls back to temperature
        }
    }

    #[test]
    fn physical_mode_maps_temperature_to_kelvin() {
        let p = RenderParameters {
            temperature_offset: 500.0,
            kelvin_per_unit: 1000.0,
            ..Default::default()
        };
        let bb = Blackbody::default();
        assert_eq!(flame_color(&p, &bb, 6.0, None), bb.rgb(6500.0));
    }
}
