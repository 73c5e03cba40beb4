//! The periodic steady state of a linear loop driven by an N-periodic input, from the
//! lifted one-period map.
//!
//! A loop x(k+1) = A x(k) + b(k) with b(k + N) = b(k) satisfies, over one period,
//!
//!   x(k+N) = Φ_N x(k) + w,  Φ_N = A^N,  w = Σ_{j=0}^{N−1} A^{N−1−j} b(j)
//!
//! (w is the state after one period from x(0) = 0). Its periodic solution is the unique
//! x(0) with x(N) = x(0), i.e. (I − Φ_N) x(0) = w, which exists exactly when no eigenvalue
//! λ of A has λ^N = 1; it is the state the loop converges to when A is asymptotically
//! stable (ρ(A) < 1). Φ_N is computed by binary powering (⌈log2 N⌉ squarings plus one
//! product per set bit of N: 10 products for N = 400 instead of 400), and the system is
//! solved by LU with its reciprocal condition number (relative to the data) reported, so that a
//! (nearly) singular I − Φ_N is refused instead of returning garbage.
//!
//! The controller's periodic start (`start_periodic`) uses this on the two diagonal blocks
//! of the nominal loop (see `controller::start`).
#![warn(missing_docs)]

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Smallest reciprocal condition number of I − Φ_N ([`LiftedSolution::rcond`]) that is
/// accepted: below it the periodic solution would carry less than about 6 correct digits.
pub const MIN_RCOND: f64 = 1e-10;

/// Why the periodic solution was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PeriodicError {
    /// I − Φ_N is singular to working precision.
    #[error(
        "I - Phi_N is singular to working precision (reciprocal condition number {rcond:.1e} < {MIN_RCOND:.0e}): an eigenvalue of the one-period map is (close to) 1, i.e. the loop has an undamped mode at a harmonic of the period"
    )]
    Singular {
        /// 1/((1 + ‖Φ_N‖₁) ‖(I − Φ_N)⁻¹‖₁), or 0 when the LU factorization broke down.
        rcond: f64,
    },
    /// Φ_N or w holds NaN or infinity (a loop that blows up within one period).
    #[error(
        "the one-period map is not finite (the loop grows beyond floating point within one period)"
    )]
    NonFinite,
}

/// A^p by binary powering (p = 0 gives I).
pub fn matrix_power(a: &DMatrix<f64>, p: usize) -> DMatrix<f64> {
    let n = a.nrows();
    assert_eq!(a.ncols(), n, "matrix_power: A must be square");
    let mut result: Option<DMatrix<f64>> = None;
    let mut base = a.clone();
    let mut p = p;
    while p > 0 {
        if p & 1 == 1 {
            result = Some(match result {
                None => base.clone(),
                Some(r) => &r * &base,
            });
        }
        p >>= 1;
        if p > 0 {
            base = &base * &base;
        }
    }
    result.unwrap_or_else(|| DMatrix::identity(n, n))
}

fn norm_1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The periodic solution x(0) of (I − Φ_N) x(0) = w and the reciprocal condition number
/// of I − Φ_N relative to its data, 1/((1 + ‖Φ_N‖₁) ‖(I − Φ_N)⁻¹‖₁) (from the explicit
/// inverse): the relative distance to the nearest singular I − Φ_N, so that rounding in
/// Φ_N of order ε‖Φ_N‖ changes x(0) by about ε/rcond relative.
#[derive(Debug, Clone, PartialEq)]
pub struct LiftedSolution {
    /// x(0), the state at the start of a period on the periodic orbit.
    pub x: DVector<f64>,
    /// 1/((1 + ‖Φ_N‖₁) ‖(I − Φ_N)⁻¹‖₁).
    pub rcond: f64,
}

