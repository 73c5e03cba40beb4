//! The `ccf16` state-space realization (docs/interface.md §2).
//!
//! Each element G_ij = b(s)/a(s) becomes its own controllable canonical block in a
//! frequency-scaled time unit (ω0 = 16 rad/s), so that the companion coefficients
//! stay O(1..100) instead of the ‖A‖ ≈ 1e13 of the unscaled form.

use nalgebra::{DMatrix, DVector, RowDVector};
use thiserror::Error;

use crate::model::{ModelError, TfModel, TransferFunction, element_name};

/// The frequency scale ω0 of the ccf16 realization (docs/interface.md §2 step 2).
///
/// A power of two, so that the scaling `a[i]·ω0^(n-i)` is exact in binary.
pub const OMEGA0: f64 = 16.0;

/// One SISO element as a continuous-time state-space block (ẋ = a x + b v, y = c x).
#[derive(Debug, Clone, PartialEq)]
pub struct SisoBlock {
    /// Output index i (0-based) of the element G_ij.
    pub output: usize,
    /// Input index j (0-based) of the element G_ij.
    pub input: usize,
    /// n×n state matrix.
    pub a: DMatrix<f64>,
    /// n input vector.
    pub b: DVector<f64>,
    /// 1×n output row.
    pub c: RowDVector<f64>,
}

/// A p×m transfer-function matrix as a set of per-element blocks (continuous time).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockStateSpace {
    /// Number of inputs m.
    pub n_inputs: usize,
    /// Number of outputs p.
    pub n_outputs: usize,
    /// The blocks, row-major over [output][input] (G11, G12, G21, G22 for 2×2).
    pub blocks: Vec<SisoBlock>,
}

/// The DC gain does not exist because an element has a pole at s = 0 (or z = 1).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{element}: the DC gain is not defined (pole at {at})")]
pub struct DcGainError {
    /// The element, e.g. `G12`.
    pub element: String,
    /// `s = 0` (continuous) or `z = 1` (discrete).
    pub at: &'static str,
}

/// The ccf16 realization of a whole model (docs/interface.md §2 steps 1–5, 7 ordering), ω0 = [`OMEGA0`].
pub fn ccf16(model: &TfModel) -> Result<BlockStateSpace, ModelError> {
    ccf_scaled(model, OMEGA0)
}

/// The frequency-scaled controllable canonical realization with scale `omega0`.
///
/// [`ccf16`] is this with `omega0 = 16`; other scales give the same input-output
/// behaviour in other coordinates (and only powers of two keep step 2 exact).
pub fn ccf_scaled(model: &TfModel, omega0: f64) -> Result<BlockStateSpace, ModelError> {
    model.validate()?;
    let (p, m) = (model.n_outputs(), model.n_inputs());
    let mut blocks = Vec::with_capacity(p * m);
    for (i, row) in model.elements.iter().enumerate() {
        for (j, tf) in row.iter().enumerate() {
            let (a, b, c) = ccf_block(tf, omega0);
            blocks.push(SisoBlock {
                output: i,
                input: j,
                a,
                b,
                c,
            });
        }
    }
    Ok(BlockStateSpace {
        n_inputs: m,
        n_outputs: p,
        blocks,
    })
}

/// One element as (A, B, C) = (ω0·A', ω0·e1, C') (docs/interface.md §2 steps 1–5).
///
/// Expects a checked element (`den[0] ≠ 0`, strictly proper, degree ≥ 1).
pub fn ccf_block(
    tf: &TransferFunction,
    omega0: f64,
) -> (DMatrix<f64>, DVector<f64>, RowDVector<f64>) {
    let n = tf.degree();
    let b = tf.padded_num(); // step 1
    // Step 2: a'[i] = a[i]·ω0^(n-i); powi of a power of two is exact.
    let scale = |k: usize, x: f64| x * omega0.powi((n - k) as i32);
    let a_s: Vec<f64> = tf
        .den
        .iter()
        .enumerate()
        .map(|(k, &x)| scale(k, x))
        .collect();
    let b_s: Vec<f64> = b.iter().enumerate().map(|(k, &x)| scale(k, x)).collect();
    // Step 3: normalise by a'[0].
    let lead = a_s[0];
    let a_n: Vec<f64> = a_s.iter().map(|&x| x / lead).collect();
    let b_n: Vec<f64> = b_s.iter().map(|&x| x / lead).collect();
    // Steps 4–5: companion block in scaled time, then A = ω0·A', B = ω0·e1.
    let mut a = DMatrix::zeros(n, n);
    for k in 0..n {
        a[(0, k)] = omega0 * -a_n[k + 1];
    }
    for k in 1..n {
        a[(k, k - 1)] = omega0;
    }
    let mut bv = DVector::zeros(n);
    bv[0] = omega0;
    let c = RowDVector::from_iterator(n, b_n[1..].iter().copied());
    (a, bv, c)
}

