//! Constraints and saturation through the FMUs (`systems/constrained.toml`, 10 periods):
//! amplitude, rate and output limits in Table 1 and the recommended mode (u, Δu, the
//! share of qp_status), and the arm's actuators saturating (`u1_sat`, `u2_sat`) with and
//! without the controller's own amplitude limits set to the saturation.

use anyhow::{Result, bail};

use super::cache::Run;
use super::*;

/// Samples of the last period (period 10 of the constrained runs).
const LAST: usize = 10;

/// The saturation of the arm's drives (|u| ≤ 80): joint 2's reference peaks at 95°, so
/// the drive saturates for about 2 s of every period.
const SAT: f64 = 80.0;

struct Case {
    label: &'static str,
    settings: Vec<String>,
    /// Which limit is checked: (variable, limit kind).
    check: Option<Limit>,
}

#[derive(Clone, Copy)]
enum Limit {
    /// u_j within [lo, hi].
    Amplitude(usize, f64, f64),
    /// |Δu_j| ≤ d.
    Rate(usize, f64),
    /// y_j ≥ lo.
    Output(usize, f64),
}

/// qp_status per row (an Integer column; `cosim::recording::Column` has no accessor).
fn qp_status(run: &Run) -> Vec<i32> {
    match run.rec.column("PrcController.qp_status") {
        Some(cosim::recording::Column::Integer(v)) => v.clone(),
        _ => Vec::new(),
    }
}

fn series_of(run: &Run, values: &[f64], from: usize) -> Vec<(f64, f64)> {
    run.rec.time[from..]
        .iter()
        .zip(&values[from..])
        .map(|(&t, &v)| (t, v))
        .collect()
}

