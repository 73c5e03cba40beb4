//! The loop seen from the plant input and over the perturbations: σ(S), σ(T) with the
//! loop broken at u (where gain and delay errors act), disk margins at both break points,
//! the spectral radius against input gain, dead time and freq_scale, and the start-up
//! period in the time domain (at-rest against periodic start, through the FMUs).

use anyhow::{Result, anyhow, bail};
use nalgebra::DMatrix;
use prc::analysis::{C64, ClosedLoop, Perturbation, loop_spectral_radius, sampled_plant};
use prc::closed_loop::closed_loop_matrix;

use super::cache::Run;
use super::*;

/// The loop of `s` broken at the plant input: d enters beside u (x_p(k+1) = … + B G (u + d)),
/// the output is u = −Kz ẑ, so G(z) = d → u and S_i = I + G, T_i = −G.
fn input_loop(s: &Setup) -> Result<ClosedLoop> {
    let (ctrl, ss, _) = analyze::design(s)?;
    let plant = sampled_plant(&ss.frequency_scaled(s.freq_scale), s.config.ts, &s.pert)?;
    let a = closed_loop_matrix(&ctrl, &plant);
    let (np, nz, m) = (plant.a.nrows(), ctrl.ao().nrows(), plant.b.ncols());
    let g = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&plant.gain));
    let mut b = DMatrix::zeros(np + nz, m);
    b.view_mut((0, 0), (np, m)).copy_from(&(&plant.b * g));
    let mut c = DMatrix::zeros(m, np + nz);
    c.view_mut((0, np), (m, nz))
        .copy_from(&(-ctrl.state_feedback()));
    Ok(ClosedLoop { a, b, c })
}

/// The loop broken at the plant output (`prc::analysis::ClosedLoop`: S = I + G).
fn output_loop(s: &Setup) -> Result<ClosedLoop> {
    let (ctrl, ss, _) = analyze::design(s)?;
    let plant = sampled_plant(&ss.frequency_scaled(s.freq_scale), s.config.ts, &s.pert)?;
    Ok(ClosedLoop::new(&ctrl, &plant)?)
}

/// The balanced (skew 0) disk margin α = 1 / max_ω σ_max(S − I/2) of a loop whose
/// G = S − I is `lp`'s response, with the frequency of the peak [Hz]. With σ_max of the
/// full matrix it covers simultaneous complex perturbations of all channels.
fn disk_margin(lp: &ClosedLoop, omegas: &[f64], ts: f64) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for (w, g) in omegas.iter().zip(lp.response(omegas)) {
        let Some(g) = g else { continue };
        let m = g.nrows();
        let s_half = g + DMatrix::<C64>::identity(m, m) * C64::new(0.5, 0.0);
        let v = prc::analysis::singular_values(&s_half).0;
        if v > worst.0 {
            worst = (v, w / (2.0 * std::f64::consts::PI * ts));
        }
    }
    (1.0 / worst.0, worst.1)
}

/// Gain interval and phase margin of a disk of size α (skew 0).
fn disk_text(alpha: f64) -> (String, String) {
    let h = alpha / 2.0;
    let gains = if h < 1.0 {
        format!(
            "{} – {}",
            num((1.0 - h) / (1.0 + h)),
            num((1.0 + h) / (1.0 - h))
        )
    } else {
        "0 – ∞".into()
    };
    (gains, format!("±{:.1}°", (2.0 * h.atan()).to_degrees()))
}

