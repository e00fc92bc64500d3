//! World ↔ index transform of a grid: a uniform voxel size and a world
//! offset, as OpenVDB's linear transform. The centre of voxel `ijk` is at
//! world `origin + voxel_size * ijk` (OpenVDB's cell-centred convention).
//!
//! ```
//! use firehair::grid::Transform;
//! use glam::{IVec3, Vec3};
//! let t = Transform::new(0.5, Vec3::new(1.0, 0.0, 0.0));
//! assert_eq!(t.index_to_world(IVec3::new(2, 0, 0)), Vec3::new(2.0, 0.0, 0.0));
//! assert_eq!(t.world_to_voxel(Vec3::new(2.2, 0.0, 0.0)), IVec3::new(2, 0, 0));
//! ```

use glam::{IVec3, Vec3};
use serde::Serialize;

/// Uniform scale plus translation, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transform {
    /// Edge length of a voxel (m).
    pub voxel_size: f32,
    /// World position of voxel (0, 0, 0)'s centre (m).
    pub origin: Vec3,
}

impl Transform {
    /// A transform with the given voxel size and world origin.
    pub fn new(voxel_size: f32, origin: Vec3) -> Self {
        Self { voxel_size, origin }
    }

    /// Continuous index-space position of a world point.
    #[inline]
    pub fn world_to_index(&self, p: Vec3) -> Vec3 {
        (p - self.origin) / self.voxel_size
    }

    /// World position of a continuous index-space point.
    #[inline]
    pub fn index_to_world_f(&self, p: Vec3) -> Vec3 {
        self.origin + p * self.voxel_size
    }

    /// World position of a voxel's centre.
    #[inline]
    pub fn index_to_world(&self, ijk: IVec3) -> Vec3 {
        self.index_to_world_f(ijk.as_vec3())
    }

    /// The voxel whose centre is nearest to a world point.
    #[inline]
    pub fn world_to_voxel(&self, p: Vec3) -> IVec3 {
        self.world_to_index(p).round().as_ivec3()
    }
}
