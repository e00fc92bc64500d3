//! Pressure projection by preconditioned conjugate gradients over the sparse
//! tiles, on the Poisson problem of [`crate::pyro::poisson`]. The
//! preconditioner is a multigrid V-cycle ([`Preconditioner::Multigrid`],
//! default: MGPCG, McAdams, Sifakis & Teran 2010, see
//! [`crate::pyro::mcadams2010_multigrid`]), block-Jacobi over tiles with an
//! incomplete Cholesky factor of each 8³ block
//! ([`Preconditioner::TileCholesky`]) or plain Jacobi.
//!
//! Faces touching a solid take the collider's velocity and are never
//! corrected. The solve finds p (scaled by dt/ρ) with
//! `(∇·u* − target) = ∇²p` on fluid cells, then `u = u* − ∇p` (in
//! `pressure_gradient.rs`), so the new divergence equals the target (gas
//! release). Every dot product is a per-tile f64 partial sum combined in
//! slot order: the iterations and result are bit-identical for any thread
//! count. Per iteration the
//! direction update d = z + βd is folded into the operator's padded gather
//! and into the solution update (no pass of its own).
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::pcg_projection::{project, Preconditioner, Projection, ProjectionScratch};
//! use firehair::pyro::poisson::Cells;
//! use firehair::grid::neighbours::Neighbours;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles((0..8).map(|i| IVec3::new(i & 1, (i >> 1) & 1, i >> 2)));
//! let mut vel = Field::new(&topo, Vec3::ZERO);
//! vel.set(&topo, IVec3::new(8, 8, 8), Vec3::X); // one face pushes: divergent
//! let nb = Neighbours::new(&topo);
//! let cells = Cells::classify(&topo, &nb, &[]);
//! let mut p = Field::new(&topo, 0.0f32);
//! let target = p.clone();
//! let solve = Projection {
//!     topo: &topo,
//!     neighbours: &nb,
//!     cells: &cells,
//!     colliders: &[],
//!     target: &target,
//!     tolerance: 1e-6,
//!     max_iterations: 200,
//!     preconditioner: Preconditioner::Multigrid,
//! };
//! let mut s = firehair::pyro::scratch::PyroScratch::new(&topo);
//! let mut work = ProjectionScratch::default();
//! let r = project(&solve, &mut vel, &mut p, &mut s, &mut work);
//! assert!(r.residual <= 1e-6 && r.iterations > 0);
//! ```

use glam::{IVec3, Vec3};

use crate::grid::block::RowSource;
use crate::grid::neighbours::Neighbours;
use crate::grid::par::{par_tiles, par_tiles_sum};
use crate::grid::{offset_to_local, Field, Topology};
use crate::pyro::mcadams2010_multigrid::Multigrid;
pub use crate::pyro::parameters::Preconditioner;
use crate::pyro::poisson::{self, div_tile, inside, Cells, Diagonal};
use crate::pyro::pressure_gradient::subtract_gradient;
use crate::pyro::scratch::{CgFields, PyroScratch};
use crate::pyro::sources::Collider;

/// What one pressure solve reads: the region, its cells and colliders,
/// the divergence target and the solver settings.
#[derive(Clone, Copy)]
pub struct Projection<'a> {
    /// The tiles.
    pub topo: &'a Topology,
    /// Their face neighbours.
    pub neighbours: &'a Neighbours,
    /// Fluid and solid cells ([`Cells::classify`] of `colliders`).
    pub cells: &'a Cells,
    /// The colliders: faces touching their solid cells take their velocity.
    pub colliders: &'a [&'a dyn Collider],
    /// Divergence the projected velocity should have on fluid cells, 1/s.
    pub target: &'a Field<f32>,
    /// Relative residual ‖b − Ap‖ / ‖b‖ to stop at.
    pub tolerance: f32,
    /// Iteration cap.
    pub max_iterations: u32,
    /// The preconditioner.
    pub preconditioner: Preconditioner,
}

/// Memory a pressure solve keeps between calls: the matrix diagonal and
/// the multigrid levels (rebuilt by every [`project`]).
#[derive(Debug, Clone, Default)]
pub struct ProjectionScratch {
    /// The level-0 diagonal.
    pub diagonal: Diagonal,
    /// The multigrid preconditioner's coarse levels.
    pub multigrid: Multigrid,
}

