//! The receding-horizon predictive controller of paper eqs. 14–18 on (Am, Bm).
//!
//! With ũ = u + µ the plant is xm(k+1) = Am xm(k) + Bm ũ(k) (eq. 14). The future moves
//! are parameterized by Ũ (eq. 16: Nc pulses, ũ = 0 after Nc samples), the predicted
//! states are X = Fx xm(k) + Φ Ũ, and J = XᵀQ̄X + ŨᵀR̄Ũ with Q̄ = blockdiag(Q), Q = CmᵀCm,
//! R̄ = rc·I (eq. 17) is minimized by Ũ = −(ΦᵀQ̄Φ + R̄)⁻¹ ΦᵀQ̄Fx xm(k) (eq. 18).
//! Only the first move is applied: ũ(k) = −K xm(k), K = the first m rows of
//! (ΦᵀQ̄Φ + R̄)⁻¹ ΦᵀQ̄Fx.
//!
//! Φ is built from an input basis: the future input u(k+j) = L(j) η is a linear map of the
//! parameter vector η, and block row i of Φ (the state at k+i) is
//! Σ_{j<i} Am^{i−1−j} Bm L(j) = Am·Φ_{i−1} + Bm L(i−1). For the pulse basis of eq. 16,
//! L(j) = [0 … I … 0] (I in block j) for j < Nc and 0 afterwards, so Φ is exactly the
//! lower block-triangular matrix of eq. 16. The Laguerre basis of Wang (2009), which the
//! paper refers to in sec. 3, is another L(j) ([`InputBasis::Laguerre`]).
#![warn(missing_docs)]

use nalgebra::DMatrix;
use thiserror::Error;

/// Parameterization of the future control trajectory ũ(k), ũ(k+1), … (sec. 3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum InputBasis {
    /// Eq. 16: Nc pulses, Ũ = [ũ(k); …; ũ(k+Nc−1)], ũ = 0 from k+Nc on.
    #[default]
    Pulse,
    /// Discrete Laguerre functions (Wang 2009, ch. 3; paper sec. 3): per input `terms`
    /// functions l_1 … l_N with pole `a` ∈ [0, 1), L(j+1) = Al L(j),
    /// L(0) = √β [1, −a, a², …, (−a)^{N−1}]ᵀ, β = 1 − a², Al lower triangular with a on the
    /// diagonal and (−a)^{i−j−1} β below it. The trajectory decays like a^j and spans the
    /// whole prediction horizon; `a = 0` gives exactly the pulse basis with Nc = N.
    ///
    /// The decision vector is not the Laguerre coefficient vector η itself but ζ with
    /// η = T ζ, T chosen so that the first m entries of ζ are the first move ũ(k) (an
    /// invertible change of variables: the optimal trajectory is the same). The first-move
    /// limits and the condensed QP of sec. 3.1 therefore apply unchanged. The input weight
    /// is Wang's R̄ = rc·I on η, i.e. rc·TᵀT on ζ, which by the orthonormality of the
    /// Laguerre functions is rc·Σ_{j≥0} |ũ(k+j)|².
    Laguerre {
        /// Pole a ∈ [0, 1) (`laguerre_a`).
        a: f64,
        /// Number N ≥ 1 of functions per input (`laguerre_n`).
        terms: usize,
    },
}

/// l_t(j), t = 0..n, of the discrete Laguerre functions with pole `a` at sample `j`
/// (Wang 2009, eq. 3.7–3.9: L(j+1) = Al L(j)).
pub fn laguerre_functions(a: f64, n: usize, j: usize) -> Vec<f64> {
    let beta = 1.0 - a * a;
    let mut l: Vec<f64> = (0..n).map(|t| beta.sqrt() * (-a).powi(t as i32)).collect();
    for _ in 0..j {
        // (Al L)_i = a l_i + Σ_{k<i} (−a)^{i−k−1} β l_k.
        let mut next = vec![0.0; n];
        for i in 0..n {
            let mut acc = a * l[i];
            let mut w = beta;
            for k in (0..i).rev() {
                acc += w * l[k];
                w *= -a;
            }
            next[i] = acc;
        }
        l = next;
    }
    l
}

