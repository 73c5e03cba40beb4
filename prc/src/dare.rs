//! Discrete algebraic Riccati equation by the structure-preserving doubling algorithm
//! (SDA; Chu, Fan, Lin & Wang 2004), docs/interface.md §3.
//!
//! Control form, as used for an LQ gain:
//!   X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q.
//! The observer's filter form P = APAᵀ − APCᵀ(CPCᵀ + R)⁻¹CPAᵀ + Q is the same equation for
//! (Aᵀ, Cᵀ) — see [`solve_filter_dare`].
//!
//! Why doubling: it needs only LU / Cholesky solves (no eigen-decomposition of a 2n×2n
//! symplectic pencil, which nalgebra cannot do reliably for n ≈ 200), it converges
//! quadratically — the error after k steps is O(ρ^(2^k)) with ρ the closed-loop spectral
//! radius, so even ρ = 0.9999 takes only ~20 steps — and it does not need Q > 0
//! (the robust observer weighting of docs/interface.md §7 is zero on the plant states).
//!
//! With G = B R⁻¹ Bᵀ, the DARE reads X = Aᵀ X (I + G X)⁻¹ A + Q and SDA iterates
//!   A₀ = A, G₀ = G, H₀ = Q,
//!   W = I + G_k H_k,
//!   A_{k+1} = A_k W⁻¹ A_k,
//!   G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
//!   H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k,
//! with H_k → X. W⁻¹G_k and H_k W⁻¹ are symmetric in exact arithmetic; the iterates G, H
//! are symmetrized after every step so rounding cannot build up an antisymmetric part.
//! Doubling does not correct its own rounding errors; on badly conditioned problems the
//! result is polished by Newton steps whose Stein equations are solved by doubling too.
#![warn(missing_docs)]

use nalgebra::DMatrix;
use thiserror::Error;

/// Iteration limits and acceptance threshold of the doubling solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DareOptions {
    /// Maximum number of doubling steps (each doubles the horizon; 60 is far beyond need).
    pub max_iterations: usize,
    /// Converged when ‖H_{k+1} − H_k‖_F / ‖H_{k+1}‖_F ≤ this.
    pub tolerance: f64,
    /// Refuse the solution when the relative residual ‖X − RHS(X)‖_F/‖X‖_F exceeds this.
    pub max_residual: f64,
    /// Newton correction steps allowed when the doubling result's residual is > 1e-12.
    pub max_refinement_steps: usize,
}

impl Default for DareOptions {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            tolerance: 1e-14,
            max_residual: 1e-8,
            max_refinement_steps: 3,
        }
    }
}

/// Solution of the DARE.
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolution {
    /// The stabilizing solution X (symmetric, positive semidefinite).
    pub x: DMatrix<f64>,
    /// Doubling steps taken.
    pub iterations: usize,
    /// Relative residual ‖X − RHS(X)‖_F / ‖X‖_F.
    pub residual: f64,
    /// Newton correction steps applied after the doubling (0 when its residual was
    /// already ≤ 1e-12).
    pub refinement_steps: usize,
}

/// Why the DARE could not be solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DareError {
    /// Inconsistent matrix shapes.
    #[error("DARE dimension mismatch: A {a:?}, B {b:?}, Q {q:?}, R {r:?}")]
    Dimensions {
        /// shape of A
        a: (usize, usize),
        /// shape of B
        b: (usize, usize),
        /// shape of Q
        q: (usize, usize),
        /// shape of R
        r: (usize, usize),
    },
    /// R must be symmetric positive definite.
    #[error("DARE: R is not positive definite")]
    RNotPositiveDefinite,
    /// NaN or infinity in the data or in an iterate (a diverging iteration, e.g. an
    /// unstabilizable pair).
    #[error(
        "DARE: non-finite values after {iterations} doubling steps (is the pair stabilizable / detectable?)"
    )]
    NonFinite {
        /// steps taken
        iterations: usize,
    },
    /// I + G H became singular.
    #[error("DARE: I + G·H is singular at doubling step {iteration}")]
    Singular {
        /// step at which it happened
        iteration: usize,
    },
    /// The iteration limit was reached before the relative change fell below the tolerance.
    #[error(
        "DARE did not converge in {iterations} doubling steps (relative residual {residual:e})"
    )]
    NotConverged {
        /// steps taken
        iterations: usize,
        /// relative residual of the last iterate
        residual: f64,
    },
    /// The iteration stopped but the Riccati residual is too large to trust the solution.
    #[error(
        "DARE solution rejected: relative residual {residual:e} > {limit:e} after {iterations} doubling steps"
    )]
    ResidualTooLarge {
        /// steps taken
        iterations: usize,
        /// relative residual
        residual: f64,
        /// the accepted maximum
        limit: f64,
    },
}

fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Solves S·Y = RHS for symmetric positive definite S: Cholesky, falling back to LU when
/// rounding made S numerically indefinite.
fn spd_solve(s: &DMatrix<f64>, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if let Some(ch) = s.clone().cholesky() {
        return Some(ch.solve(rhs));
    }
    s.clone().lu().solve(rhs)
}

/// RHS(X) = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q of the control-form DARE.
pub fn riccati_rhs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let xa = x * a;
    let btxa = b.transpose() * &xa;
    let s = r + b.transpose() * x * b;
    let y = spd_solve(&s, &btxa)?;
    Some(a.transpose() * xa - btxa.transpose() * y + q)
}

/// Relative residual ‖X − RHS(X)‖_F / ‖X‖_F of the control-form DARE (absolute when
/// X = 0). Infinite when R + BᵀXB is singular.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    match riccati_rhs(a, b, q, r, x) {
        Some(rhs) => {
            let num = (x - rhs).norm();
            let den = x.norm();
            if den > 0.0 { num / den } else { num }
        }
        None => f64::INFINITY,
    }
}

/// Solves the control-form DARE with the default [`DareOptions`].
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DareSolution, DareError> {
    solve_dare_with(a, b, q, r, &DareOptions::default())
}

/// Solves the filter-form DARE P = APAᵀ − APCᵀ(CPCᵀ + R)⁻¹CPAᵀ + Q of a predictor
/// observer, i.e. the control form for the dual pair (Aᵀ, Cᵀ). The residual reported is that
/// of the filter equation (identical to the dual control equation).
pub fn solve_filter_dare(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &DareOptions,
) -> Result<DareSolution, DareError> {
    solve_dare_with(&a.transpose(), &c.transpose(), q, r, opts)
}

/// Solves the control-form DARE by structure-preserving doubling (see the module docs).
///
/// Stops when the relative change of H_k is ≤ `opts.tolerance`, or when it stagnates at
/// the rounding floor (below 1e-10 and no longer shrinking by half per step — quadratic
/// convergence would shrink it far more). If the residual is then above 1e-12, up to
/// `opts.max_refinement_steps` Newton correction steps are applied (kept only while they
/// reduce the residual). Finally the residual is checked against `opts.max_residual`.
pub fn solve_dare_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &DareOptions,
) -> Result<DareSolution, DareError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(DareError::Dimensions {
            a: a.shape(),
            b: b.shape(),
            q: q.shape(),
            r: r.shape(),
        });
    }
    if !(all_finite(a) && all_finite(b) && all_finite(q) && all_finite(r)) {
        return Err(DareError::NonFinite { iterations: 0 });
    }
    let mut rs = r.clone();
    symmetrize(&mut rs);
    let r_chol = rs
        .clone()
        .cholesky()
        .ok_or(DareError::RNotPositiveDefinite)?;
    // G₀ = B R⁻¹ Bᵀ.
    let mut g = b * r_chol.solve(&b.transpose());
    symmetrize(&mut g);
    let mut h = q.clone();
    symmetrize(&mut h);
    let mut ak = a.clone();
    let eye = DMatrix::<f64>::identity(n, n);

    let mut iterations = 0;
    let mut prev_change = f64::INFINITY;
    let mut converged = false;
    // [A_k, G_k] as one right-hand side block so one LU serves both solves.
    let mut rhs = DMatrix::<f64>::zeros(n, 2 * n);
    while iterations < opts.max_iterations {
        let w = &eye + &g * &h;
        let lu = w.lu();
        rhs.view_mut((0, 0), (n, n)).copy_from(&ak);
        rhs.view_mut((0, n), (n, n)).copy_from(&g);
        if !crate::triangular::lu_solve_mut(&lu, &mut rhs) {
            return Err(DareError::Singular {
                iteration: iterations + 1,
            });
        }
        let v1 = rhs.view((0, 0), (n, n)); // W⁻¹ A_k
        let v2 = rhs.view((0, n), (n, n)); // W⁻¹ G_k
        let a_next = &ak * v1;
        let mut g_next = &g + &ak * v2 * ak.transpose();
        let mut h_next = &h + ak.transpose() * (&h * v1);
        symmetrize(&mut g_next);
        symmetrize(&mut h_next);
        iterations += 1;
        if !(all_finite(&a_next) && all_finite(&g_next) && all_finite(&h_next)) {
            return Err(DareError::NonFinite { iterations });
        }
        let h_norm = h_next.norm();
        let diff = (&h_next - &h).norm();
        let change = if h_norm > 0.0 { diff / h_norm } else { diff };
        ak = a_next;
        g = g_next;
        h = h_next;
        if change <= opts.tolerance {
            converged = true;
            break;
        }
        if change <= 1e-10 && change > 0.5 * prev_change {
            // Rounding floor reached: further steps only reshuffle rounding errors.
            converged = true;
            break;
        }
        prev_change = change;
    }
    let mut residual = dare_residual(a, b, q, &rs, &h);
    if !converged {
        return Err(DareError::NotConverged {
            iterations,
            residual,
        });
    }
    // Doubling is not self-correcting: rounding in the early, growing iterates stays in
    // H. For badly conditioned problems (e.g. a companion internal model, ‖X‖ ≈ 1e10) a
    // Newton step in correction form removes it (typically 1e-7 → 1e-13).
    let mut refinement_steps = 0;
    while residual > REFINE_ABOVE && refinement_steps < opts.max_refinement_steps {
        match newton_correction(a, b, q, &rs, &h) {
            Some(x_new) => {
                let res_new = dare_residual(a, b, q, &rs, &x_new);
                if res_new < residual {
                    h = x_new;
                    residual = res_new;
                    refinement_steps += 1;
                } else {
                    break;
                }
            }
            None => break,
        }
    }
    // NaN residual must be rejected too, hence not `residual > max`.
    if residual.is_nan() || residual > opts.max_residual {
        return Err(DareError::ResidualTooLarge {
            iterations,
            residual,
            limit: opts.max_residual,
        });
    }
    Ok(DareSolution {
        x: h,
        iterations,
        residual,
        refinement_steps,
    })
}

