//! Trilinear sampling of a field at a continuous index-space position.
//!
//! Voxel `ijk` holds the value at index position `ijk` (cell centre). Outside
//! the allocated tiles a field reads its background, so sampling near the
//! edge of the active region blends toward the background.
//!
//! The staggered variant reads a MAC velocity: component `x` of voxel `ijk`
//! is the face value at `(i − ½, j, k)`, likewise `y` and `z`.
//!
//! ```
//! use firehair::grid::{Accessor, Field, Topology, Transform};
//! use firehair::tools::sample::trilinear;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut f = Field::new(&topo, 0.0f32);
//! f.set(&topo, IVec3::new(1, 1, 1), 1.0);
//! let mut acc = Accessor::new(&topo, &f);
//! assert_eq!(trilinear(&mut acc, Vec3::new(1.5, 1.0, 1.0)), 0.5);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::{Accessor, GridValue};

/// Trilinear interpolation of the eight voxels around index position `p`.
#[inline]
pub fn trilinear<T: GridValue>(acc: &mut Accessor<'_, T>, p: Vec3) -> T {
    let base = p.floor();
    let f = p - base;
    let b = base.as_ivec3();
    let v = |acc: &mut Accessor<'_, T>, dx, dy, dz| acc.get(b + IVec3::new(dx, dy, dz));
    let c000 = v(acc, 0, 0, 0);
    let c001 = v(acc, 0, 0, 1);
    let c010 = v(acc, 0, 1, 0);
    let c011 = v(acc, 0, 1, 1);
    let c100 = v(acc, 1, 0, 0);
    let c101 = v(acc, 1, 0, 1);
    let c110 = v(acc, 1, 1, 0);
    let c111 = v(acc, 1, 1, 1);
    let lerp = |a: T, b: T, t: f32| a + (b - a) * t;
    let c00 = lerp(c000, c001, f.z);
    let c01 = lerp(c010, c011, f.z);
    let c10 = lerp(c100, c101, f.z);
    let c11 = lerp(c110, c111, f.z);
    lerp(lerp(c00, c01, f.y), lerp(c10, c11, f.y), f.x)
}

/// The eight voxels and weights trilinear sampling at `p` uses; for
/// scattering (splatting) values back onto a grid.
#[inline]
pub fn trilinear_stencil(p: Vec3) -> [(IVec3, f32); 8] {
    let base = p.floor();
    let f = p - base;
    let b = base.as_ivec3();
    let mut out = [(IVec3::ZERO, 0.0); 8];
    for (n, o) in out.iter_mut().enumerate() {
        let d = IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1);
        let w = |bit: i32, t: f32| if bit == 1 { t } else { 1.0 - t };
        *o = (b + d, w(d.x, f.x) * w(d.y, f.y) * w(d.z, f.z));
    }
    out
}

/// Velocity at index position `p` from a staggered (MAC) field.
#[inline]
pub fn staggered(acc: &mut Accessor<'_, Vec3>, p: Vec3) -> Vec3 {
    // Face x of voxel i sits at i − ½, so its lattice is shifted by +½ in x.
    let x = trilinear(acc, p + Vec3::new(0.5, 0.0, 0.0)).x;
    let y = trilinear(acc, p + Vec3::new(0.0, 0.5, 0.0)).y;
    let z = trilinear(acc, p + Vec3::new(0.0, 0.0, 0.5)).z;
    Vec3::new(x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Field, Topology, Transform};

    fn linear(p: Vec3) -> f32 {
        0.5 + 2.0 * p.x - 3.0 * p.y + 0.25 * p.z
    }

    fn block() -> Topology {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::new(1.0, 2.0, 3.0)));
        topo.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9) - 1));
        topo
    }

    #[test]
    fn trilinear_is_exact_for_linear_functions_inside_tiles() {
        let topo = block();
        let mut f = Field::new(&topo, 0.0f32);
        let coords: Vec<_> = topo.coords().to_vec();
        for (s, c) in coords.iter().enumerate() {
            for n in 0..512 {
                let ijk = crate::grid::tile_origin(*c) + crate::grid::offset_to_local(n);
                f.tiles_mut()[s][n] = linear(ijk.as_vec3());
            }
        }
        let mut acc = Accessor::new(&topo, &f);
        let mut worst = 0.0f32;
        for k in 0..200 {
            let t = k as f32 / 200.0;
            let p = Vec3::new(
                -7.3 + 20.0 * t,
                14.9 - 21.0 * t,
                -5.0 + 17.7 * (t * 7.0).fract(),
            );
            worst = worst.max((trilinear(&mut acc, p) - linear(p)).abs());
        }
        assert!(worst < 1e-4, "max error {worst}");
    }

    #[test]
    fn background_is_read_outside_tiles() {
        let topo = block();
        let f = Field::new(&topo, 7.0f32);
        let mut acc = Accessor::new(&topo, &f);
        assert_eq!(trilinear(&mut acc, Vec3::splat(100.5)), 7.0);
    }

    #[test]
    fn stencil_weights_sum_to_one_and_match_sampling() {
        let p = Vec3::new(1.25, -0.5, 3.75);
        let s = trilinear_stencil(p);
        let total: f32 = s.iter().map(|(_, w)| w).sum();
        assert!((total - 1.0).abs() < 1e-6);
        let recon: f32 = s.iter().map(|(c, w)| w * linear(c.as_vec3())).sum();
        assert!((recon - linear(p)).abs() < 1e-5);
    }

    #[test]
    fn staggered_reads_faces() {
        let topo = block();
        let mut f = Field::new(&topo, Vec3::ZERO);
        // u = x on x-faces: face i sits at x = i - 0.5.
        let coords: Vec<_> = topo.coords().to_vec();
        for (s, c) in coords.iter().enumerate() {
            for n in 0..512 {
                let ijk = crate::grid::tile_origin(*c) + crate::grid::offset_to_local(n);
                f.tiles_mut()[s][n] = Vec3::new(ijk.x as f32 - 0.5, 0.0, 0.0);
            }
        }
        let mut acc = Accessor::new(&topo, &f);
        let v = staggered(&mut acc, Vec3::new(2.3, 1.0, 1.0));
        assert!((v.x - 2.3).abs() < 1e-5, "{v}");
    }
}
