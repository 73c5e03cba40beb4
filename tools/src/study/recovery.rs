//! Recovery after saturation through the FMUs (`systems/recovery.toml`, 30 periods): a 3 s
//! load disturbance on joint 2 in period 3 (`systems/signals/load_pulse.csv`, d2 = −40
//! after the drive) makes the drive ask for about 135 while the arm's drive saturates at
//! ±100 — a level the undisturbed loop never reaches (its |u2| peaks at 95.5) — so the
//! saturation is a transient, and what follows shows whether the loop winds up.

use anyhow::{Result, bail};

use super::*;

/// The drive's saturation in these runs.
const SAT: f64 = 100.0;
/// The period of the load pulse (1-based).
const PULSE: usize = 3;

/// The first period after the pulse from which every later period's RMS of both joints
/// stays within `factor` × the RMS of the period before the pulse; `None` if the run
/// does not get there (or is not finite).
fn recovered_at(rms: &[Vec<f64>; 2], factor: f64) -> Option<usize> {
    let n = rms[0].len();
    let ok = |p: usize| (0..2).all(|j| rms[j][p] <= factor * rms[j][PULSE - 2]);
    if (0..2).any(|j| rms[j].iter().any(|x| !x.is_finite())) || !ok(n - 1) {
        return None;
    }
    let mut first = n - 1;
    while first > PULSE && ok(first - 1) {
        first -= 1;
    }
    Some(first + 1)
}

/// `true` if the last period's RMS of a joint is not finite or above the pulse period's.
fn diverges(rms: &[Vec<f64>; 2]) -> bool {
    rms.iter().any(|v| {
        let last = v[v.len() - 1];
        !last.is_finite() || last > v[PULSE - 1]
    })
}

impl Study {
    /// The recovery table and figure (called by the constraints part).
    pub(crate) fn recovery(&mut self) -> Result<()> {
        let modes: Vec<(&str, Vec<String>)> = vec![
            ("Table 1", Vec::new()),
            ("recommended", robust(1.0, 0.0).fmu_settings()),
        ];
        let mut t = Table::new(&[
            "mode",
            "case",
            "RMS e, period 2 (before) [deg] j1 / j2",
            "period 3 (pulse)",
            "period 4",
            "period 10",
            "period 30",
            "back within 2× of period 2 from period",
            "|u2| commanded, max",
        ]);
        let mut curves = [Vec::new(), Vec::new()];
        // The case the report gives as a command to run by hand (with Table 1, whose
        // settings are the case's own): the drive saturating with the controller's limits.
        const BY_HAND: usize = 2;
        let cases: [(&str, Vec<String>); 3] = [
            ("drive not saturating", Vec::new()),
            (
                "drive saturating at ±100, no controller limits",
                vec![format!("ArmPlant.u2_sat={SAT}")],
            ),
            (
                "drive saturating at ±100, controller limits ±100",
                vec![
                    format!("ArmPlant.u2_sat={SAT}"),
                    format!("PrcController.u2_min={}", -SAT),
                    format!("PrcController.u2_max={SAT}"),
                ],
            ),
        ];
        for (mode, base) in &modes {
            for (label, extra) in &cases {
                let mut settings = base.clone();
                settings.extend(extra.iter().cloned());
                let run = self.run(Sys::Recovery, &settings, None)?;
                if let Some(f) = &run.failure {
                    bail!("{mode}, {label}: {f}");
                }
                let rms = [run.period_rms(0), run.period_rms(1)];
                let at = |p: usize| pair(rms[0][p - 1], rms[1][p - 1]);
                let n = rms[0].len();
                let umax = run
                    .col("PrcController.u2")
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                t.row(vec![
                    (*mode).to_string(),
                    (*label).to_string(),
                    at(PULSE - 1),
                    at(PULSE),
                    at(PULSE + 1),
                    at(10),
                    at(n),
                    match recovered_at(&rms, 2.0) {
                        Some(p) => p.to_string(),
                        None if diverges(&rms) => "never: diverges".to_string(),
                        None => format!("not within {n}"),
                    },
                    num(umax),
                ]);
                // A diverging run would squash the log axis to 30 decades: it is in the
                // table, not in the figure.
                if rms
                    .iter()
                    .all(|v| v.iter().all(|x| x.is_finite() && *x < 1e3))
                {
                    for j in 0..2 {
                        curves[j].push((format!("{mode}, {label}"), rms[j].clone()));
                    }
                }
            }
        }
        // Already run above: the cache returns it.
        let by_hand = self.run(Sys::Recovery, &cases[BY_HAND].1, None)?;
        self.fragment("cmd-recovery", format!("`{}`", by_hand.command));
        self.table("recovery", &t)?;
        self.rms_per_period_figure(
            "saturation-recovery.png",
            "Recovery after a 3 s load pulse on joint 2 in period 3 (drive saturating at ±100) through the FMUs",
            &curves,
            (700, 460),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovery_period_is_the_first_of_the_final_run_within_the_band() {
        let before = 1.0;
        // Period 3 is the pulse; periods 4 and 5 are out of the band, 6 is in, 7 is out
        // again, 8.. are in: recovery is at period 8 (1-based).
        let j1 = vec![before, before, 50.0, 9.0, 3.0, 1.5, 2.5, 1.9, 1.2, 1.0];
        let j2 = vec![before; 10];
        assert_eq!(recovered_at(&[j1.clone(), j2.clone()], 2.0), Some(8));
        // Never back in the band at the end, or not finite: None.
        let mut late = j1.clone();
        late[9] = 3.0;
        assert_eq!(recovered_at(&[late, j2.clone()], 2.0), None);
        let mut nan = j1;
        nan[5] = f64::NAN;
        assert_eq!(recovered_at(&[nan, j2], 2.0), None);
        // Recovered right after the pulse.
        let quick = vec![before, before, 50.0, 1.0, 1.0];
        assert_eq!(recovered_at(&[quick.clone(), quick.clone()], 2.0), Some(4));
        assert!(!diverges(&[quick.clone(), quick.clone()]));
        let grows = vec![before, before, 50.0, 80.0, 1e9];
        assert!(diverges(&[quick, grows]));
    }
}
