//! `prc-fmu sweep`: parameter sweeps and Monte-Carlo studies of any system on all local
//! cores, and the pieces a distributed engine needs (`python/prc_sweep`, docs/sweeps.md):
//!
//! - [`spec`]: the sweep file (TOML), validated against the base system with located
//!   messages (`validate`); [`spec::load_base_system`] is the one place that reads the base system;
//! - [`expand`]: grid × Monte Carlo, run `r` computed from its index alone (counter-based
//!   draws), `--list-runs`, `--only-runs`;
//! - [`run`]: the runs on local threads, each with its own FMU instances;
//! - [`metrics`]: last-period RMS / max |e|, RMS per period, divergence;
//! - [`table`]: `sweep.csv` and `sweep_periods.csv`; [`plot`]: `sweep.png`.

pub mod expand;
pub mod metrics;
pub mod plot;
pub mod run;
pub mod spec;
pub mod table;
mod validate;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

pub use spec::Sweep;

/// Options of `prc-fmu sweep`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// The sweep file (TOML): base system, axes, Monte-Carlo draws (docs/sweeps.md).
    pub file: PathBuf,
    /// Runs in parallel [default: the number of cores].
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Output folder of sweep.csv, sweep_periods.csv, sweep.png [default: results/<file stem>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the runs (JSON: count, parameters, table header, files to ship, each run's
    /// values and their table cells) and exit.
    #[arg(long)]
    pub list_runs: bool,
    /// Run only these runs, e.g. `3,4,10-20` (the table holds them, in run order).
    #[arg(long, value_name = "RUNS")]
    pub only_runs: Option<String>,
    /// Also write each run's recording to DIR/runs/run-<run>.csv.
    #[arg(long)]
    pub save_runs: bool,
    /// Do not draw sweep.png.
    #[arg(long)]
    pub no_plot: bool,
    /// Draw sweep.png of an existing table (e.g. collected from a cluster) and exit.
    #[arg(long, value_name = "CSV")]
    pub plot_table: Option<PathBuf>,
    /// No progress bar and no summary (for workers).
    #[arg(long, short)]
    pub quiet: bool,
}

/// What the summary plot shows for `sweep`.
pub fn plot_choice(sweep: &Sweep) -> Option<plot::Choice> {
    let params: Vec<String> = sweep.params().iter().map(|p| p.name.clone()).collect();
    let x = sweep.plot.x.clone().or_else(|| params.first().cloned())?;
    let is_axis = |n: &str| sweep.axes.iter().any(|a| a.param.name == n);
    let series = match sweep.plot.series.as_deref() {
        Some("") => None,
        Some(s) => Some(s.to_owned()),
        None => sweep
            .axes
            .iter()
            .map(|a| a.param.name.clone())
            .find(|n| *n != x),
    };
    Some(plot::Choice {
        x_is_axis: is_axis(&x),
        x,
        series,
        metric: sweep.plot.metric.clone(),
    })
}

/// The files a worker needs (absolute): the sweep file, the base system, its FMUs and
/// signal files.
pub fn files(sweep: &Sweep) -> Vec<PathBuf> {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = vec![abs(&sweep.file), abs(&sweep.system_file)];
    for p in sweep
        .base
        .components
        .iter()
        .map(|c| &c.fmu)
        .chain(sweep.base.signals.iter().map(|s| &s.file))
    {
        let p = abs(p);
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

/// The `--list-runs` JSON.
pub fn list_runs(sweep: &Sweep) -> serde_json::Value {
    let params: Vec<String> = sweep.params().iter().map(|p| p.name.clone()).collect();
    let runs: Vec<serde_json::Value> = (0..sweep.n_runs())
        .map(|r| {
            let vals = sweep.run_values(r);
            let json: Vec<serde_json::Value> = vals.iter().map(expand::json).collect();
            let cells: Vec<String> = vals
                .iter()
                .map(|v| table::text_cell(&expand::cell(v)))
                .collect();
            serde_json::json!({ "run": r, "values": json, "cells": cells })
        })
        .collect();
    serde_json::json!({
        "sweep": sweep.file.display().to_string(),
        "n_runs": sweep.n_runs(),
        "grid_points": sweep.grid_points(),
        "draws": sweep.draws(),
        "parameters": params,
        "outputs": metrics::tracking_outputs(&sweep.base),
        "header": table::header(sweep),
        "files": files(sweep).iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "runs": runs,
    })
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median_ms(mut v: Vec<Duration>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort();
    ms(v[v.len() / 2])
}

/// `prc-fmu sweep`: exit status 0 when the sweep ran (failed runs are results), 2 when
/// the sweep file or the options are invalid.
pub fn command(a: SweepArgs) -> Result<ExitCode> {
    let t0 = Instant::now();
    let sweep = match spec::load(&a.file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sweep.stem));
    if a.list_runs {
        println!("{}", serde_json::to_string(&list_runs(&sweep))?);
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(csv) = &a.plot_table {
        let table = table::Table::read(csv)?;
        let png = csv.with_file_name("sweep.png");
        let png = a.out.as_ref().map_or(png, |d| d.join("sweep.png"));
        if let Some(choice) = plot_choice(&sweep) {
            plot::write_png(&table, &choice, &sweep.stem, &png)?;
            println!("wrote {}", png.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let runs: Vec<usize> = match &a.only_runs {
        Some(sel) => match expand::parse_runs(sel, sweep.n_runs()) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: --only-runs {e}");
                return Ok(ExitCode::from(2));
            }
        },
        None => (0..sweep.n_runs()).collect(),
    };
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    if jobs == 0 {
        eprintln!("error: --jobs must be at least 1");
        return Ok(ExitCode::from(2));
    }
    if !a.quiet {
        println!(
            "sweep {}: {} runs ({} grid points × {} draws) of {}, {} jobs",
            sweep.stem,
            runs.len(),
            sweep.grid_points(),
            sweep.draws(),
            sweep.system_file.display(),
            jobs.min(runs.len().max(1))
        );
    }
    let save = a.save_runs.then(|| out.join("runs"));
    if let Some(d) = &save {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let t_run = Instant::now();
    let results = run::run_all(
        &sweep,
        &runs,
        &run::Exec {
            jobs,
            progress: !a.quiet,
            save,
        },
    );
    let elapsed = t_run.elapsed();
    let csv = out.join("sweep.csv");
    table::write(&csv, &table::sweep_csv(&sweep, &results))?;
    table::write(
        &out.join("sweep_periods.csv"),
        &table::periods_csv(&sweep, &results),
    )?;
    let mut written = vec![csv.clone(), out.join("sweep_periods.csv")];
    if !a.no_plot
        && let Some(choice) = plot_choice(&sweep)
    {
        let png = out.join("sweep.png");
        match plot::write_png(&table::Table::read(&csv)?, &choice, &sweep.stem, &png) {
            Ok(()) => written.push(png),
            Err(e) => log::warn!("no plot: {e:#}"),
        }
    }
    if !a.quiet {
        let failed = results.iter().filter(|r| r.error.is_some()).count();
        let diverged = results.iter().filter(|r| r.diverged).count();
        println!(
            "{} runs in {:.2} s ({:.1} ms per run and job): {failed} failed, {diverged} diverged",
            results.len(),
            elapsed.as_secs_f64(),
            ms(elapsed) * jobs.min(runs.len().max(1)) as f64 / runs.len().max(1) as f64
        );
        let med = |f: fn(&run::RunResult) -> Duration| {
            median_ms(results.iter().map(f).collect::<Vec<_>>())
        };
        println!(
            "per run (median): wall {:.1} ms = load {:.1} + init {:.1} + step {:.1} + metrics {:.2} ms",
            med(|r| r.wall),
            med(|r| r.load),
            med(|r| r.init),
            med(|r| r.step),
            med(|r| r.metrics_time)
        );
        for p in &written {
            println!("wrote {}", p.display());
        }
        log::info!("sweep total {:.1} ms", ms(t0.elapsed()));
    }
    Ok(ExitCode::SUCCESS)
}