impl ProjectionScratch {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.diagonal.bytes() + self.multigrid.bytes()
    }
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

/// Colliders whose distance and velocity at a face are kept on the stack.
const MAX_FACE_COLLIDERS: usize = 4;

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
        // Only faces of solid cells and of the cells after them along
        // −x, −y, −z change: a tile without solids beside none skips.
        let solid_behind = nb.of(s)[1..]
            .iter()
            .step_by(2)
            .any(|&t| t != u32::MAX && !cells.solid[t as usize].is_empty());
        if cells.solid[s].is_empty() && !solid_behind {
            return;
        }
        for (n, v) in tile.iter_mut().enumerate() {
            let l = offset_to_local(n);
            for a in 0..3 {
                let here = cells.solid[s].get(n);
                if here || cells.is_solid(nb.step(s, l, 2 * a + 1)) {
                    let face = t.index_to_world_f((origin + l).as_vec3() - Vec3::AXES[a] * 0.5);
                    // Each collider's distance and velocity at the face, found
                    // once; the face takes the velocity of the collider it is
                    // most inside, else of the one holding either cell.
                    let mut at_face = [(0.0f32, Vec3::ZERO); MAX_FACE_COLLIDERS];
                    let many = colliders.len() > MAX_FACE_COLLIDERS;
                    if !many {
                        for (q, c) in at_face.iter_mut().zip(colliders) {
                            *q = c.distance_velocity(face);
                        }
                    }
                    let ci = if many {
                        inside(colliders, face)
                    } else {
                        at_face[..colliders.len()]
                            .iter()
                            .enumerate()
                            .filter(|(_, q)| q.0 < 0.0)
                            .fold(None, |b: Option<(usize, f32)>, (i, q)| match b {
                                Some((_, d)) if d <= q.0 => b,
                                _ => Some((i, q.0)),
                            })
                            .map(|b| b.0)
                    }
                    .or_else(|| inside(colliders, t.index_to_world(origin + l)))
                    .or_else(|| inside(colliders, t.index_to_world(origin + l - IVec3::AXES[a])));
                    if let Some(ci) = ci {
                        v[a] = if many {
                            colliders[ci].velocity(face)[a]
                        } else {
                            at_face[ci].1[a]
                        };
                    }
                }
            }
        }
    });
}

/// z + β·d (z alone without d), formed while [`poisson::apply`] gathers
/// it: the CG direction update fused into the product (`d` keeps the old
/// direction, [`update_solution`] stores the new one).
struct Combined<'a> {
    z: &'a [[f32; 512]],
    d: Option<(&'a [[f32; 512]], f32)>,
}
impl RowSource<8> for Combined<'_> {
    #[inline(always)]
    fn row(&self, t: usize, n: usize) -> [f32; 8] {
        let z: &[f32; 8] = self.z[t][n..n + 8].try_into().expect("row");
        match self.d {
            Some((dt, beta)) => {
                let d: &[f32; 8] = dt[t][n..n + 8].try_into().expect("row");
                std::array::from_fn(|k| z[k] + beta * d[k])
            }
            None => *z,
        }
    }
    #[inline(always)]
    fn cell(&self, t: usize, n: usize) -> f32 {
        match self.d {
            Some((dt, beta)) => self.z[t][n] + beta * dt[t][n],
            None => self.z[t][n],
        }
    }
}

/// z = M⁻¹ r, returning r·z.
fn precondition(
    nb: &Neighbours,
    dg: &Diagonal,
    r: &Field<f32>,
    z: &mut Field<f32>,
    kind: Preconditioner,
    mg: &mut Multigrid,
) -> f64 {
    if kind == Preconditioner::Multigrid {
        return mg.apply(nb, dg, r, z);
    }
    let dg = dg.tiles();
    par_tiles_sum(z, |s, tile| {
        let rs = &r.tiles()[s];
        let d: [f32; 512] = dg[s].map(f32::from);
        match kind {
            Preconditioner::Jacobi => {
                for n in 0..512 {
                    tile[n] = if d[n] > 0.0 { rs[n] / d[n] } else { 0.0 };
                }
            }
            Preconditioner::TileCholesky => tile_cholesky(&d, rs, tile),
            Preconditioner::Multigrid => unreachable!("handled above"),
        }
        let mut part = 0.0f64;
        for j in 0..64 {
            let mut row = 0.0f32;
            for k in 0..8 {
                row += tile[j * 8 + k] * rs[j * 8 + k];
            }
            part += row as f64;
        }
        part
    })
}

