//! Exact zero-order-hold discretization (docs/interface.md §2, steps 6–7).
//!
//! Each ccf16 block is discretized on its own: the blocks are small (≤ 13×13 with
//! the input column) and well scaled, while the dense 44-state matrix exponential
//! would only add work and mix the rounding of unrelated elements.

use nalgebra::{DMatrix, DVector, RowDVector};
use thiserror::Error;

use crate::model::element_name;
use crate::realization::{BlockStateSpace, DcGainError};

/// Why a discrete model could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DiscretizeError {
    /// The sampling interval is not a finite positive number.
    #[error("sampling interval h = {0} must be finite and > 0")]
    BadInterval(f64),
}

/// 1-norm of h·[[A, B], [0, 0]] up to which `zoh` calls `expm` directly.
pub const ZOH_DIRECT_NORM: f64 = 1.8446744073709552e19; // 2^64

/// Exact ZOH of ẋ = A x + B u over h: `expm(h·[[A, B], [0, 0]]) = [[Φ, Γ], [0, I]]`.
///
/// Returns (Φ, Γ). `a` must be square and `b` have as many rows as `a`.
///
/// Any finite h works: nalgebra's `exp` returns NaN once the 1-norm of its argument
/// passes about 1e50 (a plant stepped with h = 1e100 s), so beyond
/// [`ZOH_DIRECT_NORM`] the argument is scaled by 2⁻ᵏ (exact) and the exponential
/// squared back k times, `expm(2X) = expm(X)²`. Below it the result is unchanged.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    assert_eq!(a.ncols(), n, "zoh: A must be square");
    assert_eq!(b.nrows(), n, "zoh: B must have as many rows as A");
    // 1-norm of [[A, B], [0, 0]]; times h it is the norm of the expm argument.
    let norm = (0..n + m)
        .map(|j| {
            let col = if j < n { a.column(j) } else { b.column(j - n) };
            col.iter().map(|x| x.abs()).sum::<f64>()
        })
        .fold(0.0, f64::max);
    let log2_norm = norm.log2() + h.log2();
    let direct = ZOH_DIRECT_NORM.log2();
    // k squarings of expm(2⁻ᵏ·h·[[A, B], [0, 0]]); k = 0 is the plain expm. 2⁻ᵏ is
    // applied in two exact halves so that the factor never underflows and h·A never
    // overflows, even for h = f64::MAX.
    let (hs, k) = if log2_norm > direct {
        let k = (log2_norm - direct).ceil() as i32;
        (h * 2f64.powi(-(k / 2)) * 2f64.powi(-(k - k / 2)), k)
    } else {
        (h, 0)
    };
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * hs));
    big.view_mut((0, n), (n, m)).copy_from(&(b * hs));
    let mut e = big.exp();
    for _ in 0..k {
        e = &e * &e;
    }
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// [`zoh`] of a single-input block: (Φ, Γ) with Γ as a vector.
pub fn zoh_siso(a: &DMatrix<f64>, b: &DVector<f64>, h: f64) -> (DMatrix<f64>, DVector<f64>) {
    let bm = DMatrix::from_column_slice(b.len(), 1, b.as_slice());
    let (phi, gamma) = zoh(a, &bm, h);
    let gamma = DVector::from_column_slice(gamma.as_slice());
    (phi, gamma)
}

/// One discretized SISO block: x(k+1) = ad x(k) + bd v_input(k), y_output += c x(k).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteBlock {
    /// Output index i (0-based).
    pub output: usize,
    /// Input index j (0-based).
    pub input: usize,
    /// Φ = e^{A h}.
    pub ad: DMatrix<f64>,
    /// Γ = ∫₀ʰ e^{A s} ds · B.
    pub bd: DVector<f64>,
    /// Output row (unchanged by the ZOH).
    pub c: RowDVector<f64>,
}

/// The sampled model (Am, Bm, Cm) of docs/interface.md §2 step 7, with its blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteModel {
    /// Sampling interval [s].
    pub h: f64,
    /// Dense block-diagonal Am (n×n).
    pub am: DMatrix<f64>,
    /// Dense Bm (n×m): column j drives the blocks of input j.
    pub bm: DMatrix<f64>,
    /// Dense Cm (p×n).
    pub cm: DMatrix<f64>,
    /// The blocks in the order of the continuous model (G11, G12, G21, G22).
    pub blocks: Vec<DiscreteBlock>,
}

