//! The paper's reduced-order disturbance observer for plants whose states are measured
//! (eqs. 7–13, with the reference as in eqs. 20–21).
//!
//! With xm measured, y(k+1) − CmAm xm(k) − CmBm u(k) = CmBm µ(k) =: ζ(k) (eq. 8), so only
//! the disturbance model has to be estimated, from ζ (eqs. 9–11). Here µ = Cd ξ with the
//! internal-model state ξ(k+1) = Ad ξ(k) (the paper uses the same letter for µ and its
//! state; in the companion form µ(k) is the first block of ξ). The observed output map of
//! ξ is therefore H = CmBm·Cd, which is what the paper's "CmBm" in Ad − Kr CmBm stands
//! for.
//!
//! Eq. 11 needs y(k+1); with β̂ = ξ̂ − Kr (y − r) (eq. 12, reference as in eq. 20) it
//! becomes implementable (eq. 13 / 21):
//!   µ̂(k)   = Cd ξ̂(k),  ξ̂(k) = β̂(k) + Kr (y(k) − r(k))                      (eq. 20)
//!   β̂(k+1) = (Ad − Kr H) β̂(k) + (Ad − Kr H) Kr (y(k) − r(k))
//!            − Kr Cm Am xm(k) − Kr Cm Bm u(k)                              (eq. 21)
//! Kr is the predictor gain of the pair (Ad, H), designed like Kob: Q = I, R = rob·I,
//! Kr = Ad P Hᵀ (H P Hᵀ + R)⁻¹ with P from the filter DARE.
//!
//! Note on tracking: with ũ = −K xm the loop converges to µ̂ → d − (CmBm)⁻¹ r(k+1)
//! (for signals in D) and the tracking error to e(k+1) = Cm (Am − Bm K) xm(k): zero for
//! regulation, small for tracking when the MPC is close to output-deadbeat.
#![warn(missing_docs)]

use crate::dare::{DareError, DareOptions, solve_filter_dare};
use crate::internal_model::InternalModel;
use crate::observer::{ObserverDesign, ObserverError, ObserverWeighting, observer_q};
use nalgebra::{DMatrix, DVector, DVectorView};
use thiserror::Error;

/// Why the reduced observer cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReducedObserverError {
    /// Inconsistent shapes.
    #[error(
        "reduced observer: dimension mismatch: Am {am:?}, Bm {bm:?}, Cm {cm:?}, internal model for {im_m} channels"
    )]
    Dimensions {
        /// shape of Am
        am: (usize, usize),
        /// shape of Bm
        bm: (usize, usize),
        /// shape of Cm
        cm: (usize, usize),
        /// channels of the internal model
        im_m: usize,
    },
    /// rob must be finite and > 0.
    #[error("rob = {0}: must be finite and > 0")]
    BadRob(f64),
    /// The filter DARE on (Ad, CmBm·Cd) failed (e.g. CmBm singular: ξ unobservable).
    #[error("reduced observer Riccati equation: {0}")]
    Dare(#[from] DareError),
    /// The observer weighting does not fit the internal model.
    #[error(transparent)]
    Weighting(ObserverError),
    /// The design model is not stable: its transient cannot be reconstructed open loop.
    #[error(
        "observer = 1 (reduced-order) needs a stable design model (it reconstructs the plant's transient from u alone), but the spectral radius of Am is {rho:.6} >= 1; use observer = 0"
    )]
    UnstableModel {
        /// ρ(Am).
        rho: f64,
    },
    /// The Sylvester equation Π Ad − Am Π = Bm Cd did not converge.
    #[error(
        "observer = 1 (reduced-order): the steady-state map of the disturbance modes (Sylvester equation Pi*Ad - Am*Pi = Bm*Cd) did not converge; use observer = 0"
    )]
    Sylvester,
    /// The estimation error is unstable (cannot happen in exact arithmetic).
    #[error(
        "observer = 1 (reduced-order): the estimation error is unstable (spectral radius {rho:.6} >= 1); use observer = 0"
    )]
    Unstable {
        /// ρ(Ao − Kob Co).
        rho: f64,
    },
}

