//! Advection by the MacCormack scheme of Selle, Fedkiw, Kim, Liu & Rossignac
//! (2008), "An Unconditionally Stable MacCormack Method", J. Sci. Comput.
//!
//! A semi-Lagrangian step backward (trilinear sampling at `x − dt·u(x)`,
//! u read exactly at the lattice point x) gives
//! φ̂; a step forward from φ̂ gives φ̂̂; the corrected value φ̂ + ½(φ − φ̂̂)
//! cancels the leading error. Where the correction leaves the range of the
//! eight values the backtrace sampled it is limited, so the scheme stays
//! unconditionally stable: [`Scheme::MacCormack`] clamps it to that range
//! (keeps peaks best), [`Scheme::MacCormackRevert`] rejects it and keeps the
//! semi-Lagrangian φ̂ there (Selle's revert; conserves mass a little better,
//! erodes peaks more). `tests/pyro_advection.rs` prints both.
//!
//! Velocity is staggered: component `a` of voxel `ijk` lives at the face
//! `ijk − ½eₐ`, so each component is advected on its own shifted lattice.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::selle2008_maccormack::{advect_scalar, Scheme};
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
//! topo.insert_tiles([IVec3::ZERO]);
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.fill(Vec3::X); // 1 voxel per second along +x
//! let mut d = Field::new(&topo, 0.0f32);
//! d.set(&topo, IVec3::new(3, 4, 4), 1.0);
//! let (mut out, mut tmp) = (d.clone(), d.clone());
//! advect_scalar(&topo, &vel, &d, &mut out, &mut tmp, 1.0, Scheme::MacCormack);
//! assert!((out.get(&topo, IVec3::new(4, 4, 4)) - 1.0).abs() < 1e-6);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::{offset_to_local, Field, Topology};
use crate::pyro::voxels::{par_tiles, Ring};

pub use crate::pyro::parameters::Scheme;

/// Reads a scalar lattice: a scalar field or one component of a vector
/// field, through the ring of tiles around the tile being written.
struct Reader<'a> {
    src: Src<'a>,
    ring: Ring<'a>,
}

impl Reader<'_> {
    #[inline]
    fn get(&mut self, ijk: IVec3) -> f32 {
        match self.src {
            Src::Scalar(f) => self.ring.get(f, ijk),
            Src::Component(f, c) => self.ring.get(f, ijk)[c],
        }
    }

    /// The eight values of the cell with lower corner `b`, in
    /// (x, y, z) bit order; one slot lookup when the cell lies in one tile.
    #[inline]
    fn corners(&mut self, b: IVec3) -> [f32; 8] {
        const STEP: [usize; 8] = [0, 1, 8, 9, 64, 65, 72, 73];
        let mut c = [0.0f32; 8];
        if (b & IVec3::splat(7)).cmplt(IVec3::splat(7)).all() {
            let base = crate::grid::voxel_offset(b);
            match (self.ring.slot(b), self.src) {
                (Some(s), Src::Scalar(f)) => {
                    let t = &f.tiles()[s];
                    for (v, d) in c.iter_mut().zip(STEP) {
                        *v = t[base + d];
                    }
                }
                (Some(s), Src::Component(f, a)) => {
                    let t = &f.tiles()[s];
                    for (v, d) in c.iter_mut().zip(STEP) {
                        *v = t[base + d][a];
                    }
                }
                (None, Src::Scalar(f)) => c = [f.background; 8],
                (None, Src::Component(f, a)) => c = [f.background[a]; 8],
            }
            return c;
        }
        for (n, v) in c.iter_mut().enumerate() {
            *v = self.get(b + IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1));
        }
        c
    }
}

/// Trilinear value at lattice position `q`, with the min and max of the eight corners.
#[inline]
fn sample(r: &mut Reader<'_>, q: Vec3) -> (f32, f32, f32) {
    let b = q.floor();
    let f = q - b;
    let c = r.corners(b.as_ivec3());
    let lo = c.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = c.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let l = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x0 = l(l(c[0], c[1], f.z), l(c[2], c[3], f.z), f.y);
    let x1 = l(l(c[4], c[5], f.z), l(c[6], c[7], f.z), f.y);
    (l(x0, x1, f.x), lo, hi)
}

/// Velocity at a lattice point: the voxel centre (`axis` None) or the face
/// `ijk − ½eₐ`, read directly from the faces around it (no interpolation
/// search): the own component is the face itself, the others the mean of
/// the four faces around it.
#[inline]
pub fn lattice_velocity(
    ring: &Ring<'_>,
    vel: &Field<Vec3>,
    ijk: IVec3,
    axis: Option<usize>,
) -> Vec3 {
    let c = ring.get(vel, ijk);
    match axis {
        None => Vec3::new(
            0.5 * (c.x + ring.get(vel, ijk + IVec3::X).x),
            0.5 * (c.y + ring.get(vel, ijk + IVec3::Y).y),
            0.5 * (c.z + ring.get(vel, ijk + IVec3::Z).z),
        ),
        Some(a) => {
            let back = ijk - IVec3::AXES[a];
            let mut out = Vec3::ZERO;
            for b in 0..3 {
                out[b] = if b == a {
                    c[a]
                } else {
                    let e = IVec3::AXES[b];
                    0.25 * (c[b]
                        + ring.get(vel, ijk + e)[b]
                        + ring.get(vel, back)[b]
                        + ring.get(vel, back + e)[b])
                };
            }
            out
        }
    }
}

