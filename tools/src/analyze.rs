//! `prc-fmu analyze`: the design analysis of [`prc::analysis`] for any parameter set of the
//! PrcController FMU against the arm plant, optionally perturbed like the ArmPlant FMU
//! (`gain1`, `gain2`, `dead_time`): closed-loop eigenvalues and spectral radius, σ_max and
//! σ_min of S and T over frequency, the notch depth of S at the embedded harmonics,
//! margins (uniform input gain interval, dead time), the noise amplification.
//!
//! Parameters use the FMU variable names (`--set PrcController.rob=1e5`, the prefix is
//! optional; `--set ArmPlant.gain1=0.93` or `--plant gain=0.93,dead_time=0.01` for the
//! plant). The analysis is of the linear, unconstrained loop: limits are accepted and
//! ignored (with a warning).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use prc::analysis::{
    Bound, C64, ClosedLoop, MarginOptions, Margins, Perturbation, SigmaPoint, frequency_grid,
    margins, sampled_plant,
};
use prc::controller::{Controller, ControllerConfig, Reference};
use prc::model::TfModel;
use prc::mpc::InputBasis;
use prc::params::{PARAMS, ParamSet};
use prc::realization::{BlockStateSpace, ccf16};

use cosim::chart::{Panel, Series, Style, write_figure};

/// What to analyze: a controller parameter set, the plant perturbation and the model.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The controller parameters (FMU defaults = Table 1, plus `--set`).
    pub config: ControllerConfig,
    /// Input gains and dead time of the true plant.
    pub pert: Perturbation,
    /// Measurement noise standard deviation [deg] (scales the predicted noise RMS).
    pub noise_std: f64,
    /// Frequency scale α of the true plant (ArmPlant `freq_scale`: G(s) → G(s/α)).
    pub freq_scale: f64,
    /// The design model (also the true plant's model).
    pub model: TfModel,
}

fn parse_f64(name: &str, v: &str) -> Result<f64> {
    v.trim()
        .parse::<f64>()
        .map_err(|_| anyhow!("{name} = {v:?}: not a number"))
}

impl Setup {
    /// Table 1 on the nominal arm.
    pub fn table1() -> Self {
        Self {
            config: ControllerConfig::default(),
            pert: Perturbation::nominal(2),
            noise_std: 0.0,
            freq_scale: 1.0,
            model: TfModel::arm(),
        }
    }

    /// Applies `--set` assignments (`[PrcController.|ArmPlant.]name=value`) and the
    /// `--plant` list (`gain=..,gain1=..,gain2=..,dead_time=..,noise_std=..`).
    pub fn from_args(set: &[String], plant: Option<&str>, model: Option<&Path>) -> Result<Self> {
        let mut s = Self::table1();
        if let Some(path) = model {
            s.model =
                TfModel::from_file(path).with_context(|| format!("--model {}", path.display()))?;
            if s.model.n_inputs() != 2 || s.model.n_outputs() != 2 {
                bail!(
                    "--model {}: PrcController needs a 2x2 model",
                    path.display()
                );
            }
        }
        let mut p = ParamSet::default();
        for a in set {
            let (lhs, v) = a
                .split_once('=')
                .ok_or_else(|| anyhow!("--set {a:?}: expected [Component.]variable=value"))?;
            let (comp, name) = match lhs.split_once('.') {
                Some((c, n)) => (Some(c.trim()), n.trim()),
                None => (None, lhs.trim()),
            };
            match comp {
                Some("ArmPlant") => s.set_plant(name, v)?,
                Some("PrcController") | None => {
                    if !set_controller(&mut p, name, v)? {
                        if comp.is_none() && s.set_plant(name, v).is_ok() {
                            continue;
                        }
                        bail!("--set {a:?}: PrcController has no parameter {name:?}");
                    }
                }
                Some(c) => {
                    bail!("--set {a:?}: unknown component {c:?} (PrcController or ArmPlant)")
                }
            }
        }
        if let Some(list) = plant {
            for item in list.split(',').filter(|x| !x.trim().is_empty()) {
                let (k, v) = item
                    .split_once('=')
                    .ok_or_else(|| anyhow!("--plant {item:?}: expected name=value"))?;
                s.set_plant(k.trim(), v)
                    .with_context(|| format!("--plant {item:?}"))?;
            }
        }
        s.config = p.to_config()?;
        s.config.validate()?;
        Ok(s)
    }