impl Study {
    pub(crate) fn constraints(&mut self) -> Result<()> {
        // (mode, tag of its figures and fragments, PrcController settings)
        let modes: Vec<(&str, &str, Vec<String>)> = vec![
            ("Table 1", "table1", Vec::new()),
            ("recommended", "robust", robust(1.0, 0.0).fmu_settings()),
        ];
        let mut t = Table::new(&[
            "mode",
            "case",
            "RMS e, period 10 [deg] j1 / j2",
            "max |e|, period 10 [deg] j1 / j2",
            "limit",
            "worst value over the run",
            "qp_status 1 / 2 [% of the samples]",
        ]);
        let from = (LAST - 1) * P;
        for (mode, tag, base) in &modes {
            let free = self.run(Sys::Constrained, base, None)?;
            if let Some(f) = &free.failure {
                bail!("{mode}: {f}");
            }
            let u1 = free.col("PrcController.u1");
            let (lo, hi) = u1
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            // 90 % of u1's unconstrained range about its centre; 80 % of its fastest move;
            // joint 2 kept 5° above its reference's lowest point (its highest is the start
            // posture, which a limit must not exclude).
            let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let (ulo, uhi) = (c - 0.9 * h, c + 0.9 * h);
            let du = 0.8
                * u1.windows(2)
                    .fold(0.0, |m: f64, w| m.max((w[1] - w[0]).abs()));
            let r2min = free
                .col("PrcController.r2")
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            let ymin = r2min + 5.0;
            let with = |extra: &[String]| {
                let mut s = base.clone();
                s.extend(extra.iter().cloned());
                s
            };
            let cases = vec![
                Case {
                    label: "unconstrained",
                    settings: base.clone(),
                    check: None,
                },
                Case {
                    label: "amplitude limits on u1",
                    settings: with(&[
                        format!("PrcController.u1_min={ulo}"),
                        format!("PrcController.u1_max={uhi}"),
                    ]),
                    check: Some(Limit::Amplitude(0, ulo, uhi)),
                },
                Case {
                    label: "rate limit on u1",
                    settings: with(&[format!("PrcController.du1_max={du}")]),
                    check: Some(Limit::Rate(0, du)),
                },
                Case {
                    label: "output limit on y2",
                    settings: with(&[format!("PrcController.y2_min={ymin}")]),
                    check: Some(Limit::Output(1, ymin)),
                },
                Case {
                    label: "arm saturating at ±80, no controller limits",
                    settings: with(&[
                        format!("ArmPlant.u1_sat={SAT}"),
                        format!("ArmPlant.u2_sat={SAT}"),
                    ]),
                    check: Some(Limit::Amplitude(1, -SAT, SAT)),
                },
                Case {
                    label: "arm saturating at ±80, controller limits ±80",
                    settings: with(&[
                        format!("ArmPlant.u1_sat={SAT}"),
                        format!("ArmPlant.u2_sat={SAT}"),
                        format!("PrcController.u1_min={}", -SAT),
                        format!("PrcController.u1_max={SAT}"),
                        format!("PrcController.u2_min={}", -SAT),
                        format!("PrcController.u2_max={SAT}"),
                    ]),
                    check: Some(Limit::Amplitude(1, -SAT, SAT)),
                },
            ];
            let mut runs = Vec::new();
            for case in &cases {
                let run = self.run(Sys::Constrained, &case.settings, None)?;
                if let Some(f) = &run.failure {
                    bail!("{mode}, {}: {f}", case.label);
                }
                let e = [run.error(0), run.error(1)];
                let q = qp_status(&run);
                let share = |s: i32| {
                    100.0 * q.iter().filter(|&&v| v == s).count() as f64 / q.len().max(1) as f64
                };
                let (limit, worst) = match case.check {
                    None => ("–".to_string(), "–".to_string()),
                    Some(Limit::Amplitude(j, lo, hi)) => {
                        let u = run.col(&format!("PrcController.u{}", j + 1));
                        let (a, b) = u
                            .iter()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                                (a.min(v), b.max(v))
                            });
                        (
                            format!("{} ≤ u{} ≤ {} (commanded)", num(lo), j + 1, num(hi)),
                            format!("{} … {}", num(a), num(b)),
                        )
                    }
                    Some(Limit::Rate(j, d)) => {
                        let u = run.col(&format!("PrcController.u{}", j + 1));
                        let m = u
                            .windows(2)
                            .fold(0.0, |m: f64, w| m.max((w[1] - w[0]).abs()));
                        (format!("|Δu{}| ≤ {}", j + 1, num(d)), num(m))
                    }
                    Some(Limit::Output(j, lo)) => {
                        let y = run.col(&format!("ArmPlant.y{}", j + 1));
                        let m = y.iter().copied().fold(f64::INFINITY, f64::min);
                        (format!("y{} ≥ {} (predicted)", j + 1, num(lo)), num(m))
                    }
                };
                t.row(vec![
                    (*mode).to_string(),
                    case.label.to_string(),
                    pair(
                        Run::rms_of(&e[0], LAST, LAST),
                        Run::rms_of(&e[1], LAST, LAST),
                    ),
                    pair(Run::max_of(&e[0], LAST), Run::max_of(&e[1], LAST)),
                    limit,
                    worst,
                    format!("{:.1} / {:.1}", share(1), share(2)),
                ]);
                runs.push(run);
            }
            self.fragment(
                &format!("cmd-constrained-{tag}"),
                format!("`{}`", runs[5].command),
            );
            // Figure: u1 with its amplitude limits, Δu1 with its rate limit, y2 with its
            // output limit, qp_status of the three, over the last period.
            let du_of = |r: &Run| -> Vec<f64> {
                let u = r.col("PrcController.u1");
                std::iter::once(0.0)
                    .chain(u.windows(2).map(|w| w[1] - w[0]))
                    .collect()
            };
            let t_end = runs[0].rec.time[runs[0].rec.time.len() - 1];
            let t0 = runs[0].rec.time[from];
            let hline = |label: &str, i: usize, y: f64| {
                Series::new(label, i, Style::Dashed, vec![(t0, y), (t_end, y)])
            };
            let panel = |title: &str, ylabel: &str, series: Vec<Series>| Panel {
                title: title.into(),
                xlabel: "t [s]".into(),
                ylabel: ylabel.into(),
                legend: Legend::UpperRight,
                series,
                ..Panel::default()
            };
            let qp = |r: &Run| -> Vec<f64> { qp_status(r).iter().map(|&v| v as f64).collect() };
            let panels = vec![
                panel(
                    "u1 with amplitude limits",
                    "u1 (dimensionless)",
                    vec![
                        Series::new(
                            "unconstrained",
                            0,
                            Style::Thin,
                            series_of(&runs[0], runs[0].col("PrcController.u1"), from),
                        ),
                        Series::new(
                            "limited",
                            1,
                            Style::Solid,
                            series_of(&runs[1], runs[1].col("PrcController.u1"), from),
                        ),
                        hline("limits", 3, ulo),
                        hline("", 3, uhi),
                    ],
                ),
                panel(
                    "Δu1 with a rate limit",
                    "Δu1 per sample (dimensionless)",
                    vec![
                        Series::new(
                            "unconstrained",
                            0,
                            Style::Thin,
                            series_of(&runs[0], &du_of(&runs[0]), from),
                        ),
                        Series::new(
                            "limited",
                            1,
                            Style::Solid,
                            series_of(&runs[2], &du_of(&runs[2]), from),
                        ),
                        hline("limits", 3, du),
                        hline("", 3, -du),
                    ],
                ),
                panel(
                    "y2 with an output limit",
                    "y2 [deg]",
                    vec![
                        Series::new(
                            "reference r2",
                            2,
                            Style::Thin,
                            series_of(&runs[3], runs[3].col("PrcController.r2"), from),
                        ),
                        Series::new(
                            "y2, limited",
                            1,
                            Style::Solid,
                            series_of(&runs[3], runs[3].col("ArmPlant.y2"), from),
                        ),
                        hline("limit", 3, ymin),
                    ],
                ),
                Panel {
                    y_range: Some((-0.2, 2.2)),
                    ..panel(
                        "qp_status (0 unconstrained, 1 QP, 2 fallback)",
                        "qp_status",
                        vec![
                            Series::new(
                                "amplitude",
                                1,
                                Style::Points,
                                series_of(&runs[1], &qp(&runs[1]), from),
                            ),
                            Series::new(
                                "rate",
                                2,
                                Style::Points,
                                series_of(
                                    &runs[2],
                                    &qp(&runs[2]).iter().map(|v| v * 0.96).collect::<Vec<_>>(),
                                    from,
                                ),
                            ),
                            Series::new(
                                "output",
                                4,
                                Style::Points,
                                series_of(
                                    &runs[3],
                                    &qp(&runs[3]).iter().map(|v| v * 0.92).collect::<Vec<_>>(),
                                    from,
                                ),
                            ),
                        ],
                    )
                },
            ];
            let file = format!("constraints-{tag}.png");
            let path = self.figure(&file);
            write_figure(
                &path,
                &format!("{mode}: limits through the FMUs, period 10"),
                &panels,
                2,
                (640, 360),
            )?;
            // Saturation: the commanded u2 and the error e2, without and with the
            // controller's limits, period 10; and the RMS per period (recovery).
            let panels = vec![
                panel(
                    "commanded u2 with the arm saturating at ±80",
                    "u2 (dimensionless)",
                    vec![
                        Series::new(
                            "no controller limits",
                            0,
                            Style::Solid,
                            series_of(&runs[4], runs[4].col("PrcController.u2"), from),
                        ),
                        Series::new(
                            "controller limits ±80",
                            1,
                            Style::Solid,
                            series_of(&runs[5], runs[5].col("PrcController.u2"), from),
                        ),
                        hline("saturation", 3, SAT),
                    ],
                ),
                panel(
                    "tracking error e2",
                    "e2 [deg]",
                    vec![
                        Series::new(
                            "no controller limits",
                            0,
                            Style::Solid,
                            series_of(&runs[4], &runs[4].error(1), from),
                        ),
                        Series::new(
                            "controller limits ±80",
                            1,
                            Style::Solid,
                            series_of(&runs[5], &runs[5].error(1), from),
                        ),
                    ],
                ),
                self.per_period_panel(
                    "RMS error per period with saturation",
                    1,
                    &[
                        ("unsaturated".to_string(), runs[0].period_rms(1)),
                        (
                            "saturating, no controller limits".to_string(),
                            runs[4].period_rms(1),
                        ),
                        (
                            "saturating, controller limits ±80".to_string(),
                            runs[5].period_rms(1),
                        ),
                    ],
                    "RMS e2 [deg]",
                    Legend::UpperRight,
                ),
            ];
            let file = format!("saturation-{tag}.png");
            let path = self.figure(&file);
            write_figure(
                &path,
                &format!("{mode}: the arm's drives saturating at ±80 through the FMUs (period 10)"),
                &panels,
                3,
                (520, 360),
            )?;
        }
        self.table("constraints", &t)?;
        self.recovery()
    }
}
