//! Vorticity confinement of Fedkiw, Stam & Jensen (2001), "Visual Simulation
//! of Smoke": the curl ω of the velocity is measured at voxel centres, and a
//! force `ε·dx·(N × ω)` with `N = ∇|ω| / |∇|ω||` puts back the small swirls
//! numerical dissipation removes. Forces are averaged onto the MAC faces.
//!
//! ```
//! use firehair::pyro::fedkiw2001_vorticity::confinement_force;
//! use glam::Vec3;
//! // |ω| grows along +x, ω along +z: the force is N × ω = x × z = −y.
//! let f = confinement_force(Vec3::X, Vec3::Z, 1.0, 1.0);
//! assert_eq!(f, -Vec3::Y);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::block::{block_index, Block, TileRing, BLOCK_LEN, STRIDE};
use crate::grid::par::{par_tiles_init, par_tiles_many_init};
use crate::grid::{offset_to_local, Field, Topology};
use crate::pyro::scratch::PyroScratch;
use crate::pyro::state::block_centre_velocity;

/// Force from the gradient of |ω| and ω itself, with strength ε and voxel size dx.
#[inline]
pub fn confinement_force(grad_mag: Vec3, omega: Vec3, eps: f32, dx: f32) -> Vec3 {
    let len = grad_mag.length();
    if len < 1e-12 {
        return Vec3::ZERO;
    }
    eps * dx * (grad_mag / len).cross(omega)
}

/// Adds `dt·ε·dx·(N × ω)` to the MAC velocity; `scratch` holds ω.
pub fn confine(
    topo: &Topology,
    vel: &mut Field<Vec3>,
    scratch: &mut PyroScratch,
    eps: f32,
    dt: f32,
) {
    if eps == 0.0 {
        return;
    }
    let dx = topo.transform.voxel_size;
    let inv2dx = 0.5 / dx;
    let [wx, wy, wz] = scratch.components_mut();
    // ω = ∇ × u by central differences of the cell-centred velocity.
    par_tiles_many_init(
        topo,
        &mut [wx, wy, wz],
        || Block::filled(Vec3::ZERO),
        |vb, slot, _, out| {
            vb.refill(&TileRing::new(topo, topo.coords()[slot]), vel);
            let c = |i: usize| block_centre_velocity(vb, i);
            let [sx, sy, sz] = STRIDE;
            #[allow(clippy::needless_range_loop)] // n indexes three outputs and the inputs
            for n in 0..512 {
                let i = block_index(offset_to_local(n));
                out[0][n] = ((c(i + sy).z - c(i - sy).z) - (c(i + sz).y - c(i - sz).y)) * inv2dx;
                out[1][n] = ((c(i + sz).x - c(i - sz).x) - (c(i + sx).z - c(i - sx).z)) * inv2dx;
                out[2][n] = ((c(i + sx).y - c(i - sx).y) - (c(i + sy).x - c(i - sy).x)) * inv2dx;
            }
        },
    );
    let [wx, wy, wz] = scratch.components();
    // The centre force on the 9³ voxels from local −1 to 7: each face
    // averages the two centres beside it.
    const E: usize = 9;
    const FS: [usize; 3] = [E * E, E, 1];
    let init = || {
        let wb: [Block<f32>; 3] = std::array::from_fn(|_| Block::filled(0.0));
        (wb, vec![0.0f32; BLOCK_LEN], vec![Vec3::ZERO; E * E * E])
    };
    par_tiles_init(topo, vel, init, |(wb, mag, force), slot, _, tile| {
        let ring = TileRing::new(topo, topo.coords()[slot]);
        for (b, f) in wb.iter_mut().zip([wx, wy, wz]) {
            b.refill(&ring, f);
        }
        let w = |i: usize| Vec3::new(wb[0].at(i), wb[1].at(i), wb[2].at(i));
        // |ω| once per block entry, not once per stencil that reads it.
        for (i, m) in mag.iter_mut().enumerate() {
            *m = w(i).length();
        }
        for x in 0..E {
            for y in 0..E {
                for z in 0..E {
                    let l = IVec3::new(x as i32, y as i32, z as i32) - IVec3::ONE;
                    let i = block_index(l);
                    let g = Vec3::new(
                        mag[i + STRIDE[0]] - mag[i - STRIDE[0]],
                        mag[i + STRIDE[1]] - mag[i - STRIDE[1]],
                        mag[i + STRIDE[2]] - mag[i - STRIDE[2]],
                    );
                    force[(x * E + y) * E + z] = confinement_force(g, w(i), eps, dx);
                }
            }
        }
        for (n, v) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n) + IVec3::ONE;
            let j = (l.x as usize * E + l.y as usize) * E + l.z as usize;
            for a in 0..3 {
                v[a] += dt * 0.5 * (force[j][a] + force[j - FS[a]][a]);
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn zero_and_uniform_flows_feel_no_force() {
        let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
        topo.insert_tiles((0..8).map(|i| IVec3::new(i & 1, (i >> 1) & 1, i >> 2)));
        let mut vel = Field::new(&topo, Vec3::ZERO);
        vel.fill(Vec3::new(1.0, 2.0, 3.0));
        let before = vel.clone();
        let mut s = PyroScratch::new(&topo);
        confine(&topo, &mut vel, &mut s, 1.0, 0.1);
        // Interior voxel (away from the background edge) is unchanged.
        let ijk = IVec3::new(8, 8, 8);
        assert_eq!(vel.get(&topo, ijk), before.get(&topo, ijk));
    }
}
