//! The symmetric block tridiagonal systems of the direct rod solve
//! ([`super::deul2018_direct_rod`]), 6×6 blocks, solved by a block Cholesky
//! factorisation: [`solve_block_tridiagonal`] for any such system (the
//! readable reference) and [`solve_rod_blocks`] for a rod's, whose coupling
//! blocks have fixed zeros it leaves out (the same values, fewer operations;
//! a test ties the two).
//!
//! ```
//! use firehair::hair::block_tridiagonal::{solve_block_tridiagonal, M6};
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

/// A 6-vector.
pub type V6 = [f64; 6];
/// A dense 6×6 matrix, rows first.
pub type M6 = [[f64; 6]; 6];

/// Cholesky factor in place (lower triangle), with the *reciprocal* of each
/// pivot on the diagonal (the solves multiply by it); a pivot that is not
/// positive drops its row and column (identity there). False if any was
/// dropped. Reads and writes only the lower triangle.
fn cholesky(a: &mut M6) -> bool {
    // One column at a time, each with its index known at compile time, so
    // every loop has a fixed length and unrolls (as plain loops over `j`
    // this took about 690 instructions a factorisation, most of them loop
    // control; the same operations in the same order either way).
    cholesky_column::<0>(a)
        & cholesky_column::<1>(a)
        & cholesky_column::<2>(a)
        & cholesky_column::<3>(a)
        & cholesky_column::<4>(a)
        & cholesky_column::<5>(a)
}

/// Column `J` of [`cholesky`], the columns before it done.
#[inline(always)]
fn cholesky_column<const J: usize>(a: &mut M6) -> bool {
    let mut d = a[J][J];
    for x in &a[J][..J] {
        d -= x * x;
    }
    let scale = a[J][J].abs().max(1e-300);
    // Not positive (or NaN): drop the pivot.
    if d.partial_cmp(&(1e-13 * scale)) != Some(std::cmp::Ordering::Greater) {
        for row in a.iter_mut().skip(J) {
            row[J] = 0.0;
        }
        a[J][J] = 1.0;
        return false;
    }
    let inv = 1.0 / d.sqrt();
    a[J][J] = inv;
    let pivot_row = a[J];
    for row in a.iter_mut().skip(J + 1) {
        let mut s = row[J];
        for (x, y) in row[..J].iter().zip(&pivot_row[..J]) {
            s -= x * y;
        }
        row[J] = s * inv;
    }
    true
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

/// `$f::<0>(args)` … `$f::<5>(args)` in order: the row index known at
/// compile time, so the loops over the rod's nonzero columns have fixed
/// lengths and unroll (as loops over a runtime row they cost about twice
/// the instructions, most of them loop control).
macro_rules! each_of_six {
    ($f:ident($($arg:expr),*)) => {{
        $f::<0>($($arg),*);
        $f::<1>($($arg),*);
        $f::<2>($($arg),*);
        $f::<3>($($arg),*);
        $f::<4>($($arg),*);
        $f::<5>($($arg),*);
    }};
}

/// Columns `0..ROD_COLS[i]` of row `i` of a coupling block of the rod's
/// system can be nonzero, before and after [`solve_rod_blocks`] turns it
/// into `W_j = L_j⁻¹ U_j`: `U_j = [[P, 0], [Q, x I]]` in 3×3 blocks (a
/// joint's rows do not see the next stretch; a stretch sees the next one only
/// along its own axis), and `L_j⁻¹` is lower triangular, so `W_j = [[A, 0],
/// [B, C]]` with `C` lower triangular.
const ROD_COLS: [usize; 6] = [3, 3, 3, 4, 5, 6];

/// The rows of column `a` of `W_j` that can be nonzero start at
/// `ROD_ROWS[a]` (the transpose of [`ROD_COLS`]).
const ROD_ROWS: [usize; 6] = [0, 0, 0, 3, 4, 5];

/// One rod's system: diagonal blocks, coupling blocks and right sides, as
/// [`solve_block_tridiagonal`] takes them.
pub type RodSystem<'a> = (&'a mut [M6], &'a mut [M6], &'a mut [V6]);