/// Block-Jacobi with an incomplete Cholesky factor (IC(0)) of each tile's
/// block: couplings inside a tile are kept, those across tiles dropped, so
/// every tile is solved independently (parallel, deterministic). The
/// factor is rebuilt during the forward sweep (no storage); off cells have
/// a zero pivot inverse, so they drop out of the sums without tests.
fn tile_cholesky(dg: &[f32; 512], r: &[f32; 512], z: &mut [f32; 512]) {
    let mut inv = [0.0f32; 512]; // 1 / L_ii
    let mut y = [0.0f32; 512];
    for i in 0..8 {
        for j in 0..8 {
            for k in 0..8 {
                let n = i * 64 + j * 8 + k;
                let a = dg[n];
                if a == 0.0 {
                    continue;
                }
                let (mut e, mut acc) = (a, r[n]);
                // A_ij = −1 to each lower neighbour inside the tile.
                if i > 0 {
                    let p = inv[n - 64];
                    e -= p * p;
                    acc += p * y[n - 64];
                }
                if j > 0 {
                    let p = inv[n - 8];
                    e -= p * p;
                    acc += p * y[n - 8];
                }
                if k > 0 {
                    let p = inv[n - 1];
                    e -= p * p;
                    acc += p * y[n - 1];
                }
                // Guard against a tiny pivot (not expected for this M-matrix; cheap).
                let e = if e < 0.25 * a { a } else { e };
                inv[n] = 1.0 / e.sqrt();
                y[n] = acc * inv[n];
            }
        }
    }
    for i in (0..8).rev() {
        for j in (0..8).rev() {
            for k in (0..8).rev() {
                let n = i * 64 + j * 8 + k;
                let mut acc = 0.0;
                if i < 7 {
                    acc += z[n + 64];
                }
                if j < 7 {
                    acc += z[n + 8];
                }
                if k < 7 {
                    acc += z[n + 1];
                }
                z[n] = (y[n] + inv[n] * acc) * inv[n];
            }
        }
    }
}