/// The reduced-order observer of eqs. 20–21 with its state β̂.
#[derive(Debug, Clone)]
pub struct ReducedObserver {
    /// Kr, (γ·m) × p.
    pub kr: DMatrix<f64>,
    /// H = CmBm·Cd, p × (γ·m): ζ = H ξ.
    pub h: DMatrix<f64>,
    /// F = Ad − Kr H, the estimation-error dynamics.
    pub f: DMatrix<f64>,
    /// Cd.
    pub cd: DMatrix<f64>,
    /// F·Kr.
    pub f_kr: DMatrix<f64>,
    /// Kr·Cm·Am.
    pub kr_cm_am: DMatrix<f64>,
    /// Kr·Cm·Bm.
    pub kr_cm_bm: DMatrix<f64>,
    /// Doubling steps of the DARE.
    pub dare_iterations: usize,
    /// Relative DARE residual.
    pub dare_residual: f64,
    beta: DVector<f64>,
    beta_next: DVector<f64>,
    e: DVector<f64>,
    xi: DVector<f64>,
}

impl ReducedObserver {
    /// Designs Kr for the plant (Am, Bm, Cm) and the internal model `im` with Q = I,
    /// R = rob·I; β̂(0) = 0.
    pub fn design(
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        im: &InternalModel,
        rob: f64,
        opts: &DareOptions,
    ) -> Result<Self, ReducedObserverError> {
        let n = am.nrows();
        let m = bm.ncols();
        let p = cm.nrows();
        if am.ncols() != n || bm.nrows() != n || cm.ncols() != n || im.m != m {
            return Err(ReducedObserverError::Dimensions {
                am: am.shape(),
                bm: bm.shape(),
                cm: cm.shape(),
                im_m: im.m,
            });
        }
        if !(rob.is_finite() && rob > 0.0) {
            return Err(ReducedObserverError::BadRob(rob));
        }
        let nd = im.dim();
        let cmbm = cm * bm;
        let h = &cmbm * &im.cd;
        let q = DMatrix::identity(nd, nd);
        let (kr, sol) = reduced_gain(&im.ad, &h, &q, rob, opts)?;
        let f = &im.ad - &kr * &h;
        Ok(Self {
            f_kr: &f * &kr,
            kr_cm_am: &kr * cm * am,
            kr_cm_bm: &kr * &cmbm,
            cd: im.cd.clone(),
            h,
            f,
            kr,
            dare_iterations: sol.iterations,
            dare_residual: sol.residual,
            beta: DVector::zeros(nd),
            beta_next: DVector::zeros(nd),
            e: DVector::zeros(p),
            xi: DVector::zeros(nd),
        })
    }

    /// β̂(k).
    pub fn beta(&self) -> &[f64] {
        self.beta.as_slice()
    }

    /// Sets β̂ (e.g. β̂(0)).
    pub fn set_beta(&mut self, beta: &[f64]) {
        self.beta.copy_from_slice(beta);
    }

    fn set_error(&mut self, y: &[f64], r: &[f64]) {
        for i in 0..self.e.len() {
            self.e[i] = y[i] - r[i];
        }
    }

    /// µ̂(k) = Cd (β̂(k) + Kr (y(k) − r(k))) (eq. 20) into `out` (m values).
    pub fn mu_hat(&mut self, y: &[f64], r: &[f64], out: &mut [f64]) {
        self.set_error(y, r);
        self.xi.copy_from(&self.beta);
        self.xi.gemv(1.0, &self.kr, &self.e, 1.0);
        let mut o = nalgebra::DVectorViewMut::from_slice(out, self.cd.nrows());
        o.gemv(1.0, &self.cd, &self.xi, 0.0);
    }

    /// β̂(k+1) from β̂(k), y(k) − r(k), the measured xm(k) and the applied u(k) (eq. 21).
    ///
    /// # Panics
    /// If a slice is shorter than the model's dimensions (as [`ReducedObserver::mu_hat`]).
    pub fn update(&mut self, xm: &[f64], y: &[f64], r: &[f64], u: &[f64]) {
        self.set_error(y, r);
        let xm = DVectorView::from_slice(xm, self.kr_cm_am.ncols());
        let u = DVectorView::from_slice(u, self.kr_cm_bm.ncols());
        self.beta_next.gemv(1.0, &self.f, &self.beta, 0.0);
        self.beta_next.gemv(1.0, &self.f_kr, &self.e, 1.0);
        self.beta_next.gemv(-1.0, &self.kr_cm_am, &xm, 1.0);
        self.beta_next.gemv(-1.0, &self.kr_cm_bm, &u, 1.0);
        std::mem::swap(&mut self.beta, &mut self.beta_next);
    }
}

