//! Geometric multigrid V-cycle as the preconditioner of the pressure
//! solve's conjugate gradients (MGPCG: McAdams, Sifakis & Teran 2010, "A
//! parallel multigrid Poisson solver for fluids simulation on large grids").
//!
//! Hierarchy: level 0 is the solve's own matrix (unknown where the diagonal
//! is > 0, Dirichlet p = 0 in open air, Neumann at solids). Each coarser
//! level halves the resolution: a coarse cell is an unknown if any child
//! is, solid if all children are, open air otherwise. Levels 1–3 live
//! inside the 8³ tiles (4³, 2³ and 1 cell per tile), so they reuse the
//! tiles' neighbour table and the transfers never leave a tile. Each level
//! is rediscretised: the 7-point stencil with h doubled, scaled by 2^l to
//! match the sum-of-children restriction (R = Pᵀ, P = piecewise-constant
//! injection). Level 3 (one cell per tile) is solved by a fixed number of
//! symmetric Gauss–Seidel sweeps.
//!
//! Smoothing is damped Jacobi (ω = 2/3), one sweep before and one after
//! the coarse correction: the pre-sweep from zero is pointwise (ω b / D),
//! so it is never stored — the restriction and the post-sweep recompute it
//! on the fly. A level therefore holds only its right-hand side, solution
//! and diagonal, and level 0 needs no memory beyond the CG vectors. With
//! equal Jacobi sweeps, R = Pᵀ and a symmetric coarse solve, the V-cycle is
//! a fixed symmetric positive definite operator, as CG requires. Every pass
//! writes per-tile outputs and combines float sums in slot order, so the
//! result is bit-identical for any thread count.
//!
//! ```
//! use firehair::grid::{Field, Topology, Transform};
//! use firehair::pyro::mcadams2010_multigrid::Multigrid;
//! use firehair::pyro::pcg_projection::Cells;
//! use firehair::pyro::voxels::Neighbours;
//! use glam::{IVec3, Vec3};
//! let mut topo = Topology::new(Transform::new(0.1, Vec3::ZERO));
//! topo.insert_tiles((0..8).map(|i| IVec3::new(i & 1, (i >> 1) & 1, i >> 2)));
//! let nb = Neighbours::new(&topo);
//! let cells = Cells::classify(&topo, &nb, &[]);
//! let mut dg = Field::new(&topo, 0.0f32);
//! firehair::pyro::pcg_projection::diagonal(&topo, &nb, &cells, &mut dg);
//! let mut mg = Multigrid::default();
//! mg.build(&topo, &nb, &cells, &dg);
//! let mut r = Field::new(&topo, 0.0f32);
//! r.set(&topo, IVec3::new(8, 8, 8), 1.0);
//! let mut z = r.clone();
//! let rz = mg.apply(&nb, &dg, &r, &mut z); // z = M⁻¹ r, returns r·z
//! assert!(rz > 0.0 && z.get(&topo, IVec3::new(8, 8, 8)) > 0.0);
//! ```

use rayon::prelude::*;

use crate::grid::{Field, Mask, Topology};
use crate::pyro::pcg_projection::Cells;
use crate::pyro::voxels::Neighbours;

/// Jacobi damping.
const OMEGA: f32 = 2.0 / 3.0;
/// Coarse levels kept inside each tile (4³, 2³, 1).
const LEVELS: usize = 3;

const AIR: u8 = 0;
const SOLID: u8 = 1;
const UNKNOWN: u8 = 2;

/// One coarse level: `m³` cells per tile, in tile slot order.
#[derive(Debug, Clone, Default)]
struct Level {
    /// Cells along a tile edge.
    m: usize,
    /// Scaled diagonal (2^l × non-solid neighbours); 0 off the unknowns.
    diag: Vec<f32>,
    /// Right-hand side (restricted residual).
    b: Vec<f32>,
    /// Solution (coarse correction).
    x: Vec<f32>,
}

/// The multigrid preconditioner: coarse levels of the current cells.
/// Owns only scratch; rebuild with [`Multigrid::build`] whenever the
/// topology or the cells change.
#[derive(Debug, Clone, Default)]
pub struct Multigrid {
    levels: Vec<Level>,
    /// Symmetric Gauss–Seidel sweeps on the coarsest level.
    sweeps: u32,
}

