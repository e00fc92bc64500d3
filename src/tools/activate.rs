//! Allocate the tiles a world-space shape touches: an axis-aligned box, or a
//! capsule (a segment with a radius, the shape of a strand segment).
//!
//! ```
//! use firehair::grid::{Topology, Transform};
//! use firehair::tools::activate::activate_box;
//! use glam::Vec3;
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! // 1.6 m cube: voxels 0..=16 on each axis span tiles 0..=2.
//! assert_eq!(activate_box(&mut topo, Vec3::ZERO, Vec3::splat(1.6)), 27);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::round::{ceil3, floor3};
use crate::grid::{tile_of, Topology, TILE_DIM};

/// Tiles holding any voxel centre inside the world box; returns how many were new.
pub fn activate_box(topo: &mut Topology, min: Vec3, max: Vec3) -> usize {
    let tiles = box_tiles(topo, min, max).collect::<Vec<_>>();
    topo.insert_tiles(tiles)
}

fn box_tiles(topo: &Topology, min: Vec3, max: Vec3) -> impl Iterator<Item = IVec3> {
    let lo = tile_of(ceil3(topo.transform.world_to_index(min)).as_ivec3());
    let hi = tile_of(floor3(topo.transform.world_to_index(max)).as_ivec3());
    (lo.x..=hi.x).flat_map(move |x| {
        (lo.y..=hi.y).flat_map(move |y| (lo.z..=hi.z).map(move |z| IVec3::new(x, y, z)))
    })
}

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length()
}

/// Tiles that may hold a voxel centre within `radius` of segment `a`–`b`
/// (conservative by half a tile diagonal); returns how many were new.
pub fn activate_capsule(topo: &mut Topology, a: Vec3, b: Vec3, radius: f32) -> usize {
    let tiles = capsule_tiles(topo, a, b, radius);
    topo.insert_tiles(tiles)
}

/// The tiles [`activate_capsule`] would allocate, without changing the topology.
pub fn capsule_tiles(topo: &Topology, a: Vec3, b: Vec3, radius: f32) -> Vec<IVec3> {
    let r = Vec3::splat(radius);
    let dx = topo.transform.voxel_size;
    let half_diag = 0.5 * 3f32.sqrt() * (TILE_DIM as f32 - 1.0) * dx;
    box_tiles(topo, a.min(b) - r, a.max(b) + r)
        .filter(|&t| {
            let lo = t * TILE_DIM;
            let centre = topo
                .transform
                .index_to_world_f(lo.as_vec3() + Vec3::splat(3.5));
            segment_distance(centre, a, b) <= radius + half_diag
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn capsule_covers_every_voxel_within_radius() {
        let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
        let (a, b, r) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.7, -0.4), 0.12);
        activate_capsule(&mut topo, a, b, r);
        let t = topo.transform;
        let (lo, hi) = (
            t.world_to_voxel(a.min(b) - r),
            t.world_to_voxel(a.max(b) + r),
        );
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    let ijk = IVec3::new(x, y, z);
                    if segment_distance(t.index_to_world(ijk), a, b) <= r {
                        assert!(topo.slot(tile_of(ijk)).is_some(), "{ijk} missed");
                    }
                }
            }
        }
        // And it is not the whole bounding box.
        let bbox_tiles = box_tiles(&topo, a.min(b) - r, a.max(b) + r).count();
        assert!(topo.len() < bbox_tiles, "{} of {bbox_tiles}", topo.len());
    }
}
