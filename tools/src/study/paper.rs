//! Figures 2–4 of the paper, the pole maps and the measurement-noise trade-off.

use std::rc::Rc;

use anyhow::{Result, anyhow};

use super::cache::Run;
use super::*;

impl Study {
    pub(crate) fn paper(&mut self) -> Result<()> {
        let robs = [1e3, 1e4, 1e5];
        self.prefetch(&robs.map(|rob| table1(rob, 1.0)));
        // Figures 2 and 3 (nominal plant, 3 periods) and the nominal table.
        let mut t = Table::new(&[
            "rob",
            "ρ (plant = model)",
            "RMS e, 3rd period [deg] j1 / j2",
            "max |e|, 3rd period [deg] j1 / j2",
            "stable gain factor",
            "dead-time margin",
            "peak σmax(S)",
            "peak σmax(T)",
            "noise gain (H2) j1 / j2",
        ]);
        let mut nominal = Vec::new();
        for rob in robs {
            let s = table1(rob, 1.0);
            let run = self.run(Sys::Paper, &s.fmu_settings(), None)?;
            let a = self.analysis(&s, true)?;
            let m = a.margins.as_ref().map_err(|e| anyhow!("{e}"))?;
            let (e1, e2) = (run.error(0), run.error(1));
            let rms = [run.rms(0, 3), run.rms(1, 3)];
            let h2 = a.noise_gain.clone().unwrap_or_default();
            t.row(vec![
                rob_text(rob),
                format!("{:.4}", a.rho),
                pair(rms[0], rms[1]),
                pair(Run::max_of(&e1, 3), Run::max_of(&e2, 3)),
                gain_interval(m),
                dead_time_ms(m),
                num(a.peak_s.1),
                num(a.peak_t.1),
                pair(h2[0], h2[1]),
            ]);
            let r = rob_text(rob);
            self.fragment(&format!("rho-{r}"), format!("{:.4}", a.rho));
            self.fragment(&format!("rms-{r}"), pair(rms[0], rms[1]));
            self.fragment(&format!("gain-{r}"), gain_interval(m));
            self.fragment(&format!("deadtime-{r}"), dead_time_ms(m));
            let fig = if rob == 1e4 {
                Some((
                    "fig2-table1.png",
                    "Figure 2 analogue: Table 1 (rob = 1e4), nominal arm, 3rd period",
                ))
            } else if rob == 1e5 {
                Some((
                    "fig3-rob1e5.png",
                    "Figure 3 analogue: Table 1 with rob = 1e5, nominal arm, 3rd period",
                ))
            } else {
                None
            };
            if let Some((file, title)) = fig {
                let mut sys = run.sys.clone();
                sys.name = title.into();
                let path = self.figure(file);
                write_run_png(&sys, &run.rec, &path)?;
                self.fragment(&format!("cmd-{file}"), format!("`{}`", run.command));
            }
            nominal.push((rob, rms, a));
        }
        self.table("paper-nominal", &t)?;
        let a1 = nominal[1].2.clone();
        self.fragment(
            "analyze-table1",
            format!(
                "\n```text\n$ prc-fmu analyze\n{}```\n",
                analyze::render(&a1)
            ),
        );

        // Figure 4: gain 0.93, 20 periods.
        let gain = 0.93;
        let mut t = Table::new(&[
            "rob",
            "ρ at gain 0.93",
            "RMS e period 1 [deg] j1 / j2",
            "period 5",
            "period 10",
            "period 20",
            "max |e| period 20 [deg] j1 / j2",
            "verdict",
        ]);
        let mut curves = [Vec::new(), Vec::new()];
        let mut perturbed = Vec::new();
        for rob in robs {
            let s = table1(rob, gain);
            let run = self.run(Sys::Paper, &s.fmu_settings(), Some(400.0))?;
            let a = self.analysis(&s, false)?;
            let (e1, e2) = (run.error(0), run.error(1));
            let per = |p: usize| pair(run.rms(0, p), run.rms(1, p));
            let last = run.rms(0, 20).max(run.rms(1, 20));
            let first = run.rms(0, 5).max(run.rms(1, 5));
            let verdict = if a.rho >= 1.0 && last > 10.0 * first {
                "diverges (ρ > 1)"
            } else if a.rho < 1.0 && last <= 1.5 * first {
                "bounded (ρ < 1)"
            } else {
                "inconsistent: check"
            };
            t.row(vec![
                rob_text(rob),
                format!("{:.5}", a.rho),
                per(1),
                per(5),
                per(10),
                per(20),
                pair(Run::max_of(&e1, 20), Run::max_of(&e2, 20)),
                verdict.into(),
            ]);
            self.fragment(
                &format!("rho093-{}", rob_text(rob)),
                format!("{:.5}", a.rho),
            );
            self.fragment(&format!("rms20-093-{}", rob_text(rob)), per(20));
            for (j, c) in curves.iter_mut().enumerate() {
                c.push((
                    format!("rob = {}, ρ = {:.4}", rob_text(rob), a.rho),
                    run.period_rms(j),
                ));
            }
            if rob == 1e3 {
                let mut sys = run.sys.clone();
                sys.name =
                    "Figure 4 analogue: rob = 1e3 on the plant with input gain 0.93 (20 periods)"
                        .into();
                let path = self.figure("fig4-rob1e3-gain093.png");
                let mut fig = cosim::plot::run_figure(&sys, &run.rec, Some(20.0), true)?;
                for col in &mut fig.columns {
                    for p in col.iter_mut() {
                        p.ticks = Some((8, 6));
                    }
                    // The error as a log envelope: |e| grows by ρ⁴⁰⁰ per period.
                    if let Some(p) = col.get_mut(1) {
                        p.ylog = true;
                        p.ylabel = "|e| [deg], log".into();
                        for s in &mut p.series {
                            s.label = format!("|{}|", s.label);
                            for pt in &mut s.data {
                                pt.1 = pt.1.abs();
                            }
                        }
                    }
                    // The control: a zoom on the last 3 s shows the 1.6 Hz oscillation.
                    if let Some(p) = col.get_mut(2) {
                        p.x_range = Some((397.0, 400.0));
                        p.title = format!("{} (zoom: last 3 s)", p.title);
                        p.ylabel = format!("{} (dimensionless)", p.ylabel);
                        let t0 = 397.0;
                        for s in &mut p.series {
                            s.data.retain(|pt| pt.0 >= t0);
                        }
                    }
                }
                fig.write(&path, cosim::plot::Compression::Fast)?;
                self.fragment("cmd-fig4", format!("`{} --plot all`", run.command));
            }
            perturbed.push((rob, a));
        }
        self.table("paper-perturbed", &t)?;
        let panels: Vec<Panel> = (0..2)
            .map(|j| {
                self.per_period_panel(
                    "RMS tracking error per period, input gain 0.93",
                    j,
                    &curves[j],
                    "RMS e [deg]",
                    Legend::UpperLeft,
                )
            })
            .collect();
        let path = self.figure("fig4-period-rms.png");
        write_figure(
            &path,
            "Table 1 on the plant with input gain 0.93: rob = 1e3 diverges, 1e4 and 1e5 stay bounded",
            &panels,
            2,
            (640, 420),
        )?;
        // Pole maps of rob = 1e3, nominal and perturbed, zoomed at the largest eigenvalue.
        let a_nom = nominal[0].2.clone();
        let a_per = perturbed[0].1.clone();
        let top = a_per.eigenvalues[0];
        let ev_nom: &[prc::analysis::C64] = &a_nom.eigenvalues;
        let ev_per: &[prc::analysis::C64] = &a_per.eigenvalues;
        let zoom = pole_panel(
            &format!(
                "near the largest eigenvalue ({:+.4} {:+.4}i)",
                top.re,
                top.im.abs()
            ),
            &[("gain 1", ev_nom), ("gain 0.93", ev_per)],
            Some((prc::analysis::C64::new(top.re, top.im.abs()), 0.03)),
        );
        let path = self.figure("poles-rob1e3.png");
        write_figure(
            &path,
            &format!(
                "Closed-loop eigenvalues, Table 1 with rob = 1e3: ρ = {:.4} (gain 1), {:.4} (gain 0.93)",
                a_nom.rho, a_per.rho
            ),
            &[
                pole_panel(
                    "unit disc",
                    &[("gain 1", ev_nom), ("gain 0.93", ev_per)],
                    None,
                ),
                zoom,
            ],
            2,
            (560, 560),
        )?;
        // S and T of the three designs.
        let items: Vec<(String, Rc<Analysis>)> = nominal
            .iter()
            .map(|(rob, _, a)| (format!("rob = {}", rob_text(*rob)), a.clone()))
            .collect();
        let refs: Vec<(&str, &Analysis)> = items.iter().map(|(l, a)| (l.as_str(), &**a)).collect();
        let path = self.figure("sigma-table1-rob.png");
        write_figure(
            &path,
            "Table 1: σmax of S and T at the plant output for rob = 1e3, 1e4, 1e5 (nominal arm)",
            &sigma_panels(&refs, false),
            1,
            (1100, 400),
        )?;

        // Measurement noise: table and the rob sweep.
        let noise = 0.1;
        let sweep = [1e2, 3e2, 1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6];
        let mut t = Table::new(&[
            "rob",
            "RMS e without noise [deg] j1 / j2",
            "RMS e with noise 0.1 deg, true angle [deg] j1 / j2",
            "predicted √(e₀² + (0.1·H2)²) j1 / j2",
            "RMS of measured y − r j1 / j2",
            "noise gain (H2) j1 / j2",
        ]);
        let mut pts: Vec<[f64; 9]> = Vec::new();
        for rob in sweep {
            let s = table1(rob, 1.0);
            let clean = self.run(Sys::Paper, &s.fmu_settings(), None)?;
            if clean.failure.is_some() {
                continue;
            }
            let a = self.analysis(&s, false)?;
            if a.rho >= 1.0 {
                continue;
            }
            let noisy = self.run(Sys::PaperNoise, &s.fmu_settings(), None)?;
            let e0 = [clean.rms(0, 3), clean.rms(1, 3)];
            let et = [
                Run::rms_of(&noisy.error(0), 3, 50),
                Run::rms_of(&noisy.error(1), 3, 50),
            ];
            let em = [
                Run::rms_of(&noisy.error_of("ArmPlant.y1", 0), 3, 50),
                Run::rms_of(&noisy.error_of("ArmPlant.y2", 1), 3, 50),
            ];
            let h2 = a.noise_gain.clone().unwrap_or(vec![f64::NAN; 2]);
            let pred = [
                (e0[0].powi(2) + (noise * h2[0]).powi(2)).sqrt(),
                (e0[1].powi(2) + (noise * h2[1]).powi(2)).sqrt(),
            ];
            if robs.contains(&rob) {
                t.row(vec![
                    rob_text(rob),
                    pair(e0[0], e0[1]),
                    pair(et[0], et[1]),
                    pair(pred[0], pred[1]),
                    pair(em[0], em[1]),
                    pair(h2[0], h2[1]),
                ]);
                self.fragment(&format!("noise-{}", rob_text(rob)), pair(et[0], et[1]));
            }
            pts.push([
                rob, e0[0], e0[1], et[0], et[1], pred[0], pred[1], h2[0], h2[1],
            ]);
        }
        self.table("paper-noise", &t)?;
        // The same over 5 noise seeds (in process: the controller against the ArmPlant
        // simulator with a noisy and a noise-free instance, like paper_noise.toml).
        let mut t = Table::new(&[
            "rob",
            "RMS e, true angle, periods 3–50, mean over seeds 1–5 [deg] j1 / j2",
            "min – max over the seeds, joint 1",
            "min – max over the seeds, joint 2",
        ]);
        for rob in robs {
            let s = table1(rob, 1.0);
            let mut v: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
            for seed in 1..=5u64 {
                let pert = sim::Perturbed {
                    noise_std: noise,
                    seed,
                    ..sim::Perturbed::nominal()
                };
                let run = sim::simulate_prc(&s.config, &pert, 50)?;
                for (j, vj) in v.iter_mut().enumerate() {
                    let e = &run.e[j][2 * P + 1..];
                    vj.push(sim::rms(e));
                }
            }
            let mean = |x: &Vec<f64>| x.iter().sum::<f64>() / x.len() as f64;
            let span = |x: &Vec<f64>| {
                format!(
                    "{} – {}",
                    num(x.iter().copied().fold(f64::INFINITY, f64::min)),
                    num(x.iter().copied().fold(0.0, f64::max))
                )
            };
            t.row(vec![
                rob_text(rob),
                pair(mean(&v[0]), mean(&v[1])),
                span(&v[0]),
                span(&v[1]),
            ]);
        }
        self.table("paper-noise-seeds", &t)?;
        let panels: Vec<Panel> = (0..2)
            .map(|j| {
                let col = |c: usize| pts.iter().map(|p| (p[0], p[c])).collect::<Vec<_>>();
                Panel {
                    title: format!("joint {}", j + 1),
                    xlabel: "rob".into(),
                    ylabel: "RMS tracking error [deg]".into(),
                    xlog: true,
                    ylog: true,
                    // Joint 2 spans less than a decade: force ticks.
                    ticks: Some((10, 8)),
                    legend: Legend::LowerRight,
                    series: vec![
                        Series::new("no noise (co-simulation)", 0, Style::Solid, col(1 + j)),
                        Series::new(
                            "noise part 0.1·H2 (analysis)",
                            1,
                            Style::Dashed,
                            pts.iter().map(|p| (p[0], noise * p[7 + j])).collect(),
                        ),
                        Series::new("total, predicted", 2, Style::Dashed, col(5 + j)),
                        Series::new(
                            "total, co-simulation with noise",
                            3,
                            Style::Points,
                            col(3 + j),
                        ),
                    ],
                    ..Panel::default()
                }
            })
            .collect();
        let path = self.figure("noise-rob-tradeoff.png");
        write_figure(
            &path,
            "Table 1 with measurement noise (σ = 0.1 deg): tracking accuracy vs noise rejection over rob",
            &panels,
            2,
            (640, 440),
        )?;
        Ok(())
    }
}