/// Index of local cell (i, j, k) in an `m³` block.
#[inline]
fn at(m: usize, i: usize, j: usize, k: usize) -> usize {
    (i * m + j) * m + k
}

/// Index in the child's parent block (edge m/2) of child cell `n` of an `m³` block.
#[inline]
fn parent(m: usize, n: usize) -> usize {
    let (i, j, k) = (n / (m * m), (n / m) % m, n % m);
    let h = m / 2;
    at(h, i / 2, j / 2, k / 2)
}

/// Copies an `m³` block of values (`val(slot, index)`) and the facing
/// layers of its six neighbour tiles (0 where missing) into a padded
/// `(m+2)³` array.
#[inline]
fn gather(nb: &Neighbours, s: usize, m: usize, val: impl Fn(usize, usize) -> f32, pad: &mut [f32]) {
    let p = m + 2;
    let pi = |i: usize, j: usize, k: usize| (i * p + j) * p + k;
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                pad[pi(i + 1, j + 1, k + 1)] = val(s, at(m, i, j, k));
            }
        }
    }
    let ns = nb.of(s);
    let face = |d: usize, n: usize| {
        if ns[d] == u32::MAX {
            0.0
        } else {
            val(ns[d] as usize, n)
        }
    };
    let e = m - 1;
    for a in 0..m {
        for b in 0..m {
            pad[pi(m + 1, a + 1, b + 1)] = face(0, at(m, 0, a, b));
            pad[pi(0, a + 1, b + 1)] = face(1, at(m, e, a, b));
            pad[pi(a + 1, m + 1, b + 1)] = face(2, at(m, a, 0, b));
            pad[pi(a + 1, 0, b + 1)] = face(3, at(m, a, e, b));
            pad[pi(a + 1, b + 1, m + 1)] = face(4, at(m, a, b, 0));
            pad[pi(a + 1, b + 1, 0)] = face(5, at(m, a, b, e));
        }
    }
}

/// Sum of the six neighbours of padded cell `c` (edge `p`).
#[inline]
fn neighbour_sum(pad: &[f32], p: usize, c: usize) -> f32 {
    pad[c - p * p] + pad[c + p * p] + pad[c - p] + pad[c + p] + pad[c - 1] + pad[c + 1]
}

/// Read-only view of one level's vectors, flattened in slot order.
#[derive(Clone, Copy)]
struct View<'a> {
    m: usize,
    scale: f32,
    diag: &'a [f32],
    b: &'a [f32],
}

impl View<'_> {
    /// The pre-smoothed value ω b / D (0 off the unknowns).
    #[inline]
    fn pre(&self, i: usize) -> f32 {
        let d = self.diag[i];
        if d > 0.0 {
            OMEGA * self.b[i] / d
        } else {
            0.0
        }
    }
}

/// Residual b − A z of the pre-smoothed z, summed into each tile's parent block.
fn restrict(nb: &Neighbours, v: View, out: &mut [f32]) {
    let (m, c) = (v.m, v.m * v.m * v.m);
    let h = m / 2;
    let p = m + 2;
    out.par_chunks_mut(h * h * h)
        .enumerate()
        .for_each(|(s, o)| {
            let mut pad = [0.0f32; 1000];
            gather(nb, s, m, |t, n| v.pre(t * c + n), &mut pad);
            o.fill(0.0);
            for i in 0..m {
                for j in 0..m {
                    for k in 0..m {
                        let n = at(m, i, j, k);
                        let d = v.diag[s * c + n];
                        if d > 0.0 {
                            let cc = (((i + 1) * p) + j + 1) * p + k + 1;
                            let az = d * pad[cc] - v.scale * neighbour_sum(&pad, p, cc);
                            o[at(h, i / 2, j / 2, k / 2)] += v.b[s * c + n] - az;
                        }
                    }
                }
            }
        });
}

