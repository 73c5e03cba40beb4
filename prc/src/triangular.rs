//! `LU::solve_mut` for many right-hand sides, as the Riccati doubling needs it (one
//! solve with 2n columns per step), with the right-hand sides as rows.
//!
//! nalgebra solves column by column through a strided `axpy` of average length n/2,
//! which does not vectorize. Here the right-hand sides are transposed so that each row
//! of B is contiguous: eliminating with pivot i updates row j as a whole,
//! `row_j ← (−row_i)·m_ji + row_j`, a long vector operation (SSE2, or AVX inside
//! [`crate::simd::wide`]). Every entry still goes through exactly the operations of
//! nalgebra 0.35's `solve_lower_triangular_with_diag_mut(b, 1)` followed by
//! `solve_upper_triangular_mut` — one rounded product and one rounded sum per pivot, the
//! pivots in the same order, the division by the diagonal at the same point — so the
//! result is bit-identical to `lu.solve_mut(b)` (checked below on random systems).

use nalgebra::{DMatrix, Dyn, LU};

/// Solves `A X = B` in place (`b` holds B on entry, X on return) from the LU
/// factorization of A; `false` if U has a zero on its diagonal (as `LU::solve_mut`;
/// `b` is then unspecified).
pub(crate) fn lu_solve_mut(lu: &LU<f64, Dyn, Dyn>, b: &mut DMatrix<f64>) -> bool {
    let m = lu.lu_internal();
    let n = m.nrows();
    assert!(
        m.is_square() && b.nrows() == n,
        "LU solve dimension mismatch"
    );
    lu.p().permute_rows(b);
    // Column i of `t` is row i of B: contiguous, `cols` long.
    let mut t = b.transpose();
    let cols = b.ncols();
    let ok = crate::simd::wide(
        #[inline(always)]
        || eliminate(m.as_slice(), n, t.as_mut_slice(), cols),
    );
    b.tr_copy_from(&t);
    ok
}

/// Forward then back substitution on the rows `t` (n rows of `cols` values, row i at
/// `t[i·cols..]`) with the packed LU factors `m` (n × n, column-major: unit lower
/// triangle below the diagonal, U on and above it).
#[inline(always)]
fn eliminate(m: &[f64], n: usize, t: &mut [f64], cols: usize) -> bool {
    if cols == 0 {
        return true;
    }
    // L: nalgebra divides each coefficient by the unit diagonal, c / 1 = c exactly.
    for i in 0..n.saturating_sub(1) {
        let (done, rest) = t.split_at_mut((i + 1) * cols);
        let pivot = &done[i * cols..];
        for (j, row) in rest.chunks_exact_mut(cols).enumerate() {
            axpy_neg(row, pivot, m[i * n + i + 1 + j]);
        }
    }
    // U, from the last row up.
    for i in (0..n).rev() {
        let d = m[i * n + i];
        if d == 0.0 {
            return false;
        }
        let (above, rest) = t.split_at_mut(i * cols);
        let pivot = &mut rest[..cols];
        for c in pivot.iter_mut() {
            *c /= d;
        }
        for (j, row) in above.chunks_exact_mut(cols).enumerate() {
            axpy_neg(row, pivot, m[i * n + j]);
        }
    }
    true
}

/// `y_k ← (−c_k)·s + y_k`: nalgebra's `axpy(−c_k, x, 1)` entry for entry (a·x·1 + 1·y,
/// the factors 1 exact), with the pivot row's coefficients `c` and the factor entry `s`.
#[inline(always)]
fn axpy_neg(y: &mut [f64], c: &[f64], s: f64) {
    for (yk, &ck) in y.iter_mut().zip(c) {
        *yk += -ck * s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_nalgebra_lu_solve_bit_for_bit() {
        let mut rnd = crate::test_rng::uniform(0x2545_f491_4f6c_dd1du64);
        for n in [1, 2, 3, 7, 16, 54, 61] {
            // Entries over four decades (so the roundings differ between orders), with a
            // weighted diagonal so the systems are solvable.
            let a = DMatrix::from_fn(n, n, |i, j| {
                rnd() * 10f64.powi((i % 5) as i32) + if i == j { 3.0 } else { 0.0 }
            });
            let lu = a.clone().lu();
            for cols in [1, 2 * n, 2 * n + 3] {
                let b = DMatrix::from_fn(n, cols, |_, _| rnd() * 1e3);
                let mut expect = b.clone();
                assert!(lu.solve_mut(&mut expect));
                let mut got = b.clone();
                assert!(lu_solve_mut(&lu, &mut got));
                for (k, (x, y)) in got.iter().zip(expect.iter()).enumerate() {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "n = {n}, cols = {cols}, entry {k}"
                    );
                }
            }
        }
        // A singular U is reported as nalgebra reports it.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let mut b = DMatrix::from_element(2, 3, 1.0);
        let mut nb = b.clone();
        assert_eq!(
            lu_solve_mut(&a.clone().lu(), &mut b),
            a.lu().solve_mut(&mut nb)
        );
    }
}
