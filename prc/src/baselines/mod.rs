//! Classical baselines for the same arm, reference and sampling as the predictive
//! repetitive controller, as plain functions of the exact sampled loop (no FMU):
//!
//! - [`Pid`]: decoupled PID, u(k+1) = u_ff(k+1) + K0·(kp e(k) + ki Σ e + kd (e(k) − e(k−1))),
//!   K0 = Gm(1)⁻¹ the inverse DC gain of the design model, with the model-inversion
//!   feedforward u_ff = Gm(e^{jω_h})⁻¹ r_h for the harmonics h = 0..=H of the periodic
//!   reference (the periodic steady state of the inverse: no unstable inverse is ever
//!   run in time).
//! - [`PlugInRc`]: the classical plug-in repetitive controller on top of that PID: a delay
//!   chain z^−N of one period (the internal model of every harmonic up to Nyquist), a
//!   zero-phase low-pass Q(z) = (z + 2 + z⁻¹)/4 applied to what the chain returns, and a
//!   phase lead z^m with a learning gain kr·K0:
//!   v(k) = Q[v(k−N) + kr K0 e(k−N+m)], u = u_PID + v.
//!
//! Both use the one-sample computational delay of the PrcController FMU: u(k) is known at
//! t_k before y(k) is, and y(k) enters u(k+1). [`simulate`] runs either against a
//! [`DiscretePlant`] (`crate::analysis::sampled_plant`: input gain, dead time, and a
//! frequency-scaled model), started at rest at r(0).

use nalgebra::{DMatrix, DVector};

use crate::analysis::{C64, Resolvent};
use crate::closed_loop::DiscretePlant;

/// A controller stepped at t_k: returns u(k) (computed before y(k)), then takes y(k), r(k).
pub trait Baseline {
    /// u(k), the move applied over [t_k, t_k+1].
    fn u(&self) -> &[f64];
    /// Reads y(k) and r(k) and computes u(k+1).
    fn step(&mut self, y: &[f64], r: &[f64]);
}

/// Gains of [`Pid`] (per sample: ki multiplies the running sum, kd the first difference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain per sample.
    pub ki: f64,
    /// Derivative gain per sample.
    pub kd: f64,
}

/// Decoupled PID with model-inversion feedforward (module docs).
#[derive(Clone, Debug)]
pub struct Pid {
    k0: DMatrix<f64>,
    gains: PidGains,
    /// u_ff over one period, u_ff[k mod N].
    uff: Vec<DVector<f64>>,
    sum: DVector<f64>,
    e_prev: DVector<f64>,
    k: usize,
    u: Vec<f64>,
    /// Fed back through the feedback path only (without u_ff).
    u_fb: DVector<f64>,
}

/// Gm(1) = Cm (I − Am)⁻¹ Bm.
pub fn dc_gain(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    Some(c * (DMatrix::identity(n, n) - a).lu().solve(b)?)
}

/// The periodic input u_ff with Gm u_ff = r for the harmonics 0..=`harmonics` of the
/// periodic `r` (one period, r[k] per sample), by the DFT: U_h = Gm(e^{jω_h})⁻¹ R_h.
pub fn inverse_feedforward(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    r: &[Vec<f64>],
    harmonics: usize,
) -> Option<Vec<DVector<f64>>> {
    let n = r.len();
    let m = b.ncols();
    let res = Resolvent::new(a, b, c);
    let mut uff = vec![DVector::zeros(m); n];
    for h in 0..=harmonics.min(n / 2) {
        let w = 2.0 * std::f64::consts::PI * h as f64 / n as f64;
        // R_h = (1/N) Σ r(k) e^{−jωk}
        let mut rh = DVector::from_element(m, C64::new(0.0, 0.0));
        for (k, rk) in r.iter().enumerate() {
            let z = C64::from_polar(1.0 / n as f64, -w * k as f64);
            for j in 0..m {
                rh[j] += z * rk[j];
            }
        }
        let g = res.eval(w)?;
        let uh = g.lu().solve(&rh)?;
        // Real signal: h and N − h are conjugates (h = 0 and h = N/2 once).
        let mult = if h == 0 || 2 * h == n { 1.0 } else { 2.0 };
        for (k, v) in uff.iter_mut().enumerate() {
            let z = C64::from_polar(1.0, w * k as f64);
            for j in 0..m {
                v[j] += mult * (uh[j] * z).re;
            }
        }
    }
    Some(uff)
}