impl InputBasis {
    /// Number of parameters for `m` inputs and control horizon `nc`.
    pub fn n_params(&self, m: usize, nc: usize) -> usize {
        match self {
            InputBasis::Pulse => m * nc,
            InputBasis::Laguerre { terms, .. } => m * terms,
        }
    }

    /// The per-input change of variables η = T ζ of the Laguerre basis (N × N):
    /// η_0 = ζ_0/√β − Σ_{t≥1} (−a)^t ζ_t, η_t = ζ_t (t ≥ 1), so that L(0)ᵀη = ζ_0.
    fn laguerre_t(a: f64, n: usize) -> DMatrix<f64> {
        let mut t = DMatrix::identity(n, n);
        t[(0, 0)] = 1.0 / (1.0 - a * a).sqrt();
        for k in 1..n {
            t[(0, k)] = -(-a).powi(k as i32);
        }
        t
    }

    /// L(j), the m × n_params map from the parameters to the input at k + j. Parameters
    /// are ordered by move (pulse) or by function (Laguerre), each block over the inputs.
    pub fn input_map(&self, j: usize, m: usize, nc: usize) -> DMatrix<f64> {
        let mut l = DMatrix::zeros(m, self.n_params(m, nc));
        match *self {
            InputBasis::Pulse => {
                if j < nc {
                    for i in 0..m {
                        l[(i, j * m + i)] = 1.0;
                    }
                }
            }
            InputBasis::Laguerre { a, terms } => {
                // u_i(k+j) = Σ_t l_t(j) η_{t,i} = Σ_t (lᵀT)_t ζ_{t,i}.
                let lj = laguerre_functions(a, terms, j);
                let t = Self::laguerre_t(a, terms);
                for c in 0..terms {
                    let mut v = 0.0;
                    for r in 0..terms {
                        v += lj[r] * t[(r, c)];
                    }
                    for i in 0..m {
                        l[(i, c * m + i)] = v;
                    }
                }
            }
        }
        l
    }

    /// W in the input weight R̄ = rc·W of the cost (eq. 17): I for the pulse basis, TᵀT ⊗ I_m
    /// for the Laguerre basis (rc·ηᵀη in Wang's coefficients).
    pub fn parameter_weight(&self, m: usize, nc: usize) -> DMatrix<f64> {
        match *self {
            InputBasis::Pulse => DMatrix::identity(m * nc, m * nc),
            InputBasis::Laguerre { a, terms } => {
                let t = Self::laguerre_t(a, terms);
                let w = t.transpose() * t;
                let np = m * terms;
                let mut out = DMatrix::zeros(np, np);
                for r in 0..terms {
                    for c in 0..terms {
                        for i in 0..m {
                            out[(r * m + i, c * m + i)] = w[(r, c)];
                        }
                    }
                }
                out
            }
        }
    }
}

/// Why the predictive controller cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MpcError {
    /// Np ≥ 1 and 1 ≤ Nc ≤ Np.
    #[error("horizons Np = {np}, Nc = {nc}: need Np >= 1 and 1 <= Nc <= Np")]
    Horizons {
        /// Np
        np: usize,
        /// Nc
        nc: usize,
    },
    /// rc must be finite and > 0 (R̄ = rc·I positive definite).
    #[error("rc = {0}: must be finite and > 0")]
    BadRc(f64),
    /// Inconsistent plant shapes.
    #[error("MPC dimension mismatch: Am {am:?}, Bm {bm:?}, Cm {cm:?}")]
    Dimensions {
        /// shape of Am
        am: (usize, usize),
        /// shape of Bm
        bm: (usize, usize),
        /// shape of Cm
        cm: (usize, usize),
    },
    /// The Hessian ΦᵀQ̄Φ + R̄ is not numerically positive definite.
    #[error("MPC Hessian is not positive definite")]
    Hessian,
    /// Laguerre pole outside [0, 1) or no functions.
    #[error("Laguerre basis: a = {a} must be in [0, 1) and the number of terms {terms} >= 1")]
    Laguerre {
        /// a
        a: f64,
        /// N
        terms: usize,
    },
}

