//! Robustness margins: the first loss of stability over a uniform input gain and the
//! input dead time, found by scanning and bisection.

use super::{AnalysisError, ClosedLoop, Perturbation, sampled_plant};
use crate::controller::Controller;
use crate::realization::BlockStateSpace;
use nalgebra::{DMatrix, DVector};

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
