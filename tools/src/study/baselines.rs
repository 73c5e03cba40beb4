//! The baseline table: a PID with model-inversion feedforward and the classical plug-in
//! repetitive controller (`prc::baselines`) beside Table 1, the recommended mode and its
//! reduced-order-observer variant, all on the same arm, reference and sampling. Every
//! controller runs in process against the ArmPlant simulator (`study::sim`, the code of
//! the plant FMU); margins from the exact sampled loops.

use anyhow::{Result, anyhow};
use prc::analysis::{AnalysisError, MarginOptions, Margins, margins_of, sampled_plant};
use prc::baselines::{Baseline, Pid, PidGains, PlugInRc, RcParams};
use prc::observer::ObserverForm;

use super::*;

/// The PID of the table: K0 = Gm(1)⁻¹ times kp 0.3, ki 0.05 per sample, no D (a D term
/// on the measured angle only adds noise here: the arm is well damped at these gains).
pub(crate) const PID: PidGains = PidGains {
    kp: 0.3,
    ki: 0.05,
    kd: 0.0,
};

/// The plug-in RC of the table: learn at half speed (kr 0.5) up to harmonic 12, roll off
/// to 0 at harmonic 24 (1.2 Hz), below the region k ≈ 20–32 where freq_scale errors turn
/// the model's phase by up to 90° (section 2 of the report).
pub(crate) const RC: RcParams = RcParams {
    kr: 0.5,
    pass: 12,
    stop: 24,
};

/// Harmonics of the model-inversion feedforward (as many as the recommended PRC embeds).
const FF: usize = 40;

#[derive(Clone)]
enum Kind {
    Pid { ff: usize },
    Rc { ff: usize },
    Prc(Box<Setup>),
}

fn reference() -> Vec<Vec<f64>> {
    (0..P as u64)
        .map(|k| prc::trajectory::pick_and_place(k, 0.05, 20.0).to_vec())
        .collect()
}

/// A fresh baseline controller for the design model.
fn baseline(kind: &Kind) -> Result<Box<dyn Baseline>> {
    let (a, b, c) = sim::arm_sampled(0.05)?;
    let r = reference();
    let pid = |ff| Pid::new(&a, &b, &c, PID, &r, ff).ok_or_else(|| anyhow!("PID design"));
    Ok(match kind {
        Kind::Pid { ff } => Box::new(pid(*ff)?),
        Kind::Rc { ff } => Box::new(
            PlugInRc::new(pid(*ff)?, RC, P, &a, &b, &c).ok_or_else(|| anyhow!("RC design"))?,
        ),
        Kind::Prc(_) => unreachable!("the PRC rows use sim::simulate_prc"),
    })
}

fn run(kind: &Kind, pert: &sim::Perturbed, periods: usize) -> Result<sim::SimRun> {
    match kind {
        Kind::Prc(s) => sim::simulate_prc(&s.config, pert, periods),
        _ => {
            let mut ctl = baseline(kind)?;
            sim::simulate(pert, P, periods, 0.05, |y, r| {
                let u = ctl.u().to_vec();
                ctl.step(y, r);
                (u, 0)
            })
        }
    }
}

/// The stability index of a baseline with the true plant: input gain g, dead time τ,
/// frequency scale α (< 1: stable; the PID loop's spectral radius, for the RC the
/// small-gain index of `prc::baselines::PlugInRc::index`).
fn index(kind: &Kind, g: f64, tau: f64, alpha: f64) -> Result<f64, AnalysisError> {
    let bad = |what: &str| AnalysisError::Dimensions(format!("{what} failed"));
    let ss = prc::realization::ccf16(&prc::model::TfModel::arm())
        .map_err(|_| bad("model"))?
        .frequency_scaled(alpha);
    let plant = sampled_plant(&ss, 0.05, &Perturbation::uniform(2, g, tau))?;
    let (a, b, c) = sim::arm_sampled(0.05).map_err(|_| bad("model"))?;
    let r = reference();
    let ff = match kind {
        Kind::Pid { ff } | Kind::Rc { ff } => *ff,
        Kind::Prc(_) => unreachable!("the PRC rows use the designed controller"),
    };
    let pid = Pid::new(&a, &b, &c, PID, &r, ff).ok_or_else(|| bad("PID design"))?;
    if let Kind::Rc { .. } = kind {
        let rc = PlugInRc::new(pid, RC, P, &a, &b, &c).ok_or_else(|| bad("RC design"))?;
        let omegas: Vec<f64> = (0..=4 * P)
            .map(|i| std::f64::consts::PI * i as f64 / (4 * P) as f64)
            .collect();
        rc.index(&plant, &omegas).ok_or_else(|| bad("RC index"))
    } else {
        prc::closed_loop::spectral_radius(&pid.closed_loop(&plant))
            .ok_or_else(|| bad("eigenvalues"))
    }
}

/// The stable interval of freq_scale α around 1 (scan + bisection to 1e-3) for the
/// stability index `index(α)`.
fn freq_interval(
    index: &mut dyn FnMut(f64) -> Result<f64, AnalysisError>,
) -> Result<Margins, AnalysisError> {
    let opts = MarginOptions {
        gains_down: vec![0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.6, 0.5],
        gains_up: vec![1.05, 1.1, 1.15, 1.2, 1.3, 1.5, 2.0],
        dead_times: Vec::new(),
        rel_tol: 1e-3,
    };
    margins_of(&mut |alpha, _| index(alpha), 0.0, &opts)
}