/// The unconstrained predictive controller of eqs. 14–18 and the matrices the constrained
/// move (sec. 3.1) needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Mpc {
    /// Np, prediction horizon.
    pub np: usize,
    /// Nc, control horizon.
    pub nc: usize,
    /// n, plant states.
    pub n: usize,
    /// m, plant inputs.
    pub m: usize,
    /// p, plant outputs.
    pub p: usize,
    /// rc in R̄ = rc·I.
    pub rc: f64,
    /// Future-input parameterization.
    pub basis: InputBasis,
    /// Fx = [Am; Am²; …; Am^Np], (Np·n) × n (eq. 16).
    pub fx: DMatrix<f64>,
    /// Φ, (Np·n) × n_params (eq. 16; n_params = Nc·m for the pulse basis).
    pub phi: DMatrix<f64>,
    /// Predicted outputs' free response blockdiag(Cm)·Fx, (Np·p) × n: block i is Cm Am^i.
    pub cfx: DMatrix<f64>,
    /// Predicted outputs' forced response blockdiag(Cm)·Φ, (Np·p) × n_params.
    pub cphi: DMatrix<f64>,
    /// H = ΦᵀQ̄Φ + R̄ (eq. 17, 18), symmetric positive definite.
    pub hessian: DMatrix<f64>,
    /// ΦᵀQ̄Fx, n_params × n: the linear term f = ΦᵀQ̄Fx xm (eq. 17).
    pub phi_t_q_fx: DMatrix<f64>,
    /// H⁻¹ΦᵀQ̄Fx, n_params × n: Ũ = −(this)·xm (eq. 18).
    pub full_gain: DMatrix<f64>,
    /// K, the first m rows of H⁻¹ΦᵀQ̄Fx: ũ(k) = −K xm(k).
    pub gain: DMatrix<f64>,
}

impl Mpc {
    /// Designs eqs. 14–18 for (Am, Bm) with Q = CmᵀCm, R = rc·I and horizons Np, Nc.
    pub fn new(
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        np: usize,
        nc: usize,
        rc: f64,
        basis: InputBasis,
    ) -> Result<Self, MpcError> {
        let n = am.nrows();
        let m = bm.ncols();
        let p = cm.nrows();
        if am.ncols() != n || bm.nrows() != n || cm.ncols() != n {
            return Err(MpcError::Dimensions {
                am: am.shape(),
                bm: bm.shape(),
                cm: cm.shape(),
            });
        }
        if np == 0 || nc == 0 || nc > np {
            return Err(MpcError::Horizons { np, nc });
        }
        if !(rc.is_finite() && rc > 0.0) {
            return Err(MpcError::BadRc(rc));
        }
        if let InputBasis::Laguerre { a, terms } = basis
            && !((0.0..1.0).contains(&a) && terms >= 1)
        {
            return Err(MpcError::Laguerre { a, terms });
        }
        let npar = basis.n_params(m, nc);
        let mut fx = DMatrix::zeros(np * n, n);
        let mut phi = DMatrix::zeros(np * n, npar);
        let mut a_pow = am.clone(); // Am^i
        let mut phi_i = DMatrix::<f64>::zeros(n, npar); // Φ_i, block row i
        for i in 1..=np {
            // Φ_i = Am Φ_{i−1} + Bm L(i−1) = Σ_{j<i} Am^{i−1−j} Bm L(j).
            phi_i = am * &phi_i + bm * basis.input_map(i - 1, m, nc);
            fx.view_mut(((i - 1) * n, 0), (n, n)).copy_from(&a_pow);
            phi.view_mut(((i - 1) * n, 0), (n, npar)).copy_from(&phi_i);
            if i < np {
                a_pow = am * &a_pow;
            }
        }
        // Q̄ = blockdiag(CmᵀCm): ΦᵀQ̄Φ = (blockdiag(Cm)Φ)ᵀ(blockdiag(Cm)Φ), which is
        // symmetric positive semidefinite by construction.
        let mut cfx = DMatrix::zeros(np * p, n);
        let mut cphi = DMatrix::zeros(np * p, npar);
        for i in 0..np {
            cfx.view_mut((i * p, 0), (p, n))
                .copy_from(&(cm * fx.view((i * n, 0), (n, n))));
            cphi.view_mut((i * p, 0), (p, npar))
                .copy_from(&(cm * phi.view((i * n, 0), (n, npar))));
        }
        let mut hessian = cphi.transpose() * &cphi;
        match basis {
            InputBasis::Pulse => {
                for i in 0..npar {
                    hessian[(i, i)] += rc;
                }
            }
            InputBasis::Laguerre { .. } => hessian += basis.parameter_weight(m, nc) * rc,
        }
        for i in 0..npar {
            for j in (i + 1)..npar {
                let v = 0.5 * (hessian[(i, j)] + hessian[(j, i)]);
                hessian[(i, j)] = v;
                hessian[(j, i)] = v;
            }
        }
        let phi_t_q_fx = cphi.transpose() * &cfx;
        let chol = hessian.clone().cholesky().ok_or(MpcError::Hessian)?;
        let full_gain = chol.solve(&phi_t_q_fx);
        let gain = full_gain.rows(0, m).into_owned();
        Ok(Self {
            np,
            nc,
            n,
            m,
            p,
            rc,
            basis,
            fx,
            phi,
            cfx,
            cphi,
            hessian,
            phi_t_q_fx,
            full_gain,
            gain,
        })
    }