impl Pid {
    /// The PID for the design model (Am, Bm, Cm) and one period of the reference `r`
    /// (feedforward over `ff_harmonics` harmonics; 0 for none). Starts at rest at r(0):
    /// u(0) = u_ff(0) + (Gm(1)⁻¹ r(0) − u_ff(0)) held by the integrator.
    pub fn new(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        gains: PidGains,
        r: &[Vec<f64>],
        ff_harmonics: usize,
    ) -> Option<Self> {
        let g1 = dc_gain(a, b, c)?;
        let k0 = g1.clone().try_inverse()?;
        let m = b.ncols();
        let uff = if ff_harmonics > 0 {
            inverse_feedforward(a, b, c, r, ff_harmonics)?
        } else {
            vec![DVector::zeros(m); r.len()]
        };
        let u_rest = &k0 * DVector::from_column_slice(&r[0]);
        let u_fb = &u_rest - &uff[0];
        let sum = if gains.ki != 0.0 {
            k0.clone().try_inverse()? * &u_fb / gains.ki
        } else {
            DVector::zeros(m)
        };
        Some(Self {
            k0,
            gains,
            uff,
            sum,
            e_prev: DVector::zeros(m),
            k: 0,
            u: u_rest.as_slice().to_vec(),
            u_fb: if gains.ki != 0.0 {
                u_fb
            } else {
                DVector::zeros(m)
            },
        })
    }

    /// K0 = Gm(1)⁻¹.
    pub fn k0(&self) -> &DMatrix<f64> {
        &self.k0
    }

    /// The feedback part of u(k).
    pub fn feedback(&self) -> &DVector<f64> {
        &self.u_fb
    }

    /// The closed-loop state matrix with `plant` for r = 0, state [xp; u(k); Σe; e(k−1)]
    /// (2 inputs of the feedback path and 2×2 controller states per channel).
    pub fn closed_loop(&self, plant: &DiscretePlant) -> DMatrix<f64> {
        let (n, m) = (plant.a.nrows(), plant.b.ncols());
        let g = DMatrix::from_diagonal(&DVector::from_column_slice(&plant.gain));
        let bg = &plant.b * g;
        let PidGains { kp, ki, kd } = self.gains;
        let nx = n + 3 * m;
        let mut acl = DMatrix::zeros(nx, nx);
        // e(k) = −C x(k) for r = 0.
        let ce = -&plant.c;
        acl.view_mut((0, 0), (n, n)).copy_from(&plant.a);
        acl.view_mut((0, n), (n, m)).copy_from(&bg);
        // Σ(k+1) = Σ(k) + e(k)
        acl.view_mut((n + m, 0), (m, n)).copy_from(&ce);
        for j in 0..m {
            acl[(n + m + j, n + m + j)] = 1.0;
        }
        // e_prev(k+1) = e(k)
        acl.view_mut((n + 2 * m, 0), (m, n)).copy_from(&ce);
        // u(k+1) = K0 (kp e + ki Σ(k+1) + kd (e − e_prev)) = K0((kp + ki + kd) e + ki Σ − kd e_prev)
        let ux = &self.k0 * &ce * (kp + ki + kd);
        acl.view_mut((n, 0), (m, n)).copy_from(&ux);
        acl.view_mut((n, n + m), (m, m)).copy_from(&(&self.k0 * ki));
        acl.view_mut((n, n + 2 * m), (m, m))
            .copy_from(&(&self.k0 * (-kd)));
        acl
    }

    /// C(z) of the feedback path u = C(z) e (including the computational delay z⁻¹):
    /// z⁻¹ K0 (kp + ki z/(z − 1) + kd (1 − z⁻¹)).
    pub fn controller_response(&self, omega: f64) -> DMatrix<C64> {
        let z = C64::from_polar(1.0, omega);
        let one = C64::new(1.0, 0.0);
        let PidGains { kp, ki, kd } = self.gains;
        let s = (C64::new(kp, 0.0) + z / (z - one) * ki + (one - one / z) * kd) / z;
        self.k0.map(|x| C64::new(x, 0.0) * s)
    }
}

impl Baseline for Pid {
    fn u(&self) -> &[f64] {
        &self.u
    }

    fn step(&mut self, y: &[f64], r: &[f64]) {
        let e = DVector::from_column_slice(r) - DVector::from_column_slice(y);
        let PidGains { kp, ki, kd } = self.gains;
        self.sum += &e;
        self.u_fb = &self.k0 * (&e * kp + &self.sum * ki + (&e - &self.e_prev) * kd);
        self.e_prev = e;
        self.k += 1;
        let n = self.uff.len();
        let u = &self.uff[self.k % n] + &self.u_fb;
        self.u.copy_from_slice(u.as_slice());
    }
}

