//! One XPBD iteration of a Cosserat rod solved directly: every stretch-shear
//! and bend-twist constraint of the rod at once, as in T. Deul, T.
//! Kugelstadt, M. Weiler, J. Bender, *Direct Position-Based Solver for
//! Stiff Rods* (CGF 2018), for the chain of [`super::kugelstadt2016_cosserat`].
//!
//! Unknowns: the multipliers `Δλ` of the XPBD system
//! `(J M⁻¹ Jᵀ + α̃) Δλ = −C − α̃ λ`, α̃ = α/h². Coordinates: vertex positions
//! (inverse mass `w`) and a small world rotation `θ` per segment (inverse
//! inertia `W = 4·inv_qmass`; `q ← q + ½ θ q`). Jacobians:
//! - stretch-shear `C = (x₁ − x₀)/l − d₃`: `∓I/l` on the vertices, `[d₃]×` on `θ`;
//! - bend-twist `C = Im(q̄ₐ q_b) − Ω₀` with `q̄ₐ q_b = (d, w)`:
//!   `A = ½ (w I − [d]×) Rₐᵀ` on `θ_b`, `−A` on `θ_a` (the glued root's
//!   joint has only the `θ₀` term, its frame being kinematic).
//!
//! Grouping the joint before segment `j` with segment `j`'s stretch (the
//! root joint for `j = 0`) makes the matrix block tridiagonal with 6×6
//! blocks, solved by a block Cholesky factorisation (triangular solves only):
//! a few times the work of one Gauss-Seidel sweep, but the substep's
//! constraints are met together, so the equilibrium has the rod's physical
//! compliance `α` at any substep. (Solving stretch and bend in turn leaves
//! a lag between segments and frames whose equilibrium is `α + w·h²`,
//! hundreds of percent softer for stiff hair at the default substeps.)
//! A constraint component with infinite compliance, or on two kinematic
//! bodies, is left out (its row is the identity with a zero right side).
//!
//! The linear algebra, a block tridiagonal Cholesky solve, is in
//! [`super::block_tridiagonal`].
//!
//! ```
//! use firehair::hair::deul2018_direct_rod::DirectRodSolve;
//! let mut solve = DirectRodSolve::default();
//! solve.reset(15); // a substep of a 16-vertex strand: multipliers to zero
//! ```

use glam::{DMat3, DQuat, DVec3};

use super::block_tridiagonal::{solve_rod_blocks, solve_rod_blocks_pair, M6, V6};
use super::rod::{bend_error, Rod};

/// `[a]×`: the matrix with `[a]× v = a × v`.
fn skew(a: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, a.z, -a.y),
        DVec3::new(-a.z, 0.0, a.x),
        DVec3::new(a.y, -a.x, 0.0),
    )
}

/// Writes the 3×3 `m` into `out` at rows `r..r+3`, columns `c..c+3`, adding.
fn put(out: &mut M6, r: usize, c: usize, m: DMat3) {
    for (k, col) in [m.x_axis, m.y_axis, m.z_axis].iter().enumerate() {
        out[r][c + k] += col.x;
        out[r + 1][c + k] += col.y;
        out[r + 2][c + k] += col.z;
    }
}

fn v3(v: &V6, at: usize) -> DVec3 {
    DVec3::new(v[at], v[at + 1], v[at + 2])
}

/// The Jacobian `A` of a joint's bend-twist error on the rotation of its
/// second segment (`−A` on the first's), for frames `a`, `b`.
fn joint_jacobian(a: DQuat, b: DQuat) -> DMat3 {
    let d = a.conjugate() * b;
    let dv = DVec3::new(d.x, d.y, d.z);
    (DMat3::from_diagonal(DVec3::splat(d.w)) - skew(dv)) * DMat3::from_quat(a).transpose() * 0.5
}