    fn set_plant(&mut self, name: &str, v: &str) -> Result<()> {
        match name {
            "gain" => {
                let g = parse_f64(name, v)?;
                self.pert.gain = vec![g, g];
            }
            "gain1" => self.pert.gain[0] = parse_f64(name, v)?,
            "gain2" => self.pert.gain[1] = parse_f64(name, v)?,
            "dead_time" => self.pert.dead_time = parse_f64(name, v)?,
            "noise_std" => self.noise_std = parse_f64(name, v)?,
            "freq_scale" => {
                let a = parse_f64(name, v)?;
                if !(a.is_finite() && a > 0.0) {
                    bail!("freq_scale = {v}: must be finite and > 0");
                }
                self.freq_scale = a;
            }
            "noise_seed" | "y1_start" | "y2_start" => {}
            "u1_sat" | "u2_sat" => {
                log::warn!("{name}: saturation is ignored by the analysis (the linear loop)");
            }
            _ => bail!(
                "ArmPlant has no parameter {name:?} (gain, gain1, gain2, dead_time, noise_std, freq_scale)"
            ),
        }
        Ok(())
    }

    /// The FMU parameter assignments (`PrcController.x=v`, `ArmPlant.x=v`) that set up the
    /// same loop in a co-simulation.
    pub fn fmu_settings(&self) -> Vec<String> {
        let mut out: Vec<String> = ParamSet::from_config(&self.config)
            .changed()
            .into_iter()
            .map(|(n, v)| format!("PrcController.{n}={v}"))
            .collect();
        for (j, g) in self.pert.gain.iter().enumerate() {
            if *g != 1.0 {
                out.push(format!("ArmPlant.gain{}={g}", j + 1));
            }
        }
        if self.pert.dead_time != 0.0 {
            out.push(format!("ArmPlant.dead_time={}", self.pert.dead_time));
        }
        if self.noise_std != 0.0 {
            out.push(format!("ArmPlant.noise_std={}", self.noise_std));
        }
        if self.freq_scale != 1.0 {
            out.push(format!("ArmPlant.freq_scale={}", self.freq_scale));
        }
        out
    }
}

/// Applies one PrcController parameter through the table of [`prc::params`]; `false` if
/// there is no such parameter. The FMU-only `reference_source` and `model_file` are
/// ignored, the limits are set but the analysis is of the unconstrained loop.
fn set_controller(p: &mut ParamSet, name: &str, v: &str) -> Result<bool> {
    if matches!(name, "reference_source" | "model_file") {
        return Ok(true);
    }
    if !p.set_str(name, v)? {
        return Ok(false);
    }
    if PARAMS.iter().any(|q| q.name == name && q.is_limit()) {
        log::warn!("{name}: limits are ignored by the analysis (the unconstrained loop)");
    }
    Ok(true)
}

/// The designed controller and the continuous model of the true plant.
pub fn design(setup: &Setup) -> Result<(Controller, BlockStateSpace, Duration)> {
    let ss = ccf16(&setup.model)?;
    let t = Instant::now();
    // The periodic start only sets the initial state; the loop analyzed is the same.
    let config = ControllerConfig {
        start_periodic: false,
        ..setup.config.clone()
    };
    let ctrl = Controller::design_for(&setup.model, &config, Reference::Initial(&[0.0; 2]))?;
    Ok((ctrl, ss, t.elapsed()))
}