/// Post-smoothing: one Jacobi sweep from z_mid = pre + P e (e: the
/// coarse correction, `h³` per tile) into `out` (`m³` per tile), returning
/// per-tile partial sums of b·z (summed in slot order).
fn post(nb: &Neighbours, v: View, e: &[f32], out: &mut [f32]) -> f64 {
    let (m, c) = (v.m, v.m * v.m * v.m);
    let h = m / 2;
    let hc = h * h * h;
    let p = m + 2;
    let mid = |t: usize, n: usize| {
        let d = v.diag[t * c + n];
        if d > 0.0 {
            OMEGA * v.b[t * c + n] / d + e[t * hc + parent(m, n)]
        } else {
            0.0
        }
    };
    let parts: Vec<f64> = out
        .par_chunks_mut(c)
        .enumerate()
        .map(|(s, o)| {
            let mut pad = [0.0f32; 1000];
            gather(nb, s, m, mid, &mut pad);
            let mut part = 0.0f64;
            for i in 0..m {
                for j in 0..m {
                    let mut row = 0.0f32;
                    for k in 0..m {
                        let n = at(m, i, j, k);
                        let d = v.diag[s * c + n];
                        let z = if d > 0.0 {
                            let cc = (((i + 1) * p) + j + 1) * p + k + 1;
                            let b = v.b[s * c + n];
                            let az = d * pad[cc] - v.scale * neighbour_sum(&pad, p, cc);
                            pad[cc] + OMEGA * (b - az) / d
                        } else {
                            0.0
                        };
                        o[n] = z;
                        row += z * v.b[s * c + n];
                    }
                    part += row as f64;
                }
            }
            part
        })
        .collect();
    parts.iter().sum()
}

/// Kinds of the cells of a coarse block from its `m³` children.
fn coarsen(m: usize, child: &[u8], out: &mut [u8]) {
    let h = m / 2;
    for (n, o) in out.iter_mut().enumerate().take(h * h * h) {
        let (i, j, k) = (n / (h * h), (n / h) % h, n % h);
        let (mut any_unknown, mut all_solid) = (false, true);
        for c in 0..8 {
            let kind = child[at(m, 2 * i + (c >> 2), 2 * j + ((c >> 1) & 1), 2 * k + (c & 1))];
            any_unknown |= kind == UNKNOWN;
            all_solid &= kind == SOLID;
        }
        *o = if any_unknown {
            UNKNOWN
        } else if all_solid {
            SOLID
        } else {
            AIR
        };
    }
}