impl SisoBlock {
    /// Number of states of the block.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
}

impl BlockStateSpace {
    /// Total number of states (44 for the arm).
    pub fn n_states(&self) -> usize {
        self.blocks.iter().map(SisoBlock::n_states).sum()
    }

    /// Dense (A, B, C), block diagonal in the order of `blocks` (docs/interface.md §2 step 7).
    ///
    /// Column j of B drives the blocks with input j; row i of C holds the C rows of
    /// the blocks of output i.
    pub fn to_dense(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.n_states();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, self.n_inputs);
        let mut c = DMatrix::zeros(self.n_outputs, n);
        let mut off = 0;
        for blk in &self.blocks {
            let k = blk.n_states();
            a.view_mut((off, off), (k, k)).copy_from(&blk.a);
            b.view_mut((off, blk.input), (k, 1)).copy_from(&blk.b);
            c.view_mut((blk.output, off), (1, k)).copy_from(&blk.c);
            off += k;
        }
        (a, b, c)
    }

    /// The model with every element G_ij(s) replaced by G_ij(s/α): all poles and zeros
    /// multiplied by α, the DC gain kept (α > 1 a faster plant, α < 1 a slower one).
    ///
    /// On the realization: C (s/α·I − A)⁻¹ B = C (sI − αA)⁻¹ (αB), so each block becomes
    /// (αA, αB, C), an exact realization of the scaled element in the same coordinates
    /// (the ZOH of the scaled block stays exact). α = 1 returns an identical copy.
    pub fn frequency_scaled(&self, alpha: f64) -> BlockStateSpace {
        let mut scaled = self.clone();
        if alpha != 1.0 {
            for blk in &mut scaled.blocks {
                blk.a *= alpha;
                blk.b *= alpha;
            }
        }
        scaled
    }

    /// Continuous DC gain G(0) = −C A⁻¹ B (p×m), by an LU solve per block.
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, DcGainError> {
        let mut g = DMatrix::zeros(self.n_outputs, self.n_inputs);
        for blk in &self.blocks {
            let x = blk
                .a
                .clone()
                .lu()
                .solve(&blk.b)
                .ok_or_else(|| DcGainError {
                    element: element_name(blk.output, blk.input, self.n_outputs, self.n_inputs),
                    at: "s = 0",
                })?;
            g[(blk.output, blk.input)] -= blk.c.dot(&x.transpose());
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    /// G(s) of a block by a direct solve of (sI − A) x = B, for comparison.
    fn block_response(blk: &SisoBlock, s: Complex<f64>) -> Complex<f64> {
        let n = blk.n_states();
        let m = DMatrix::from_fn(n, n, |r, c| {
            let d = if r == c { s } else { Complex::new(0.0, 0.0) };
            d - Complex::new(blk.a[(r, c)], 0.0)
        });
        let rhs = blk.b.map(|x| Complex::new(x, 0.0));
        let x = m.lu().solve(&rhs).unwrap();
        (0..n).map(|k| x[k] * blk.c[k]).sum()
    }

    fn poly(coeffs: &[f64], s: Complex<f64>) -> Complex<f64> {
        coeffs
            .iter()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
    }

    #[test]
    fn arm_block_sizes_and_order() {
        let ss = ccf16(&TfModel::arm()).unwrap();
        let sizes: Vec<(usize, usize, usize)> = ss
            .blocks
            .iter()
            .map(|b| (b.output, b.input, b.n_states()))
            .collect();
        assert_eq!(sizes, [(0, 0, 12), (0, 1, 10), (1, 0, 10), (1, 1, 12)]);
        assert_eq!(ss.n_states(), 44);
    }

    #[test]
    fn scaling_arithmetic_is_the_spec_formula() {
        let m = TfModel::arm();
        let ss = ccf16(&m).unwrap();
        let tf = &m.elements[0][0];
        let blk = &ss.blocks[0];
        let n = 12;
        let lead = tf.den[0] * 16f64.powi(n);
        for k in 1..=n as usize {
            let expect = -(tf.den[k] * 16f64.powi(n - k as i32) / lead) * 16.0;
            assert_eq!(blk.a[(0, k - 1)].to_bits(), expect.to_bits());
        }
        let b = tf.padded_num();
        for (k, &bk) in b.iter().enumerate().skip(1) {
            let expect = bk * 16f64.powi(n - k as i32) / lead;
            assert_eq!(blk.c[k - 1].to_bits(), expect.to_bits());
        }
        assert_eq!(blk.b[0], 16.0);
        assert!(blk.b.iter().skip(1).all(|&x| x == 0.0));
        for r in 1..12 {
            for c in 0..12 {
                assert_eq!(blk.a[(r, c)], if c + 1 == r { 16.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn blocks_reproduce_the_transfer_functions() {
        let m = TfModel::arm();
        let ss = ccf16(&m).unwrap();
        for blk in &ss.blocks {
            let tf = &m.elements[blk.output][blk.input];
            for w in [0.1, 1.0, 7.0, 30.0, 200.0] {
                let s = Complex::new(0.0, w);
                let exact = poly(&tf.num, s) / poly(&tf.den, s);
                let got = block_response(blk, s);
                assert!(
                    (got - exact).norm() <= 1e-9 * exact.norm().max(1e-3),
                    "G{}{} at {w} rad/s: {got} vs {exact}",
                    blk.output + 1,
                    blk.input + 1
                );
            }
        }
    }

    #[test]
    fn dense_assembly_follows_step_7() {
        let ss = ccf16(&TfModel::arm()).unwrap();
        let (a, b, c) = ss.to_dense();
        assert_eq!((a.nrows(), b.ncols(), c.nrows()), (44, 2, 2));
        let offs = [0, 12, 22, 32];
        for (blk, &o) in ss.blocks.iter().zip(&offs) {
            let k = blk.n_states();
            assert_eq!(a.view((o, o), (k, k)), blk.a);
            assert_eq!(b.view((o, blk.input), (k, 1)), blk.b);
            assert!(b.view((o, 1 - blk.input), (k, 1)).iter().all(|&x| x == 0.0));
            assert_eq!(c.view((blk.output, o), (1, k)), blk.c);
            assert!(
                c.view((1 - blk.output, o), (1, k))
                    .iter()
                    .all(|&x| x == 0.0)
            );
        }
        // Nothing outside the diagonal blocks.
        let nnz_a = a.iter().filter(|&&x| x != 0.0).count();
        let nnz_blocks: usize = ss
            .blocks
            .iter()
            .map(|b| b.a.iter().filter(|&&x| x != 0.0).count())
            .sum();
        assert_eq!(nnz_a, nnz_blocks);
    }

    #[test]
    fn dc_gain_is_b_n_over_a_n() {
        let m = TfModel::arm();
        let g = ccf16(&m).unwrap().dc_gain().unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let tf = &m.elements[i][j];
                let exact = tf.num.last().unwrap() / tf.den.last().unwrap();
                assert!(
                    (g[(i, j)] - exact).abs() <= 1e-12,
                    "{} vs {exact}",
                    g[(i, j)]
                );
            }
        }
        // Off-diagonal numerators end in 0, 0: G12(0) = G21(0) = 0 up to LU rounding.
        assert!(g[(0, 1)].abs() <= 1e-15 && g[(1, 0)].abs() <= 1e-15);
    }

    #[test]
    fn integrator_has_no_dc_gain() {
        let text = "inputs = [\"u\"]\noutputs = [\"y\"]\n[G11]\nnum = [1]\nden = [1, 0]\n";
        let ss = ccf16(&TfModel::from_toml_str(text).unwrap()).unwrap();
        assert_eq!(
            ss.dc_gain().unwrap_err().to_string(),
            "G11: the DC gain is not defined (pole at s = 0)"
        );
    }
}
