//! Design analysis of the closed loop: eigenvalues, the sensitivity S and complementary
//! sensitivity T at the plant output, robustness margins and the noise amplification.
//!
//! The paper (abstract): "frequency response analysis based on the sensitivity and
//! complementary functions is used to demonstrate the characteristics of the repetitive
//! control system for disturbance rejection, reference following and measurement noise
//! attenuation". This module provides that analysis for any controller design
//! ([`Controller`]) against a *true* plant that may differ from the design model by
//! input gains and an input dead time (the ArmPlant FMU's `gain1`, `gain2`, `dead_time`).
//!
//! # The loop
//! The true plant is the continuous model (the ccf16 blocks) driven by
//! v(t) = G u(t − τ), G = diag(gain), sampled exactly: with τ = d·Ts + τf, 0 ≤ τf < Ts,
//! the piecewise-constant u gives (modified z-transform)
//!
//!   x(k+1) = Φ x(k) + Γ0 G u(k−d) + Γ1 G u(k−d−1),
//!   Φ = e^{A Ts}, Γ0 = Γ(Ts − τf), Γ1 = Γ(Ts) − Γ(Ts − τf), Γ(h) = ∫₀ʰ e^{As} ds B,
//!
//! a finite-dimensional discrete system (the delayed inputs are extra states), so every
//! margin below is exact for the sampled loop ([`sampled_plant`]). The controller is the
//! predictor observer (eq. 19) with the unconstrained move u = ũ − µ̂ = −Kz ẑ (eq. 18),
//! so the loop state [xp; ẑ] evolves by [`closed_loop_matrix`].
//!
//! # S and T
//! The controller sees y − r (eq. 19). With an output disturbance w (y = Cp xp + w) and
//! measurement noise n (the controller sees y + n), the tracking error e = y − r is
//!
//!   e = S (w − r) − T n,  S = (I + P K)⁻¹,  T = I − S = (I + P K)⁻¹ P K,
//!
//! where u = −K(z)(y − r) is the controller. K(z) has the internal-model poles on the unit
//! circle (the controller's state matrix is block triangular with Ad on its diagonal), so
//! S is *not* computed as (I + PK)⁻¹ with K(e^{jω}) singular there. Instead
//! G(z) = [Cp 0] (zI − Acl)⁻¹ [0; Kob] of the stable closed loop gives S = I + G and
//! T = −G ([`ClosedLoop::response`]); S has exact zeros at the embedded harmonics
//! (the internal model principle, Francis and Wonham 1976), whatever the plant.
//! G is evaluated through one Hessenberg reduction Acl = Q H Qᵀ and an O(n²) Hessenberg
//! solve per frequency (Laub 1981).
//!
//! # Margins and noise
//! [`margins`] scans a uniform input-gain factor and the input dead time and bisects the
//! first crossing of the spectral radius through 1. [`ClosedLoop::noise_gains`] is the H2
//! norm (RMS gain) from white measurement noise to the tracking error, from the discrete
//! Lyapunov equation solved by doubling.
#![warn(missing_docs)]

use crate::closed_loop::{DiscretePlant, closed_loop_matrix, eigenvalues, spectral_radius};
use crate::controller::Controller;
use crate::discretize::zoh_siso;
use crate::realization::BlockStateSpace;
use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

/// Complex number type of the frequency responses.
pub type C64 = Complex<f64>;

/// Why an analysis could not be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// A perturbation or option value out of range.
    #[error("{name} = {value}: must be {allowed}")]
    Value {
        /// The parameter (`gain1`, `dead_time`, `Ts`, …).
        name: String,
        /// The offending value.
        value: f64,
        /// The allowed range in words.
        allowed: &'static str,
    },
    /// The plant and the controller do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimensions(String),
    /// The QR iteration for the eigenvalues did not converge.
    #[error("the eigenvalue iteration did not converge ({0} states)")]
    Eigenvalues(usize),
    /// Margins need a stable loop to start from.
    #[error("the loop is unstable at the base point (spectral radius {0}); no margins")]
    UnstableBase(f64),
}

/// How the true plant differs from the design model: per-input gains and an input dead
/// time, as the ArmPlant FMU's `gain1`, `gain2`, `dead_time` (v = G u(t − τ)).
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Input gain per input (1 = nominal).
    pub gain: Vec<f64>,
    /// Input dead time τ [s], ≥ 0.
    pub dead_time: f64,
}

