//! Advection of the pyro fields by the MAC velocity.
//!
//! The scheme is in [`selle2008_maccormack`], written to be read: the
//! backtrace, the forward correction, the limiter and the three entry
//! points. Everything below it is the vectorised machinery it calls, one
//! file each, with the bit-for-bit tests that tie every fast path to a plain
//! scalar reference:
//!
//! - `lanes`: a row of eight voxels along z as one `[f32; 8]`, and the
//!   lane-wise floor and products.
//! - `row_cells`: the trilinear cells of a row's sample points, read from a
//!   padded block, or tile by tile where a cell leaves it.
//! - `velocity_rows`: the velocity at a row's lattice points, read straight
//!   from the ring's velocity tiles.
//! - `gathers`: the lattices advected (a scalar field, or one component of
//!   the velocity) and how each fills its padded block.
//! - `simd`: the lane sums, bounds and limiter written in SSE2 on x86-64
//!   (the plain loops elsewhere), so their vectorisation does not depend on
//!   the compiler's mood.
//! - `scratch`: what one pass reads (the step and the group of
//!   lattices), the per-thread padded blocks and the tile prologue.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::advection::selle2008_maccormack::{advect_scalar, Scheme};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.fill(Vec3::new(0.0, 0.0, -1.0)); // 1 voxel per second along −z
//! let mut d = Field::new(&topo, 0.0f32);
//! d.set(&topo, IVec3::new(4, 4, 4), 1.0);
//! let (mut out, mut tmp) = (d.clone(), d.clone());
//! advect_scalar(&topo, &vel, &d, &mut out, &mut tmp, 1.0, Scheme::SemiLagrangian);
//! assert!((out.get(&topo, IVec3::new(4, 4, 3)) - 1.0).abs() < 1e-6);
//! ```

mod gathers;
mod lanes;
mod row_cells;
mod scratch;
pub mod selle2008_maccormack;
mod simd;
mod velocity_rows;

/// Shared inputs of the kernel tests.
#[cfg(test)]
mod fixtures {
    use glam::{IVec3, Vec3};

    use crate::grid::{offset_to_local, tile_origin, Field, Topology, Transform};

    /// An L of tiles, so some rings have missing neighbours.
    pub fn region() -> Topology {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles(
            (0..27)
                .map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9))
                .filter(|t| t.z < 2 || t.x == 0),
        );
        topo
    }

    /// A velocity field on [`region`] with varied values (some −0) and a
    /// background of its own, so missing tiles show.
    pub fn varied_velocity(topo: &Topology) -> Field<Vec3> {
        let mut vel = Field::new(topo, Vec3::new(0.25, -0.5, -0.0));
        for (s, c) in topo.coords().to_vec().into_iter().enumerate() {
            for n in 0..512 {
                let p = (tile_origin(c) + offset_to_local(n)).as_vec3();
                let x = p.dot(Vec3::new(1.3, 0.7, 0.11));
                vel.tiles_mut()[s][n] = Vec3::new(
                    (x * 0.31).sin(),
                    (x * 0.17).cos() * 3.0,
                    if n % 7 == 0 { -0.0 } else { (x * 0.05).sin() },
                );
            }
        }
        vel
    }
}