impl Study {
    /// σ(S), σ(T) at the plant input and the disk margins of Table 1 and the robust mode.
    pub(crate) fn loop_views(&mut self) -> Result<()> {
        let designs = [("Table 1", Setup::table1()), ("robust", robust(1.0, 0.0))];
        let mut t = Table::new(&[
            "design",
            "peak σmax(S) output / input",
            "peak σmax(T) output / input",
            "disk margin α, output (gain range; phase)",
            "disk margin α, input (gain range; phase)",
            "stable uniform gain factor (scan)",
        ]);
        let mut items = Vec::new();
        for (name, s) in &designs {
            let a = self.analysis(s, true)?;
            let omegas: Vec<f64> = a
                .freq_hz
                .iter()
                .map(|f| 2.0 * std::f64::consts::PI * f * s.config.ts)
                .collect();
            let (lo, li) = (output_loop(s)?, input_loop(s)?);
            let sig_in = li.sigma(&omegas);
            let peak = |v: &[prc::analysis::SigmaPoint], s: bool| {
                v.iter()
                    .map(|p| if s { p.s_max } else { p.t_max })
                    .fold(0.0, f64::max)
            };
            let (ao, fo) = disk_margin(&lo, &omegas, s.config.ts);
            let (ai, fi) = disk_margin(&li, &omegas, s.config.ts);
            let (go, po) = disk_text(ao);
            let (gi, pi) = disk_text(ai);
            let m = a.margins.clone().map_err(|e| anyhow!("{e}"))?;
            t.row(vec![
                (*name).to_string(),
                format!(
                    "{} / {}",
                    num(peak(&a.sigma, true)),
                    num(peak(&sig_in, true))
                ),
                format!(
                    "{} / {}",
                    num(peak(&a.sigma, false)),
                    num(peak(&sig_in, false))
                ),
                format!("{} at {:.2} Hz ({go}; {po})", num(ao), fo),
                format!("{} at {:.2} Hz ({gi}; {pi})", num(ai), fi),
                gain_interval(&m),
            ]);
            let mut at_input = (*a).clone();
            at_input.sigma = sig_in;
            items.push((format!("{name}, output"), (*a).clone()));
            items.push((format!("{name}, input"), at_input));
        }
        self.table("disk-margins", &t)?;
        let refs: Vec<(&str, &Analysis)> = items.iter().map(|(l, a)| (l.as_str(), a)).collect();
        let path = self.figure("sigma-input.png");
        write_figure(
            &path,
            "σmax of S and T with the loop broken at the plant output and at the plant input",
            &sigma_panels(&refs, false),
            1,
            (1100, 420),
        )?;
        self.rho_sweep()?;
        self.startup()
    }

    /// ρ against uniform input gain, dead time and freq_scale for Table 1 and the robust
    /// mode: ρ itself (top) and the distance 1 − ρ of the stable points (bottom, log).
    fn rho_sweep(&mut self) -> Result<()> {
        // Coarse over the range, fine around the nominal point (Table 1's window is narrow).
        let grid = |coarse: Vec<f64>, fine: Vec<f64>| {
            let mut v: Vec<f64> = coarse.into_iter().chain(fine).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
            v
        };
        let gains = grid(
            (0..=24)
                .map(|i| 10f64.powf(-1.0 + i as f64 / 12.0))
                .collect(),
            (0..=20).map(|i| 0.9 + 0.01 * i as f64).collect(),
        );
        let delays = grid(
            (0..=20).map(|i| 0.01 * i as f64).collect(),
            (1..10).map(|i| 0.001 * i as f64).collect(),
        );
        let scales = grid(
            (0..=24).map(|i| 0.7 + 0.025 * i as f64).collect(),
            (0..=12).map(|i| 0.97 + 0.005 * i as f64).collect(),
        );
        let designs = [("Table 1", Setup::table1()), ("robust", robust(1.0, 0.0))];
        let mut top = Vec::new();
        let mut bottom = Vec::new();
        for (title, xs, xlabel, xlog) in [
            ("uniform input gain", &gains, "gain factor", true),
            ("input dead time", &delays, "dead time [s]", false),
            ("freq_scale α", &scales, "α", false),
        ] {
            let (mut lin, mut dist) = (Vec::new(), Vec::new());
            for (i, (name, s)) in designs.iter().enumerate() {
                let (ctrl, ss, _) = analyze::design(s)?;
                let mut pts = Vec::new();
                for &x in xs.iter() {
                    let (pert, model) = match title {
                        "uniform input gain" => (Perturbation::uniform(2, x, 0.0), ss.clone()),
                        "input dead time" => (Perturbation::uniform(2, 1.0, x), ss.clone()),
                        _ => (Perturbation::nominal(2), ss.frequency_scaled(x)),
                    };
                    pts.push((x, loop_spectral_radius(&ctrl, &model, &pert)?));
                }
                let stable: Vec<(f64, f64)> = pts
                    .iter()
                    .filter(|p| p.1 < 1.0)
                    .map(|&(x, r)| (x, 1.0 - r))
                    .collect();
                lin.push(Series::new(*name, i, Style::Solid, pts));
                dist.push(Series::new(*name, i, Style::Points, stable));
            }
            let (lo, hi) = (xs[0], xs[xs.len() - 1]);
            lin.push(Series::new(
                "ρ = 1: beyond, the loop diverges",
                3,
                Style::Dashed,
                vec![(lo, 1.0), (hi, 1.0)],
            ));
            top.push(Panel {
                title: format!("ρ against {title}"),
                xlabel: xlabel.into(),
                ylabel: "spectral radius ρ".into(),
                xlog,
                y_range: Some((0.92, 1.01)),
                legend: Legend::LowerLeft,
                series: lin,
                ..Panel::default()
            });
            bottom.push(Panel {
                title: format!("1 − ρ of the stable points, {title}"),
                xlabel: xlabel.into(),
                ylabel: "1 − ρ (log)".into(),
                xlog,
                ylog: true,
                legend: Legend::LowerLeft,
                series: dist,
                ..Panel::default()
            });
        }
        top.extend(bottom);
        let path = self.figure("rho-sweep.png");
        write_figure(
            &path,
            "Spectral radius of the exact sampled loop against the plant's perturbations (Table 1 and the robust mode)",
            &top,
            3,
            (520, 360),
        )?;
        Ok(())
    }