/// Everything `prc-fmu analyze` reports.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// What was analyzed.
    pub setup: Setup,
    /// Augmented observer states nz.
    pub n_states: usize,
    /// Loop states (plant + delay line + controller).
    pub loop_states: usize,
    /// Controller design time (ZOH + observer + MPC).
    pub design_time: Duration,
    /// Closed-loop eigenvalues, largest modulus first.
    pub eigenvalues: Vec<C64>,
    /// Spectral radius.
    pub rho: f64,
    /// Margins around the setup's perturbation (an error text if the loop is unstable).
    pub margins: std::result::Result<Margins, String>,
    /// Frequencies [Hz] of `sigma`.
    pub freq_hz: Vec<f64>,
    /// σ of S and T on the grid.
    pub sigma: Vec<SigmaPoint>,
    /// (f [Hz], ‖S‖∞).
    pub peak_s: (f64, f64),
    /// (f [Hz], ‖T‖∞).
    pub peak_t: (f64, f64),
    /// σ_max(S) at each embedded harmonic k = 0..=K.
    pub notch: Vec<f64>,
    /// H2 gain from unit white measurement noise to each tracking error (None: unstable).
    pub noise_gain: Option<Vec<f64>>,
    /// RMS of the periodic steady-state error −S r for the built-in pick-and-place
    /// reference (None: unstable).
    pub steady_rms: Option<Vec<f64>>,
}

/// Options of [`analyze`].
#[derive(Clone, Copy, Debug)]
pub struct AnalyzeOptions {
    /// Compute the margins (the slowest part: ~100 eigenvalue problems).
    pub margins: bool,
    /// Log-spaced frequency points per decade.
    pub per_decade: usize,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            margins: true,
            per_decade: 120,
        }
    }
}

/// Runs the whole analysis.
pub fn analyze(setup: &Setup, opts: &AnalyzeOptions) -> Result<Analysis> {
    let (ctrl, ss, design_time) = design(setup)?;
    let ss = ss.frequency_scaled(setup.freq_scale);
    let cfg = &setup.config;
    let plant = sampled_plant(&ss, cfg.ts, &setup.pert)?;
    let cl = ClosedLoop::new(&ctrl, &plant)?;
    let mut eigenvalues = cl.eigenvalues()?;
    eigenvalues.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    let rho = eigenvalues.first().map_or(0.0, |z| z.norm());
    let margins = if opts.margins && rho < 1.0 {
        margins(&ctrl, &ss, &setup.pert, &MarginOptions::default()).map_err(|e| e.to_string())
    } else if rho >= 1.0 {
        Err(format!("the loop is unstable (spectral radius {rho:.6})"))
    } else {
        Err("not computed".into())
    };
    let to_omega = |f: f64| 2.0 * std::f64::consts::PI * f * cfg.ts;
    let freq_hz = frequency_grid(cfg.ts, cfg.period, cfg.harmonics, opts.per_decade);
    let omegas: Vec<f64> = freq_hz.iter().map(|&f| to_omega(f)).collect();
    let sigma = cl.sigma(&omegas);
    let ((ws, ps), (wt, pt)) = cl.peaks(&omegas);
    let to_hz = |w: f64| w / (2.0 * std::f64::consts::PI * cfg.ts);
    let harm: Vec<f64> = (0..=cfg.harmonics)
        .map(|k| to_omega(k as f64 / cfg.period))
        .collect();
    let notch = cl.sigma(&harm).iter().map(|p| p.s_max).collect();
    let noise_gain = if rho < 1.0 { cl.noise_gains() } else { None };
    let steady_rms = if rho < 1.0 {
        let n = ctrl.period_samples();
        let r: Vec<Vec<f64>> = (0..n as u64)
            .map(|k| prc::trajectory::pick_and_place(k, cfg.ts, cfg.period).to_vec())
            .collect();
        cl.periodic_error_rms(&r)
    } else {
        None
    };
    Ok(Analysis {
        setup: setup.clone(),
        n_states: ctrl.ao().nrows(),
        loop_states: cl.n_states(),
        design_time,
        eigenvalues,
        rho,
        margins,
        freq_hz,
        sigma,
        peak_s: (to_hz(ws), ps),
        peak_t: (to_hz(wt), pt),
        notch,
        noise_gain,
        steady_rms,
    })
}