/// Kr = Ad P Hᵀ (H P Hᵀ + R)⁻¹, the predictor gain of the pair (Ad, H) with state weight
/// `q` and R = rob·I, P from the filter DARE (eq. 11; designed like Kob of eq. 19), with the
/// DARE solution.
pub fn reduced_gain(
    ad: &DMatrix<f64>,
    h: &DMatrix<f64>,
    q: &DMatrix<f64>,
    rob: f64,
    opts: &DareOptions,
) -> Result<(DMatrix<f64>, crate::dare::DareSolution), ReducedObserverError> {
    if !(rob.is_finite() && rob > 0.0) {
        return Err(ReducedObserverError::BadRob(rob));
    }
    let p = h.nrows();
    let r = DMatrix::identity(p, p) * rob;
    let sol = solve_filter_dare(ad, h, q, &r, opts)?;
    let ph = &sol.x * h.transpose();
    let s = h * &ph + &r;
    let adph = ad * &ph;
    let kr_t = match s.clone().cholesky() {
        Some(ch) => ch.solve(&adph.transpose()),
        None => s
            .lu()
            .solve(&adph.transpose())
            .ok_or(DareError::Singular { iteration: 0 })?,
    };
    Ok((kr_t.transpose(), sol))
}

/// Π, n × (γ·m), the solution of the Sylvester equation Π Ad − Am Π = Bm Cd: the plant
/// state Π ξ that the disturbance modes ξ hold in steady state (x = x̄ + Π ξ decouples the
/// augmented model of eq. 5 into blockdiag(Am, Ad)). Solved per diagonal block A_b of Am
/// (rows of Π_b) as (Adᵀ ⊗ I − I ⊗ A_b) vec Π_b = vec (Bm Cd)_b; unique when no
/// eigenvalue of Am is one of Ad (ρ(Am) < 1 suffices). `None` if singular or inaccurate.
pub fn steady_state_map(
    am: &DMatrix<f64>,
    bm: &DMatrix<f64>,
    im: &InternalModel,
) -> Option<DMatrix<f64>> {
    let c = bm * &im.cd;
    let nd = im.dim();
    let mut pi = DMatrix::zeros(am.nrows(), nd);
    for (off, size) in crate::controller::detect_blocks(am) {
        let ab = am.view((off, off), (size, size));
        let dim = size * nd;
        let mut m = DMatrix::zeros(dim, dim);
        for j in 0..nd {
            for i in 0..nd {
                let a = im.ad[(i, j)];
                if a != 0.0 {
                    for r in 0..size {
                        m[(j * size + r, i * size + r)] += a;
                    }
                }
            }
            m.view_mut((j * size, j * size), (size, size))
                .zip_apply(&ab, |x, y| *x -= y);
        }
        let rhs = DVector::from_iterator(
            dim,
            (0..nd)
                .flat_map(|j| (0..size).map(move |r| (off + r, j)))
                .map(|ix| c[ix]),
        );
        let x = m.lu().solve(&rhs)?;
        for j in 0..nd {
            for r in 0..size {
                pi[(off + r, j)] = x[j * size + r];
            }
        }
    }
    let scale = pi.norm() * (im.ad.norm() + am.norm()) + c.norm();
    let residual = (&pi * &im.ad - am * &pi - &c).norm();
    (pi.iter().all(|v| v.is_finite()) && residual <= 1e-9 * scale.max(f64::MIN_POSITIVE))
        .then_some(pi)
}