impl Multigrid {
    /// Rebuilds the coarse levels for these cells and the level-0 diagonal
    /// `dg` (as computed by [`crate::pyro::pcg_projection::diagonal`]).
    pub fn build(&mut self, topo: &Topology, nb: &Neighbours, cells: &Cells, dg: &Field<f32>) {
        let tiles = topo.len();
        // Kinds of every coarse level, per tile (4³ + 2³ + 1 bytes).
        let kinds: Vec<[u8; 73]> = (0..tiles)
            .into_par_iter()
            .map(|s| {
                let mut k0 = [AIR; 512];
                let solid: &Mask = &cells.solid[s];
                for (n, k) in k0.iter_mut().enumerate() {
                    *k = if dg.tiles()[s][n] > 0.0 {
                        UNKNOWN
                    } else if solid.get(n) {
                        SOLID
                    } else {
                        AIR
                    };
                }
                let mut out = [AIR; 73];
                let (l1, rest) = out.split_at_mut(64);
                let (l2, l3) = rest.split_at_mut(8);
                coarsen(8, &k0, l1);
                coarsen(4, l1, l2);
                coarsen(2, l2, l3);
                out
            })
            .collect();
        let offsets = [0usize, 64, 72];
        self.levels.resize_with(LEVELS, Level::default);
        for (l, level) in self.levels.iter_mut().enumerate() {
            let m = 4 >> l;
            let c = m * m * m;
            let scale = (2u32 << l) as f32;
            let off = offsets[l];
            level.m = m;
            level.diag.resize(tiles * c, 0.0);
            level.b.resize(tiles * c, 0.0);
            level.x.resize(tiles * c, 0.0);
            let kinds = &kinds;
            level.diag.par_chunks_mut(c).enumerate().for_each(|(s, o)| {
                let ns = nb.of(s);
                let kind = |t: usize, n: usize| kinds[t][off + n];
                for i in 0..m {
                    for j in 0..m {
                        for k in 0..m {
                            let n = at(m, i, j, k);
                            if kind(s, n) != UNKNOWN {
                                o[n] = 0.0;
                                continue;
                            }
                            let q = [i as i32, j as i32, k as i32];
                            let mut open = 0;
                            for (d, dir) in crate::pyro::voxels::FACES.iter().enumerate() {
                                let r = [q[0] + dir.x, q[1] + dir.y, q[2] + dir.z];
                                let wrap = |x: i32| x.rem_euclid(m as i32) as usize;
                                let inside = r.iter().all(|&x| x >= 0 && x < m as i32);
                                let t = if inside { s } else { ns[d] as usize };
                                let nk = if !inside && ns[d] == u32::MAX {
                                    AIR
                                } else {
                                    kind(t, at(m, wrap(r[0]), wrap(r[1]), wrap(r[2])))
                                };
                                if nk != SOLID {
                                    open += 1;
                                }
                            }
                            o[n] = scale * open as f32;
                        }
                    }
                }
            });
            level.diag.shrink_to(tiles * c);
            level.b.shrink_to(tiles * c);
            level.x.shrink_to(tiles * c);
        }
        // Coarsest sweeps: enough to cross the region (in tiles) a few times.
        let extent = topo
            .index_bbox()
            .map_or(1, |(a, b)| ((b - a).max_element() / 8 + 1) as u32);
        self.sweeps = (2 * extent).clamp(4, 64);
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| (l.diag.capacity() + l.b.capacity() + l.x.capacity()) * 4)
            .sum()
    }

    /// z = M⁻¹ r (one V-cycle from zero) for the level-0 diagonal `dg`
    /// used at [`Multigrid::build`], returning r·z. `r` and `z` are zero
    /// off the unknowns.
    pub fn apply(
        &mut self,
        nb: &Neighbours,
        dg: &Field<f32>,
        r: &Field<f32>,
        z: &mut Field<f32>,
    ) -> f64 {
        if self.levels.len() != LEVELS || dg.tiles().is_empty() {
            z.fill(0.0);
            return 0.0;
        }
        let fine = View {
            m: 8,
            scale: 1.0,
            diag: dg.tiles().as_flattened(),
            b: r.tiles().as_flattened(),
        };
        restrict(nb, fine, &mut self.levels[0].b);
        for l in 0..LEVELS - 1 {
            let (lo, hi) = self.levels.split_at_mut(l + 1);
            restrict(nb, view(&lo[l], l), &mut hi[0].b);
        }
        let last = &mut self.levels[LEVELS - 1];
        coarsest(nb, last, (1u32 << LEVELS) as f32, self.sweeps);
        for l in (0..LEVELS - 1).rev() {
            let (lo, hi) = self.levels.split_at_mut(l + 1);
            let lv = &mut lo[l];
            let v = View {
                m: lv.m,
                scale: (2u32 << l) as f32,
                diag: &lv.diag,
                b: &lv.b,
            };
            post(nb, v, &hi[0].x, &mut lv.x);
        }
        post(
            nb,
            fine,
            &self.levels[0].x,
            z.tiles_mut().as_flattened_mut(),
        )
    }
}

fn view(l: &Level, index: usize) -> View<'_> {
    View {
        m: l.m,
        scale: (2u32 << index) as f32,
        diag: &l.diag,
        b: &l.b,
    }
}

/// Symmetric Gauss–Seidel sweeps from zero on the one-cell-per-tile level
/// (serial and in slot order: deterministic; a fixed symmetric operator).
fn coarsest(nb: &Neighbours, level: &mut Level, scale: f32, sweeps: u32) {
    let Level { diag, b, x, .. } = level;
    x.fill(0.0);
    let n = x.len();
    let relax = |x: &mut [f32], s: usize| {
        let d = diag[s];
        if d > 0.0 {
            let mut sum = 0.0;
            for t in nb.of(s) {
                if t != u32::MAX {
                    sum += x[t as usize];
                }
            }
            x[s] = (b[s] + scale * sum) / d;
        }
    };
    for _ in 0..sweeps {
        for s in 0..n {
            relax(x, s);
        }
        for s in (0..n).rev() {
            relax(x, s);
        }
    }
}
