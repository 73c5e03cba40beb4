//! The modal internal model for K = 2 … 40 and the companion form beyond small K.

use std::rc::Rc;

use anyhow::{Result, anyhow, bail};

use super::*;

impl Study {
    pub(crate) fn harmonics(&mut self) -> Result<()> {
        let mut configs: Vec<(String, Setup)> =
            vec![("Table 1 (companion K = 2, Qob = I)".into(), Setup::table1())];
        for k in [2, 5, 10, 20, 40] {
            configs.push((format!("modal K = {k}, Qob = I"), modal(k)));
        }
        configs.push(("robust (modal K = 40, harmonic w)".into(), robust(1.0, 0.0)));
        self.prefetch(&configs.iter().map(|(_, s)| s.clone()).collect::<Vec<_>>());
        let mut t = Table::new(&[
            "design",
            "observer states",
            "RMS e period 5 [deg] j1 / j2",
            "period 20",
            "steady state (−S·r)",
            "ρ",
            "stable gain factor",
            "dead-time margin",
            "peak σmax(S)",
            "max σmax(S) at the harmonics",
            "noise gain (H2) j1 / j2",
            "design [ms]",
        ]);
        let mut curves = [Vec::new(), Vec::new()];
        let mut sig = Vec::new();
        for (name, s) in &configs {
            let run = self.run(Sys::Paper, &s.fmu_settings(), Some(400.0))?;
            if let Some(f) = &run.failure {
                bail!("{name}: {f}");
            }
            let a = self.analysis(s, true)?;
            let m = a.margins.clone().map_err(|e| anyhow!("{e}"))?;
            let h2 = a.noise_gain.clone().unwrap_or_default();
            t.row(vec![
                name.clone(),
                a.n_states.to_string(),
                pair(run.rms(0, 5), run.rms(1, 5)),
                pair(run.rms(0, 20), run.rms(1, 20)),
                steady(&a),
                format!("{:.5}", a.rho),
                gain_interval(&m),
                dead_time_ms(&m),
                num(a.peak_s.1),
                format!("{:.1e}", a.notch.iter().copied().fold(0.0, f64::max)),
                pair(h2[0], h2[1]),
                format!("{:.0}", a.design_time.as_secs_f64() * 1e3),
            ]);
            for (j, c) in curves.iter_mut().enumerate() {
                c.push((name.clone(), run.period_rms(j)));
            }
            sig.push((name.clone(), a));
        }
        self.table("harmonics", &t)?;

        // The companion form beyond small K.
        let mut t = Table::new(&[
            "companion K",
            "|eig Ad| min – max",
            "design",
            "ρ",
            "max σmax(S) at the harmonics",
            "peak σmax(S)",
            "RMS e period 5 [deg] j1 / j2",
            "period 20",
        ]);
        let mut comp_sig = Vec::new();
        for k in [2usize, 3, 4, 5, 6, 8, 10] {
            let im = InternalModel::new(InternalModelForm::Companion, k, P, 2)?;
            let ev = prc::closed_loop::eigenvalues(&im.ad).ok_or_else(|| anyhow!("eig"))?;
            let lo = ev.iter().map(|z| z.norm()).fold(f64::INFINITY, f64::min);
            let hi = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let s = companion(k);
            let run = self.run(Sys::Paper, &s.fmu_settings(), Some(400.0))?;
            match self.analysis(&s, false) {
                Ok(a) => {
                    let (r5, r20) = if run.failure.is_none() {
                        (
                            pair(run.rms(0, 5), run.rms(1, 5)),
                            pair(run.rms(0, 20), run.rms(1, 20)),
                        )
                    } else {
                        ("run failed".into(), "run failed".into())
                    };
                    t.row(vec![
                        k.to_string(),
                        format!("{lo:.4} – {hi:.4}"),
                        format!("ok (DARE residual {:.0e})", a_dare(&s)?),
                        format!("{:.5}", a.rho),
                        format!("{:.1e}", a.notch.iter().copied().fold(0.0, f64::max)),
                        num(a.peak_s.1),
                        r5,
                        r20,
                    ]);
                    if [2, 4, 6].contains(&k) {
                        comp_sig.push((
                            match k {
                                4 => "companion K = 4 (its flat −112 dB: numerical floor)"
                                    .to_string(),
                                6 => "companion K = 6 (its flat −140 dB: numerical floor)"
                                    .to_string(),
                                _ => format!("companion K = {k}"),
                            },
                            a,
                        ));
                    }
                }
                Err(e) => {
                    let msg = run
                        .failure
                        .as_deref()
                        .and_then(|f| f.lines().last())
                        .map(str::to_owned)
                        .unwrap_or_else(|| e.to_string());
                    let short = msg
                        .split("DARE solution rejected: ")
                        .nth(1)
                        .map(|x| format!("refused: {x}"))
                        .unwrap_or(msg);
                    t.row(vec![
                        k.to_string(),
                        format!("{lo:.4} – {hi:.4}"),
                        short,
                        "–".into(),
                        "–".into(),
                        "–".into(),
                        "initialization fails".into(),
                        "–".into(),
                    ]);
                }
            }
        }
        self.table("companion-breakdown", &t)?;

        let pick = |names: &[&str]| -> Vec<(String, Rc<Analysis>)> {
            sig.iter()
                .filter(|(n, _)| names.iter().any(|x| n.starts_with(x)))
                .cloned()
                .collect()
        };
        let modal_items = pick(&["modal K = 2,", "modal K = 10,", "modal K = 40,", "robust"]);
        let s_only = |items: &[(String, Rc<Analysis>)], title: &str| -> Panel {
            let refs: Vec<(&str, &Analysis)> =
                items.iter().map(|(l, a)| (l.as_str(), &**a)).collect();
            let mut p = sigma_panels(&refs, false).remove(0);
            p.title = title.into();
            p
        };
        let p1 = s_only(
            &modal_items,
            "modal internal model: σmax(S), notches at k/20 Hz up to K",
        );
        let mut ci = vec![sig[0].clone()];
        ci.extend(
            comp_sig
                .into_iter()
                .filter(|(n, _)| !n.starts_with("companion K = 2")),
        );
        let p2 = s_only(
            &ci,
            "companion form (paper eq. 5): σmax(S); beyond K ≈ 3 the notches are lost",
        );
        let path = self.figure("sigma-harmonics.png");
        write_figure(
            &path,
            "Sensitivity S at the plant output for more harmonics K",
            &[p1, p2],
            1,
            (1100, 400),
        )?;
        self.rms_per_period_figure(
            "harmonics-convergence.png",
            "Harmonics study through the FMUs (nominal arm)",
            &curves,
            (640, 460),
        )?;
        Ok(())
    }
}

fn a_dare(s: &Setup) -> Result<f64> {
    Ok(analyze::design(s)?.0.dare_residual())
}
