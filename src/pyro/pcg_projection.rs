//! Pressure projection by preconditioned conjugate gradients over the sparse
//! tiles (a first step toward MGPCG, McAdams, Sifakis & Teran 2010). The
//! preconditioner is block-Jacobi over tiles with an incomplete Cholesky
//! factor of each 8³ block ([`Preconditioner::TileCholesky`], default) or
//! plain Jacobi.
//!
//! Cells: *fluid* = allocated, outside every collider, with all six
//! neighbours allocated; *solid* = centre inside a collider; the rest
//! (the outer voxel layer of the region) is *open air* with p = 0. Faces
//! touching a solid take the collider's velocity and are never corrected.
//! The solve finds p (scaled by dt/ρ) with
//! `(∇·u* − target) = ∇²p` on fluid cells, then `u = u* − ∇p`, so the new
//! divergence equals the target (gas release). Matrix: diag = number of
//! non-solid neighbours, −1 per fluid neighbour (SPD). Every dot product is
//! a per-tile f64 partial sum combined in slot order: the iterations and
//! result are bit-identical for any thread count.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::pcg_projection::{divergence, project, Cells, Preconditioner};
//! use firehair::pyro::voxels::Neighbours;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles((0..8).map(|i| IVec3::new(i & 1, (i >> 1) & 1, i >> 2)));
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.set(&topo, IVec3::new(8, 8, 8), Vec3::X); // one face pushes: divergent
//! let nb = Neighbours::new(&topo);
//! let cells = Cells::classify(&topo, &nb, &[]);
//! let mut p = Field::new(&topo, 0.0f32);
//! let target = p.clone();
//! let mut s: [Field<f32>; 4] = std::array::from_fn(|_| p.clone());
//! let r = project(&topo, &nb, &cells, &[], &mut vel, &mut p, &target, &mut s, 1e-6, 200, Preconditioner::TileCholesky);
//! assert!(r.residual <= 1e-6 && r.iterations > 0);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::{offset_to_local, Field, Mask, Topology};
pub use crate::pyro::parameters::Preconditioner;
use crate::pyro::sources::Collider;
use crate::pyro::voxels::{par_tiles, tile_sums, Neighbours};

/// Per-tile fluid and solid masks.
#[derive(Debug, Clone, Default)]
pub struct Cells {
    /// Fluid cells (unknowns of the solve).
    pub fluid: Vec<Mask>,
    /// Cells inside a collider.
    pub solid: Vec<Mask>,
}

/// Outcome of one pressure solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ProjectionReport {
    /// CG iterations taken.
    pub iterations: u32,
    /// Final relative residual ‖b − Ap‖ / ‖b‖.
    pub residual: f32,
    /// Unknowns (fluid cells).
    pub unknowns: u64,
}

/// Index of the collider nearest to (most inside at) `p`, if `p` is inside one.
fn inside(colliders: &[&dyn Collider], p: Vec3) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (i, c) in colliders.iter().enumerate() {
        let d = c.signed_distance(p);
        if d < 0.0 && best.map_or(true, |(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|b| b.0)
}

impl Cells {
    /// Classifies every allocated voxel.
    pub fn classify(topo: &Topology, nb: &Neighbours, colliders: &[&dyn Collider]) -> Cells {
        use rayon::prelude::*;
        let t = topo.transform;
        let solid: Vec<Mask> = topo
            .coords()
            .par_iter()
            .map(|&c| {
                let mut m = Mask::EMPTY;
                if !colliders.is_empty() {
                    for n in 0..512 {
                        let ijk = crate::grid::tile_origin(c) + offset_to_local(n);
                        if inside(colliders, t.index_to_world(ijk)).is_some() {
                            m.set(n, true);
                        }
                    }
                }
                m
            })
            .collect();
        let fluid = (0..topo.len())
            .into_par_iter()
            .map(|s| {
                let mut m = Mask::EMPTY;
                for n in 0..512 {
                    let l = offset_to_local(n);
                    if !solid[s].get(n) && (0..6).all(|d| nb.step(s, l, d).is_some()) {
                        m.set(n, true);
                    }
                }
                m
            })
            .collect();
        Cells { fluid, solid }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.fluid.capacity() + self.solid.capacity()) * std::mem::size_of::<Mask>()
    }

    #[inline]
    fn is_fluid(&self, at: Option<(usize, usize)>) -> bool {
        at.is_some_and(|(s, o)| self.fluid[s].get(o))
    }

    #[inline]
    fn is_solid(&self, at: Option<(usize, usize)>) -> bool {
        at.is_some_and(|(s, o)| self.solid[s].get(o))
    }
}

