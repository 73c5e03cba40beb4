//! The robust mode against its requirements, side by side with Table 1, the tuning table.

use anyhow::{Result, anyhow, bail};

use super::*;

impl Study {
    pub(crate) fn robust(&mut self) -> Result<()> {
        let s = robust(1.0, 0.0);
        let run = self.run(Sys::Robust, &[], None)?;
        if let Some(f) = &run.failure {
            bail!("robust run failed: {f}");
        }
        let mut pre = vec![s.clone(), Setup::table1()];
        for (_, f) in &tuning_variants() {
            let mut v = robust(1.0, 0.0);
            f(&mut v.config);
            pre.push(v);
        }
        self.prefetch(&pre);
        let a = self.analysis(&s, true)?;
        let m = a.margins.clone().map_err(|e| anyhow!("{e}"))?;
        let rms3 = [run.rms(0, 3), run.rms(1, 3)];
        let rms20 = [run.rms(0, 20), run.rms(1, 20)];
        let mut t = Table::new(&["requirement", "required", "result", "met"]);
        t.row(vec![
            "RMS tracking error, nominal arm, period 3, through the FMUs [deg] j1 / j2".into(),
            "≤ 0.006 / 0.009".into(),
            pair(rms3[0], rms3[1]),
            check(rms3[0] <= 0.006 && rms3[1] <= 0.009),
        ]);
        self.fragment("robust-rms3", pair(rms3[0], rms3[1]));
        self.fragment("robust-rms20", pair(rms20[0], rms20[1]));
        let mut checks = Vec::new();
        for (label, pert, file) in robust_perturbations() {
            let sp = pert.setup(&robust(1.0, 0.0));
            let ap = self.analysis(&sp, false)?;
            let rp = self.run(Sys::Robust, &sp.fmu_settings(), None)?;
            let per = rp.period_rms(0).len();
            let (r30, r60) = (
                [rp.rms(0, per / 2), rp.rms(1, per / 2)],
                [rp.rms(0, per), rp.rms(1, per)],
            );
            let bounded = rp.failure.is_none()
                && r60.iter().all(|v| v.is_finite())
                && (0..2).all(|j| r60[j] <= 1.5 * r30[j]);
            t.row(vec![
                format!("bounded over {per} periods, {label}: spectral radius; RMS e in period {} and {per} through the FMUs; steady state −S·r", per / 2),
                "ρ < 1, no growth".into(),
                format!("{:.6}; {} → {}; {}", ap.rho, pair(r30[0], r30[1]), pair(r60[0], r60[1]), steady(&ap)),
                check(ap.rho < 1.0 && bounded),
            ]);
            self.fragment(&format!("robust-rho-{file}"), format!("{:.6}", ap.rho));
            if pert.gain != 1.0 {
                let ss = ap.steady_rms.clone().unwrap_or(vec![f64::NAN; 2]);
                let conv = (0..per).find(|&q| {
                    (q..per).all(|i| (0..2).all(|j| rp.period_rms(j)[i] <= 2.0 * ss[j]))
                });
                let text = conv.map_or("not within the run".to_string(), |q| (q + 1).to_string());
                t.row(vec![
                    format!("convergence, {label}: first period from which the RMS stays ≤ 2× the steady state −S·r, through the FMUs"),
                    "≤ 20".into(),
                    text.clone(),
                    check(conv.is_some_and(|q| q < 20)),
                ]);
                self.fragment(&format!("robust-conv-{file}"), text);
            }
            checks.push((label, rp.clone(), ap.rho));
        }
        let init_ms = run.init_time.as_secs_f64() * 1e3;
        t.row(vec![
            "design at initialization (fmi2ExitInitializationMode through the master; in-process design)".into(),
            "≤ 1 s".into(),
            format!("{init_ms:.0} ms ({:.0} ms)", a.design_time.as_secs_f64() * 1e3),
            check(init_ms <= 1000.0),
        ]);
        self.fragment("robust-init", format!("{init_ms:.0} ms"));
        t.row(vec![
            "margins: uniform input gain factor / dead time (scan + bisection)".into(),
            "0.3 – 3 / ≥ 0.1 s".into(),
            format!("{} / {}", gain_interval(&m), dead_time_ms(&m)),
            check(
                m.gain_low.value() < 0.3 && m.gain_high.value() > 3.0 && m.dead_time.value() > 0.1,
            ),
        ]);
        self.fragment("robust-gain", gain_interval(&m));
        self.fragment(
            "analyze-robust",
            format!("\n```text\n$ prc-fmu analyze --set internal_model=1 --set harmonics=40 --set observer_weighting=1\n{}```\n", analyze::render(&a)),
        );
        self.fragment("robust-deadtime", dead_time_ms(&m));
        let ms = a.peak_s.1;
        self.fragment("robust-peak-s", num(ms));
        self.fragment("robust-peak-t", num(a.peak_t.1));
        self.fragment(
            "robust-gain-guarantee",
            format!("{}–{}", num(ms / (ms + 1.0)), num(ms / (ms - 1.0))),
        );
        self.table("robust-check", &t)?;

        // Side by side with Table 1.
        let t1 = Setup::table1();
        let a1 = self.analysis(&t1, true)?;
        let r1 = self.run(Sys::Paper, &[], Some(400.0))?;
        let m1 = a1.margins.clone().map_err(|e| anyhow!("{e}"))?;
        let mut t = Table::new(&[
            "design",
            "observer states",
            "ρ",
            "RMS e period 3 [deg] j1 / j2",
            "period 20",
            "stable gain factor",
            "dead-time margin",
            "peak σmax(S)",
            "peak σmax(T)",
            "noise gain (H2) j1 / j2",
        ]);
        for (name, an, rn, mm) in [
            ("Table 1 (companion K = 2, Qob = I)", &a1, &r1, &m1),
            ("robust (modal K = 40, harmonic weighting)", &a, &run, &m),
        ] {
            let h2 = an.noise_gain.clone().unwrap_or_default();
            t.row(vec![
                name.into(),
                an.n_states.to_string(),
                format!("{:.5}", an.rho),
                pair(rn.rms(0, 3), rn.rms(1, 3)),
                pair(rn.rms(0, 20), rn.rms(1, 20)),
                gain_interval(mm),
                dead_time_ms(mm),
                num(an.peak_s.1),
                num(an.peak_t.1),
                pair(h2[0], h2[1]),
            ]);
        }
        self.table("robust-compare", &t)?;

        // Tuning: one parameter at a time around the robust configuration (analysis only).
        let variants = tuning_variants();
        let mut t = Table::new(&[
            "variant of the robust mode",
            "ρ",
            "slowest time constant [periods]",
            "steady state (−S·r) [deg] j1 / j2",
            "stable gain factor",
            "dead-time margin",
            "peak σmax(S)",
            "noise gain (H2) j1 / j2",
        ]);
        for (label, f) in &variants {
            let mut v = robust(1.0, 0.0);
            f(&mut v.config);
            let av = self.analysis(&v, true)?;
            let mv = av.margins.clone().map_err(|e| anyhow!("{e}"))?;
            let h2 = av.noise_gain.clone().unwrap_or_default();
            t.row(vec![
                (*label).to_string(),
                format!("{:.6}", av.rho),
                format!("{:.0}", 1.0 / (-(av.rho.ln()) * P as f64)),
                steady(&av),
                gain_interval(&mv),
                dead_time_ms(&mv),
                num(av.peak_s.1),
                pair(h2[0], h2[1]),
            ]);
        }
        self.table("tuning", &t)?;

        let mut sys = run.sys.clone();
        sys.name =
            "Robust configuration (modal K = 40, w_k = 1/√k, rob 1e5, periodic start), nominal arm, last period"
                .into();
        let path = self.figure("robust-period20.png");
        write_run_png(&sys, &run.rec, &path)?;
        self.fragment("cmd-robust", format!("`{}`", run.command));

        let mut curves = [Vec::new(), Vec::new()];
        for (j, c) in curves.iter_mut().enumerate() {
            c.push(("Table 1, nominal".to_string(), r1.period_rms(j)));
            c.push(("robust, nominal".to_string(), run.period_rms(j)));
            for (label, rp, rho) in &checks {
                c.push((format!("robust, {label} (ρ = {rho:.5})"), rp.period_rms(j)));
            }
        }
        self.rms_per_period_figure("robust-convergence.png", "Robust configuration vs Table 1 through the FMUs: nominal, gain 0.3 / 3, dead time 0.1 s, freq_scale 0.8 / 1.2", &curves, (640, 440))?;
        let path = self.figure("sigma-robust.png");
        write_figure(
            &path,
            "S and T at the plant output: Table 1 vs the robust configuration (σmax solid, σmin dashed)",
            &sigma_panels(&[("Table 1", &a1), ("robust", &a)], true),
            1,
            (1100, 420),
        )?;
        self.robust_frontier()?;
        self.loop_views()
    }