/// Parameters of [`PlugInRc`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcParams {
    /// Learning gain kr (times K0).
    pub kr: f64,
    /// Phase lead m [samples].
    pub lead: usize,
    /// Apply the low-pass Q(z) = (z + 2 + z⁻¹)/4 (false: Q = 1, the pure internal model).
    pub q_filter: bool,
}

/// The plug-in repetitive controller on top of a [`Pid`] (module docs).
#[derive(Clone, Debug)]
pub struct PlugInRc {
    pid: Pid,
    params: RcParams,
    /// The last N + 1 values of w(k) = v(k) + kr K0 e(k − N + m) ... stored as
    /// s(k) = v(k) + kr K0 e(k + m) for k = i − N; ring buffer over one period.
    e_hist: Vec<DVector<f64>>,
    v_hist: Vec<DVector<f64>>,
    k: usize,
    u: Vec<f64>,
}

impl PlugInRc {
    /// `pid` with the repetitive part `params` for period `n` samples.
    pub fn new(pid: Pid, params: RcParams, n: usize) -> Self {
        let m = pid.u.len();
        let u = pid.u.clone();
        Self {
            pid,
            params,
            e_hist: vec![DVector::zeros(m); n + 2],
            v_hist: vec![DVector::zeros(m); n + 2],
            k: 0,
            u,
        }
    }

    /// The learning operand s(j) = v(j) + kr K0 e(j + m) (zero before the start).
    fn s(&self, j: isize) -> DVector<f64> {
        let len = self.e_hist.len() as isize;
        let m = self.u.len();
        if j < 0 {
            return DVector::zeros(m);
        }
        let idx = |i: isize| i.rem_euclid(len) as usize;
        let je = j + self.params.lead as isize;
        let e = if je < self.k as isize && je >= 0 && self.k as isize - je < len {
            self.e_hist[idx(je)].clone()
        } else {
            DVector::zeros(m)
        };
        &self.v_hist[idx(j)] + self.pid.k0() * e * self.params.kr
    }

    /// v(k) from the stored period (k = self.k, the move being computed).
    fn v_next(&self, n: usize) -> DVector<f64> {
        let j = self.k as isize - n as isize;
        if self.params.q_filter {
            (self.s(j - 1) + self.s(j) * 2.0 + self.s(j + 1)) * 0.25
        } else {
            self.s(j)
        }
    }
}

impl Baseline for PlugInRc {
    fn u(&self) -> &[f64] {
        &self.u
    }

    fn step(&mut self, y: &[f64], r: &[f64]) {
        let len = self.e_hist.len();
        let n = len - 2;
        let e = DVector::from_column_slice(r) - DVector::from_column_slice(y);
        self.e_hist[self.k % len] = e;
        self.pid.step(y, r);
        self.k += 1;
        // v(k) needs e(k − N + m + 1) for the filter: known while m + 1 ≤ N.
        let v = self.v_next(n);
        self.v_hist[self.k % len] = v.clone();
        let u = DVector::from_column_slice(&self.pid.u) + v;
        self.u.copy_from_slice(u.as_slice());
    }
}

/// One run of [`simulate`]: e = r − y per sample k = 0..=steps (true output) and u(k).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// e(k) per channel.
    pub e: Vec<Vec<f64>>,
    /// u(k) per channel (k = 0..steps).
    pub u: Vec<Vec<f64>>,
}

/// Runs `ctrl` against `plant` (exact sampled loop, started at rest at `r(0)`) for `steps`
/// samples; `noise(k, j)` is added to the measured y_j(k) (return 0 for none).
pub fn simulate(
    plant: &DiscretePlant,
    ctrl: &mut dyn Baseline,
    r: &dyn Fn(u64) -> Vec<f64>,
    steps: usize,
    noise: &mut dyn FnMut(u64, usize) -> f64,
) -> Option<Trace> {
    let m = plant.b.ncols();
    let p = plant.c.nrows();
    let mut x = plant.at_rest_state(&r(0))?;
    let g = DVector::from_column_slice(&plant.gain);
    let mut tr = Trace {
        e: vec![Vec::with_capacity(steps + 1); p],
        u: vec![Vec::with_capacity(steps); m],
    };
    for k in 0..=steps as u64 {
        let rk = r(k);
        let y = &plant.c * &x;
        for j in 0..p {
            tr.e[j].push(rk[j] - y[j]);
        }
        if k as usize == steps {
            break;
        }
        let u = DVector::from_column_slice(ctrl.u());
        for j in 0..m {
            tr.u[j].push(u[j]);
        }
        let ym: Vec<f64> = (0..p).map(|j| y[j] + noise(k, j)).collect();
        ctrl.step(&ym, &rk);
        x = &plant.a * &x + &plant.b * u.component_mul(&g);
    }
    Some(tr)
}

#[cfg(test)]
mod tests;