impl Perturbation {
    /// The nominal plant for `m` inputs: unit gains, no dead time.
    pub fn nominal(m: usize) -> Self {
        Self::uniform(m, 1.0, 0.0)
    }

    /// The same gain `g` on all `m` inputs and the dead time `dead_time`.
    pub fn uniform(m: usize, g: f64, dead_time: f64) -> Self {
        Self {
            gain: vec![g; m],
            dead_time,
        }
    }
}

fn value_error(name: &str, value: f64, allowed: &'static str) -> AnalysisError {
    AnalysisError::Value {
        name: name.to_string(),
        value,
        allowed,
    }
}

/// The true plant, sampled exactly at `ts` with the input gains and the input dead time of
/// `pert` (module docs: Φ, Γ0, Γ1 per block, the delayed inputs u(k−1), …, u(k−L) as extra
/// states, L = d + 1 if τf > 0 else d). A dead time within 1e-9·Ts of a whole number of
/// samples counts as that whole number. The gains are returned in
/// [`DiscretePlant::gain`] (they act on u before the delay line, so `b·G` is exact).
pub fn sampled_plant(
    model: &BlockStateSpace,
    ts: f64,
    pert: &Perturbation,
) -> Result<DiscretePlant, AnalysisError> {
    let (p, m) = (model.n_outputs, model.n_inputs);
    if !(ts.is_finite() && ts > 0.0) {
        return Err(value_error("Ts", ts, "finite and > 0 [s]"));
    }
    if pert.gain.len() != m {
        return Err(AnalysisError::Dimensions(format!(
            "{} gains for a plant with {m} inputs",
            pert.gain.len()
        )));
    }
    for (j, &g) in pert.gain.iter().enumerate() {
        if !g.is_finite() {
            return Err(value_error(&format!("gain{}", j + 1), g, "finite"));
        }
    }
    let tau = pert.dead_time;
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(value_error("dead_time", tau, "finite and >= 0 [s]"));
    }
    let ratio = tau / ts;
    let (d, frac) = if (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0) {
        (ratio.round() as usize, 0.0)
    } else {
        let d = ratio.floor();
        (d as usize, tau - d * ts)
    };
    let l = d + usize::from(frac > 0.0);
    let n = model.n_states();
    let nx = n + l * m;
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, m);
    let mut c = DMatrix::zeros(p, nx);
    let mut off = 0;
    for blk in &model.blocks {
        let k = blk.n_states();
        let j = blk.input;
        let (phi, g_full) = zoh_siso(&blk.a, &blk.b, ts);
        let g0 = if frac > 0.0 {
            zoh_siso(&blk.a, &blk.b, ts - frac).1
        } else {
            g_full.clone()
        };
        a.view_mut((off, off), (k, k)).copy_from(&phi);
        // Γ0 acts on u(k−d): the input itself (d = 0) or the delay state w_d.
        if d == 0 {
            b.view_mut((off, j), (k, 1)).copy_from(&g0);
        } else {
            a.view_mut((off, n + (d - 1) * m + j), (k, 1))
                .copy_from(&g0);
        }
        // Γ1 acts on u(k−d−1) = w_{d+1}.
        if frac > 0.0 {
            a.view_mut((off, n + d * m + j), (k, 1))
                .copy_from(&(&g_full - &g0));
        }
        c.view_mut((blk.output, off), (1, k)).copy_from(&blk.c);
        off += k;
    }
    // Delay line: w_1(k+1) = u(k), w_i(k+1) = w_{i−1}(k).
    if l > 0 {
        for j in 0..m {
            b[(n + j, j)] = 1.0;
            for i in 1..l {
                a[(n + i * m + j, n + (i - 1) * m + j)] = 1.0;
            }
        }
    }
    Ok(DiscretePlant {
        a,
        b,
        c,
        gain: pert.gain.clone(),
    })
}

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

/// σ_max and σ_min of S(e^{jω}) and T(e^{jω}) at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPoint {
    /// ω [rad/sample] (f = ω/(2π Ts) Hz).
    pub omega: f64,
    /// Largest singular value of S.
    pub s_max: f64,
    /// Smallest singular value of S.
    pub s_min: f64,
    /// Largest singular value of T.
    pub t_max: f64,
    /// Smallest singular value of T.
    pub t_min: f64,
}

