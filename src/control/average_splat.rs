//! Point cloud → sparse averaged velocity field (the thesis' Fluid Source
//! SOP with its "sample distance", §8.2): every voxel gets the weighted
//! AVERAGE of the velocities of the points within `h` of its centre, so
//! where the tubes of two strands overlap their velocities average
//! instead of adding.
//!
//! Kernel `w(d) = (1 − d²/h²)²` for `d < h`, zero beyond, so the field is
//! exactly zero farther than `h` from every point. `vel = Σ w·v / Σ w`
//! and `weight = Σ w` are both returned; the weight tells the consumer
//! how well covered a voxel is (it is about the number of points within
//! `h`, so it grows with the cloud density).
//!
//! Parallel and deterministic: points are binned by tile
//! ([`crate::tools::tile_bins`]), each tile gathers its points in point order on
//! one thread, so the bits do not depend on the thread count. Cost: one
//! pass over the points for binning plus, per point, the voxels of its
//! kernel box (`(2h/dx + 1)³`, 27 for `h` = one voxel).
//!
//! ```
//! use firehair::control::average_splat::splat_average;
//! use firehair::tools::tile_bins::TileBins;
//! use firehair::control::wang2016_scatter::ControlPoint;
//! use firehair::grid::Transform;
//! use glam::{IVec3, Vec3};
//! let pts = [
//!     ControlPoint { pos: Vec3::ZERO, vel: Vec3::X },
//!     ControlPoint { pos: Vec3::new(0.0, 0.05, 0.0), vel: Vec3::Y },
//! ];
//! let f = splat_average(&pts, Transform::new(0.1, Vec3::ZERO), 0.1, &mut TileBins::new());
//! // Voxel (0,0,0) sees both points, the nearer one (0 m) with more weight than the other (0.05 m).
//! let v = f.vel.get(&f.topo, IVec3::ZERO);
//! assert!(v.x > v.y && v.y > 0.0 && (v.length() - 1.0).abs() < 0.3);
//! assert_eq!(f.weight.get(&f.topo, IVec3::new(3, 0, 0)), 0.0);
//! ```

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::wang2016_scatter::ControlPoint;
use super::ControlField;
use crate::grid::round::{ceil3, floor3};
use crate::grid::{
    tile_of, tile_origin, voxel_offset, Field, Mask, Topology, Transform, TILE_DIM, TILE_VOXELS,
};
use crate::tools::tile_bins::TileBins;

/// Smallest kernel radius in voxels: half the voxel diagonal, so every
/// point reaches the voxel centre nearest to it.
pub const MIN_RADIUS_VOXELS: f32 = 0.8661;

/// The kernel radius (m) actually used for a requested sample distance.
pub fn kernel_radius(sample_distance: f32, voxel_size: f32) -> f32 {
    sample_distance.max(MIN_RADIUS_VOXELS * voxel_size)
}

