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
//! ```
//! use firehair::hair::deul2018_direct_rod::{solve_block_tridiagonal, M6};
//! let mut id: M6 = [[0.0; 6]; 6];
//! (0..6).for_each(|i| id[i][i] = 2.0);
//! let (mut d, mut u) = (vec![id; 2], vec![[[0.0; 6]; 6]; 1]);
//! u[0][0][0] = 1.0;
//! let mut r = vec![[1.0; 6]; 2];
//! assert!(solve_block_tridiagonal(&mut d, &mut u, &mut r));
//! // 2a + b = 1, a + 2b = 1 in the first components.
//! assert!((r[0][0] - 1.0 / 3.0).abs() < 1e-12 && (r[1][0] - 1.0 / 3.0).abs() < 1e-12);
//! assert!((r[1][1] - 0.5).abs() < 1e-12);
//! ```

use glam::{DMat3, DQuat, DVec3};

use super::rod::{bend_error, Rod};

/// A 6-vector.
pub type V6 = [f64; 6];
/// A dense 6×6 matrix, rows first.
pub type M6 = [[f64; 6]; 6];

/// Cholesky factor in place (lower triangle), with the *reciprocal* of each
/// pivot on the diagonal (the solves multiply by it); a pivot that is not
/// positive drops its row and column (identity there). False if any was
/// dropped.
fn cholesky(a: &mut M6) -> bool {
    let mut ok = true;
    for j in 0..6 {
        let mut d = a[j][j];
        for x in &a[j][..j] {
            d -= x * x;
        }
        let scale = a[j][j].abs().max(1e-300);
        // Not positive (or NaN): drop the pivot.
        if d.partial_cmp(&(1e-13 * scale)) != Some(std::cmp::Ordering::Greater) {
            ok = false;
            for row in a.iter_mut().skip(j) {
                row[j] = 0.0;
            }
            a[j][j] = 1.0;
            continue;
        }
        let inv = 1.0 / d.sqrt();
        a[j][j] = inv;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for (x, y) in a[i][..j].iter().zip(&a[j][..j]) {
                s -= x * y;
            }
            a[i][j] = s * inv;
        }
    }
    ok
}