/// Singular values (σ_max, σ_min) of a 2×2 complex matrix M = [[a, b], [c, d]] in closed
/// form: σ² are the eigenvalues of the Hermitian M Mᴴ = [[p, q], [q̄, s]] with
/// p = |a|² + |b|², s = |c|² + |d|², q = a c̄ + b d̄, i.e.
/// σ_max² = (p + s)/2 + √(((p − s)/2)² + |q|²) (no cancellation under the root), and
/// σ_min = |det M| / σ_max (no cancellation either).
pub fn singular_values_2x2(m: [[C64; 2]; 2]) -> (f64, f64) {
    let [[a, b], [c, d]] = m;
    let p = a.norm_sqr() + b.norm_sqr();
    let s = c.norm_sqr() + d.norm_sqr();
    let q = a * c.conj() + b * d.conj();
    let h = 0.5 * (p - s);
    let s_max = (0.5 * (p + s) + h.hypot(q.norm())).sqrt();
    let det = (a * d - b * c).norm();
    let s_min = if s_max > 0.0 { det / s_max } else { 0.0 };
    (s_max, s_min)
}

/// Singular values (σ_max, σ_min) of a square complex matrix: closed form for 2×2,
/// otherwise nalgebra's SVD.
pub fn singular_values(m: &DMatrix<C64>) -> (f64, f64) {
    if m.shape() == (2, 2) {
        return singular_values_2x2([[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]);
    }
    let sv = m.clone().singular_values();
    (sv.max(), sv.min())
}

/// Precomputed Hessenberg form for repeated evaluations of C (zI − A)⁻¹ B.
#[derive(Debug, Clone)]
pub struct Resolvent {
    n: usize,
    /// H, row-major.
    h: Vec<f64>,
    /// Qᵀ B, row-major n × m.
    qtb: Vec<f64>,
    /// C Q, p × n.
    cq: DMatrix<f64>,
    m: usize,
}

impl Resolvent {
    /// Reduces A = Q H Qᵀ once (Householder, backward stable).
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        let (q, h) = nalgebra::linalg::Hessenberg::new(a.clone()).unpack();
        let qtb_m = q.transpose() * b;
        let m = b.ncols();
        let mut hv = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                hv[i * n + j] = h[(i, j)];
            }
        }
        let mut qtb = vec![0.0; n * m];
        for i in 0..n {
            for j in 0..m {
                qtb[i * m + j] = qtb_m[(i, j)];
            }
        }
        Self {
            n,
            h: hv,
            qtb,
            cq: c * q,
            m,
        }
    }

    /// C (zI − A)⁻¹ B at z = e^{jω}: Gaussian elimination with partial pivoting on the
    /// upper Hessenberg zI − H (pivoting between adjacent rows only), O(n²) per call.
    /// Returns `None` if zI − H is exactly singular (z an eigenvalue).
    pub fn eval(&self, omega: f64) -> Option<DMatrix<C64>> {
        let (n, m) = (self.n, self.m);
        let z = C64::from_polar(1.0, omega);
        let mut w: Vec<C64> = self.h.iter().map(|&x| C64::new(-x, 0.0)).collect();
        for i in 0..n {
            w[i * n + i] += z;
        }
        let mut x: Vec<C64> = self.qtb.iter().map(|&v| C64::new(v, 0.0)).collect();
        for k in 0..n.saturating_sub(1) {
            let (r0, r1) = (k * n, (k + 1) * n);
            if w[r1 + k].norm_sqr() > w[r0 + k].norm_sqr() {
                for j in k..n {
                    w.swap(r0 + j, r1 + j);
                }
                for j in 0..m {
                    x.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let piv = w[r0 + k];
            if piv == C64::new(0.0, 0.0) {
                continue;
            }
            let l = w[r1 + k] / piv;
            if l != C64::new(0.0, 0.0) {
                w[r1 + k] = C64::new(0.0, 0.0);
                for j in k + 1..n {
                    let v = w[r0 + j];
                    w[r1 + j] -= l * v;
                }
                for j in 0..m {
                    let v = x[k * m + j];
                    x[(k + 1) * m + j] -= l * v;
                }
            }
        }
        for k in (0..n).rev() {
            let piv = w[k * n + k];
            if piv == C64::new(0.0, 0.0) {
                return None;
            }
            for j in 0..m {
                let mut acc = x[k * m + j];
                for i in k + 1..n {
                    acc -= w[k * n + i] * x[i * m + j];
                }
                x[k * m + j] = acc / piv;
            }
        }
        let p = self.cq.nrows();
        let mut g = DMatrix::from_element(p, m, C64::new(0.0, 0.0));
        for r in 0..p {
            for i in 0..n {
                let cqi = self.cq[(r, i)];
                if cqi != 0.0 {
                    for j in 0..m {
                        g[(r, j)] += x[i * m + j] * cqi;
                    }
                }
            }
        }
        Some(g)
    }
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

fn sigma_at(r: &Resolvent, omega: f64) -> SigmaPoint {
    match r.eval(omega) {
        Some(g) => {
            let mut s = g.clone();
            for i in 0..s.nrows().min(s.ncols()) {
                s[(i, i)] += C64::new(1.0, 0.0);
            }
            let (s_max, s_min) = singular_values(&s);
            let (t_max, t_min) = singular_values(&g);
            SigmaPoint {
                omega,
                s_max,
                s_min,
                t_max,
                t_min,
            }
        }
        None => SigmaPoint {
            omega,
            s_max: f64::INFINITY,
            s_min: f64::INFINITY,
            t_max: f64::INFINITY,
            t_min: f64::INFINITY,
        },
    }
}

/// Golden-section search for the maximum of `f` on [lo, hi].
fn golden_max(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, iterations: usize) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    if fc > fd { (c, fc) } else { (d, fd) }
}

/// Frequencies [Hz] for a plot of S and T on a log axis: `per_decade` log-spaced points
/// from two decades below the fundamental 1/period up to the Nyquist frequency 1/(2 Ts),
/// plus each harmonic k/period (k = 1..=harmonics) exactly and points at
/// f_k·(1 ± 10⁻ʲ), j = 1..=6, so that the notches of S are resolved.
pub fn frequency_grid(ts: f64, period: f64, harmonics: usize, per_decade: usize) -> Vec<f64> {
    let f0 = 1.0 / period;
    let nyq = 0.5 / ts;
    let lo = f0 / 100.0;
    let decades = (nyq / lo).log10();
    let n = (decades * per_decade as f64).ceil() as usize;
    let mut f: Vec<f64> = (0..n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .collect();
    f.push(nyq);
    for k in 1..=harmonics {
        let fk = k as f64 / period;
        if fk >= nyq {
            break;
        }
        f.push(fk);
        for j in 1..=6 {
            let d = 10f64.powi(-j);
            f.push(fk * (1.0 - d));
            if fk * (1.0 + d) < nyq {
                f.push(fk * (1.0 + d));
            }
        }
    }
    f.retain(|&x| x > 0.0 && x <= nyq);
    f.sort_by(f64::total_cmp);
    f.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * b.abs());
    f
}

/// A margin found by scanning: the first parameter value where the loop loses stability,
/// or the end of the scan range if it never did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// The loop is stable up to (not including) this value, unstable just beyond it.
    At(f64),
    /// Stable over the whole scan up to this value.
    Beyond(f64),
}