/// Projects `vel` so its divergence on the fluid cells of `solve` equals
/// its target. `pressure` warm-starts the solve and holds the result;
/// `scratch` holds the CG vectors ([`CgFields`]);
/// `work` keeps the diagonal and the multigrid levels (rebuilt
/// here). Stops at relative residual `solve.tolerance`.
pub fn project(
    solve: &Projection<'_>,
    vel: &mut Field<Vec3>,
    pressure: &mut Field<f32>,
    scratch: &mut PyroScratch,
    work: &mut ProjectionScratch,
) -> ProjectionReport {
    let Projection {
        topo,
        neighbours: nb,
        cells,
        colliders,
        target,
        tolerance,
        max_iterations,
        preconditioner,
    } = *solve;
    for f in [&*pressure, target] {
        f.assert_on(topo);
    }
    vel.assert_on(topo);
    let dx = topo.transform.voxel_size;
    let inv_dx = 1.0 / dx;
    enforce_solid_faces(topo, nb, cells, colliders, vel);
    let CgFields {
        residual: r,
        direction: d,
        preconditioned: q,
        product: w,
    } = scratch.cg();
    let ProjectionScratch {
        diagonal: dg,
        multigrid: mg,
    } = work;
    dg.update(nb, cells);
    if preconditioner == Preconditioner::Multigrid {
        mg.build(topo, nb, cells, dg);
    }
    let dg = &*dg;
    // Right-hand side b = (target − div)·dx² into r; pressure is zero off fluid cells.
    // The same pass zeroes the pressure off the equations (and any non-finite start).
    let b2 = {
        use rayon::prelude::*;
        let v = &*vel;
        let parts: Vec<f64> = r
            .tiles_mut()
            .par_iter_mut()
            .zip(pressure.tiles_mut().par_iter_mut())
            .enumerate()
            .map(|(s, (tile, ps))| {
                let dgs = &dg.tiles()[s];
                let mut div = [0.0f32; 512];
                div_tile(v, nb, s, inv_dx, &mut div);
                let ts = &target.tiles()[s];
                let mut part = 0.0f64;
                for n in 0..512 {
                    let o = if dgs[n] > 0 {
                        (ts[n] - div[n]) * dx * dx
                    } else {
                        0.0
                    };
                    tile[n] = o;
                    part += (o * o) as f64;
                }
                for (p, &d) in ps.iter_mut().zip(dgs) {
                    if d == 0 || !p.is_finite() {
                        *p = 0.0;
                    }
                }
                part
            })
            .collect();
        parts.iter().sum::<f64>()
    };
    let unknowns: u64 = cells.fluid.iter().map(|m| m.count() as u64).sum();
    let b_norm = b2.sqrt();
    let mut report = ProjectionReport {
        unknowns,
        ..Default::default()
    };
    if b_norm > 0.0 {
        // r = b − A p (warm start).
        poisson::apply(nb, dg, &*pressure, w);
        let mut rr = sub_scaled_norm(r, w, 1.0);
        // z lives in q, A·(new direction) in w; d holds the previous
        // direction (none in the first iteration: d = z).
        let mut rz = precondition(nb, dg, r, q, preconditioner, mg);
        let mut res = rr.sqrt() / b_norm;
        let mut beta = None;
        while res > tolerance as f64 && report.iterations < max_iterations {
            let x = Combined {
                z: q.tiles(),
                d: beta.map(|b| (d.tiles(), b)),
            };
            let dq = poisson::apply(nb, dg, &x, w);
            if dq <= 0.0 {
                break;
            }
            let alpha = (rz / dq) as f32;
            rr = update_solution(pressure, r, d, q, w, alpha, beta);
            report.iterations += 1;
            res = rr.sqrt() / b_norm;
            if res <= tolerance as f64 {
                break;
            }
            let rz_new = precondition(nb, dg, r, q, preconditioner, mg);
            beta = Some((rz_new / rz) as f32);
            rz = rz_new;
        }
        report.residual = res as f32;
    }
    subtract_gradient(topo, nb, cells, vel, pressure);
    report
}

/// The CG update in one pass: d = z + β·d (d = z when `beta` is `None`,
/// as [`Combined`] formed it), x += a·d and r −= a·q, returning r·r
/// (per-tile sums added in slot order).
fn update_solution(
    x: &mut Field<f32>,
    r: &mut Field<f32>,
    d: &mut Field<f32>,
    z: &Field<f32>,
    q: &Field<f32>,
    a: f32,
    beta: Option<f32>,
) -> f64 {
    use rayon::prelude::*;
    let parts: Vec<f64> = x
        .tiles_mut()
        .par_iter_mut()
        .zip(r.tiles_mut().par_iter_mut())
        .zip(d.tiles_mut().par_iter_mut())
        .enumerate()
        .map(|(s, ((xs, rs), ds))| {
            let (zs, qs) = (&z.tiles()[s], &q.tiles()[s]);
            match beta {
                Some(b) => {
                    for (v, &w) in ds.iter_mut().zip(zs.iter()) {
                        *v = w + b * *v;
                    }
                }
                None => ds.copy_from_slice(zs),
            }
            for ((x, r), (&d, &q)) in xs.iter_mut().zip(rs.iter_mut()).zip(ds.iter().zip(qs)) {
                *x += a * d;
                *r -= a * q;
            }
            // The sum stays sequential per row of 8 (the same bits), apart
            // from the vectorised updates above.
            let mut part = 0.0f64;
            for rs in rs.chunks_exact(8) {
                let mut row = 0.0f32;
                for &r in rs {
                    row += r * r;
                }
                part += row as f64;
            }
            part
        })
        .collect();
    parts.iter().sum()
}

/// r −= a·q, returning r·r.
fn sub_scaled_norm(r: &mut Field<f32>, q: &Field<f32>, a: f32) -> f64 {
    par_tiles_sum(r, |s, tile| {
        let qs = &q.tiles()[s];
        let mut part = 0.0f64;
        for j in 0..64 {
            let mut row = 0.0f32;
            for k in 0..8 {
                let v = &mut tile[j * 8 + k];
                *v -= a * qs[j * 8 + k];
                row += *v * *v;
            }
            part += row as f64;
        }
        part
    })
}
