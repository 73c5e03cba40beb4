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
        let rms20 = [run.rms(0, 20), run.rms(1, 20)];
        let mut t = Table::new(&[
            "requirement (issue 7, SPEC §7)",
            "required",
            "result",
            "met",
        ]);
        t.row(vec![
            "RMS tracking error, 20th period, through the FMUs [deg] j1 / j2".into(),
            "≤ 0.01".into(),
            pair(rms20[0], rms20[1]),
            check(rms20[0] <= 0.01 && rms20[1] <= 0.01),
        ]);
        self.fragment("robust-rms20", pair(rms20[0], rms20[1]));
        let mut checks = Vec::new();
        for (label, g, tau, file) in [
            ("uniform input gain 0.3", 0.3, 0.0, "gain0.3"),
            ("uniform input gain 3", 3.0, 0.0, "gain3"),
            ("input dead time 0.1 s", 1.0, 0.1, "deadtime0.1"),
        ] {
            let sp = robust(g, tau);
            let ap = self.analysis(&sp, false)?;
            let rp = self.run(Sys::Robust, &sp.fmu_settings(), None)?;
            let r20 = [rp.rms(0, 20), rp.rms(1, 20)];
            t.row(vec![
                format!("closed loop stable, {label}: spectral radius (RMS e in period 20 through the FMUs; steady state −S·r)"),
                "< 1".into(),
                format!("{:.6} ({}; {})", ap.rho, pair(r20[0], r20[1]), steady(&ap)),
                check(ap.rho < 1.0 && rp.failure.is_none() && r20[0].is_finite()),
            ]);
            self.fragment(&format!("robust-rho-{file}"), format!("{:.6}", ap.rho));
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
            format!("\n```text\n$ cosim analyze --set internal_model=1 --set harmonics=40 --set observer_weighting=1\n{}```\n", analyze::render(&a)),
        );
        self.fragment("robust-deadtime", dead_time_ms(&m));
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
            "Robust configuration (modal K = 40, harmonic weighting), nominal arm, 20th period"
                .into();
        let path = self.figure("robust-period20.png");
        cosim::plot::write_png(&sys, &run.rec, Some(20.0), false, &path)?;
        self.fragment("cmd-robust", format!("`{}`", run.command));

        let mut curves = [Vec::new(), Vec::new()];
        for (j, c) in curves.iter_mut().enumerate() {
            c.push(("Table 1, nominal".to_string(), r1.period_rms(j)));
            c.push(("robust, nominal".to_string(), run.period_rms(j)));
            for (label, rp, rho) in &checks {
                c.push((format!("robust, {label} (ρ = {rho:.5})"), rp.period_rms(j)));
            }
        }
        let panels: Vec<Panel> = (0..2)
            .map(|j| {
                self.per_period_panel(
                    "RMS tracking error per period",
                    j,
                    &curves[j],
                    "RMS e [deg]",
                    Legend::UpperRight,
                )
            })
            .collect();
        let path = self.figure("robust-convergence.png");
        write_figure(
            &path,
            "Robust configuration vs Table 1 through the FMUs: nominal, gain 0.3 / 3, dead time 0.1 s",
            &panels,
            2,
            (640, 440),
        )?;
        let path = self.figure("sigma-robust.png");
        write_figure(
            &path,
            "S and T at the plant output: Table 1 vs the robust configuration (σmax solid, σmin dashed)",
            &sigma_panels(&[("Table 1", &a1), ("robust", &a)], true),
            1,
            (1100, 420),
        )?;
        Ok(())
    }
}

type Tweak = Box<dyn Fn(&mut ControllerConfig)>;

/// One parameter at a time around the robust configuration (the tuning table).
fn tuning_variants() -> Vec<(&'static str, Tweak)> {
    vec![
        (
            "as recommended (K = 40, p = 1, rob = 1e4, rc = 0.1)",
            Box::new(|_| {}),
        ),
        ("rob = 1e3", Box::new(|c| c.rob = 1e3)),
        ("rob = 1e5", Box::new(|c| c.rob = 1e5)),
        (
            "weight_exponent p = 0",
            Box::new(|c| c.weighting = ObserverWeighting::Harmonic { exponent: 0.0 }),
        ),
        (
            "weight_exponent p = 2",
            Box::new(|c| c.weighting = ObserverWeighting::Harmonic { exponent: 2.0 }),
        ),
        ("harmonics K = 20", Box::new(|c| c.harmonics = 20)),
        ("harmonics K = 60", Box::new(|c| c.harmonics = 60)),
        ("rc = 1", Box::new(|c| c.rc = 1.0)),
    ]
}