/// Scratch memory and multipliers of [`DirectRodSolve::iterate`].
#[derive(Debug, Clone, Default)]
pub struct DirectRodSolve {
    diag: Vec<M6>,
    upper: Vec<M6>,
    rhs: Vec<V6>,
    /// `A` of the joint before each segment (the root joint's for segment 0).
    jac: Vec<DMat3>,
    /// Which of the six rows of each block take part.
    active: Vec<[bool; 6]>,
    /// Each segment's tangent `d₃` at the start of the iteration.
    d3: Vec<DVec3>,
    /// Multipliers per block: the joint before the segment, then its stretch.
    lambda: Vec<V6>,
}

impl DirectRodSolve {
    /// Starts a substep: multipliers to zero for `segments` segments.
    pub fn reset(&mut self, segments: usize) {
        self.lambda.clear();
        self.lambda.resize(segments, [0.0; 6]);
    }

    /// One iteration: solves the linearised system of every constraint of
    /// `rod` for substep `h` and applies the corrections.
    pub fn iterate(&mut self, rod: &mut Rod, h: f64) {
        if self.assemble(rod, h) {
            solve_rod_blocks(&mut self.diag, &mut self.upper, &mut self.rhs);
            self.apply(rod);
        }
    }

    /// [`Self::iterate`] of two rods, each exactly as alone, with their
    /// block solves side by side ([`solve_rod_blocks_pair`]): one rod's
    /// chain of pivots (a square root and a division each, every one
    /// waiting on the last) overlaps the other's.
    pub fn iterate_pair(
        (a, rod_a): (&mut Self, &mut Rod),
        (b, rod_b): (&mut Self, &mut Rod),
        h: f64,
    ) {
        let (go_a, go_b) = (a.assemble(rod_a, h), b.assemble(rod_b, h));
        if go_a && go_b {
            solve_rod_blocks_pair(
                (&mut a.diag, &mut a.upper, &mut a.rhs),
                (&mut b.diag, &mut b.upper, &mut b.rhs),
            );
        } else {
            for (s, go) in [(&mut *a, go_a), (&mut *b, go_b)] {
                if go {
                    solve_rod_blocks(&mut s.diag, &mut s.upper, &mut s.rhs);
                }
            }
        }
        if go_a {
            a.apply(rod_a);
        }
        if go_b {
            b.apply(rod_b);
        }
    }