/// `0.93`, `1e-3` style number for tables.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

/// A bound as text: `0.9264`, or `< 0.01` / `> 100` when the scan never left stability.
pub fn bound_text(b: Bound, upper: bool) -> String {
    match b {
        Bound::At(v) => num(v),
        Bound::Beyond(v) => format!("{} {}", if upper { ">" } else { "<" }, num(v)),
    }
}

/// Gain interval as text `[lo, hi]`.
pub fn gain_interval(m: &Margins) -> String {
    format!(
        "{} – {}",
        bound_text(m.gain_low, false),
        bound_text(m.gain_high, true)
    )
}

/// Dead-time margin as `ms` text.
pub fn dead_time_ms(m: &Margins) -> String {
    match m.dead_time {
        Bound::At(v) => format!("{:.1} ms", v * 1e3),
        Bound::Beyond(v) => format!("> {:.0} ms", v * 1e3),
    }
}

/// A short description of the controller configuration.
pub fn describe(c: &ControllerConfig) -> String {
    let form = match c.form {
        prc::internal_model::InternalModelForm::Companion => "companion",
        prc::internal_model::InternalModelForm::Modal => "modal",
    };
    let w = match c.weighting {
        prc::observer::ObserverWeighting::Identity => "Qob = I".to_string(),
        prc::observer::ObserverWeighting::Harmonic { exponent } => {
            format!("harmonic weighting p = {exponent}")
        }
    };
    let moves = match c.basis {
        InputBasis::Pulse => format!("Nc {}", c.nc),
        InputBasis::Laguerre { a, terms } => format!("Laguerre N {terms}, a {a}"),
    };
    format!(
        "Ts {} s, Np {}, {moves}, rc {}, rob {}, period {} s, K = {} ({form}), {w}",
        c.ts,
        c.np,
        c.rc,
        num(c.rob),
        c.period,
        c.harmonics
    )
}

