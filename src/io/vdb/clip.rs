//! What a clipped grid keeps: the voxels of a tile farther than the clip
//! level from the background ([`kept`]), and per slot the voxels where any of
//! several fields are ([`clip_masks`], e.g. to write the velocity only where
//! the smoke is). The writer and [`super::grids_hold_fire`] share them, so
//! the fire a run counts is the fire it writes.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::io::vdb::clip_masks;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut d = Field::new(&topo, 0.0f32);
//! d.set(&topo, IVec3::new(1, 2, 3), 0.5);
//! let masks = clip_masks(&topo, &[&d], 1e-6);
//! assert_eq!(masks[0].iter_on().count(), 1);
//! ```

use rayon::prelude::*;

use crate::grid::{Field, GridValue, Mask, Topology, TILE_VOXELS};

/// `mask` without the voxels of `tile` within `clip` of `background`.
pub(super) fn kept<T: GridValue>(
    tile: &[T; TILE_VOXELS],
    background: T,
    clip: f32,
    mask: &Mask,
) -> Mask {
    let mut out = *mask;
    for (w, word) in out.0.iter_mut().enumerate() {
        let values = &tile[64 * w..64 * (w + 1)];
        let keep = values.iter().enumerate().fold(0u64, |bits, (b, &v)| {
            bits | ((((v - background).magnitude() > clip) as u64) << b)
        });
        *word &= keep;
    }
    out
}

/// Per slot of `topology`, the voxels where any of `fields` is farther than
/// `clip` from its background: what a grid clipped at `clip` would write
/// of them (for [`GridToWrite::within`]).
#[track_caller]
pub fn clip_masks(topology: &Topology, fields: &[&Field<f32>], clip: f32) -> Vec<Mask> {
    for f in fields {
        f.assert_on(topology);
    }
    topology
        .masks()
        .par_iter()
        .enumerate()
        .map(|(s, m)| {
            fields.iter().fold(Mask::EMPTY, |acc, f| {
                acc.union(&kept(&f.tiles()[s], f.background, clip, m))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    #[test]
    fn clip_masks_unite_the_kept_voxels_of_every_field() {
        use crate::grid::Transform;
        use glam::IVec3;
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO, IVec3::X]);
        let (mut a, mut b) = (Field::new(&topo, 0.0f32), Field::new(&topo, 0.0f32));
        a.set(&topo, IVec3::new(1, 0, 0), 1.0);
        a.set(&topo, IVec3::new(2, 0, 0), 1e-7); // clipped
        b.set(&topo, IVec3::new(1, 0, 0), -2.0);
        b.set(&topo, IVec3::new(9, 0, 0), 3.0);
        let m = clip_masks(&topo, &[&a, &b], 1e-6);
        let on = |m: &Mask| m.iter_on().collect::<Vec<_>>();
        assert_eq!((on(&m[0]), on(&m[1])), (vec![64], vec![64]));
    }
}