    /// The linearised system of every constraint of `rod` for substep `h`
    /// into the blocks; false for a rod without segments.
    fn assemble(&mut self, rod: &Rod, h: f64) -> bool {
        let m = rod.q.len();
        if m == 0 {
            return false;
        }
        if self.lambda.len() != m {
            self.reset(m);
        }
        let inv_h2 = 1.0 / (h * h);
        let (w, l) = (&rod.inv_mass, &rod.rest_length);
        let rot_w = |j: usize| 4.0 * rod.inv_qmass[j];
        // Every block and right side is written below before it is read.
        self.diag.resize(m, [[0.0; 6]; 6]);
        self.upper.resize(m.saturating_sub(1), [[0.0; 6]; 6]);
        self.rhs.resize(m, [0.0; 6]);
        self.jac.clear();
        self.active.clear();
        self.d3.clear();
        self.d3.extend(rod.q.iter().map(|q| *q * DVec3::Z));
        for j in 0..m {
            // The joint before segment j: between j − 1 and j, or the root's.
            let (jac, err, alpha, w_prev) = if j == 0 {
                match rod.root_frame {
                    Some(rf) => (
                        joint_jacobian(rf, rod.q[0]),
                        bend_error(rf, rod.q[0], rod.root_rest),
                        rod.root_compliance,
                        0.0,
                    ),
                    None => (DMat3::ZERO, DVec3::ZERO, DVec3::INFINITY, 0.0),
                }
            } else {
                (
                    joint_jacobian(rod.q[j - 1], rod.q[j]),
                    bend_error(rod.q[j - 1], rod.q[j], rod.rest_darboux[j - 1]),
                    rod.bend_compliance[j - 1],
                    rot_w(j - 1),
                )
            };
            let wj = rot_w(j);
            let movable = w_prev + wj > 0.0;
            let mut act = [true; 6];
            for k in 0..3 {
                act[k] = movable && alpha[k].is_finite();
            }
            let at_b = alpha * inv_h2;
            let d3 = self.d3[j];
            let s = skew(d3);
            let at_s = rod.stretch_compliance[j] * inv_h2;
            let c_s = (rod.x[j + 1] - rod.x[j]) / l[j] - d3;
            let mut dg = [[0.0; 6]; 6];
            put(&mut dg, 0, 0, jac * jac.transpose() * (w_prev + wj));
            // Only the lower triangle: the factorisation reads nothing else.
            put(&mut dg, 3, 0, s * jac.transpose() * wj);
            let lin = (w[j] + w[j + 1]) / (l[j] * l[j]) + at_s;
            put(
                &mut dg,
                3,
                3,
                DMat3::from_diagonal(DVec3::splat(lin)) + s * s.transpose() * wj,
            );
            let lam = self.lambda[j];
            let mut r = [0.0; 6];
            for k in 0..3 {
                if act[k] {
                    dg[k][k] += at_b[k];
                    r[k] = -err[k] - at_b[k] * lam[k];
                }
                r[3 + k] = -c_s[k] - at_s * lam[3 + k];
            }
            self.diag[j] = dg;
            self.rhs[j] = r;
            self.jac.push(jac);
            self.active.push(act);
        }
        for j in 0..m.saturating_sub(1) {
            // Rows: joint j − 1 and stretch j; columns: joint j and stretch j + 1.
            let wj = rot_w(j);
            let next = self.jac[j + 1];
            let mut up = [[0.0; 6]; 6];
            put(&mut up, 0, 0, self.jac[j] * next.transpose() * (-wj));
            put(&mut up, 3, 0, skew(self.d3[j]) * next.transpose() * (-wj));
            let x = -w[j + 1] / (l[j] * l[j + 1]);
            put(&mut up, 3, 3, DMat3::from_diagonal(DVec3::splat(x)));
            self.upper[j] = up;
        }
        // Rows left out: identity, decoupled, zero right side.
        for j in 0..m {
            for k in 0..6 {
                if self.active[j][k] {
                    continue;
                }
                for c in 0..6 {
                    self.diag[j][k][c] = 0.0;
                    self.diag[j][c][k] = 0.0;
                }
                self.diag[j][k][k] = 1.0;
                self.rhs[j][k] = 0.0;
                if j + 1 < m {
                    self.upper[j][k] = [0.0; 6];
                }
                if j > 0 {
                    for row in self.upper[j - 1].iter_mut() {
                        row[k] = 0.0;
                    }
                }
            }
        }
        true
    }

    /// Applies the solved multipliers (`rhs`) to `rod`'s positions and frames.
    fn apply(&mut self, rod: &mut Rod) {
        let m = rod.q.len();
        let (w, l) = (&rod.inv_mass, &rod.rest_length);
        let rot_w = |j: usize| 4.0 * rod.inv_qmass[j];
        for j in 0..m {
            let dl = self.rhs[j];
            for (k, v) in dl.iter().enumerate() {
                self.lambda[j][k] += v;
            }
            let (db, ds) = (v3(&dl, 0), v3(&dl, 3));
            rod.x[j] -= ds * (w[j] / l[j]);
            rod.x[j + 1] += ds * (w[j + 1] / l[j]);
            let wj = rot_w(j);
            if wj > 0.0 {
                let d3 = self.d3[j];
                let mut theta = skew(d3).transpose() * ds + self.jac[j].transpose() * db;
                if j + 1 < m {
                    theta -= self.jac[j + 1].transpose() * v3(&self.rhs[j + 1], 0);
                }
                let theta = theta * wj;
                let dq = DQuat::from_xyzw(theta.x, theta.y, theta.z, 0.0) * rod.q[j] * 0.5;
                let q = rod.q[j];
                rod.q[j] =
                    DQuat::from_xyzw(q.x + dq.x, q.y + dq.y, q.z + dq.z, q.w + dq.w).normalize();
            }
        }
    }
}