/// The reduced-order disturbance observer in the form that tracks with y only
/// (docs/controller-math.md "Reduced-order observer"), as the equivalent gain of eq. 19.
///
/// In the coordinates x = x̄ + Π ξ ([`steady_state_map`]) the augmented model of eq. 5 is
/// x̄(k+1) = Am x̄ + Bm u, ξ(k+1) = Ad ξ, e = y − r = Cm x̄ + H ξ with H = Cm Π. The
/// transient x̄ is reconstructed by the model (no output injection), and ξ is estimated
/// from ζ(k) = e(k) − Cm x̄̂(k) = H ξ(k) as in eqs. 9–11 (the paper's H = Cm Bm Cd of
/// eq. 8 is replaced by the steady-state map Cm Π):
///   ξ̂(k+1) = Ad ξ̂(k) + Kr (ζ(k) − H ξ̂(k)),  Kr = Ad P Hᵀ (H P Hᵀ + R)⁻¹,
/// with P from the filter DARE of size γ·m (Q = the ξ block of the observer weighting,
/// R = rob·I). Back in the coordinates of eq. 19 this is Kob = [Π Kr; Kr], and the
/// estimation error is block triangular: eig(Am) ∪ eig(Ad − Kr H), stable whenever the
/// design model is (ρ(Am) < 1, checked).
///
/// The returned design has `kob` = [Π Kr; Kr], `p` and `q` zero but for the ξ block
/// (P, Qξ), `r` = rob·I and the DARE figures of Kr.
pub fn predictor_form(
    aug: &crate::augmented::AugmentedModel,
    im: &InternalModel,
    weighting: ObserverWeighting,
    rob: f64,
    opts: &DareOptions,
) -> Result<ObserverDesign, ReducedObserverError> {
    let (n, nd, p) = (aug.n, im.dim(), aug.p);
    let nz = n + nd;
    if aug.nz() != nz || aug.co.nrows() != p {
        return Err(ReducedObserverError::Dimensions {
            am: (n, n),
            bm: (n, aug.bo.ncols()),
            cm: (p, n),
            im_m: im.m,
        });
    }
    let am = aug.ao.view((0, 0), (n, n)).into_owned();
    let bm = aug.bo.view((0, 0), (n, aug.bo.ncols())).into_owned();
    let cm = aug.co.view((0, 0), (p, n)).into_owned();
    let rho = spectral_radius(&am);
    if rho.is_nan() || rho >= 1.0 {
        return Err(ReducedObserverError::UnstableModel { rho });
    }
    let pi = steady_state_map(&am, &bm, im).ok_or(ReducedObserverError::Sylvester)?;
    let h = &cm * &pi;
    let q_xi = observer_q(weighting, 0, im).map_err(ReducedObserverError::Weighting)?;
    // H = Cm Π is of the size of the DC gain: allow more Newton refinement steps.
    let refine = DareOptions {
        max_refinement_steps: opts.max_refinement_steps.max(10),
        max_residual: opts.max_residual.max(1e-6),
        ..*opts
    };
    let (kr, sol) = reduced_gain(&im.ad, &h, &q_xi, rob, &refine)?;
    let mut kob = DMatrix::zeros(nz, p);
    kob.view_mut((0, 0), (n, p)).copy_from(&(&pi * &kr));
    kob.view_mut((n, 0), (nd, p)).copy_from(&kr);
    let rho = spectral_radius(&(&aug.ao - &kob * &aug.co));
    if rho.is_nan() || rho >= 1.0 {
        return Err(ReducedObserverError::Unstable { rho });
    }
    let mut pz = DMatrix::zeros(nz, nz);
    pz.view_mut((n, n), (nd, nd)).copy_from(&sol.x);
    let mut qz = DMatrix::zeros(nz, nz);
    qz.view_mut((n, n), (nd, nd)).copy_from(&q_xi);
    Ok(ObserverDesign {
        kob,
        p: pz,
        q: qz,
        r: DMatrix::identity(p, p) * rob,
        dare_iterations: sol.iterations,
        dare_residual: sol.residual,
    })
}