    /// The start-up period: the robust mode started at rest and on its periodic steady
    /// state, and Table 1, through the FMUs (3 periods).
    fn startup(&mut self) -> Result<()> {
        let cases: Vec<(&str, Sys, Vec<String>)> = vec![
            ("Table 1 (at rest)", Sys::Paper, Vec::new()),
            (
                "robust, started at rest",
                Sys::Robust,
                vec!["PrcController.start_periodic=false".to_string()],
            ),
            ("robust, periodic start", Sys::Robust, Vec::new()),
        ];
        let mut t = Table::new(&[
            "start",
            "RMS e period 1 [deg] j1 / j2",
            "max |e| period 1 [deg] j1 / j2",
            "RMS e period 2",
            "RMS e period 3",
        ]);
        let mut panels: Vec<Panel> = (0..2)
            .map(|j| Panel {
                title: format!("|e| in the first three periods, joint {}", j + 1),
                xlabel: "t [s]".into(),
                ylabel: "|e| [deg] (log)".into(),
                ylog: true,
                legend: Legend::UpperRight,
                ..Panel::default()
            })
            .collect();
        for (i, (label, sys, set)) in cases.iter().enumerate() {
            let run: Rc<Run> = self.run(*sys, set, Some(60.0))?;
            if let Some(f) = &run.failure {
                bail!("{label}: {f}");
            }
            let e = [run.error(0), run.error(1)];
            t.row(vec![
                (*label).to_string(),
                pair(run.rms(0, 1), run.rms(1, 1)),
                pair(Run::max_of(&e[0], 1), Run::max_of(&e[1], 1)),
                pair(run.rms(0, 2), run.rms(1, 2)),
                pair(run.rms(0, 3), run.rms(1, 3)),
            ]);
            for (j, p) in panels.iter_mut().enumerate() {
                p.series.push(Series::new(
                    *label,
                    i,
                    Style::Thin,
                    run.rec
                        .time
                        .iter()
                        .zip(&e[j])
                        .skip(1)
                        .map(|(&t, &v)| (t, v.abs().max(1e-6)))
                        .collect(),
                ));
            }
            if i == 1 {
                self.fragment("cmd-startup-rest", format!("`{}`", run.command));
            }
        }
        self.table("startup", &t)?;
        let path = self.figure("startup.png");
        write_figure(
            &path,
            "Start-up through the FMUs: the robust mode at rest vs on its periodic steady state, and Table 1",
            &panels,
            1,
            (1100, 360),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_margin_of_a_delayed_gain_matches_its_classical_gain_margin() {
        // L(z) = k/z: T = k/(z + k), S − 1/2 peaks at ω = π with 1/2 + k/(1 − k), so
        // α = 2(1 − k)/(1 + k); the closed-loop pole −g·k leaves the unit circle at g = 1/k,
        // which the disk's upper gain (1 + α/2)/(1 − α/2) reproduces exactly (the worst
        // perturbation is a pure gain at ω = π).
        let k = 0.5;
        let lp = ClosedLoop {
            a: DMatrix::from_element(1, 1, -k),
            b: DMatrix::from_element(1, 1, 1.0),
            c: DMatrix::from_element(1, 1, -k),
        };
        let omegas: Vec<f64> = (0..=1000)
            .map(|i| std::f64::consts::PI * i as f64 / 1000.0)
            .collect();
        let (alpha, f) = disk_margin(&lp, &omegas, 0.05);
        assert!(
            (alpha - 2.0 * (1.0 - k) / (1.0 + k)).abs() < 1e-12,
            "{alpha}"
        );
        assert!((f - 10.0).abs() < 1e-9, "{f}");
        let h = alpha / 2.0;
        assert!(((1.0 + h) / (1.0 - h) - 1.0 / k).abs() < 1e-12);
        assert_eq!(disk_text(alpha).0, format!("{} – {}", num(k), num(1.0 / k)));
    }
}