/// [`solve_block_tridiagonal`] for the system of one rod, whose coupling
/// blocks have the zeros of `ROD_COLS`: the same operations in the same
/// order, leaving out only the products with those zeros (64 of the 216
/// multiply-adds of `D_j −= W_{j−1}ᵀ W_{j−1}`, which also needs only its
/// lower triangle, the one `cholesky` reads; about half those of `W_j`
/// and of the back substitution). The same solution, value for value (a
/// test holds it to the general solve); about 0.6 times its instructions.
pub fn solve_rod_blocks(d: &mut [M6], u: &mut [M6], r: &mut [V6]) -> bool {
    let [ok] = solve_rods([(d, u, r)]);
    ok
}

/// [`solve_rod_blocks`] of two rods, step for step side by side: each
/// rod's values are exactly those of its own solve, but the two chains of
/// dependent pivots (a square root and a division each, about a quarter of
/// the hair step's time at 300 strands) overlap. Rods with different
/// numbers of blocks are solved one after the other. Returns each rod's
/// [`solve_rod_blocks`] flag.
pub fn solve_rod_blocks_pair(a: RodSystem<'_>, b: RodSystem<'_>) -> [bool; 2] {
    let blocks = |s: &RodSystem<'_>| (s.0.len().min(s.2.len()), s.1.len());
    if blocks(&a) != blocks(&b) {
        let (da, ua, ra) = a;
        let (db, ub, rb) = b;
        return [solve_rod_blocks(da, ua, ra), solve_rod_blocks(db, ub, rb)];
    }
    solve_rods([a, b])
}

