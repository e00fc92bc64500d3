//! Retire tiles whose fields are all below a threshold, the way the pyro
//! container shrinks as the fire dies out.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::tools::prune::tiles_above;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO, IVec3::X]);
//! let mut d = Field::new(&topo, 0.0f32);
//! d.set(&topo, IVec3::new(9, 0, 0), 1.0);
//! let keep = tiles_above(&[&d], 0.5);
//! let remap = topo.retain(|slot, _| keep[slot]);
//! d.remap(&remap);
//! assert_eq!((topo.len(), d.get(&topo, IVec3::new(9, 0, 0))), (1, 1.0));
//! ```

use crate::grid::{Field, GridValue};

/// Per tile: whether any of the fields exceeds `threshold` in magnitude there.
pub fn tiles_above<T: GridValue>(fields: &[&Field<T>], threshold: f32) -> Vec<bool> {
    let n = fields.first().map_or(0, |f| f.len());
    let mut keep = vec![false; n];
    for f in fields {
        for (k, m) in keep.iter_mut().zip(f.tile_magnitudes()) {
            *k |= m > threshold;
        }
    }
    keep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Topology, Transform};
    use glam::{IVec3, Vec3};

    #[test]
    fn any_field_above_threshold_keeps_the_tile() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles([IVec3::ZERO, IVec3::X, IVec3::Y]);
        let mut a = Field::new(&topo, 0.0f32);
        let mut b = Field::new(&topo, 0.0f32);
        a.set(&topo, IVec3::new(0, 0, 0), -2.0);
        b.set(&topo, IVec3::new(0, 8, 0), 0.2);
        // Slots are sorted: (0,0,0), (0,1,0), (1,0,0).
        assert_eq!(tiles_above(&[&a, &b], 0.1), vec![true, true, false]);
        assert_eq!(tiles_above(&[&a, &b], 0.5), vec![true, false, false]);
    }
}