/// Solves (I − Φ_N) x = w (module docs); refuses a system with reciprocal condition number
/// below [`MIN_RCOND`].
pub fn solve_lifted(
    phi_n: &DMatrix<f64>,
    w: &DVector<f64>,
) -> Result<LiftedSolution, PeriodicError> {
    let n = phi_n.nrows();
    assert_eq!(phi_n.ncols(), n, "solve_lifted: Phi_N must be square");
    assert_eq!(
        w.len(),
        n,
        "solve_lifted: w must have as many rows as Phi_N"
    );
    if phi_n.iter().chain(w.iter()).any(|v| !v.is_finite()) {
        return Err(PeriodicError::NonFinite);
    }
    let m = DMatrix::identity(n, n) - phi_n;
    // Relative to the data I and Φ_N, not to I − Φ_N itself: a tiny I − Φ_N (Φ_N ≈ I) is
    // singular to working precision even when it is well conditioned on its own scale.
    let norm = 1.0 + norm_1(phi_n);
    let lu = m.lu();
    let Some(inv) = lu.try_inverse() else {
        return Err(PeriodicError::Singular { rcond: 0.0 });
    };
    let rcond = 1.0 / (norm * norm_1(&inv));
    if rcond.is_nan() || rcond < MIN_RCOND {
        return Err(PeriodicError::Singular {
            rcond: if rcond.is_finite() { rcond } else { 0.0 },
        });
    }
    let x = lu.solve(w).ok_or(PeriodicError::Singular { rcond: 0.0 })?;
    Ok(LiftedSolution { x, rcond })
}

/// The periodic solution of x(k+1) = A x(k) + b(k) for the N = `b.len()` inputs b(0..N)
/// of one period, computed directly (w by N steps, Φ_N = A^N): for tests and small
/// systems.
pub fn periodic_state(
    a: &DMatrix<f64>,
    b: &[DVector<f64>],
) -> Result<LiftedSolution, PeriodicError> {
    let n = a.nrows();
    let mut w = DVector::zeros(n);
    for bj in b {
        w = a * &w + bj;
    }
    solve_lifted(&matrix_power(a, b.len()), &w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_match_repeated_products() {
        let a = DMatrix::from_row_slice(3, 3, &[0.5, 0.1, 0.0, -0.2, 0.9, 0.3, 0.0, 0.1, -0.7]);
        let mut direct = DMatrix::identity(3, 3);
        for p in 0..40 {
            let fast = matrix_power(&a, p);
            assert!(
                (&fast - &direct).norm() <= 1e-14 * (1.0 + direct.norm()),
                "p = {p}"
            );
            direct = &direct * &a;
        }
    }

    #[test]
    fn periodic_solution_of_a_scalar_loop_is_the_closed_form() {
        // x(k+1) = a x(k) + cos(2πk/N): x(0) = Σ_j a^(N−1−j) cos(2πj/N) / (1 − a^N).
        let (alpha, n) = (0.97, 25usize);
        let b: Vec<DVector<f64>> = (0..n)
            .map(|j| {
                DVector::from_element(1, (2.0 * std::f64::consts::PI * j as f64 / n as f64).cos())
            })
            .collect();
        let sol = periodic_state(&DMatrix::from_element(1, 1, alpha), &b).unwrap();
        let w: f64 = (0..n)
            .map(|j| alpha.powi((n - 1 - j) as i32) * b[j][0])
            .sum();
        let exact = w / (1.0 - alpha.powi(n as i32));
        assert!((sol.x[0] - exact).abs() <= 1e-13 * exact.abs().max(1.0));
        // And it is periodic: N steps from x(0) return to x(0).
        let mut x = sol.x[0];
        for bj in &b {
            x = alpha * x + bj[0];
        }
        assert!((x - sol.x[0]).abs() <= 1e-12);
    }

    #[test]
    fn a_mode_at_a_harmonic_is_refused() {
        // A rotation by 2π/N: Φ_N = I, so I − Φ_N = 0.
        let n = 16usize;
        let (s, c) = (2.0 * std::f64::consts::PI / n as f64).sin_cos();
        let a = DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
        let b = vec![DVector::from_vec(vec![1.0, 0.0]); n];
        let err = periodic_state(&a, &b).unwrap_err();
        assert!(matches!(err, PeriodicError::Singular { .. }), "{err}");
        // An unstable loop without such a mode still has a (repelling) periodic solution.
        let sol = periodic_state(
            &DMatrix::from_element(1, 1, 1.5),
            &b[..3]
                .iter()
                .map(|v| v.rows(0, 1).into_owned())
                .collect::<Vec<_>>(),
        )
        .unwrap();
        assert!((sol.x[0] - (1.5f64.powi(2) + 1.5 + 1.0) / (1.0 - 1.5f64.powi(3))).abs() < 1e-12);
    }
}