impl DiscreteModel {
    /// ZOH-discretizes every block of `model` with interval `h` (docs/interface.md §2 step 6) and
    /// stacks them (step 7).
    pub fn new(model: &BlockStateSpace, h: f64) -> Result<DiscreteModel, DiscretizeError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(DiscretizeError::BadInterval(h));
        }
        let blocks: Vec<DiscreteBlock> = model
            .blocks
            .iter()
            .map(|blk| {
                let (ad, bd) = zoh_siso(&blk.a, &blk.b, h);
                DiscreteBlock {
                    output: blk.output,
                    input: blk.input,
                    ad,
                    bd,
                    c: blk.c.clone(),
                }
            })
            .collect();
        let n: usize = blocks.iter().map(|b| b.ad.nrows()).sum();
        let (p, m) = (model.n_outputs, model.n_inputs);
        let mut am = DMatrix::zeros(n, n);
        let mut bm = DMatrix::zeros(n, m);
        let mut cm = DMatrix::zeros(p, n);
        let mut off = 0;
        for blk in &blocks {
            let k = blk.ad.nrows();
            am.view_mut((off, off), (k, k)).copy_from(&blk.ad);
            bm.view_mut((off, blk.input), (k, 1)).copy_from(&blk.bd);
            cm.view_mut((blk.output, off), (1, k)).copy_from(&blk.c);
            off += k;
        }
        Ok(DiscreteModel {
            h,
            am,
            bm,
            cm,
            blocks,
        })
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.am.nrows()
    }

    /// Number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.bm.ncols()
    }

    /// Number of outputs p.
    pub fn n_outputs(&self) -> usize {
        self.cm.nrows()
    }

    /// DC gain G(1) = Cm (I − Am)⁻¹ Bm (p×m).
    ///
    /// Computed block by block: Am is block diagonal, so this is the same number
    /// as the dense formula without solving the 44×44 system.
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, DcGainError> {
        let (p, m) = (self.n_outputs(), self.n_inputs());
        let mut g = DMatrix::zeros(p, m);
        for blk in &self.blocks {
            let k = blk.ad.nrows();
            let i_minus = DMatrix::identity(k, k) - &blk.ad;
            let x = i_minus.lu().solve(&blk.bd).ok_or_else(|| DcGainError {
                element: element_name(blk.output, blk.input, p, m),
                at: "z = 1",
            })?;
            g[(blk.output, blk.input)] += blk.c.dot(&x.transpose());
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TfModel;
    use crate::realization::ccf16;
    use nalgebra::Complex;

    type C = Complex<f64>;

    #[test]
    fn first_order_matches_closed_form() {
        // ẋ = −x/τ + u/τ: Φ = e^{−h/τ}, Γ = 1 − e^{−h/τ}.
        for (tau, h) in [(0.3, 0.05), (2.0, 0.01), (0.01, 0.05)] {
            let a = DMatrix::from_element(1, 1, -1.0 / tau);
            let b = DMatrix::from_element(1, 1, 1.0 / tau);
            let (phi, gamma) = zoh(&a, &b, h);
            let e = (-h / tau).exp();
            assert!((phi[(0, 0)] - e).abs() <= 1e-15, "{} vs {e}", phi[(0, 0)]);
            assert!((gamma[(0, 0)] - (1.0 - e)).abs() <= 1e-15);
        }
    }

    #[test]
    fn huge_intervals_reach_the_steady_state_without_nan() {
        // ẋ = −x/τ + u/τ: for h ≫ τ, Φ = 0 and Γ = 1 (the DC gain).
        let a = DMatrix::from_element(1, 1, -1.0 / 0.3);
        let b = DMatrix::from_element(1, 1, 1.0 / 0.3);
        for h in [1e3, 1e19, 1e20, 1e60, 1e100, 1e200, 1e300, f64::MAX] {
            let (phi, gamma) = zoh(&a, &b, h);
            assert_eq!(phi[(0, 0)], 0.0, "h = {h:e}");
            assert!(
                (gamma[(0, 0)] - 1.0).abs() <= 1e-12,
                "h = {h:e}: {}",
                gamma[(0, 0)]
            );
        }
        // Second order, lightly damped: Φ → 0, Γ → −A⁻¹B.
        let a = DMatrix::from_row_slice(2, 2, &[-0.4, -16.0, 16.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[16.0, 0.0]);
        let steady = -a.clone().lu().solve(&b).unwrap();
        for h in [1e30, 1e100, 1e300] {
            let (phi, gamma) = zoh(&a, &b, h);
            assert!(phi.amax() <= 1e-300, "h = {h:e}: {phi}");
            assert!((gamma - &steady).amax() <= 1e-9, "h = {h:e}");
        }
    }

    #[test]
    fn double_integrator_matches_closed_form() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let h = 0.05;
        let (phi, gamma) = zoh(&a, &b, h);
        let phi_exact = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
        assert!((phi - phi_exact).amax() <= 1e-15);
        assert!((gamma[(0, 0)] - h * h / 2.0).abs() <= 1e-15);
        assert!((gamma[(1, 0)] - h).abs() <= 1e-15);
    }

    #[test]
    fn bad_interval_is_rejected() {
        let ss = ccf16(&TfModel::arm()).unwrap();
        for h in [0.0, -0.05, f64::NAN, f64::INFINITY] {
            let e = DiscreteModel::new(&ss, h).unwrap_err();
            assert!(e.to_string().contains("must be finite and > 0"), "{e}");
        }
    }

    #[test]
    fn dense_matrices_stack_the_blocks() {
        let ss = ccf16(&TfModel::arm()).unwrap();
        let dm = DiscreteModel::new(&ss, 0.05).unwrap();
        assert_eq!((dm.n_states(), dm.n_inputs(), dm.n_outputs()), (44, 2, 2));
        let offs = [0, 12, 22, 32];
        for (blk, &o) in dm.blocks.iter().zip(&offs) {
            let k = blk.ad.nrows();
            assert_eq!(dm.am.view((o, o), (k, k)), blk.ad);
            assert_eq!(dm.bm.view((o, blk.input), (k, 1)), blk.bd);
            assert_eq!(dm.cm.view((blk.output, o), (1, k)), blk.c);
        }
        // The dense formula gives the same DC gain as the block-wise one.
        let eye = DMatrix::<f64>::identity(44, 44);
        let dense = &dm.cm * (eye - &dm.am).lu().solve(&dm.bm).unwrap();
        assert!((dense - dm.dc_gain().unwrap()).amax() <= 1e-12);
    }

    /// Roots of a real polynomial (descending coefficients) and its residue data,
    /// computed without the realization: companion eigenvalues of the frequency-
    /// scaled monic polynomial, refined by Newton steps on that polynomial.
    struct PartialFractions {
        poles: Vec<C>,
        residues: Vec<C>,
    }

    fn horner(c: &[f64], s: C) -> C {
        c.iter().fold(C::new(0.0, 0.0), |acc, &x| acc * s + x)
    }

    fn derivative(c: &[f64]) -> Vec<f64> {
        let n = c.len() - 1;
        c[..n]
            .iter()
            .enumerate()
            .map(|(k, &x)| x * (n - k) as f64)
            .collect()
    }

    fn partial_fractions(num: &[f64], den: &[f64]) -> PartialFractions {
        let n = den.len() - 1;
        // Scale s = w σ so that the monic coefficients are moderate; this is an
        // independent choice of the test (w = 10), not the realization's ω0.
        let w = 10.0f64;
        let lead = den[0] * w.powi(n as i32);
        let a: Vec<f64> = den
            .iter()
            .enumerate()
            .map(|(k, &x)| x * w.powi((n - k) as i32) / lead)
            .collect();
        let companion = DMatrix::from_fn(n, n, |r, c| {
            if r == 0 {
                -a[c + 1]
            } else if r == c + 1 {
                1.0
            } else {
                0.0
            }
        });
        let da = derivative(&a);
        let sigmas: Vec<C> = companion
            .complex_eigenvalues()
            .iter()
            .map(|&z| {
                let mut z = z;
                for _ in 0..4 {
                    let step = horner(&a, z) / horner(&da, z);
                    z -= step;
                }
                z
            })
            .collect();
        // Distinct poles, or the simple-pole residue formula does not apply.
        let mut min_gap = f64::INFINITY;
        for (k, p) in sigmas.iter().enumerate() {
            for q in &sigmas[k + 1..] {
                min_gap = min_gap.min((p - q).norm());
            }
        }
        assert!(min_gap > 1e-3, "poles too close: {min_gap}");
        let dden = derivative(den);
        let poles: Vec<C> = sigmas.iter().map(|&z| z * w).collect();
        let residues = poles
            .iter()
            .map(|&p| horner(num, p) / horner(&dden, p))
            .collect();
        PartialFractions { poles, residues }
    }

    #[test]
    fn step_responses_match_partial_fractions() {
        let model = TfModel::arm();
        let ss = ccf16(&model).unwrap();
        let h = 0.05;
        let dm = DiscreteModel::new(&ss, h).unwrap();
        let mut worst = 0.0f64;
        for blk in &dm.blocks {
            let tf = &model.elements[blk.output][blk.input];
            let pf = partial_fractions(&tf.num, &tf.den);
            assert!(pf.poles.iter().all(|p| p.re < 0.0), "stable element");
            let g0 = tf.num.last().unwrap() / tf.den.last().unwrap();
            let analytic = |t: f64| -> f64 {
                let sum: C = pf
                    .poles
                    .iter()
                    .zip(&pf.residues)
                    .map(|(&p, &r)| r / p * (p * t).exp())
                    .sum();
                g0 + sum.re
            };
            // Consistency of the residues themselves: y(0) = 0 for a strictly proper G.
            assert!(analytic(0.0).abs() <= 1e-9 * g0.abs().max(1e-3));

            let mut x = DVector::zeros(blk.ad.nrows());
            let mut sim = Vec::with_capacity(401);
            for _ in 0..=400 {
                sim.push(blk.c.dot(&x.transpose()));
                x = &blk.ad * &x + &blk.bd;
            }
            let exact: Vec<f64> = (0..=400).map(|k| analytic(k as f64 * h)).collect();
            // G12 and G21 have G(0) = 0 (numerators end in 0, 0): their step response
            // is a pure transient, so the scale is its peak instead of the final value.
            let peak = exact.iter().fold(0.0f64, |m, y| m.max(y.abs()));
            let scale = if g0 == 0.0 { peak } else { g0.abs() };
            let err = sim
                .iter()
                .zip(&exact)
                .fold(0.0f64, |m, (s, e)| m.max((s - e).abs()))
                / scale;
            eprintln!(
                "G{}{}: max |y_zoh − y_pf| / {scale:.3e} = {err:.3e}",
                blk.output + 1,
                blk.input + 1
            );
            // 1e-7 of the scale: the expm recursion and the residue sum each carry
            // rounding of ~1e-13 here (pole separation > 1e-3, Newton-refined poles),
            // far below it, while a wrong coefficient, a shifted sample or a wrong B/C
            // scaling shows up at 1e-3 or more.
            assert!(
                err <= 1e-7,
                "element {}{}: {err}",
                blk.output + 1,
                blk.input + 1
            );
            worst = worst.max(err);
        }
        eprintln!("worst step-response error {worst:.3e}");
    }

    #[test]
    fn discrete_dc_gain_equals_continuous() {
        let ss = ccf16(&TfModel::arm()).unwrap();
        let g0 = ss.dc_gain().unwrap();
        for h in [0.01, 0.05, 0.5] {
            let dm = DiscreteModel::new(&ss, h).unwrap();
            let g1 = dm.dc_gain().unwrap();
            let err = (&g1 - &g0).amax() / g0.amax();
            let cond = dm
                .blocks
                .iter()
                .map(|b| {
                    let sv =
                        (DMatrix::identity(b.ad.nrows(), b.ad.nrows()) - &b.ad).singular_values();
                    sv.max() / sv.min()
                })
                .fold(0.0f64, f64::max);
            eprintln!("h = {h}: |G(1) − G(0)|/|G(0)| = {err:.3e}, max cond(I − Φ) = {cond:.3e}");
            // Rounding in Φ, Γ (~1e-15 relative) is amplified at most by cond(I − Φ),
            // which stays below ~1e6 here (printed above), so the error bound is ~1e-10;
            // 1e-9 is that bound with margin (measured: ~1e-15).
            assert!(cond * f64::EPSILON < 1e-9);
            assert!(err <= 1e-9, "h = {h}: {err}");
        }
    }
}
