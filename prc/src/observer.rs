//! The full-order predictor observer of the augmented model (paper eq. 6, 19; docs/interface.md §3, §7):
//!
//!   ẑ(k+1) = Ao ẑ(k) + Bo u(k) + Kob (y(k) − r(k) − Co ẑ(k)),
//!
//! with the steady-state Kalman predictor gain Kob = Ao P Coᵀ (Co P Coᵀ + R)⁻¹, P the
//! stabilizing solution of the filter DARE P = Ao P Aoᵀ − Ao P Coᵀ (Co P Coᵀ + R)⁻¹ Co P Aoᵀ + Q
//! (MATLAB: `dlqr(Ao', Co', Q, R)'`). The reference enters as an output disturbance with a
//! negative sign (eq. 19), so ẑ estimates the error-coordinate state of y − r.
#![warn(missing_docs)]

use crate::augmented::AugmentedModel;
use crate::dare::{DareError, DareOptions, solve_filter_dare};
use crate::internal_model::{InternalModel, InternalModelForm};
use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Which observer estimates the disturbance (`observer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObserverForm {
    /// The full-order predictor observer of the augmented model (eq. 19).
    #[default]
    Full,
    /// The reduced-order disturbance observer (eqs. 9–13) in the form that tracks with y
    /// only: the plant's transient is reconstructed by the model, the disturbance modes
    /// are estimated through their steady-state output map
    /// ([`crate::reduced_observer::predictor_form`]).
    Reduced,
}

/// The observer's state weighting Q (R = rob·I in both cases).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ObserverWeighting {
    /// The paper's Qob = I (Table 1). Depends on the state coordinates of the realization.
    #[default]
    Identity,
    /// docs/interface.md §7 harmonic weighting (modal internal model only):
    /// Q = blockdiag(0_n, diag(w0, w1, w1, …, wK, wK) ⊗ I_m), w0 = 1, w_k = 1/k^p.
    /// It weights only the disturbance model, so it is independent of the plant's
    /// realization; the decreasing weights keep the high harmonics' observer slow.
    Harmonic {
        /// p in w_k = 1/k^p (`weight_exponent`).
        exponent: f64,
    },
}

/// Why the observer cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ObserverError {
    /// The harmonic weighting refers to the modal components [c0; c1; s1; …].
    #[error(
        "observer_weighting = 1 (harmonic) requires internal_model = 1 (modal); the companion state has no per-harmonic components"
    )]
    HarmonicNeedsModal,
    /// p must be a finite real.
    #[error("weight_exponent = {0}: must be a finite real number")]
    BadExponent(f64),
    /// rob must be finite and > 0.
    #[error("rob = {0}: must be finite and > 0")]
    BadRob(f64),
    /// The augmented model does not match the internal model.
    #[error("observer: augmented model has {nz} states, expected n + {nd} with n = {n}")]
    Dimensions {
        /// states of the augmented model
        nz: usize,
        /// plant states
        n: usize,
        /// internal-model states
        nd: usize,
    },
    /// The filter DARE failed.
    #[error("observer Riccati equation: {0}")]
    Dare(#[from] DareError),
}

/// Result of the observer design.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverDesign {
    /// Kob, nz × p (eq. 6, 19).
    pub kob: DMatrix<f64>,
    /// P, the stabilizing filter-DARE solution.
    pub p: DMatrix<f64>,
    /// Q used in the DARE.
    pub q: DMatrix<f64>,
    /// R = rob·I.
    pub r: DMatrix<f64>,
    /// Doubling steps of the DARE.
    pub dare_iterations: usize,
    /// Relative DARE residual.
    pub dare_residual: f64,
}

/// The observer weighting Q (nz × nz) for plant order `n` and internal model `im`.
pub fn observer_q(
    weighting: ObserverWeighting,
    n: usize,
    im: &InternalModel,
) -> Result<DMatrix<f64>, ObserverError> {
    let nz = n + im.dim();
    match weighting {
        ObserverWeighting::Identity => Ok(DMatrix::identity(nz, nz)),
        ObserverWeighting::Harmonic { exponent } => {
            if im.form != InternalModelForm::Modal {
                return Err(ObserverError::HarmonicNeedsModal);
            }
            if !exponent.is_finite() {
                return Err(ObserverError::BadExponent(exponent));
            }
            let mut q = DMatrix::zeros(nz, nz);
            // Block a of ξ: a = 0 is c0 (w0 = 1); a = 2k−1, 2k are c_k, s_k (w_k = k^−p).
            for a in 0..im.gamma() {
                let w = if a == 0 {
                    1.0
                } else {
                    let k = a.div_ceil(2) as f64;
                    1.0 / k.powf(exponent)
                };
                for i in 0..im.m {
                    let idx = n + a * im.m + i;
                    q[(idx, idx)] = w;
                }
            }
            Ok(q)
        }
    }
}

/// Designs Kob for the augmented model `aug` (built from `im`) with weighting `weighting`
/// and R = rob·I (eq. 6, 19; docs/interface.md §3, §7).
pub fn design_observer(
    aug: &AugmentedModel,
    im: &InternalModel,
    weighting: ObserverWeighting,
    rob: f64,
    opts: &DareOptions,
) -> Result<ObserverDesign, ObserverError> {
    if !(rob.is_finite() && rob > 0.0) {
        return Err(ObserverError::BadRob(rob));
    }
    if aug.nz() != aug.n + im.dim() {
        return Err(ObserverError::Dimensions {
            nz: aug.nz(),
            n: aug.n,
            nd: im.dim(),
        });
    }
    let q = observer_q(weighting, aug.n, im)?;
    let p_out = aug.p;
    let r = DMatrix::identity(p_out, p_out) * rob;
    let sol = solve_filter_dare(&aug.ao, &aug.co, &q, &r, opts)?;
    let p = sol.x;
    // Kob = Ao P Coᵀ S⁻¹ with S = Co P Coᵀ + R symmetric positive definite:
    // Kobᵀ = S⁻¹ (Co P Aoᵀ).
    let pct = &p * aug.co.transpose();
    let s = &aug.co * &pct + &r;
    let apct = &aug.ao * &pct;
    let kob_t = match s.clone().cholesky() {
        Some(ch) => ch.solve(&apct.transpose()),
        None => s
            .lu()
            .solve(&apct.transpose())
            .ok_or(DareError::Singular { iteration: 0 })?,
    };
    Ok(ObserverDesign {
        kob: kob_t.transpose(),
        p,
        q,
        r,
        dare_iterations: sol.iterations,
        dare_residual: sol.residual,
    })
}

/// One dense predictor step of eq. 19, ẑ(k+1) = Ao ẑ + Bo u + Kob (y − r − Co ẑ), as the
/// reference for the structured update of the controller.
pub fn predict_dense(
    aug: &AugmentedModel,
    kob: &DMatrix<f64>,
    z: &DVector<f64>,
    u: &DVector<f64>,
    y_minus_r: &DVector<f64>,
) -> DVector<f64> {
    let innovation = y_minus_r - &aug.co * z;
    &aug.ao * z + &aug.bo * u + kob * innovation
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let am = DMatrix::from_row_slice(3, 3, &[0.9, 0.1, 0.0, 0.0, 0.8, 0.05, 0.0, 0.0, 0.7]);
        let bm = DMatrix::from_row_slice(3, 1, &[0.0, 0.1, 1.0]);
        let cm = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        (am, bm, cm)
    }

    fn rho(a: &DMatrix<f64>) -> f64 {
        a.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn observer_error_is_stable_for_both_weightings() {
        let (am, bm, cm) = plant();
        for (form, w) in [
            (InternalModelForm::Companion, ObserverWeighting::Identity),
            (InternalModelForm::Modal, ObserverWeighting::Identity),
            (
                InternalModelForm::Modal,
                ObserverWeighting::Harmonic { exponent: 1.0 },
            ),
        ] {
            let im = InternalModel::new(form, 2, 40, 1).unwrap();
            let aug = AugmentedModel::new(&am, &bm, &cm, &im).unwrap();
            let d = design_observer(&aug, &im, w, 1e2, &DareOptions::default()).unwrap();
            assert!(d.dare_residual <= 1e-8);
            let r = rho(&(&aug.ao - &d.kob * &aug.co));
            assert!(r < 1.0, "{form:?} {w:?}: rho = {r}");
            // Kob equals the dual LQ gain (MATLAB dlqr(Ao', Co', Q, R)').
            let k = crate::dare::lq_gain(&aug.ao.transpose(), &aug.co.transpose(), &d.r, &d.p)
                .unwrap()
                .transpose();
            assert!((&k - &d.kob).norm() <= 1e-10 * k.norm());
        }
    }

    #[test]
    fn harmonic_weights() {
        let im = InternalModel::new(InternalModelForm::Modal, 3, 40, 2).unwrap();
        let q = observer_q(ObserverWeighting::Harmonic { exponent: 2.0 }, 4, &im).unwrap();
        let diag: Vec<f64> = q.diagonal().iter().copied().collect();
        let w = [1.0, 1.0, 1.0, 0.25, 0.25, 1.0 / 9.0, 1.0 / 9.0];
        let mut expect = vec![0.0; 4];
        for wa in w {
            expect.extend([wa, wa]);
        }
        assert_eq!(diag, expect);
        assert_eq!(q.norm_squared(), expect.iter().map(|v| v * v).sum::<f64>());
        let imc = InternalModel::new(InternalModelForm::Companion, 3, 40, 2).unwrap();
        assert_eq!(
            observer_q(ObserverWeighting::Harmonic { exponent: 1.0 }, 4, &imc),
            Err(ObserverError::HarmonicNeedsModal)
        );
        assert!(matches!(
            observer_q(ObserverWeighting::Harmonic { exponent: f64::NAN }, 4, &im),
            Err(ObserverError::BadExponent(_))
        ));
    }
}