impl Bound {
    /// The value (the crossing or the end of the scan).
    pub fn value(&self) -> f64 {
        match *self {
            Bound::At(v) | Bound::Beyond(v) => v,
        }
    }
}

/// Scan points and resolution of [`margins`].
#[derive(Debug, Clone, PartialEq)]
pub struct MarginOptions {
    /// Uniform gain factors scanned downwards from 1, decreasing.
    pub gains_down: Vec<f64>,
    /// Uniform gain factors scanned upwards from 1, increasing.
    pub gains_up: Vec<f64>,
    /// Dead times [s] scanned upwards from 0, increasing.
    pub dead_times: Vec<f64>,
    /// Relative resolution of the bisection.
    pub rel_tol: f64,
}

impl Default for MarginOptions {
    /// Fine near the nominal point, coarser away from it: gains 0.99 … 0.01 and
    /// 1.01 … 100, dead times 0.5 ms … 1 s; bisection to a relative 1e-4.
    fn default() -> Self {
        Self {
            gains_down: vec![
                0.99, 0.97, 0.95, 0.9, 0.8, 0.7, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.01,
            ],
            gains_up: vec![
                1.01, 1.03, 1.05, 1.1, 1.2, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 5.0, 7.5, 10.0,
                20.0, 50.0, 100.0,
            ],
            dead_times: [
                0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0, 75.0,
                90.0, 105.0, 120.0, 140.0, 160.0, 200.0, 250.0, 300.0, 400.0, 500.0, 700.0, 1000.0,
            ]
            .iter()
            .map(|ms| ms * 1e-3)
            .collect(),
            rel_tol: 1e-4,
        }
    }
}

