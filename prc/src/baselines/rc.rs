//! The classical plug-in repetitive controller ([`PlugInRc`]) on top of a [`Pid`].
//!
//! The repetitive part adds v to the PID's move,
//!
//!   v(k) = Σ_i q_i v(k − N + i) + Σ_i H_i e(k − N + i),   i = −N/2 … N/2 − 1,
//!
//! i.e. v = z^−N (Q v + H e): the delay chain z^−N of one period is the internal model of
//! every harmonic of the period, Q a zero-phase low pass and H = Q·L with the learning
//! filter L = kr·Ps_model⁻¹, the inverse of the nominal process sensitivity
//! Ps = (I + G C)⁻¹ G of the PID loop (v → e is −Ps). Both are non-causal FIR filters of
//! one period's length; they act on the previous period (the newest sample used is
//! k − N/2), so the controller stays causal. They are designed by frequency sampling on
//! the N harmonics ω_h = 2πh/N: Q_h = 1 up to harmonic `pass`, a raised cosine down to 0 at
//! `stop`, 0 above; H_h = Q_h·kr·Ps_model(ω_h)⁻¹. At the harmonics the FIR responses are
//! exactly these values.
//!
//! With e = d − Ps v (d the periodic error of the PID loop), one period maps the error's
//! deviation from its limit by M(ω) = Q(ω)·I − H(ω)·Ps_true(ω): on the model
//! M(ω_h) = Q_h (1 − kr). The loop is stable if the PID loop is and
//! max_ω σ_max(M(e^{jω})) < 1 (small gain for z^−N M; [`PlugInRc::index`]); each harmonic
//! then decays per period by about the eigenvalues of M(ω_h). Where Q = 0 nothing is
//! learned (the error of the PID loop stays), which is how the model's phase errors above
//! the cut-off are kept out of the learning.
//!
//! The DC harmonic is left to the PID's integrator (Ps(1) = 0 with integral action: there
//! is nothing to learn), so with ki ≠ 0 Q_0 = H_0 = 0.

use nalgebra::DMatrix;

use super::{Baseline, Pid};
use crate::analysis::{C64, Resolvent, singular_values};
use crate::closed_loop::{DiscretePlant, spectral_radius};

/// Tuning of [`PlugInRc`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcParams {
    /// Learning gain kr (0 < kr < 2 on the model; 1 = learn a period's error at once).
    pub kr: f64,
    /// Last harmonic with Q = 1.
    pub pass: usize,
    /// First harmonic with Q = 0 (≤ N/2; > `pass`).
    pub stop: usize,
}

/// The plug-in repetitive controller (module docs).
#[derive(Clone, Debug)]
pub struct PlugInRc {
    pid: Pid,
    n: usize,
    m: usize,
    /// Q taps, q[t] for i = t − N/2.
    q: Vec<f64>,
    /// H taps, m×m row-major per tap, h[t·m² ..] for i = t − N/2.
    h: Vec<f64>,
    /// e(j) and v(j), m values each, in rings of 2N samples.
    e_ring: Vec<f64>,
    v_ring: Vec<f64>,
    /// Index of the move u(k) held now.
    k: usize,
    u: Vec<f64>,
    v: Vec<f64>,
}

/// Process sensitivity Ps = (I + G C)⁻¹ G at one frequency.
pub fn process_sensitivity(g: &DMatrix<C64>, c: &DMatrix<C64>) -> Option<DMatrix<C64>> {
    let m = g.nrows();
    (DMatrix::identity(m, m) + g * c).lu().solve(g)
}

/// Q_h of the raised-cosine low pass at harmonic h (module docs).
fn q_design(h: usize, p: &RcParams, integral: bool) -> f64 {
    if h == 0 && integral {
        0.0
    } else if h <= p.pass {
        1.0
    } else if h >= p.stop {
        0.0
    } else {
        let x = (h - p.pass) as f64 / (p.stop - p.pass) as f64;
        0.5 * (1.0 + (std::f64::consts::PI * x).cos())
    }
}

