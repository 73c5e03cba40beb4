//! Search for the recommended robust configuration (docs/REPORT.md, "Robust to the
//! dynamics"): reads one configuration per line from stdin (`--set` style assignments
//! separated by spaces, e.g. `internal_model=1 harmonics=20 observer_weighting=1 rob=1e3`),
//! prints the spectral radius of the exact sampled loop for each perturbation of the
//! requirements and, from an in-process simulation of the controller with the ArmPlant
//! simulator over 60 periods (periodic start), the RMS of period 3 and 60 and the first
//! period whose RMS is within 2× of period 60.
//!
//! `cargo run --release --example robust_search < configs.txt`

use std::io::BufRead;

use prc_fmu::analyze::Setup;
use prc_fmu::analyze::{AnalyzeOptions, analyze};
use prc_fmu::study::sim::{Perturbed, mismatch_phase, periods_to, simulate_prc};

fn main() -> anyhow::Result<()> {
    let perts: [(&str, Perturbed); 6] = [
        ("nom", Perturbed::nominal()),
        (
            "g0.3",
            Perturbed {
                gain: 0.3,
                ..Perturbed::nominal()
            },
        ),
        (
            "g3",
            Perturbed {
                gain: 3.0,
                ..Perturbed::nominal()
            },
        ),
        (
            "dt0.1",
            Perturbed {
                dead_time: 0.1,
                ..Perturbed::nominal()
            },
        ),
        (
            "fs0.8",
            Perturbed {
                freq_scale: 0.8,
                ..Perturbed::nominal()
            },
        ),
        (
            "fs1.2",
            Perturbed {
                freq_scale: 1.2,
                ..Perturbed::nominal()
            },
        ),
    ];
    if std::env::var("PHASE").is_ok() {
        for (label, p) in &perts {
            let ph = mismatch_phase(p, 0.05, 20.0, 40)?;
            let (k, m) = ph
                .iter()
                .enumerate()
                .fold((0, 0.0), |a, (k, &v)| if v > a.1 { (k + 1, v) } else { a });
            println!(
                "{label}: max phase {m:.1} deg at k = {k}; {:?}",
                ph.iter().map(|v| v.round() as i64).collect::<Vec<_>>()
            );
        }
    }
    let nosim = std::env::var("NOSIM").is_ok();
    let periods: usize = std::env::var("PERIODS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let set: Vec<String> = line.split_whitespace().map(str::to_owned).collect();
        let mut setup = Setup::from_args(&set, None, None)?;
        setup.config.start_periodic = true;
        println!("== {line}");
        for (label, p) in &perts {
            let rho = p.spectral_radius(&setup)?;
            if nosim || rho >= 1.0 {
                println!("  {label:6} rho {rho:.6}");
                continue;
            }
            let steady = analyze(
                &p.setup(&setup),
                &AnalyzeOptions {
                    margins: false,
                    per_decade: 10,
                },
            )?
            .steady_rms
            .unwrap_or_default();
            match simulate_prc(&setup.config, p, periods) {
                Ok(run) => {
                    let r = run.period_rms();
                    let last = [r[0][periods - 1], r[1][periods - 1]];
                    let conv = periods_to(&r, 2.0);
                    let conv_ss = {
                        let ss = [vec![steady[0]; periods], vec![steady[1]; periods]];
                        (0..periods)
                            .find(|&q| {
                                (q..periods).all(|i| (0..2).all(|j| r[j][i] <= 2.0 * ss[j][i]))
                            })
                            .map(|q| q + 1)
                    };
                    println!(
                        "  {label:6} rho {rho:.6}  p1 {:.4}/{:.4}  p3 {:.4}/{:.4}  p{periods} {:.5}/{:.5}  ss {:.5}/{:.5} 2x(last) {:?} 2x(ss) {:?}",
                        r[0][0],
                        r[1][0],
                        r[0][2],
                        r[1][2],
                        last[0],
                        last[1],
                        steady[0],
                        steady[1],
                        conv,
                        conv_ss
                    );
                }
                Err(e) => println!("  {label:6} rho {rho:.6}  sim failed: {e}"),
            }
        }
    }
    Ok(())
}