/// `b ← L⁻¹ b` for the factor of [`cholesky`].
fn forward_solve(l: &M6, b: &mut V6) {
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

/// `b ← L⁻ᵀ b` for the factor of [`cholesky`].
fn back_solve(l: &M6, b: &mut V6) {
    for i in (0..6).rev() {
        let mut s = b[i];
        for k in i + 1..6 {
            s -= l[k][i] * b[k];
        }
        b[i] = s * l[i][i];
    }
}

/// Solves the symmetric block-tridiagonal system with diagonal blocks `d`,
/// blocks `u[j]` coupling block `j` to `j + 1` (below the diagonal: `u[j]ᵀ`)
/// and right side `r`; the solution replaces `r`, `d` and `u` are consumed.
/// False if a pivot had to be dropped (a singular system; the rest is still
/// solved).
///
/// Block Cholesky of the tridiagonal, `A = 𝓛𝓛ᵀ` with `L_j` on the diagonal
/// and `W_jᵀ` below it: `L_j L_jᵀ = D_j − W_{j−1}ᵀ W_{j−1}` and
/// `W_j = L_j⁻¹ U_j`. Forward, `y_j = L_j⁻¹ (r_j − W_{j−1}ᵀ y_{j−1})`; back,
/// `x_j = L_j⁻ᵀ (y_j − W_j x_{j+1})`. Only triangular solves, no `D⁻¹U`:
/// about 2.5 times fewer operations than block Thomas with full pivot solves.
pub fn solve_block_tridiagonal(d: &mut [M6], u: &mut [M6], r: &mut [V6]) -> bool {
    let m = d.len().min(r.len());
    let mut ok = true;
    for j in 0..m {
        if j > 0 {
            // D_j −= W_{j−1}ᵀ W_{j−1} and r_j −= W_{j−1}ᵀ y_{j−1}.
            let (w, y) = (&u[j - 1], r[j - 1]);
            let (dj, rj) = (&mut d[j], &mut r[j]);
            for k in 0..6 {
                let wk = w[k];
                for a in 0..6 {
                    let wka = wk[a];
                    for b in 0..6 {
                        dj[a][b] -= wka * wk[b];
                    }
                    rj[a] -= wka * y[k];
                }
            }
        }
        ok &= cholesky(&mut d[j]);
        let l = &d[j];
        forward_solve(l, &mut r[j]);
        if j + 1 < m {
            // W_j = L_j⁻¹ U_j, row by row over all six columns at once.
            let uj = &mut u[j];
            for i in 0..6 {
                let mut row = uj[i];
                for k in 0..i {
                    let lik = l[i][k];
                    for c in 0..6 {
                        row[c] -= lik * uj[k][c];
                    }
                }
                for v in row.iter_mut() {
                    *v *= l[i][i];
                }
                uj[i] = row;
            }
        }
    }
    for j in (0..m).rev() {
        if j + 1 < m {
            let next = r[j + 1];
            for a in 0..6 {
                let mut s = 0.0;
                for k in 0..6 {
                    s += u[j][a][k] * next[k];
                }
                r[j][a] -= s;
            }
        }
        back_solve(&d[j], &mut r[j]);
    }
    ok
}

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
        let m = rod.q.len();
        if m == 0 {
            return;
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
            let d3 = rod.q[j] * DVec3::Z;
            let s = skew(d3);
            let at_s = rod.stretch_compliance[j] * inv_h2;
            let c_s = (rod.x[j + 1] - rod.x[j]) / l[j] - d3;
            let mut dg = [[0.0; 6]; 6];
            put(&mut dg, 0, 0, jac * jac.transpose() * (w_prev + wj));
            put(&mut dg, 0, 3, jac * s.transpose() * wj);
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
            put(
                &mut up,
                3,
                0,
                skew(rod.q[j] * DVec3::Z) * next.transpose() * (-wj),
            );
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
        solve_block_tridiagonal(&mut self.diag, &mut self.upper, &mut self.rhs);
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
                let d3 = rod.q[j] * DVec3::Z;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded number in [−1, 1).
    fn rnd(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn block_thomas_solves_a_banded_spd_system() {
        // A = B Bᵀ + I with B banded (blocks j, j+1), as a dense 6m × 6m matrix.
        let m = 5;
        let n = 6 * m;
        let mut s = 7u64;
        let mut b = vec![vec![0.0f64; n]; n];
        for (i, row) in b.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                if k >= i / 6 * 6 && k < (i / 6 + 1) * 6 + 6 {
                    *v = rnd(&mut s);
                }
            }
        }
        let mut a = vec![vec![0.0f64; n]; n];
        for i in 0..n {
            for j in 0..n {
                a[i][j] = (0..n).map(|k| b[i][k] * b[j][k]).sum::<f64>();
            }
            a[i][i] += 1.0;
        }
        let rhs: Vec<f64> = (0..n).map(|_| rnd(&mut s)).collect();
        let mut d = vec![[[0.0; 6]; 6]; m];
        let mut u = vec![[[0.0; 6]; 6]; m - 1];
        let mut r = vec![[0.0; 6]; m];
        for j in 0..m {
            for p in 0..6 {
                r[j][p] = rhs[6 * j + p];
                for q in 0..6 {
                    d[j][p][q] = a[6 * j + p][6 * j + q];
                    if j + 1 < m {
                        u[j][p][q] = a[6 * j + p][6 * (j + 1) + q];
                    }
                }
            }
        }
        assert!(solve_block_tridiagonal(&mut d, &mut u, &mut r));
        for i in 0..n {
            let ax: f64 = (0..n).map(|k| a[i][k] * r[k / 6][k % 6]).sum();
            assert!((ax - rhs[i]).abs() < 1e-9, "row {i}: {ax} vs {}", rhs[i]);
        }
    }

    #[test]
    fn a_singular_pivot_is_dropped_not_divided_by() {
        let mut d = vec![[[0.0; 6]; 6]];
        (1..6).for_each(|i| d[0][i][i] = 4.0);
        let mut r = vec![[1.0; 6]];
        assert!(!solve_block_tridiagonal(&mut d, &mut [], &mut r));
        assert!(r[0].iter().all(|v| v.is_finite()));
        assert!((r[0][1] - 0.25).abs() < 1e-12);
    }
}