    /// Why freq_scale is hard (the mismatch phase per harmonic) and the frontier of
    /// tracking, robustness and convergence over the observer tuning (in process: the
    /// controller against the ArmPlant simulator, `study::sim`; analysis for ρ and −S·r).
    fn robust_frontier(&mut self) -> Result<()> {
        let k_max = 40;
        let mut series = Vec::new();
        for (i, (label, pert, _)) in robust_perturbations().into_iter().enumerate().skip(2) {
            let ph = sim::mismatch_phase(&pert, 0.05, 20.0, k_max)?;
            let worst = ph.iter().copied().fold(0.0, f64::max);
            self.fragment(
                &format!("phase-max-{}", label.replace(' ', "")),
                format!("{worst:.1}°"),
            );
            series.push(Series::new(
                format!("{label} (max {worst:.1}°)"),
                i,
                Style::Stems,
                ph.iter()
                    .enumerate()
                    .map(|(k, &v)| ((k + 1) as f64, v))
                    .collect(),
            ));
        }
        series.push(Series::new(
            "90°: a slow learning loop at k diverges beyond",
            6,
            Style::Dashed,
            vec![(0.5, 90.0), (k_max as f64 + 0.5, 90.0)],
        ));
        let path = self.figure("mismatch-phase.png");
        write_figure(
            &path,
            "Largest |phase| of eig(G_true·G_model⁻¹) at the harmonics k (gain errors: 0°)",
            &[Panel {
                title: "exact ZOH models at Ts = 0.05 s, ω_k = 2πk/20 s".into(),
                xlabel: "harmonic k".into(),
                ylabel: "phase [deg]".into(),
                y_range: Some((0.0, 100.0)),
                legend: Legend::UpperLeft,
                series,
                ..Panel::default()
            }],
            1,
            (1000, 420),
        )?;

        // The frontier over (rob, p): all perturbations, 60 periods each, in process.
        // (label, rob, p, K); the last three are the second attempt at ≤ 20 periods at
        // gain 0.3 (faster learning, or fewer harmonics to learn).
        let candidates: Vec<(String, f64, f64, usize)> = vec![
            ("before (rob 1e4, p = 1)".into(), 1e4, 1.0, 40),
            ("rob 3e4, p = 1".into(), 3e4, 1.0, 40),
            ("rob 1e5, p = 1".into(), 1e5, 1.0, 40),
            ("rob 1e5, p = 0.5 (recommended)".into(), 1e5, 0.5, 40),
            ("rob 1e5, p = 0.25".into(), 1e5, 0.25, 40),
            ("rob 2e5, p = 0".into(), 2e5, 0.0, 40),
            ("rob 5e4, p = 0.5".into(), 5e4, 0.5, 40),
            ("rob 3e4, p = 0.75".into(), 3e4, 0.75, 40),
            ("rob 5e4, p = 0.5, K = 30".into(), 5e4, 0.5, 30),
        ];
        let mut head = vec![
            "observer tuning (periodic start; K = 40 unless said)".to_string(),
            "nominal RMS, period 3 [deg] j1 / j2".into(),
        ];
        for (label, _, _) in robust_perturbations() {
            head.push(format!("{label}: ρ"));
        }
        head.push("periods to 2× steady state, gain 0.3 / 3".into());
        head.push("binding requirement".into());
        let hr: Vec<&str> = head.iter().map(String::as_str).collect();
        let mut t = Table::new(&hr);
        let periods = 60;
        for (label, rob, p, k) in candidates {
            let mut s = robust(1.0, 0.0);
            s.config.rob = rob;
            s.config.harmonics = k;
            s.config.weighting = ObserverWeighting::Harmonic { exponent: p };
            let nom = sim::simulate_prc(&s.config, &sim::Perturbed::nominal(), 3)?.period_rms();
            let mut row = vec![label, pair(nom[0][2], nom[1][2])];
            let mut conv = Vec::new();
            let mut unstable = Vec::new();
            for (pl, pert, _) in robust_perturbations() {
                let rho = pert.spectral_radius(&s)?;
                row.push(format!("{rho:.6}"));
                if rho >= 1.0 {
                    unstable.push(pl);
                }
                if pert.gain != 1.0 {
                    if rho >= 1.0 {
                        conv.push("–".to_string());
                        continue;
                    }
                    let a = analyze::analyze(
                        &pert.setup(&s),
                        &analyze::AnalyzeOptions {
                            margins: false,
                            per_decade: 10,
                        },
                    )?;
                    let ss = a.steady_rms.unwrap_or(vec![f64::NAN; 2]);
                    let r = sim::simulate_prc(&s.config, &pert, periods)?.period_rms();
                    let q = (0..periods)
                        .find(|&q| (q..periods).all(|i| (0..2).all(|j| r[j][i] <= 2.0 * ss[j])));
                    conv.push(q.map_or(format!("> {periods}"), |q| (q + 1).to_string()));
                }
            }
            row.push(conv.join(" / "));
            let accurate = nom[0][2] <= 0.006 && nom[1][2] <= 0.009;
            row.push(if !unstable.is_empty() {
                format!("unstable at {}", unstable.join(", "))
            } else if !accurate {
                "nominal RMS (≤ 0.006 / 0.009)".into()
            } else {
                "convergence at gain 0.3".into()
            });
            t.row(row);
        }
        self.table("robust-frontier", &t)?;
        Ok(())
    }
}