/// The text report printed by `prc-fmu analyze`.
pub fn render(a: &Analysis) -> String {
    let s = &a.setup;
    let mut o = String::new();
    let _ = writeln!(o, "controller: {}", describe(&s.config));
    let _ = writeln!(
        o,
        "plant:      gains {:?}, dead time {} s{}{}",
        s.pert.gain,
        s.pert.dead_time,
        if s.freq_scale != 1.0 {
            format!(", freq_scale {}", s.freq_scale)
        } else {
            String::new()
        },
        if s.noise_std > 0.0 {
            format!(", noise std {} deg", s.noise_std)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        o,
        "design:     {} observer states, {} loop states, designed in {:.1} ms",
        a.n_states,
        a.loop_states,
        a.design_time.as_secs_f64() * 1e3
    );
    let _ = writeln!(
        o,
        "\nclosed loop: spectral radius {:.6} ({})",
        a.rho,
        if a.rho < 1.0 { "stable" } else { "UNSTABLE" }
    );
    let _ = writeln!(o, "largest eigenvalues (|λ|, λ):");
    for z in a.eigenvalues.iter().take(8) {
        let _ = writeln!(o, "  {:.6}   {:+.6} {:+.6}i", z.norm(), z.re, z.im);
    }
    match &a.margins {
        Ok(m) => {
            let _ = writeln!(
                o,
                "\nmargins (scan + bisection of the spectral radius, {} evaluations):",
                m.evaluations
            );
            let _ = writeln!(o, "  uniform input gain factor   {}", gain_interval(m));
            let _ = writeln!(o, "  input dead time             {}", dead_time_ms(m));
        }
        Err(e) => {
            let _ = writeln!(o, "\nmargins: {e}");
        }
    }
    let _ = writeln!(
        o,
        "\nsensitivity at the plant output (loop broken at y):\n  peak σ_max(S) = {} at {} Hz, peak σ_max(T) = {} at {} Hz",
        num(a.peak_s.1),
        num(a.peak_s.0),
        num(a.peak_t.1),
        num(a.peak_t.0)
    );
    let worst = a.notch.iter().copied().fold(0.0, f64::max);
    let _ = writeln!(
        o,
        "  σ_max(S) at the embedded harmonics k = 0..{}: max {:.2e}",
        a.notch.len().saturating_sub(1),
        worst
    );
    if let Some(e) = &a.steady_rms {
        let _ = writeln!(
            o,
            "  periodic steady-state error −S·r for the pick-and-place reference: RMS {} / {} deg",
            num(e[0]),
            num(e[1])
        );
    }
    match &a.noise_gain {
        Some(g) => {
            let _ = writeln!(
                o,
                "\nnoise amplification (H2, RMS error per unit white measurement noise): joint 1 {}, joint 2 {}",
                num(g[0]),
                num(g[1])
            );
            if s.noise_std > 0.0 {
                let _ = writeln!(
                    o,
                    "  with noise std {} deg: tracking-error RMS from noise {} / {} deg",
                    s.noise_std,
                    num(s.noise_std * g[0]),
                    num(s.noise_std * g[1])
                );
            }
        }
        None => {
            let _ = writeln!(o, "\nnoise amplification: not defined (unstable loop)");
        }
    }
    o
}

/// dB of a magnitude, floored at −200 dB.
pub fn db(x: f64) -> f64 {
    20.0 * x.max(1e-10).log10()
}

/// Harmonic frequencies k/period [Hz], k = 1..=K.
pub fn harmonic_lines(c: &ControllerConfig) -> Vec<f64> {
    (1..=c.harmonics).map(|k| k as f64 / c.period).collect()
}

/// y range [dB] of the S (`which` = 0) or T panel: from −200 dB (S; the numerical floor of
/// the notches is about −190 dB) or −60 dB (T) to 5 dB above the largest value.
fn db_range(items: &[(&str, &Analysis)], which: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, a) in items {
        for p in &a.sigma {
            let (x, y) = if which == 0 {
                (p.s_max, p.s_min)
            } else {
                (p.t_max, p.t_min)
            };
            for v in [db(x), db(y)] {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
    }
    let floor = if which == 0 { -200.0 } else { -60.0 };
    let lo = (lo - 5.0).max(floor);
    ((lo / 10.0).floor() * 10.0, (hi / 5.0).ceil() * 5.0 + 5.0)
}

/// The S and T panels (σ_max solid, σ_min dashed) for a set of analyses with labels.
pub fn sigma_panels(items: &[(&str, &Analysis)], show_min: bool) -> Vec<Panel> {
    let mut out = Vec::new();
    for (which, name) in [(0, "S"), (1, "T")] {
        let mut series = Vec::new();
        for (i, (label, a)) in items.iter().enumerate() {
            let pick = |p: &SigmaPoint, max: bool| match (which, max) {
                (0, true) => p.s_max,
                (0, false) => p.s_min,
                (_, true) => p.t_max,
                (_, false) => p.t_min,
            };
            let data = |max: bool| {
                a.freq_hz
                    .iter()
                    .zip(&a.sigma)
                    .map(|(&f, p)| (f, db(pick(p, max))))
                    .collect::<Vec<_>>()
            };
            let lab = if show_min {
                format!("{label} σmax")
            } else {
                (*label).to_string()
            };
            series.push(Series::new(lab, i, Style::Solid, data(true)));
            if show_min {
                series.push(Series::new(
                    format!("{label} σmin"),
                    i,
                    Style::Dashed,
                    data(false),
                ));
            }
        }
        let first = items[0].1;
        let nyq = 0.5 / first.setup.config.ts;
        let kmax = items
            .iter()
            .map(|(_, a)| a.setup.config.harmonics)
            .max()
            .unwrap_or(0);
        let cfg = ControllerConfig {
            harmonics: kmax,
            ..first.setup.config.clone()
        };
        out.push(Panel {
            title: format!(
                "{name}(e^jω): singular values (vertical lines: harmonics k/period, k ≤ {kmax})"
            ),
            xlabel: "frequency [Hz]".into(),
            ylabel: format!("σ({name}) [dB]"),
            xlog: true,
            x_range: Some((first.freq_hz[0], nyq)),
            y_range: Some(db_range(items, which)),
            vlines: harmonic_lines(&cfg),
            series,
            ..Panel::default()
        });
    }
    out
}

/// A pole map: eigenvalues and the unit circle, optionally zoomed to (centre, half width).
pub fn pole_panel(title: &str, items: &[(&str, &[C64])], zoom: Option<(C64, f64)>) -> Panel {
    let circle: Vec<(f64, f64)> = (0..=720)
        .map(|i| {
            let t = i as f64 / 720.0 * 2.0 * std::f64::consts::PI;
            (t.cos(), t.sin())
        })
        .collect();
    // Palette colour 6 is grey.
    let mut series = vec![Series::new("", 6, Style::Solid, circle)];
    for (i, (label, ev)) in items.iter().enumerate() {
        series.push(Series::new(
            *label,
            i,
            Style::Points,
            ev.iter().map(|z| (z.re, z.im)).collect(),
        ));
    }
    let (x_range, y_range) = match zoom {
        Some((c, r)) => (Some((c.re - r, c.re + r)), Some((c.im - r, c.im + r))),
        None => (Some((-1.15, 1.15)), Some((-1.15, 1.15))),
    };
    Panel {
        title: title.into(),
        xlabel: "Re z".into(),
        ylabel: "Im z".into(),
        x_range,
        y_range,
        equal_aspect: true,
        series,
        ..Panel::default()
    }
}

/// Writes `sigma.csv` (f, σ of S and T), `sigma.png` and `poles.png` into `dir`.
pub fn write_outputs(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = dir.join("sigma.csv");
    let mut text = String::from("f_hz,S_max,S_min,T_max,T_min\n");
    for (f, p) in a.freq_hz.iter().zip(&a.sigma) {
        let _ = writeln!(
            text,
            "{},{},{},{},{}",
            ryu::Buffer::new().format(*f),
            ryu::Buffer::new().format(p.s_max),
            ryu::Buffer::new().format(p.s_min),
            ryu::Buffer::new().format(p.t_max),
            ryu::Buffer::new().format(p.t_min)
        );
    }
    std::fs::write(&csv, text).with_context(|| format!("cannot write {}", csv.display()))?;
    let sigma = dir.join("sigma.png");
    write_figure(
        &sigma,
        &format!(
            "S and T at the plant output — {}",
            describe(&a.setup.config)
        ),
        &sigma_panels(&[("", a)], true),
        1,
        (1100, 420),
    )?;
    let poles = dir.join("poles.png");
    let ev: &[C64] = &a.eigenvalues;
    let top = ev.first().copied().unwrap_or(C64::new(1.0, 0.0));
    write_figure(
        &poles,
        &format!("closed-loop eigenvalues, spectral radius {:.6}", a.rho),
        &[
            pole_panel("unit disc", &[("eigenvalues", ev)], None),
            pole_panel(
                &format!("near the largest: {:+.4} {:+.4}i", top.re, top.im.abs()),
                &[("eigenvalues", ev)],
                Some((C64::new(top.re, top.im.abs()), 0.06)),
            ),
        ],
        2,
        (560, 560),
    )?;
    Ok(vec![csv, sigma, poles])
}