/// Robustness margins of a loop ([`margins`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Spectral radius at the base point.
    pub rho: f64,
    /// Smallest uniform gain factor of the stable interval around 1.
    pub gain_low: Bound,
    /// Largest uniform gain factor of the stable interval around 1.
    pub gain_high: Bound,
    /// Largest input dead time [s] such that every dead time in [0, it) is stable.
    pub dead_time: Bound,
    /// Number of spectral-radius evaluations used.
    pub evaluations: usize,
}

/// Spectral radius of `ctrl` with the true plant `model` sampled at the controller's Ts
/// and perturbed by `pert`.
pub fn loop_spectral_radius(
    ctrl: &Controller,
    model: &BlockStateSpace,
    pert: &Perturbation,
) -> Result<f64, AnalysisError> {
    let plant = sampled_plant(model, ctrl.config().ts, pert)?;
    ClosedLoop::new(ctrl, &plant)?.spectral_radius()
}

/// Robustness margins by scanning + bisection on the spectral radius of the exact sampled
/// loop ([`sampled_plant`]): the interval [gain_low, gain_high] of a uniform factor g on
/// the base gains (at the base dead time) containing g = 1 on which the loop is stable,
/// and the largest input dead time τ (at the base gains) such that the loop is stable for
/// every dead time in [0, τ). The scan over the points of `opts` finds the first loss of
/// stability seen from the base point, which is then bisected; a window of instability
/// narrower than a scan step can be missed.
pub fn margins(
    ctrl: &Controller,
    model: &BlockStateSpace,
    base: &Perturbation,
    opts: &MarginOptions,
) -> Result<Margins, AnalysisError> {
    margins_of(
        &mut |g: f64, tau: f64| {
            let pert = Perturbation {
                gain: base.gain.iter().map(|x| x * g).collect(),
                dead_time: tau,
            };
            loop_spectral_radius(ctrl, model, &pert)
        },
        base.dead_time,
        opts,
    )
}

/// The scan + bisection of [`margins`] for any loop: `index(g, τ)` is < 1 exactly where
/// the loop with the uniform gain factor g and the input dead time τ is stable (the
/// spectral radius, or a sufficient small-gain index); `tau0` is the base dead time.
pub fn margins_of(
    index: &mut dyn FnMut(f64, f64) -> Result<f64, AnalysisError>,
    tau0: f64,
    opts: &MarginOptions,
) -> Result<Margins, AnalysisError> {
    let mut evaluations = 0usize;
    let mut rho = |g: f64, tau: f64| -> Result<f64, AnalysisError> {
        evaluations += 1;
        index(g, tau)
    };
    let rho0 = rho(1.0, tau0)?;
    if rho0 >= 1.0 {
        return Err(AnalysisError::UnstableBase(rho0));
    }
    let tol = opts.rel_tol;
    // Bisection between a stable `s` and an unstable `u` point of a 1-D parameter.
    let bisect = |f: &mut dyn FnMut(f64) -> Result<f64, AnalysisError>,
                  mut s: f64,
                  mut u: f64|
     -> Result<f64, AnalysisError> {
        while (u - s).abs() > tol * s.abs().max(u.abs()).max(1e-3) {
            let mid = 0.5 * (s + u);
            if f(mid)? < 1.0 {
                s = mid;
            } else {
                u = mid;
            }
        }
        Ok(0.5 * (s + u))
    };
    let mut scan_gain = |points: &[f64]| -> Result<Bound, AnalysisError> {
        let mut s = 1.0;
        for &next in points {
            if rho(next, tau0)? >= 1.0 {
                let mut f = |g: f64| rho(g, tau0);
                return Ok(Bound::At(bisect(&mut f, s, next)?));
            }
            s = next;
        }
        Ok(Bound::Beyond(s))
    };
    let gain_low = scan_gain(&opts.gains_down)?;
    let gain_high = scan_gain(&opts.gains_up)?;
    let mut s = 0.0;
    let mut dead_time = Bound::Beyond(0.0);
    for &next in &opts.dead_times {
        if rho(1.0, next)? >= 1.0 {
            let mut f = |tau: f64| rho(1.0, tau);
            dead_time = Bound::At(bisect(&mut f, s, next)?);
            break;
        }
        s = next;
        dead_time = Bound::Beyond(s);
    }
    Ok(Margins {
        rho: rho0,
        gain_low,
        gain_high,
        dead_time,
        evaluations,
    })
}