#[derive(Clone, Copy)]
enum Src<'a> {
    Scalar(&'a Field<f32>),
    Component(&'a Field<Vec3>, usize),
}

/// One lattice: forward pass into `fwd`, then (MacCormack) the corrected
/// value into `out`; semi-Lagrangian writes `out` directly.
#[allow(clippy::too_many_arguments)]
fn advect_lattice(
    topo: &Topology,
    vel: &Field<Vec3>,
    src: Src<'_>,
    axis: Option<usize>,
    out: &mut Field<f32>,
    fwd: &mut Field<f32>,
    k: f32,
    scheme: Scheme,
) {
    let first = if scheme == Scheme::SemiLagrangian {
        &mut *out
    } else {
        &mut *fwd
    };
    par_tiles(topo, first, |slot, origin, tile| {
        let ring = Ring::new(topo, topo.coords()[slot]);
        let mut r = Reader { src, ring };
        for (n, o) in tile.iter_mut().enumerate() {
            let ijk = origin + offset_to_local(n);
            let v = lattice_velocity(&ring, vel, ijk, axis);
            // Lattice coordinates: the sample point minus k·v.
            *o = sample(&mut r, ijk.as_vec3() - k * v).0;
        }
    });
    if scheme == Scheme::SemiLagrangian {
        return;
    }
    let fwd = &*fwd;
    par_tiles(topo, out, |slot, origin, tile| {
        let ring = Ring::new(topo, topo.coords()[slot]);
        let mut r = Reader { src, ring };
        let mut rf = Reader {
            src: Src::Scalar(fwd),
            ring,
        };
        for (n, o) in tile.iter_mut().enumerate() {
            let ijk = origin + offset_to_local(n);
            let v = k * lattice_velocity(&ring, vel, ijk, axis);
            let hat = fwd.tiles()[slot][n];
            let (_, lo, hi) = sample(&mut r, ijk.as_vec3() - v);
            let back = sample(&mut rf, ijk.as_vec3() + v).0;
            let corrected = hat + 0.5 * (r.get(ijk) - back);
            *o = if scheme == Scheme::MacCormackRevert {
                if corrected < lo || corrected > hi {
                    hat
                } else {
                    corrected
                }
            } else {
                corrected.clamp(lo, hi)
            };
        }
    });
}

/// Advects a cell-centred scalar `src` by the MAC velocity over `k = dt/dx`
/// (s/m·m/s → voxels per unit velocity) into `out`; `tmp` is scratch.
pub fn advect_scalar(
    topo: &Topology,
    vel: &Field<Vec3>,
    src: &Field<f32>,
    out: &mut Field<f32>,
    tmp: &mut Field<f32>,
    k: f32,
    scheme: Scheme,
) {
    advect_lattice(topo, vel, Src::Scalar(src), None, out, tmp, k, scheme);
}

/// Advects the MAC velocity by itself; needs four scratch fields.
pub fn advect_velocity(
    topo: &Topology,
    vel: &mut Field<Vec3>,
    scratch: &mut [Field<f32>; 4],
    k: f32,
    scheme: Scheme,
) {
    let [fwd, ox, oy, oz] = scratch;
    for (a, out) in [ox, oy, oz].into_iter().enumerate() {
        advect_lattice(
            topo,
            vel,
            Src::Component(vel, a),
            Some(a),
            out,
            fwd,
            k,
            scheme,
        );
    }
    let [_, ox, oy, oz] = &*scratch;
    par_tiles(topo, vel, |slot, _, tile| {
        for (n, v) in tile.iter_mut().enumerate() {
            *v = Vec3::new(
                ox.tiles()[slot][n],
                oy.tiles()[slot][n],
                oz.tiles()[slot][n],
            );
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn uniform_velocity_advects_itself_unchanged() {
        let mut topo = Topology::new(Transform::new(1.0, Vec3::ZERO));
        topo.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9)));
        let mut vel = Field::new(&topo, Vec3::ZERO);
        vel.fill(Vec3::new(0.3, -0.2, 0.1));
        let mut s: [Field<f32>; 4] = std::array::from_fn(|_| Field::new(&topo, 0.0));
        advect_velocity(&topo, &mut vel, &mut s, 1.0, Scheme::MacCormack);
        // Centre tile is far from the edge (background 0) for one step.
        let v = vel.get(&topo, IVec3::new(12, 12, 12));
        assert!(
            (v - Vec3::new(0.3, -0.2, 0.1)).abs().max_element() < 1e-6,
            "{v}"
        );
    }
}
