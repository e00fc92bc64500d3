//! The fast advection as a whole against a plain per-voxel MacCormack.
//!
//! The fast path (`pyro::advection`) runs rows of eight voxels through
//! padded blocks, shares backtraces between fields and splits the work into
//! passes; each kernel is tested bit for bit against its own plain loop.
//! Here the whole scheme is held to the textbook one, written voxel by voxel
//! on `tools::sample::trilinear` (Selle et al. 2008): backtrace with the
//! velocity at the lattice point, semi-Lagrangian φ̂, forward trace of φ̂,
//! the correction `φ̂ + ½(φⁿ − φ̂̂)` clamped to the eight φⁿ corners of the
//! backtrace. The case is sparse (an L of tiles with a hole, so traces
//! leave the allocated tiles and read the background), moving (a swirl
//! that carries values up to about three voxels, across tile boundaries)
//! and covers the scalars and the staggered velocity. The two differ only in
//! the order of the trilinear sums: within float rounding (4e-6 of the
//! field's largest value, about 30 ulp; measured 0.6–1.3e-6).

use firehair::grid::{offset_to_local, tile_origin, Accessor, Field, Topology, Transform};
use firehair::pyro::advection::selle2008_maccormack::{
    advect_scalar, advect_scalars, advect_velocity, Scheme,
};
use firehair::pyro::scratch::PyroScratch;
use firehair::tools::sample::trilinear;
use glam::{IVec3, Vec3};

/// Tiles of an L, one missing in its corner.
fn topology() -> Topology {
    let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
    topo.insert_tiles(
        (0..36)
            .map(|i| IVec3::new(i % 4, (i / 4) % 3, i / 12))
            .filter(|t| (t.x < 2 || t.y == 0) && *t != IVec3::new(1, 1, 1)),
    );
    topo
}

/// Every voxel of every tile.
fn voxels(topo: &Topology) -> Vec<IVec3> {
    topo.coords()
        .iter()
        .flat_map(|&t| (0..512).map(move |n| tile_origin(t) + offset_to_local(n)))
        .collect()
}

/// A swirl about the L's corner with some rise, as MAC faces (voxels per
/// unit time at k = 1: up to about 3).
fn swirl(topo: &Topology) -> Field<Vec3> {
    let mut vel = Field::new(topo, Vec3::ZERO);
    let c = Vec3::new(12.0, 10.0, 9.0);
    for ijk in voxels(topo) {
        let p = ijk.as_vec3() - c;
        let v = Vec3::new(-p.y, p.x, 0.4 * p.z.sin() + 0.8) * 0.18;
        vel.set(topo, ijk, v);
    }
    vel
}

/// A smooth blob and a few sharp spikes.
fn blob(topo: &Topology) -> Field<f32> {
    let mut f = Field::new(topo, 0.0f32);
    for ijk in voxels(topo) {
        let p = ijk.as_vec3() - Vec3::new(10.0, 8.0, 10.0);
        let spike = if (ijk.x * 7 + ijk.y * 3 + ijk.z) % 29 == 0 {
            0.7
        } else {
            0.0
        };
        f.set(topo, ijk, (-p.length_squared() / 30.0).exp() + spike);
    }
    f
}

/// The velocity of lattice point `ijk`, in voxels (k = 1): the voxel centre
/// (`axis` None) or the face `ijk − ½eₐ`, read from the faces around it.
fn lattice_velocity(vel: &mut Accessor<'_, Vec3>, ijk: IVec3, axis: Option<usize>) -> Vec3 {
    let e = [IVec3::X, IVec3::Y, IVec3::Z];
    let c = vel.get(ijk);
    let mut u = Vec3::ZERO;
    for d in 0..3 {
        u[d] = match axis {
            None => 0.5 * (c[d] + vel.get(ijk + e[d])[d]),
            Some(a) if a == d => c[a],
            Some(a) => {
                let (s, b) = (e[d], e[a]);
                0.25 * (c[d] + vel.get(ijk + s)[d] + vel.get(ijk - b)[d] + vel.get(ijk - b + s)[d])
            }
        };
    }
    u
}

/// The plain per-voxel MacCormack (or semi-Lagrangian) of component `comp`
/// of `src` (a scalar as its `x`) on the lattice of `axis`, step `k`.
fn reference(
    topo: &Topology,
    vel: &Field<Vec3>,
    src: &Field<Vec3>,
    comp: usize,
    axis: Option<usize>,
    k: f32,
    scheme: Scheme,
) -> Field<f32> {
    let (mut va, mut sa) = (Accessor::new(topo, vel), Accessor::new(topo, src));
    let cells = voxels(topo);
    let trace = |va: &mut Accessor<'_, Vec3>, ijk| k * lattice_velocity(va, ijk, axis);
    let mut hat = Field::new(topo, Vec3::splat(src.background[comp]));
    for &ijk in &cells {
        let back = ijk.as_vec3() - trace(&mut va, ijk);
        hat.set(topo, ijk, Vec3::splat(trilinear(&mut sa, back)[comp]));
    }
    let mut out = Field::new(topo, src.background[comp]);
    let mut ha = Accessor::new(topo, &hat);
    for &ijk in &cells {
        let d = trace(&mut va, ijk);
        let h = ha.get(ijk).x;
        let value = if scheme == Scheme::SemiLagrangian {
            h
        } else {
            let again = trilinear(&mut ha, ijk.as_vec3() + d).x;
            let base = (ijk.as_vec3() - d).floor().as_ivec3();
            let corners = (0..8).map(|n| {
                let o = IVec3::new(n >> 2 & 1, n >> 1 & 1, n & 1);
                sa.get(base + o)[comp]
            });
            let (lo, hi) = corners.fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), c| {
                (l.min(c), h.max(c))
            });
            (h + 0.5 * (sa.get(ijk)[comp] - again)).clamp(lo, hi)
        };
        out.set(topo, ijk, value);
    }
    out
}