/// The eigenvalue-free check of a time-domain run: the growth factor per sample of the
/// free response x(k+1) = A x(k) from `x0` over the second half of `steps` samples,
/// (‖x(steps)‖/‖x(steps/2)‖)^(2/steps), so that the transient of the faster modes is
/// gone. For a generic x0 it tends to the spectral radius.
pub fn growth_rate(a: &DMatrix<f64>, x0: &DVector<f64>, steps: usize) -> f64 {
    let mut x = x0.clone();
    let mut log_norm = x.norm().ln();
    let half = steps / 2;
    let mut at_half = log_norm;
    for k in 1..=steps {
        x = a * &x;
        let nx = x.norm();
        log_norm += nx.ln();
        x /= nx;
        if k == half {
            at_half = log_norm;
        }
    }
    ((log_norm - at_half) / (steps - half) as f64).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singular_values_closed_form_matches_svd() {
        let c = |re: f64, im: f64| C64::new(re, im);
        for m in [
            [[c(1.0, 0.0), c(0.0, 0.0)], [c(0.0, 0.0), c(1e-9, 0.0)]],
            [[c(0.3, -1.2), c(2.0, 0.5)], [c(-0.7, 0.1), c(0.05, 3.0)]],
            [[c(1.0, 1.0), c(1.0, 1.0)], [c(1.0, 1.0), c(1.0, 1.0)]],
            [[c(0.0, 0.0), c(0.0, 0.0)], [c(0.0, 0.0), c(0.0, 0.0)]],
        ] {
            let (smax, smin) = singular_values_2x2(m);
            let dm = DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]]);
            let sv = dm.singular_values();
            assert!((smax - sv.max()).abs() <= 1e-14 * sv.max().max(1e-300));
            assert!((smin - sv.min()).abs() <= 1e-14 * sv.max().max(1e-300) + 1e-300);
        }
    }

    #[test]
    fn hessenberg_resolvent_matches_dense_solve() {
        let n = 7;
        let a = DMatrix::from_fn(n, n, |i, j| ((i * 3 + j * 5) % 7) as f64 / 10.0 - 0.3);
        let b = DMatrix::from_fn(n, 2, |i, j| (i + 2 * j) as f64 / 5.0 - 0.5);
        let c = DMatrix::from_fn(2, n, |i, j| ((i + j) % 3) as f64 - 1.0);
        let r = Resolvent::new(&a, &b, &c);
        for omega in [0.0, 0.3, 1.7, std::f64::consts::PI] {
            let z = C64::from_polar(1.0, omega);
            let zi = DMatrix::from_diagonal_element(n, n, z) - a.map(|x| C64::new(x, 0.0));
            let x = zi.lu().solve(&b.map(|x| C64::new(x, 0.0))).unwrap();
            let g = c.map(|x| C64::new(x, 0.0)) * x;
            let h = r.eval(omega).unwrap();
            assert!((g - h).norm() <= 1e-12, "omega = {omega}");
        }
    }

    #[test]
    fn grid_contains_harmonics_and_nyquist() {
        let f = frequency_grid(0.05, 20.0, 3, 50);
        for k in 1..=3 {
            assert!(f.iter().any(|&x| x == k as f64 / 20.0));
        }
        assert_eq!(*f.last().unwrap(), 10.0);
        assert!(f.windows(2).all(|w| w[0] < w[1]));
    }
}
