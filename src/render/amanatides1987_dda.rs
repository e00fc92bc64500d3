//! Empty-space skipping: a ray walks the 8×8×8 tile lattice with the 3D DDA
//! of J. Amanatides, A. Woo, *A Fast Voxel Traversal Algorithm for Ray
//! Tracing*, Eurographics 1987, and reports only the stretches that cross
//! occupied tiles, merged when adjacent.
//!
//! A tile is occupied when it, or a tile one step up in x, y or z, has active
//! voxels: a trilinear sample reads the voxel and its +1 neighbours, so the
//! tile just below an active one must be marched too.
//!
//! ```
//! use firehair::grid::{Topology, Transform};
//! use firehair::render::amanatides1987_dda::Occupancy;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::new(2, 0, 0)]);
//! let occ = Occupancy::new(&topo);
//! let spans = occ.spans(Vec3::new(-100.0, 4.0, 4.0), Vec3::X, f32::INFINITY);
//! assert_eq!(spans.len(), 1);
//! assert!((spans[0].0 - 108.0).abs() < 1e-4 && (spans[0].1 - 124.0).abs() < 1e-4); // tiles 1 and 2
//! ```

use glam::{IVec3, Vec3};
use hashbrown::HashSet;

use crate::grid::{Topology, TILE_DIM};

/// Which tiles a ray must march, and their bounding box (tile coordinates).
#[derive(Debug, Clone)]
pub struct Occupancy {
    tiles: HashSet<IVec3>,
    lo: IVec3,
    hi: IVec3,
}

impl Occupancy {
    /// Occupancy of the active tiles of `topo`.
    pub fn new(topo: &Topology) -> Self {
        let mut tiles = HashSet::new();
        for (c, m) in topo.coords().iter().zip(topo.masks()) {
            if m.is_empty() {
                continue;
            }
            for n in 0..8 {
                let d = IVec3::new(n >> 2 & 1, n >> 1 & 1, n & 1);
                tiles.insert(*c - d);
            }
        }
        let lo = tiles.iter().fold(IVec3::MAX, |a, &b| a.min(b));
        let hi = tiles.iter().fold(IVec3::MIN, |a, &b| a.max(b));
        Self { tiles, lo, hi }
    }

    /// Whether no tile is occupied.
    pub fn is_empty(&self) -> bool {
        self.tiles.is_empty()
    }

    /// Index-space box of the occupied tiles: sample positions `p` whose
    /// `floor(p)` lies inside.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let d = TILE_DIM as f32;
        (self.lo.as_vec3() * d, (self.hi + 1).as_vec3() * d)
    }

    /// Parameter intervals `[t0, t1)` (`t1 <= t_max`) of the ray `o + t d`
    /// (index space, `d` unit) that cross occupied tiles, in order.
    pub fn spans(&self, o: Vec3, d: Vec3, t_max: f32) -> Vec<(f32, f32)> {
        let mut out: Vec<(f32, f32)> = Vec::new();
        if self.is_empty() {
            return out;
        }
        let (lo, hi) = self.bounds();
        let inv = d.recip();
        let ta = (lo - o) * inv;
        let tb = (hi - o) * inv;
        let t_enter = ta.min(tb).max_element().max(0.0);
        let t_exit = ta.max(tb).min_element().min(t_max);
        if t_enter.partial_cmp(&t_exit) != Some(std::cmp::Ordering::Less) {
            return out;
        }
        let size = TILE_DIM as f32;
        let start = o + d * t_enter;
        let mut cell = (start / size).floor().as_ivec3().clamp(self.lo, self.hi);
        let step = IVec3::new(sign(d.x), sign(d.y), sign(d.z));
        let next_boundary = (cell + step.max(IVec3::ZERO)).as_vec3() * size;
        let mut t_next = Vec3::select(
            d.cmpeq(Vec3::ZERO),
            Vec3::INFINITY,
            (next_boundary - o) * inv,
        );
        let t_delta = (Vec3::splat(size) * inv).abs();
        let mut t = t_enter;
        while t < t_exit {
            let t_leave = t_next.min_element().min(t_exit);
            if self.tiles.contains(&cell) {
                match out.last_mut() {
                    Some(last) if (last.1 - t).abs() <= 1e-4 => last.1 = t_leave,
                    _ => out.push((t, t_leave)),
                }
            }
            let axis = if t_next.x <= t_next.y && t_next.x <= t_next.z {
                0
            } else if t_next.y <= t_next.z {
                1
            } else {
                2
            };
            cell[axis] += step[axis];
            t_next[axis] += t_delta[axis];
            t = t_leave;
            if cell[axis] < self.lo[axis] || cell[axis] > self.hi[axis] {
                break;
            }
        }
        out
    }
}

fn sign(x: f32) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn diagonal_ray_finds_only_occupied_tiles() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles([IVec3::new(0, 0, 0), IVec3::new(3, 3, 3)]);
        let occ = Occupancy::new(&topo);
        let d = Vec3::ONE.normalize();
        let spans = occ.spans(Vec3::splat(-10.0), d, f32::INFINITY);
        // Tiles -1..0 and 2..3 along the diagonal: two separate spans.
        assert_eq!(spans.len(), 2, "{spans:?}");
        let s3 = 3f32.sqrt();
        assert!((spans[0].0 - 2.0 * s3).abs() < 1e-3 && (spans[0].1 - 18.0 * s3).abs() < 1e-3);
        assert!((spans[1].0 - 26.0 * s3).abs() < 1e-3 && (spans[1].1 - 42.0 * s3).abs() < 1e-3);
        // A ray that misses.
        assert!(occ
            .spans(Vec3::new(-10.0, 100.0, 0.0), Vec3::X, f32::INFINITY)
            .is_empty());
    }
}
