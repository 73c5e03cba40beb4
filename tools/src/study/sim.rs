//! The loop of the study in process, without FMI: `prc::controller::Controller` stepped
//! against the ArmPlant simulator (`prc::plant::Plant`, the code inside the plant FMU),
//! in the order of the co-simulation master (at t_k: the controller reads y(k) and r(k)
//! and computes u(k+1); the plant integrates over [t_k, t_k+1] with u(k)). It is used to
//! search configurations quickly (`examples/robust_search.rs`) and for the noise seeds;
//! every configuration the report recommends is then run through the FMUs.

use anyhow::{Result, anyhow};
use nalgebra::DMatrix;
use prc::analysis::{Perturbation, loop_spectral_radius};
use prc::controller::{Controller, ControllerConfig, Reference};
use prc::discretize::DiscreteModel;
use prc::model::TfModel;
use prc::plant::{Plant, PlantParams};
use prc::realization::ccf16;
use prc::trajectory::pick_and_place;

use crate::analyze::{self, Setup};

/// The true plant of a run: uniform input gain, dead time, frequency scale, measurement
/// noise and actuator saturation (the ArmPlant parameters of the same names).
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbed {
    /// `gain1 = gain2`.
    pub gain: f64,
    /// `dead_time` [s].
    pub dead_time: f64,
    /// `freq_scale` α.
    pub freq_scale: f64,
    /// `noise_std` [deg].
    pub noise_std: f64,
    /// `noise_seed`.
    pub seed: u64,
    /// `u1_sat = u2_sat` (∞: none).
    pub u_sat: f64,
}

impl Perturbed {
    /// The plant equal to the design model.
    pub fn nominal() -> Self {
        Self {
            gain: 1.0,
            dead_time: 0.0,
            freq_scale: 1.0,
            noise_std: 0.0,
            seed: 1,
            u_sat: f64::INFINITY,
        }
    }

    /// The ArmPlant parameters.
    pub fn params(&self) -> PlantParams {
        PlantParams {
            gain: vec![self.gain; 2],
            dead_time: self.dead_time,
            noise_std: self.noise_std,
            noise_seed: self.seed,
            freq_scale: self.freq_scale,
            u_sat: if self.u_sat.is_finite() {
                vec![self.u_sat; 2]
            } else {
                Vec::new()
            },
            ..PlantParams::arm()
        }
    }

    /// `setup`'s controller with this plant as the analysis setup.
    pub fn setup(&self, setup: &Setup) -> Setup {
        let mut s = setup.clone();
        s.pert = Perturbation::uniform(2, self.gain, self.dead_time);
        s.freq_scale = self.freq_scale;
        s
    }

    /// Spectral radius of the exact sampled loop of `setup`'s controller with this plant.
    pub fn spectral_radius(&self, setup: &Setup) -> Result<f64> {
        let s = self.setup(setup);
        let (ctrl, ss, _) = analyze::design(&s)?;
        Ok(loop_spectral_radius(
            &ctrl,
            &ss.frequency_scaled(self.freq_scale),
            &s.pert,
        )?)
    }
}

/// One run: per sample k = 0..=N (t = k·Ts), the true tracking error e = y − r, the
/// controls and the controller's qp_status.
#[derive(Clone, Debug, Default)]
pub struct SimRun {
    /// e per joint [deg], true (noise-free) outputs.
    pub e: [Vec<f64>; 2],
    /// u per input.
    pub u: [Vec<f64>; 2],
    /// qp_status per sample (0 unconstrained, 1 QP solved, 2 fallback).
    pub status: Vec<i32>,
    /// Samples per period.
    pub n: usize,
}

impl SimRun {
    /// RMS of e per period (period p = samples (p−1)N+1 ..= pN), per joint.
    pub fn period_rms(&self) -> [Vec<f64>; 2] {
        let per = |e: &Vec<f64>| -> Vec<f64> {
            (0..(e.len() - 1) / self.n)
                .map(|p| rms(&e[p * self.n + 1..(p + 1) * self.n + 1]))
                .collect()
        };
        [per(&self.e[0]), per(&self.e[1])]
    }

    /// The first period (1-based) from which on the RMS of both joints stays within
    /// `factor` × the RMS of the last period (None: never, or a non-finite run).
    pub fn periods_to(&self, factor: f64) -> Option<usize> {
        periods_to(&self.period_rms(), factor)
    }

    /// RMS of Δu(k) = u(k) − u(k−1) per input over the samples `from..`.
    pub fn du_rms(&self, from: usize) -> [f64; 2] {
        let d = |u: &Vec<f64>| {
            let du: Vec<f64> = u[from.max(1)..]
                .iter()
                .zip(&u[from.max(1) - 1..])
                .map(|(a, b)| a - b)
                .collect();
            rms(&du)
        };
        [d(&self.u[0]), d(&self.u[1])]
    }
}

/// The first period (1-based) from which on every joint's RMS stays within `factor` ×
/// its last period's RMS.
pub fn periods_to(r: &[Vec<f64>; 2], factor: f64) -> Option<usize> {
    let n = r[0].len();
    if n == 0 || r.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
        return None;
    }
    let mut first = 0;
    for (p, _) in r[0].iter().enumerate().rev() {
        if (0..2).all(|j| r[j][p] <= factor * r[j][n - 1]) {
            first = p;
        } else {
            break;
        }
    }
    Some(first + 1)
}