type Tweak = Box<dyn Fn(&mut ControllerConfig)>;

/// One parameter at a time around the robust configuration (the tuning table).
fn tuning_variants() -> Vec<(&'static str, Tweak)> {
    vec![
        (
            "as recommended (K = 40, p = 0.5, rob = 1e5, rc = 0.1)",
            Box::new(|_| {}),
        ),
        ("rob = 1e4", Box::new(|c| c.rob = 1e4)),
        ("rob = 1e6", Box::new(|c| c.rob = 1e6)),
        (
            "weight_exponent p = 0",
            Box::new(|c| c.weighting = ObserverWeighting::Harmonic { exponent: 0.0 }),
        ),
        (
            "weight_exponent p = 1",
            Box::new(|c| c.weighting = ObserverWeighting::Harmonic { exponent: 1.0 }),
        ),
        ("harmonics K = 20", Box::new(|c| c.harmonics = 20)),
        ("harmonics K = 60", Box::new(|c| c.harmonics = 60)),
        ("rc = 1", Box::new(|c| c.rc = 1.0)),
    ]
}

/// The perturbations the recommended configuration must hold (label, plant, marker name).
pub(crate) fn robust_perturbations() -> Vec<(&'static str, sim::Perturbed, &'static str)> {
    let n = sim::Perturbed::nominal;
    vec![
        (
            "input gain 0.3",
            sim::Perturbed { gain: 0.3, ..n() },
            "gain0.3",
        ),
        ("input gain 3", sim::Perturbed { gain: 3.0, ..n() }, "gain3"),
        (
            "dead time 0.1 s",
            sim::Perturbed {
                dead_time: 0.1,
                ..n()
            },
            "deadtime0.1",
        ),
        (
            "freq_scale 0.8",
            sim::Perturbed {
                freq_scale: 0.8,
                ..n()
            },
            "fs0.8",
        ),
        (
            "freq_scale 1.2",
            sim::Perturbed {
                freq_scale: 1.2,
                ..n()
            },
            "fs1.2",
        ),
    ]
}
