//! What the pyro solver reads from earlier stages: the fuel source and the
//! control field on their own topology ([`Sources`]), each combined by a
//! [`SourceMode`], and the colliders ([`Collider`]).
//!
//! The modes are the scene's [`SourceMode`], defined (with the rule
//! [`SourceMode::apply`] follows) in [`crate::params::source_mode`].
//!
//! ```
//! use firehair::pyro::{Collider, SourceMode, SphereCollider};
//! use glam::{IVec3, Vec3};
//! assert_eq!(SourceMode::Add.apply(1.0, 2.0, 0.5), 2.0);
//! assert_eq!(SourceMode::Max.apply(1.0, 2.0, 0.5), 2.0);
//! let s = SphereCollider { centre: Vec3::ZERO, radius: 1.0, velocity: Vec3::X };
//! assert_eq!(s.signed_distance(Vec3::new(2.0, 0.0, 0.0)), 1.0);
//! ```

use glam::{IVec3, Vec3};

pub use crate::params::source_mode::SourceMode;

use crate::grid::{voxel_offset, Accessor, Field, GridValue, Topology, Transform, TILE_VOXELS};
use crate::tools::activate::segment_distance;

/// Inputs of one substep, on their own topology (any voxel size). Fields
/// are cell-centred and sampled trilinearly at the pyro voxels.
#[derive(Debug, Clone)]
pub struct Sources {
    /// Topology of every source field.
    pub topo: Topology,
    /// Fuel emitted.
    pub fuel: Option<Field<f32>>,
    /// Temperature emitted.
    pub temperature: Option<Field<f32>>,
    /// Smoke density emitted.
    pub density: Option<Field<f32>>,
    /// Source velocity (cell-centred, m/s; `add` makes it an acceleration).
    pub vel: Option<Field<Vec3>>,
    /// Control field velocity (thesis §7.2), m/s.
    pub control_vel: Option<Field<Vec3>>,
    /// Control field weight (0..1); 1 everywhere when absent.
    pub control_weight: Option<Field<f32>>,
    /// How the control velocity combines with the fire's (`add` steers by
    /// `guide_mode`; `set` blends toward it; `max` keeps the larger).
    pub control_mode: SourceMode,
    /// The strand mask (0 in the control tubes, 1 away from the strands;
    /// background 1) that strand confinement reads; no confinement when absent.
    pub strand_mask: Option<Field<f32>>,
    /// Mode of `fuel`.
    pub fuel_mode: SourceMode,
    /// Mode of `temperature`.
    pub temperature_mode: SourceMode,
    /// Mode of `density`.
    pub density_mode: SourceMode,
    /// Mode of `vel`.
    pub vel_mode: SourceMode,
}

/// Reads a source field at the voxel centres and faces of one pyro tile:
/// straight from the source tiles when the source grid is aligned with the
/// pyro grid (the pipeline builds them so: a centre is the voxel itself, a
/// face the mean of the two voxels beside it, exactly what trilinear
/// sampling gives there), by trilinear sampling otherwise.
pub enum SourceSampler<'a, T: GridValue> {
    /// Same transform: the source tile at the pyro tile and its three
    /// lower neighbours (all a face reads), borrowed in place; `None` where
    /// a tile is missing (the background is read there).
    Aligned {
        /// Centre tile, then the tiles at −x, −y, −z.
        tiles: [Option<&'a [T; TILE_VOXELS]>; 4],
        /// Value outside the source tiles.
        background: T,
    },
    /// Different transforms: trilinear sampling through an accessor.
    Resampled {
        /// Accessor into the source field.
        acc: Accessor<'a, T>,
        /// Pyro grid transform.
        pyro: Transform,
        /// Source grid transform.
        source: Transform,
        /// Index-space origin of the pyro tile.
        origin: IVec3,
    },
}

impl<'a, T: GridValue> SourceSampler<'a, T> {
    /// A sampler of `field` (on `source_topo`) for the pyro tile at tile
    /// coordinate `tile` of a grid with transform `pyro`. Panics unless
    /// `field` is laid out for `source_topo`.
    #[track_caller]
    pub fn new(
        source_topo: &'a Topology,
        field: &'a Field<T>,
        pyro: Transform,
        tile: IVec3,
    ) -> Self {
        field.assert_on(source_topo);
        if source_topo.transform == pyro {
            let at = |d: IVec3| source_topo.slot(tile + d).map(|s| &field.tiles()[s]);
            Self::Aligned {
                tiles: [
                    at(IVec3::ZERO),
                    at(IVec3::NEG_X),
                    at(IVec3::NEG_Y),
                    at(IVec3::NEG_Z),
                ],
                background: field.background,
            }
        } else {
            Self::Resampled {
                acc: Accessor::new(source_topo, field),
                pyro,
                source: source_topo.transform,
                origin: crate::grid::tile_origin(tile),
            }
        }
    }