/// The solve of [`solve_rod_blocks`] for `N` rods with the same number of
/// blocks, each phase of a block (and each column of its factorisation)
/// taken for every rod in turn.
fn solve_rods<const N: usize>(mut rods: [RodSystem<'_>; N]) -> [bool; N] {
    debug_assert!(rods.iter().all(|(_, u, _)| u
        .iter()
        .all(|b| (0..6).all(|i| (ROD_COLS[i]..6).all(|c| b[i][c] == 0.0)))));
    let m = rods[0].0.len().min(rods[0].2.len());
    let mut ok = [true; N];
    for j in 0..m {
        if j > 0 {
            // D_j −= W_{j−1}ᵀ W_{j−1} (lower triangle), r_j −= W_{j−1}ᵀ y_{j−1}.
            for (d, u, r) in rods.iter_mut() {
                let (w, y) = (&u[j - 1], r[j - 1]);
                let (dj, rj) = (&mut d[j], &mut r[j]);
                each_of_six!(downdate_row(dj, rj, w, &y));
            }
        }
        each_of_six!(cholesky_columns(&mut rods, j, &mut ok));
        for (d, u, r) in rods.iter_mut() {
            let l = &d[j];
            forward_solve(l, &mut r[j]);
            if j + 1 < m {
                // W_j = L_j⁻¹ U_j, row by row.
                let uj = &mut u[j];
                each_of_six!(eliminate_row(uj, l));
            }
        }
    }
    for j in (0..m).rev() {
        for (d, u, r) in rods.iter_mut() {
            if j + 1 < m {
                let next = r[j + 1];
                let (rj, wj) = (&mut r[j], &u[j]);
                each_of_six!(back_substitute_row(rj, wj, &next));
            }
            back_solve(&d[j], &mut r[j]);
        }
    }
    ok
}

/// Column `J` of [`cholesky`] of block `j` of every rod.
#[inline(always)]
fn cholesky_columns<const J: usize>(rods: &mut [RodSystem<'_>], j: usize, ok: &mut [bool]) {
    for ((d, _, _), ok) in rods.iter_mut().zip(ok.iter_mut()) {
        *ok &= cholesky_column::<J>(&mut d[j]);
    }
}

/// Row `A` of `D_j −= Wᵀ W` (columns up to the diagonal) and of
/// `r_j −= Wᵀ y`, over the rows of `W`'s column `A` that can be nonzero.
#[inline(always)]
fn downdate_row<const A: usize>(dj: &mut M6, rj: &mut V6, w: &M6, y: &V6) {
    let rows = ROD_ROWS[A]..6;
    for b in 0..=A {
        let mut s = dj[A][b];
        for k in rows.clone() {
            s -= w[k][A] * w[k][b];
        }
        dj[A][b] = s;
    }
    let mut s = rj[A];
    for k in rows {
        s -= w[k][A] * y[k];
    }
    rj[A] = s;
}

/// Row `I` of `W_j = L_j⁻¹ U_j` in place (rows above it done).
#[inline(always)]
fn eliminate_row<const I: usize>(uj: &mut M6, l: &M6) {
    let mut row = uj[I];
    for k in 0..I {
        let lik = l[I][k];
        for c in 0..ROD_COLS[k] {
            row[c] -= lik * uj[k][c];
        }
    }
    for v in &mut row[..ROD_COLS[I]] {
        *v *= l[I][I];
    }
    uj[I] = row;
}

/// Row `A` of `y_j −= W_j x_{j+1}`.
#[inline(always)]
fn back_substitute_row<const A: usize>(rj: &mut V6, wj: &M6, next: &V6) {
    let mut s = 0.0;
    for k in 0..ROD_COLS[A] {
        s += wj[A][k] * next[k];
    }
    rj[A] -= s;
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

    /// A rod's system of `m` blocks: diagonally dominant symmetric blocks
    /// and couplings with the rod's zeros, `U = [[P, 0], [Q, x I]]` in 3×3
    /// blocks (built on its own, not from `ROD_COLS`).
    #[allow(clippy::needless_range_loop)] // a symmetric fill reads clearest by index
    fn rod_system(seed: u64, m: usize) -> (Vec<M6>, Vec<M6>, Vec<V6>) {
        let mut s = seed;
        let mut d = vec![[[0.0; 6]; 6]; m];
        let mut u = vec![[[0.0; 6]; 6]; m - 1];
        let mut r = vec![[0.0; 6]; m];
        for j in 0..m {
            for a in 0..6 {
                for b in 0..=a {
                    let v = rnd(&mut s);
                    d[j][a][b] = v;
                    d[j][b][a] = v;
                }
                d[j][a][a] += 12.0;
                r[j][a] = rnd(&mut s);
                if j + 1 < m {
                    for c in (0..3).chain((a >= 3).then_some(a)) {
                        u[j][a][c] = rnd(&mut s);
                    }
                }
            }
        }
        (d, u, r)
    }

    #[test]
    fn the_rod_solve_is_the_general_solve_value_for_value() {
        // Some rows left out as `iterate` leaves them (identity).
        let (mut d, mut u, mut r) = rod_system(11, 7);
        // Row 1 of block 2 left out.
        for c in 0..6 {
            d[2][1][c] = 0.0;
            d[2][c][1] = 0.0;
            u[2][1][c] = 0.0;
            u[1][c][1] = 0.0;
        }
        d[2][1][1] = 1.0;
        r[2][1] = 0.0;
        let (mut d2, mut u2, mut r2) = (d.clone(), u.clone(), r.clone());
        assert!(solve_block_tridiagonal(&mut d, &mut u, &mut r));
        assert!(solve_rod_blocks(&mut d2, &mut u2, &mut r2));
        assert_eq!(r, r2);
        assert!(r.iter().flatten().any(|v| v.abs() > 1e-3));
    }

    #[test]
    fn two_rods_side_by_side_are_each_rod_alone() {
        for (ma, mb) in [(9, 9), (9, 5)] {
            let (mut da, mut ua, mut ra) = rod_system(3, ma);
            let (mut db, mut ub, mut rb) = rod_system(5, mb);
            let (mut da1, mut ua1, mut ra1) = (da.clone(), ua.clone(), ra.clone());
            let (mut db1, mut ub1, mut rb1) = (db.clone(), ub.clone(), rb.clone());
            // A dropped pivot in the first rod only.
            for x in [&mut da, &mut da1] {
                x[4][2] = [0.0; 6];
                x[4][2][2] = -1.0;
            }
            let alone = [
                solve_rod_blocks(&mut da1, &mut ua1, &mut ra1),
                solve_rod_blocks(&mut db1, &mut ub1, &mut rb1),
            ];
            let pair =
                solve_rod_blocks_pair((&mut da, &mut ua, &mut ra), (&mut db, &mut ub, &mut rb));
            assert_eq!(pair, alone);
            assert_eq!(alone, [false, true]);
            assert_eq!((ra, rb), (ra1, rb1));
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