impl PlugInRc {
    /// The repetitive part `params` for the period of `n` samples (even) on top of `pid`,
    /// designed for the model (Am, Bm, Cm) of the PID. `None` if Ps_model is singular at
    /// a harmonic that Q passes, or `stop` is not in (`pass`, N/2].
    pub fn new(
        pid: Pid,
        params: RcParams,
        n: usize,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
    ) -> Option<Self> {
        if n < 4 || !n.is_multiple_of(2) || params.stop <= params.pass || params.stop > n / 2 {
            return None;
        }
        let m = b.ncols();
        let integral = pid.gains().ki != 0.0;
        let gm = Resolvent::new(a, b, c);
        // Bins h = 0 … N/2 (the rest are conjugates): Q_h real, H_h complex m×m.
        let mut qb = vec![0.0; n / 2 + 1];
        let mut hb = vec![DMatrix::from_element(m, m, C64::new(0.0, 0.0)); n / 2 + 1];
        for h in 0..=n / 2 {
            qb[h] = q_design(h, &params, integral);
            if qb[h] == 0.0 {
                continue;
            }
            let w = 2.0 * std::f64::consts::PI * h as f64 / n as f64;
            let ps = process_sensitivity(&gm.eval(w)?, &pid.controller_response(w))?;
            hb[h] = ps.try_inverse()? * C64::new(qb[h] * params.kr, 0.0);
        }
        // Inverse DFT to the taps i = −N/2 … N/2 − 1 (real: bins h and N − h conjugate).
        let mut q = vec![0.0; n];
        let mut htaps = vec![0.0; n * m * m];
        for t in 0..n {
            let i = t as f64 - (n / 2) as f64;
            let mut qs = 0.0;
            let mut hs = DMatrix::from_element(m, m, 0.0);
            for h in 0..=n / 2 {
                let mult = if h == 0 || 2 * h == n { 1.0 } else { 2.0 };
                // H(e^{jω_h}) = Σ_i H_i e^{jω_h i} needs H_i = (1/N) Σ_h H_h e^{−jω_h i}.
                let z = C64::from_polar(
                    mult / n as f64,
                    -2.0 * std::f64::consts::PI * (h as f64) * i / n as f64,
                );
                qs += (z * qb[h]).re;
                hs += hb[h].map(|x| (x * z).re);
            }
            q[t] = qs;
            for r in 0..m {
                for s in 0..m {
                    htaps[t * m * m + r * m + s] = hs[(r, s)];
                }
            }
        }
        let u = pid.u().to_vec();
        Some(Self {
            pid,
            n,
            m,
            q,
            h: htaps,
            e_ring: vec![0.0; 2 * n * m],
            v_ring: vec![0.0; 2 * n * m],
            k: 0,
            u,
            v: vec![0.0; m],
        })
    }

    /// The underlying PID.
    pub fn pid(&self) -> &Pid {
        &self.pid
    }

    /// Q(e^{jω}) and H(e^{jω}) of the FIR taps (module docs).
    pub fn filters(&self, omega: f64) -> (f64, DMatrix<C64>) {
        let m = self.m;
        let mut q = C64::new(0.0, 0.0);
        let mut h = DMatrix::from_element(m, m, C64::new(0.0, 0.0));
        for t in 0..self.n {
            let i = t as f64 - (self.n / 2) as f64;
            // z^i: the tap i acts on sample k − N + i.
            let z = C64::from_polar(1.0, omega * i);
            q += z * self.q[t];
            for r in 0..m {
                for s in 0..m {
                    h[(r, s)] += z * self.h[t * m * m + r * m + s];
                }
            }
        }
        // Q is zero-phase by design: the imaginary part is rounding.
        (q.re, h)
    }

    /// The period map M(ω) = Q(ω) I − H(ω) Ps(ω) for the process sensitivity `ps` of the
    /// true PID loop at ω (module docs).
    pub fn period_map(&self, omega: f64, ps: &DMatrix<C64>) -> DMatrix<C64> {
        let (q, h) = self.filters(omega);
        DMatrix::identity(self.m, self.m) * C64::new(q, 0.0) - h * ps
    }

    /// The stability index on the true plant `plant`: the PID loop's spectral radius if it
    /// is ≥ 1, else max over `omegas` of σ_max(M(e^{jω})) (< 1: stable, a sufficient
    /// condition). `None` if an eigenvalue or frequency response fails.
    pub fn index(&self, plant: &DiscretePlant, omegas: &[f64]) -> Option<f64> {
        let rho = spectral_radius(&self.pid.closed_loop(plant))?;
        if rho >= 1.0 {
            return Some(rho);
        }
        let g = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&plant.gain));
        let res = Resolvent::new(&plant.a, &(&plant.b * g), &plant.c);
        let mut worst: f64 = 0.0;
        for &w in omegas {
            let ps = process_sensitivity(&res.eval(w)?, &self.pid.controller_response(w))?;
            worst = worst.max(singular_values(&self.period_map(w, &ps)).0);
        }
        Some(worst)
    }
}

impl Baseline for PlugInRc {
    fn u(&self) -> &[f64] {
        &self.u
    }

    fn step(&mut self, y: &[f64], r: &[f64]) {
        let (n, m) = (self.n, self.m);
        let len = 2 * n;
        let slot = |j: usize| (j % len) * m;
        let at = slot(self.k);
        for j in 0..m {
            self.e_ring[at + j] = r[j] - y[j];
        }
        self.pid.step(y, r);
        self.k += 1;
        // v(k) for the new k: samples k − 3N/2 … k − N/2 − 1, all known.
        self.v.iter_mut().for_each(|x| *x = 0.0);
        for t in 0..n {
            let Some(j) = (self.k + t).checked_sub(n + n / 2) else {
                continue;
            };
            let s = slot(j);
            let hq = &self.h[t * m * m..(t + 1) * m * m];
            for a in 0..m {
                let mut acc = self.q[t] * self.v_ring[s + a];
                for b in 0..m {
                    acc += hq[a * m + b] * self.e_ring[s + b];
                }
                self.v[a] += acc;
            }
        }
        let at = slot(self.k);
        self.v_ring[at..at + m].copy_from_slice(&self.v);
        for ((u, p), v) in self.u.iter_mut().zip(self.pid.u()).zip(&self.v) {
            *u = p + v;
        }
    }
}