/// [`reference`] of a cell-centred scalar (carried as the `x` of a vector
/// field, the lattice values [`reference`] reads).
fn scalar_reference(
    topo: &Topology,
    vel: &Field<Vec3>,
    src: &Field<f32>,
    k: f32,
    scheme: Scheme,
) -> Field<f32> {
    let mut as_vec = Field::new(topo, Vec3::splat(src.background));
    for ijk in voxels(topo) {
        as_vec.set(topo, ijk, Vec3::splat(src.get(topo, ijk)));
    }
    reference(topo, vel, &as_vec, 0, None, k, scheme)
}

/// Largest difference between two fields over the voxels, and the largest
/// magnitude of `want`.
fn gap(topo: &Topology, got: &Field<f32>, want: &Field<f32>) -> (f32, f32) {
    voxels(topo).iter().fold((0.0f32, 0.0f32), |(d, m), &ijk| {
        let (g, w) = (got.get(topo, ijk), want.get(topo, ijk));
        (d.max((g - w).abs()), m.max(w.abs()))
    })
}

#[test]
fn the_fast_scalar_advection_is_the_plain_maccormack() {
    let topo = topology();
    let vel = swirl(&topo);
    let phi = blob(&topo);
    for scheme in [Scheme::MacCormack, Scheme::SemiLagrangian] {
        for k in [0.6f32, 1.0] {
            let (mut out, mut tmp) = (phi.clone(), phi.clone());
            advect_scalar(&topo, &vel, &phi, &mut out, &mut tmp, k, scheme);
            let want = scalar_reference(&topo, &vel, &phi, k, scheme);
            let (d, m) = gap(&topo, &out, &want);
            println!("scalar {scheme:?}, k = {k}: largest gap {d:.2e} of {m:.3}");
            assert!(m > 0.5, "the blob is there: {m}");
            assert!(d <= 4e-6 * m, "{scheme:?} k = {k}: off by {d} (of {m})");
        }
    }
}

/// The solver's path: five fields advected together (`advect_scalars`,
/// backtraces shared, fields swapped through the scratch), each as the
/// plain scheme would advect it alone.
#[test]
fn five_scalars_advected_together_are_each_the_plain_maccormack() {
    let topo = topology();
    let vel = swirl(&topo);
    let base = blob(&topo);
    let fields: Vec<Field<f32>> = (0..5)
        .map(|f| {
            let mut g = base.clone();
            for ijk in voxels(&topo) {
                let v = base.get(&topo, ijk + IVec3::new(f, 0, 0));
                g.set(&topo, ijk, (f as f32 + 1.0) * v);
            }
            g
        })
        .collect();
    for scheme in [Scheme::MacCormack, Scheme::SemiLagrangian] {
        let mut got = fields.clone();
        let mut scratch = PyroScratch::copies(&base);
        let mut refs: Vec<&mut Field<f32>> = got.iter_mut().collect();
        advect_scalars(&topo, &vel, &mut refs, &mut scratch, 0.8, scheme);
        for (f, (src, out)) in fields.iter().zip(&got).enumerate() {
            let want = scalar_reference(&topo, &vel, src, 0.8, scheme);
            let (d, m) = gap(&topo, out, &want);
            assert!(m > 0.5, "field {f} is there: {m}");
            assert!(d <= 4e-6 * m, "{scheme:?} field {f}: off by {d} (of {m})");
        }
    }
}

#[test]
fn the_fast_velocity_advection_is_the_plain_maccormack_per_face() {
    let topo = topology();
    let vel = swirl(&topo);
    for scheme in [Scheme::MacCormack, Scheme::SemiLagrangian] {
        let k = 1.0;
        let mut got = vel.clone();
        let mut scratch = PyroScratch::new(&topo);
        advect_velocity(&topo, &mut got, &mut scratch, k, scheme);
        for axis in 0..3 {
            let want = reference(&topo, &vel, &vel, axis, Some(axis), k, scheme);
            let mut comp = Field::new(&topo, 0.0f32);
            for ijk in voxels(&topo) {
                comp.set(&topo, ijk, got.get(&topo, ijk)[axis]);
            }
            let (d, m) = gap(&topo, &comp, &want);
            println!("velocity {scheme:?}, axis {axis}: largest gap {d:.2e} of {m:.3}");
            assert!(m > 0.1, "the swirl moves along {axis}: {m}");
            assert!(d <= 4e-6 * m, "{scheme:?} axis {axis}: off by {d} (of {m})");
        }
    }
}