/// Sets every face touching a solid cell to the collider's velocity.
pub fn enforce_solid_faces(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    colliders: &[&dyn Collider],
    vel: &mut Field<Vec3>,
) {
    if colliders.is_empty() {
        return;
    }
    let t = topo.transform;
    par_tiles(topo, vel, |s, origin, tile| {
        for (n, v) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n);
            for a in 0..3 {
                let here = cells.solid[s].get(n);
                if here || cells.is_solid(nb.step(s, l, 2 * a + 1)) {
                    let face = t.index_to_world_f((origin + l).as_vec3() - Vec3::AXES[a] * 0.5);
                    let ci = inside(colliders, face)
                        .or_else(|| inside(colliders, t.index_to_world(origin + l)))
                        .or_else(|| {
                            inside(colliders, t.index_to_world(origin + l - IVec3::AXES[a]))
                        });
                    if let Some(ci) = ci {
                        v[a] = colliders[ci].velocity(face)[a];
                    }
                }
            }
        }
    });
}

/// Divergence of the MAC velocity at voxel (slot, offset), 1/s (0 where a face is missing).
#[inline]
fn div_at(vel: &Field<Vec3>, nb: &Neighbours, s: usize, n: usize, inv_dx: f32) -> f32 {
    let l = offset_to_local(n);
    let here = vel.tiles()[s][n];
    let mut d = 0.0;
    for a in 0..3 {
        if let Some((s2, o2)) = nb.step(s, l, 2 * a) {
            d += vel.tiles()[s2][o2][a] - here[a];
        }
    }
    d * inv_dx
}

/// Divergence of the MAC velocity on fluid cells (0 elsewhere), 1/s.
pub fn divergence(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    vel: &Field<Vec3>,
    out: &mut Field<f32>,
) {
    let inv_dx = 1.0 / topo.transform.voxel_size;
    par_tiles(topo, out, |s, _, tile| {
        for (n, o) in tile.iter_mut().enumerate() {
            *o = if cells.fluid[s].get(n) {
                div_at(vel, nb, s, n, inv_dx)
            } else {
                0.0
            };
        }
    });
}

/// Diagonal of the matrix at a fluid cell: its non-solid neighbours.
#[inline]
fn diag(cells: &Cells, nb: &Neighbours, s: usize, l: IVec3) -> f32 {
    (0..6)
        .filter(|&d| !cells.is_solid(nb.step(s, l, d)))
        .count() as f32
}

/// q = A x on fluid cells (0 elsewhere).
fn apply(topo: &Topology, nb: &Neighbours, cells: &Cells, x: &Field<f32>, q: &mut Field<f32>) {
    par_tiles(topo, q, |s, _, tile| {
        let fl = &cells.fluid[s];
        for (n, o) in tile.iter_mut().enumerate() {
            if !fl.get(n) {
                *o = 0.0;
                continue;
            }
            let l = offset_to_local(n);
            let mut sum = 0.0;
            let mut dg = 0.0;
            for d in 0..6 {
                let at = nb.step(s, l, d);
                if cells.is_solid(at) {
                    continue;
                }
                dg += 1.0;
                if let Some((s2, o2)) = at.filter(|&(s2, o2)| cells.fluid[s2].get(o2)) {
                    sum += x.tiles()[s2][o2];
                }
            }
            *o = dg * x.tiles()[s][n] - sum;
        }
    });
}