    /// Aligned value at local voxel `l` (each axis in −1..8, at most one
    /// axis negative): the centre tile or a lower neighbour.
    #[inline(always)]
    fn aligned(tiles: &[Option<&'a [T; TILE_VOXELS]>; 4], background: T, l: IVec3) -> T {
        let t = if l.x < 0 {
            tiles[1]
        } else if l.y < 0 {
            tiles[2]
        } else if l.z < 0 {
            tiles[3]
        } else {
            tiles[0]
        };
        t.map_or(background, |t| t[voxel_offset(l)])
    }

    /// Value at the centre of local voxel `l`.
    #[inline]
    pub fn centre(&mut self, l: IVec3) -> T {
        match self {
            Self::Aligned { tiles, background } => Self::aligned(tiles, *background, l),
            Self::Resampled {
                acc,
                pyro,
                source,
                origin,
            } => crate::tools::sample::trilinear(
                acc,
                source.world_to_index(pyro.index_to_world(*origin + l)),
            ),
        }
    }

    /// Value at the face `l − ½eₐ` of local voxel `l` (the MAC face of axis `a`).
    #[inline]
    pub fn face(&mut self, l: IVec3, a: usize) -> T {
        match self {
            Self::Aligned { tiles, background } => {
                // The same sum as a padded block's face: (here + below) / 2.
                let here = Self::aligned(tiles, *background, l);
                let below = Self::aligned(tiles, *background, l - IVec3::AXES[a]);
                (here + below) * 0.5
            }
            Self::Resampled {
                acc,
                pyro,
                source,
                origin,
            } => {
                let f = (*origin + l).as_vec3() - Vec3::AXES[a] * 0.5;
                crate::tools::sample::trilinear(
                    acc,
                    source.world_to_index(pyro.index_to_world_f(f)),
                )
            }
        }
    }
}

impl SourceSampler<'_, Vec3> {
    /// Component `a` of [`face`](Self::face)`(l, a)`, the same bits, without
    /// averaging the other two components of the aligned case.
    #[inline]
    pub fn face_component(&mut self, l: IVec3, a: usize) -> f32 {
        match self {
            Self::Aligned { tiles, background } => {
                let here = Self::aligned(tiles, *background, l)[a];
                let below = Self::aligned(tiles, *background, l - IVec3::AXES[a])[a];
                (here + below) * 0.5
            }
            Self::Resampled { .. } => self.face(l, a)[a],
        }
    }
}

impl Sources {
    /// No sources on an empty topology with the given transform.
    pub fn empty(transform: crate::grid::Transform) -> Self {
        Self {
            topo: Topology::new(transform),
            fuel: None,
            temperature: None,
            density: None,
            vel: None,
            control_vel: None,
            control_weight: None,
            control_mode: SourceMode::Add,
            strand_mask: None,
            fuel_mode: SourceMode::Add,
            temperature_mode: SourceMode::Max,
            density_mode: SourceMode::Add,
            vel_mode: SourceMode::Add,
        }
    }
}

/// A solid the fire flows around: a signed distance (negative inside) and
/// the solid's velocity, in world space.
pub trait Collider: Sync {
    /// Signed distance to the surface (m), negative inside. It must not
    /// change faster than the point moves (|d(p) − d(q)| ≤ |p − q|, true of
    /// exact distances and of conservative bounds): the solver skips whole
    /// tiles far from every collider on that promise.
    fn signed_distance(&self, p: Vec3) -> f32;
    /// Velocity of the solid at `p` (m/s).
    fn velocity(&self, p: Vec3) -> Vec3;
    /// Both at once: a collider whose two answers come from one search (a
    /// mesh's closest point) answers in one.
    fn distance_velocity(&self, p: Vec3) -> (f32, Vec3) {
        (self.signed_distance(p), self.velocity(p))
    }
}

/// A moving sphere.
#[derive(Debug, Clone, Copy)]
pub struct SphereCollider {
    /// Centre (m).
    pub centre: Vec3,
    /// Radius (m).
    pub radius: f32,
    /// Velocity (m/s).
    pub velocity: Vec3,
}

impl Collider for SphereCollider {
    fn signed_distance(&self, p: Vec3) -> f32 {
        (p - self.centre).length() - self.radius
    }
    fn velocity(&self, _: Vec3) -> Vec3 {
        self.velocity
    }
}

/// A moving capsule (segment a–b with a radius).
#[derive(Debug, Clone, Copy)]
pub struct CapsuleCollider {
    /// First end (m).
    pub a: Vec3,
    /// Second end (m).
    pub b: Vec3,
    /// Radius (m).
    pub radius: f32,
    /// Velocity (m/s).
    pub velocity: Vec3,
}

impl Collider for CapsuleCollider {
    fn signed_distance(&self, p: Vec3) -> f32 {
        segment_distance(p, self.a, self.b) - self.radius
    }
    fn velocity(&self, _: Vec3) -> Vec3 {
        self.velocity
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::offset_to_local;
    use crate::tools::noise::random01;

    #[test]
    fn face_component_is_the_face_component_bit_for_bit() {
        let pyro = Transform::new(0.1, Vec3::ZERO);
        for source in [pyro, Transform::new(0.07, Vec3::splat(0.013))] {
            let mut topo = Topology::new(source);
            topo.insert_tiles([IVec3::ZERO, IVec3::NEG_X, IVec3::NEG_Z]);
            let mut f = Field::new(&topo, Vec3::ZERO);
            for (s, t) in f.tiles_mut().iter_mut().enumerate() {
                for (n, v) in t.iter_mut().enumerate() {
                    let k = (s * 512 + n) as u64 * 3;
                    *v = Vec3::new(random01(1, k), random01(1, k + 1), random01(1, k + 2)) - 0.5;
                }
            }
            let mut at = SourceSampler::new(&topo, &f, pyro, IVec3::ZERO);
            let mut again = SourceSampler::new(&topo, &f, pyro, IVec3::ZERO);
            for n in 0..TILE_VOXELS {
                for a in 0..3 {
                    let l = offset_to_local(n);
                    let want = at.face(l, a)[a];
                    assert_eq!(again.face_component(l, a).to_bits(), want.to_bits());
                }
            }
        }
    }
}