/// Root mean square.
pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Runs PrcController (`cfg`, built-in pick-and-place reference) against the ArmPlant
/// simulator with `pert` for `periods` periods.
pub fn simulate_prc(cfg: &ControllerConfig, pert: &Perturbed, periods: usize) -> Result<SimRun> {
    let (ts, period) = (cfg.ts, cfg.period);
    // The FMU's own design path (design_delay included).
    let mut ctrl = Controller::design_for(
        &TfModel::arm(),
        cfg,
        Reference::Known(&|k, r| r.copy_from_slice(&pick_and_place(k, ts, period))),
    )
    .map_err(|e| anyhow!("{e}"))?;
    let n = ctrl.period_samples();
    simulate(pert, n, periods, ts, |y, r| {
        let u = ctrl.u().to_vec();
        let status = ctrl.step(y, r).map(|s| s.qp_status.code()).unwrap_or(-1);
        (u, status)
    })
}

/// The loop of any controller `step(y(k), r(k)) → (u(k), qp_status)` (u(k) computed
/// before y(k) is known, as the one-sample computational delay of the FMU) with the
/// ArmPlant simulator: `periods` periods of `n` samples of `ts`.
pub fn simulate(
    pert: &Perturbed,
    n: usize,
    periods: usize,
    ts: f64,
    mut step: impl FnMut(&[f64], &[f64]) -> (Vec<f64>, i32),
) -> Result<SimRun> {
    let model = ccf16(&TfModel::arm())?;
    let mut meas = Plant::new(&model, &pert.params(), &[0.0; 2]).map_err(|e| anyhow!("{e}"))?;
    let truth_params = PlantParams {
        noise_std: 0.0,
        ..pert.params()
    };
    let mut truth = Plant::new(&model, &truth_params, &[0.0; 2]).map_err(|e| anyhow!("{e}"))?;
    let period = n as f64 * ts;
    let total = n * periods;
    let mut run = SimRun {
        n,
        ..SimRun::default()
    };
    for k in 0..=total as u64 {
        let r = pick_and_place(k, ts, period);
        let yt = truth.outputs();
        for j in 0..2 {
            run.e[j].push(yt[j] - r[j]);
        }
        if k as usize == total {
            break;
        }
        let y = meas.outputs().to_vec();
        let (u, status) = step(&y, &r);
        for (col, &x) in run.u.iter_mut().zip(u.iter()) {
            col.push(x);
        }
        run.status.push(status);
        if u.iter().any(|x| !x.is_finite()) || y.iter().any(|x| x.abs() > 1e12) {
            // Diverged: fill the rest with NaN.
            for j in 0..2 {
                run.e[j].resize(total + 1, f64::NAN);
            }
            break;
        }
        meas.step(ts, &u, &[0.0; 2]).map_err(|e| anyhow!("{e}"))?;
        truth.step(ts, &u, &[0.0; 2]).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(run)
}

/// The continuous model of the arm as the FMUs use it (for the baselines).
pub fn arm_sampled(ts: f64) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let dm = DiscreteModel::new(&ccf16(&TfModel::arm())?, ts)?;
    Ok((dm.am, dm.bm, dm.cm))
}

/// The phase [deg] of the eigenvalues of G_true(e^{jω_k}) G_model(e^{jω_k})⁻¹ at the
/// harmonics k = 1..=`k_max` of the period (largest |phase| of the two), both sampled
/// exactly with the ZOH at `ts`: the direction in which a learning update at harmonic k
/// acts on the true plant. A slow learning loop at k converges only where it is < 90°.
pub fn mismatch_phase(pert: &Perturbed, ts: f64, period: f64, k_max: usize) -> Result<Vec<f64>> {
    use prc::analysis::{Resolvent, sampled_plant};
    let model = ccf16(&TfModel::arm())?;
    let nominal = sampled_plant(&model, ts, &Perturbation::nominal(2))?;
    let truth = sampled_plant(
        &model.frequency_scaled(pert.freq_scale),
        ts,
        &Perturbation::uniform(2, pert.gain, pert.dead_time),
    )?;
    let g = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&truth.gain));
    let rm = Resolvent::new(&nominal.a, &nominal.b, &nominal.c);
    let rt = Resolvent::new(&truth.a, &(&truth.b * g), &truth.c);
    let mut out = Vec::with_capacity(k_max);
    for k in 1..=k_max {
        let w = 2.0 * std::f64::consts::PI * k as f64 * ts / period;
        let (gm, gt) = (
            rm.eval(w).ok_or_else(|| anyhow!("G_model singular"))?,
            rt.eval(w).ok_or_else(|| anyhow!("G_true singular"))?,
        );
        let ratio = gt
            * gm.try_inverse()
                .ok_or_else(|| anyhow!("G_model not invertible"))?;
        // Eigenvalues of a 2×2: tr/2 ± sqrt(tr²/4 − det).
        let tr = ratio[(0, 0)] + ratio[(1, 1)];
        let det = ratio[(0, 0)] * ratio[(1, 1)] - ratio[(0, 1)] * ratio[(1, 0)];
        let s = (tr * tr / 4.0 - det).sqrt();
        let ph = [tr / 2.0 + s, tr / 2.0 - s]
            .iter()
            .map(|l| l.arg().to_degrees().abs())
            .fold(0.0, f64::max);
        out.push(ph);
    }
    Ok(out)
}
