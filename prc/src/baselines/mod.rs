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
//!   zero-phase low-pass Q and the learning filter L = kr·Ps_model⁻¹ (the inverse of the
//!   PID loop's nominal process sensitivity), both non-causal FIR filters acting on the
//!   previous period (`rc.rs`: design, convergence condition, tuning).
//!
//! Both use the one-sample computational delay of the PrcController FMU: u(k) is known at
//! t_k before y(k) is, and y(k) enters u(k+1). [`simulate`] runs either against a
//! [`DiscretePlant`] (`crate::analysis::sampled_plant`: input gain, dead time, and a
//! frequency-scaled model), started at rest at r(0).

use nalgebra::{DMatrix, DVector};

use crate::analysis::{C64, Resolvent};
use crate::closed_loop::DiscretePlant;

mod pid;
mod rc;
pub use pid::{Pid, PidGains};
pub use rc::{PlugInRc, RcParams, process_sensitivity};

/// A controller stepped at t_k: returns u(k) (computed before y(k)), then takes y(k), r(k).
pub trait Baseline {
    /// u(k), the move applied over [t_k, t_k+1].
    fn u(&self) -> &[f64];
    /// Reads y(k) and r(k) and computes u(k+1).
    fn step(&mut self, y: &[f64], r: &[f64]);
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
