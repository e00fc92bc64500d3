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

use crate::grid::{offset_to_local, Accessor, Field, Topology};
use crate::pyro::state::centre_velocity;
use crate::pyro::voxels::par_tiles;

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
    scratch: &mut [Field<f32>; 4],
    eps: f32,
    dt: f32,
) {
    if eps == 0.0 {
        return;
    }
    let dx = topo.transform.voxel_size;
    let inv2dx = 0.5 / dx;
    let [wx, wy, wz, _] = scratch;
    for (axis, out) in [wx, wy, wz].into_iter().enumerate() {
        let v = &*vel;
        par_tiles(topo, out, |_, origin, tile| {
            let mut acc = Accessor::new(topo, v);
            for (n, o) in tile.iter_mut().enumerate() {
                let ijk = origin + offset_to_local(n);
                let mut c = |d: IVec3| centre_velocity(&mut acc, ijk + d);
                // ω = ∇ × u by central differences.
                *o = match axis {
                    0 => (c(IVec3::Y).z - c(IVec3::NEG_Y).z) - (c(IVec3::Z).y - c(IVec3::NEG_Z).y),
                    1 => (c(IVec3::Z).x - c(IVec3::NEG_Z).x) - (c(IVec3::X).z - c(IVec3::NEG_X).z),
                    _ => (c(IVec3::X).y - c(IVec3::NEG_X).y) - (c(IVec3::Y).x - c(IVec3::NEG_Y).x),
                } * inv2dx;
            }
        });
    }
    let [wx, wy, wz, _] = &*scratch;
    par_tiles(topo, vel, |_, origin, tile| {
        let (mut ax, mut ay, mut az) = (
            Accessor::new(topo, wx),
            Accessor::new(topo, wy),
            Accessor::new(topo, wz),
        );
        let mut w = |p: IVec3| Vec3::new(ax.get(p), ay.get(p), az.get(p));
        let mut force = |p: IVec3| {
            let m = |w: &mut dyn FnMut(IVec3) -> Vec3, d: IVec3| w(p + d).length();
            let g = Vec3::new(
                m(&mut w, IVec3::X) - m(&mut w, IVec3::NEG_X),
                m(&mut w, IVec3::Y) - m(&mut w, IVec3::NEG_Y),
                m(&mut w, IVec3::Z) - m(&mut w, IVec3::NEG_Z),
            );
            confinement_force(g, w(p), eps, dx)
        };
        for (n, v) in tile.iter_mut().enumerate() {
            let ijk = origin + offset_to_local(n);
            let here = force(ijk);
            for a in 0..3 {
                let before = force(ijk - IVec3::AXES[a]);
                v[a] += dt * 0.5 * (here[a] + before[a]);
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
        let mut s: [Field<f32>; 4] = std::array::from_fn(|_| Field::new(&topo, 0.0));
        confine(&topo, &mut vel, &mut s, 1.0, 0.1);
        // Interior voxel (away from the background edge) is unchanged.
        let ijk = IVec3::new(8, 8, 8);
        assert_eq!(vel.get(&topo, ijk), before.get(&topo, ijk));
    }
}