fn spectral_radius(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::internal_model::{InternalModelForm, harmonic_frequency};
    use crate::mpc::{InputBasis, Mpc};

    /// Two-state DC motor (states: current i [A], speed ω [rad/s]; input: voltage; output:
    /// speed): L di/dt = V − R i − Kb ω, J dω/dt = Kt i − b ω, with J = 0.01, b = 0.1,
    /// Kt = Kb = 0.01, R = 1, L = 0.5, sampled with ZOH at h = 0.05 s.
    fn dc_motor() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (j, b, k, r, l) = (0.01, 0.1, 0.01, 1.0, 0.5);
        let h = 0.05;
        let mut big = DMatrix::zeros(3, 3);
        big[(0, 0)] = -r / l;
        big[(0, 1)] = -k / l;
        big[(0, 2)] = 1.0 / l;
        big[(1, 0)] = k / j;
        big[(1, 1)] = -b / j;
        let e = (big * h).exp();
        let am = e.view((0, 0), (2, 2)).into_owned();
        let bm = e.view((0, 2), (2, 1)).into_owned();
        let cm = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
        (am, bm, cm)
    }

    const N: usize = 40;

    /// A signal made only of the modes of D (constant and harmonics 1, 2).
    fn in_d(k: usize, a: [f64; 3]) -> f64 {
        a[0] + a[1] * (harmonic_frequency(1, N) * k as f64 + 0.4).cos()
            + a[2] * (harmonic_frequency(2, N) * k as f64).sin()
    }

    /// Runs the measured-state loop: ũ = −K xm (MPC with horizons `np`, `nc` and weight
    /// `rc`), u = ũ − µ̂, input disturbance d. rob = 1e-4 because ζ = CmBm µ is small
    /// (CmBm ≈ 0.002): R must be compared with H P Hᵀ.
    fn run(
        form: InternalModelForm,
        (np, nc, rc): (usize, usize, f64),
        steps: usize,
        r: impl Fn(usize) -> f64,
        d: impl Fn(usize) -> f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, ReducedObserver) {
        let (am, bm, cm) = dc_motor();
        let im = InternalModel::new(form, 2, N, 1).unwrap();
        let mut obs =
            ReducedObserver::design(&am, &bm, &cm, &im, 1e-4, &DareOptions::default()).unwrap();
        let mpc = Mpc::new(&am, &bm, &cm, np, nc, rc, InputBasis::Pulse).unwrap();
        let mut x = DVector::zeros(2);
        let (mut err, mut mu_err, mut xs) = (vec![], vec![], vec![]);
        let mut mu = [0.0];
        for k in 0..steps {
            let y = (&cm * &x)[0];
            obs.mu_hat(&[y], &[r(k)], &mut mu);
            let ut = -(&mpc.gain * &x)[0];
            let u = ut - mu[0];
            err.push(y - r(k));
            mu_err.push(mu[0] - d(k));
            xs.push(x.norm());
            obs.update(x.as_slice(), &[y], &[r(k)], &[u]);
            x = &am * &x + &bm * (u + d(k));
        }
        (err, mu_err, xs, obs)
    }

    fn max_tail(v: &[f64], tail: usize) -> f64 {
        v[v.len() - tail..].iter().fold(0.0, |a, x| a.max(x.abs()))
    }

    #[test]
    fn estimates_a_periodic_input_disturbance() {
        for form in [InternalModelForm::Companion, InternalModelForm::Modal] {
            let d = |k| in_d(k, [0.5, 1.0, -0.7]);
            let (err, mu_err, xs, obs) = run(form, (20, 6, 0.1), 40 * N, |_| 0.0, d);
            assert!(obs.dare_residual <= 1e-8);
            let rho = obs
                .f
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            assert!(rho < 1.0, "{form:?}: ρ(Ad − Kr H) = {rho}");
            // µ̂ → d exactly for signals in D, hence xm → 0 and y → 0.
            assert!(
                max_tail(&mu_err, N) < 1e-6,
                "{form:?}: µ̂ − d = {:e}",
                max_tail(&mu_err, N)
            );
            assert!(max_tail(&err, N) < 1e-6);
            assert!(max_tail(&xs, N) < 1e-6);
            // … and not at the start (the test can fail).
            assert!(mu_err[0].abs() > 0.1);
        }
    }

    #[test]
    fn tracks_a_periodic_reference() {
        let r = |k| in_d(k, [2.0, 1.5, 0.5]);
        let d = |k| in_d(k, [0.3, -0.4, 0.2]);
        let r_rms = ((0..N).map(|k| r(k) * r(k)).sum::<f64>() / N as f64).sqrt();
        // In steady state µ̂ → d − (CmBm)⁻¹ r(k+1) and e(k+1) = Cm(Am − BmK) xm(k) (module
        // docs): the error is small when the MPC is close to output deadbeat. The one-step
        // MPC (Np = Nc = 1) with rc ≪ (CmBm)² ≈ 4e-6 is; the error scales with rc.
        for form in [InternalModelForm::Companion, InternalModelForm::Modal] {
            let (err_a, _, _, _) = run(form, (1, 1, 1e-8), 40 * N, r, d);
            let (err_b, _, _, _) = run(form, (1, 1, 1e-10), 40 * N, r, d);
            let (ea, eb) = (max_tail(&err_a, N), max_tail(&err_b, N));
            assert!(
                ea < 1e-2 * r_rms,
                "{form:?} rc = 1e-8: max error {ea}, reference RMS {r_rms}"
            );
            assert!(eb < 1e-4 * r_rms, "{form:?} rc = 1e-10: max error {eb}");
            assert!(eb < 0.05 * ea);
            // The error at the start is large (the test can fail).
            assert!(err_a[0].abs() > 1.0);
        }
    }
}
