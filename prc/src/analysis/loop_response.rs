//! The loop of a controller and a true plant: eigenvalues, S and T, the periodic error
//! and the noise gain.

use super::frequency::{Resolvent, golden_max, sigma_at};
use super::{AnalysisError, C64, SigmaPoint};
use crate::closed_loop::{DiscretePlant, closed_loop_matrix, eigenvalues, spectral_radius};
use crate::controller::Controller;
use nalgebra::DMatrix;

/// The loop of a controller and a true plant in the form the analysis needs
/// (module docs): state [xp; ẑ], measurement input [0; Kob], true output [Cp 0].
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    /// Acl ([`closed_loop_matrix`]).
    pub a: DMatrix<f64>,
    /// Input matrix of measurement noise / output disturbance as seen by the controller.
    pub b: DMatrix<f64>,
    /// The plant's true output y = Cp xp.
    pub c: DMatrix<f64>,
}

impl ClosedLoop {
    /// The loop of `ctrl` (unconstrained move) with the true plant `plant`.
    pub fn new(ctrl: &Controller, plant: &DiscretePlant) -> Result<Self, AnalysisError> {
        let (_, m) = ctrl.dims();
        if plant.b.ncols() != m || plant.c.nrows() != m || plant.gain.len() != m {
            return Err(AnalysisError::Dimensions(format!(
                "plant with {} inputs, {} outputs and {} gains for a controller with {m} channels",
                plant.b.ncols(),
                plant.c.nrows(),
                plant.gain.len()
            )));
        }
        let np = plant.a.nrows();
        let nz = ctrl.ao().nrows();
        let a = closed_loop_matrix(ctrl, plant);
        let mut b = DMatrix::zeros(np + nz, m);
        b.view_mut((np, 0), (nz, m)).copy_from(ctrl.kob());
        let mut c = DMatrix::zeros(m, np + nz);
        c.view_mut((0, 0), (m, np)).copy_from(&plant.c);
        Ok(Self { a, b, c })
    }

    /// Number of loop states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Closed-loop eigenvalues (balancing + real Schur, [`eigenvalues`]).
    pub fn eigenvalues(&self) -> Result<Vec<C64>, AnalysisError> {
        eigenvalues(&self.a).ok_or(AnalysisError::Eigenvalues(self.n_states()))
    }

    /// Spectral radius max |λ| of Acl; the loop is stable iff it is < 1.
    pub fn spectral_radius(&self) -> Result<f64, AnalysisError> {
        spectral_radius(&self.a).ok_or(AnalysisError::Eigenvalues(self.n_states()))
    }

    /// G(e^{jω}) = [Cp 0](e^{jω}I − Acl)⁻¹[0; Kob] at each ω [rad/sample], so that
    /// S = I + G and T = −G (module docs).
    pub fn response(&self, omegas: &[f64]) -> Vec<Option<DMatrix<C64>>> {
        let r = Resolvent::new(&self.a, &self.b, &self.c);
        omegas.iter().map(|&w| r.eval(w)).collect()
    }

    /// σ_max, σ_min of S and T at each ω [rad/sample]. A frequency that hits a loop
    /// eigenvalue exactly gives infinite values.
    pub fn sigma(&self, omegas: &[f64]) -> Vec<SigmaPoint> {
        let r = Resolvent::new(&self.a, &self.b, &self.c);
        omegas.iter().map(|&omega| sigma_at(&r, omega)).collect()
    }

    /// Peaks max_ω σ_max(S) and max_ω σ_max(T) on the grid `omegas`, each refined by a
    /// golden-section search between the neighbours of the best grid point. Returns
    /// ((ω, ‖S‖∞), (ω, ‖T‖∞)).
    pub fn peaks(&self, omegas: &[f64]) -> ((f64, f64), (f64, f64)) {
        let r = Resolvent::new(&self.a, &self.b, &self.c);
        let pts: Vec<SigmaPoint> = omegas.iter().map(|&w| sigma_at(&r, w)).collect();
        let refine = |get: &dyn Fn(&SigmaPoint) -> f64| -> (f64, f64) {
            let (i, best) = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i, get(p)))
                .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
            let lo = omegas[i.saturating_sub(1)];
            let hi = omegas[(i + 1).min(omegas.len() - 1)];
            let f = |w: f64| get(&sigma_at(&r, w));
            let (w, v) = golden_max(&f, lo, hi, 40);
            if v > best { (w, v) } else { (omegas[i], best) }
        };
        (refine(&|p| p.s_max), refine(&|p| p.t_max))
    }

    /// RMS per channel of the periodic steady-state tracking error e = −S r for a
    /// reference with period N given by one period of samples `r[k][channel]`, k = 0..N:
    /// by the DFT, e_k = −S(e^{j2πk/N}) r_k (the loop must be stable; exact for the sampled
    /// loop, so it equals what a long time-domain run converges to).
    pub fn periodic_error_rms(&self, r: &[Vec<f64>]) -> Option<Vec<f64>> {
        let n = r.len();
        let m = self.c.nrows();
        if n == 0 || r.iter().any(|x| x.len() != m) {
            return None;
        }
        let res = Resolvent::new(&self.a, &self.b, &self.c);
        let mut energy = vec![0.0; m];
        // Real signal: bins k and N − k are conjugate; use k = 0..=N/2 with weights.
        for k in 0..=n / 2 {
            let w = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let g = res.eval(w)?;
            let mut rk = vec![C64::new(0.0, 0.0); m];
            for (t, rt) in r.iter().enumerate() {
                let ph = C64::from_polar(1.0, -w * t as f64);
                for j in 0..m {
                    rk[j] += ph * rt[j];
                }
            }
            let weight = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            for i in 0..m {
                // e = −(I + G) r
                let mut e = -rk[i];
                for j in 0..m {
                    e -= g[(i, j)] * rk[j];
                }
                energy[i] += weight * e.norm_sqr();
            }
        }
        Some(
            energy
                .iter()
                .map(|e| (e / (n as f64 * n as f64)).sqrt())
                .collect(),
        )
    }

    /// RMS gain (H2 norm) from white measurement noise to the tracking error, per error
    /// channel: with unit-variance white noise on every measurement, e_i has the standard
    /// deviation sqrt((C P Cᵀ)_ii), P = Σ_k Acl^k B Bᵀ (Acl^k)ᵀ the solution of the discrete
    /// Lyapunov equation P = Acl P Aclᵀ + B Bᵀ, solved by doubling (Smith's method). This
    /// is the noise part of e = S (w − r) − T n. `None` if the loop is not stable or the
    /// doubling does not converge.
    pub fn noise_gains(&self) -> Option<Vec<f64>> {
        let mut ak = self.a.clone();
        let mut p = &self.b * self.b.transpose();
        for _ in 0..64 {
            let inc = &ak * &p * ak.transpose();
            let (ni, np) = (inc.norm(), p.norm());
            if !ni.is_finite() || ni > 1e200 {
                return None;
            }
            p += &inc;
            if ni <= 1e-16 * np {
                let cpc = &self.c * &p * self.c.transpose();
                return Some((0..cpc.nrows()).map(|i| cpc[(i, i)].sqrt()).collect());
            }
            ak = &ak * &ak;
        }
        None
    }
}