    /// Number of decision variables (Nc·m for the pulse basis, N·m for Laguerre).
    pub fn n_params(&self) -> usize {
        self.basis.n_params(self.m, self.nc)
    }

    /// L(j): u(k+j) = L(j)·(decision vector) ([`InputBasis::input_map`]).
    pub fn input_map(&self, j: usize) -> DMatrix<f64> {
        self.basis.input_map(j, self.m, self.nc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let am = DMatrix::from_row_slice(3, 3, &[0.9, 0.2, 0.0, -0.1, 0.8, 0.1, 0.0, 0.0, 0.6]);
        let bm = DMatrix::from_row_slice(3, 2, &[0.1, 0.0, 1.0, 0.2, 0.0, 0.7]);
        let cm = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.3, 0.0, 0.5, 1.0]);
        (am, bm, cm)
    }

    #[test]
    fn phi_is_eq_16() {
        let (am, bm, cm) = plant();
        let (np, nc) = (5, 3);
        let mpc = Mpc::new(&am, &bm, &cm, np, nc, 0.1, InputBasis::Pulse).unwrap();
        assert_eq!(mpc.phi.shape(), (15, 6));
        assert_eq!(mpc.fx.shape(), (15, 3));
        for i in 1..=np {
            let a_i = am.pow((i) as u32);
            assert!((mpc.fx.view(((i - 1) * 3, 0), (3, 3)) - &a_i).amax() < 1e-15);
            for j in 0..nc {
                let block = mpc.phi.view(((i - 1) * 3, j * 2), (3, 2));
                if j < i {
                    let expect = am.pow((i - 1 - j) as u32) * &bm;
                    assert!((block - expect).amax() < 1e-15, "block ({i},{j})");
                } else {
                    assert_eq!(block.amax(), 0.0);
                }
            }
        }
    }

    #[test]
    fn gain_is_eq_18_and_minimizes_j() {
        let (am, bm, cm) = plant();
        let (np, nc, rc) = (8, 4, 0.3);
        let mpc = Mpc::new(&am, &bm, &cm, np, nc, rc, InputBasis::Pulse).unwrap();
        // Build Q̄ explicitly and compare with the textbook formula of eq. 18.
        let q = cm.transpose() * &cm;
        let mut qbar = DMatrix::zeros(np * 3, np * 3);
        for i in 0..np {
            qbar.view_mut((i * 3, i * 3), (3, 3)).copy_from(&q);
        }
        let h = mpc.phi.transpose() * &qbar * &mpc.phi + DMatrix::identity(8, 8) * rc;
        assert!((&h - &mpc.hessian).amax() < 1e-13);
        let f = mpc.phi.transpose() * &qbar * &mpc.fx;
        assert!((&f - &mpc.phi_t_q_fx).amax() < 1e-13);
        let full = h.clone().lu().solve(&f).unwrap();
        assert!((&full - &mpc.full_gain).amax() < 1e-12);
        assert_eq!(mpc.gain, mpc.full_gain.rows(0, 2));
        // J(Ũ*) is minimal: any perturbation increases it.
        let x = nalgebra::DVector::from_vec(vec![1.0, -0.5, 2.0]);
        let u_opt = -(&mpc.full_gain * &x);
        let cost = |u: &nalgebra::DVector<f64>| {
            let xs = &mpc.fx * &x + &mpc.phi * u;
            (xs.transpose() * &qbar * &xs)[(0, 0)] + rc * u.norm_squared()
        };
        let j0 = cost(&u_opt);
        for k in 0..8 {
            let mut du = nalgebra::DVector::zeros(8);
            du[k] = 1e-3;
            assert!(cost(&(&u_opt + &du)) > j0);
            assert!(cost(&(&u_opt - &du)) > j0);
        }
    }

    #[test]
    fn laguerre_functions_are_orthonormal_and_start_with_the_first_move() {
        for a in [0.0, 0.3, 0.8] {
            let n = 4;
            // Σ_j l_s(j) l_t(j) = δ_st over an infinite horizon.
            let mut g = DMatrix::<f64>::zeros(n, n);
            for j in 0..2000 {
                let l = laguerre_functions(a, n, j);
                for s in 0..n {
                    for t in 0..n {
                        g[(s, t)] += l[s] * l[t];
                    }
                }
            }
            assert!((g - DMatrix::identity(n, n)).amax() < 1e-12, "a = {a}");
            let basis = InputBasis::Laguerre { a, terms: n };
            let l0 = basis.input_map(0, 2, 6);
            // u(k) = the first m decision variables.
            let mut e = DMatrix::zeros(2, 8);
            e[(0, 0)] = 1.0;
            e[(1, 1)] = 1.0;
            assert!((l0 - e).amax() < 1e-15, "a = {a}");
            // rc·ζᵀWζ = rc·Σ_j |u(k+j)|² (orthonormality).
            let w = basis.parameter_weight(2, 6);
            let mut e2 = DMatrix::<f64>::zeros(8, 8);
            for j in 0..2000 {
                let l = basis.input_map(j, 2, 6);
                e2 += l.transpose() * l;
            }
            assert!((w - e2).amax() < 1e-10, "a = {a}");
        }
    }

    #[test]
    fn laguerre_with_a_zero_is_the_pulse_basis() {
        let (am, bm, cm) = plant();
        let p = Mpc::new(&am, &bm, &cm, 8, 3, 0.2, InputBasis::Pulse).unwrap();
        let l = Mpc::new(
            &am,
            &bm,
            &cm,
            8,
            5,
            0.2,
            InputBasis::Laguerre { a: 0.0, terms: 3 },
        )
        .unwrap();
        assert_eq!(p.phi, l.phi);
        assert_eq!(p.hessian, l.hessian);
        assert_eq!(p.gain, l.gain);
    }

    #[test]
    fn rejects_bad_parameters() {
        let (am, bm, cm) = plant();
        assert!(matches!(
            Mpc::new(&am, &bm, &cm, 3, 4, 0.1, InputBasis::Pulse),
            Err(MpcError::Horizons { np: 3, nc: 4 })
        ));
        assert!(Mpc::new(&am, &bm, &cm, 3, 0, 0.1, InputBasis::Pulse).is_err());
        assert!(Mpc::new(&am, &bm, &cm, 3, 3, 0.0, InputBasis::Pulse).is_err());
        assert!(Mpc::new(&am, &bm, &cm, 3, 3, f64::NAN, InputBasis::Pulse).is_err());
        assert!(Mpc::new(&am, &bm, &cm, 1, 1, 0.1, InputBasis::Pulse).is_ok());
        for (a, terms) in [(1.0, 3), (-0.1, 3), (f64::NAN, 3), (0.5, 0)] {
            assert!(matches!(
                Mpc::new(&am, &bm, &cm, 5, 2, 0.1, InputBasis::Laguerre { a, terms }),
                Err(MpcError::Laguerre { .. })
            ));
        }
    }
}
