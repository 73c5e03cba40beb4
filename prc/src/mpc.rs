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
//! lower block-triangular matrix of eq. 16. A Laguerre basis (Wang 2009) only needs another
//! L(j).
#![warn(missing_docs)]

use nalgebra::DMatrix;
use thiserror::Error;

/// Parameterization of the future control trajectory ũ(k), ũ(k+1), … (sec. 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputBasis {
    /// Eq. 16: Nc pulses, Ũ = [ũ(k); …; ũ(k+Nc−1)], ũ = 0 from k+Nc on.
    #[default]
    Pulse,
}

impl InputBasis {
    /// Number of parameters for `m` inputs and control horizon `nc`.
    pub fn n_params(&self, m: usize, nc: usize) -> usize {
        match self {
            InputBasis::Pulse => m * nc,
        }
    }

    /// L(j), the m × n_params map from the parameters to the input at k + j.
    pub fn input_map(&self, j: usize, m: usize, nc: usize) -> DMatrix<f64> {
        let mut l = DMatrix::zeros(m, self.n_params(m, nc));
        match self {
            InputBasis::Pulse => {
                if j < nc {
                    for i in 0..m {
                        l[(i, j * m + i)] = 1.0;
                    }
                }
            }
        }
        l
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
    /// Φ, (Np·n) × (Nc·m) (eq. 16).
    pub phi: DMatrix<f64>,
    /// Predicted outputs' free response blockdiag(Cm)·Fx, (Np·p) × n: block i is Cm Am^i.
    pub cfx: DMatrix<f64>,
    /// Predicted outputs' forced response blockdiag(Cm)·Φ, (Np·p) × (Nc·m).
    pub cphi: DMatrix<f64>,
    /// H = ΦᵀQ̄Φ + R̄ (eq. 17, 18), symmetric positive definite.
    pub hessian: DMatrix<f64>,
    /// ΦᵀQ̄Fx, (Nc·m) × n: the linear term f = ΦᵀQ̄Fx xm (eq. 17).
    pub phi_t_q_fx: DMatrix<f64>,
    /// H⁻¹ΦᵀQ̄Fx, (Nc·m) × n: Ũ = −(this)·xm (eq. 18).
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
        for i in 0..npar {
            hessian[(i, i)] += rc;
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

    /// Number of decision variables (Nc·m for the pulse basis).
    pub fn n_params(&self) -> usize {
        self.basis.n_params(self.m, self.nc)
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
    }
}
