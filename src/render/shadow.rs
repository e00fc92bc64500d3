//! Smoke shadows: for every voxel of every allocated tile, the transmittance
//! of the smoke between it and the directional light, found by marching
//! toward the light once per voxel before the camera rays run. Primary rays
//! then read it trilinearly instead of casting a shadow ray per sample.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::render::{shadow::light_transmittance, Volume};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut v = Volume::new(topo);
//! v.density = Some(Field::new(&v.topo, 0.0));
//! let t = light_transmittance(&v, Vec3::Y, Vec3::ONE, 1.0);
//! assert_eq!(t.get(&v.topo, IVec3::new(3, 3, 3)), Vec3::ONE); // no smoke, full light
//! ```

use glam::Vec3;
use rayon::prelude::*;

use super::volume::{Sampler, Volume};
use crate::grid::{offset_to_local, tile_origin, Field, TILE_VOXELS};

/// Transmittance (RGB) toward the light at each voxel. `to_light` points at
/// the light, `extinction` is absorption + scattering per metre per unit
/// density, `step` is in voxels.
pub fn light_transmittance(v: &Volume, to_light: Vec3, extinction: Vec3, step: f32) -> Field<Vec3> {
    let mut out = Field::new(&v.topo, Vec3::ONE);
    let dir = to_light.normalize_or_zero();
    let Some((lo, hi)) = v.topo.index_bbox() else {
        return out;
    };
    if v.density.is_none() || dir == Vec3::ZERO {
        return out;
    }
    let (lo, hi) = (lo.as_vec3() - 1.0, hi.as_vec3() + 1.0);
    let ds = step * v.topo.transform.voxel_size;
    let coords = v.topo.coords();
    out.tiles_mut()
        .par_iter_mut()
        .enumerate()
        .for_each(|(slot, tile)| {
            let mut s = Sampler::new(v, None);
            let origin = tile_origin(coords[slot]);
            for (n, t) in tile.iter_mut().enumerate().take(TILE_VOXELS) {
                let p0 = (origin + offset_to_local(n)).as_vec3();
                // Leave the bounding box of the tiles: nothing beyond casts shadow.
                let inv = dir.recip();
                let t_exit = ((lo - p0) * inv).max((hi - p0) * inv).min_element();
                let mut tau = 0.0;
                let mut x = 0.5 * step;
                while x < t_exit {
                    tau += s.sample(p0 + dir * x).density;
                    if tau * ds * extinction.min_element() > 30.0 {
                        break;
                    }
                    x += step;
                }
                *t = (-extinction * (tau * ds)).exp();
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Topology, Transform};
    use glam::IVec3;

    #[test]
    fn slab_attenuates_by_beer_lambert() {
        // A slab of density 1 filling y in 8..16 (one tile row) over a 3×3 tile floor.
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        let tiles: Vec<IVec3> = (0..3)
            .flat_map(|x| (0..3).flat_map(move |y| (0..3).map(move |z| IVec3::new(x, y, z))))
            .collect();
        topo.insert_tiles(tiles);
        let mut d = Field::new(&topo, 0.0f32);
        for (slot, &c) in topo.coords().iter().enumerate() {
            if c.y == 1 {
                d.tiles_mut()[slot] = [1.0; 512];
            }
        }
        let mut v = Volume::new(topo);
        v.density = Some(d);
        let t = light_transmittance(&v, Vec3::Y, Vec3::splat(2.0), 0.5);
        // Below the slab the light crossed 8 voxels = 0.8 m of density 1: exp(-1.6).
        let below = t.get(&v.topo, IVec3::new(12, 4, 12)).x;
        assert!((below - (-1.6f32).exp()).abs() < 0.02, "{below}");
        let above = t.get(&v.topo, IVec3::new(12, 20, 12)).x;
        assert!((above - 1.0).abs() < 1e-6);
    }
}