fn dot(topo: &Topology, a: &Field<f32>, b: &Field<f32>) -> f64 {
    tile_sums(topo, |s, _| {
        a.tiles()[s]
            .iter()
            .zip(b.tiles()[s].iter())
            .map(|(&x, &y)| x as f64 * y as f64)
            .sum()
    })
}

/// Projects `vel` so its divergence on fluid cells equals `target` (1/s).
/// `pressure` warm-starts the solve and holds the result; `scratch` is
/// (residual, direction, product, unused). Stops at relative residual `tolerance`.
#[allow(clippy::too_many_arguments)]
pub fn project(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    colliders: &[&dyn Collider],
    vel: &mut Field<Vec3>,
    pressure: &mut Field<f32>,
    target: &Field<f32>,
    scratch: &mut [Field<f32>; 4],
    tolerance: f32,
    max_iterations: u32,
    preconditioner: Preconditioner,
) -> ProjectionReport {
    let dx = topo.transform.voxel_size;
    let inv_dx = 1.0 / dx;
    enforce_solid_faces(topo, nb, cells, colliders, vel);
    let [r, d, q, _] = scratch;
    // Right-hand side b = (target − div)·dx² into r; pressure is zero off fluid cells.
    {
        let v = &*vel;
        par_tiles(topo, r, |s, _, tile| {
            for (n, o) in tile.iter_mut().enumerate() {
                *o = if cells.fluid[s].get(n) {
                    (target.tiles()[s][n] - div_at(v, nb, s, n, inv_dx)) * dx * dx
                } else {
                    0.0
                };
            }
        });
    }
    par_tiles(topo, pressure, |s, _, tile| {
        for (n, p) in tile.iter_mut().enumerate() {
            if !cells.fluid[s].get(n) || !p.is_finite() {
                *p = 0.0;
            }
        }
    });
    let unknowns: u64 = cells.fluid.iter().map(|m| m.count() as u64).sum();
    let b_norm = dot(topo, r, r).sqrt();
    let mut report = ProjectionReport {
        unknowns,
        ..Default::default()
    };
    if b_norm > 0.0 {
        apply(topo, nb, cells, pressure, q);
        sub_scaled(topo, r, q, 1.0);
        precondition(topo, nb, cells, r, d, preconditioner);
        let mut rz = dot(topo, r, d);
        let mut res = dot(topo, r, r).sqrt() / b_norm;
        while res > tolerance as f64 && report.iterations < max_iterations {
            apply(topo, nb, cells, d, q);
            let dq = dot(topo, d, q);
            if dq <= 0.0 {
                break;
            }
            let alpha = (rz / dq) as f32;
            add_scaled(topo, pressure, d, alpha);
            sub_scaled(topo, r, q, alpha);
            report.iterations += 1;
            res = dot(topo, r, r).sqrt() / b_norm;
            if res <= tolerance as f64 {
                break;
            }
            precondition(topo, nb, cells, r, q, preconditioner); // z in q
            let rz_new = dot(topo, r, q);
            let beta = (rz_new / rz) as f32;
            rz = rz_new;
            let z = &*q;
            par_tiles(topo, d, |s, _, tile| {
                for (n, v) in tile.iter_mut().enumerate() {
                    *v = z.tiles()[s][n] + beta * *v;
                }
            });
        }
        report.residual = res as f32;
    }
    subtract_gradient(topo, nb, cells, vel, pressure);
    report
}

fn add_scaled(topo: &Topology, x: &mut Field<f32>, d: &Field<f32>, a: f32) {
    par_tiles(topo, x, |s, _, tile| {
        for (v, &w) in tile.iter_mut().zip(d.tiles()[s].iter()) {
            *v += a * w;
        }
    });
}

fn sub_scaled(topo: &Topology, x: &mut Field<f32>, d: &Field<f32>, a: f32) {
    add_scaled(topo, x, d, -a);
}