/// Residual below which the doubling result is accepted without Newton refinement.
const REFINE_ABOVE: f64 = 1e-12;

/// One Newton (Hewer) step on the DARE in correction form: with K = (R + BᵀXB)⁻¹BᵀXA and
/// Acl = A − BK, the step Δ solves the Stein equation Δ = AclᵀΔAcl + (RHS(X) − X), solved
/// by Smith's doubling Δ ← Δ + ĀᵀΔĀ, Ā ← Ā² (again only products, no eigenvalues).
/// `None` if Acl is not stable enough for the doubling to converge.
fn newton_correction(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let rhs = riccati_rhs(a, b, q, r, x)?;
    let mut delta = rhs - x;
    symmetrize(&mut delta);
    let k = lq_gain(a, b, r, x)?;
    let mut acl = a - b * k;
    for _ in 0..64 {
        let next = &delta + acl.transpose() * &delta * &acl;
        acl = &acl * &acl;
        let change = (&next - &delta).norm();
        delta = next;
        symmetrize(&mut delta);
        if !all_finite(&delta) || !all_finite(&acl) {
            return None;
        }
        if change <= 1e-17 * delta.norm() || acl.norm() < 1e-18 {
            return Some(x + delta);
        }
    }
    None
}

/// The LQ gain K = (R + BᵀXB)⁻¹ BᵀXA of the control-form DARE solution X (u = −K x).
pub fn lq_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let s = r + b.transpose() * x * b;
    spd_solve(&s, &(b.transpose() * x * a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::augmented::AugmentedModel;
    use crate::internal_model::{InternalModel, InternalModelForm};

    fn scalar(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    /// b²x² + (r − qb² − a²r)x − qr = 0, positive root.
    fn scalar_closed_form(a: f64, b: f64, q: f64, r: f64) -> f64 {
        let p = r - q * b * b - a * a * r;
        (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b)
    }

    #[test]
    fn scalar_matches_closed_form() {
        for &(a, b, q, r) in &[
            (0.5, 1.0, 1.0, 1.0),
            (1.2, 0.5, 2.0, 0.3),
            (1.0, 1.0, 1.0, 1e4),
            (-3.0, 0.1, 1e-3, 10.0),
        ] {
            let sol = solve_dare(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
            let x = scalar_closed_form(a, b, q, r);
            assert!(
                (sol.x[(0, 0)] - x).abs() <= 1e-12 * x,
                "a={a} b={b}: {} vs {x}",
                sol.x[(0, 0)]
            );
            assert!(sol.residual <= 1e-13);
        }
    }

    /// A small deterministic test system: 3 states (one unstable), 2 inputs.
    fn small_system() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(3, 3, &[1.05, 0.2, 0.0, -0.1, 0.7, 0.3, 0.0, 0.25, 0.5]);
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.2, 0.5, 0.0, 1.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 0.5]);
        let r = DMatrix::from_row_slice(2, 2, &[1.0, 0.2, 0.2, 0.5]);
        (a, b, q, r)
    }

    #[test]
    fn matches_brute_force_fixed_point() {
        let (a, b, q, r) = small_system();
        let sol = solve_dare(&a, &b, &q, &r).unwrap();
        // Riccati difference recursion X ← RHS(X) from X = Q converges (linearly) to the
        // stabilizing solution; run it to its fixed point.
        let mut x = q.clone();
        for _ in 0..5000 {
            x = riccati_rhs(&a, &b, &q, &r, &x).unwrap();
        }
        let rel = (&sol.x - &x).norm() / x.norm();
        assert!(rel < 1e-12, "SDA vs fixed point: {rel:e}");
        // Closed loop A − BK is stable.
        let k = lq_gain(&a, &b, &r, &sol.x).unwrap();
        let rho = (&a - &b * k)
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        assert!(rho < 1.0);
    }

    #[test]
    fn singular_q_on_stable_states() {
        // Q weights only the marginally stable mode; the stable mode is detectable anyway.
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.3, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let sol = solve_dare(&a, &b, &q, &scalar(1.0)).unwrap();
        assert!(sol.residual <= 1e-12);
        let mut x = q.clone();
        for _ in 0..2000 {
            x = riccati_rhs(&a, &b, &q, &scalar(1.0), &x).unwrap();
        }
        assert!((&sol.x - x).norm() < 1e-12);
        // Q = 0 and stable A: X = 0.
        let a0 = DMatrix::from_row_slice(2, 2, &[0.5, 0.3, 0.0, 0.2]);
        let sol = solve_dare(&a0, &b, &DMatrix::zeros(2, 2), &scalar(1.0)).unwrap();
        assert_eq!(sol.x.norm(), 0.0);
    }

    #[test]
    fn filter_form_on_augmented_system() {
        // A stable 6-state 2×2 plant with an internal model for K = 2 harmonics of 400
        // samples: the observer DARE has 10 marginally stable modes and R = 1e4·I.
        let am = DMatrix::from_fn(6, 6, |i, j| {
            let v = ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5;
            if i == j {
                0.6 + 0.05 * i as f64
            } else {
                0.08 * v
            }
        });
        let bm = DMatrix::from_fn(6, 2, |i, j| if i % 2 == j { 1.0 } else { 0.1 });
        let cm = DMatrix::from_fn(2, 6, |i, j| if j % 2 == i { 0.5 } else { 0.05 * j as f64 });
        let im = InternalModel::new(InternalModelForm::Companion, 2, 400, 2).unwrap();
        let aug = AugmentedModel::new(&am, &bm, &cm, &im).unwrap();
        let nz = aug.nz();
        let q = DMatrix::identity(nz, nz);
        let r = DMatrix::identity(2, 2) * 1e4;
        let sol = solve_filter_dare(&aug.ao, &aug.co, &q, &r, &DareOptions::default()).unwrap();
        assert!(sol.residual <= 1e-8, "residual {:e}", sol.residual);
        // The filter equation itself holds.
        let p = &sol.x;
        let s = &aug.co * p * aug.co.transpose() + &r;
        let apc = &aug.ao * p * aug.co.transpose();
        let rhs = &aug.ao * p * aug.ao.transpose()
            - &apc * s.clone().cholesky().unwrap().solve(&apc.transpose())
            + &q;
        assert!((p - rhs).norm() / p.norm() <= 1e-8);
    }

    #[test]
    fn errors_instead_of_garbage() {
        // Unstabilizable: an unstable mode the input cannot reach. The doubling iterates
        // blow up; the solver reports it.
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let err = solve_dare(&a, &b, &q, &scalar(1.0)).unwrap_err();
        assert!(
            matches!(
                err,
                DareError::NonFinite { .. } | DareError::NotConverged { .. }
            ),
            "{err:?}"
        );
        // Iteration limit.
        let opts = DareOptions {
            max_iterations: 2,
            ..DareOptions::default()
        };
        let err = solve_dare_with(
            &scalar(0.9999),
            &scalar(0.01),
            &scalar(1.0),
            &scalar(1e4),
            &opts,
        )
        .unwrap_err();
        match err {
            DareError::NotConverged {
                iterations,
                residual,
            } => {
                assert_eq!(iterations, 2);
                assert!(residual > 1e-8);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            solve_dare(&scalar(0.5), &scalar(1.0), &scalar(1.0), &scalar(-1.0)),
            Err(DareError::RNotPositiveDefinite)
        ));
        assert!(matches!(
            solve_dare(&scalar(f64::NAN), &scalar(1.0), &scalar(1.0), &scalar(1.0)),
            Err(DareError::NonFinite { .. })
        ));
    }
}
