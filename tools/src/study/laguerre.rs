//! The Laguerre parameterization of the future moves against the pulse basis.

use anyhow::Result;

use super::*;

impl Study {
    pub(crate) fn laguerre(&mut self) -> Result<()> {
        // The same number of decision variables per input: Nc pulses or N Laguerre terms.
        let mut rows: Vec<(String, Setup, &str)> = Vec::new();
        for n in [2usize, 3, 6] {
            let mut p = Setup::table1();
            p.config.nc = n;
            rows.push((format!("pulse, Nc = {n}"), p.clone(), "Table 1"));
            for a in [0.5, 0.8] {
                let mut l = Setup::table1();
                l.config.basis = InputBasis::Laguerre { a, terms: n };
                rows.push((format!("Laguerre, N = {n}, a = {a}"), l, "Table 1"));
            }
        }
        for (label, basis) in [
            ("Np = 60: pulse, Nc = 3", InputBasis::Pulse),
            (
                "Np = 60: Laguerre, N = 3, a = 0.8",
                InputBasis::Laguerre { a: 0.8, terms: 3 },
            ),
        ] {
            let mut l = Setup::table1();
            l.config.np = 60;
            l.config.nc = 3;
            l.config.basis = basis;
            rows.push((label.to_string(), l, "Table 1"));
        }
        for (label, basis) in [
            ("pulse, Nc = 3", InputBasis::Pulse),
            (
                "Laguerre, N = 3, a = 0.5",
                InputBasis::Laguerre { a: 0.5, terms: 3 },
            ),
            (
                "Laguerre, N = 3, a = 0.8",
                InputBasis::Laguerre { a: 0.8, terms: 3 },
            ),
        ] {
            let mut r = robust(1.0, 0.0);
            r.config.nc = 3;
            r.config.basis = basis;
            rows.push((label.to_string(), r, "robust"));
        }
        let mut t = Table::new(&[
            "controller",
            "moves",
            "decision variables",
            "RMS e [deg] j1 / j2 (Table 1: period 3; robust: period 20)",
            "steady state (−S·r)",
            "ρ",
            "stable gain factor",
            "dead-time margin",
            "peak σmax(S)",
            "noise gain (H2) j1 / j2",
            "design [ms]",
            "step [µs]: unconstrained / rate-limited",
        ]);
        self.prefetch(&rows.iter().map(|(_, s, _)| s.clone()).collect::<Vec<_>>());
        for (label, s, base) in &rows {
            let stop = if *base == "robust" { 400.0 } else { 60.0 };
            let run = self.run(Sys::Paper, &s.fmu_settings(), Some(stop))?;
            let a = self.analysis(s, true)?;
            let period = if *base == "robust" { 20 } else { 3 };
            let (rms, margins) = match (&run.failure, &a.margins) {
                (None, Ok(m)) => (
                    pair(run.rms(0, period), run.rms(1, period)),
                    (gain_interval(m), dead_time_ms(m)),
                ),
                (f, m) => (
                    f.as_deref()
                        .unwrap_or("")
                        .lines()
                        .last()
                        .unwrap_or("–")
                        .to_string(),
                    (m.as_ref().err().cloned().unwrap_or_default(), "–".into()),
                ),
            };
            let h2 = a.noise_gain.clone().unwrap_or(vec![f64::NAN; 2]);
            let (t_free, t_lim) = step_times(&s.config)?;
            let npar = match s.config.basis {
                InputBasis::Pulse => 2 * s.config.nc,
                InputBasis::Laguerre { terms, .. } => 2 * terms,
            };
            t.row(vec![
                (*base).into(),
                label.clone(),
                npar.to_string(),
                rms,
                steady(&a),
                format!("{:.5}", a.rho),
                margins.0,
                margins.1,
                num(a.peak_s.1),
                pair(h2[0], h2[1]),
                format!("{:.1}", a.design_time.as_secs_f64() * 1e3),
                format!("{t_free:.2} / {t_lim:.2}"),
            ]);
        }
        self.table("laguerre", &t)?;

        // The basis functions: u(k+j) for each decision variable (one input).
        let mut panels = Vec::new();
        for a in [0.0, 0.5, 0.8] {
            let basis = InputBasis::Laguerre { a, terms: 3 };
            let series = (0..3)
                .map(|c| {
                    Series::new(
                        if c == 0 {
                            "ζ₀ = first move ũ(k)".to_string()
                        } else {
                            format!("ζ{}", ["₀", "₁", "₂"][c])
                        },
                        c,
                        Style::Stems,
                        (0..20)
                            .map(|j| (j as f64, basis.input_map(j, 1, 3)[(0, c)]))
                            .collect(),
                    )
                })
                .collect();
            panels.push(Panel {
                title: if a == 0.0 {
                    "a = 0: the pulse basis (Nc = 3)".into()
                } else {
                    format!("Laguerre, N = 3, a = {a}")
                },
                xlabel: "j (samples ahead)".into(),
                ylabel: "ũ(k+j) per unit parameter".into(),
                x_range: Some((0.0, 19.0)),
                series,
                ..Panel::default()
            });
        }
        let path = self.figure("laguerre-basis.png");
        write_figure(
            &path,
            "Future-move parameterizations over the prediction horizon Np = 20 (first decision variable = first move)",
            &panels,
            3,
            (470, 360),
        )?;
        Ok(())
    }
}