/// Rasterizes `points` with kernel radius `sample_distance` (raised to
/// [`kernel_radius`]) onto the lattice of `transform`. Non-finite points
/// are skipped. Tiles are allocated only where some voxel gets a weight.
pub fn splat_average(
    points: &[ControlPoint],
    transform: Transform,
    sample_distance: f32,
    bins: &mut TileBins,
) -> ControlField {
    let mut topo = Topology::new(transform);
    let dx = transform.voxel_size;
    if !(dx > 0.0 && dx.is_finite()) {
        let (vel, weight) = (Field::new(&topo, Vec3::ZERO), Field::new(&topo, 0.0));
        return ControlField {
            topo,
            vel,
            weight,
            mask: None,
        };
    }
    let h = kernel_radius(sample_distance, dx) / dx; // index units
    let h2 = h * h;
    let kernel_box = |q: Vec3| {
        (
            ceil3(q - Vec3::splat(h)).as_ivec3(),
            floor3(q + Vec3::splat(h)).as_ivec3(),
        )
    };
    let index_pos: Vec<Vec3> = points
        .par_iter()
        .map(|p| transform.world_to_index(p.pos))
        .collect();
    bins.build(points.len(), |i, out| {
        let q = index_pos[i];
        if !(q.is_finite() && points[i].vel.is_finite()) || q.abs().max_element() > 1e9 {
            return;
        }
        let (lo, hi) = kernel_box(q);
        let (tlo, thi) = (tile_of(lo), tile_of(hi));
        for x in tlo.x..=thi.x {
            for y in tlo.y..=thi.y {
                for z in tlo.z..=thi.z {
                    out.push(IVec3::new(x, y, z));
                }
            }
        }
    });
    type TileOut = (
        IVec3,
        Mask,
        Box<[f32; TILE_VOXELS]>,
        Box<[Vec3; TILE_VOXELS]>,
    );
    let tiles: Vec<Option<TileOut>> = (0..bins.len())
        .into_par_iter()
        .map(|b| {
            if crate::signals::stop_requested() {
                return None;
            }
            let tile = bins.tiles()[b];
            let origin = tile_origin(tile);
            let top = origin + IVec3::splat(TILE_DIM - 1);
            let mut w = Box::new([0.0f32; TILE_VOXELS]);
            let mut v = Box::new([Vec3::ZERO; TILE_VOXELS]);
            for &i in bins.items(b) {
                let q = index_pos[i as usize];
                let vel = points[i as usize].vel;
                let (lo, hi) = kernel_box(q);
                let (lo, hi) = (lo.max(origin), hi.min(top));
                for x in lo.x..=hi.x {
                    for y in lo.y..=hi.y {
                        for z in lo.z..=hi.z {
                            let ijk = IVec3::new(x, y, z);
                            let d2 = (ijk.as_vec3() - q).length_squared();
                            if d2 < h2 {
                                let k = 1.0 - d2 / h2;
                                let k = k * k;
                                let o = voxel_offset(ijk);
                                w[o] += k;
                                v[o] += vel * k;
                            }
                        }
                    }
                }
            }
            let mut mask = Mask::EMPTY;
            for o in 0..TILE_VOXELS {
                if w[o] > 0.0 {
                    v[o] /= w[o];
                    mask.set(o, true);
                }
            }
            (!mask.is_empty()).then_some((tile, mask, w, v))
        })
        .collect();
    // Given up part-way: an empty field (the caller discards it).
    let tiles: Vec<TileOut> = match crate::signals::stop_requested() {
        true => Vec::new(),
        false => tiles.into_iter().flatten().collect(),
    };
    topo.insert_tiles_masked(tiles.iter().map(|t| (t.0, t.1)));
    let mut vel = Field::new(&topo, Vec3::ZERO);
    let mut weight = Field::new(&topo, 0.0f32);
    for (tile, _, w, v) in &tiles {
        // Bins are sorted by coordinate, as topology slots are.
        let s = topo.slot(*tile).expect("tile was just inserted");
        weight.tiles_mut()[s] = **w;
        vel.tiles_mut()[s] = **v;
    }
    ControlField {
        topo,
        vel,
        weight,
        mask: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::offset_to_local;

    #[test]
    fn averages_not_sums_and_stays_inside_the_kernel() {
        let t = Transform::new(0.01, Vec3::ZERO);
        // Two points at the same place, same velocity: the average is that velocity.
        let p = ControlPoint {
            pos: Vec3::new(0.002, 0.001, 0.0),
            vel: Vec3::new(0.5, 0.0, -1.0),
        };
        let f = splat_average(&[p, p], t, 0.02, &mut TileBins::new());
        let mut active = 0;
        for (s, &c) in f.topo.coords().iter().enumerate() {
            for o in f.topo.masks()[s].iter_on() {
                let ijk = tile_origin(c) + offset_to_local(o);
                let d = t.index_to_world(ijk).distance(p.pos);
                assert!(d < 0.02, "voxel {ijk} at {d} m is outside the kernel");
                assert!((f.vel.tiles()[s][o] - p.vel).length() < 1e-6);
                active += 1;
            }
        }
        // Voxels within 2 voxels of a point near the origin: about 4/3 π 2³ ≈ 33.
        assert!((25..=40).contains(&active), "{active}");
        // A point skipped when not finite; a tiny kernel still reaches the nearest voxel.
        let nan = ControlPoint {
            pos: Vec3::NAN,
            vel: Vec3::X,
        };
        let f = splat_average(&[nan, p], t, 0.0, &mut TileBins::new());
        assert!(f.weight.get(&f.topo, IVec3::ZERO) > 0.0);
        assert_eq!(f.topo.len(), 1);
    }
}