/// z = M⁻¹ r.
fn precondition(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    r: &Field<f32>,
    z: &mut Field<f32>,
    kind: Preconditioner,
) {
    match kind {
        Preconditioner::Jacobi => jacobi(topo, nb, cells, r, z),
        Preconditioner::TileCholesky => tile_cholesky(topo, nb, cells, r, z),
    }
}

/// Block-Jacobi with an incomplete Cholesky factor (IC(0)) of each tile's
/// block: couplings inside a tile are kept, those across tiles dropped, so
/// every tile is solved independently (parallel, deterministic). The
/// factor is rebuilt during the forward sweep (no storage).
fn tile_cholesky(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    r: &Field<f32>,
    z: &mut Field<f32>,
) {
    const LOWER: [usize; 3] = [64, 8, 1]; // −x, −y, −z in leaf order
    par_tiles(topo, z, |s, _, tile| {
        let fl = &cells.fluid[s];
        let rs = &r.tiles()[s];
        let mut inv = [0.0f32; 512]; // 1 / L_ii
        let mut q = [0.0f32; 512];
        for n in 0..512 {
            if !fl.get(n) {
                continue;
            }
            let l = offset_to_local(n);
            let a_ii = diag(cells, nb, s, l);
            let mut e = a_ii;
            let mut acc = rs[n];
            for (axis, &step) in LOWER.iter().enumerate() {
                if l[axis] > 0 && fl.get(n - step) {
                    let pj = inv[n - step];
                    e -= pj * pj; // A_ij = −1
                    acc += pj * q[n - step];
                }
            }
            // Guard against a tiny pivot (not expected for this M-matrix; cheap).
            let e = if e < 0.25 * a_ii { a_ii } else { e };
            inv[n] = 1.0 / e.sqrt();
            q[n] = acc * inv[n];
        }
        for n in (0..512).rev() {
            if !fl.get(n) {
                tile[n] = 0.0;
                continue;
            }
            let l = offset_to_local(n);
            let mut acc = q[n];
            for (axis, &step) in LOWER.iter().enumerate() {
                if l[axis] < 7 && fl.get(n + step) {
                    acc += inv[n] * tile[n + step];
                }
            }
            tile[n] = acc * inv[n];
        }
    });
}

/// z = r / diag (Jacobi).
fn jacobi(topo: &Topology, nb: &Neighbours, cells: &Cells, r: &Field<f32>, z: &mut Field<f32>) {
    par_tiles(topo, z, |s, _, tile| {
        for (n, o) in tile.iter_mut().enumerate() {
            *o = if cells.fluid[s].get(n) {
                let dg = diag(cells, nb, s, offset_to_local(n));
                if dg > 0.0 {
                    r.tiles()[s][n] / dg
                } else {
                    0.0
                }
            } else {
                0.0
            };
        }
    });
}

/// u −= ∇p on faces next to a fluid cell and away from solids (p = 0 in air).
fn subtract_gradient(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    vel: &mut Field<Vec3>,
    p: &Field<f32>,
) {
    let inv_dx = 1.0 / topo.transform.voxel_size;
    par_tiles(topo, vel, |s, _, tile| {
        for (n, v) in tile.iter_mut().enumerate() {
            if cells.solid[s].get(n) {
                continue;
            }
            let l = offset_to_local(n);
            let here_fluid = cells.fluid[s].get(n);
            let p1 = if here_fluid { p.tiles()[s][n] } else { 0.0 };
            for a in 0..3 {
                let at = nb.step(s, l, 2 * a + 1);
                if cells.is_solid(at) {
                    continue;
                }
                let other_fluid = cells.is_fluid(at);
                if !here_fluid && !other_fluid {
                    continue;
                }
                let p0 = match at {
                    Some((s2, o2)) if other_fluid => p.tiles()[s2][o2],
                    _ => 0.0,
                };
                v[a] -= (p1 - p0) * inv_dx;
            }
        }
    });
}
