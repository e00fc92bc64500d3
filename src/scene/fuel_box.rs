//! Whether the world box (`pyro.bbox_min` to `pyro.bbox_max`) can hold any
//! of the fuel source at the shot's first frame: the hair is groomed (not
//! simulated, not settled) and posed at the first frame, and some strand
//! must pass within the source's reach of the box: its cylinder's radius
//! there (`fuel.radius` times `radius_ramp`), plus half the spacing of the
//! samples along it. A box that holds none would simulate an empty shot;
//! [`Scene::check_inputs`] refuses it. The test is geometric, so its cost
//! does not grow with the source's size (a 5 m `fuel.radius` would
//! rasterise billions of voxels), and it refuses only boxes that hold
//! clearly nothing.
//!
//! ```
//! use firehair::scene::Scene;
//! let mut s = Scene::builtin();
//! s.apply_override("pyro.bbox_min=[0.3, 1.25, -0.5]").unwrap();
//! let e = s.check_inputs("shot.toml").unwrap_err();
//! assert!(e.to_string().contains("holds none of the fuel source"), "{e}");
//! ```

use glam::Vec3;

use super::Scene;
use crate::hair::{HairError, HairSections, HairSimulation};

/// Samples of each strand segment tested against the box.
const SAMPLES: usize = 4;

/// How much of the fuel source at the first frame the box can hold: `None`
/// when it can hold some (or the source emits nothing, so no box would
/// help), else the world bounds of the source.
pub(super) fn fuel_outside_box(scene: &Scene) -> Result<Option<(Vec3, Vec3)>, HairError> {
    let f = &scene.fuel;
    if f.fuel <= 0.0 && f.temperature <= 0.0 && f.density <= 0.0 {
        return Ok(None);
    }
    // The groom where it starts; the sag-free settle (most of the set-up's
    // cost) moves a strand by far less than the reach, so it is skipped.
    let mut hp = scene.hair.clone();
    hp.sag_free = false;
    let sections = HairSections {
        hair: &hp,
        ..scene.hair_sections()
    };
    let mut hair = HairSimulation::new(sections)?;
    let t = hair.frame_time(scene.output.frame_start);
    let strands = &hair.advance_to(t)?.strands;
    let p = &scene.pyro;
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for s in strands {
        let n = s.points.len().saturating_sub(1).max(1) as f32;
        for (i, w) in s.points.windows(2).enumerate() {
            let step = w[0].distance(w[1]) / (2 * SAMPLES) as f32;
            for k in 0..=SAMPLES {
                let a = k as f32 / SAMPLES as f32;
                let q = w[0].lerp(w[1], a);
                // The cylinder's radius here, plus half the sample spacing.
                let reach = f.radius * f.radius_ramp.eval((i as f32 + a) / n).max(0.0);
                if q.distance(q.clamp(p.bbox_min, p.bbox_max)) <= reach + step {
                    return Ok(None);
                }
                (lo, hi) = (lo.min(q - reach), hi.max(q + reach));
            }
        }
    }
    Ok((lo.x <= hi.x).then_some((lo, hi)))
}