impl Study {
    pub(crate) fn baselines(&mut self) -> Result<()> {
        let reduced = {
            let mut s = robust(1.0, 0.0);
            s.config.observer = ObserverForm::Reduced;
            s
        };
        let rows: Vec<(&str, Kind)> = vec![
            ("PID (kp 0.3, ki 0.05 on Gm(1)⁻¹)", Kind::Pid { ff: 0 }),
            (
                "PID + model-inversion feedforward (K = 40)",
                Kind::Pid { ff: FF },
            ),
            ("PID + plug-in RC (kr 0.5, Q: 12 → 24)", Kind::Rc { ff: 0 }),
            (
                "Table 1 PRC (companion K = 2)",
                Kind::Prc(Box::new(Setup::table1())),
            ),
            (
                "recommended PRC (modal K = 40, observer = 0)",
                Kind::Prc(Box::new(robust(1.0, 0.0))),
            ),
            (
                "recommended PRC, observer = 1 (reduced order)",
                Kind::Prc(Box::new(reduced.clone())),
            ),
        ];
        self.prefetch(&[Setup::table1(), robust(1.0, 0.0), reduced]);
        let mut t = Table::new(&[
            "controller",
            "controller states",
            "RMS e period 1 [deg] j1 / j2",
            "period 3",
            "period 20",
            "periods to 2× the period-60 RMS, nominal / gain 0.3",
            "RMS e at input gain 0.3, period 60 [deg] j1 / j2",
            "stable gain factor",
            "dead-time margin",
            "stable freq_scale",
            "Δu RMS with σ = 0.1° noise, periods 3–20, j1 / j2",
            "step [µs]",
        ]);
        let periods = 60;
        let mut curves = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for (label, kind) in &rows {
            let nom = run(kind, &sim::Perturbed::nominal(), periods)?;
            let low = run(
                kind,
                &sim::Perturbed {
                    gain: 0.3,
                    ..sim::Perturbed::nominal()
                },
                periods,
            )?;
            let noisy = run(
                kind,
                &sim::Perturbed {
                    noise_std: 0.1,
                    ..sim::Perturbed::nominal()
                },
                20,
            )?;
            let pr = nom.period_rms();
            let conv = |r: &sim::SimRun| r.periods_to(2.0).map_or("–".into(), |p| p.to_string());
            let (m, fs, states, step) = match kind {
                Kind::Prc(s) => {
                    let a = self.analysis(s, true)?;
                    let (us, _) = step_times(&s.config)?;
                    // One design; the loop is re-closed with each frequency-scaled plant.
                    let (ctrl, ss, _) = analyze::design(s)?;
                    let fs = freq_interval(&mut |alpha| {
                        prc::analysis::loop_spectral_radius(
                            &ctrl,
                            &ss.frequency_scaled(alpha),
                            &Perturbation::nominal(2),
                        )
                    })
                    .map_err(|e| anyhow!("{label}: {e}"))?;
                    (
                        a.margins.clone().map_err(|e| anyhow!("{e}"))?,
                        fs,
                        a.n_states.to_string(),
                        format!("{us:.2}"),
                    )
                }
                _ => {
                    let m = margins_of(
                        &mut |g, tau| index(kind, g, tau, 1.0),
                        0.0,
                        &MarginOptions::default(),
                    )
                    .map_err(|e| anyhow!("{label}: {e}"))?;
                    let states = match kind {
                        Kind::Rc { .. } => format!("6 + 2 × {} (e, v over 2 periods)", 2 * P),
                        _ => "6".into(),
                    };
                    let fs = freq_interval(&mut |alpha| index(kind, 1.0, 0.0, alpha))
                        .map_err(|e| anyhow!("{label}: {e}"))?;
                    (m, fs, states, "–".into())
                }
            };
            let du = noisy.du_rms(2 * P);
            let lr = low.period_rms();
            t.row(vec![
                (*label).to_string(),
                states,
                pair(pr[0][0], pr[1][0]),
                pair(pr[0][2], pr[1][2]),
                pair(pr[0][19], pr[1][19]),
                format!("{} / {}", conv(&nom), conv(&low)),
                if lr.iter().all(|v| v[periods - 1].is_finite()) {
                    pair(lr[0][periods - 1], lr[1][periods - 1])
                } else {
                    "diverges".into()
                },
                gain_interval(&m),
                dead_time_ms(&m),
                gain_interval(&fs),
                pair(du[0], du[1]),
                step,
            ]);
            for j in 0..2 {
                curves[j].push((label.to_string(), pr[j].clone()));
                curves[2 + j].push((label.to_string(), lr[j].clone()));
            }
        }
        self.table("baselines", &t)?;
        let mut panels = Vec::new();
        for (i, c) in curves.iter().enumerate() {
            let title = if i < 2 {
                "nominal arm"
            } else {
                "input gain 0.3"
            };
            panels.push(self.per_period_panel(
                &format!("RMS error per period, {title}"),
                i % 2,
                c,
                "RMS e [deg]",
                Legend::UpperRight,
            ));
        }
        let path = self.figure("baselines-convergence.png");
        write_figure(
            &path,
            "Baselines beside the PRC: RMS tracking error per period (in process, the FMUs' code)",
            &panels,
            2,
            (640, 440),
        )?;
        Ok(())
    }
}
